//! The one settings tree. A scene file is this tree written as TOML; `--set key.path=value`
//! and the egui panels edit the same tree, so every interactive session can be replayed headless.
//!
//! Every field has a default (documented on the field and in `README.md`); unknown keys are
//! errors that name the key and its position.

mod error;
mod overrides;
mod source;
#[cfg(test)]
mod tests;

pub use error::{SettingsError, SourcePos};
pub use overrides::{apply_override, apply_overrides, parse_override};
pub use source::{load_camera_path_file, parse_settings, parse_with_spans};

use serde::{Deserialize, Serialize};

/// Root of the settings tree (= the contents of a scene file).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Scene name shown in lists and written to `run.json`. Default: file stem.
    pub name: String,
    /// One-line description for `--list-scenes`.
    pub description: String,
    pub simulation: SimulationSettings,
    /// Fluid and solid materials, referenced by name from fluid blocks.
    pub materials: Vec<Material>,
    /// Blocks of fluid sampled into particles at `simulation.particle_spacing`.
    pub fluids: Vec<FluidBlock>,
    /// Static boundaries (sampled into boundary particles by the solver).
    pub boundaries: Vec<Boundary>,
    pub render: RenderSettings,
    /// Stream feathers (dissertation ch. 6).
    pub feathers: FeatherSettings,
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
            output: OutputSettings::default(),
            camera: CameraSettings::default(),
            view: ViewSettings::default(),
        }
    }
}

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

/// A block of fluid.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FluidBlock {
    /// Material name. Default "water".
    pub material: String,
    /// Region filled with particles. Default: unit box.
    pub shape: Shape,
    /// Initial velocity in m/s. Default [0, 0, 0].
    pub velocity: [f32; 3],
    /// Initial concentration field. Default constant 0.
    pub concentration: FieldInit,
    /// Initial temperature field in °C. Default constant 20.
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
}

/// A static boundary.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Boundary {
    /// The container: fluid stays inside the box `min`..`max`; `open_top` leaves the +y face open.
    Container {
        min: [f32; 3],
        max: [f32; 3],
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
}

/// What the frame shows.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RenderMode {
    /// Particles as lit sphere impostors.
    Particles,
    /// Emission–absorption volume ray casting of `color_by` sampled from the particles
    /// (dissertation ch. 5; settings under `render.volume`).
    Volume,
    /// The fluid's iso-surface, ray cast through the same perspective grid with a larger
    /// support radius (Sec. 5.6; settings under `render.surface`), lit.
    Surface,
    /// The volume seen through a translucent iso-surface ("volume + surface").
    #[serde(alias = "volume + surface")]
    VolumeSurface,
}

impl RenderMode {
    /// Drawn by the ray caster (not the particle impostors).
    pub fn ray_cast(self) -> bool {
        self != RenderMode::Particles
    }

    pub fn shows_volume(self) -> bool {
        matches!(self, RenderMode::Volume | RenderMode::VolumeSurface)
    }

    pub fn shows_surface(self) -> bool {
        matches!(self, RenderMode::Surface | RenderMode::VolumeSurface)
    }
}

/// Stream feathers (dissertation ch. 6): streamlines of a concentration flux traced from a
/// planar grid of seeds, drawn as tubes with arrows and feather barbs.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FeatherSettings {
    /// Draw them. Default false.
    pub enabled: bool,
    /// The flux the lines follow: "advective", "diffusive_mean", "diffusive_max",
    /// "unified_mean" (the total flux, Eq. 6.8) or "unified_max" (Eq. 6.9–6.11). Default
    /// "unified_mean".
    pub flux: crate::feathers::decompose::FluxKind,
    pub seeds: SeedPlane,
    /// Integration time of each line in seconds. Default 1.
    pub duration: f32,
    /// RK4 time step in seconds. Default 0.0075 (the thesis's Table 6.1).
    pub step: f32,
    /// v_d^max: bound of the mean diffusive velocity and speed of the maximum-velocity
    /// decomposition, m/s. Default 0.05.
    pub max_diffusive_speed: f32,
    /// Barbs grow where 1 − |ĵ_t · ĵ_d| (or the advective counterpart) exceeds ε ∈ [0, 1].
    /// Default 0.1.
    pub epsilon: f32,
    /// Tube radius in metres at concentration 1. Default 0.004.
    pub tube_radius: f32,
    /// Scale of the arrows along the tubes and of the barbs. Default 1.
    pub arrow_scale: f32,
    pub barb_scale: f32,
    /// Colour the tubes by the dominant flux (red advection, blue diffusion). Default true.
    pub color_by_flux: bool,
}

