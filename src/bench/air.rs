//! `sphlux bench air`: the air step on the GPU, per phase. Today one phase, the pressure
//! projection (Alg. 4.1 line 11): ms per solve and CG iterations to the residual with and
//! without the multigrid preconditioner, on a closed box of n³ cells holding a random
//! divergent velocity field (the worst case for the solve: every wavelength present). The
//! other phases of the air step join as further [`AirPhase`] rows. Times are wall-clock
//! (submit to the readback of the solve's 64-byte report; llvmpipe's timestamps are not
//! usable); nothing here asserts a time.

use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::air::gpu::projection::{Projection, ProjectionOptions};
use crate::air::gpu::AirBuffers;
use crate::air::pressure::Preconditioner;
use crate::air::{AirFields, AirGrid, AirParams, Axis, FaceBoundary};
use crate::gpu::{GpuContext, GpuOptions};

/// Options of `sphlux bench air`.
#[derive(Clone, Debug)]
pub struct AirBenchOptions {
    /// Cells per axis of the box.
    pub sizes: Vec<u32>,
    /// Solves measured per size and preconditioner (after one warm-up solve).
    pub steps: u32,
    /// Relative residual the solve stops at.
    pub tolerance: f64,
    /// Most CG iterations per solve.
    pub max_iterations: u32,
}

impl Default for AirBenchOptions {
    fn default() -> Self {
        AirBenchOptions {
            sizes: vec![32, 64],
            steps: 3,
            tolerance: AirParams::default().pressure_tolerance,
            max_iterations: 1000,
        }
    }
}

/// One measured phase of the air step.
#[derive(Serialize, Debug, Clone)]
pub struct AirPhase {
    pub phase: String,
    /// Variant of the phase (the projection's preconditioner).
    pub variant: String,
    /// Wall ms per run of the phase.
    pub ms: f64,
    /// Solver iterations per run (0 where the phase does not iterate).
    pub iterations: f64,
    /// Relative residual of the last run (0 where the phase does not iterate).
    pub relative_residual: f64,
    /// Iterations recorded into the last command buffer.
    pub recorded: u32,
}

#[derive(Serialize, Debug, Clone)]
pub struct AirBenchRow {
    pub size: u32,
    pub cells: u32,
    pub multigrid_levels: usize,
    pub phases: Vec<AirPhase>,
}

#[derive(Serialize, Debug)]
pub struct AirBenchReport {
    pub adapter: crate::gpu::AdapterSummary,
    pub scene: &'static str,
    pub tolerance: f64,
    pub rows: Vec<AirBenchRow>,
}

/// The benchmark box: n³ cells of 0.1 m, closed, a random divergent velocity (fixed seed).
pub fn divergent_box(n: u32) -> (AirGrid, AirFields<f32>) {
    let grid = AirGrid::new(
        DVec3::ZERO,
        DVec3::splat(n as f64 * 0.1),
        0.05,
        2,
        [FaceBoundary::Closed; 6],
    );
    let mut f = AirFields::<f32>::uniform(&grid, 20.0, 0.0);
    let mut s = 0x2545_f491_4f6c_dd1du64;
    for a in 0..3 {
        for (fi, u) in f.velocity[a].iter_mut().enumerate() {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let (i, j, k) = grid.face_coords(Axis::ALL[a], fi);
            let idx = [i, j, k];
            if idx[a] > 0 && idx[a] < grid.dims[a] as usize {
                *u = ((s >> 40) as f32 / (1u32 << 24) as f32) - 0.5;
            }
        }
    }
    (grid, f)
}

