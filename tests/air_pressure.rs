//! The pressure projection of the air grid (Alg. 4.1 line 11; design note G1): the GPU
//! MG-PCG against its f64 twin, the divergence left after it, the GPU-side stop, the
//! preconditioner's effect, determinism, and the f64 solve on analytic Poisson problems.

use glam::DVec3;
use sphlux::air::gpu::projection::{next_recorded_iterations, ARGS_STRIDE};
use sphlux::air::gpu::projection::{GpuPressureReport, Projection, ProjectionOptions};
use sphlux::air::gpu::AirBuffers;
use sphlux::air::pressure;
use sphlux::air::pressure::multigrid::{self, Preconditioner};
use sphlux::air::{AirFields, AirGrid, AirParams, Axis, CellKind, FaceBoundary};
use sphlux::gpu::GpuContext;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default()).expect("a GPU adapter (lavapipe in CI)")
}

/// An n³ grid with a random divergent velocity on every interior face (and on the faces of
/// an open +y side), optionally a solid ball and an open +y face.
fn case(n: u32, open: bool, solids: bool) -> (AirGrid, AirFields<f64>) {
    let mut faces = [FaceBoundary::Closed; 6];
    if open {
        faces[3] = FaceBoundary::Open;
    }
    let grid = AirGrid::new(DVec3::ZERO, DVec3::splat(n as f64 * 0.1), 0.05, 2, faces);
    let mut f = AirFields::<f64>::uniform(&grid, 20.0, 0.0);
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    for a in 0..3 {
        for (fi, u) in f.velocity[a].iter_mut().enumerate() {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let (i, j, k) = grid.face_coords(Axis::ALL[a], fi);
            let idx = [i, j, k];
            let n_a = grid.dims[a] as usize;
            let interior = idx[a] > 0 && idx[a] < n_a;
            let open_top = open && a == 1 && idx[a] == n_a;
            if interior || open_top {
                *u = ((s >> 33) as f64 / (1u64 << 31) as f64) - 0.5;
            }
        }
    }
    if solids {
        let m = n as i64 / 2;
        for c in 0..grid.cell_count() {
            let (i, j, k) = grid.cell_coords(c);
            let d2 = (i as i64 - m).pow(2) + (j as i64 - m / 2).pow(2) + (k as i64 - m).pow(2);
            if d2 <= (n as i64 / 4).pow(2) {
                f.kind[c] = CellKind::Solid;
            }
        }
        // Walls at rest: u·n = 0 on the faces of solid cells (the forces pass does this).
        for a in 0..3 {
            for fi in 0..grid.face_count(Axis::ALL[a]) {
                let (i, j, k) = grid.face_coords(Axis::ALL[a], fi);
                let mut idx = [i, j, k];
                let hi = idx[a] < grid.dims[a] as usize
                    && f.kind[grid.cell_index(idx[0], idx[1], idx[2])] == CellKind::Solid;
                let lo = idx[a] > 0 && {
                    idx[a] -= 1;
                    f.kind[grid.cell_index(idx[0], idx[1], idx[2])] == CellKind::Solid
                };
                if hi || lo {
                    f.velocity[a][fi] = 0.0;
                }
            }
        }
    }
    (grid, f)
}

fn params(tolerance: f64, max_iterations: u32) -> AirParams {
    AirParams {
        pressure_tolerance: tolerance,
        pressure_max_iterations: max_iterations,
        ..Default::default()
    }
}

struct GpuRun {
    fields: AirFields<f64>,
    phi: Vec<f64>,
    report: GpuPressureReport,
}

fn run_gpu(
    ctx: &GpuContext,
    grid: &AirGrid,
    input: &AirFields<f32>,
    p: &AirParams,
    options: ProjectionOptions,
) -> GpuRun {
    let air = AirBuffers::new(ctx, grid, p, &[], input);
    let projection = Projection::new(ctx, &air, &options).expect("the projection's shaders");
    let report = projection.run(ctx).expect("readback");
    let fields = air.download(ctx).expect("readback").to_f64();
    let phi = air
        .read_f32(ctx, &air.pressure, grid.cell_count())
        .expect("readback")
        .iter()
        .map(|&x| x as f64)
        .collect();
    GpuRun {
        fields,
        phi,
        report,
    }
}

/// One axis's factor of an eigenmode: (θ, i) ↦ value at cell i.
type Mode = Box<dyn Fn(f64, f64) -> f64>;

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

