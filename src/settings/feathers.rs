//! `feathers`: stream feathers (dissertation ch. 6).

use serde::{Deserialize, Serialize};

use super::{positive, Invalid};

/// Which flux a stream line follows.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FluxKind {
    /// j_a = c v: the fluid's own motion.
    Advective,
    /// j_d with Einstein's mean diffusive velocity v_d = j_d / c, bounded by v_d^max (Eq. 6.6).
    DiffusiveMean,
    /// j_d with the maximum velocity decomposition: speed v_d^max, c_d = |j_d| / v_d^max
    /// (Eq. 6.7).
    DiffusiveMax,
    /// The total flux j_t = c (v_a + v_d^mean) (Eq. 6.8): the direction of maximum transport.
    UnifiedMean,
    /// The maximum-velocity flux j_m = c_m (v_a + v_d^max) (Eq. 6.9–6.11): the fastest
    /// advancing concentration front.
    UnifiedMax,
    /// The air grid's velocity (ch. 4): stream lines of the air, c = 1 (needs an air
    /// simulation; without one there are no lines).
    Air,
}

impl FluxKind {
    pub const ALL: [FluxKind; 6] = [
        FluxKind::Advective,
        FluxKind::DiffusiveMean,
        FluxKind::DiffusiveMax,
        FluxKind::UnifiedMean,
        FluxKind::UnifiedMax,
        FluxKind::Air,
    ];
}

/// Stream feathers (dissertation ch. 6): streamlines of a concentration flux traced from a
/// planar grid of seeds, drawn as tubes with arrows and feather barbs.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FeatherSettings {
    /// Draw them. Default false.
    pub enabled: bool,
    /// The flux the lines follow: "advective", "diffusive_mean", "diffusive_max",
    /// "unified_mean" (the total flux, Eq. 6.8), "unified_max" (Eq. 6.9–6.11) or "air" (the
    /// air grid's velocity, ch. 4). Default
    /// "unified_mean".
    pub flux: FluxKind,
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
    /// Scale of the arrows along the tubes. Default 1.
    pub arrow_scale: f32,
    /// Scale of the feather barbs. Default 1.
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
            flux: FluxKind::UnifiedMean,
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

impl FeatherSettings {
    /// Checks the stream feathers at `path` (`feathers`).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !positive(self.step) {
            return Err(Invalid::at(
                path,
                "step",
                "must be a positive number of seconds",
            ));
        }
        if !positive(self.duration) || self.duration / self.step > 100_000.0 {
            return Err(Invalid::at(
                path,
                "duration",
                "must be positive and at most 100 000 steps",
            ));
        }
        if !positive(self.max_diffusive_speed) {
            return Err(Invalid::at(
                path,
                "max_diffusive_speed",
                "must be a positive speed in m/s",
            ));
        }
        if !(0.0..=1.0).contains(&self.epsilon) {
            return Err(Invalid::at(path, "epsilon", "must be in [0, 1]"));
        }
        for (field, v) in [
            ("tube_radius", self.tube_radius),
            ("arrow_scale", self.arrow_scale),
            ("barb_scale", self.barb_scale),
        ] {
            if !positive(v) {
                return Err(Invalid::at(path, field, "must be a positive number"));
            }
        }
        self.seeds.validate(&format!("{path}.seeds"))
    }
}

impl SeedPlane {
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if self.normal.iter().all(|&c| c == 0.0) {
            return Err(Invalid::at(path, "normal", "must be a non-zero vector"));
        }
        if !(positive(self.size[0]) && positive(self.size[1])) {
            return Err(Invalid::at(path, "size", "needs two positive lengths"));
        }
        if self.resolution.iter().any(|&n| !(1..=256).contains(&n)) {
            return Err(Invalid::at(
                path,
                "resolution",
                "needs two counts from 1 to 256",
            ));
        }
        Ok(())
    }
}
