//! `boundaries`: the container and the solid obstacles.

use serde::{Deserialize, Serialize};

use super::{check_box, positive, Invalid};

/// A static boundary.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Boundary {
    /// The container: fluid stays inside the box `min`..`max`; `open_top` leaves the +y face open.
    Container {
        min: [f32; 3],
        max: [f32; 3],
        /// Leave the +y face open. Default false.
        #[serde(default)]
        open_top: bool,
        /// Fixed wall temperature in °C (a thermostat); absent = adiabatic. Default absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        temperature: Option<f32>,
        /// Wall heat conductivity in W/(m·K), used with a temperature. Default 1.0.
        #[serde(default = "default_wall_conductivity")]
        heat_conductivity: f32,
    },
    /// A solid box obstacle.
    Box {
        min: [f32; 3],
        max: [f32; 3],
        /// Fixed wall temperature in °C (a thermostat); absent = adiabatic. Default absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        temperature: Option<f32>,
        /// Wall heat conductivity in W/(m·K), used with a temperature. Default 1.0.
        #[serde(default = "default_wall_conductivity")]
        heat_conductivity: f32,
    },
    /// A solid sphere obstacle.
    Sphere {
        center: [f32; 3],
        radius: f32,
        /// Fixed wall temperature in °C (a thermostat); absent = adiabatic. Default absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        temperature: Option<f32>,
        /// Wall heat conductivity in W/(m·K), used with a temperature. Default 1.0.
        #[serde(default = "default_wall_conductivity")]
        heat_conductivity: f32,
    },
}

/// 0 K in °C.
pub(crate) const ABSOLUTE_ZERO_C: f32 = -273.15;

fn default_wall_conductivity() -> f32 {
    1.0
}

impl Boundary {
    /// Heat exchange with the fluid (Eq. 3.20, harmonic mean of the conductivities): the wall
    /// temperature (None = adiabatic) and conductivity.
    pub fn heat(&self) -> (Option<f32>, f32) {
        match self {
            Boundary::Container {
                temperature,
                heat_conductivity,
                ..
            }
            | Boundary::Box {
                temperature,
                heat_conductivity,
                ..
            }
            | Boundary::Sphere {
                temperature,
                heat_conductivity,
                ..
            } => (*temperature, *heat_conductivity),
        }
    }

    /// Checks the boundary at `path` (`boundaries.0`).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        let (temperature, conductivity) = self.heat();
        if temperature.is_some_and(|t| t < ABSOLUTE_ZERO_C) {
            return Err(Invalid::at(
                path,
                "temperature",
                "must not lie below absolute zero (-273.15 °C)",
            ));
        }
        if conductivity < 0.0 {
            return Err(Invalid::at(
                path,
                "heat_conductivity",
                "must not be negative",
            ));
        }
        match self {
            Boundary::Container { min, max, .. } | Boundary::Box { min, max, .. } => {
                check_box(min, max, path)
            }
            Boundary::Sphere { radius, .. } if !positive(*radius) => {
                Err(Invalid::at(path, "radius", "must be positive"))
            }
            Boundary::Sphere { .. } => Ok(()),
        }
    }
}
