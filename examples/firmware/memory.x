/* QEMU mps2-an386 (Cortex-M4 with FPU), from QEMU's hw/arm/mps2.c:
     0x00000000 .. 0x003fffff  ZBT SSRAM1 (4 MiB): the code memory the -kernel image is loaded
                               into and the vector table is read from ("FLASH" here)
     0x20000000 .. 0x203fffff  ZBT SSRAM2/3 (4 MiB): data and stack
   The board's full sizes are used so that the firmware never fails for lack of room; the
   project's budgets (64 KiB flash, 16 KiB RAM) are checked from the sizes the firmware
   reports (flash_bytes, ram_static_bytes, stack_peak_bytes; see README.md). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
