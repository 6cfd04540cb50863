/* QEMU's riscv32 virt machine has RAM from 0x80000000 (started with -bios none, in M-mode);
   a 1 MiB "flash" and a 64 KiB RAM are carved out of it, so that the image's sizes read as
   on a microcontroller. The no-print images are a few tens of KB; the bench firmware, with
   every row in f64 and f32 at opt-level 3 in soft float, is about 290 KB. */
MEMORY
{
  FLASH : ORIGIN = 0x80000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x80100000, LENGTH = 64K
}
REGION_ALIAS("REGION_TEXT", FLASH);
REGION_ALIAS("REGION_RODATA", FLASH);
REGION_ALIAS("REGION_DATA", RAM);
REGION_ALIAS("REGION_BSS", RAM);
REGION_ALIAS("REGION_HEAP", RAM);
REGION_ALIAS("REGION_STACK", RAM);
