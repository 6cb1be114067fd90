//! `air`: the air phase of ch. 4 (an Eulerian grid over the SPH domain carrying air
//! temperature and water vapour, Sec. 4.1.1 and 4.2.2) and its inlets. `crate::air::setup`
//! turns this branch into the grid, its parameters and its initial state.

use serde::de::{self, Deserializer, IntoDeserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};

use super::boundaries::ABSOLUTE_ZERO_C;
use super::{positive, Invalid, Settings, Warning};

/// Most cells along any axis of the air grid (`cells`, or a `cell_size` over the domain).
pub const MAX_AIR_CELLS_PER_AXIS: u32 = 256;

/// The air phase.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct AirSettings {
    /// Simulate the air (one air step per SPH step, Alg. 4.1 lines 7–11). Default false.
    pub enabled: bool,
    /// Edge length Δx of an air cell in metres, rounded to a whole multiple k ≥ 2 of the
    /// support radius h (with a warning when it is not one); absent = from `cells`.
    /// Default absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cell_size: Option<f32>,
    /// Without `cell_size`: most cells along the domain's longest axis; Δx is the smallest
    /// whole multiple k ≥ 2 of h that keeps to it (4 to 256). Default 64.
    pub cells: u32,
    /// Initial air temperature, and the ambient temperature T_amb of the buoyancy (Eq. 4.3),
    /// in °C. Default 20.
    pub temperature: f32,
    /// Initial relative humidity in [0, 1] (converted to the vapour density ρ_c with Eq. 4.4
    /// and 4.5); also the ambient vapour density of Eq. 4.3. Default 0.5.
    pub relative_humidity: f32,
    /// Air density ρ_air in kg/m³ (the pressure's scale, a cell's heat capacity). Default 1.204.
    pub density: f32,
    /// Specific heat capacity of air C_air in J/(kg·K). Default 1005.
    pub heat_capacity: f32,
    /// Heat conductivity of air κ_air in W/(m·K) (heat exchange with particles, Sec. 4.3.1).
    /// Default 0.0257.
    pub heat_conductivity: f32,
    /// Thermal diffusivity of the air in m²/s (Alg. 4.1 line 10); absent = κ_air / (ρ_air
    /// C_air), 2.12e-5 at the defaults. Default absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heat_diffusivity: Option<f32>,
    /// Diffusivity of water vapour in air D_v in m²/s (Alg. 4.1 line 10). Default 2.5e-5.
    pub vapour_diffusivity: f32,
    pub buoyancy: BuoyancySettings,
    /// Vorticity confinement ε (Fedkiw et al. 2001: f = ε Δx (N × ω)); 0 turns it off.
    /// Default 0.2.
    pub vorticity: f32,
    pub pressure: AirPressureSettings,
    /// The six faces of the domain: "closed" (a wall) or "open" (p = 0 outside, air flows in
    /// and out), all six at once (`boundary = "open"`) or per face in a table whose missing
    /// faces are closed (`boundary = { max_y = "open" }`). Default { min_x = "closed",
    /// max_x = "closed", min_y = "closed", max_y = "closed", min_z = "closed", max_z = "closed" }.
    pub boundary: AirFaces,
    /// Air inlets (`[[air.inlets]]`): boxes or discs that blow air of a given temperature and
    /// humidity into the grid. Default [].
    pub inlets: Vec<AirInletSettings>,
}

impl Default for AirSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            cell_size: None,
            cells: 64,
            temperature: 20.0,
            relative_humidity: 0.5,
            density: 1.204,
            heat_capacity: 1005.0,
            heat_conductivity: 0.0257,
            heat_diffusivity: None,
            vapour_diffusivity: 2.5e-5,
            buoyancy: BuoyancySettings::default(),
            vorticity: 0.2,
            pressure: AirPressureSettings::default(),
            boundary: AirFaces::all(FaceKind::Closed),
            inlets: Vec::new(),
        }
    }
}

/// Buoyancy of the air, Eq. 4.3 in its corrected form (design note A2):
/// a = α (ρ_c − ρ_amb) ĝ − β (T_c − T_amb) ĝ, ĝ the unit direction of gravity.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct BuoyancySettings {
    /// α in m/s² per kg/m³: vapour above ambient sinks for α > 0 (physically water vapour is
    /// lighter than air, α < 0). Default 0.
    pub alpha: f32,
    /// β in m/(s²·K): warm air rises for β > 0; absent = |g| / T_amb in kelvin (Boussinesq,
    /// 0.0335 at 20 °C). Default absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beta: Option<f32>,
}

impl Default for BuoyancySettings {
    fn default() -> Self {
        Self {
            alpha: 0.0,
            beta: None,
        }
    }
}

