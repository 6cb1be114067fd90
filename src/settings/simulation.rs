//! The solver's branch of the tree: `simulation` (spacing, kernel, gravity, time step, PCISPH,
//! body forces, the dye inlet) and `materials`.

use serde::{Deserialize, Serialize};

use super::{positive, Invalid};

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSettings {
    /// Run the solver; false keeps the initial particles (static scenes). Default true.
    pub enabled: bool,
    /// Rest spacing of fluid particles in metres. Default 0.02.
    pub particle_spacing: f32,
    /// Smoothing length h as a multiple of the particle spacing. Default 2.0.
    pub smoothing_ratio: f32,
    /// Gravity in m/s². Default [0, -9.81, 0].
    pub gravity: [f32; 3],
    pub time_step: TimeStepSettings,
    pub pressure: PressureSettings,
    /// A softened point mass pulling every fluid particle towards `center`, in addition to
    /// `gravity`. Default absent (off).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub central_gravity: Option<CentralGravity>,
    /// A stirring body force swirling the fluid around an axis (a mixer). Default absent (off).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stirrer: Option<Stirrer>,
    /// A dye inlet: a sphere in which the concentration is held at a value. Default absent
    /// (off).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dye_source: Option<DyeSource>,
}

/// Central gravity of a softened (Plummer) point mass: every fluid particle at x accelerates by
/// a = −G (x − c) / (|x − c|² + ε²)^{3/2}, i.e. like −G r̂ / r² far from the centre c and
/// smoothly to zero at it (largest, 2G / (3√3 ε²), at r = ε/√2). A circular orbit of radius r
/// has the speed √(G r² / (r² + ε²)^{3/2}).
/// `simulation.central_gravity = { center = [x, y, z], strength = G, softening = ε }`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CentralGravity {
    /// Centre of attraction c in metres. Default [0, 0, 0].
    pub center: [f32; 3],
    /// G·M in m³/s² (the acceleration at 1 m far from the centre is G m/s²); negative values
    /// repel. Default 1.0.
    pub strength: f32,
    /// Softening length ε in metres (> 0). Default 0.05.
    pub softening: f32,
}

impl Default for CentralGravity {
    fn default() -> Self {
        Self {
            center: [0.0; 3],
            strength: 1.0,
            softening: 0.05,
        }
    }
}

/// A stirring body force (a mixer's paddle, as a force field): inside the infinite cylinder of
/// radius R around the line through `center` along `axis`, a fluid particle at distance q·R
/// from the axis accelerates tangentially by a = strength · 4q(1 − q) · t̂, where
/// t̂ = â × r⊥ / |r⊥| (counter-clockwise seen from the tip of `axis` for strength > 0). The
/// acceleration is zero on the axis and at the cylinder's wall and largest, `strength`, at
/// q = ½; outside the cylinder it is zero.
/// `simulation.stirrer = { center = [..], axis = [..], radius = R, strength = s }`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Stirrer {
    /// A point on the axis, in metres. Default [0, 0, 0].
    pub center: [f32; 3],
    /// Axis direction (normalised by the solver; must not be zero). Default [0, 1, 0].
    pub axis: [f32; 3],
    /// Radius R of the stirred cylinder in metres (> 0). Default 0.1.
    pub radius: f32,
    /// Largest tangential acceleration in m/s²; negative values stir the other way.
    /// Default 1.0.
    pub strength: f32,
}

impl Default for Stirrer {
    fn default() -> Self {
        Self {
            center: [0.0; 3],
            axis: [0.0, 1.0, 0.0],
            radius: 0.1,
            strength: 1.0,
        }
    }
}

/// A dye inlet: at the end of every time step the concentration of each fluid particle inside
/// the sphere (distance to `center` below `radius`) is set to `value`, so dye enters the fluid
/// that flows through it. No particles are spawned: the source only dyes the fluid already
/// there (e.g. stirred past it).
/// `simulation.dye_source = { center = [..], radius = r, value = c }`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DyeSource {
    /// Centre of the sphere in metres. Default [0, 0, 0].
    pub center: [f32; 3],
    /// Radius in metres (> 0). Default 0.05.
    pub radius: f32,
    /// Concentration held inside. Default 1.0.
    pub value: f32,
}

