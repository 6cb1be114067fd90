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
        /// Wall temperature in °C: held fixed (a thermostat), or the initial one with `thermal =
        /// "dynamic"`; absent = adiabatic (fixed only). Default absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        temperature: Option<f32>,
        /// Wall heat conductivity in W/(m·K), used with a temperature. Default 1.0.
        #[serde(default = "default_wall_conductivity")]
        heat_conductivity: f32,
        /// `fixed`: the temperature is held (a thermostat); `dynamic`: the solid has its own
        /// temperature, starting at `temperature` (Eq. 3.20, 4.8). Default "fixed".
        #[serde(default)]
        thermal: Thermal,
        /// Density of the solid in kg/m³ (dynamic only). Default 2500.0.
        #[serde(default = "default_solid_density")]
        density: f32,
        /// Specific heat capacity of the solid in J/(kg·K) (dynamic only). Default 840.0.
        #[serde(default = "default_solid_heat_capacity")]
        heat_capacity: f32,
        /// A texture of water film on the surface (ch. 4 Sec. 4.2.3, docs/phase.md). Default
        /// absent (untextured).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        texture: Option<TextureSettings>,
    },
    /// A solid box obstacle.
    Box {
        min: [f32; 3],
        max: [f32; 3],
        /// Wall temperature in °C: held fixed (a thermostat), or the initial one with `thermal =
        /// "dynamic"`; absent = adiabatic (fixed only). Default absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        temperature: Option<f32>,
        /// Wall heat conductivity in W/(m·K), used with a temperature. Default 1.0.
        #[serde(default = "default_wall_conductivity")]
        heat_conductivity: f32,
        /// `fixed`: the temperature is held (a thermostat); `dynamic`: the solid has its own
        /// temperature, starting at `temperature` (Eq. 3.20, 4.8). Default "fixed".
        #[serde(default)]
        thermal: Thermal,
        /// Density of the solid in kg/m³ (dynamic only). Default 2500.0.
        #[serde(default = "default_solid_density")]
        density: f32,
        /// Specific heat capacity of the solid in J/(kg·K) (dynamic only). Default 840.0.
        #[serde(default = "default_solid_heat_capacity")]
        heat_capacity: f32,
        /// A texture of water film on the surface (ch. 4 Sec. 4.2.3, docs/phase.md). Default
        /// absent (untextured).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        texture: Option<TextureSettings>,
    },
    /// A solid sphere obstacle.
    Sphere {
        center: [f32; 3],
        radius: f32,
        /// Wall temperature in °C: held fixed (a thermostat), or the initial one with `thermal =
        /// "dynamic"`; absent = adiabatic (fixed only). Default absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        temperature: Option<f32>,
        /// Wall heat conductivity in W/(m·K), used with a temperature. Default 1.0.
        #[serde(default = "default_wall_conductivity")]
        heat_conductivity: f32,
        /// `fixed`: the temperature is held (a thermostat); `dynamic`: the solid has its own
        /// temperature, starting at `temperature` (Eq. 3.20, 4.8). Default "fixed".
        #[serde(default)]
        thermal: Thermal,
        /// Density of the solid in kg/m³ (dynamic only). Default 2500.0.
        #[serde(default = "default_solid_density")]
        density: f32,
        /// Specific heat capacity of the solid in J/(kg·K) (dynamic only). Default 840.0.
        #[serde(default = "default_solid_heat_capacity")]
        heat_capacity: f32,
        /// A texture of water film on the surface (ch. 4 Sec. 4.2.3, docs/phase.md). Default
        /// absent (untextured).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        texture: Option<TextureSettings>,
    },
    /// A cup (the glass of Fig. 4.8): a hollow cylinder about +y with a bottom and an open
    /// top; fluid may fill its inside.
    Cup {
        /// Centre of the inner bottom (the floor the fluid rests on), m.
        bottom: [f32; 3],
        /// Inner radius, m.
        radius: f32,
        /// Inner height from the floor to the rim, m.
        height: f32,
        /// Thickness of the side wall and of the bottom, m: at least ⌈h/s⌉·s (the sampled
        /// boundary layers).
        wall: f32,
        /// Wall temperature in °C: held fixed (a thermostat), or the initial one with `thermal =
        /// "dynamic"`; absent = adiabatic (fixed only). Default absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        temperature: Option<f32>,
        /// Wall heat conductivity in W/(m·K), used with a temperature. Default 1.0.
        #[serde(default = "default_wall_conductivity")]
        heat_conductivity: f32,
        /// `fixed`: the temperature is held (a thermostat); `dynamic`: the solid has its own
        /// temperature, starting at `temperature` (Eq. 3.20, 4.8). Default "fixed".
        #[serde(default)]
        thermal: Thermal,
        /// Density of the solid in kg/m³ (dynamic only). Default 2500.0.
        #[serde(default = "default_solid_density")]
        density: f32,
        /// Specific heat capacity of the solid in J/(kg·K) (dynamic only). Default 840.0.
        #[serde(default = "default_solid_heat_capacity")]
        heat_capacity: f32,
        /// A texture of water film on the surface (ch. 4 Sec. 4.2.3, docs/phase.md). Default
        /// absent (untextured).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        texture: Option<TextureSettings>,
    },
}