fn max_speed(f: &AirFields<f64>) -> f64 {
    max_abs(f.velocity.iter().flatten().copied())
}

/// G1: max over air cells of |∇·u| Δx / max|u|.
fn g1(grid: &AirGrid, f: &AirFields<f64>) -> f64 {
    let div = pressure::divergence(grid, f);
    let solvable = |c: usize| pressure::is_solvable(grid, &f.kind, c);
    max_abs((0..div.len()).filter(|&c| solvable(c)).map(|c| div[c])) * grid.dx / max_speed(f)
}

/// The true relative residual ‖b − A φ‖ / ‖b‖ of a φ in f64, b from the input fields.
fn true_residual(grid: &AirGrid, input: &AirFields<f64>, phi: &[f64]) -> f64 {
    let rhs = pressure::right_hand_side(grid, input);
    let mut a = vec![0.0; phi.len()];
    pressure::apply_operator(grid, &input.kind, phi, &mut a);
    let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
    norm(&mut rhs.iter().zip(&a).map(|(b, x)| b - x)) / norm(&mut rhs.iter().copied())
}

/// GPU MG-PCG vs its f64 twin on a 14³ grid with a solid ball and an open top, then G1 and
/// the true residual of the GPU's φ.
#[test]
fn gpu_projection_matches_the_f64_twin_with_solids_and_an_open_face() {
    let ctx = gpu();
    let (grid, f) = case(14, true, true);
    let input = f.to_f32();
    let exact = input.to_f64();
    let tol = 1e-5;
    let gpu = run_gpu(
        &ctx,
        &grid,
        &input,
        &params(tol, 100),
        ProjectionOptions {
            preconditioner: Preconditioner::Multigrid,
            recorded_iterations: 100,
        },
    );
    let mut cpu = exact.clone();
    let (phi, cpu_report) =
        pressure::project_with(&grid, &mut cpu, tol, 100, Preconditioner::Multigrid);
    assert!(gpu.report.converged, "{:?}", gpu.report);
    assert!(!gpu.report.singular);
    let di = gpu.report.iterations as i64 - cpu_report.iterations as i64;
    assert!(di.abs() <= 1, "GPU {:?}, CPU {cpu_report:?}", gpu.report);
    // Same algorithm, same stop, same iteration count: they differ by f32 rounding only
    // (about 1e-7 of φ and u measured; ε_f32 = 6e-8 per operation, grown over ~10 CG
    // iterations and the V-cycles), well inside 1e-5. The true residual of the GPU's φ,
    // recomputed in f64, reaches the 1e-5 the solve stops at (f32 carries φ's ~7 digits).
    let phi_scale = max_abs(phi.iter().copied());
    let phi_err = max_abs(gpu.phi.iter().zip(&phi).map(|(a, b)| a - b)) / phi_scale;
    let u_err = max_abs((0..3).flat_map(|a| {
        gpu.fields.velocity[a]
            .iter()
            .zip(&cpu.velocity[a])
            .map(|(x, y)| x - y)
    })) / max_speed(&cpu);
    let residual = true_residual(&grid, &exact, &gpu.phi);
    let g1_gpu = g1(&grid, &gpu.fields);
    eprintln!(
        "14³ solids + open top: GPU {:?}, CPU {cpu_report:?}; φ err {phi_err:.2e}, u err \
         {u_err:.2e}, true residual {residual:.2e}, G1 {g1_gpu:.2e}",
        gpu.report
    );
    assert!(phi_err < 1e-5, "φ: {phi_err:e}");
    assert!(u_err < 1e-5, "u: {u_err:e}");
    assert!(g1_gpu < 1e-4, "G1: {g1_gpu:e}");
    assert!(residual <= 1e-5, "true residual {residual:e}");
    // Faces of solid cells keep u·n = 0 exactly (G2).
    for a in 0..3 {
        for fi in 0..grid.face_count(Axis::ALL[a]) {
            if exact.velocity[a][fi] == 0.0 {
                let (i, j, k) = grid.face_coords(Axis::ALL[a], fi);
                if !pressure::face_is_free(&grid, &exact.kind, Axis::ALL[a], (i, j, k)) {
                    assert_eq!(gpu.fields.velocity[a][fi], 0.0);
                }
            }
        }
    }
}

