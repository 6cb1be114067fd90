//! Helpers shared by test binaries (`mod common;`); each binary uses only some of them.
#[allow(dead_code)]
pub mod flip;
#[allow(dead_code)]
pub mod run;