/// A planar grid of seed points: `resolution` points over a `size` rectangle centred on
/// `center`, perpendicular to `normal`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SeedPlane {
    /// Default [0, 0.1, 0].
    pub center: [f32; 3],
    /// Default [0, 0, 1].
    pub normal: [f32; 3],
    /// Width and height in metres. Default [0.2, 0.2].
    pub size: [f32; 2],
    /// Seeds along width and height, 1 to 256 each. Default [16, 16].
    pub resolution: [u32; 2],
}

impl Default for SeedPlane {
    fn default() -> Self {
        Self {
            center: [0.0, 0.1, 0.0],
            normal: [0.0, 0.0, 1.0],
            size: [0.2, 0.2],
            resolution: [16, 16],
        }
    }
}

impl Default for FeatherSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            flux: crate::feathers::decompose::FluxKind::UnifiedMean,
            seeds: SeedPlane::default(),
            duration: 1.0,
            step: 0.0075,
            max_diffusive_speed: 0.05,
            epsilon: 0.1,
            tube_radius: 0.004,
            arrow_scale: 1.0,
            barb_scale: 1.0,
            color_by_flux: true,
        }
    }
}

/// Iso-surface ray casting (modes "surface" and "volume_surface"): the surface where
/// φ(x) = Σ V_j W(x − x_j, h_s), normalised so that the fluid's interior is about 1, equals
/// `iso`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SurfaceSettings {
    /// Support radius h_s of the surface field as a multiple of the volume's (larger = smoother
    /// surface, more particle–cell pairs): 1 to 4. Default 1.5.
    pub support_scale: f32,
    /// Iso value of the normalised field, in (0, 1). Default 0.5.
    pub iso: f32,
    /// Surface colour (sRGB, 0..1). Default [0.72, 0.8, 0.88].
    pub color: [f32; 3],
    /// Opacity of the surface in mode "volume_surface" (the volume shows through the rest);
    /// mode "surface" draws it opaque. Default 0.3.
    pub opacity: f32,
}

impl Default for SurfaceSettings {
    fn default() -> Self {
        Self {
            support_scale: 1.5,
            iso: 0.5,
            color: [0.72, 0.8, 0.88],
            opacity: 0.3,
        }
    }
}

/// The particle quantity mapped through the colour map.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    Concentration,
    Temperature,
    Speed,
    Material,
    /// The solver's SPH density ρ in kg/m³ (Eq. 3.3); a still scene shows 1000.
    Density,
}

impl Quantity {
    pub const ALL: [Quantity; 5] = [
        Quantity::Concentration,
        Quantity::Temperature,
        Quantity::Speed,
        Quantity::Material,
        Quantity::Density,
    ];
    /// Index used by the shaders (`quantity` in particles.wgsl).
    pub fn index(self) -> u32 {
        self as u32
    }
    pub fn label(self) -> &'static str {
        match self {
            Quantity::Concentration => "concentration",
            Quantity::Temperature => "temperature",
            Quantity::Speed => "speed",
            Quantity::Material => "material",
            Quantity::Density => "density",
        }
    }
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSettings {
    /// Render mode. Default "particles".
    pub mode: RenderMode,
    /// Quantity shown through the colour map. Default "concentration".
    pub color_by: Quantity,
    /// Colour map name (see `assets/transfer_functions/`) or a path to a colour map file.
    /// Default "viridis".
    pub colormap: String,
    /// Value range mapped onto the colour map; `[0, 0]` means: the range of the initial data.
    /// Default [0, 0].
    pub range: [f32; 2],
    /// Impostor radius as a multiple of half the particle spacing. Default 1.0.
    pub particle_scale: f32,
    /// Background colour (sRGB, 0..1). Default [0.08, 0.09, 0.11].
    pub background: [f32; 3],
    /// Direction towards the light in view space (x right, y up, z towards the viewer).
    /// Default [0.4, 0.6, 0.7].
    pub light_direction: [f32; 3],
    /// Ambient light fraction. Default 0.25.
    pub ambient: f32,
    /// Specular highlight strength. Default 0.3.
    pub specular: f32,
    /// Draw the outlines of the boundaries. Default true.
    pub show_boundaries: bool,
    /// Outline colour (sRGB, 0..1). Default [0.45, 0.5, 0.55].
    pub boundary_color: [f32; 3],
    /// Volume ray casting (modes "volume" and "volume_surface").
    pub volume: VolumeSettings,
    /// Iso-surface ray casting (modes "surface" and "volume_surface").
    pub surface: SurfaceSettings,
}

