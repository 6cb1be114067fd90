//! Dynamic particle adjustment (Sec. 4.4.4, Eq. 4.12; design note §2.11, checks P1, P2, P6):
//! the CPU twin against the analytic operations, the GPU passes against the twin on random
//! particle sets, and the passes attached to the solver.

use glam::{DVec3, UVec3, Vec3, Vec4};
use sphlux::gpu::{read_buffers, GpuContext};
use sphlux::phase::adjust::gpu::{AdjustPasses, AdjustSources, NO_PARTNER};
use sphlux::phase::adjust::reference::{
    adjust, sort_into_cells, AdjustInput, Adjusted, CellList, Kind,
};
use sphlux::phase::adjust::AdjustParams;
use sphlux::settings::parse_settings;
use sphlux::sim::gpu::grid::NeighbourGrid;
use sphlux::sim::gpu::GpuSolver;
use sphlux::sim::gpu_types::StepState;
use sphlux::sim::setup::SolverSetup;
use wgpu::util::DeviceExt;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

/// SplitMix64: a small deterministic generator.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
}

const SPACING: f32 = 0.01;

/// A random particle set, sorted into its grid as the solver's grid build leaves state A.
struct Set {
    position: Vec<Vec4>,
    velocity: Vec<Vec4>,
    temperature: Vec<f32>,
    concentration: Vec<f32>,
    grid: NeighbourGrid,
    ends: Vec<u32>,
}

impl Set {
    /// `n` particles in a 0.1 m cube (about six neighbours within 1.5 s), two materials,
    /// weights in (0.05, 1) with a fifth of them full.
    fn random(seed: u64, n: usize) -> Self {
        let mut r = Rng(seed);
        let grid = NeighbourGrid {
            origin: Vec3::ZERO,
            h: 2.0 * SPACING,
            dims: UVec3::splat(5),
            cell_count: 125,
        };
        let mut position = Vec::new();
        let mut velocity = Vec::new();
        let mut temperature = Vec::new();
        let mut concentration = Vec::new();
        for _ in 0..n {
            let x = Vec3::new(r.next(), r.next(), r.next()) * 0.1;
            let w = if r.next() < 0.2 {
                1.0
            } else {
                0.05 + 0.95 * r.next()
            };
            position.push(x.extend(w));
            let m = (r.next() < 0.3) as u32;
            let v = Vec3::new(r.next(), r.next(), r.next()) * 2.0 - 1.0;
            velocity.push(v.extend(f32::from_bits(m)));
            temperature.push(10.0 + 80.0 * r.next());
            concentration.push(r.next());
        }
        let (order, ends) = sort_into_cells(&grid, &position);
        assert_eq!(order.len(), n);
        let pick = |v: &[f32]| -> Vec<f32> { order.iter().map(|&i| v[i as usize]).collect() };
        Self {
            position: order.iter().map(|&i| position[i as usize]).collect(),
            velocity: order.iter().map(|&i| velocity[i as usize]).collect(),
            temperature: pick(&temperature),
            concentration: pick(&concentration),
            grid,
            ends,
        }
    }

    fn input(&self) -> AdjustInput<'_> {
        AdjustInput {
            position: &self.position,
            velocity: &self.velocity,
            temperature: &self.temperature,
            concentration: &self.concentration,
        }
    }

    fn cells(&self) -> CellList<'_> {
        CellList {
            grid: self.grid,
            ends: &self.ends,
        }
    }

    fn cpu(&self, params: &AdjustParams) -> Adjusted {
        adjust(&self.input(), &self.cells(), SPACING, params)
    }
}

/// Σ w, Σ w v, Σ w T (heat at equal C: one heat capacity per material, merges within one),
/// Σ w c.
fn totals(w: &[f64], v: &[DVec3], t: &[f64], c: &[f64]) -> [f64; 6] {
    let mut s = [0.0; 6];
    for k in 0..w.len() {
        s[0] += w[k];
        s[1] += w[k] * v[k].x;
        s[2] += w[k] * v[k].y;
        s[3] += w[k] * v[k].z;
        s[4] += w[k] * t[k];
        s[5] += w[k] * c[k];
    }
    s
}

fn assert_conserved(before: [f64; 6], after: [f64; 6], tol: f64, what: &str) {
    let names = ["Σw", "Σwvx", "Σwvy", "Σwvz", "ΣwT", "Σwc"];
    for k in 0..6 {
        let scale = before[k].abs().max(1.0);
        let rel = (after[k] - before[k]).abs() / scale;
        assert!(
            rel <= tol,
            "{what}: {} {} → {} (rel {rel:e})",
            names[k],
            before[k],
            after[k]
        );
    }
}

