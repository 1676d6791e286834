//! The DMA flags' verdicts, the double-buffered capture's frame accounting, and the
//! band's arithmetic.

use epuck2::camera::capture::{
    DmaFlags, DmaVerdict, FrameBook, Take, band_duration_us, bytes_per_second, classify,
};
use epuck2::camera::po8030::CaptureConfig;

#[test]
fn feif_is_ignored_in_direct_mode_counted_in_fifo_mode_and_teif_dmeif_are_fatal() {
    let feif = DmaFlags {
        feif: true,
        ..DmaFlags::default()
    };
    assert_eq!(classify(feif, true), DmaVerdict::Benign);
    assert_eq!(classify(feif, false), DmaVerdict::Count);
    for direct in [true, false] {
        assert_eq!(classify(DmaFlags::default(), direct), DmaVerdict::Ok);
        let tc = DmaFlags {
            tcif: true,
            ..DmaFlags::default()
        };
        assert_eq!(classify(tc, direct), DmaVerdict::Ok);
        // GCtronic's two fatal flags, alone or with a FIFO error beside them.
        for (teif, dmeif) in [(true, false), (false, true), (true, true)] {
            let f = DmaFlags {
                teif,
                dmeif,
                feif: true,
                tcif: false,
            };
            assert_eq!(classify(f, direct), DmaVerdict::Fatal);
            assert_eq!(
                classify(DmaFlags { feif: false, ..f }, direct),
                DmaVerdict::Fatal
            );
        }
    }
    let mut book = FrameBook::new();
    book.record(DmaVerdict::Benign);
    book.record(DmaVerdict::Ok);
    book.record(DmaVerdict::Count);
    book.record(DmaVerdict::Fatal);
    book.record(DmaVerdict::Fatal);
    assert_eq!((book.counts.fifo_errors, book.counts.dma_errors), (1, 2));
}

#[test]
fn frames_alternate_between_the_buffers_and_a_take_without_a_new_one_is_stale() {
    let mut book = FrameBook::new();
    assert_eq!(book.take(0, 0), Take::Stale, "no frame yet");
    assert_eq!(
        book.take(1, 1),
        Take::Fresh {
            buffer: 0,
            frame: 1
        }
    );
    assert!(book.finish(1, 1));
    assert_eq!(book.take(1, 1), Take::Stale);
    // The DCMI's frame end comes before the last words' transfer: one apart is fine.
    assert_eq!(
        book.take(2, 1),
        Take::Fresh {
            buffer: 1,
            frame: 2
        }
    );
    assert!(book.finish(2, 2));
    assert_eq!(
        book.take(3, 4),
        Take::Fresh {
            buffer: 0,
            frame: 3
        }
    );
    assert!(book.finish(3, 3));
    assert_eq!(book.counts.used, 3);
    assert_eq!(book.counts.stale, 2);
    assert_eq!(book.counts.dropped, 0);
}

#[test]
fn frames_nobody_took_are_dropped_and_a_buffer_overwritten_while_read_is_torn() {
    let mut book = FrameBook::new();
    assert_eq!(
        book.take(1, 1),
        Take::Fresh {
            buffer: 0,
            frame: 1
        }
    );
    assert!(book.finish(1, 1));
    // Frames 2, 3, 4 completed before the next take: 2 and 3 were never read.
    assert_eq!(
        book.take(4, 4),
        Take::Fresh {
            buffer: 1,
            frame: 4
        }
    );
    assert_eq!(book.counts.dropped, 2);
    // Frame 5 completed while frame 4's buffer was read: the DMA is in it now.
    assert!(!book.finish(4, 5));
    assert_eq!(book.counts.torn, 1);
    assert_eq!(book.counts.used, 1);
}

#[test]
fn dma_and_dcmi_counts_more_than_one_apart_are_out_of_step_and_restart_the_book() {
    let mut book = FrameBook::new();
    assert!(matches!(book.take(3, 2), Take::Fresh { .. }), "one apart");
    assert_eq!(book.take(4, 2), Take::OutOfStep, "two apart");
    assert_eq!(book.take(2, 4), Take::OutOfStep, "two apart the other way");
    assert!(
        matches!(book.take(5, 6), Take::Fresh { .. }),
        "one apart the other way"
    );
    assert_eq!(book.counts.out_of_step, 2);
    // After a restart the counts start at 0 again: the first frame is fresh.
    book.restarted();
    assert_eq!(
        book.take(1, 1),
        Take::Fresh {
            buffer: 0,
            frame: 1
        }
    );
}

#[test]
fn the_counts_wrap_without_a_false_frame() {
    let mut book = FrameBook::new();
    let mut t = 0u32;
    for _ in 0..3 {
        t = t.wrapping_add(1);
        let _ = book.take(t, t);
    }
    // Near the wrap: a frame every take, across u32::MAX → 0.
    let mut book = FrameBook::new();
    let start = u32::MAX - 2;
    assert!(matches!(book.take(start, start), Take::Fresh { .. }));
    for k in 1..6u32 {
        let n = start.wrapping_add(k);
        match book.take(n, n) {
            Take::Fresh { buffer, frame } => {
                assert_eq!(frame, n);
                assert_eq!(buffer, (n.wrapping_sub(1) % 2) as usize);
                assert!(book.finish(frame, n));
            }
            other => panic!("{other:?} at {n}"),
        }
    }
    assert_eq!(
        book.counts.dropped,
        start - 1,
        "the first take skipped the frames before it"
    );
    assert_eq!(book.counts.stale, 0);
}

#[test]
fn the_line_band_moves_2560_bytes_a_frame_whichever_vertical_factor() {
    let band = CaptureConfig::LINE_BAND;
    assert_eq!(band.bytes(), 2560);
    // The earlier ×4/×1 band over 8 rows moved the same bytes.
    let old = CaptureConfig {
        y: 236,
        height: 8,
        subsample_y: epuck2::camera::po8030::Subsampling::X1,
        ..band
    };
    assert_eq!(old.bytes(), band.bytes());
    // 30 frames/s: 76.8 KB/s through the DCMI.
    assert_eq!(bytes_per_second(band.bytes() as u32, 30), 76_800);
    // 32 sensor rows of, say, 1,600 pixel clocks (two bytes of 800 columns with
    // blanking) at 21 MHz pass in 2.4 ms; 8 rows in 0.6 ms: both far below a
    // 33.3 ms period.
    assert_eq!(band_duration_us(32, 1_600, 21_000_000), 2_438);
    assert_eq!(band_duration_us(8, 1_600, 21_000_000), 609);
    assert_eq!(band_duration_us(8, 1_600, 0), 0);
}
