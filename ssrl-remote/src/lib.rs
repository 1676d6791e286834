//! # ssrl-remote
//!
//! Talking to robots, emulated and real: the real firmware image in QEMU as the
//! brain of the `ssrl-arena` simulator's robot over its emulated UART ([`fil`],
//! firmware in the loop), and an experiment's lifetimes run on an e-puck2 over its
//! serial link or TCP, a person at the arena placing it and confirming the light it
//! reached ([`operator`]). Both speak `ssrl-link`'s protocol and write the same
//! `experiment.toml`, `trials.csv` and `summary.json` `ssrl-lab`'s `reproduce` does.
//!
//! **May depend on:** `ssrl-nostd`, `ssrl-link`, `ssrl-arena`, `ssrl-lab`, and the
//! processes and ports it drives (`qemu-system-arm`, `cargo` for the firmware build,
//! a serial port through the `serialport` crate). **May not depend on** `sim-host` (the command line) nor
//! on `clap`: options arrive as plain structs ([`fil::FilOptions`],
//! [`operator::PortOptions`]). Nothing in `ssrl-arena` or `ssrl-lab` may depend on it.
//!
//! The modules, lowest first (`operator` uses `fil`'s errors and helpers, never the
//! other way round):
//!
//! | module | what |
//! |---|---|
//! | [`fil`] | firmware in the loop: the real firmware in QEMU as the brain, the arena as its body |
//! | [`operator`] | a real robot's lifetimes over its serial link, the operator at a terminal |

pub mod fil;
pub mod operator;
