//! The one settings tree. A scene file is this tree written as TOML; `--set key.path=value`
//! and the egui panels edit the same tree, so every interactive session can be replayed headless.
//!
//! Every field has a default, written once in the `Default` impls and named in the field's doc
//! comment (`documented_defaults.rs` checks that the two agree); unknown keys are errors that
//! name the key and its position.

//!
//! One file per branch of the tree, each with the branch's types, defaults and checks:
//! `simulation` (with `materials`), `fluids`, `boundaries`, `render`, `feathers`, `air`, `phase`,
//! `output` (with `output.video` in `video`), `view` and `camera`. This module imports nothing from
//! the solver or the renderers (they read the settings, not the other way round): what a
//! value means to the renderer, such as the opacity curve a colour map brings, lives in the
//! renderer.

mod air;
mod boundaries;
mod camera;
#[cfg(test)]
mod documented_defaults;
mod error;
mod feathers;
mod finite;
mod fluids;
mod output;
mod overrides;
mod phase;
mod render;
mod simulation;
mod source;
#[cfg(test)]
mod tests;
mod video;
mod view;
mod warnings;

pub use air::{
    AirFaces, AirInletSettings, AirPressureSettings, AirSettings, BuoyancySettings, FaceKind,
    InletShapeSettings, FACE_NAMES, MAX_AIR_CELLS_PER_AXIS,
};
pub use boundaries::{Boundary, BoundaryThermal, TextureSettings, Thermal, ThermalMut};
pub use camera::CameraSettings;
pub use error::{SettingsError, SourcePos, Warning};
pub use feathers::{FeatherSettings, FluxKind, SeedPlane};
pub use fluids::{FieldInit, FluidBlock, Shape};
pub use output::{FramePattern, FrameRange, OutputSettings, DEFAULT_PATTERN};
pub use overrides::{apply_override, apply_overrides, parse_override};
pub use phase::PhaseSettings;
pub use render::{
    valid_opacity_curve, AirQuantity, AirRenderSettings, Quantity, RenderMode, RenderSettings,
    RigidRenderSettings, SurfaceSettings, VolumeDiagnostic, VolumeSettings, DEFAULT_OPACITY,
};
pub use simulation::{
    CentralGravity, DyeSource, Material, PressureSettings, SimulationSettings, Stirrer,
    TimeStepSettings,
};
pub use source::{check_file_size, load_camera_path_file, parse_settings, parse_with_spans};
pub use video::{VideoClock, VideoCodec, VideoSettings};
pub use view::{RecordFormat, ViewSettings};

use serde::{Deserialize, Serialize};

/// Root of the settings tree (= the contents of a scene file).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Scene name shown in lists and written to `run.json`; left empty, the scene file's stem.
    /// Default "".
    pub name: String,
    /// One-line description for `--list-scenes`. Default "".
    pub description: String,
    pub simulation: SimulationSettings,
    /// Fluid and solid materials, referenced by name from fluid blocks. Default
    /// [{ name = "water" }]: one material, water, with the defaults of every field.
    pub materials: Vec<Material>,
    /// Blocks of fluid sampled into particles at `simulation.particle_spacing`. Default [].
    pub fluids: Vec<FluidBlock>,
    /// Static boundaries (sampled into boundary particles by the solver). Default [].
    pub boundaries: Vec<Boundary>,
    pub render: RenderSettings,
    /// Stream feathers (dissertation ch. 6).
    pub feathers: FeatherSettings,
    /// The air phase (dissertation ch. 4): a grid of air temperature and water vapour.
    pub air: AirSettings,
    /// Evaporation and condensation (dissertation ch. 4, Sec. 4.4).
    pub phase: PhaseSettings,
    pub output: OutputSettings,
    pub camera: CameraSettings,
    /// The interactive window: pace of the simulation, vsync, panels.
    pub view: ViewSettings,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            name: String::new(),
            description: String::new(),
            simulation: SimulationSettings::default(),
            materials: vec![Material::default()],
            fluids: Vec::new(),
            boundaries: Vec::new(),
            render: RenderSettings::default(),
            feathers: FeatherSettings::default(),
            air: AirSettings::default(),
            phase: PhaseSettings::default(),
            output: OutputSettings::default(),
            camera: CameraSettings::default(),
            view: ViewSettings::default(),
        }
    }
}

/// A problem found after parsing: `path` is the dotted field path (`fluids.0.shape.radius`).
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    pub path: String,
    pub message: String,
}

impl Invalid {
    /// `message` about field `field` of the branch at `path` (`Invalid::at("fluids.0", "shape", …)`).
    fn at(path: &str, field: &str, message: impl Into<String>) -> Self {
        Self {
            path: format!("{path}.{field}"),
            message: message.into(),
        }
    }
}

/// Finite and above zero (false for NaN).
fn positive(v: f32) -> bool {
    v.is_finite() && v > 0.0
}

/// Most fluid particles a scene may sample (keeps a typo in the spacing from exhausting memory).
pub const MAX_PARTICLES: u64 = 20_000_000;

