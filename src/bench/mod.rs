//! `sphlux bench ...`: measurements that report and never assert a time. `sph` (here) measures
//! the GPU solver on dam breaks of several sizes; [`raycast`] adaptive ray casting against full
//! rate (Table 5.1); [`feathers`] streamline integration and stream feather frames (Table 6.1);
//! [`air`] the air grid's step by phase beside the SPH step (ch. 4, Table 4.1); [`evaporation`]
//! Table 4.1's columns (SPH, grid, neighbours, heat, evaporation) for the ch. 4 scenes.

pub mod air;
pub mod evaporation;
pub mod feathers;
pub mod raycast;

pub use raycast::{format_raycast_report, run_raycast, RaycastBenchOptions};

use std::time::Instant;

use anyhow::Context;
use serde::Serialize;

use crate::gpu::{GpuContext, GpuOptions, GpuTimer};
use crate::runtime::ParticleSource;
use crate::settings::{apply_overrides, Settings};
use crate::sim::gpu::PHASES;
use crate::sim::reference::CpuSolver;
use crate::sim::setup::SolverSetup;

/// Options of `sphlux bench sph`.
#[derive(Clone, Debug)]
pub struct SphBenchOptions {
    pub particles: Vec<u32>,
    /// Steps measured per size (after a warm-up of simulated time).
    pub steps: u32,
    /// Simulated seconds before measuring, so the column is already collapsing.
    pub warmup_s: f32,
    pub dt_max: f32,
    pub overrides: Vec<String>,
}

impl Default for SphBenchOptions {
    fn default() -> Self {
        Self {
            particles: vec![10_000, 50_000, 100_000],
            steps: 20,
            warmup_s: 0.1,
            dt_max: 0.005,
            overrides: Vec::new(),
        }
    }
}

#[derive(Serialize, Debug, Clone)]
pub struct SphBenchRow {
    pub particles: u32,
    pub boundary_particles: u32,
    pub spacing_m: f32,
    pub steps: u32,
    pub avg_iterations: f64,
    pub avg_dt_ms: f64,
    pub steps_per_s: f64,
    pub particle_steps_per_s: f64,
    /// All solver buffers per fluid particle, and of that the grid and the boundary particles.
    pub gpu_bytes_per_particle: f64,
    pub grid_bytes_per_particle: f64,
    pub boundary_bytes_per_particle: f64,
    /// GPU time per phase of one step (ms); empty without timestamp queries.
    pub phase_ms: Vec<(String, f64)>,
    pub max_density_ratio: f32,
    pub compressed_over_5pct: f64,
    /// CPU reference time per step (ms) on the smallest size, and GPU/CPU speed ratio.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpu_reference_ms_per_step: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpu_reference_avg_iterations: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speedup_vs_cpu_reference: Option<f64>,
}

#[derive(Serialize, Debug)]
pub struct SphBenchReport {
    pub adapter: crate::gpu::AdapterSummary,
    pub scene: &'static str,
    pub dt_max_s: f32,
    pub rows: Vec<SphBenchRow>,
}

/// The median of `xs` (the mean of the middle two for an even count); 0 for none, so that a
/// report never holds NaN (JSON has no NaN).
pub fn median(xs: &[f64]) -> f64 {
    let mut v: Vec<f64> = xs.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// `a / b`, or 0 when `b` is not positive (a phase that did not run, a row without steps).
pub fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        0.0
    }
}

/// The Martin & Moyce dam break geometry (a column a wide, 2a high and a deep, a = 0.2 m, in a
/// tank 4a long and 2.5a high) with about `n` fluid particles.
pub fn dam_break_settings(n: u32, dt_max: f32, overrides: &[String]) -> anyhow::Result<Settings> {
    let (a, depth) = (0.2f32, 0.2f32);
    // Below a few particles the spacing would exceed the column: keep at least one across.
    let spacing = (a * 2.0 * a * depth / n.max(1) as f32).cbrt().min(0.99 * a);
    let text = format!(
        "name = \"bench_dam_break\"\n[simulation]\nparticle_spacing = {spacing}\ntime_step = {{ max = {dt_max} }}\n\
         [[fluids]]\nshape = {{ kind = \"box\", min = [0, 0, 0], max = [{a}, {}, {depth}] }}\n\
         [[boundaries]]\nkind = \"container\"\nmin = [0, 0, 0]\nmax = [{}, {}, {depth}]\nopen_top = true\n",
        2.0 * a,
        4.0 * a,
        2.5 * a
    );
    let settings = crate::settings::parse_settings(&text, "bench", "bench_dam_break")?;
    Ok(apply_overrides(settings, overrides)?)
}

