//! `textlog::LogLines`: a robot's log lines and its frames on one line. Every frame
//! of every reply kind, interleaved with arbitrary log lines (each ended by a NUL, as
//! the e-puck2 writes them) and read in arbitrary pieces, reaches the decoder intact
//! and in order, and every line reaches the sink; arbitrary bytes never panic.

mod common;

use std::io::Read;

use common::{encoded, replies};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use ssrl_link::frame::ReplyDecoder;
use ssrl_link::paper::Paper;
use ssrl_link::textlog::{LogLines, is_log_line};

fn config(cases: u32, seed: u64) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A reader handing out `data` in pieces of the given sizes (cycled).
struct Pieces {
    data: Vec<u8>,
    at: usize,
    sizes: Vec<usize>,
    turn: usize,
}

impl Read for Pieces {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let size = self.sizes[self.turn % self.sizes.len()].max(1);
        self.turn += 1;
        let n = size.min(buf.len()).min(self.data.len() - self.at);
        buf[..n].copy_from_slice(&self.data[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

/// Reads everything through `LogLines`; returns the frame bytes and the lines.
fn split(data: Vec<u8>, sizes: Vec<usize>) -> (Vec<u8>, Vec<String>) {
    let mut lines = Vec::new();
    let mut frames = Vec::new();
    {
        let reader = Pieces {
            data,
            at: 0,
            sizes,
            turn: 0,
        };
        let mut link = LogLines::new(reader, |l: &str| lines.push(l.to_string()));
        let mut buf = [0u8; 64];
        loop {
            match link.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => frames.extend_from_slice(&buf[..n]),
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
                Err(e) => panic!("{e}"),
            }
        }
    }
    (frames, lines)
}

#[test]
fn no_frame_is_a_log_line() {
    for (i, reply) in replies().iter().enumerate() {
        let wire = encoded(i as u16, reply);
        assert!(!is_log_line(&wire[..wire.len() - 1]), "{reply:?}");
    }
}

proptest! {
    #![proptest_config(config(256, 0x7e57_1065))]

    #[test]
    fn frames_and_lines_come_apart(
        picks in proptest::collection::vec((0usize..1000, proptest::option::of("[ -~]{1,80}")), 1..40),
        sizes in proptest::collection::vec(1usize..40, 1..6),
    ) {
        let all = replies();
        let mut wire = Vec::new();
        let mut sent_frames = Vec::new();
        let mut sent_lines = Vec::new();
        for (k, (pick, line)) in picks.iter().enumerate() {
            if let Some(line) = line {
                wire.extend_from_slice(line.as_bytes());
                wire.extend_from_slice(b"\r\n\0");
                sent_lines.push(line.trim_end_matches(['\r', '\n']).to_string());
            }
            let reply = all[pick % all.len()];
            wire.extend_from_slice(&encoded(k as u16, &reply));
            sent_frames.push((k as u16, reply));
        }
        let (frames, lines) = split(wire, sizes);
        let got: Vec<_> = ReplyDecoder::<Paper>::new()
            .frames(&frames)
            .map(|f| f.map(|f| (f.seq, f.message)))
            .collect::<Result<_, _>>()
            .expect("every frame intact");
        prop_assert_eq!(got, sent_frames);
        prop_assert_eq!(lines, sent_lines);
    }

    #[test]
    fn arbitrary_bytes_never_panic(
        data in proptest::collection::vec(any::<u8>(), 0..2000),
        sizes in proptest::collection::vec(1usize..300, 1..4),
    ) {
        let (frames, _) = split(data.clone(), sizes);
        // Nothing is invented: what passes on is at most what came in.
        prop_assert!(frames.len() <= data.len());
    }
}