impl Default for DyeSource {
    fn default() -> Self {
        Self {
            center: [0.0; 3],
            radius: 0.05,
            value: 1.0,
        }
    }
}

/// The PCISPH pressure solve (Solenthaler & Pajarola 2009).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PressureSettings {
    /// Stop iterating when the average density error is below this fraction of ρ0. Default 0.01.
    pub eta: f32,
    /// Fewest iterations per step. Default 3.
    pub min_iterations: u32,
    /// Most iterations per step. Default 50.
    pub max_iterations: u32,
    /// Largest compression (fraction of ρ0) a step may end with; above it the following time
    /// steps are halved until it is met (adaptive time stepping after Ihmsen et al. 2010).
    /// Default 0.04.
    pub max_density_error: f32,
}

impl Default for PressureSettings {
    fn default() -> Self {
        Self {
            eta: 0.01,
            min_iterations: 3,
            max_iterations: 50,
            max_density_error: 0.04,
        }
    }
}

impl Default for SimulationSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            particle_spacing: 0.02,
            smoothing_ratio: 2.0,
            gravity: [0.0, -9.81, 0.0],
            time_step: TimeStepSettings::default(),
            pressure: PressureSettings::default(),
            central_gravity: None,
            stirrer: None,
            dye_source: None,
        }
    }
}

/// Limits of the adaptive time step (CFL conditions, Eq. 2.13).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct TimeStepSettings {
    /// Smallest time step in seconds. Default 1e-5.
    pub min: f32,
    /// Largest time step in seconds. Default 4e-3.
    pub max: f32,
    /// Velocity CFL number λv. Default 0.4.
    pub cfl_velocity: f32,
    /// Acceleration CFL number λa. Default 0.25.
    pub cfl_acceleration: f32,
}

impl Default for TimeStepSettings {
    fn default() -> Self {
        Self {
            min: 1e-5,
            max: 4e-3,
            cfl_velocity: 0.4,
            cfl_acceleration: 0.25,
        }
    }
}

/// Material parameters (ch. 3). Defaults are water at 20 °C.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    /// Name referenced by `fluids[].material`. Default "water".
    pub name: String,
    /// Rest density ρ0 in kg/m³. Default 1000.
    pub rest_density: f32,
    /// Artificial kinematic viscosity ν in m²/s (Eq. 3.15), acting between approaching
    /// particles and scaled so that a shear flow on the rest lattice feels exactly ν
    /// (`sim::setup::viscosity_factor`). Default 6.5e-4 (smaller values let a resting tank at
    /// 4 ms steps slosh; it is what the unscaled 2(d+2) form gave at 2e-3).
    pub viscosity: f32,
    /// Surface tension coefficient γ (Akinci 2013, Eq. 3.16). Default 0.0728.
    pub surface_tension: f32,
    /// Adhesion coefficient β towards boundaries (Akinci 2013). Default 0.
    pub adhesion: f32,
    /// Concentration diffusivity D in m²/s (Eq. 3.19). Default 1e-4 (exaggerated for visibility).
    pub diffusivity: f32,
    /// Heat conductivity k in W/(m·K) (Eq. 3.20). Default 0.6.
    pub heat_conductivity: f32,
    /// Specific heat capacity c_p in J/(kg·K). Default 4186.
    pub heat_capacity: f32,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            name: "water".into(),
            rest_density: 1000.0,
            viscosity: 6.5e-4,
            surface_tension: 0.0728,
            adhesion: 0.0,
            diffusivity: 1e-4,
            heat_conductivity: 0.6,
            heat_capacity: 4186.0,
        }
    }
}