pub fn run_sph(
    gpu: &GpuOptions,
    opts: &SphBenchOptions,
    progress: bool,
) -> anyhow::Result<SphBenchReport> {
    let ctx = GpuContext::new_headless(gpu)?;
    let mut rows = Vec::new();
    let smallest = opts.particles.iter().copied().min().unwrap_or(0);
    for &n in &opts.particles {
        let settings = dam_break_settings(n, opts.dt_max, &opts.overrides)?;
        let setup = SolverSetup::from_settings(&settings);
        let mut source = ParticleSource::new(&ctx, &settings)?;
        let Some(solver) = source.solver_mut() else {
            anyhow::bail!("bench sph: the dam break scene is not simulated (simulation.enabled)");
        };
        if progress {
            eprintln!(
                "bench sph: {} particles (spacing {:.4} m), warm-up to t = {} s ...",
                solver.particle_count(),
                settings.simulation.particle_spacing,
                opts.warmup_s
            );
        }
        solver.advance_to(&ctx, opts.warmup_s)?;
        // Timed steps: a far target, a fixed number of recorded steps, one wait.
        let t0 = Instant::now();
        // The solver's error stays in the chain: a blow-up exits 4, a lost device 3.
        let (before, after) = solver
            .run_batch(&ctx, opts.steps, 1e6, None)
            .with_context(|| format!("the {n}-particle dam break (dt_max {} s)", opts.dt_max))?;
        let wall = t0.elapsed().as_secs_f64();
        let steps = after.step - before.step;
        let iterations = (after.total_iterations + after.iteration)
            - (before.total_iterations + before.iteration);
        // One more step with per-phase timestamps.
        let mut timer = GpuTimer::new(&ctx, PHASES.len() as u32);
        timer.begin_frame();
        solver.run_batch(&ctx, 1, 1e6, Some(&mut timer))?;
        let phase_ms = timer
            .read(&ctx)
            .into_iter()
            .map(|t| (t.pass.to_string(), t.ms))
            .collect();
        let snap = solver.snapshot(&ctx)?;
        let rho0 = setup.params.materials[0].rest_density as f32;
        let ratios: Vec<f32> = snap.fields.iter().map(|f| f.x / rho0).collect();
        let max_density_ratio = ratios.iter().copied().fold(0.0, f32::max);
        let compressed =
            ratios.iter().filter(|&&r| r > 1.05).count() as f64 / ratios.len().max(1) as f64;
        let count = solver.particle_count();
        // Per-particle figures of a scene without particles are 0, not NaN or infinite.
        let per_particle = |bytes: u64| bytes as f64 / count.max(1) as f64;
        let mut row = SphBenchRow {
            particles: count,
            boundary_particles: solver.boundary_count(),
            spacing_m: settings.simulation.particle_spacing,
            steps,
            avg_iterations: iterations as f64 / steps.max(1) as f64,
            avg_dt_ms: (after.time - before.time) as f64 * 1e3 / steps.max(1) as f64,
            steps_per_s: steps as f64 / wall,
            particle_steps_per_s: steps as f64 * count as f64 / wall,
            gpu_bytes_per_particle: per_particle(solver.gpu_bytes()),
            grid_bytes_per_particle: per_particle(solver.boundary_and_grid_bytes().1),
            boundary_bytes_per_particle: per_particle(solver.boundary_and_grid_bytes().0),
            phase_ms,
            max_density_ratio,
            compressed_over_5pct: compressed,
            cpu_reference_ms_per_step: None,
            cpu_reference_avg_iterations: None,
            speedup_vs_cpu_reference: None,
        };
        if n == smallest {
            // The CPU reference (f64, one thread) continues from the GPU's warmed-up state for
            // a few steps; the ratio compares time per step, normalised by PCISPH iterations
            // since both solvers then face the same state.
            let mut cpu = CpuSolver::from_snapshot(&setup, &snap, after.time as f64);
            let cpu_steps = 3;
            let mut cpu_iterations = 0;
            let t0 = Instant::now();
            for _ in 0..cpu_steps {
                cpu_iterations += cpu.step(1.0).iterations;
            }
            let ms = t0.elapsed().as_secs_f64() * 1e3 / cpu_steps as f64;
            row.cpu_reference_ms_per_step = Some(ms);
            row.cpu_reference_avg_iterations = Some(cpu_iterations as f64 / cpu_steps as f64);
            row.speedup_vs_cpu_reference = Some(ms / (1e3 / row.steps_per_s));
        }
        if progress {
            eprintln!("{}", format_row(&row));
        }
        rows.push(row);
    }
    Ok(SphBenchReport {
        adapter: ctx.summary.clone(),
        scene: "dam break (Martin & Moyce column a=0.2 m, 2a high, in a 4a tank)",
        dt_max_s: opts.dt_max,
        rows,
    })
}

fn format_row(r: &SphBenchRow) -> String {
    let phases: Vec<String> = r
        .phase_ms
        .iter()
        .map(|(p, ms)| format!("{p} {ms:.1}"))
        .collect();
    format!(
        "{:>8} {:>8} {:>7.2} {:>9.2} {:>12.3e} {:>5.0} ({:>3.0} grid, {:>3.0} boundary) {:>8.3} {:>7.2}%  {}{}",
        r.particles,
        r.steps,
        r.avg_iterations,
        r.steps_per_s,
        r.particle_steps_per_s,
        r.gpu_bytes_per_particle,
        r.grid_bytes_per_particle,
        r.boundary_bytes_per_particle,
        r.max_density_ratio,
        100.0 * r.compressed_over_5pct,
        phases.join(", "),
        match (r.cpu_reference_ms_per_step, r.speedup_vs_cpu_reference) {
            (Some(ms), Some(x)) => format!(
                "; CPU reference (f64, 1 thread) {ms:.0} ms/step at {:.1} iterations: GPU/CPU speed {x:.2}",
                r.cpu_reference_avg_iterations.unwrap_or(0.0)
            ),
            _ => String::new(),
        }
    )
}

/// A plain-text table of the report.
pub fn format_report(r: &SphBenchReport) -> String {
    let mut s = format!(
        "adapter: {} ({}, {}); {}; dt_max {} s\n{:>8} {:>8} {:>7} {:>9} {:>12} {:>31} {:>8} {:>8}  GPU ms per phase of one step\n",
        r.adapter.name,
        r.adapter.backend,
        r.adapter.device_type,
        r.scene,
        r.dt_max_s,
        "fluid",
        "steps",
        "iter",
        "steps/s",
        "part-steps/s",
        "B/part",
        "ρmax/ρ0",
        ">5%"
    );
    for row in &r.rows {
        s.push_str(&format_row(row));
        s.push('\n');
    }
    s
}
