//! Adaptive ray casting against full rate (dissertation Sec. 5.6): the same frame rendered at
//! E_I and at E_I = 0, timed, with the work counted and the image difference measured. One
//! module behind the Statistics panel's "measure" and `sphlux bench raycast`.

use super::{Runtime, RuntimeError};
use crate::camera::Camera;
use crate::gpu::{GpuContext, PassTiming};
use crate::render::raycast::adaptive::over_background;
use crate::render::raycast::gpu_types::{FrameCounters, FrameInfo, RC_SUPER_PIXEL};
use crate::render::OffscreenTarget;
use crate::settings::{Settings, VolumeDiagnostic};
use crate::ui::Measurement;

/// One frame rendered twice (the first may grow buffers), the second timed.
pub struct MeasuredFrame {
    /// Wall-clock time of the timed frame, from recording to the image read back (llvmpipe
    /// does not always report timestamps of long passes).
    pub wall_ms: f64,
    /// GPU pass times of the timed frame (empty without timestamp queries).
    pub times: Vec<PassTiming>,
    /// The frame as written to a PNG.
    pub png: image::RgbaImage,
    /// The ray caster's image over the background, linear RGB.
    pub linear: Vec<[f32; 3]>,
    pub counters: FrameCounters,
    pub info: FrameInfo,
}

impl MeasuredFrame {
    /// GPU milliseconds of the passes called `name`.
    pub fn pass_ms(&self, name: &str) -> f64 {
        self.times
            .iter()
            .filter(|t| t.pass == name)
            .map(|t| t.ms)
            .sum()
    }

    /// Samples evaluated (bundle samples × rays per bundle).
    pub fn samples(&self, bundle: u32) -> u64 {
        self.counters.bundle_samples as u64 * bundle as u64 * bundle as u64
    }
}

/// Renders the current state with `settings` into `target` twice and measures the second.
pub fn measure_frame(
    runtime: &mut Runtime,
    ctx: &GpuContext,
    target: &OffscreenTarget,
    camera: &Camera,
    settings: &Settings,
) -> Result<MeasuredFrame, RuntimeError> {
    runtime.render_offscreen(ctx, target, camera, settings)?;
    let started = std::time::Instant::now();
    runtime.render_offscreen(ctx, target, camera, settings)?;
    let png = target.read(ctx)?;
    let wall_ms = started.elapsed().as_secs_f64() * 1e3;
    let times = runtime.timer.read(ctx);
    let volume = runtime.renderer.volume();
    let counters = volume.read_counters(ctx)?;
    let (info, image) = volume.read_image(ctx)?;
    let bg = settings
        .render
        .background
        .map(crate::render::srgb_to_linear);
    let linear = over_background(&image, bg)
        .into_iter()
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    Ok(MeasuredFrame {
        wall_ms,
        times,
        png,
        linear,
        counters,
        info,
    })
}

/// Per pixel the largest channel difference between two linear images.
pub fn pixel_errors(image: &[[f32; 3]], reference: &[[f32; 3]]) -> Vec<f32> {
    image
        .iter()
        .zip(reference)
        .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).abs()).fold(0.0, f32::max))
        .collect()
}

/// Share of non-empty cells per sampling class (the greedy pass's choices).
pub fn class_share(choices: &[u32]) -> Vec<(String, f32)> {
    let mut classes = std::collections::BTreeMap::<u32, u32>::new();
    for c in choices {
        *classes.entry(*c).or_default() += 1;
    }
    let cells = choices.len().max(1) as f32;
    classes
        .into_iter()
        .map(|(c, n)| {
            let name = if c == RC_SUPER_PIXEL {
                "super-pixel".to_string()
            } else if c == 0 {
                "full rate (level 0)".to_string()
            } else {
                format!("level {c} (1/{} samples)", 1u32 << c)
            };
            (name, n as f32 / cells)
        })
        .collect()
}

/// `settings` at full rate (E_I = 0) and as given, both without a diagnostic overlay.
pub fn full_and_adaptive(settings: &Settings) -> (Settings, Settings) {
    let mut full = settings.clone();
    full.render.volume.error_tolerance = 0.0;
    full.render.volume.diagnostic = VolumeDiagnostic::None;
    let mut adaptive = settings.clone();
    adaptive.render.volume.diagnostic = VolumeDiagnostic::None;
    (full, adaptive)
}

/// The Statistics panel's "measure": the current frame at the current E_I and at full rate,
/// side by side, at `size`. Waits for the GPU (the user asked).
pub fn against_full_rate(
    runtime: &mut Runtime,
    ctx: &GpuContext,
    camera: &Camera,
    settings: &Settings,
    size: (u32, u32),
) -> Result<Measurement, RuntimeError> {
    if !settings.render.mode.ray_cast() {
        return Err(RuntimeError::InvalidSettings {
            path: "render.mode".into(),
            message: "the measurement compares ray-cast frames: choose a volume or surface mode"
                .into(),
        });
    }
    let target = OffscreenTarget::new(ctx, size.0, size.1);
    let (full_settings, adaptive_settings) = full_and_adaptive(settings);
    let full = measure_frame(runtime, ctx, &target, camera, &full_settings)?;
    let adaptive = measure_frame(runtime, ctx, &target, camera, &adaptive_settings)?;
    let choices = runtime.renderer.volume().read_choices(ctx)?;
    let errors = pixel_errors(&adaptive.linear, &full.linear);
    let max_error = errors.iter().copied().fold(0.0, f32::max);
    let sum: f64 = errors.iter().map(|&e| e as f64).sum();
    Ok(Measurement {
        error_tolerance: settings.render.volume.error_tolerance,
        adaptive_ms: adaptive.wall_ms,
        full_ms: full.wall_ms,
        speedup: full.wall_ms / adaptive.wall_ms.max(1e-6),
        samples_ratio: adaptive.counters.bundle_samples as f64
            / (full.counters.bundle_samples as f64).max(1.0),
        reads_ratio: adaptive.counters.particle_reads as f64
            / (full.counters.particle_reads as f64).max(1.0),
        max_error,
        mean_error: (sum / errors.len().max(1) as f64) as f32,
        non_empty_cells: choices.len() as u32,
        class_share: class_share(&choices),
    })
}