impl SimulationSettings {
    /// Checks the solver's settings at `path` (`simulation`).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !positive(self.particle_spacing) {
            return Err(Invalid::at(
                path,
                "particle_spacing",
                "must be a positive number of metres",
            ));
        }
        if !(self.smoothing_ratio >= 1.0 && self.smoothing_ratio <= 4.0) {
            return Err(Invalid::at(path, "smoothing_ratio", "must lie in [1, 4]"));
        }
        if let Some(g) = &self.central_gravity {
            g.validate(&format!("{path}.central_gravity"))?;
        }
        if let Some(st) = &self.stirrer {
            st.validate(&format!("{path}.stirrer"))?;
        }
        if let Some(d) = &self.dye_source {
            d.validate(&format!("{path}.dye_source"))?;
        }
        self.time_step.validate(&format!("{path}.time_step"))?;
        self.pressure.validate(&format!("{path}.pressure"))
    }
}

impl CentralGravity {
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !positive(self.softening) {
            return Err(Invalid::at(
                path,
                "softening",
                "must be a positive number of metres",
            ));
        }
        Ok(())
    }
}

impl Stirrer {
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        let len2: f32 = self.axis.iter().map(|a| a * a).sum();
        if !positive(len2) {
            return Err(Invalid::at(path, "axis", "must be a non-zero direction"));
        }
        if !positive(self.radius) {
            return Err(Invalid::at(
                path,
                "radius",
                "must be a positive number of metres",
            ));
        }
        Ok(())
    }
}

impl DyeSource {
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !positive(self.radius) {
            return Err(Invalid::at(
                path,
                "radius",
                "must be a positive number of metres",
            ));
        }
        Ok(())
    }
}

impl TimeStepSettings {
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !(self.min > 0.0 && self.max >= self.min) {
            return Err(Invalid::at(
                path,
                "max",
                "time step limits need 0 < min <= max",
            ));
        }
        // Eq. 2.13; above 1 is allowed (a deliberate blow-up) but warned about.
        for (field, v) in [
            ("cfl_velocity", self.cfl_velocity),
            ("cfl_acceleration", self.cfl_acceleration),
        ] {
            if v <= 0.0 {
                return Err(Invalid::at(path, field, "must be positive"));
            }
        }
        Ok(())
    }
}

impl PressureSettings {
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !(positive(self.eta) && self.eta < 1.0) {
            return Err(Invalid::at(path, "eta", "must lie in (0, 1)"));
        }
        if self.min_iterations < 1
            || self.max_iterations < self.min_iterations
            || self.max_iterations > 1000
        {
            return Err(Invalid::at(
                path,
                "max_iterations",
                "needs 1 <= min_iterations <= max_iterations <= 1000",
            ));
        }
        if !(positive(self.max_density_error) && self.max_density_error < 1.0) {
            return Err(Invalid::at(path, "max_density_error", "must lie in (0, 1)"));
        }
        Ok(())
    }
}

impl Material {
    /// Checks the entry of `materials` at `path`; `earlier` are the entries before it in the
    /// list (names must be unique).
    pub fn validate(&self, path: &str, earlier: &[Material]) -> Result<(), Invalid> {
        if self.name.is_empty() {
            return Err(Invalid::at(path, "name", "must not be empty"));
        }
        if earlier.iter().any(|o| o.name == self.name) {
            return Err(Invalid::at(
                path,
                "name",
                format!("material \"{}\" is defined twice", self.name),
            ));
        }
        for (field, v) in [
            ("rest_density", self.rest_density),
            ("heat_capacity", self.heat_capacity),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Invalid::at(path, field, "must be positive"));
            }
        }
        for (field, v) in [
            ("viscosity", self.viscosity),
            ("surface_tension", self.surface_tension),
            ("adhesion", self.adhesion),
            ("diffusivity", self.diffusivity),
            ("heat_conductivity", self.heat_conductivity),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Invalid::at(path, field, "must not be negative"));
            }
        }
        Ok(())
    }
}
