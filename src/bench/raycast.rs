//! `sphlux bench raycast`: the columns of the thesis's Table 5.1 — grid construction, error
//! analysis and ray casting times per error tolerance E_I and the speed-up over full rate —
//! with the machine-independent counts (samples, particle reads) and the image error against
//! the full-rate frame. Frames are measured by `runtime::measure`, which the Statistics panel
//! uses too.

use serde::Serialize;

use crate::gpu::{GpuContext, GpuOptions};
use crate::render::{OffscreenTarget, OFFSCREEN_FORMAT};
use crate::runtime::measure::{measure_frame, pixel_errors};
use crate::runtime::Runtime;
use crate::settings::apply_overrides;

/// Options of `sphlux bench raycast`.
#[derive(Clone, Debug)]
pub struct RaycastBenchOptions {
    pub scene: String,
    pub frames: u32,
    pub size: (u32, u32),
    pub overrides: Vec<String>,
    /// Where to write each frame's images: the frame at every E_I, its error against full
    /// rate as a heat map (error / E_I through inferno; white above E_I), and the cell classes.
    pub images: Option<std::path::PathBuf>,
}

/// The error tolerances measured, 0 = off (full rate), as in the thesis's Table 5.1.
pub const RAYCAST_TOLERANCES: [f32; 4] = [0.0, 0.001, 0.004, 0.01];

#[derive(Serialize, Debug, Clone)]
pub struct RaycastBenchRow {
    pub frame: u32,
    pub time_s: f32,
    /// E_I; 0 = off (full rate).
    pub error_tolerance: f32,
    /// GPU times: grid construction, error analysis and greedy, ray casting, the frame.
    pub grid_ms: f64,
    pub adapt_ms: f64,
    pub raycast_ms: f64,
    pub total_ms: f64,
    /// Wall-clock time of the frame, from submit to the image read back.
    pub wall_ms: f64,
    pub pairs: u32,
    pub non_empty_cells: u32,
    pub depth_cells: u32,
    /// Samples evaluated (counts, independent of the machine) and relative to full rate.
    pub samples: u64,
    pub samples_vs_full: f64,
    /// Particles read into the bundle caches (cell merging reads fewer), and relative to full
    /// rate.
    pub particle_reads: u64,
    pub reads_vs_full: f64,
    /// Largest difference of a pixel (linear, I + T · background) to the full-rate frame, and
    /// the share of pixels above E_I.
    pub max_error: f32,
    pub share_above: f64,
}

/// One line of Table 5.1: means over the frames for one E_I.
#[derive(Serialize, Debug, Clone)]
pub struct RaycastBenchSummary {
    pub error_tolerance: f32,
    pub grid_ms: f64,
    pub adapt_ms: f64,
    pub raycast_ms: f64,
    pub total_ms: f64,
    pub speedup_raycast: f64,
    pub speedup_total: f64,
    pub wall_ms: f64,
    pub speedup_wall: f64,
    pub max_error: f32,
    pub share_above: f64,
    pub frames_above: u32,
    pub samples_vs_full: f64,
    pub reads_vs_full: f64,
}

#[derive(Serialize, Debug)]
pub struct RaycastBenchReport {
    pub adapter: crate::gpu::AdapterSummary,
    pub scene: String,
    pub particles: u32,
    pub size: (u32, u32),
    pub relax: f32,
    pub rows: Vec<RaycastBenchRow>,
    pub summary: Vec<RaycastBenchSummary>,
}

