/* e-puck2: STM32F407VGT6, 1 MiB flash at 0x08000000, 128 KiB SRAM1+SRAM2 at
   0x20000000. GCtronic's linker script (stm32f407xG_no_bootloader.ld in
   e-puck2/e-puck2_main-processor) gives code the first 768 KiB and keeps the
   sectors from 0x080C0000 for Aseba bytecode and its configuration store: this
   firmware's code stays out of them too, and mode 4 keeps its learned state there
   (ssrl-store, sectors 10-11, ssrl_store::stm32f407::STORE_REGION). The 64 KiB CCM RAM at 0x10000000 is not reachable
   by DMA and is left unused. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 768K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