fn totals_of_input(s: &Set) -> [f64; 6] {
    let w: Vec<f64> = s.position.iter().map(|p| p.w as f64).collect();
    let v: Vec<DVec3> = s.velocity.iter().map(|v| v.truncate().as_dvec3()).collect();
    let t: Vec<f64> = s.temperature.iter().map(|&x| x as f64).collect();
    let c: Vec<f64> = s.concentration.iter().map(|&x| x as f64).collect();
    totals(&w, &v, &t, &c)
}

#[test]
fn p1_p2_the_cpu_twin_conserves_and_pairs_each_particle_once() {
    let mut merges = 0;
    let mut spreads = 0;
    for seed in 1..=4 {
        let set = Set::random(seed, 400);
        let a = set.cpu(&AdjustParams::default());
        assert_conserved(
            totals_of_input(&set),
            totals(&a.weight, &a.velocity, &a.temperature, &a.concentration),
            1e-12,
            "CPU",
        );
        let mut used = std::collections::BTreeSet::new();
        for op in &a.operations {
            let (i, j) = (op.proposer as usize, op.partner as usize);
            assert!(used.insert(i) && used.insert(j), "{op:?} shares a particle");
            let (pi, pj) = (set.position[i], set.position[j]);
            assert_eq!(set.velocity[i].w.to_bits(), set.velocity[j].w.to_bits());
            assert!(pi.truncate().distance(pj.truncate()) < 1.5 * SPACING);
            let (wi, wj) = (pi.w as f64, pj.w as f64);
            match op.kind {
                Kind::Merge => {
                    merges += 1;
                    // Eq. 4.12.
                    let x =
                        (pi.truncate().as_dvec3() * wi + pj.truncate().as_dvec3() * wj) / (wi + wj);
                    assert!((a.position[i] - x).length() < 1e-12);
                    assert!((a.weight[i] - (wi + wj)).abs() < 1e-12 && a.weight[j] == 0.0);
                }
                Kind::Redistribute => {
                    spreads += 1;
                    // P2: equal afterwards, positions kept.
                    assert!((a.weight[i] - a.weight[j]).abs() <= 1e-6);
                    assert!((wi - wj).abs() > 0.2 && wi + wj > 1.0);
                    assert_eq!(a.position[i], pi.truncate().as_dvec3());
                    assert_eq!(a.position[j], pj.truncate().as_dvec3());
                }
            }
        }
        assert!(a.weight.iter().all(|&w| w <= 1.0 + 1e-12));
        // Every particle that stays alone had no partner it could take.
        assert!(a.live_count() < set.position.len());
    }
    assert!(
        merges > 50 && spreads > 20,
        "{merges} merges, {spreads} redistributions"
    );
}

/// The set's buffers on the GPU and the passes over them.
struct GpuSet {
    position: wgpu::Buffer,
    velocity: wgpu::Buffer,
    temperature: wgpu::Buffer,
    concentration: wgpu::Buffer,
    passes: AdjustPasses,
    n: u32,
}

fn buffer(ctx: &GpuContext, data: &[u8]) -> wgpu::Buffer {
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: data,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        })
}

impl GpuSet {
    fn new(ctx: &GpuContext, set: &Set, params: &AdjustParams, stepping: u32) -> Self {
        let n = set.position.len() as u32;
        let state = StepState {
            stepping,
            ..Default::default()
        };
        let state = buffer(ctx, bytemuck::bytes_of(&state));
        let live = buffer(ctx, bytemuck::cast_slice(&[n, n, 0, 0]));
        let cells = buffer(ctx, bytemuck::cast_slice(&set.ends));
        let position = buffer(ctx, bytemuck::cast_slice(&set.position));
        let velocity = buffer(ctx, bytemuck::cast_slice(&set.velocity));
        let temperature = buffer(ctx, bytemuck::cast_slice(&set.temperature));
        let concentration = buffer(ctx, bytemuck::cast_slice(&set.concentration));
        let sources = AdjustSources {
            state: &state,
            live: &live,
            cells: &cells,
            position: &position,
            velocity: &velocity,
            temperature: &temperature,
            concentration: &concentration,
            grid: set.grid,
            spacing: SPACING,
            capacity: n,
        };
        let passes = AdjustPasses::new(ctx, &sources, params).unwrap();
        Self {
            position,
            velocity,
            temperature,
            concentration,
            passes,
            n,
        }
    }

    fn run(&self, ctx: &GpuContext) {
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        self.passes.encode(&mut encoder);
        ctx.queue.submit([encoder.finish()]);
    }

    /// Position, velocity (as f32 bits), then temperature and concentration.
    fn read(&self, ctx: &GpuContext) -> (Vec<Vec4>, Vec<Vec4>, Vec<f32>, Vec<f32>) {
        let n4 = self.n as u64 * 16;
        let n1 = self.n as u64 * 4;
        let b = read_buffers(
            ctx,
            &[
                (&self.position, n4),
                (&self.velocity, n4),
                (&self.temperature, n1),
                (&self.concentration, n1),
            ],
        )
        .unwrap();
        (
            bytemuck::pod_collect_to_vec(&b[0]),
            bytemuck::pod_collect_to_vec(&b[1]),
            bytemuck::pod_collect_to_vec(&b[2]),
            bytemuck::pod_collect_to_vec(&b[3]),
        )
    }
}