fn projection_phase(
    ctx: &GpuContext,
    air: &AirBuffers,
    fields: &AirFields<f32>,
    opts: &AirBenchOptions,
    preconditioner: Preconditioner,
) -> anyhow::Result<(AirPhase, usize)> {
    let mut projection = Projection::new(
        ctx,
        air,
        &ProjectionOptions {
            preconditioner,
            recorded_iterations: opts.max_iterations,
        },
    )?;
    // Warm-up: the maximum recorded, then the policy (a few more than needed).
    air.upload(ctx, fields);
    let first = projection.run(ctx)?;
    let next = crate::air::gpu::projection::next_recorded_iterations(&first, opts.max_iterations);
    projection.set_recorded_iterations(ctx, next);
    let (mut ms, mut iterations, mut last) = (0.0, 0u64, first);
    for _ in 0..opts.steps.max(1) {
        air.upload(ctx, fields);
        let t0 = Instant::now();
        last = projection.run(ctx)?;
        ms += t0.elapsed().as_secs_f64() * 1e3;
        iterations += last.iterations as u64;
    }
    let steps = opts.steps.max(1) as f64;
    Ok((
        AirPhase {
            phase: "projection".into(),
            variant: match preconditioner {
                Preconditioner::None => "CG".into(),
                Preconditioner::Multigrid => "MG-PCG".into(),
            },
            ms: ms / steps,
            iterations: iterations as f64 / steps,
            relative_residual: last.relative_residual as f64,
            recorded: last.recorded,
        },
        projection.level_count(),
    ))
}

pub fn run(
    gpu: &GpuOptions,
    opts: &AirBenchOptions,
    progress: bool,
) -> anyhow::Result<AirBenchReport> {
    let ctx = GpuContext::new_headless(gpu)?;
    let params = AirParams {
        pressure_tolerance: opts.tolerance,
        pressure_max_iterations: opts.max_iterations,
        ..Default::default()
    };
    let mut rows = Vec::new();
    for &n in &opts.sizes {
        let (grid, fields) = divergent_box(n.max(1));
        let air = AirBuffers::new(&ctx, &grid, &params, &[], &fields);
        let mut row = AirBenchRow {
            size: n,
            cells: grid.cell_count() as u32,
            multigrid_levels: 1,
            phases: Vec::new(),
        };
        for pc in [Preconditioner::None, Preconditioner::Multigrid] {
            if progress {
                eprintln!("bench air: {n}³, projection {pc:?} ...");
            }
            let (phase, levels) = projection_phase(&ctx, &air, &fields, opts, pc)?;
            row.multigrid_levels = row.multigrid_levels.max(levels);
            row.phases.push(phase);
        }
        if progress {
            eprint!("{}", format_row(&row));
        }
        rows.push(row);
    }
    Ok(AirBenchReport {
        adapter: ctx.summary.clone(),
        scene: "closed box of n³ cells, random divergent face velocities",
        tolerance: opts.tolerance,
        rows,
    })
}

fn format_row(r: &AirBenchRow) -> String {
    let mut s = String::new();
    for p in &r.phases {
        s.push_str(&format!(
            "{:>5}³ {:>9} {:>12} {:>8} {:>10.2} {:>8.1} {:>9} {:>10.2e} {:>10.2}\n",
            r.size,
            r.cells,
            p.phase,
            p.variant,
            p.ms,
            p.iterations,
            p.recorded,
            p.relative_residual,
            if p.iterations > 0.0 {
                p.ms / p.iterations
            } else {
                0.0
            },
        ));
    }
    s
}

/// A plain-text table of the report.
pub fn format_report(r: &AirBenchReport) -> String {
    let mut s = format!(
        "adapter: {} ({}, {}); {}; tolerance {:e}\n{:>6} {:>9} {:>12} {:>8} {:>10} {:>8} {:>9} {:>10} {:>10}\n",
        r.adapter.name,
        r.adapter.backend,
        r.adapter.device_type,
        r.scene,
        r.tolerance,
        "grid",
        "cells",
        "phase",
        "variant",
        "ms/run",
        "iter",
        "recorded",
        "‖r‖/‖b‖",
        "ms/iter"
    );
    for row in &r.rows {
        s.push_str(&format_row(row));
    }
    s
}