/// Volume ray casting (dissertation ch. 5). The transfer function is the colour map (radiance)
/// with an opacity curve (absorption).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct VolumeSettings {
    /// Absorption per metre where the opacity curve is 1. Default 40.
    pub absorption: f32,
    /// Opacity curve: [value, opacity] points over the colour-map range mapped to [0, 1],
    /// opacities in [0, 1], linearly interpolated. Empty (the default): the colour map's own
    /// curve where its file has one (e.g. the `bands` preset), else [[0, 0.15], [1, 1]].
    pub opacity: Vec<[f32; 2]>,
    /// Ray bundle size D_xy in pixels (one GPU workgroup per bundle): 4, 8 or 16. Default 8.
    pub bundle: u32,
    /// Samples per cell along the ray, D_z: 2 to 32. Default 16.
    pub samples_per_cell: u32,
    /// Depth samples per pixel width along the ray (1 = the depth step matches the lateral
    /// pixel size). Default 1.
    pub sampling_rate: f32,
    /// Most depth cells M_z of the perspective grid (memory: M_x · M_y · M_z · 4 bytes).
    /// Default 256.
    pub max_depth_cells: u32,
    /// Screen-space error tolerance E_I of adaptive sampling (Sec. 5.3); 0 = off (full rate).
    /// With `relax` = 0 no pixel differs from the full-rate image by more than this. Default 0.
    pub error_tolerance: f32,
    /// E_relax in [0, 1]: how much of the lateral variation the error estimate leaves out
    /// (Sec. 5.4.1); 0 = strict bound, 1 = the thesis's setting. Default 0.
    pub relax: f32,
    /// Render cells as super-pixels where the bound allows (Sec. 5.4.2). Default true.
    pub super_pixels: bool,
    /// Greedy choice of sampling levels per ray bundle (Sec. 5.3.4); false = every cell at
    /// its own l_max, which can exceed E_I. Default true.
    pub greedy: bool,
    /// Surface detection (Sec. 5.3.2): samples that some ray of a bundle may find outside the
    /// fluid get bounds that allow empty space (so E_I holds at the surface too), and cells
    /// with surface particles stay at full rate unless `adapt_surface_cells`. false = the
    /// thesis's "surface detection off": every cell treated as bulk (can exceed E_I).
    /// Default true.
    pub surface_detection: bool,
    /// Let cells with surface particles adapt too (beyond the thesis, which holds them at
    /// level 0): a coverage test over each bundle's footprint decides which of their samples
    /// may be empty, and those keep the empty-space bounds, so the bound stays strict.
    /// Default true.
    pub adapt_surface_cells: bool,
    /// Merge consecutive cells sampled at coarser levels (Sec. 5.5.2): a merged cell keeps
    /// D_z samples and reads each of its particles once. Changes no pixel (only how often
    /// particles are read). Default true.
    pub merge_cells: bool,
    /// "cells" draws each cell in the colour of how it was sampled, as in Fig. 5.3: grey full
    /// rate, green fewer samples along the ray, yellow super-pixel; "error" the error heat map
    /// against the full-rate image (costs a full-rate frame more). Default "none".
    pub diagnostic: VolumeDiagnostic,
}