fn bits(v: &[Vec4]) -> Vec<[u32; 4]> {
    v.iter().map(|q| q.to_array().map(f32::to_bits)).collect()
}

#[test]
fn p1_p2_p6_the_gpu_passes_match_the_cpu_twin_on_random_sets() {
    let ctx = gpu();
    let params = AdjustParams::default();
    for seed in [11, 12, 13] {
        let set = Set::random(seed, 400);
        let cpu = set.cpu(&params);
        let g = GpuSet::new(&ctx, &set, &params, 1);
        g.run(&ctx);
        let (p, v, t, c) = g.read(&ctx);
        // The same pairs (P6: the same count of survivors).
        let partners = g.passes.read_partners(&ctx, g.n).unwrap();
        let mut expected = vec![NO_PARTNER; set.position.len()];
        for op in &cpu.operations {
            expected[op.proposer as usize] = op.partner;
        }
        assert_eq!(partners, expected, "seed {seed}");
        let live = p.iter().filter(|q| q.w > 0.0).count();
        assert_eq!(live, cpu.live_count(), "seed {seed}");
        // The same state (f32 against f64).
        for k in 0..p.len() {
            let close = |a: f64, b: f64, what: &str| {
                assert!(
                    (a - b).abs() <= 1e-6 * b.abs().max(1.0),
                    "seed {seed} particle {k} {what}: GPU {a} CPU {b}"
                );
            };
            close(p[k].w as f64, cpu.weight[k], "w");
            for d in 0..3 {
                close(p[k][d] as f64, cpu.position[k][d], "x");
                close(v[k][d] as f64, cpu.velocity[k][d], "v");
            }
            close(t[k] as f64, cpu.temperature[k], "T");
            close(c[k] as f64, cpu.concentration[k], "c");
            assert!(p[k].w <= 1.0, "w > 1");
            assert_eq!(v[k].w.to_bits(), set.velocity[k].w.to_bits(), "material");
        }
        // P1 on the GPU's own numbers.
        let w: Vec<f64> = p.iter().map(|q| q.w as f64).collect();
        let vv: Vec<DVec3> = v.iter().map(|q| q.truncate().as_dvec3()).collect();
        let tt: Vec<f64> = t.iter().map(|&x| x as f64).collect();
        let cc: Vec<f64> = c.iter().map(|&x| x as f64).collect();
        assert_conserved(
            totals_of_input(&set),
            totals(&w, &vv, &tt, &cc),
            1e-6,
            "GPU",
        );
        // P2 exactly on the GPU.
        for op in cpu
            .operations
            .iter()
            .filter(|o| o.kind == Kind::Redistribute)
        {
            assert_eq!(p[op.proposer as usize].w, p[op.partner as usize].w);
        }
        // P6: a second run from the same data is bit-identical.
        let again = GpuSet::new(&ctx, &set, &params, 1);
        again.run(&ctx);
        let (p2, v2, t2, c2) = again.read(&ctx);
        assert_eq!(bits(&p), bits(&p2));
        assert_eq!(bits(&v), bits(&v2));
        assert_eq!(t, t2);
        assert_eq!(c, c2);
    }
}

#[test]
fn a_skipped_step_or_disabled_adjustment_changes_nothing() {
    let ctx = gpu();
    let set = Set::random(21, 300);
    let off = AdjustParams {
        enabled: false,
        ..Default::default()
    };
    for (params, stepping) in [(AdjustParams::default(), 0), (off, 1)] {
        let g = GpuSet::new(&ctx, &set, &params, stepping);
        g.run(&ctx);
        let (p, v, t, _) = g.read(&ctx);
        assert_eq!(bits(&p), bits(&set.position));
        assert_eq!(bits(&v), bits(&set.velocity));
        assert_eq!(t, set.temperature);
    }
    assert!(set.cpu(&off).operations.is_empty());
}

/// A block of 5×5×5 particles in a tank (random weights: [`random_weights`]).
fn solver_scene() -> SolverSetup {
    let text = r#"
[simulation]
particle_spacing = 0.02
time_step = { max = 0.002 }

[[fluids]]
shape = { kind = "box", min = [0.02, 0.0, 0.02], max = [0.12, 0.1, 0.12] }
temperature = { kind = "checker", cell = 0.04, low = 10.0, high = 40.0 }
concentration = { kind = "checker", cell = 0.06, low = 0.0, high = 1.0 }

[[boundaries]]
kind = "container"
min = [0.0, 0.0, 0.0]
max = [0.14, 0.3, 0.14]
open_top = true
"#;
    let settings = parse_settings(text, "phase_adjust.toml", "phase_adjust").unwrap();
    SolverSetup::from_settings(&settings)
}

