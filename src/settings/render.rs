//! `render`: what the frame shows and how (particles, the volume ray caster, the iso-surface).

use serde::{Deserialize, Serialize};

use super::Invalid;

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
    /// The air grid's quantities ray cast over the frame (ch. 4; any mode).
    pub air: AirRenderSettings,
    /// The rigid boundaries drawn as lit surfaces with their water films (ch. 4, any mode).
    pub rigid: RigidRenderSettings,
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
            air: AirRenderSettings::default(),
            rigid: RigidRenderSettings::default(),
        }
    }
}

/// The rigid boundaries drawn as lit surfaces (`render::rigid`, dissertation Sec. 4.2.3 and
/// Fig. 4.6): a condensed water film fogs a surface, blending it towards `fog_color` and
/// roughening it, and the paths of recent particle contacts show as darker, glossier trails.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RigidRenderSettings {
    /// Draw the boundaries as surfaces (the scenes of ch. 4 turn it on; off keeps the outlines of
    /// `render.show_boundaries` alone). Default false.
    pub show: bool,
    /// Dry surface colour (sRGB, 0..1). Default [0.62, 0.64, 0.68].
    pub color: [f32; 3],
    /// Dry colours per boundary (sRGB), by the boundary's index in `boundaries`; boundaries
    /// past the list's end take `color`. Default [].
    pub colors: Vec<[f32; 3]>,
    /// Colour of a fully fogged surface (sRGB, 0..1): the film's diffuse scattering.
    /// Default [0.86, 0.88, 0.9].
    pub fog_color: [f32; 3],
    /// Roughness [dry, wet] in (0, 1] (Blinn highlight of exponent 2/r² − 2): the film fraction
    /// blends between them (the thesis's roughness controlled by the mass texture).
    /// Default [0.15, 0.6].
    pub roughness: [f32; 2],
    /// Seconds after a particle's last contact that a texel shows as a wet trail (design note
    /// §2.10); 0 = no trails. Default 2.0.
    pub trail_time: f32,
    /// Film mass per area (kg/m²) that fogs a surface fully where a texel's maximum mass is
    /// 0 or absent. Default 0.05.
    pub reference_film: f32,
    /// Container walls cut away: only the walls on the far side of a container's inside are
    /// drawn, so the fluid in it stays in view (boxes and spheres are always opaque).
    /// Default true.
    pub cutaway: bool,
}

impl Default for RigidRenderSettings {
    fn default() -> Self {
        Self {
            show: false,
            color: [0.62, 0.64, 0.68],
            colors: Vec::new(),
            fog_color: [0.86, 0.88, 0.9],
            roughness: [0.15, 0.6],
            trail_time: 2.0,
            reference_film: 0.05,
            cutaway: true,
        }
    }
}

impl RigidRenderSettings {
    /// The dry colour (sRGB) of boundary `index`.
    pub fn color_of(&self, index: usize) -> [f32; 3] {
        self.colors.get(index).copied().unwrap_or(self.color)
    }

    /// Checks `render.rigid` at `path`.
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        let srgb = |c: &[f32; 3]| c.iter().all(|x| (0.0..=1.0).contains(x));
        if !srgb(&self.color) {
            return Err(Invalid::at(path, "color", "components must lie in [0, 1]"));
        }
        if let Some(i) = self.colors.iter().position(|c| !srgb(c)) {
            return Err(Invalid::at(
                path,
                "colors",
                format!("entry {i}: components must lie in [0, 1]"),
            ));
        }
        if !srgb(&self.fog_color) {
            return Err(Invalid::at(
                path,
                "fog_color",
                "components must lie in [0, 1]",
            ));
        }
        if !self.roughness.iter().all(|r| *r > 0.0 && *r <= 1.0) {
            return Err(Invalid::at(path, "roughness", "needs [dry, wet] in (0, 1]"));
        }
        if !(self.trail_time.is_finite() && self.trail_time >= 0.0) {
            return Err(Invalid::at(
                path,
                "trail_time",
                "must be a finite number of seconds >= 0",
            ));
        }
        if !(self.reference_film.is_finite() && self.reference_film > 0.0) {
            return Err(Invalid::at(
                path,
                "reference_film",
                "must be a finite mass per area > 0 (kg/m²)",
            ));
        }
        Ok(())
    }
}

/// Volume ray casting (dissertation ch. 5). The transfer function is the colour map (radiance)
/// with an opacity curve (absorption).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct VolumeSettings {
    /// Absorption per metre where the opacity curve is 1. Default 40.
    pub absorption: f32,
    /// Opacity curve: [value, opacity] points over the colour-map range mapped to [0, 1],
    /// opacities in [0, 1], linearly interpolated. Default [] (empty): the colour map's own
    /// curve where its file has one (e.g. the `bands` preset), else [[0, 0.15], [1, 1]]
    /// (`DEFAULT_OPACITY`).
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

