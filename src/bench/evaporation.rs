//! `sphlux bench evaporation`: the columns of the dissertation's Table 4.1 (SPH, grid,
//! neighbour search, heat, evaporation, time step) for the ch. 4 scenes, beside the thesis's
//! figures on a GTX Titan, and the coupling's share of the SPH step.
//!
//! **What is timed.** Each scene is loaded as the main command loads it ([`crate::scene::load`],
//! then `--set`) and built as `runtime::source` builds a run: the solver with room for the
//! phase coupling's emitted particles, the [`AirSim`] and the [`PhaseSim`] on its buffers, but
//! neither attached, so that the SPH step timed is the solver alone (an attached extension
//! would be recorded after every step inside it). After the warm-up (whole coupled steps),
//! each measured step is one SPH step recorded phase by phase ([`SphPhase::ALL`],
//! [`GpuSolver::encode_step_phase`]), then one air step phase by phase ([`AirPhase::ALL`],
//! [`AirSim::encode_phase`]), then one phase step stage by stage ([`PhaseStage::ALL`],
//! [`PhaseSim::encode_stage`]): each recorded alone, submitted and waited for. A time is wall
//! clock from recording to the end of the wait (llvmpipe's timestamp queries are wrong for
//! some passes, so there are no GPU times here); the figures are medians over the measured
//! steps. As many steps again time each of the three steps whole, in one command buffer each
//! (the "one batch" line). Between steps the air adapts the CG iterations it records
//! (`StepExtension::after_batch`), as a coupled run does.
//!
//! **The columns** (Table 4.1 "Run time per step (ms)"):
//! - *Ptcl*: the SPH step, the sum of its phases (time step, neighbour grid, density, non-pressure
//!   forces, PCISPH, integration).
//! - *Grid*: the air step without its heat exchange: step arguments, classify, forces, advection,
//!   diffusion, projection (Alg. 4.1 lines 7–11).
//! - *Neigh*: the thesis's neighbour searches of the coupling. Ours has none of its own: the air
//!   and the phase passes read the SPH step's neighbour grid, so the column shows the SPH step's
//!   grid build, in brackets, as part of Ptcl and not of the coupling.
//! - *Heat*: "heat transfer and interpolation": the air's heat exchange (line 13) and the texel
//!   temperatures interpolated from the rigid particles (line 14).
//! - *Eva*: the other phase stages: wetting history, particle evaporation, Alg. 4.2, emission,
//!   merging (lines 15–18).
//! - *dτ*: the simulated time step [ms] (median of the measured steps), not a run time.
//!
//! The coupling is Heat + Eva (the thesis's is Neigh + Heat + Eva), beside its ratio to Ptcl in
//! %; the air and phase steps together (Grid + Heat + Eva) beside the same ratio. The thesis's
//! rows are [`THESIS_TABLE_4_1`]. Counts that do not depend on the hardware come with each row
//! (particles before and after, boundary particles, air cells, texels, charts, seeds).
//!
//! Nothing here asserts a time.

use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;

use crate::air::sim::{AirPhase, AirSim};
use crate::gpu::{GpuContext, GpuOptions};
use crate::phase::sim::{PhaseSim, PhaseStage};
use crate::settings::{apply_overrides, Settings};
use crate::sim::gpu::{GpuSolver, SphPhase, StepExtension};

use super::{median, ratio};

/// The ch. 4 scenes of Table 4.1, in the table's order.
pub const DEFAULT_SCENES: [&str; 4] = [
    "evaporating_drop",
    "steamed_mirror",
    "mirror_condensation",
    "cold_glass",
];

/// Options of `sphlux bench evaporation`.
#[derive(Clone, Debug)]
pub struct EvaporationBenchOptions {
    /// Scene names or files.
    pub scenes: Vec<String>,
    /// Steps measured per scene (the medians are over these).
    pub steps: u32,
    /// Whole coupled steps before measuring.
    pub warmup_steps: u32,
    /// Settings overrides for every scene, as with the main command.
    pub overrides: Vec<String>,
}

