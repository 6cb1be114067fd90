//! `fluids`: blocks of fluid, their shapes and their initial fields.

use serde::{Deserialize, Serialize};

use super::boundaries::ABSOLUTE_ZERO_C;
use super::simulation::Material;
use super::{check_box, positive, Invalid};

/// A block of fluid.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FluidBlock {
    /// Material name. Default "water".
    pub material: String,
    /// Region filled with particles. Default { kind = "box", min = [0, 0, 0], max = [1, 1, 1] }
    /// (the unit box).
    pub shape: Shape,
    /// Initial velocity in m/s. Default [0, 0, 0].
    pub velocity: [f32; 3],
    /// Initial concentration field. Default { kind = "constant", value = 0 }.
    pub concentration: FieldInit,
    /// Initial temperature field in °C. Default { kind = "constant", value = 20 }.
    pub temperature: FieldInit,
}

impl Default for FluidBlock {
    fn default() -> Self {
        Self {
            material: "water".into(),
            shape: Shape::default(),
            velocity: [0.0; 3],
            concentration: FieldInit::Constant { value: 0.0 },
            temperature: FieldInit::Constant { value: 20.0 },
        }
    }
}

/// A solid region: `{ kind = "box", min = [..], max = [..] }` or
/// `{ kind = "sphere", center = [..], radius = r }`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    Box { min: [f32; 3], max: [f32; 3] },
    Sphere { center: [f32; 3], radius: f32 },
}

impl Default for Shape {
    fn default() -> Self {
        Shape::Box {
            min: [0.0; 3],
            max: [1.0; 3],
        }
    }
}

/// An initial scalar field over a fluid block.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FieldInit {
    /// The same value everywhere.
    Constant { value: f32 },
    /// `start_value` at `start`, `end_value` at `end`, linear along start→end, clamped beyond.
    Linear {
        start: [f32; 3],
        end: [f32; 3],
        start_value: f32,
        end_value: f32,
    },
    /// A 3-D checker board of cubes with edge `cell`, alternating `low` and `high`.
    Checker {
        cell: f32,
        low: f32,
        high: f32,
        /// A corner of one of the cubes. Default [0, 0, 0].
        #[serde(default)]
        origin: [f32; 3],
    },
    /// `inner` at `center`, rising linearly to `outer` at distance `radius`, clamped beyond.
    Radial {
        center: [f32; 3],
        radius: f32,
        inner: f32,
        outer: f32,
    },
}

impl FieldInit {
    /// Value of the field at point `p`.
    pub fn eval(&self, p: [f32; 3]) -> f32 {
        let p = glam::Vec3::from(p);
        match self {
            FieldInit::Constant { value } => *value,
            FieldInit::Linear {
                start,
                end,
                start_value,
                end_value,
            } => {
                let a = glam::Vec3::from(*start);
                let d = glam::Vec3::from(*end) - a;
                let s =
                    ((p - a).dot(d) / d.length_squared().max(f32::MIN_POSITIVE)).clamp(0.0, 1.0);
                start_value + s * (end_value - start_value)
            }
            FieldInit::Checker {
                cell,
                low,
                high,
                origin,
            } => {
                let q = ((p - glam::Vec3::from(*origin)) / *cell).floor();
                let parity = (q.x as i64 + q.y as i64 + q.z as i64).rem_euclid(2);
                if parity == 0 {
                    *low
                } else {
                    *high
                }
            }
            FieldInit::Radial {
                center,
                radius,
                inner,
                outer,
            } => {
                let s = (p.distance(glam::Vec3::from(*center)) / radius).clamp(0.0, 1.0);
                inner + s * (outer - inner)
            }
        }
    }

    /// The lowest value the field takes.
    pub fn lowest(&self) -> f32 {
        match *self {
            FieldInit::Constant { value } => value,
            FieldInit::Linear {
                start_value,
                end_value,
                ..
            } => start_value.min(end_value),
            FieldInit::Checker { low, high, .. } => low.min(high),
            FieldInit::Radial { inner, outer, .. } => inner.min(outer),
        }
    }

    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        match self {
            FieldInit::Checker { cell, .. } if !positive(*cell) => {
                Err(Invalid::at(path, "cell", "must be positive"))
            }
            FieldInit::Radial { radius, .. } if !positive(*radius) => {
                Err(Invalid::at(path, "radius", "must be positive"))
            }
            FieldInit::Linear { start, end, .. } if start == end => {
                Err(Invalid::at(path, "end", "must differ from start"))
            }
            _ => Ok(()),
        }
    }
}

impl FluidBlock {
    /// Checks the block at `path` (`fluids.0`); its material must be one of `materials`.
    pub fn validate(&self, path: &str, materials: &[Material]) -> Result<(), Invalid> {
        if !materials.iter().any(|m| m.name == self.material) {
            let names: Vec<_> = materials.iter().map(|m| m.name.as_str()).collect();
            return Err(Invalid::at(
                path,
                "material",
                format!(
                    "unknown material \"{}\" (defined: {})",
                    self.material,
                    names.join(", ")
                ),
            ));
        }
        self.shape.validate(&format!("{path}.shape"))?;
        self.concentration
            .validate(&format!("{path}.concentration"))?;
        self.temperature.validate(&format!("{path}.temperature"))?;
        if self.temperature.lowest() < ABSOLUTE_ZERO_C {
            return Err(Invalid::at(
                path,
                "temperature",
                format!(
                    "reaches {} °C, below absolute zero (-273.15 °C)",
                    self.temperature.lowest()
                ),
            ));
        }
        Ok(())
    }
}

impl Shape {
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        match self {
            Shape::Box { min, max } => check_box(min, max, path),
            Shape::Sphere { radius, .. } => {
                if !positive(*radius) {
                    return Err(Invalid::at(path, "radius", "must be positive"));
                }
                Ok(())
            }
        }
    }
}
