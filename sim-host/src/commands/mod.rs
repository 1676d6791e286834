//! The subcommands, one module each, and what they share: the experiment options
//! ([`experiment_args`]) and the run's worker threads and progress ([`workers`]).
//!
//! A subcommand module imports from the libraries and from the two shared modules,
//! never from another subcommand's.

pub(crate) mod calibrate;
pub(crate) mod diagnose;
pub(crate) mod experiment_args;
pub(crate) mod fil;
pub(crate) mod operator;
pub(crate) mod reproduce;
pub(crate) mod snapshot;
pub(crate) mod sweep;
pub(crate) mod trajectory;
pub(crate) mod workers;