/// Renders `frames` frames of a scene in volume mode (the simulation advancing between them
/// when enabled), each at full rate and at every E_I of [`RAYCAST_TOLERANCES`], and reports
/// GPU times, work counts and errors against the full-rate frame.
pub fn run_raycast(
    gpu: &GpuOptions,
    opts: &RaycastBenchOptions,
    progress: bool,
) -> anyhow::Result<RaycastBenchReport> {
    use crate::settings::RenderMode;
    let mut scene = crate::scene::load(&opts.scene)?;
    scene.settings = apply_overrides(scene.settings, &opts.overrides)?;
    if !scene.settings.render.mode.shows_volume() {
        scene.settings.render.mode = RenderMode::Volume;
    }
    // The ray caster alone: no stream feathers in the measured frames.
    scene.settings.feathers.enabled = false;
    let path = scene.camera_path()?;
    let settings = &scene.settings;
    let ctx = GpuContext::new_headless(gpu)?;
    let mut runtime = Runtime::new(&ctx, settings, OFFSCREEN_FORMAT)?;
    let target = OffscreenTarget::new(&ctx, opts.size.0, opts.size.1);
    let mut rows = Vec::new();
    for frame in 0..opts.frames {
        let time_s = frame as f32 / settings.output.fps;
        if let Some(s) = runtime.source.solver_mut() {
            s.advance_to(&ctx, time_s)?;
        }
        let camera = path.camera_at(time_s);
        let mut full: Vec<[f32; 3]> = Vec::new();
        let mut full_samples = 0u64;
        let mut full_reads = 0u64;
        for &e_i in &RAYCAST_TOLERANCES {
            let mut at = settings.clone();
            at.render.volume.error_tolerance = e_i;
            let m = measure_frame(&mut runtime, &ctx, &target, &camera, &at)?;
            let non_empty_cells = m.counters.non_empty_cells;
            let samples = m.samples(settings.render.volume.bundle);
            if e_i == 0.0 {
                full = m.linear.clone();
                full_samples = samples.max(1);
                full_reads = (m.counters.particle_reads as u64).max(1);
            }
            let errors = pixel_errors(&m.linear, &full);
            let max_error = errors.iter().copied().fold(0.0, f32::max);
            if let Some(dir) = &opts.images {
                let tag = if e_i > 0.0 {
                    format!("ei{e_i}")
                } else {
                    "full".into()
                };
                std::fs::create_dir_all(dir)?;
                crate::output::write_png_atomic(
                    &dir.join(format!("frame{frame:03}_{tag}.png")),
                    &m.png,
                )?;
                if e_i > 0.0 {
                    // The colours of the live diagnostic (render.volume.diagnostic = "error").
                    let (w, h) = opts.size;
                    let map = image::RgbaImage::from_fn(w, h, |x, y| {
                        let e = errors[(y * w + x) as usize] / e_i;
                        let c = crate::render::raycast::error_heat(e)
                            .map(crate::render::linear_to_srgb);
                        image::Rgba([
                            (c[0] * 255.0) as u8,
                            (c[1] * 255.0) as u8,
                            (c[2] * 255.0) as u8,
                            255,
                        ])
                    });
                    crate::output::write_png_atomic(
                        &dir.join(format!("frame{frame:03}_{tag}_error.png")),
                        &map,
                    )?;
                    // The cell classes of this frame (Fig. 5.3 colours).
                    let mut diag = at.clone();
                    diag.render.volume.diagnostic = crate::settings::VolumeDiagnostic::Cells;
                    runtime.render_offscreen(&ctx, &target, &camera, &diag)?;
                    crate::output::write_png_atomic(
                        &dir.join(format!("frame{frame:03}_{tag}_cells.png")),
                        &target.read(&ctx)?,
                    )?;
                }
            }
            let above = if e_i > 0.0 {
                errors.iter().filter(|&&e| e > e_i).count()
            } else {
                0
            };
            let row = RaycastBenchRow {
                frame,
                time_s,
                error_tolerance: e_i,
                grid_ms: m.pass_ms("volume grid"),
                adapt_ms: m.pass_ms("volume adapt"),
                raycast_ms: m.pass_ms("volume march"),
                total_ms: m.times.iter().map(|t| t.ms).sum(),
                wall_ms: m.wall_ms,
                pairs: m.counters.pairs,
                non_empty_cells,
                depth_cells: m.info.depth_cells,
                samples,
                samples_vs_full: samples as f64 / full_samples as f64,
                particle_reads: m.counters.particle_reads as u64,
                reads_vs_full: m.counters.particle_reads as f64 / full_reads as f64,
                max_error,
                share_above: above as f64 / errors.len().max(1) as f64,
            };
            if progress {
                eprintln!("{}", format_raycast_row(&row));
            }
            rows.push(row);
        }
    }
    let summary = RAYCAST_TOLERANCES
        .iter()
        .map(|&e_i| {
            let mine: Vec<&RaycastBenchRow> =
                rows.iter().filter(|r| r.error_tolerance == e_i).collect();
            let off: Vec<&RaycastBenchRow> =
                rows.iter().filter(|r| r.error_tolerance == 0.0).collect();
            let mean = |rs: &[&RaycastBenchRow], f: &dyn Fn(&RaycastBenchRow) -> f64| {
                rs.iter().map(|r| f(r)).sum::<f64>() / rs.len().max(1) as f64
            };
            let rc = mean(&mine, &|r| r.raycast_ms);
            let total = mean(&mine, &|r| r.total_ms);
            RaycastBenchSummary {
                error_tolerance: e_i,
                grid_ms: mean(&mine, &|r| r.grid_ms),
                adapt_ms: mean(&mine, &|r| r.adapt_ms),
                raycast_ms: rc,
                total_ms: total,
                speedup_raycast: mean(&off, &|r| r.raycast_ms) / rc.max(1e-9),
                speedup_total: mean(&off, &|r| r.total_ms) / total.max(1e-9),
                wall_ms: mean(&mine, &|r| r.wall_ms),
                speedup_wall: mean(&off, &|r| r.wall_ms) / mean(&mine, &|r| r.wall_ms).max(1e-9),
                max_error: mine.iter().map(|r| r.max_error).fold(0.0, f32::max),
                share_above: mean(&mine, &|r| r.share_above),
                frames_above: mine
                    .iter()
                    .filter(|r| e_i > 0.0 && r.max_error > e_i)
                    .count() as u32,
                samples_vs_full: mean(&mine, &|r| r.samples_vs_full),
                reads_vs_full: mean(&mine, &|r| r.reads_vs_full),
            }
        })
        .collect();
    Ok(RaycastBenchReport {
        adapter: ctx.summary.clone(),
        scene: settings.name.clone(),
        particles: runtime.particle_count(),
        size: opts.size,
        relax: settings.render.volume.relax,
        rows,
        summary,
    })
}