/// Which quantity of the air grid (ch. 4) the air ray caster shows.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum AirQuantity {
    /// Nothing: the air adds no pass to the frame.
    None,
    /// Air temperature T_c in °C (Eq. 4.1).
    Temperature,
    /// Vapour density ρ_c in kg/m³ (Eq. 4.2).
    Vapour,
    /// Relative humidity p_c / p_sat(T_c) (Eq. 4.4 with kelvin, Magnus Eq. 4.5), 1 = saturated.
    RelativeHumidity,
    /// Air speed |u| in m/s (the face velocities, trilinear per component).
    Speed,
}

impl AirQuantity {
    pub const ALL: [AirQuantity; 5] = [
        AirQuantity::None,
        AirQuantity::Temperature,
        AirQuantity::Vapour,
        AirQuantity::RelativeHumidity,
        AirQuantity::Speed,
    ];
    /// Index used by the shader (`quantity` in shaders/air_render.wgsl).
    pub fn index(self) -> u32 {
        self as u32
    }
    pub fn label(self) -> &'static str {
        match self {
            AirQuantity::None => "none",
            AirQuantity::Temperature => "temperature °C",
            AirQuantity::Vapour => "vapour kg/m³",
            AirQuantity::RelativeHumidity => "relative humidity",
            AirQuantity::Speed => "speed m/s",
        }
    }
    /// The range `render.air.range = [0, 0]` stands for: a room around 20 °C, vapour up to
    /// saturation at 30 °C (30 g/m³), humidity 0..1, a breeze up to 1 m/s.
    pub fn preset_range(self) -> [f32; 2] {
        match self {
            AirQuantity::None => [0.0, 1.0],
            AirQuantity::Temperature => [10.0, 40.0],
            AirQuantity::Vapour => [0.0, 0.03],
            AirQuantity::RelativeHumidity => [0.0, 1.0],
            AirQuantity::Speed => [0.0, 1.0],
        }
    }
}

/// The air grid's quantities (ch. 4) ray cast through the grid box by emission–absorption and
/// composited over the frame, the depth buffer limiting each ray (`render::air`).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct AirRenderSettings {
    /// "none", "temperature", "vapour", "relative_humidity" or "speed". Default "none".
    pub quantity: AirQuantity,
    /// Value range mapped onto the colour map; `[0, 0]` means the quantity's preset range
    /// (temperature 10..40 °C, vapour 0..0.03 kg/m³, humidity 0..1, speed 0..1 m/s).
    /// Default [0, 0].
    pub range: [f32; 2],
    /// Colour map name (see `assets/transfer_functions/`) or a path to a colour map file.
    /// Default "inferno".
    pub colormap: String,
    /// Opacity curve: [value, opacity] points over the range mapped to [0, 1], opacities in
    /// [0, 1], linearly interpolated. Default [] (empty): [[0, 0], [1, 1]], clear air at the
    /// low end of the range.
    pub opacity: Vec<[f32; 2]>,
    /// Absorption per metre where the opacity curve is 1. Default 10.
    pub absorption: f32,
    /// Ray-marching step in air cells (0.05 to 4). Default 0.5.
    pub step: f32,
}

impl Default for AirRenderSettings {
    fn default() -> Self {
        Self {
            quantity: AirQuantity::None,
            range: [0.0, 0.0],
            colormap: "inferno".into(),
            opacity: Vec::new(),
            absorption: 10.0,
            step: 0.5,
        }
    }
}

/// The air's opacity curve where the settings give none.
pub const AIR_DEFAULT_OPACITY: [[f32; 2]; 2] = [[0.0, 0.0], [1.0, 1.0]];

impl AirRenderSettings {
    /// The opacity curve in use.
    pub fn opacity_curve(&self) -> &[[f32; 2]] {
        if self.opacity.is_empty() {
            &AIR_DEFAULT_OPACITY
        } else {
            &self.opacity
        }
    }

    /// The value range in use (`range`, or the quantity's preset for [0, 0]).
    pub fn value_range(&self) -> [f32; 2] {
        if self.range == [0.0, 0.0] {
            self.quantity.preset_range()
        } else {
            self.range
        }
    }

