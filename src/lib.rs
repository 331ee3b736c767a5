//! fcm: the command-line tool of the fcm model compiler (and, later, the simulator).
//!
//! `fcm derive` prints a model's equations, `fcm emit` its generated Rust, `fcm eval` its
//! numbers at one state. The library half exists so that integration tests can call the
//! same renderers the binary uses.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod atomic;
pub mod cli;
pub mod equations;
pub mod errata;
pub mod evaluate;
pub mod sim;
