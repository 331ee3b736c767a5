//! fcm: the command-line tool of the fcm model compiler.
//!
//! `fcm derive` prints a model's equations, `fcm emit` its generated Rust, `fcm eval` its
//! numbers at one state, `fcm simulate` runs [`fcm_sim`]'s experiments, `fcm identify`
//! estimates a model's parameters from a log ([`fcm_identify`]), `fcm sweep` and
//! `fcm montecarlo` run [`fcm_sim::study`]'s studies and `fcm errata` reports
//! [`fcm_paper`]'s findings, `fcm aim` the angles
//! that put the jet on a fire. The library half exists so that integration tests can call the
//! same renderers the binary uses.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod aim;
pub mod cli;
pub mod equations;
pub mod errata;
pub mod evaluate;
pub mod excite;
pub mod identify;
pub mod linearize;
pub mod simulate;
pub mod study;