/// Most entries of each list in the tree (fluid blocks, boundaries, materials, opacity points):
/// far more than a scene needs, few enough that every check over them stays cheap.
pub const MAX_LIST_ENTRIES: usize = 256;

/// Largest scene or camera path file read, in bytes: a hand-written scene with every list at
/// its cap stays far below it, and a runaway file is refused before it is parsed.
pub const MAX_FILE_BYTES: u64 = 8 << 20;

/// Most camera keyframes (inline or in a camera path file).
pub const MAX_KEYFRAMES: usize = 10_000;

/// `len` entries of the list at `path` are at most `cap`.
fn check_count(path: &str, len: usize, cap: usize) -> Result<(), Invalid> {
    if len > cap {
        return Err(Invalid {
            path: path.to_string(),
            message: format!("has {len} entries, more than the {cap} sphlux allows"),
        });
    }
    Ok(())
}

impl Settings {
    /// Upper bound of the particles the fluid blocks sample into (lattice points of their
    /// bounding boxes), computed without sampling.
    pub fn lattice_points_estimate(&self) -> f64 {
        let s = self.simulation.particle_spacing as f64;
        self.fluids
            .iter()
            .map(|f| {
                let extent = match &f.shape {
                    Shape::Box { min, max } => [0, 1, 2].map(|k| (max[k] - min[k]) as f64),
                    Shape::Sphere { radius, .. } => [2.0 * *radius as f64; 3],
                };
                extent
                    .iter()
                    .map(|e| (e / s).max(0.0).floor())
                    .product::<f64>()
            })
            .sum()
    }

    /// Checks values that parse but make no sense. Returns the first problem.
    ///
    /// Each branch checks itself; the checks run in the order they had before the tree was
    /// split into branches (render's own fields, feathers, the surface, the volume's sampling,
    /// view, the volume's adaptive sampling), so a scene with several problems reports the same
    /// first one as before. `tests.rs` pins that order.
    ///
    /// Before them: the length of every list (cheap, so a runaway file is refused before any
    /// work that grows with it), then every float finite (`finite::check_finite`).
    pub fn validate(&self) -> Result<(), Invalid> {
        self.validate_counts()?;
        finite::check_finite(self, "")?;
        self.simulation.validate("simulation")?;
        for (i, m) in self.materials.iter().enumerate() {
            m.validate(&format!("materials.{i}"), &self.materials[..i])?;
        }
        for (i, f) in self.fluids.iter().enumerate() {
            f.validate(&format!("fluids.{i}"), &self.materials)?;
        }
        for (i, b) in self.boundaries.iter().enumerate() {
            b.validate(&format!("boundaries.{i}"))?;
            let s = self.simulation.particle_spacing as f64;
            let layers = (s * self.simulation.smoothing_ratio as f64 / s)
                .ceil()
                .max(1.0) as usize;
            b.check_thickness(&format!("boundaries.{i}"), s, layers)?;
        }
        self.validate_particle_count()?;
        self.render.validate("render")?;
        self.feathers.validate("feathers")?;
        self.render.surface.validate("render.surface")?;
        self.render.volume.validate("render.volume")?;
        self.view.validate("view")?;
        self.render.volume.validate_adaptive("render.volume")?;
        self.render.rigid.validate("render.rigid")?;
        self.output.validate("output")?;
        self.camera.validate("camera")?;
        self.air.validate("air", self)?;
        self.phase.validate("phase")
    }

    /// Every list of the tree within its cap.
    pub fn validate_counts(&self) -> Result<(), Invalid> {
        check_count("materials", self.materials.len(), MAX_LIST_ENTRIES)?;
        check_count("fluids", self.fluids.len(), MAX_LIST_ENTRIES)?;
        check_count("boundaries", self.boundaries.len(), MAX_LIST_ENTRIES)?;
        check_count("air.inlets", self.air.inlets.len(), MAX_LIST_ENTRIES)?;
        check_count(
            "render.volume.opacity",
            self.render.volume.opacity.len(),
            MAX_LIST_ENTRIES,
        )?;
        check_count(
            "camera.keyframes",
            self.camera.keyframes.len(),
            MAX_KEYFRAMES,
        )
    }

    /// The fluid blocks hold at most `MAX_PARTICLES` at the spacing (before sampling them).
    fn validate_particle_count(&self) -> Result<(), Invalid> {
        let estimate = self.lattice_points_estimate();
        if estimate > MAX_PARTICLES as f64 {
            return Err(Invalid::at(
                "simulation",
                "particle_spacing",
                format!(
                    "the fluid blocks would hold about {estimate:.3e} particles at this spacing, more than the \
                     {MAX_PARTICLES} sphlux allows: increase the spacing or shrink the blocks"
                ),
            ));
        }
        Ok(())
    }
}

fn check_box(min: &[f32; 3], max: &[f32; 3], path: &str) -> Result<(), Invalid> {
    if (0..3).any(|k| max[k] <= min[k]) {
        return Err(Invalid::at(
            path,
            "max",
            format!("max {max:?} must exceed min {min:?} in every axis"),
        ));
    }
    Ok(())
}
