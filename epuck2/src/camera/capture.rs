//! Continuous capture into two buffers: which DMA flags matter, and the accounting of
//! frames (fresh, stale, dropped, torn, out of step).
//!
//! ## DMA flags
//!
//! GCtronic's DCMI driver (`dcmi_lld_serve_dma_rx_interrupt` in
//! `ChibiOS_ext/os/hal/ports/STM32/STM32F4xx/dcmi_lld.c`, e-puck2/e-puck2_main-processor)
//! enables TCIE, HTIE, TEIE and DMEIE, but not FEIE, and treats exactly TEIF and DMEIF
//! as `DCMI_ERR_DMAFAILURE`; its FIFO is on (`STM32_DMA_FCR_DMDIS`, threshold ¼), and a
//! FIFO error is not handled at all. ST's own DCMI driver (`DCMI_DMAError` in
//! STM32CubeF4's `stm32f4xx_hal_dcmi.c`) likewise leaves the capture running when the
//! DMA's only error is the FIFO error (`HAL_DMA_ERROR_FE`). In direct mode there is no
//! FIFO to lose words from, and the flag carries no data loss: it is ignored. In FIFO
//! mode (this firmware's, as GCtronic's) it may mean words were lost: it is counted,
//! not fatal, and the DCMI's own overrun flag and the frame accounting below decide
//! whether a frame is used. [`classify`]:
//!
//! | flag | verdict |
//! |---|---|
//! | TEIF (bus error; the stream disables itself) | [`DmaVerdict::Fatal`], as GCtronic |
//! | DMEIF (direct-mode error) | [`DmaVerdict::Fatal`], as GCtronic |
//! | FEIF in direct mode | [`DmaVerdict::Benign`]: ignored |
//! | FEIF in FIFO mode | [`DmaVerdict::Count`]: the frame may have lost words; counted, and the DCMI's own overrun flag and the frame accounting decide whether the frame is used |
//!
//! ## Frames
//!
//! In double-buffer mode the DMA fills buffer 0, then 1, then 0 …: the `n`-th
//! transfer-complete (counting from 1) leaves frame `n` in buffer `(n − 1) mod 2`
//! while the DMA writes the other. The control loop never waits: [`FrameBook::take`]
//! hands it the newest complete buffer, and [`FrameBook::finish`] says whether the
//! DMA came back to that buffer while it was read (torn: the line is not used).

/// One read of a DMA stream's interrupt flags.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DmaFlags {
    /// Transfer complete.
    pub tcif: bool,
    /// Transfer error.
    pub teif: bool,
    /// Direct-mode error.
    pub dmeif: bool,
    /// FIFO error.
    pub feif: bool,
}

/// What a set of DMA flags means for the capture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum DmaVerdict {
    /// Nothing wrong.
    Ok,
    /// A flag with no data lost: clear it and carry on.
    Benign,
    /// Words may have been lost: count it, carry on.
    Count,
    /// The stream failed: stop and restart the capture, count it.
    Fatal,
}

/// The verdict on `flags` of a stream in direct mode (`direct`) or FIFO mode.
pub const fn classify(flags: DmaFlags, direct: bool) -> DmaVerdict {
    if flags.teif || flags.dmeif {
        DmaVerdict::Fatal
    } else if flags.feif {
        if direct {
            DmaVerdict::Benign
        } else {
            DmaVerdict::Count
        }
    } else {
        DmaVerdict::Ok
    }
}

/// What the control loop gets from [`FrameBook::take`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Take {
    /// A frame completed since the last take: read this buffer (0 or 1), then call
    /// [`FrameBook::finish`] with the transfer count read after the read.
    Fresh {
        /// The buffer holding the newest frame.
        buffer: usize,
        /// The transfer count the frame was taken at.
        frame: u32,
    },
    /// No frame completed since the last take: keep the last line (counted as stale).
    Stale,
    /// The DMA and the DCMI disagree by more than one frame: the buffers no longer
    /// start at a frame's start; restart the capture (counted).
    OutOfStep,
}