impl Default for EvaporationBenchOptions {
    fn default() -> Self {
        EvaporationBenchOptions {
            scenes: DEFAULT_SCENES.iter().map(|s| s.to_string()).collect(),
            steps: 3,
            warmup_steps: 3,
            overrides: Vec::new(),
        }
    }
}

/// One row of Table 4.1 (Hochstetter 2018, Sec. 4.6: GTX Titan, 6 GiB, CUDA 8.0). `None` is the
/// table's "–".
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct ThesisRow {
    pub scene: &'static str,
    /// The built-in scene that stands for it here.
    pub ours: &'static str,
    /// '#Ptcl', '#RigPtcl'.
    pub particles: Option<u32>,
    pub rigid_particles: u32,
    /// '#Cell' (cells per axis) and '#Texel' (texels per axis of the texture).
    pub cells_per_axis: u32,
    pub texels_per_axis: Option<u32>,
    /// 'Ptcl', 'Grid', 'Neigh', 'Heat', 'Eva' [ms per step] and 'dτ' [ms].
    pub ptcl_ms: Option<f64>,
    pub grid_ms: f64,
    pub neigh_ms: Option<f64>,
    pub heat_ms: f64,
    pub eva_ms: f64,
    pub dtau_ms: f64,
}

impl ThesisRow {
    /// Neigh + Heat + Eva ("the coupling between air and liquid phase").
    pub fn coupling_ms(&self) -> f64 {
        self.neigh_ms.unwrap_or(0.0) + self.heat_ms + self.eva_ms
    }

    /// The coupling over the SPH step in % (`None` without particles).
    pub fn coupling_over_ptcl_pct(&self) -> Option<f64> {
        self.ptcl_ms.map(|p| 100.0 * ratio(self.coupling_ms(), p))
    }
}

/// Table 4.1 of the dissertation, row by row. The text gives the coupling as 9, 53, 31, 56 and
/// 95 ms; the columns of the "Drop" row add up to 43 ms, not 53 (the text's 53 ms would be 294 %
/// of its SPH step): [`ThesisRow::coupling_ms`] is the sum of the columns.
pub const THESIS_TABLE_4_1: [ThesisRow; 5] = [
    ThesisRow {
        scene: "Drop (no tex)",
        ours: "evaporating_drop",
        particles: Some(1207),
        rigid_particles: 5108,
        cells_per_axis: 64,
        texels_per_axis: None,
        ptcl_ms: Some(18.0),
        grid_ms: 65.0,
        neigh_ms: Some(2.0),
        heat_ms: 6.0,
        eva_ms: 1.0,
        dtau_ms: 4.0,
    },
    ThesisRow {
        scene: "Drop",
        ours: "evaporating_drop",
        particles: Some(1207),
        rigid_particles: 5108,
        cells_per_axis: 64,
        texels_per_axis: Some(512),
        ptcl_ms: Some(18.0),
        grid_ms: 65.0,
        neigh_ms: Some(11.0),
        heat_ms: 6.0,
        eva_ms: 26.0,
        dtau_ms: 4.0,
    },
    ThesisRow {
        scene: "SCA Logo Tex",
        ours: "steamed_mirror",
        particles: None,
        rigid_particles: 28_000,
        cells_per_axis: 64,
        texels_per_axis: Some(1024),
        ptcl_ms: None,
        grid_ms: 60.0,
        neigh_ms: None,
        heat_ms: 16.0,
        eva_ms: 15.0,
        dtau_ms: 5.0,
    },
    ThesisRow {
        scene: "SCA Logo",
        ours: "mirror_condensation",
        particles: Some(135),
        rigid_particles: 28_000,
        cells_per_axis: 64,
        texels_per_axis: Some(1024),
        ptcl_ms: Some(13.0),
        grid_ms: 60.0,
        neigh_ms: Some(8.0),
        heat_ms: 17.0,
        eva_ms: 31.0,
        dtau_ms: 5.0,
    },
    ThesisRow {
        scene: "Glass",
        ours: "cold_glass",
        particles: Some(174_000),
        rigid_particles: 89_000,
        cells_per_axis: 64,
        texels_per_axis: Some(1024),
        ptcl_ms: Some(210.0),
        grid_ms: 31.0,
        neigh_ms: Some(32.0),
        heat_ms: 23.0,
        eva_ms: 40.0,
        dtau_ms: 2.0,
    },
];