fn tolerance_label(e_i: f32) -> String {
    if e_i > 0.0 {
        format!("{e_i}")
    } else {
        "off".into()
    }
}

fn format_raycast_row(r: &RaycastBenchRow) -> String {
    format!(
        "frame {:>3} t {:>6.3}  E_I {:>6}  grid {:>8.1}  adapt {:>7.1}  RC {:>9.1}  total {:>9.1} ms  pairs {:>9}  cells {:>7}  samples {:>6.3}  reads {:>6.3}  max error {:.5}  above {:.4}",
        r.frame,
        r.time_s,
        tolerance_label(r.error_tolerance),
        r.grid_ms,
        r.adapt_ms,
        r.raycast_ms,
        r.total_ms,
        r.pairs,
        r.non_empty_cells,
        r.samples_vs_full,
        r.reads_vs_full,
        r.max_error,
        r.share_above
    )
}

/// A plain-text table of the ray-casting report (the columns of the thesis's Table 5.1).
pub fn format_raycast_report(r: &RaycastBenchReport) -> String {
    let mut s = format!(
        "adapter: {} ({}, {}); scene {} ({} particles), {}x{}, E_relax {}; means over {} frames\n\
         {:>6} {:>9} {:>9} {:>10} {:>10} {:>8} {:>8} {:>10} {:>7} {:>10} {:>9} {:>7} {:>8} {:>8}\n",
        r.adapter.name,
        r.adapter.backend,
        r.adapter.device_type,
        r.scene,
        r.particles,
        r.size.0,
        r.size.1,
        r.relax,
        r.rows.len() / RAYCAST_TOLERANCES.len().max(1),
        "E_I",
        "grid ms",
        "adapt ms",
        "RC ms",
        "total ms",
        "RC ×",
        "total ×",
        "wall ms",
        "wall ×",
        "max error",
        "rays >E_I",
        "frames",
        "samples",
        "reads"
    );
    for m in &r.summary {
        s.push_str(&format!(
            "{:>6} {:>9.1} {:>9.1} {:>10.1} {:>10.1} {:>8.2} {:>8.2} {:>10.1} {:>7.2} {:>10.5} {:>8.3}% {:>7} {:>8.3} {:>8.3}\n",
            tolerance_label(m.error_tolerance),
            m.grid_ms,
            m.adapt_ms,
            m.raycast_ms,
            m.total_ms,
            m.speedup_raycast,
            m.speedup_total,
            m.wall_ms,
            m.speedup_wall,
            m.max_error,
            100.0 * m.share_above,
            m.frames_above,
            m.samples_vs_full,
            m.reads_vs_full
        ));
    }
    s
}
