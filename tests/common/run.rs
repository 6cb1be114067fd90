//! Running the binary from tests, and the scenes several test binaries share.

use std::process::Command;

/// The sphlux binary, headless whatever the test machine has (no display variables).
pub fn sphlux() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sphlux"));
    c.env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY");
    c
}

/// A dam break that blows up after a few steps: CFL numbers far beyond stability, a 50 ms step
/// cap and PCISPH held to 3 iterations (the adaptive step would otherwise halve the steps until
/// the run survives).
pub const EXPLODING_SCENE: &str = r#"
[simulation]
particle_spacing = 0.02
time_step = { max = 0.05, cfl_velocity = 20.0, cfl_acceleration = 20.0 }
pressure = { min_iterations = 3, max_iterations = 3, max_density_error = 0.99 }
[[fluids]]
shape = { kind = "box", min = [0, 0, 0], max = [0.2, 0.4, 0.2] }
[[boundaries]]
kind = "container"
min = [0, 0, 0]
max = [0.8, 0.5, 0.2]
open_top = true
"#;
