/* e-puck2: STM32F407VGT6. QEMU's netduinoplus2 (STM32F405) has the same map. The
   64 KiB CCM RAM at 0x10000000 is left unused. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
