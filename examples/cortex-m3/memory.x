/* STM32F207-sized memories (1 MiB flash, 128 KiB SRAM) at the addresses of QEMU's
   mps2-an385 / mps2-an386 (code SSRAM at 0x0, data SSRAM at 0x20000000). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