/// 0 K in °C.
pub(crate) const ABSOLUTE_ZERO_C: f32 = -273.15;

fn default_wall_conductivity() -> f32 {
    1.0
}

/// Glass (design note §4 sketch: 2500 kg/m³, 840 J/(kg K)).
fn default_solid_density() -> f32 {
    2500.0
}

fn default_solid_heat_capacity() -> f32 {
    840.0
}

/// How a boundary's temperature behaves (design note §2.3).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Thermal {
    /// Held at `temperature` (a thermostat), or adiabatic without one: today's walls.
    #[default]
    Fixed,
    /// A solid with its own temperature T_k and heat capacity m_k C_k = ρ_s V_k C_s per
    /// boundary particle, exchanging with the fluid, other solids and the air.
    Dynamic,
    /// A name that is neither: refused by [`Boundary::validate`] at `boundaries.N.thermal`.
    /// (Read instead of refused at once: inside the internally tagged [`Boundary`] a serde
    /// error would point at the whole `[[boundaries]]` table, not at the field.)
    #[doc(hidden)]
    Unknown(String),
}

impl Thermal {
    const NAMES: &'static [&'static str] = &["fixed", "dynamic"];

    fn name(&self) -> &str {
        match self {
            Thermal::Fixed => "fixed",
            Thermal::Dynamic => "dynamic",
            Thermal::Unknown(s) => s,
        }
    }
}

impl Serialize for Thermal {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// By hand: a name is read as given (see [`Thermal::Unknown`]), a value of another type
/// names the valid values.
impl<'de> Deserialize<'de> for Thermal {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Names;
        impl serde::de::Visitor<'_> for Names {
            type Value = Thermal;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("one of `fixed`, `dynamic`")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Thermal, E> {
                Ok(match v {
                    "fixed" => Thermal::Fixed,
                    "dynamic" => Thermal::Dynamic,
                    _ => Thermal::Unknown(v.to_string()),
                })
            }
        }
        d.deserialize_str(Names)
    }
}

/// A boundary's heat properties ([`Boundary::thermal`]).
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryThermal {
    /// Fixed or initial temperature in °C; None = adiabatic (fixed walls only).
    pub temperature: Option<f32>,
    pub conductivity: f32,
    pub mode: Thermal,
    /// ρ_s in kg/m³ and C_s in J/(kg·K) (used when dynamic).
    pub density: f32,
    pub heat_capacity: f32,
}

/// The thermal fields of one boundary, borrowed for editing ([`Boundary::thermal_mut`]).
pub struct ThermalMut<'a> {
    pub temperature: &'a mut Option<f32>,
    pub conductivity: &'a mut f32,
    pub mode: &'a mut Thermal,
    pub density: &'a mut f32,
    pub heat_capacity: &'a mut f32,
}