/// The pressure projection (∇·u = 0) by conjugate gradients.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct AirPressureSettings {
    /// Stop when the relative residual ‖r‖ / ‖b‖ is below this. Default 1e-5.
    pub tolerance: f32,
    /// Most CG iterations per step (1 to 10000). Default 200.
    pub max_iterations: u32,
}

impl Default for AirPressureSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-5,
            max_iterations: 200,
        }
    }
}

/// How one face of the air domain behaves.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum FaceKind {
    /// A wall: no flow through it, no flux of heat or vapour.
    #[default]
    Closed,
    /// Open to the outside: air, heat and vapour may flow in and out.
    Open,
}

/// The six faces of the air domain, as `crate::air::DomainFace` orders them. Written as a
/// table; read from one word for all six or a table of faces (missing ones closed).
#[derive(Serialize, Clone, Copy, Debug, PartialEq, Eq)]
pub struct AirFaces {
    pub min_x: FaceKind,
    pub max_x: FaceKind,
    pub min_y: FaceKind,
    pub max_y: FaceKind,
    pub min_z: FaceKind,
    pub max_z: FaceKind,
}

/// The faces' names in the order of [`AirFaces::as_array`].
pub const FACE_NAMES: [&str; 6] = ["min_x", "max_x", "min_y", "max_y", "min_z", "max_z"];

impl AirFaces {
    pub fn all(kind: FaceKind) -> Self {
        Self {
            min_x: kind,
            max_x: kind,
            min_y: kind,
            max_y: kind,
            min_z: kind,
            max_z: kind,
        }
    }
    /// In the order min_x, max_x, min_y, max_y, min_z, max_z.
    pub fn as_array(&self) -> [FaceKind; 6] {
        [
            self.min_x, self.max_x, self.min_y, self.max_y, self.min_z, self.max_z,
        ]
    }
    /// The face named `name` (one of [`FACE_NAMES`]).
    pub fn get_mut(&mut self, name: &str) -> Option<&mut FaceKind> {
        Some(match name {
            "min_x" => &mut self.min_x,
            "max_x" => &mut self.max_x,
            "min_y" => &mut self.min_y,
            "max_y" => &mut self.max_y,
            "min_z" => &mut self.min_z,
            "max_z" => &mut self.max_z,
            _ => return None,
        })
    }
}

impl<'de> Deserialize<'de> for AirFaces {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Faces;
        impl<'de> Visitor<'de> for Faces {
            type Value = AirFaces;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "`closed`, `open` or a table of faces (min_x, max_x, min_y, max_y, min_z, \
                     max_z), each `closed` or `open`",
                )
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<AirFaces, E> {
                let kind = FaceKind::deserialize(s.into_deserializer())?;
                Ok(AirFaces::all(kind))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<AirFaces, A::Error> {
                let mut faces = AirFaces::all(FaceKind::Closed);
                while let Some(key) = map.next_key::<String>()? {
                    let Some(slot) = faces.get_mut(&key) else {
                        return Err(de::Error::unknown_field(&key, &FACE_NAMES));
                    };
                    *slot = map.next_value()?;
                }
                Ok(faces)
            }
        }
        d.deserialize_any(Faces)
    }
}

/// An air inlet: the air cells whose centres it holds blow `velocity` into the grid and hold
/// `temperature` and `relative_humidity` every step (Fig. 4.6–4.8, design note A31).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AirInletSettings {
    /// Where: `{ kind = "box", min, max }` or `{ kind = "disc", center, normal, radius }`
    /// (a disc one air cell thick).
    pub shape: InletShapeSettings,
    /// Velocity of the air blown in, m/s. Default [0, 0, 0].
    #[serde(default)]
    pub velocity: [f32; 3],
    /// Temperature of the air blown in, °C; absent = `air.temperature`. Default absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<f32>,
    /// Relative humidity of the air blown in, in [0, 1] (at its temperature); absent =
    /// `air.relative_humidity`. Default absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_humidity: Option<f32>,
}

/// The region of an air inlet.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum InletShapeSettings {
    /// An axis-aligned box, metres.
    Box { min: [f32; 3], max: [f32; 3] },
    /// A disc one air cell thick around `center`, perpendicular to `normal`, metres.
    Disc {
        #[serde(alias = "centre")]
        center: [f32; 3],
        normal: [f32; 3],
        radius: f32,
    },
}

impl InletShapeSettings {
    /// The inlet's bounding box (a disc's as if it were a sphere of its radius).
    pub fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        match self {
            InletShapeSettings::Box { min, max } => (*min, *max),
            InletShapeSettings::Disc { center, radius, .. } => {
                (center.map(|c| c - radius), center.map(|c| c + radius))
            }
        }
    }
}