/// The opacity curve where neither the settings nor the colour map give one.
pub const DEFAULT_OPACITY: [[f32; 2]; 2] = [[0.0, 0.15], [1.0, 1.0]];

/// Whether `pts` is a usable opacity curve: at least one point, finite, values increasing,
/// opacities in [0, 1].
pub fn valid_opacity_curve(pts: &[[f32; 2]]) -> bool {
    !pts.is_empty()
        && pts
            .iter()
            .all(|p| p[0].is_finite() && p[1].is_finite() && (0.0..=1.0).contains(&p[1]))
        && pts.windows(2).all(|w| w[1][0] >= w[0][0])
}

/// Opacity at `q` in [0, 1] on the curve `pts` (sorted by value; constant beyond the ends).
pub fn opacity_at(pts: &[[f32; 2]], q: f32) -> f32 {
    let Some(first) = pts.first() else {
        return 1.0;
    };
    if q <= first[0] {
        return first[1];
    }
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if q <= b[0] {
            let f = if b[0] > a[0] {
                (q - a[0]) / (b[0] - a[0])
            } else {
                1.0
            };
            return a[1] + f * (b[1] - a[1]);
        }
    }
    pts[pts.len() - 1][1]
}

/// Diagnostic views of the volume renderer.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum VolumeDiagnostic {
    None,
    Cells,
    /// The error heat map against the full-rate image of the same frame (rendered too):
    /// |I − I_full| / E_I from black through red and yellow to white at E_I, magenta above.
    Error,
}

impl Default for VolumeSettings {
    fn default() -> Self {
        Self {
            absorption: 40.0,
            opacity: Vec::new(),
            bundle: 8,
            samples_per_cell: 16,
            sampling_rate: 1.0,
            max_depth_cells: 256,
            error_tolerance: 0.0,
            relax: 0.0,
            super_pixels: true,
            greedy: true,
            surface_detection: true,
            merge_cells: true,
            adapt_surface_cells: true,
            diagnostic: VolumeDiagnostic::None,
        }
    }
}

impl VolumeSettings {
    /// The opacity curve in effect with colour map `map` (see `opacity`).
    pub fn opacity_curve<'a>(
        &'a self,
        map: &'a crate::render::colormap::ColorMap,
    ) -> &'a [[f32; 2]] {
        if !self.opacity.is_empty() {
            &self.opacity
        } else if !map.opacity.is_empty() {
            &map.opacity
        } else {
            &DEFAULT_OPACITY
        }
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            mode: RenderMode::Particles,
            color_by: Quantity::Concentration,
            colormap: "viridis".into(),
            range: [0.0, 0.0],
            particle_scale: 1.0,
            background: [0.08, 0.09, 0.11],
            light_direction: [0.4, 0.6, 0.7],
            ambient: 0.25,
            specular: 0.3,
            show_boundaries: true,
            boundary_color: [0.45, 0.5, 0.55],
            volume: VolumeSettings::default(),
            surface: SurfaceSettings::default(),
        }
    }
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSettings {
    /// Number of frames rendered headless; 0 means: the camera path's duration × fps.
    /// Default 0.
    pub frames: u32,
    /// Frames per second of simulated and camera time. Default 30.
    pub fps: f32,
    /// Image width in pixels. Default 960.
    pub width: u32,
    /// Image height in pixels. Default 540.
    pub height: u32,
    /// Output directory for headless frames. Default "out".
    pub dir: String,
    /// Where to write the particle state of every rendered frame as VTK files
    /// (`particles_NNNNN.vtk`, ParaView opens them); empty = no export. Default "".
    pub export_dir: String,
}

impl Default for OutputSettings {
    fn default() -> Self {
        Self {
            frames: 0,
            fps: 30.0,
            width: 960,
            height: 540,
            dir: "out".into(),
            export_dir: String::new(),
        }
    }
}

