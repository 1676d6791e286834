//! The camera: the PO8030 sensor's set-up ([`po8030`]) and the reduction of a captured
//! band of rows to the controller's classified line ([`mod@line`]).
//!
//! | fact | value | source |
//! |---|---|---|
//! | sensor | PixelPlus PO8030, 640 × 480, RGB565/YUV/Bayer/greyscale out | `src/camera/po8030.h`, e-puck2/e-puck2_main-processor |
//! | control bus | I²C1 on PB8 (SCL) / PB9 (SDA), AF4, 200 kHz | `board.h` (`GPIOB_SCL`, `GPIOB_SDA`, alternate 4); `i2c_start` in `src/i2c_bus.c` (`clock_speed = 200000`) |
//! | sensor clock | 21 MHz from TIM5 CH1 on PA0 (AF2), 50 % duty, then 1 s to wake | `cam_start` in `src/camera/camera.c`; `board.h` `GPIOA_CAM_MCLK` |
//! | pixel bus | DCMI, 8 bits: D0 PC6, D1 PC7, D2 PE0, D3 PE1, D4 PE4, D5 PB6, D6 PE5, D7 PE6; HSYNC PA4, VSYNC PB7, PIXCLK PA6; all AF13 | `board.h` (`GPIOx_CAM_*`, alternate 13) |
//! | DCMI settings | `DCMI_CR_PCKPOL` only (rising-edge pixel clock, HSYNC/VSYNC polarity 0, 8-bit, every frame) | `dcmicfg` in `src/camera/dcmi_camera.c` |
//! | DMA | DMA2, channel 1, peripheral → memory, 32-bit words, FIFO on | `dcmi_lld_init`/`dcmi_lld_prepare` in `ChibiOS_ext/os/hal/ports/STM32/STM32F4xx/dcmi_lld.c` (GCtronic uses stream 7; stream 1 carries the same request, RM0090 Table 43) |

pub mod capture;
pub mod line;
pub mod po8030;