/// The bounds of the scene's fluid blocks and boundaries (as `scene::scene_bounds`, which the
/// settings cannot import: they are a leaf of the module tree); the unit box when it has none.
fn scene_bounds(settings: &Settings) -> (glam::DVec3, glam::DVec3) {
    use glam::{DVec3, Vec3};
    let boxes = settings
        .fluids
        .iter()
        .map(|f| match &f.shape {
            super::Shape::Box { min, max } => (*min, *max),
            super::Shape::Sphere { center, radius } => {
                (center.map(|c| c - radius), center.map(|c| c + radius))
            }
        })
        .chain(settings.boundaries.iter().map(|b| match b {
            super::Boundary::Container { min, max, .. } | super::Boundary::Box { min, max, .. } => {
                (*min, *max)
            }
            super::Boundary::Sphere { center, radius, .. } => {
                (center.map(|c| c - radius), center.map(|c| c + radius))
            }
            super::Boundary::Cup {
                bottom,
                radius,
                height,
                wall,
                ..
            } => {
                let r = radius + wall;
                (
                    [bottom[0] - r, bottom[1] - wall, bottom[2] - r],
                    [bottom[0] + r, bottom[1] + height, bottom[2] + r],
                )
            }
        }));
    let (lo, hi) = boxes.fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), (a, b)| (lo.min(Vec3::from(a)), hi.max(Vec3::from(b))),
    );
    if !lo.is_finite() {
        return (DVec3::ZERO, DVec3::ONE);
    }
    (lo.as_dvec3(), hi.as_dvec3())
}

/// The support radius h of the settings (what the air's cell size is a multiple of).
fn support_radius(settings: &Settings) -> f64 {
    settings.simulation.particle_spacing as f64 * settings.simulation.smoothing_ratio as f64
}

fn check_temperature(path: &str, field: &str, t: f32) -> Result<(), Invalid> {
    if t < ABSOLUTE_ZERO_C {
        return Err(Invalid::at(
            path,
            field,
            "must not lie below absolute zero (-273.15 °C)",
        ));
    }
    Ok(())
}

fn check_humidity(path: &str, field: &str, rh: f32) -> Result<(), Invalid> {
    if !(0.0..=1.0).contains(&rh) {
        return Err(Invalid::at(
            path,
            field,
            "must lie in [0, 1] (a relative humidity, 1 = saturated)",
        ));
    }
    Ok(())
}

impl AirSettings {
    /// Checks the air at `path` (`air`) within `settings` (its spacing, h and scene bounds).
    /// Values are checked always; the grid against the scene (cell size against h) only while
    /// the air is enabled.
    pub fn validate(&self, path: &str, settings: &Settings) -> Result<(), Invalid> {
        if let Some(dx) = self.cell_size {
            if !positive(dx) {
                return Err(Invalid::at(
                    path,
                    "cell_size",
                    "must be a positive number of metres",
                ));
            }
        }
        if !(4..=MAX_AIR_CELLS_PER_AXIS).contains(&self.cells) {
            return Err(Invalid::at(
                path,
                "cells",
                format!("must lie in 4..={MAX_AIR_CELLS_PER_AXIS}"),
            ));
        }
        check_temperature(path, "temperature", self.temperature)?;
        check_humidity(path, "relative_humidity", self.relative_humidity)?;
        for (field, v) in [
            ("density", self.density),
            ("heat_capacity", self.heat_capacity),
        ] {
            if !positive(v) {
                return Err(Invalid::at(path, field, "must be positive"));
            }
        }
        for (field, v) in [
            ("heat_conductivity", self.heat_conductivity),
            ("heat_diffusivity", self.heat_diffusivity.unwrap_or(0.0)),
            ("vapour_diffusivity", self.vapour_diffusivity),
            ("vorticity", self.vorticity),
        ] {
            if v < 0.0 {
                return Err(Invalid::at(path, field, "must not be negative"));
            }
        }
        let p = &self.pressure;
        if !(positive(p.tolerance) && p.tolerance < 1.0) {
            return Err(Invalid::at(
                &format!("{path}.pressure"),
                "tolerance",
                "must lie in (0, 1)",
            ));
        }
        if !(1..=10_000).contains(&p.max_iterations) {
            return Err(Invalid::at(
                &format!("{path}.pressure"),
                "max_iterations",
                "must lie in 1..=10000",
            ));
        }
        for (i, inlet) in self.inlets.iter().enumerate() {
            inlet.validate(&format!("{path}.inlets.{i}"))?;
        }
        if self.enabled {
            self.validate_against_scene(path, settings)?;
        }
        Ok(())
    }

