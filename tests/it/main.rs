//! The `afford` package's integration tests, built as one test binary
//! (`it`) with a module per area, so `cargo test` compiles and links them
//! once rather than once per file. Test names carry the module:
//! `cargo test --test it cli::` runs the command-line tests only.

mod campaign;
mod class_count;
mod cli;
mod common;
mod experiments;
mod fuzz;
mod online;
mod perceive;
mod relevance_rules;
mod three_class;