/// Counters of the capture, for the log (reported as counts, never one line each).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FrameCounts {
    /// Frames handed to the loop and read whole.
    pub used: u32,
    /// Takes with no new frame (the loop ran faster than the camera).
    pub stale: u32,
    /// Frames completed and overwritten before any take (the loop ran slower).
    pub dropped: u32,
    /// Frames the DMA came back to while they were read (not used).
    pub torn: u32,
    /// Restarts because the DMA and the DCMI frame counts drifted apart.
    pub out_of_step: u32,
    /// FIFO errors counted by [`classify`] (FIFO mode).
    pub fifo_errors: u32,
    /// Fatal DMA errors (TEIF, DMEIF).
    pub dma_errors: u32,
    /// DCMI overruns (its FIFO full: data lost).
    pub dcmi_overruns: u32,
}

/// The bookkeeping of a double-buffered capture, fed with the DMA's transfer-complete
/// count and the DCMI's frame count (both wrapping, incremented by the interrupts).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FrameBook {
    taken: u32,
    /// The counters so far.
    pub counts: FrameCounts,
}

impl FrameBook {
    /// A book for a capture just (re)started: both counts at 0.
    pub const fn new() -> FrameBook {
        FrameBook {
            taken: 0,
            counts: FrameCounts {
                used: 0,
                stale: 0,
                dropped: 0,
                torn: 0,
                out_of_step: 0,
                fifo_errors: 0,
                dma_errors: 0,
                dcmi_overruns: 0,
            },
        }
    }

    /// The newest frame, given the DMA's transfer-complete count `transfers` and the
    /// DCMI's frame-end count `frames` since the capture started. They may differ by
    /// one (the frame-end and the last words' transfer are two events); more means
    /// the DMA's buffers are out of step with the frames.
    pub fn take(&mut self, transfers: u32, frames: u32) -> Take {
        let gap = transfers.wrapping_sub(frames);
        if gap > 1 && gap < u32::MAX {
            self.counts.out_of_step = self.counts.out_of_step.saturating_add(1);
            self.taken = 0;
            return Take::OutOfStep;
        }
        let new = transfers.wrapping_sub(self.taken);
        if new == 0 {
            self.counts.stale = self.counts.stale.saturating_add(1);
            return Take::Stale;
        }
        self.counts.dropped = self.counts.dropped.saturating_add(new - 1);
        self.taken = transfers;
        Take::Fresh {
            buffer: (transfers.wrapping_sub(1) % 2) as usize,
            frame: transfers,
        }
    }

    /// After reading the buffer of frame `frame`: `transfers` is the DMA's count read
    /// after the read. If another transfer completed meanwhile, the DMA has been
    /// writing the buffer that was read: torn, `false` (do not use the line).
    pub fn finish(&mut self, frame: u32, transfers: u32) -> bool {
        if transfers == frame {
            self.counts.used = self.counts.used.saturating_add(1);
            true
        } else {
            self.counts.torn = self.counts.torn.saturating_add(1);
            false
        }
    }

    /// Records the verdict on a DMA interrupt's flags.
    pub fn record(&mut self, verdict: DmaVerdict) {
        match verdict {
            DmaVerdict::Ok | DmaVerdict::Benign => {}
            DmaVerdict::Count => {
                self.counts.fifo_errors = self.counts.fifo_errors.saturating_add(1)
            }
            DmaVerdict::Fatal => self.counts.dma_errors = self.counts.dma_errors.saturating_add(1),
        }
    }

    /// Starts counting afresh after the capture was restarted (counters kept).
    pub fn restarted(&mut self) {
        self.taken = 0;
    }
}

/// The capture's timing arithmetic, for the choice of window (`CaptureConfig::LINE_BAND`).
///
/// The PO8030 at `mclk_hz` puts out one pixel byte per pixel clock; a sensor row of
/// the full array lasts `row_clocks` pixel clocks whatever the window; the DCMI and
/// the DMA must move `bytes` per frame. Returns the time the band's rows take to
/// pass (from the window's first row to its last) in µs.
pub const fn band_duration_us(sensor_rows: u32, row_clocks: u32, mclk_hz: u32) -> u64 {
    if mclk_hz == 0 {
        return 0;
    }
    sensor_rows as u64 * row_clocks as u64 * 1_000_000 / mclk_hz as u64
}

/// The DCMI's byte rate a capture of `bytes` per frame at `frames_per_s` needs, B/s.
pub const fn bytes_per_second(bytes: u32, frames_per_s: u32) -> u64 {
    bytes as u64 * frames_per_s as u64
}