    /// The cell size against h and the grid's size. The solver's domain holds the scene's
    /// bounds and a margin of at least 2h around them (`sim::setup::SolverParams`), so a grid
    /// too large over those bounds is too large over the domain. What needs the exact domain
    /// (an inlet outside it, the exact cell count) `air::setup::AirSetup` checks, naming the
    /// field as here: the settings do not compute the solver's domain.
    fn validate_against_scene(&self, path: &str, settings: &Settings) -> Result<(), Invalid> {
        let h = support_radius(settings);
        if let Some(dx) = self.cell_size {
            if (dx as f64) < 2.0 * h * (1.0 - 1e-6) {
                return Err(Invalid::at(
                    path,
                    "cell_size",
                    format!(
                        "{dx} m is less than 2h = {:.4} m (the air cells must be at least twice \
                         the support radius, Sec. 4.2.2)",
                        2.0 * h
                    ),
                ));
            }
            let (lo, hi) = scene_bounds(settings);
            let (lo, hi) = (lo - 2.0 * h, hi + 2.0 * h);
            let dx = (dx as f64 / h).round().max(2.0) * h;
            let n = ((hi - lo) / dx - 1e-9).ceil().max_element();
            if n > MAX_AIR_CELLS_PER_AXIS as f64 {
                return Err(Invalid::at(
                    path,
                    "cell_size",
                    format!(
                        "gives at least {n} cells along the domain's longest axis, more than \
                         the {MAX_AIR_CELLS_PER_AXIS} sphlux allows"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Valid but probably not what was meant: a cell size that is not a whole multiple of h
    /// (it is rounded), temperatures outside the range Magnus's formula is fitted to.
    pub fn warnings(&self, settings: &Settings, out: &mut Vec<Warning>) {
        if !self.enabled {
            return;
        }
        if let Some(dx) = self.cell_size {
            let h = support_radius(settings);
            let k = (dx as f64 / h).round().max(2.0);
            if (dx as f64 - k * h).abs() > 1e-4 * h {
                out.push(Warning::new(
                    "air.cell_size",
                    format!(
                        "{dx} m is not a whole multiple of h = {h:.4} m: the air grid uses \
                         {k} h = {:.4} m",
                        k * h
                    ),
                ));
            }
        }
        let temperatures = std::iter::once(("air.temperature".to_string(), self.temperature))
            .chain(self.inlets.iter().enumerate().filter_map(|(i, inlet)| {
                inlet
                    .temperature
                    .map(|t| (format!("air.inlets.{i}.temperature"), t))
            }));
        for (field, t) in temperatures {
            if !(-45.0..=60.0).contains(&t) {
                out.push(Warning::new(
                    field,
                    format!(
                        "{t} °C lies outside −45…60 °C, where Magnus's formula (Eq. 4.5) is \
                         fitted: the saturation pressure there is off by percents (2.5 % at \
                         100 °C)"
                    ),
                ));
            }
        }
    }

    /// Whether going from `old` to `new` needs the air rebuilt (a restart of the scene): the
    /// grid's size, its faces, the number of inlets or the air's heat capacity and
    /// conductivity (ρ_air, C_air, κ_air) change. Other edits (temperatures,
    /// humidities, coefficients, an inlet's shape or velocity) apply to the running air.
    pub fn needs_restart(old: &AirSettings, new: &AirSettings) -> bool {
        old.enabled != new.enabled
            || old.cell_size != new.cell_size
            || old.cells != new.cells
            || old.boundary != new.boundary
            || old.inlets.len() != new.inlets.len()
            // A cell's heat capacity ρ_air C_air Δx³ and the transfer coefficient are built
            // into the heat coupling (Eq. 4.7–4.9): a change starts the exchange afresh.
            || old.density != new.density
            || old.heat_capacity != new.heat_capacity
            || old.heat_conductivity != new.heat_conductivity
    }
}

impl AirInletSettings {
    /// Checks the inlet at `path` (`air.inlets.0`).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        let shape = format!("{path}.shape");
        match &self.shape {
            InletShapeSettings::Box { min, max } => super::check_box(min, max, &shape)?,
            InletShapeSettings::Disc { normal, radius, .. } => {
                if !positive(*radius) {
                    return Err(Invalid::at(
                        &shape,
                        "radius",
                        "must be a positive number of metres",
                    ));
                }
                if normal.iter().all(|&c| c == 0.0) {
                    return Err(Invalid::at(&shape, "normal", "must be a non-zero vector"));
                }
            }
        }
        if let Some(t) = self.temperature {
            check_temperature(path, "temperature", t)?;
        }
        if let Some(rh) = self.relative_humidity {
            check_humidity(path, "relative_humidity", rh)?;
        }
        Ok(())
    }
}