/// The interactive window (and headless `--ui` frames, which draw its panels). The solver runs
/// decoupled from drawing: each drawn frame records at most `steps_per_frame` solver steps
/// towards a target time that moves at `speed` × wall-clock time, in whole output frames
/// (1/`output.fps`), so the states it shows are the ones headless output renders.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ViewSettings {
    /// Simulation starts running (false: paused until play). Default true.
    pub playing: bool,
    /// Most solver steps recorded per drawn frame. Default 4.
    pub steps_per_frame: u32,
    /// Target simulation speed: scene seconds per wall-clock second; 0 = as fast as
    /// `steps_per_frame` allows. Default 1.
    pub speed: f32,
    /// Wait for the display's vertical sync. Default true.
    pub vsync: bool,
    /// Show the panels (F1 toggles). Default true.
    pub panels: bool,
    /// Follow the camera keyframes while playing (false: the mouse steers). Default false.
    pub follow_path: bool,
    /// Where screenshots, recordings and saved scenes go. Default "captures".
    pub capture_dir: String,
    /// Recording format: "png" (a numbered sequence) or "mp4" (needs ffmpeg). Default "png".
    pub record: RecordFormat,
    /// The window renders the scene at this fraction of its size and scales it up (panels
    /// stay sharp): for slow GPUs. Below 1 screenshots are the scaled image, not the headless
    /// frame. Default 1.
    pub render_scale: f32,
}

/// How the window records.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum RecordFormat {
    #[default]
    Png,
    Mp4,
}

impl Default for ViewSettings {
    fn default() -> Self {
        Self {
            playing: true,
            steps_per_frame: 4,
            speed: 1.0,
            vsync: true,
            panels: true,
            follow_path: false,
            capture_dir: "captures".into(),
            record: RecordFormat::Png,
            render_scale: 1.0,
        }
    }
}

/// The camera path: a file (`file = "camera_paths/flyby.toml"`, relative to the scene file or
/// a built-in path), or inline `[camera.orbit]` or `[[camera.keyframes]]`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSettings {
    /// Camera path file; overrides `orbit` and `keyframes`. Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Orbit shorthand. Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orbit: Option<crate::camera::Orbit>,
    /// Keyframes. Default: none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub keyframes: Vec<crate::camera::Keyframe>,
}

/// A problem found after parsing: `path` is the dotted field path (`fluids.0.shape.radius`).
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    pub path: String,
    pub message: String,
}

/// Finite and above zero (false for NaN).
fn positive(v: f32) -> bool {
    v.is_finite() && v > 0.0
}

