/* QEMU's riscv32 virt machine has RAM from 0x80000000 (started with -bios none, in M-mode);
   a 256 KiB "flash" and a 64 KiB RAM are carved out of it, so that the image's sizes read as
   on a microcontroller. */
MEMORY
{
  FLASH : ORIGIN = 0x80000000, LENGTH = 256K
  RAM   : ORIGIN = 0x80040000, LENGTH = 64K
}
REGION_ALIAS("REGION_TEXT", FLASH);
REGION_ALIAS("REGION_RODATA", FLASH);
REGION_ALIAS("REGION_DATA", RAM);
REGION_ALIAS("REGION_BSS", RAM);
REGION_ALIAS("REGION_HEAP", RAM);
REGION_ALIAS("REGION_STACK", RAM);
