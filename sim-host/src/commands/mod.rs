//! The subcommands, one module each, and what they share: the experiment options
//! ([`experiment_args`]) and the run's worker threads and progress ([`workers`]).
//!
//! A subcommand module imports from the libraries and from the two shared modules,
//! never from another subcommand's.
//!
//! Every default output path is under `out/` of the working directory (one folder,
//! ignored by this repository's git): a command run in the checkout with its documented
//! arguments writes nothing beside the sources. `--out` puts it anywhere else.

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