/// A thesis row with its derived figures, as the report carries it.
#[derive(Serialize, Debug, Clone)]
pub struct ThesisFigures {
    #[serde(flatten)]
    pub row: ThesisRow,
    pub coupling_ms: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coupling_over_ptcl_pct: Option<f64>,
}

impl From<&ThesisRow> for ThesisFigures {
    fn from(row: &ThesisRow) -> Self {
        ThesisFigures {
            row: *row,
            coupling_ms: row.coupling_ms(),
            coupling_over_ptcl_pct: row.coupling_over_ptcl_pct(),
        }
    }
}

/// The thesis's rows a scene stands for (matched by the scene's name).
pub fn thesis_rows(scene: &str) -> Vec<ThesisFigures> {
    THESIS_TABLE_4_1
        .iter()
        .filter(|r| r.ours == scene)
        .map(ThesisFigures::from)
        .collect()
}

/// One phase or stage: the median wall ms of recording it alone to the end of the wait.
#[derive(Serialize, Debug, Clone)]
pub struct PhaseTime {
    pub phase: String,
    pub wall_ms: f64,
}

/// Table 4.1's columns for one of our scenes (medians, ms per step).
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct Columns {
    /// The SPH step (the sum of its phases).
    pub ptcl_ms: f64,
    /// The air step but its heat exchange.
    pub grid_ms: f64,
    /// The SPH step's neighbour grid (part of `ptcl_ms`; the coupling reads it).
    pub neigh_ms: f64,
    /// The air's heat exchange and the texel temperatures.
    pub heat_ms: f64,
    /// The other phase stages.
    pub eva_ms: f64,
    /// The simulated time step [ms].
    pub dtau_ms: f64,
}

/// One scene of the report.
#[derive(Serialize, Debug, Clone)]
pub struct EvaporationRow {
    /// The scene's name and where it came from.
    pub scene: String,
    pub source: String,
    /// Live fluid particles before the first measured step and after the last; room for.
    pub particles: u32,
    pub particles_after: u32,
    pub particle_capacity: u32,
    pub boundary_particles: u32,
    /// SPH neighbour-grid cells (edge h).
    pub sph_cells: u64,
    /// The air grid: cells per axis, all cells, and those neither solid nor inlet at set-up.
    pub air_dims: [u32; 3],
    pub air_cells_total: u64,
    pub air_cells: u64,
    /// Texels, charts and emission seeds of the atlas.
    pub texels: u64,
    pub charts: u64,
    pub seeds: u64,
    /// Steps measured (medians over these).
    pub steps: u32,
    /// The SPH step, the air step and the phase step, phase by phase.
    pub sph_phases: Vec<PhaseTime>,
    pub air_phases: Vec<PhaseTime>,
    pub phase_stages: Vec<PhaseTime>,
    /// Table 4.1's columns.
    pub columns: Columns,
    /// Heat + Eva, and its ratio to Ptcl in %.
    pub coupling_ms: f64,
    pub coupling_over_sph_pct: f64,
    /// Grid + Heat + Eva (the air and phase steps together), and its ratio to Ptcl in %.
    pub air_phase_ms: f64,
    pub air_phase_over_sph_pct: f64,
    /// Each step whole in one command buffer (wall to the end of the wait, median).
    pub sph_step_batch_ms: f64,
    pub air_step_batch_ms: f64,
    pub phase_step_batch_ms: f64,
    /// The thesis's rows this scene stands for (none for a scene of another name).
    pub thesis: Vec<ThesisFigures>,
}

#[derive(Serialize, Debug)]
pub struct EvaporationBenchReport {
    pub adapter: crate::gpu::AdapterSummary,
    pub thesis_device: &'static str,
    pub scenes: Vec<EvaporationRow>,
}

/// A scene's solver with its air and phase coupling built as a run builds them
/// (`runtime::source`), not attached.
struct Coupled {
    solver: GpuSolver,
    air: Arc<AirSim>,
    phase: PhaseSim,
    air_cells: u64,
}