fn random_weights(ctx: &GpuContext, solver: &GpuSolver, n: usize) -> Vec<f32> {
    let mut r = Rng(99);
    // Half of them full (partners that propose nothing themselves), half in (0.2, 1).
    let w: Vec<f32> = (0..n)
        .map(|_| {
            if r.next() < 0.5 {
                1.0
            } else {
                0.2 + 0.8 * r.next()
            }
        })
        .collect();
    for (i, w) in w.iter().enumerate() {
        ctx.queue.write_buffer(
            &solver.particles.position,
            i as u64 * 16 + 12,
            bytemuck::bytes_of(w),
        );
    }
    w
}

/// The solver after `steps` steps of 2 ms with the adjustment attached, and its snapshot.
fn run_attached(ctx: &GpuContext, steps: u32) -> (GpuSolver, sphlux::sim::gpu::Snapshot, f64) {
    let setup = solver_scene();
    let mut solver = GpuSolver::new(ctx, &setup).unwrap();
    let w0: f64 = random_weights(ctx, &solver, setup.fluid.len())
        .iter()
        .map(|&w| w as f64)
        .sum();
    let passes = AdjustPasses::for_solver(ctx, &solver, &AdjustParams::default()).unwrap();
    solver.attach(std::sync::Arc::new(passes));
    solver.advance_to(ctx, 0.002 * steps as f32).unwrap();
    let snap = solver.snapshot(ctx).unwrap();
    (solver, snap, w0)
}

#[test]
fn p6_attached_to_the_solver_the_count_follows_the_cpu_twin_and_runs_agree() {
    let ctx = gpu();
    let setup = solver_scene();
    let n = setup.fluid.len();
    // One step without the passes, then the CPU twin on state A and the step's grid ...
    let mut plain = GpuSolver::new(&ctx, &setup).unwrap();
    random_weights(&ctx, &plain, n);
    plain.advance_to(&ctx, 0.002).unwrap();
    assert_eq!(plain.last_state().step, 1);
    let a = plain.snapshot(&ctx).unwrap();
    let sources = AdjustSources::of_solver(&plain);
    let grid = sources.grid;
    let ends: Vec<u32> = bytemuck::pod_collect_to_vec(
        &read_buffers(&ctx, &[(sources.cells, grid.cell_count as u64 * 4)]).unwrap()[0],
    );
    let input = AdjustInput {
        position: &a.position,
        velocity: &a.velocity,
        temperature: &a.temperature,
        concentration: &a.concentration,
    };
    let spacing = setup.params.spacing as f32;
    let cpu = adjust(
        &input,
        &CellList { grid, ends: &ends },
        spacing,
        &AdjustParams::default(),
    );
    let merged = cpu
        .operations
        .iter()
        .filter(|o| o.kind == Kind::Merge)
        .count();
    eprintln!("{} operations, {merged} merges", cpu.operations.len());
    assert!(
        merged >= 1 && cpu.operations.len() > merged,
        "{:?}",
        cpu.operations
    );
    // ... against the same step with the passes attached: the same survivors.
    let (solver, one, w0) = run_attached(&ctx, 1);
    assert_eq!(
        one.position.len(),
        n,
        "the merged-away are dropped by the next step"
    );
    let live = one.position.iter().filter(|p| p.w > 0.0).count();
    assert_eq!(live, cpu.live_count());
    for k in 0..n {
        assert!((one.position[k].w as f64 - cpu.weight[k]).abs() < 1e-6);
        assert!((one.temperature[k] as f64 - cpu.temperature[k]).abs() < 1e-4);
    }
    drop(solver);
    // More steps: the count goes down, Σw stays, and two runs are bit-identical.
    let (solver, s1, _) = run_attached(&ctx, 4);
    let (_, s2, _) = run_attached(&ctx, 4);
    // The two merged-away particles of step 1 are gone (and any of the later steps).
    assert_eq!(solver.particle_count() as usize, s1.position.len());
    let alive = s1.position.iter().filter(|p| p.w > 0.0).count();
    assert!(
        s1.position.len() <= live && alive <= live,
        "{} {alive}",
        s1.position.len()
    );
    assert_eq!(bits(&s1.position), bits(&s2.position));
    assert_eq!(bits(&s1.velocity), bits(&s2.velocity));
    assert_eq!(s1.temperature, s2.temperature);
    let w: f64 = s1.position.iter().map(|p| p.w as f64).sum();
    assert!((w - w0).abs() <= 1e-6 * w0, "Σw {w0} → {w}");
    assert!(s1.position.iter().all(|p| p.w <= 1.0 && p.is_finite()));
}
