//! Command-line subcommands that live in the library so that tests can call them directly.

pub mod lut_cmd;
pub mod profile_cmd;