impl BoundaryThermal {
    /// ρ_s C_s in J/(m³ K) when the temperature is dynamic, None for fixed walls.
    pub fn dynamic_capacity(&self) -> Option<f64> {
        (self.mode == Thermal::Dynamic).then_some(self.density as f64 * self.heat_capacity as f64)
    }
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
            }
            | Boundary::Cup {
                temperature,
                heat_conductivity,
                ..
            } => (*temperature, *heat_conductivity),
        }
    }

    /// The boundary's heat properties (fixed or dynamic temperature, design note §2.3).
    pub fn thermal(&self) -> BoundaryThermal {
        match self {
            Boundary::Container {
                temperature,
                heat_conductivity,
                thermal,
                density,
                heat_capacity,
                ..
            }
            | Boundary::Box {
                temperature,
                heat_conductivity,
                thermal,
                density,
                heat_capacity,
                ..
            }
            | Boundary::Sphere {
                temperature,
                heat_conductivity,
                thermal,
                density,
                heat_capacity,
                ..
            }
            | Boundary::Cup {
                temperature,
                heat_conductivity,
                thermal,
                density,
                heat_capacity,
                ..
            } => BoundaryThermal {
                temperature: *temperature,
                conductivity: *heat_conductivity,
                mode: thermal.clone(),
                density: *density,
                heat_capacity: *heat_capacity,
            },
        }
    }

    /// The thermal settings for an editor (the Boundaries panel): temperature, conductivity,
    /// fixed or dynamic, ρ_s, C_s.
    pub fn thermal_mut(&mut self) -> ThermalMut<'_> {
        match self {
            Boundary::Container {
                temperature,
                heat_conductivity,
                thermal,
                density,
                heat_capacity,
                ..
            }
            | Boundary::Box {
                temperature,
                heat_conductivity,
                thermal,
                density,
                heat_capacity,
                ..
            }
            | Boundary::Sphere {
                temperature,
                heat_conductivity,
                thermal,
                density,
                heat_capacity,
                ..
            }
            | Boundary::Cup {
                temperature,
                heat_conductivity,
                thermal,
                density,
                heat_capacity,
                ..
            } => ThermalMut {
                temperature,
                conductivity: heat_conductivity,
                mode: thermal,
                density,
                heat_capacity,
            },
        }
    }

    /// The kind's name as scene files spell it.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Boundary::Container { .. } => "container",
            Boundary::Box { .. } => "box",
            Boundary::Sphere { .. } => "sphere",
            Boundary::Cup { .. } => "cup",
        }
    }

    /// True when the boundary's temperature is dynamic.
    pub fn is_dynamic(&self) -> bool {
        self.thermal().mode == Thermal::Dynamic
    }

    /// Checks the boundary at `path` (`boundaries.0`).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        let (temperature, conductivity) = self.heat();
        let th = self.thermal();
        if let Thermal::Unknown(name) = &th.mode {
            let valid = Thermal::NAMES
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(" or ");
            return Err(Invalid::at(
                path,
                "thermal",
                format!("unknown variant `{name}`, expected {valid}"),
            ));
        }
        if th.mode == Thermal::Dynamic {
            if temperature.is_none() {
                return Err(Invalid::at(
                    path,
                    "temperature",
                    "is required with thermal = \"dynamic\" (the initial temperature in °C)",
                ));
            }
            if !positive(th.density) {
                return Err(Invalid::at(path, "density", "must be positive"));
            }
            if !positive(th.heat_capacity) {
                return Err(Invalid::at(path, "heat_capacity", "must be positive"));
            }
        }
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
            Boundary::Cup {
                radius,
                height,
                wall,
                ..
            } => {
                for (name, v) in [("radius", radius), ("height", height), ("wall", wall)] {
                    if !positive(*v) {
                        return Err(Invalid::at(path, name, "must be positive"));
                    }
                }
                Ok(())
            }
        }?;
        match self.texture() {
            Some(t) => t.validate(&format!("{path}.texture")),
            None => Ok(()),
        }
    }

    /// The water-film texture settings (ch. 4 Sec. 4.2.3); None = untextured.
    pub fn texture(&self) -> Option<&TextureSettings> {
        match self {
            Boundary::Container { texture, .. }
            | Boundary::Box { texture, .. }
            | Boundary::Sphere { texture, .. }
            | Boundary::Cup { texture, .. } => texture.as_ref(),
        }
    }

    /// The texture settings for editing (a scene's mask path resolved against its folder).
    pub fn texture_mut(&mut self) -> Option<&mut TextureSettings> {
        match self {
            Boundary::Container { texture, .. }
            | Boundary::Box { texture, .. }
            | Boundary::Sphere { texture, .. }
            | Boundary::Cup { texture, .. } => texture.as_mut(),
        }
    }

    /// The smallest wall thickness the boundary needs at spacing `s` with `layers` boundary
    /// layers, and the field it applies to (a cup's `wall`: at least `layers`·s thick, so that
    /// its sampled layers fit inside the solid).
    pub fn check_thickness(&self, path: &str, spacing: f64, layers: usize) -> Result<(), Invalid> {
        if let Boundary::Cup { wall, .. } = self {
            let need = layers as f64 * spacing;
            if (*wall as f64) < need * (1.0 - 1e-6) {
                return Err(Invalid::at(
                    path,
                    "wall",
                    format!(
                        "must be at least {layers} boundary layers thick ({layers} × particle \
                         spacing = {need} m)"
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// `boundaries.N.texture`: a water film held in texels on the boundary's surface (ch. 4
/// Sec. 4.2.3; design note §2.5): the atlas of `phase::atlas`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct TextureSettings {
    /// Edge of a texel in m; 0 = a sixth of the particle spacing (the thesis's ~6 texels per
    /// spacing). Default 0.0.
    pub texel_size: f32,
    /// δ_max, the thickest film a texel holds, in m: m^max_t = ρ_w A_t δ_max · mask. Default
    /// 0.0001.
    pub film_thickness: f32,
    /// A greyscale PNG (path relative to the scene file) scaling the film a texel may hold:
    /// white = 1, black = 0 (an "impregnated" logo stays clear, design note A34); stretched
    /// over each masked chart. Default absent (no mask).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mask: Option<String>,
    /// The mask lies on the charts whose outward normal is this direction ([0, 0, 1]: a
    /// mirror's front); elsewhere the mask is 1. Default absent (every chart).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mask_normal: Option<[f32; 3]>,
    /// r_P, the Poisson-disk radius of the particle seeds on the surface (Bridson), in m; 0 =
    /// the particle spacing. Default 0.0.
    pub seed_radius: f32,
}

impl Default for TextureSettings {
    fn default() -> Self {
        Self {
            texel_size: 0.0,
            film_thickness: 1e-4,
            mask: None,
            mask_normal: None,
            seed_radius: 0.0,
        }
    }
}

impl TextureSettings {
    /// Checks the table at `path` (`boundaries.0.texture`).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if self.texel_size < 0.0 {
            return Err(Invalid::at(
                path,
                "texel_size",
                "must not be negative (0 = auto)",
            ));
        }
        if !positive(self.film_thickness) {
            return Err(Invalid::at(path, "film_thickness", "must be positive"));
        }
        if self.seed_radius < 0.0 {
            return Err(Invalid::at(
                path,
                "seed_radius",
                "must not be negative (0 = auto)",
            ));
        }
        if let Some(n) = self.mask_normal {
            if n.iter().all(|c| *c == 0.0) {
                return Err(Invalid::at(
                    path,
                    "mask_normal",
                    "must not be the zero vector",
                ));
            }
        }
        if self.mask.as_deref() == Some("") {
            return Err(Invalid::at(path, "mask", "must name a PNG file"));
        }
        Ok(())
    }
}