fn finite3(v: &[f32; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Most fluid particles a scene may sample (keeps a typo in the spacing from exhausting memory).
pub const MAX_PARTICLES: u64 = 20_000_000;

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
    pub fn validate(&self) -> Result<(), Invalid> {
        let bad = |path: String, message: String| Err(Invalid { path, message });
        let s = &self.simulation;
        if !(s.particle_spacing.is_finite() && s.particle_spacing > 0.0) {
            return bad(
                "simulation.particle_spacing".into(),
                "must be a positive number of metres".into(),
            );
        }
        if !(s.smoothing_ratio >= 1.0 && s.smoothing_ratio <= 4.0) {
            return bad(
                "simulation.smoothing_ratio".into(),
                "must lie in [1, 4]".into(),
            );
        }
        if !finite3(&s.gravity) {
            return bad("simulation.gravity".into(), "must be finite".into());
        }
        if let Some(g) = &s.central_gravity {
            let path = "simulation.central_gravity";
            if !finite3(&g.center) {
                return bad(format!("{path}.center"), "must be finite".into());
            }
            if !g.strength.is_finite() {
                return bad(format!("{path}.strength"), "must be finite".into());
            }
            if !positive(g.softening) {
                return bad(
                    format!("{path}.softening"),
                    "must be a positive number of metres".into(),
                );
            }
        }
        if let Some(st) = &s.stirrer {
            let path = "simulation.stirrer";
            if !finite3(&st.center) {
                return bad(format!("{path}.center"), "must be finite".into());
            }
            let len2: f32 = st.axis.iter().map(|a| a * a).sum();
            if !finite3(&st.axis) || !positive(len2) {
                return bad(
                    format!("{path}.axis"),
                    "must be a finite, non-zero direction".into(),
                );
            }
            if !positive(st.radius) {
                return bad(
                    format!("{path}.radius"),
                    "must be a positive number of metres".into(),
                );
            }
            if !st.strength.is_finite() {
                return bad(format!("{path}.strength"), "must be finite".into());
            }
        }
        if let Some(d) = &s.dye_source {
            let path = "simulation.dye_source";
            if !finite3(&d.center) {
                return bad(format!("{path}.center"), "must be finite".into());
            }
            if !positive(d.radius) {
                return bad(
                    format!("{path}.radius"),
                    "must be a positive number of metres".into(),
                );
            }
            if !d.value.is_finite() {
                return bad(format!("{path}.value"), "must be finite".into());
            }
        }
        let ts = &s.time_step;
        if !(ts.min > 0.0 && ts.max >= ts.min) {
            return bad(
                "simulation.time_step.max".into(),
                "time step limits need 0 < min <= max".into(),
            );
        }
        let p = &s.pressure;
        if !(positive(p.eta) && p.eta < 1.0) {
            return bad(
                "simulation.pressure.eta".into(),
                "must lie in (0, 1)".into(),
            );
        }
        if p.min_iterations < 1 || p.max_iterations < p.min_iterations || p.max_iterations > 1000 {
            return bad(
                "simulation.pressure.max_iterations".into(),
                "needs 1 <= min_iterations <= max_iterations <= 1000".into(),
            );
        }
        if !(positive(p.max_density_error) && p.max_density_error < 1.0) {
            return bad(
                "simulation.pressure.max_density_error".into(),
                "must lie in (0, 1)".into(),
            );
        }
        for (i, m) in self.materials.iter().enumerate() {
            if m.name.is_empty() {
                return bad(format!("materials.{i}.name"), "must not be empty".into());
            }
            if self.materials[..i].iter().any(|o| o.name == m.name) {
                return bad(
                    format!("materials.{i}.name"),
                    format!("material \"{}\" is defined twice", m.name),
                );
            }
            for (field, v) in [
                ("rest_density", m.rest_density),
                ("heat_capacity", m.heat_capacity),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return bad(format!("materials.{i}.{field}"), "must be positive".into());
                }
            }
            for (field, v) in [
                ("viscosity", m.viscosity),
                ("surface_tension", m.surface_tension),
                ("adhesion", m.adhesion),
                ("diffusivity", m.diffusivity),
                ("heat_conductivity", m.heat_conductivity),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return bad(
                        format!("materials.{i}.{field}"),
                        "must not be negative".into(),
                    );
                }
            }
        }
        for (i, f) in self.fluids.iter().enumerate() {
            if !self.materials.iter().any(|m| m.name == f.material) {
                let names: Vec<_> = self.materials.iter().map(|m| m.name.as_str()).collect();
                return bad(
                    format!("fluids.{i}.material"),
                    format!(
                        "unknown material \"{}\" (defined: {})",
                        f.material,
                        names.join(", ")
                    ),
                );
            }
            check_shape(&f.shape, &format!("fluids.{i}.shape"))?;
            for (name, field) in [
                ("concentration", &f.concentration),
                ("temperature", &f.temperature),
            ] {
                let path = format!("fluids.{i}.{name}");
                match field {
                    FieldInit::Checker { cell, .. } if !positive(*cell) => {
                        return bad(format!("{path}.cell"), "must be positive".into())
                    }
                    FieldInit::Radial { radius, .. } if !positive(*radius) => {
                        return bad(format!("{path}.radius"), "must be positive".into())
                    }
                    FieldInit::Linear { start, end, .. } if start == end => {
                        return bad(format!("{path}.end"), "must differ from start".into())
                    }
                    _ => {}
                }
            }
        }
        for (i, b) in self.boundaries.iter().enumerate() {
            let path = format!("boundaries.{i}");
            match b {
                Boundary::Container { min, max, .. } | Boundary::Box { min, max, .. } => {
                    check_box(min, max, &path)?
                }
                Boundary::Sphere { radius, .. } if !positive(*radius) => {
                    return bad(format!("{path}.radius"), "must be positive".into())
                }
                Boundary::Sphere { .. } => {}
            }
        }
        let estimate = self.lattice_points_estimate();
        if estimate > MAX_PARTICLES as f64 {
            return bad(
                "simulation.particle_spacing".into(),
                format!(
                    "the fluid blocks would hold about {estimate:.3e} particles at this spacing, more than the \
                     {MAX_PARTICLES} sphlux allows: increase the spacing or shrink the blocks"
                ),
            );
        }
        let r = &self.render;
        if !(r.particle_scale > 0.0 && r.particle_scale <= 10.0) {
            return bad("render.particle_scale".into(), "must lie in (0, 10]".into());
        }
        if !(r.range[0].is_finite() && r.range[1].is_finite() && r.range[1] >= r.range[0]) {
            return bad(
                "render.range".into(),
                "needs [low, high] with low <= high".into(),
            );
        }
        if r.background.iter().any(|c| !(0.0..=1.0).contains(c)) {
            return bad(
                "render.background".into(),
                "components must lie in [0, 1]".into(),
            );
        }
        if crate::render::colormap::ColorMap::resolve(&r.colormap).is_err() {
            let names: Vec<_> = crate::assets::TRANSFER_FUNCTIONS
                .iter()
                .map(|a| crate::assets::stem(a.path))
                .collect();
            return bad(
                "render.colormap".into(),
                format!(
                    "unknown colour map \"{}\" (built in: {})",
                    r.colormap,
                    names.join(", ")
                ),
            );
        }
        let fe = &self.feathers;
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if !positive(fe.step) {
            return bad(
                "feathers.step".into(),
                "must be a positive number of seconds".into(),
            );
        }
        if !positive(fe.duration) || fe.duration / fe.step > 100_000.0 {
            return bad(
                "feathers.duration".into(),
                "must be positive and at most 100 000 steps".into(),
            );
        }
        if !positive(fe.max_diffusive_speed) {
            return bad(
                "feathers.max_diffusive_speed".into(),
                "must be a positive speed in m/s".into(),
            );
        }
        if !(0.0..=1.0).contains(&fe.epsilon) {
            return bad("feathers.epsilon".into(), "must be in [0, 1]".into());
        }
        for (path, v) in [
            ("feathers.tube_radius", fe.tube_radius),
            ("feathers.arrow_scale", fe.arrow_scale),
            ("feathers.barb_scale", fe.barb_scale),
        ] {
            if !positive(v) {
                return bad(path.into(), "must be a positive number".into());
            }
        }
        let sp = &fe.seeds;
        if !finite3(&sp.center) {
            return bad("feathers.seeds.center".into(), "must be finite".into());
        }
        if !finite3(&sp.normal) || sp.normal.iter().all(|&c| c == 0.0) {
            return bad(
                "feathers.seeds.normal".into(),
                "must be a finite, non-zero vector".into(),
            );
        }
        if !(positive(sp.size[0]) && positive(sp.size[1])) {
            return bad(
                "feathers.seeds.size".into(),
                "needs two positive lengths".into(),
            );
        }
        if sp.resolution.iter().any(|&n| !(1..=256).contains(&n)) {
            return bad(
                "feathers.seeds.resolution".into(),
                "needs two counts from 1 to 256".into(),
            );
        }
        let sf = &r.surface;
        if !(1.0..=4.0).contains(&sf.support_scale) {
            return bad(
                "render.surface.support_scale".into(),
                "must be between 1 and 4".into(),
            );
        }
        if !(sf.iso > 0.0 && sf.iso < 1.0) {
            return bad("render.surface.iso".into(), "must be in (0, 1)".into());
        }
        if !(0.0..=1.0).contains(&sf.opacity) {
            return bad("render.surface.opacity".into(), "must be in [0, 1]".into());
        }
        if sf.color.iter().any(|c| !(0.0..=1.0).contains(c)) {
            return bad(
                "render.surface.color".into(),
                "needs three sRGB components in [0, 1]".into(),
            );
        }
        let v = &r.volume;
        if !(v.absorption.is_finite() && v.absorption >= 0.0) {
            return bad(
                "render.volume.absorption".into(),
                "must be a finite number >= 0".into(),
            );
        }
        if !v.opacity.is_empty() && !valid_opacity_curve(&v.opacity) {
            return bad(
                "render.volume.opacity".into(),
                "needs [value, opacity] points with increasing values and opacities in [0, 1]"
                    .into(),
            );
        }
        if ![4, 8, 16].contains(&v.bundle) {
            return bad("render.volume.bundle".into(), "must be 4, 8 or 16".into());
        }
        if !(2..=32).contains(&v.samples_per_cell) || !v.samples_per_cell.is_power_of_two() {
            return bad(
                "render.volume.samples_per_cell".into(),
                "must be a power of two from 2 to 32".into(),
            );
        }
        if !(v.sampling_rate.is_finite() && v.sampling_rate > 0.0 && v.sampling_rate <= 16.0) {
            return bad(
                "render.volume.sampling_rate".into(),
                "must lie in (0, 16]".into(),
            );
        }
        if !(1..=256).contains(&self.view.steps_per_frame) {
            return bad("view.steps_per_frame".into(), "must lie in [1, 256]".into());
        }
        if !(self.view.render_scale >= 0.1 && self.view.render_scale <= 1.0) {
            return bad("view.render_scale".into(), "must lie in [0.1, 1]".into());
        }
        if !(self.view.speed.is_finite() && self.view.speed >= 0.0) {
            return bad(
                "view.speed".into(),
                "must be 0 (unlimited) or a positive factor of real time".into(),
            );
        }
        if !(v.error_tolerance.is_finite() && (0.0..=1.0).contains(&v.error_tolerance)) {
            return bad(
                "render.volume.error_tolerance".into(),
                "must lie in [0, 1] (0 = off)".into(),
            );
        }
        if !(0.0..=1.0).contains(&v.relax) {
            return bad("render.volume.relax".into(), "must lie in [0, 1]".into());
        }
        if !(1..=4096).contains(&v.max_depth_cells) {
            return bad(
                "render.volume.max_depth_cells".into(),
                "must lie in [1, 4096]".into(),
            );
        }
        let o = &self.output;
        if !(o.fps.is_finite() && o.fps > 0.0 && o.fps <= 1000.0) {
            return bad("output.fps".into(), "must lie in (0, 1000]".into());
        }
        for (field, v) in [("width", o.width), ("height", o.height)] {
            if !(8..=8192).contains(&v) {
                return bad(
                    format!("output.{field}"),
                    "must lie in 8..=8192 pixels".into(),
                );
            }
        }
        if o.frames > 100_000 {
            return bad("output.frames".into(), "at most 100000 frames".into());
        }
        if let Some(orbit) = &self.camera.orbit {
            orbit.validate().map_err(|(f, m)| Invalid {
                path: format!("camera.orbit.{f}"),
                message: m,
            })?;
        }
        crate::camera::validate_keyframes(&self.camera.keyframes).map_err(|(i, f, m)| Invalid {
            path: format!("camera.keyframes.{i}.{f}"),
            message: m,
        })?;
        Ok(())
    }
}

fn check_box(min: &[f32; 3], max: &[f32; 3], path: &str) -> Result<(), Invalid> {
    if !finite3(min) || !finite3(max) {
        return Err(Invalid {
            path: format!("{path}.min"),
            message: "must be finite".into(),
        });
    }
    if (0..3).any(|k| max[k] <= min[k]) {
        return Err(Invalid {
            path: format!("{path}.max"),
            message: format!("max {max:?} must exceed min {min:?} in every axis"),
        });
    }
    Ok(())
}

fn check_shape(shape: &Shape, path: &str) -> Result<(), Invalid> {
    match shape {
        Shape::Box { min, max } => check_box(min, max, path),
        Shape::Sphere { center, radius } => {
            if !finite3(center) {
                return Err(Invalid {
                    path: format!("{path}.center"),
                    message: "must be finite".into(),
                });
            }
            if !(*radius > 0.0 && radius.is_finite()) {
                return Err(Invalid {
                    path: format!("{path}.radius"),
                    message: "must be positive".into(),
                });
            }
            Ok(())
        }
    }
}