/// G1 in a closed 16³ box (A singular: mean removal of b and φ), and the true residual.
#[test]
fn closed_box_projection_leaves_no_divergence() {
    let ctx = gpu();
    let (grid, f) = case(16, false, false);
    let input = f.to_f32();
    let exact = input.to_f64();
    let run = run_gpu(
        &ctx,
        &grid,
        &input,
        &params(1e-5, 100),
        ProjectionOptions::default(),
    );
    assert!(
        run.report.singular && run.report.converged,
        "{:?}",
        run.report
    );
    let residual = true_residual(&grid, &exact, &run.phi);
    let g1_gpu = g1(&grid, &run.fields);
    let mean = run.phi.iter().sum::<f64>() / run.phi.len() as f64;
    eprintln!(
        "16³ closed: {:?}; true residual {residual:.2e}, G1 {g1_gpu:.2e}, mean φ {mean:.1e}",
        run.report
    );
    assert!(run.report.relative_residual <= 1e-5);
    assert!(g1_gpu < 1e-4, "G1: {g1_gpu:e}");
    assert!(residual <= 1e-5, "true residual {residual:e}");
    assert!(
        mean.abs() <= 1e-6 * max_abs(run.phi.iter().copied()),
        "{mean}"
    );
}

/// MG-PCG needs far fewer iterations than plain CG (16³, solids, open top).
#[test]
fn the_multigrid_preconditioner_cuts_the_iterations() {
    let ctx = gpu();
    let (grid, f) = case(16, true, true);
    let input = f.to_f32();
    let p = params(1e-5, 400);
    let plain = run_gpu(
        &ctx,
        &grid,
        &input,
        &p,
        ProjectionOptions {
            preconditioner: Preconditioner::None,
            recorded_iterations: 400,
        },
    );
    let mg = run_gpu(
        &ctx,
        &grid,
        &input,
        &p,
        ProjectionOptions {
            preconditioner: Preconditioner::Multigrid,
            recorded_iterations: 400,
        },
    );
    eprintln!("16³: CG {:?}, MG-PCG {:?}", plain.report, mg.report);
    assert!(plain.report.converged && mg.report.converged);
    assert!(
        (mg.report.iterations as f64) < 0.5 * plain.report.iterations as f64,
        "CG {}, MG-PCG {}",
        plain.report.iterations,
        mg.report.iterations
    );
    // Both project the same field.
    let d = max_abs((0..3).flat_map(|a| {
        plain.fields.velocity[a]
            .iter()
            .zip(&mg.fields.velocity[a])
            .map(|(x, y)| x - y)
    })) / max_speed(&plain.fields);
    assert!(d < 1e-4, "{d:e}");
}

/// The control pass stops the recorded iterations: fewer run than recorded and the remaining
/// dispatch arguments are zero; a solve that runs out of recorded iterations says so, and the
/// policy then records the maximum; a zero right-hand side runs none.
#[test]
fn the_control_pass_stops_on_the_gpu() {
    let ctx = gpu();
    let (grid, f) = case(12, true, true);
    let input = f.to_f32();
    let p = params(1e-5, 60);
    let air = AirBuffers::new(&ctx, &grid, &p, &[], &input);
    let projection = Projection::new(
        &ctx,
        &air,
        &ProjectionOptions {
            preconditioner: Preconditioner::Multigrid,
            recorded_iterations: 60,
        },
    )
    .unwrap();
    let report = projection.run(&ctx).unwrap();
    assert!(report.converged, "{report:?}");
    assert!(
        report.iterations > 0 && report.iterations < report.recorded,
        "{report:?}"
    );
    let args: Vec<u32> = bytemuck::cast_slice(
        &sphlux::gpu::read_buffer(&ctx, projection.args(), projection.args().size()).unwrap(),
    )
    .to_vec();
    assert_eq!(args.len(), projection.level_count() * ARGS_STRIDE as usize);
    for l in 0..projection.level_count() {
        assert_eq!(args[l * ARGS_STRIDE as usize], 0, "{args:?}");
    }
    let needed = report.iterations;
    assert_eq!(next_recorded_iterations(&report, 60), needed + 3);

    // Too few recorded: stops there, unconverged and capped.
    air.upload(&ctx, &input);
    projection.set_recorded_iterations(&ctx, 2);
    let short = projection.run(&ctx).unwrap();
    assert_eq!(short.iterations, 2, "{short:?}");
    assert!(!short.converged && short.capped(60), "{short:?}");
    assert!(short.relative_residual > 1e-5);
    assert_eq!(next_recorded_iterations(&short, 60), 60);

    // The field is divergence-free now: nothing to solve.
    projection.set_recorded_iterations(&ctx, 60);
    let _ = projection.run(&ctx).unwrap();
    let zero = AirFields::<f32> {
        velocity: Axis::ALL.map(|a| vec![0.0; grid.face_count(a)]),
        ..air.download(&ctx).unwrap()
    };
    air.upload(&ctx, &zero);
    let none = projection.run(&ctx).unwrap();
    assert_eq!(none.iterations, 0, "{none:?}");
    assert!(none.converged);
    assert_eq!(air.download(&ctx).unwrap().velocity, zero.velocity);
}