/// Builds `settings` as a run does (`runtime::build_coupled`), without attaching the air and
/// the phase coupling to the solver.
fn build(ctx: &GpuContext, settings: &Settings) -> anyhow::Result<Coupled> {
    anyhow::ensure!(
        settings.simulation.enabled,
        "the scene is not simulated (simulation.enabled = false)"
    );
    anyhow::ensure!(
        settings.air.enabled,
        "the scene has no air (air.enabled = false)"
    );
    anyhow::ensure!(
        settings.phase.enabled,
        "the scene has no phase coupling (phase.enabled = false)"
    );
    let built = crate::runtime::build_coupled(ctx, settings)?;
    let air = built
        .air
        .context("the scene has no air (air.enabled = false)")?;
    let phase = built
        .phase
        .context("the phase coupling was not built (phase.enabled needs air.enabled)")?;
    let air_cells = air.setup.air_cell_count() as u64;
    Ok(Coupled {
        solver: built.solver,
        air,
        phase,
        air_cells,
    })
}

/// Records `record` alone, submits it and waits: wall ms, recording included.
fn wall(ctx: &GpuContext, record: impl FnOnce(&mut wgpu::CommandEncoder)) -> anyhow::Result<f64> {
    let t0 = Instant::now();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    record(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
    ctx.wait_idle()?;
    Ok(t0.elapsed().as_secs_f64() * 1e3)
}

/// The wall medians of `times` (one list per phase) named by `names`.
fn phase_times(names: impl Iterator<Item = &'static str>, times: &[Vec<f64>]) -> Vec<PhaseTime> {
    names
        .zip(times)
        .map(|(n, t)| PhaseTime {
            phase: n.into(),
            wall_ms: median(t),
        })
        .collect()
}

fn sum(p: &[PhaseTime], which: impl Fn(&str) -> bool) -> f64 {
    p.iter()
        .filter(|p| which(&p.phase))
        .map(|p| p.wall_ms)
        .sum()
}

/// Table 4.1's columns from the phases' medians (see the module documentation).
pub fn columns(sph: &[PhaseTime], air: &[PhaseTime], phase: &[PhaseTime], dtau_ms: f64) -> Columns {
    let heat = AirPhase::Heat.name();
    let texel_temperature = PhaseStage::TexelTemperature.name();
    Columns {
        ptcl_ms: sum(sph, |_| true),
        grid_ms: sum(air, |p| p != heat),
        neigh_ms: sum(sph, |p| p == SphPhase::Grid.name()),
        heat_ms: sum(air, |p| p == heat) + sum(phase, |p| p == texel_temperature),
        eva_ms: sum(phase, |p| p != texel_temperature),
        dtau_ms,
    }
}

/// One scene: warm-up, then `opts.steps` measured steps phase by phase and as many whole.
fn scene_row(
    ctx: &GpuContext,
    name: &str,
    opts: &EvaporationBenchOptions,
    progress: bool,
) -> anyhow::Result<EvaporationRow> {
    let loaded = crate::scene::load(name)?;
    let settings = apply_overrides(loaded.settings, &opts.overrides)?;
    let Coupled {
        mut solver,
        air,
        phase,
        air_cells,
    } = build(ctx, &settings).with_context(|| format!("bench evaporation: {name}"))?;
    let grid = air.setup.grid;
    if progress {
        eprintln!(
            "bench evaporation: {name} ({} particles, {} boundary, {}×{}×{} air cells, {} texels, \
             {} seeds), {} warm-up steps ...",
            solver.particle_count(),
            solver.boundary_count(),
            grid.dims.x,
            grid.dims.y,
            grid.dims.z,
            phase.atlas.texel_count(),
            phase.atlas.seeds.len(),
            opts.warmup_steps
        );
    }
    // A far target: every recorded step runs.
    let far = 1e6;
    let whole_step = |solver: &mut GpuSolver| -> anyhow::Result<[f64; 3]> {
        let t0 = Instant::now();
        solver.run_batch(ctx, 1, far, None)?;
        let sph = t0.elapsed().as_secs_f64() * 1e3;
        let a = wall(ctx, |e| air.encode_step(e))?;
        let p = wall(ctx, |e| phase.encode_step(e))?;
        air.after_batch(ctx)?;
        Ok([sph, a, p])
    };
    for _ in 0..opts.warmup_steps {
        whole_step(&mut solver)?;
    }
    let particles = solver.particle_count();
    let steps = opts.steps.max(1) as usize;
    let mut sph = vec![Vec::with_capacity(steps); SphPhase::ALL.len()];
    let mut air_t = vec![Vec::with_capacity(steps); AirPhase::ALL.len()];
    let mut phase_t = vec![Vec::with_capacity(steps); PhaseStage::ALL.len()];
    let mut dt = Vec::with_capacity(steps);
    for s in 0..steps {
        solver.begin_phased_step(ctx, far);
        for (i, &p) in SphPhase::ALL.iter().enumerate() {
            sph[i].push(wall(ctx, |e| solver.encode_step_phase(p, e))?);
        }
        let state = solver.end_phased_step(ctx)?;
        dt.push(state.dt as f64 * 1e3);
        for (i, &p) in AirPhase::ALL.iter().enumerate() {
            air_t[i].push(wall(ctx, |e| air.encode_phase(p, e))?);
        }
        for (i, &p) in PhaseStage::ALL.iter().enumerate() {
            phase_t[i].push(wall(ctx, |e| phase.encode_stage(p, e))?);
        }
        air.after_batch(ctx)?;
        if progress {
            let total = |t: &[Vec<f64>]| t.iter().map(|t| t[s]).sum::<f64>();
            eprintln!(
                "bench evaporation: {name} step {}: SPH {:.1} ms, air {:.1} ms, phase {:.1} ms",
                s + 1,
                total(&sph),
                total(&air_t),
                total(&phase_t)
            );
        }
    }
    let mut whole = [
        Vec::with_capacity(steps),
        Vec::with_capacity(steps),
        Vec::with_capacity(steps),
    ];
    for _ in 0..steps {
        for (w, t) in whole.iter_mut().zip(whole_step(&mut solver)?) {
            w.push(t);
        }
    }
    let particles_after = solver.read_live_count(ctx)?;
    let sph_phases = phase_times(SphPhase::ALL.iter().map(|p| p.name()), &sph);
    let air_phases = phase_times(AirPhase::ALL.iter().map(|p| p.name()), &air_t);
    let phase_stages = phase_times(PhaseStage::ALL.iter().map(|p| p.name()), &phase_t);
    let columns = columns(&sph_phases, &air_phases, &phase_stages, median(&dt));
    let coupling_ms = columns.heat_ms + columns.eva_ms;
    let air_phase_ms = columns.grid_ms + coupling_ms;
    let sph_dims = solver.coupling_sources().grid_dims;
    let scene = settings.name.clone();
    Ok(EvaporationRow {
        thesis: thesis_rows(&scene),
        scene,
        source: loaded.source,
        particles,
        particles_after,
        particle_capacity: solver.particles.capacity,
        boundary_particles: solver.boundary_count(),
        sph_cells: sph_dims.x as u64 * sph_dims.y as u64 * sph_dims.z as u64,
        air_dims: grid.dims.to_array(),
        air_cells_total: grid.cell_count() as u64,
        air_cells,
        texels: phase.atlas.texel_count() as u64,
        charts: phase.atlas.charts.len() as u64,
        seeds: phase.atlas.seeds.len() as u64,
        steps: steps as u32,
        sph_phases,
        air_phases,
        phase_stages,
        coupling_ms,
        coupling_over_sph_pct: 100.0 * ratio(coupling_ms, columns.ptcl_ms),
        air_phase_ms,
        air_phase_over_sph_pct: 100.0 * ratio(air_phase_ms, columns.ptcl_ms),
        columns,
        sph_step_batch_ms: median(&whole[0]),
        air_step_batch_ms: median(&whole[1]),
        phase_step_batch_ms: median(&whole[2]),
    })
}

pub fn run(
    gpu: &GpuOptions,
    opts: &EvaporationBenchOptions,
    progress: bool,
) -> anyhow::Result<EvaporationBenchReport> {
    let ctx = GpuContext::new_headless(gpu)?;
    let mut scenes = Vec::new();
    for name in &opts.scenes {
        let row = scene_row(&ctx, name, opts, progress)?;
        if progress {
            eprint!("{}", format_row(&row));
        }
        scenes.push(row);
    }
    Ok(EvaporationBenchReport {
        adapter: ctx.summary.clone(),
        thesis_device: "NVIDIA GeForce GTX Titan (6 GiB), CUDA 8.0 (Table 4.1)",
        scenes,
    })
}

fn ms(x: Option<f64>) -> String {
    x.map_or("–".into(), |x| format!("{x:.2}"))
}

fn format_row(r: &EvaporationRow) -> String {
    let [x, y, z] = r.air_dims;
    let mut s = format!(
        "{} ({}): {} particles ({} after, room for {}), {} boundary, {} SPH cells; {x}×{y}×{z} air \
         grid ({} cells, {} air); {} texels on {} charts, {} seeds; median of {} steps\n",
        r.scene,
        r.source,
        r.particles,
        r.particles_after,
        r.particle_capacity,
        r.boundary_particles,
        r.sph_cells,
        r.air_cells_total,
        r.air_cells,
        r.texels,
        r.charts,
        r.seeds,
        r.steps
    );
    let c = &r.columns;
    s.push_str(&format!(
        "  {:<22} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>9} {:>7}\n",
        "", "Ptcl", "Grid", "Neigh", "Heat", "Eva", "dτ", "coupling", "/Ptcl"
    ));
    s.push_str(&format!(
        "  {:<22} {:>8.2} {:>8.2} {:>8} {:>8.2} {:>8.2} {:>8.2} {:>9.2} {:>5.0} %\n",
        "ours",
        c.ptcl_ms,
        c.grid_ms,
        format!("({:.2})", c.neigh_ms),
        c.heat_ms,
        c.eva_ms,
        c.dtau_ms,
        r.coupling_ms,
        r.coupling_over_sph_pct
    ));
    for t in &r.thesis {
        let row = &t.row;
        s.push_str(&format!(
            "  {:<22} {:>8} {:>8.2} {:>8} {:>8.2} {:>8.2} {:>8.2} {:>9.2} {:>7}\n",
            format!("thesis {}", row.scene),
            ms(row.ptcl_ms),
            row.grid_ms,
            ms(row.neigh_ms),
            row.heat_ms,
            row.eva_ms,
            row.dtau_ms,
            t.coupling_ms,
            t.coupling_over_ptcl_pct
                .map_or("–".into(), |p| format!("{p:.0} %"))
        ));
    }
    let line = |what: &str, p: &[PhaseTime]| {
        let parts: Vec<String> = p
            .iter()
            .map(|p| format!("{} {:.2}", p.phase, p.wall_ms))
            .collect();
        let total: f64 = p.iter().map(|p| p.wall_ms).sum();
        format!("  {what}: {} (sum {total:.2})\n", parts.join(", "))
    };
    s.push_str(&line("SPH step", &r.sph_phases));
    s.push_str(&line("air step", &r.air_phases));
    s.push_str(&line("phase step", &r.phase_stages));
    s.push_str(&format!(
        "  air + phase {:.2} ms = {:.0} % of the SPH step; each step in one batch: SPH {:.2}, \
         air {:.2}, phase {:.2} ms\n",
        r.air_phase_ms,
        r.air_phase_over_sph_pct,
        r.sph_step_batch_ms,
        r.air_step_batch_ms,
        r.phase_step_batch_ms
    ));
    s
}

/// A plain-text table of the report.
pub fn format_report(r: &EvaporationBenchReport) -> String {
    let mut s = format!(
        "adapter: {} ({}, {}); thesis: {}\nTable 4.1 columns, ms per step (wall, median): Ptcl = \
         SPH step, Grid = air step but heat, Neigh = SPH neighbour grid (in Ptcl), Heat = air \
         heat + texel temperature, Eva = the other phase stages, dτ = time step; coupling = \
         Heat + Eva (thesis: Neigh + Heat + Eva)\n",
        r.adapter.name, r.adapter.backend, r.adapter.device_type, r.thesis_device
    );
    for row in &r.scenes {
        s.push_str(&format_row(row));
    }
    s
}