    /// Checks `render.air` at `path`.
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        let [low, high] = self.range;
        if !(low.is_finite() && high.is_finite() && high >= low) {
            return Err(Invalid::at(
                path,
                "range",
                "needs [low, high] with low <= high",
            ));
        }
        if !colormap_exists(&self.colormap) {
            return Err(Invalid::at(
                path,
                "colormap",
                format!("unknown colour map \"{}\"", self.colormap),
            ));
        }
        if !self.opacity.is_empty() && !valid_opacity_curve(&self.opacity) {
            return Err(Invalid::at(
                path,
                "opacity",
                "needs [value, opacity] points with increasing values and opacities in [0, 1]",
            ));
        }
        if !(self.absorption.is_finite() && self.absorption >= 0.0) {
            return Err(Invalid::at(
                path,
                "absorption",
                "must be a finite number >= 0",
            ));
        }
        if !(self.step.is_finite() && (0.05..=4.0).contains(&self.step)) {
            return Err(Invalid::at(path, "step", "must lie in [0.05, 4] cells"));
        }
        Ok(())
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

impl RenderSettings {
    /// Checks the fields of `render` itself at `path`; `surface` and `volume` check themselves
    /// (`Settings::validate` calls them in their historical place).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !(self.particle_scale > 0.0 && self.particle_scale <= 10.0) {
            return Err(Invalid::at(path, "particle_scale", "must lie in (0, 10]"));
        }
        let [low, high] = self.range;
        if !(low.is_finite() && high.is_finite() && high >= low) {
            return Err(Invalid::at(
                path,
                "range",
                "needs [low, high] with low <= high",
            ));
        }
        if self.background.iter().any(|c| !(0.0..=1.0).contains(c)) {
            return Err(Invalid::at(
                path,
                "background",
                "components must lie in [0, 1]",
            ));
        }
        if self.light_direction.iter().all(|&c| c == 0.0) {
            return Err(Invalid::at(
                path,
                "light_direction",
                "must be a non-zero direction",
            ));
        }
        // Fractions of the lit colour: the shaders clamp the ambient part to [0, 1] and add the
        // highlight on top, so values beyond only saturate.
        for (field, v) in [("ambient", self.ambient), ("specular", self.specular)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Invalid::at(path, field, "must lie in [0, 1]"));
            }
        }
        if self.boundary_color.iter().any(|c| !(0.0..=1.0).contains(c)) {
            return Err(Invalid::at(
                path,
                "boundary_color",
                "components must lie in [0, 1]",
            ));
        }
        if !colormap_exists(&self.colormap) {
            let names: Vec<_> = crate::assets::TRANSFER_FUNCTIONS
                .iter()
                .map(|a| crate::assets::stem(a.path))
                .collect();
            return Err(Invalid::at(
                path,
                "colormap",
                format!(
                    "unknown colour map \"{}\" (built in: {})",
                    self.colormap,
                    names.join(", ")
                ),
            ));
        }
        self.air.validate(&format!("{path}.air"))
    }
}

/// A built-in colour map or a file of that name. Whether the file is a good colour map is the
/// renderer's to say (`render::colormap::ColorMap::resolve` names the file and the field).
fn colormap_exists(name_or_path: &str) -> bool {
    crate::assets::find(crate::assets::TRANSFER_FUNCTIONS, name_or_path).is_some()
        || std::path::Path::new(name_or_path).is_file()
}

impl SurfaceSettings {
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !(1.0..=4.0).contains(&self.support_scale) {
            return Err(Invalid::at(
                path,
                "support_scale",
                "must be between 1 and 4",
            ));
        }
        if !(self.iso > 0.0 && self.iso < 1.0) {
            return Err(Invalid::at(path, "iso", "must be in (0, 1)"));
        }
        if !(0.0..=1.0).contains(&self.opacity) {
            return Err(Invalid::at(path, "opacity", "must be in [0, 1]"));
        }
        if self.color.iter().any(|c| !(0.0..=1.0).contains(c)) {
            return Err(Invalid::at(
                path,
                "color",
                "needs three sRGB components in [0, 1]",
            ));
        }
        Ok(())
    }
}

impl VolumeSettings {
    /// Checks the transfer function and the sampling along the rays at `path`
    /// (`render.volume`); `validate_adaptive` checks the rest.
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !(self.absorption.is_finite() && self.absorption >= 0.0) {
            return Err(Invalid::at(
                path,
                "absorption",
                "must be a finite number >= 0",
            ));
        }
        if !self.opacity.is_empty() && !valid_opacity_curve(&self.opacity) {
            return Err(Invalid::at(
                path,
                "opacity",
                "needs [value, opacity] points with increasing values and opacities in [0, 1]",
            ));
        }
        if ![4, 8, 16].contains(&self.bundle) {
            return Err(Invalid::at(path, "bundle", "must be 4, 8 or 16"));
        }
        if !(2..=32).contains(&self.samples_per_cell) || !self.samples_per_cell.is_power_of_two() {
            return Err(Invalid::at(
                path,
                "samples_per_cell",
                "must be a power of two from 2 to 32",
            ));
        }
        if !(self.sampling_rate.is_finite()
            && self.sampling_rate > 0.0
            && self.sampling_rate <= 16.0)
        {
            return Err(Invalid::at(path, "sampling_rate", "must lie in (0, 16]"));
        }
        Ok(())
    }

    /// Checks the adaptive sampling (Sec. 5.3, 5.4) and the depth of the perspective grid at
    /// `path`. `Settings::validate` runs it after `view`, where these checks always were.
    pub fn validate_adaptive(&self, path: &str) -> Result<(), Invalid> {
        if !(self.error_tolerance.is_finite() && (0.0..=1.0).contains(&self.error_tolerance)) {
            return Err(Invalid::at(
                path,
                "error_tolerance",
                "must lie in [0, 1] (0 = off)",
            ));
        }
        if !(0.0..=1.0).contains(&self.relax) {
            return Err(Invalid::at(path, "relax", "must lie in [0, 1]"));
        }
        if !(1..=4096).contains(&self.max_depth_cells) {
            return Err(Invalid::at(
                path,
                "max_depth_cells",
                "must lie in [1, 4096]",
            ));
        }
        Ok(())
    }
}
