//! Helpers shared by test binaries (`mod common;`).
pub mod flip;
