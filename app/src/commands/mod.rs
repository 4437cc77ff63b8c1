//! The subcommands of `spgcrack`, each with its arguments and its `run`. What
//! they share: [`args`].

pub mod args;
pub mod bench;
pub mod bench_subcycling;
pub mod resume;
pub mod run;
pub mod scenarios;
pub mod shape_functions;
pub mod shot;
pub mod study;
