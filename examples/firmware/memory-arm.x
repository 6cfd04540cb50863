/* A Cortex-M part with 512 KiB flash and 64 KiB RAM. QEMU's mps2-an386 (Cortex-M4F) and
   mps2-an500 (Cortex-M7) have memory at both addresses (4 MiB each), so one image runs on
   both. The no-print images are a few to a few tens of KB; the bench firmware, with every
   row in f64 and f32 at opt-level 3 (f64 in software on the M4F), is about 290 KB. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 512K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