/// Two GPU runs of the same projection are bit-identical (fixed-order reductions).
#[test]
fn two_gpu_runs_are_bit_identical() {
    let ctx = gpu();
    let (grid, f) = case(12, false, true);
    let input = f.to_f32();
    let p = params(1e-5, 60);
    let a = run_gpu(&ctx, &grid, &input, &p, ProjectionOptions::default());
    let b = run_gpu(&ctx, &grid, &input, &p, ProjectionOptions::default());
    assert_eq!(a.report, b.report);
    let bits = |r: &GpuRun| -> Vec<u64> {
        r.phi
            .iter()
            .chain(r.fields.velocity.iter().flatten())
            .map(|x| x.to_bits())
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
}

/// The f64 MG-PCG on analytic Poisson problems: sums of discrete eigenmodes of A, so the
/// exact solution is known in closed form (sines with φ = 0 at the ghost centres beyond open
/// faces; cosines, mean-free, in a closed box). λ = Σ_axes 2 (1 − cos θ_a).
#[test]
fn the_f64_mgpcg_solves_manufactured_problems() {
    use std::f64::consts::PI;
    for open in [true, false] {
        let n = 12usize;
        let faces = [if open {
            FaceBoundary::Open
        } else {
            FaceBoundary::Closed
        }; 6];
        let grid = AirGrid::new(DVec3::ZERO, DVec3::splat(n as f64 * 0.1), 0.05, 2, faces);
        let kind = vec![CellKind::Air; grid.cell_count()];
        // Modes (kx, ky, kz, amplitude).
        let modes = [
            (1, 1, 1, 1.0),
            (3, 2, 1, 0.3),
            (5, 7, 4, 0.05),
            (11, 1, 9, 0.02),
        ];
        let (mut exact, mut rhs) = (vec![0.0; grid.cell_count()], vec![0.0; grid.cell_count()]);
        for &(kx, ky, kz, amp) in &modes {
            let ks = [kx as f64, ky as f64, kz as f64];
            // Sines of period 2(n+1) cells vanish at the ghost centres i = −1 and i = n;
            // cosines of period 2n have zero slope at the walls.
            let (theta, f): (Vec<f64>, Mode) = if open {
                (
                    ks.iter().map(|k| PI * k / (n as f64 + 1.0)).collect(),
                    Box::new(|t: f64, i: f64| (t * (i + 1.0)).sin()),
                )
            } else {
                (
                    ks.iter().map(|k| PI * k / n as f64).collect(),
                    Box::new(|t: f64, i: f64| (t * (i + 0.5)).cos()),
                )
            };
            let lambda: f64 = theta.iter().map(|t| 2.0 * (1.0 - t.cos())).sum();
            for c in 0..grid.cell_count() {
                let (i, j, k) = grid.cell_coords(c);
                let v = amp * f(theta[0], i as f64) * f(theta[1], j as f64) * f(theta[2], k as f64);
                exact[c] += v;
                rhs[c] += lambda * v;
            }
        }
        let levels = multigrid::hierarchy(&grid, &kind);
        let (phi, report) =
            multigrid::solve_pcg(&levels, &rhs, 1e-10, 100, Preconditioner::Multigrid);
        let mut phi = phi;
        if !open {
            pressure::remove_mean(&grid, &kind, &mut phi);
        }
        let err =
            max_abs(phi.iter().zip(&exact).map(|(a, b)| a - b)) / max_abs(exact.iter().copied());
        eprintln!("manufactured, open {open}: {report:?}, max error {err:.2e}");
        assert!(report.relative_residual <= 1e-10, "{report:?}");
        assert!(report.iterations <= 20, "{report:?}");
        assert!(err < 1e-8, "{err:e}");
    }
}

/// Sealed air regions: each has its own null space and its own compatibility condition, which
/// its rhs violates by the net inflow of an inlet cell inside it. Two scenes on 12³: (1) a
/// closed box split by a solid wall at i = 5 into two sealed regions, each with an inlet of a
/// different rate; (2) an open-topped box with a hollow solid box in it (a sealed pocket, the
/// air under a container), an inlet in the pocket and one in the open air. One mean over all
/// cells (scene 1) or none (scene 2: an open face elsewhere), the old handling, leaves the
/// system inconsistent and CG stalls; removed per closed region, the f64 twin converges and
/// the divergence left in every cell of a closed region is that region's mean, known in closed
/// form: −Σ (inlet face speeds) / (N_region Δx) (the inflow compresses), and 0 elsewhere.
#[test]
fn sealed_regions_each_get_their_own_null_space() {
    for pocket in [false, true] {
        sealed_regions(pocket);
    }
}

fn sealed_regions(pocket: bool) {
    let (grid, mut f) = case(12, pocket, false);
    for c in 0..grid.cell_count() {
        let (i, j, k) = grid.cell_coords(c);
        let solid = if pocket {
            // The shell of the box [3, 9] x [2, 8] x [3, 9] (cells).
            let inside = |v: usize, lo: usize, hi: usize| (lo..=hi).contains(&v);
            let on = |v: usize, lo: usize, hi: usize| v == lo || v == hi;
            inside(i, 3, 9)
                && inside(j, 2, 8)
                && inside(k, 3, 9)
                && (on(i, 3, 9) || on(j, 2, 8) || on(k, 3, 9))
        } else {
            i == 5
        };
        if solid {
            f.kind[c] = CellKind::Solid;
        }
    }
    // Inlets: (cell, speed out of each face, faces that blow); the first in closed region 0.
    let inlets = if pocket {
        [
            ((6usize, 5usize, 6usize), 0.5, 6usize),
            ((1, 10, 1), 0.2, 1),
        ]
    } else {
        [((2, 6, 6), 0.5, 6), ((9, 6, 6), 0.2, 1)]
    };
    for &((i, j, k), _, _) in &inlets {
        f.kind[grid.cell_index(i, j, k)] = CellKind::Inlet;
    }
    // Faces of solid and inlet cells: walls at rest, then the inlets' outward velocities.
    for a in 0..3 {
        for fi in 0..grid.face_count(Axis::ALL[a]) {
            let (i, j, k) = grid.face_coords(Axis::ALL[a], fi);
            let idx = [i, j, k];
            let cell = |m: usize| {
                let mut c = idx;
                c[a] = m;
                f.kind[grid.cell_index(c[0], c[1], c[2])]
            };
            let n_a = grid.dims[a] as usize;
            let hi = idx[a] < n_a && cell(idx[a]) != CellKind::Air;
            let lo = idx[a] > 0 && cell(idx[a] - 1) != CellKind::Air;
            if hi || lo {
                f.velocity[a][fi] = 0.0;
            }
        }
    }
    let mut inflow = Vec::new();
    for &((i, j, k), speed, faces) in &inlets {
        let sides = [
            (0, true),
            (0, false),
            (1, true),
            (1, false),
            (2, true),
            (2, false),
        ];
        for &(a, up) in sides.iter().take(faces) {
            let mut idx = [i, j, k];
            if up {
                idx[a] += 1;
            }
            let fi = grid.face_index(Axis::ALL[a], idx[0], idx[1], idx[2]);
            f.velocity[a][fi] = if up { speed } else { -speed };
        }
        inflow.push(speed * faces as f64);
    }
    let input = f.to_f32();
    let exact = input.to_f64();
    let regions = pressure::Regions::of_air(&grid, &exact.kind);
    let closed = if pocket { 1 } else { 2 };
    assert_eq!(regions.cells.len(), closed, "sealed regions");
    let solvable = |r: usize| {
        regions.cells[r]
            .iter()
            .filter(|&&c| pressure::is_solvable(&grid, &exact.kind, c))
            .count()
    };
    // The analytic divergence left per region (region 0 is the lower x half, with inlet 0):
    // the inflow compresses, ∇·u < 0.
    let expected: Vec<f64> = (0..closed)
        .map(|r| -inflow[r] / (solvable(r) as f64 * grid.dx))
        .collect();
    let expected_at = |c: usize| {
        expected
            .get(regions.of_cell[c] as usize)
            .copied()
            .unwrap_or(0.0)
    };
    let left = |fields: &AirFields<f64>| {
        let div = pressure::divergence(&grid, fields);
        max_abs(
            (0..div.len())
                .filter(|&c| pressure::is_solvable(&grid, &fields.kind, c))
                .map(|c| div[c] - expected_at(c)),
        ) * grid.dx
            / max_speed(fields)
    };
    // f64: converges and leaves exactly the regions' means.
    let mut cpu = exact.clone();
    let (phi, cpu_report) =
        pressure::project_with(&grid, &mut cpu, 1e-10, 200, Preconditioner::Multigrid);
    let cpu_left = left(&cpu);
    // The old handling (one mean over every solvable cell of a closed grid, none when an open
    // face exists): the same solve stalls.
    let div = pressure::divergence(&grid, &exact);
    let mut global = vec![0.0; grid.cell_count()];
    let all: Vec<usize> = (0..grid.cell_count())
        .filter(|&c| pressure::is_solvable(&grid, &exact.kind, c))
        .collect();
    for &c in &all {
        global[c] = -grid.dx * grid.dx * div[c];
    }
    if !pocket {
        let mean = all.iter().map(|&c| global[c]).sum::<f64>() / all.len() as f64;
        for &c in &all {
            global[c] -= mean;
        }
    }
    let levels = multigrid::hierarchy(&grid, &exact.kind);
    let (_, old) = multigrid::solve_pcg(&levels, &global, 1e-10, 200, Preconditioner::Multigrid);
    eprintln!(
        "sealed regions (pocket {pocket}): expected div {expected:.3?}; f64 {cpu_report:?}, left {cpu_left:.2e}; \
         old handling: {old:?}"
    );
    assert!(
        old.relative_residual.is_nan() || old.relative_residual > 1e-6,
        "the one-mean solve should stall: {old:?}"
    );
    assert!(cpu_report.relative_residual <= 1e-10, "{cpu_report:?}");
    assert!(
        cpu_left < 1e-9,
        "f64 divergence off the region means: {cpu_left:e}"
    );
    // GPU: the same regions (labelled from the solid cells), the twin's φ and u.
    let ctx = gpu();
    let tol = 1e-5;
    let air = AirBuffers::new(&ctx, &grid, &params(tol, 100), &[], &input);
    let projection = Projection::new(&ctx, &air, &ProjectionOptions::default()).unwrap();
    assert_eq!(projection.region_count(), closed);
    let report = projection.run(&ctx).unwrap();
    let fields = air.download(&ctx).unwrap().to_f64();
    let gpu_phi: Vec<f64> = air
        .read_f32(&ctx, &air.pressure, grid.cell_count())
        .unwrap()
        .iter()
        .map(|&x| x as f64)
        .collect();
    let mut cpu5 = exact.clone();
    let (phi5, cpu5_report) =
        pressure::project_with(&grid, &mut cpu5, tol, 100, Preconditioner::Multigrid);
    let phi_err =
        max_abs(gpu_phi.iter().zip(&phi5).map(|(a, b)| a - b)) / max_abs(phi.iter().copied());
    let u_err = max_abs((0..3).flat_map(|a| {
        fields.velocity[a]
            .iter()
            .zip(&cpu5.velocity[a])
            .map(|(x, y)| x - y)
    })) / max_speed(&cpu5);
    let gpu_left = left(&fields);
    eprintln!(
        "sealed regions (pocket {pocket}): GPU {report:?}, CPU {cpu5_report:?}; φ err {phi_err:.2e}, u err \
         {u_err:.2e}, left {gpu_left:.2e}"
    );
    assert!(
        report.converged && report.relative_residual.is_finite(),
        "{report:?}"
    );
    let di = report.iterations as i64 - cpu5_report.iterations as i64;
    assert!(di.abs() <= 1, "GPU {report:?}, CPU {cpu5_report:?}");
    assert!(phi_err < 1e-5, "φ: {phi_err:e}");
    assert!(u_err < 1e-5, "u: {u_err:e}");
    assert!(
        gpu_left < 1e-4,
        "GPU divergence off the region means: {gpu_left:e}"
    );
}
