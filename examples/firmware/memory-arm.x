/* A small Cortex-M part: 256 KiB flash, 64 KiB RAM. QEMU's mps2-an386 (Cortex-M4F) and
   mps2-an500 (Cortex-M7) have memory at both addresses, so one image runs on both. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
