//! The air passes of Alg. 4.1 lines 7–8 (classification, boundary faces, vorticity confinement,
//! buoyancy) on the GPU against their f64 twin (`air::reference::forces`) and against analytic
//! references: design note checks G2 (u·n = 0 at walls), G3 (a closed box under a uniform force
//! stays at rest), G7 (buoyancy signs and magnitudes), G8 (vorticity confinement on a
//! Lamb–Oseen vortex), and two GPU runs bit-identical.

// Cells index several parallel per-cell arrays at once here.
#![allow(clippy::needless_range_loop)]

use glam::{DVec3, UVec3};
use wgpu::util::DeviceExt;

use sphlux::air::gpu::classify::{ClassifyInputs, ClassifyPass};
use sphlux::air::gpu::forces::ForcesPass;
use sphlux::air::gpu::AirBuffers;
use sphlux::air::pressure::{self, face_is_free};
use sphlux::air::reference::forces::{self as reference, SphCells};
use sphlux::air::{
    AirFields, AirGrid, AirInlet, AirParams, Axis, CellKind, DomainFace, FaceBoundary, InletShape,
};
use sphlux::gpu::GpuContext;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

/// A small deterministic generator (no test may depend on the run).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A multiple of 1/16 in [−2, 2): sums of a few hundred of them are exact in f32.
    fn sixteenth(&mut self) -> f64 {
        ((self.next() * 64.0).floor() - 32.0) / 16.0
    }
}

const H: f64 = 0.025;

/// The air grid over `[0, max]` with Δx = 2h = 0.05.
fn grid(max: DVec3, faces: [FaceBoundary; 6]) -> AirGrid {
    AirGrid::new(DVec3::ZERO, max, H, 2, faces)
}

/// The SPH grid's dims over the same domain (cells of h, as `NeighbourGrid::over_domain`).
fn sph_dims(max: DVec3) -> UVec3 {
    (max / H).ceil().as_uvec3().max(UVec3::ONE)
}

fn submit(ctx: &GpuContext, f: impl FnOnce(&mut wgpu::ComputePass<'_>)) {
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        f(&mut pass);
    }
    ctx.queue.submit([enc.finish()]);
}

fn storage_init(ctx: &GpuContext, bytes: &[u8]) -> wgpu::Buffer {
    let mut contents = bytes.to_vec();
    contents.resize(contents.len().max(16), 0);
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("test sph input"),
            contents: &contents,
            usage: wgpu::BufferUsages::STORAGE,
        })
}

fn read_vec4(ctx: &GpuContext, b: &wgpu::Buffer, n: usize) -> Vec<DVec3> {
    let bytes = sphlux::gpu::read_buffer(ctx, b, b.size()).unwrap();
    let v: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
    v[..n]
        .iter()
        .map(|x| DVec3::new(x[0] as f64, x[1] as f64, x[2] as f64))
        .collect()
}

/// Largest |a − b| over two vector fields, and the largest |b|.
fn max_diff(a: &[DVec3], b: &[DVec3]) -> (f64, f64) {
    a.iter().zip(b).fold((0.0f64, 0.0f64), |(d, m), (x, y)| {
        (d.max((*x - *y).length()), m.max(y.length()))
    })
}

fn max_face_diff(a: &AirFields<f64>, b: &AirFields<f64>) -> (f64, f64) {
    let mut d = 0.0f64;
    let mut m = 0.0f64;
    for ax in 0..3 {
        for (x, y) in a.velocity[ax].iter().zip(&b.velocity[ax]) {
            d = d.max((x - y).abs());
            m = m.max(y.abs());
        }
    }
    (d, m)
}

/// The forces passes alone on `fields` (kinds as given: no classification), `steps` times.
fn gpu_forces(
    ctx: &GpuContext,
    grid: &AirGrid,
    params: &AirParams,
    fields: &AirFields<f64>,
    dt: f64,
) -> (AirFields<f64>, Vec<DVec3>, Vec<DVec3>) {
    let air = AirBuffers::new(ctx, grid, params, &[], &fields.to_f32());
    air.write_dt(ctx, dt as f32);
    let forces = ForcesPass::new(ctx, &air).unwrap();
    submit(ctx, |p| forces.encode(p));
    let out = air.download(ctx).unwrap().to_f64();
    let n = grid.cell_count();
    let omega = read_vec4(ctx, &forces.omega, n);
    let conf = read_vec4(ctx, &forces.confinement, n);
    ctx.check_errors().unwrap();
    (out, omega, conf)
}

/// The f64 twin of [`gpu_forces`] (boundary, curl, confinement, forces).
fn cpu_forces(
    grid: &AirGrid,
    params: &AirParams,
    fields: &AirFields<f64>,
    dt: f64,
) -> (AirFields<f64>, Vec<DVec3>, Vec<DVec3>) {
    let mut f = fields.clone();
    reference::enforce_boundary(grid, &mut f);
    let omega = reference::curl(grid, &f);
    let conf = reference::confinement(grid, params, &omega);
    reference::apply_forces(grid, params, &conf, dt, &mut f);
    (f, omega, conf)
}

/// The scene of the classification tests: a 12×12×11 grid over a domain whose SPH grid
/// (23×24×22 cells) ends inside the last air cells, a solid block, a box and a disc inlet, and
/// particles in blobs (some inside the solid and an inlet, some outside the domain, which the
/// SPH grid clamps into its border cells).
struct Scene {
    grid: AirGrid,
    sph: SphCells,
    positions: Vec<DVec3>,
    velocities: Vec<DVec3>,
    solid: Vec<bool>,
    inlets: Vec<AirInlet>,
    fields: AirFields<f64>,
}

fn scene(faces: [FaceBoundary; 6]) -> Scene {
    let max = DVec3::new(0.57, 0.6, 0.55);
    let grid = grid(max, faces);
    assert_eq!(grid.dims, UVec3::new(12, 12, 11));
    let dims = sph_dims(max);
    assert_eq!(dims, UVec3::new(23, 24, 22));
    let mut rng = Lcg(17);
    let mut positions = Vec::new();
    let mut velocities = Vec::new();
    let mut blob = |centre: DVec3, radius: f64, count: usize, rng: &mut Lcg| {
        for _ in 0..count {
            let d = DVec3::new(rng.next(), rng.next(), rng.next()) * 2.0 - 1.0;
            positions.push(centre + d * radius);
            velocities.push(DVec3::new(
                rng.sixteenth(),
                rng.sixteenth(),
                rng.sixteenth(),
            ));
        }
    };
    blob(DVec3::new(0.12, 0.1, 0.15), 0.08, 150, &mut rng);
    blob(DVec3::new(0.45, 0.12, 0.4), 0.06, 80, &mut rng);
    // Across the far corner of the domain, partly outside it.
    blob(DVec3::new(0.56, 0.58, 0.54), 0.04, 40, &mut rng);
    // Into the solid block and into the box inlet.
    blob(DVec3::new(0.3, 0.3, 0.3), 0.04, 30, &mut rng);
    blob(DVec3::new(0.1, 0.45, 0.1), 0.03, 20, &mut rng);
    positions.push(DVec3::new(-0.3, 0.31, 0.02));
    velocities.push(DVec3::new(1.0, -0.5, 0.25));
    let sph = SphCells::sort(DVec3::ZERO, H, dims, &positions, &velocities);
    let mut fields = AirFields::<f64>::uniform(&grid, 20.0, 0.005);
    let mut solid = vec![false; grid.cell_count()];
    for k in 5..7 {
        for j in 5..8 {
            for i in 5..7 {
                let c = grid.cell_index(i, j, k);
                solid[c] = true;
                fields.kind[c] = CellKind::Solid;
            }
        }
    }
    let inlets = vec![
        AirInlet {
            shape: InletShape::Box {
                min: DVec3::new(0.05, 0.4, 0.05),
                max: DVec3::new(0.15, 0.5, 0.15),
            },
            velocity: DVec3::new(0.5, -1.0, 0.25),
            temperature: 35.0,
            vapour: 0.02,
        },
        AirInlet {
            shape: InletShape::Disc {
                centre: DVec3::new(0.3, 0.575, 0.3),
                normal: DVec3::new(0.0, 1.0, 0.0),
                radius: 0.08,
            },
            velocity: DVec3::new(0.0, -2.0, 0.0),
            temperature: 30.0,
            vapour: 0.015,
        },
    ];
    // Some still air and some motion, so that boundary faces visibly overwrite it.
    let mut rng = Lcg(5);
    for v in &mut fields.velocity {
        for u in v.iter_mut() {
            *u = rng.next() - 0.5;
        }
    }
    for (c, t) in fields.temperature.iter_mut().enumerate() {
        let (i, j, _) = grid.cell_coords(c);
        *t = 20.0 + 0.5 * i as f64 - 0.25 * j as f64;
    }
    Scene {
        grid,
        sph,
        positions,
        velocities,
        solid,
        inlets,
        fields,
    }
}

/// Classification and forces on the GPU for `s`; returns the fields after line 7 only and
/// after lines 7–8.
fn gpu_scene(
    ctx: &GpuContext,
    s: &Scene,
    params: &AirParams,
    dt: f64,
) -> (AirFields<f64>, AirFields<f64>) {
    let air = AirBuffers::new(ctx, &s.grid, params, &s.inlets, &s.fields.to_f32());
    air.write_dt(ctx, dt as f32);
    let cells = storage_init(ctx, bytemuck::cast_slice(&s.sph.ends));
    let velocity = storage_init(ctx, bytemuck::cast_slice(&s.sph.velocity_gpu()));
    let classify = ClassifyPass::new(
        ctx,
        &air,
        &ClassifyInputs {
            sph_cells: &cells,
            sorted_velocity: &velocity,
            sph_dims: s.sph.dims,
        },
    )
    .unwrap();
    let forces = ForcesPass::new(ctx, &air).unwrap();
    submit(ctx, |p| classify.encode(p));
    let classified = air.download(ctx).unwrap().to_f64();
    submit(ctx, |p| forces.encode(p));
    let stepped = air.download(ctx).unwrap().to_f64();
    ctx.check_errors().unwrap();
    (classified, stepped)
}

fn moving_params() -> AirParams {
    AirParams {
        alpha: 3.0,
        ambient_vapour: 0.004,
        vorticity: 0.4,
        ..AirParams::default()
    }
}

#[test]
fn classification_matches_a_brute_force_count_and_the_gpu() {
    let s = scene([FaceBoundary::Closed; 6]);
    let g = &s.grid;
    // Brute force, independent of the sort: each particle's clamped SPH cell, divided by k.
    let n = g.cell_count();
    let mut count = vec![0u32; n];
    let mut sum = vec![DVec3::ZERO; n];
    for (p, v) in s.positions.iter().zip(&s.velocities) {
        let q = (*p / H).floor();
        let d = s.sph.dims.as_dvec3() - 1.0;
        let sc = q.clamp(DVec3::ZERO, d);
        let ac = (sc / g.k as f64).floor();
        let c = g.cell_index(ac.x as usize, ac.y as usize, ac.z as usize);
        count[c] += 1;
        sum[c] += *v;
    }
    let mut expected = s.fields.clone();
    let (mut liquid, mut inlet, mut solid, mut overridden) = (0, 0, 0, 0);
    for c in 0..n {
        let (i, j, k) = g.cell_coords(c);
        let centre = g.cell_centre(i, j, k);
        let kind = if s.solid[c] {
            solid += 1;
            overridden += (count[c] > 0) as u32;
            CellKind::Solid
        } else if let Some(inl) = s.inlets.iter().find(|n| n.shape.contains(centre, g.dx)) {
            inlet += 1;
            overridden += (count[c] > 0) as u32;
            expected.temperature[c] = inl.temperature;
            expected.vapour[c] = inl.vapour;
            expected.cell_velocity[c] = inl.velocity.to_array();
            CellKind::Inlet
        } else if count[c] > 0 {
            liquid += 1;
            expected.cell_velocity[c] = (sum[c] / count[c] as f64).to_array();
            CellKind::Liquid
        } else {
            expected.cell_velocity[c] = [0.0; 3];
            CellKind::Air
        };
        if kind == CellKind::Solid {
            expected.cell_velocity[c] = [0.0; 3];
        }
        expected.kind[c] = kind;
    }
    // The scene exercises every branch.
    assert!(
        liquid > 20 && inlet >= 8 && solid == 12 && overridden >= 4,
        "{liquid} {inlet} {solid} {overridden}"
    );
    let far = g.cell_index(11, 11, 10);
    assert_eq!(expected.kind[far], CellKind::Liquid, "the clamped corner");

    let mut cpu = s.fields.clone();
    reference::classify(g, &s.solid, &s.inlets, &s.sph, &mut cpu);
    assert_eq!(cpu.kind, expected.kind);
    assert_eq!(cpu.temperature, expected.temperature);
    assert_eq!(cpu.vapour, expected.vapour);
    for c in 0..n {
        let d = (DVec3::from_array(cpu.cell_velocity[c])
            - DVec3::from_array(expected.cell_velocity[c]))
        .length();
        // Sums of multiples of 1/16 are exact; only the division rounds.
        assert!(
            d < 1e-15,
            "cell {c}: {:?} vs {:?}",
            cpu.cell_velocity[c],
            expected.cell_velocity[c]
        );
    }

    let ctx = gpu();
    let (classified, _) = gpu_scene(&ctx, &s, &AirParams::default(), 0.004);
    assert_eq!(classified.kind, expected.kind);
    for c in 0..n {
        // f32: exact sums, then one rounded division and the f32 storage of the inlets'
        // values (relative 2⁻²⁴ each, a few ulp allowed).
        let d = (DVec3::from_array(classified.cell_velocity[c])
            - DVec3::from_array(expected.cell_velocity[c]))
        .length();
        assert!(
            d <= 4e-7,
            "cell {c}: {:?} vs {:?}",
            classified.cell_velocity[c],
            expected.cell_velocity[c]
        );
        assert_eq!(
            classified.temperature[c] as f32,
            expected.temperature[c] as f32
        );
        assert_eq!(classified.vapour[c] as f32, expected.vapour[c] as f32);
    }
}

#[test]
fn walls_and_solid_faces_hold_their_boundary_velocity_after_the_projection() {
    // G2, with an open top so that open faces (free next to air, boundary next to the disc
    // inlet) are covered too.
    let mut faces = [FaceBoundary::Closed; 6];
    faces[DomainFace::MaxY as usize] = FaceBoundary::Open;
    let s = scene(faces);
    let g = &s.grid;
    let params = moving_params();
    let dt = 0.004;
    let ctx = gpu();
    let (classified, stepped) = gpu_scene(&ctx, &s, &params, dt);

    // The whole of lines 7–8 against the f64 twin.
    let mut cpu = s.fields.clone();
    let _ = reference::forces_step(g, &params, &s.solid, &s.inlets, &s.sph, dt, &mut cpu);
    assert_eq!(stepped.kind, cpu.kind);
    let (d, m) = max_face_diff(&stepped, &cpu);
    eprintln!("G2 lines 7-8 GPU vs f64: max |Δu| {d:.3e}, max |u| {m:.3e}");
    assert!(
        d <= 1e-6 * m.max(1.0),
        "face velocities: GPU vs f64 differ by {d} (max {m})"
    );

    // The scene holds two one-cell air pockets sealed by liquid, solid and walls, into which
    // the liquid's boundary velocities flow: their pressure equations are inconsistent (the
    // reference solve only removes the mean when no face is open), so CG cannot reach 1e-10
    // and breaks down after ~1300 iterations. What G2 checks does not depend on it: the
    // projection writes free faces only. 300 iterations keep every value finite.
    assert_eq!(closed_air_components(g, &classified.kind), vec![1, 1]);
    let mut projected = stepped.clone();
    let report = pressure::project(g, &mut projected, 1e-10, 300);
    assert!(report.relative_residual.is_finite(), "{report:?}");
    let (mut walls, mut solids, mut moving, mut free) = (0, 0, 0, 0);
    for axis in Axis::ALL {
        let a = axis.index();
        let n = g.dims[a] as usize;
        for f in 0..g.face_count(axis) {
            let (i, j, k) = g.face_coords(axis, f);
            let u = projected.velocity[a][f];
            let idx = [i, j, k];
            let cell = |m: usize| {
                let mut c = idx;
                c[a] = m;
                g.cell_index(c[0], c[1], c[2])
            };
            let lo = (idx[a] > 0).then(|| cell(idx[a] - 1));
            let hi = (idx[a] < n).then(|| cell(idx[a]));
            let closed_wall = (lo.is_none() && g.faces[2 * a] == FaceBoundary::Closed)
                || (hi.is_none() && g.faces[2 * a + 1] == FaceBoundary::Closed);
            let kind = |c: Option<usize>| c.map(|c| classified.kind[c]);
            let touches_solid =
                kind(lo) == Some(CellKind::Solid) || kind(hi) == Some(CellKind::Solid);
            if closed_wall || touches_solid {
                assert_eq!(
                    u,
                    0.0,
                    "axis {a} face {:?}: u·n must be exactly 0",
                    (i, j, k)
                );
                walls += closed_wall as u32;
                solids += touches_solid as u32;
            } else if face_is_free(g, &classified.kind, axis, (i, j, k)) {
                free += 1;
            } else {
                // Air (or the outside) against one liquid/inlet cell: that cell's velocity along
                // the normal, as the classification stored it (f32, exactly).
                let movers: Vec<f64> = [lo, hi]
                    .into_iter()
                    .flatten()
                    .filter(|&c| !classified.kind[c].is_air())
                    .map(|c| classified.cell_velocity[c][a])
                    .collect();
                if movers.len() == 1 {
                    assert_eq!(u, movers[0], "axis {a} face {:?}", (i, j, k));
                    moving += 1;
                } else {
                    let mean = (0.5 * (movers[0] as f32 + movers[1] as f32)) as f64;
                    assert_eq!(u, mean, "axis {a} face {:?}", (i, j, k));
                }
            }
        }
    }
    assert!(
        walls > 300 && solids > 20 && moving > 50 && free > 1000,
        "{walls} {solids} {moving} {free}"
    );
}

/// Sizes of the 6-connected components of air cells that touch no open domain face.
fn closed_air_components(g: &AirGrid, kind: &[CellKind]) -> Vec<usize> {
    let mut seen = vec![false; g.cell_count()];
    let mut out = Vec::new();
    for start in 0..g.cell_count() {
        if seen[start] || !kind[start].is_air() {
            continue;
        }
        let mut stack = vec![start];
        seen[start] = true;
        let (mut size, mut open) = (0, false);
        while let Some(c) = stack.pop() {
            size += 1;
            for axis in Axis::ALL {
                for up in [false, true] {
                    match pressure::neighbour(g, g.cell_coords(c), axis, up) {
                        Ok(Some(n)) if kind[n].is_air() && !seen[n] => {
                            seen[n] = true;
                            stack.push(n);
                        }
                        Ok(None) => open = true,
                        _ => {}
                    }
                }
            }
        }
        if !open {
            out.push(size);
        }
    }
    out
}

/// A closed 12³ box of uniform `t` and `rho`, at rest, every cell air.
fn uniform_box(t: f64, rho: f64) -> (AirGrid, AirFields<f64>) {
    let g = grid(DVec3::splat(0.6), [FaceBoundary::Closed; 6]);
    let f = AirFields::<f64>::uniform(&g, t, rho);
    (g, f)
}

#[test]
fn a_closed_box_under_a_uniform_force_stays_at_rest() {
    // G3: uniformly warm air (β ΔT = 0.335 m/s²), and uniformly humid air (α Δρ), each pushes
    // every interior face by the same Δτ a; the closed walls hold 0, so the projection takes
    // all of it back.
    let ctx = gpu();
    let dt = 0.01;
    for (t, rho, alpha) in [(30.0, 0.0, 0.0), (20.0, 0.012, 40.0)] {
        let params = AirParams {
            alpha,
            vorticity: 0.4,
            ..AirParams::default()
        };
        let (g, f) = uniform_box(t, rho);
        let (mut out, _, _) = gpu_forces(&ctx, &g, &params, &f, dt);
        // Before the projection: exactly Δτ a on every interior y face (analytic, Eq. 4.3
        // implementation form, ĝ = −y).
        let a = params.beta * (t - params.ambient_temperature) - alpha * rho;
        assert!(a.abs() > 0.3);
        for (fi, u) in out.velocity[1].iter().enumerate() {
            let (_, j, _) = g.face_coords(Axis::Y, fi);
            let want = if j == 0 || j == g.ny() { 0.0 } else { dt * a };
            assert!((u - want).abs() <= 1e-6 * (dt * a).abs(), "{u} vs {want}");
        }
        let report = pressure::project(&g, &mut out, 1e-12, 2000);
        let max = out
            .velocity
            .iter()
            .flatten()
            .fold(0.0f64, |m, u| m.max(u.abs()));
        eprintln!("G3 t {t} rho {rho}: max |u| {max:.3e} m/s after projection ({report:?})");
        assert!(
            max < 1e-5,
            "max |u| = {max} m/s after projection ({report:?})"
        );
    }
}

#[test]
fn buoyancy_has_the_signs_and_size_of_eq_4_3() {
    // G7: a warm blob rises (β ΔT upward), a humid blob with α > 0 sinks (α Δρ downward), the
    // ambient air feels nothing; with gravity along −z the same happens on z faces.
    let ctx = gpu();
    let dt = 0.01;
    let dtemp = 6.0;
    let drho = 0.01;
    for gravity in [[0.0, -9.81, 0.0], [0.0, 0.0, -9.81]] {
        let up = if gravity[1] != 0.0 { Axis::Y } else { Axis::Z };
        let params = AirParams {
            gravity,
            alpha: 20.0,
            ambient_vapour: 0.003,
            ..AirParams::default()
        };
        let (g, mut f) = uniform_box(params.ambient_temperature, params.ambient_vapour);
        let warm = |i: usize, j: usize, k: usize| {
            (2..5).contains(&i) && (2..5).contains(&j) && (2..5).contains(&k)
        };
        let humid = |i: usize, j: usize, k: usize| {
            (7..10).contains(&i) && (7..10).contains(&j) && (7..10).contains(&k)
        };
        for c in 0..g.cell_count() {
            let (i, j, k) = g.cell_coords(c);
            if warm(i, j, k) {
                f.temperature[c] += dtemp;
            }
            if humid(i, j, k) {
                f.vapour[c] += drho;
            }
        }
        let (out, _, _) = gpu_forces(&ctx, &g, &params, &f, dt);
        let (cpu, _, _) = cpu_forces(&g, &params, &f, dt);
        let (d, m) = max_face_diff(&out, &cpu);
        assert!(d <= 1e-6 * m, "GPU vs f64: {d} (max {m})");
        let rise = dt * params.beta * dtemp;
        let sink = -dt * params.alpha * drho;
        for axis in Axis::ALL {
            let a = axis.index();
            for (fi, &u) in out.velocity[a].iter().enumerate() {
                let (i, j, k) = g.face_coords(axis, fi);
                let mut lo = [i, j, k];
                let inside = lo[a] > 0 && lo[a] < g.dims[a] as usize;
                lo[a] = lo[a].saturating_sub(1);
                let weight = |test: &dyn Fn(usize, usize, usize) -> bool| {
                    if !inside {
                        return 0.0;
                    }
                    0.5 * (test(lo[0], lo[1], lo[2]) as u32 as f64 + test(i, j, k) as u32 as f64)
                };
                let want = if axis == up {
                    weight(&warm) * rise + weight(&humid) * sink
                } else {
                    0.0
                };
                if want == 0.0 {
                    assert_eq!(u, 0.0, "axis {a} face {:?}", (i, j, k));
                } else {
                    assert!(
                        (u - want).abs() <= 2e-6 * want.abs(),
                        "axis {a} face {:?}: {u} vs {want}",
                        (i, j, k)
                    );
                }
            }
        }
        // After the projection the warm blob's (T − T_amb)-weighted vertical velocity is up
        // and the humid blob's down: they start to rise and to sink.
        let mut projected = out.clone();
        pressure::project(&g, &mut projected, 1e-10, 2000);
        let uc = reference::centre_velocity(&g, &projected);
        let mut warm_v = 0.0;
        let mut humid_v = 0.0;
        for c in 0..g.cell_count() {
            warm_v += (f.temperature[c] - params.ambient_temperature) * uc[c][up.index()];
            humid_v += (f.vapour[c] - params.ambient_vapour) * uc[c][up.index()];
        }
        assert!(warm_v > 0.0 && humid_v < 0.0, "{warm_v} {humid_v}");
    }
    // T = T_amb and ρ_c = ρ_amb: exactly no force, on a moving field (the face velocities come
    // back bit for bit).
    let params = AirParams {
        alpha: 20.0,
        ambient_vapour: 0.003,
        ..AirParams::default()
    };
    let (g, mut f) = uniform_box(params.ambient_temperature, params.ambient_vapour);
    let mut rng = Lcg(3);
    for v in &mut f.velocity {
        for u in v.iter_mut() {
            *u = rng.next() - 0.5;
        }
    }
    reference::enforce_boundary(&g, &mut f);
    let f = f.to_f32().to_f64();
    let (out, _, _) = gpu_forces(&ctx, &g, &params, &f, dt);
    assert_eq!(out.velocity, f.velocity);
}

/// A Lamb–Oseen vortex about the z axis through `core` (a cell corner), circulation `gamma`,
/// core radius `rc`: u_θ = Γ/(2π r) (1 − e^{−r²/r_c²}), ω_z = Γ/(π r_c²) e^{−r²/r_c²}.
fn lamb_oseen(g: &AirGrid, core: DVec3, gamma: f64, rc: f64) -> AirFields<f64> {
    let mut f = AirFields::<f64>::uniform(g, 20.0, 0.0);
    for axis in Axis::ALL {
        for (fi, u) in f.velocity[axis.index()].iter_mut().enumerate() {
            let (i, j, k) = g.face_coords(axis, fi);
            let p = g.face_centre(axis, i, j, k) - core;
            let r = p.truncate().length();
            let ut = gamma / (2.0 * std::f64::consts::PI * r) * (1.0 - (-r * r / (rc * rc)).exp());
            let v = DVec3::new(-p.y / r, p.x / r, 0.0) * ut;
            *u = v[axis.index()];
        }
    }
    f
}

#[test]
fn vorticity_confinement_on_a_lamb_oseen_vortex() {
    // G8. 16×16×4 cells of 0.05 m, the core on the cell corner (0.4, 0.4), r_c = 4 Δx.
    let g = grid(DVec3::new(0.8, 0.8, 0.2), [FaceBoundary::Closed; 6]);
    let core = DVec3::new(0.4, 0.4, 0.0);
    let (gamma, rc) = (0.5, 0.2);
    let f = lamb_oseen(&g, core, gamma, rc);
    let params = AirParams {
        beta: 0.0,
        vorticity: 0.3,
        ..AirParams::default()
    };
    let dt = 0.004;
    // Without the boundary pass (its zero walls would only add a wall vortex sheet): the
    // passes that follow it, on the vortex as given.
    let ctx = gpu();
    let (gpu_out, gpu_omega, gpu_conf) = {
        let air = AirBuffers::new(&ctx, &g, &params, &[], &f.to_f32());
        air.write_dt(&ctx, dt as f32);
        let forces = ForcesPass::new(&ctx, &air).unwrap();
        submit(&ctx, |p| {
            forces.encode_vorticity(p);
            forces.encode_forces(p);
        });
        let n = g.cell_count();
        (
            air.download(&ctx).unwrap().to_f64(),
            read_vec4(&ctx, &forces.omega, n),
            read_vec4(&ctx, &forces.confinement, n),
        )
    };
    let f64_in = f.to_f32().to_f64();
    let omega = reference::curl(&g, &f64_in);
    let conf = reference::confinement(&g, &params, &omega);
    let mut cpu_out = f64_in.clone();
    reference::apply_forces(&g, &params, &conf, dt, &mut cpu_out);

    let (d, m) = max_diff(&gpu_omega, &omega);
    eprintln!("G8 ω GPU vs f64: {:.3e} relative", d / m);
    assert!(d <= 1e-4 * m, "ω: GPU vs f64 {d} of {m}");
    let (d, m) = max_diff(&gpu_conf, &conf);
    eprintln!("G8 f GPU vs f64: {:.3e} relative", d / m);
    assert!(d <= 1e-4 * m, "f: GPU vs f64 {d} of {m}");
    let (d, _) = max_face_diff(&gpu_out, &cpu_out);
    let change = dt * m;
    assert!(d <= 1e-4 * change, "Δu: GPU vs f64 {d} of {change}");

    // Analytic: ω_z(r) within the discretisation error of the scheme (centre averages and
    // central differences, both O((Δx/r_c)²) = 1/16 relative, so 1.5/16 of ω(0) allowed);
    // N points to the core (−r̂) and f = ε Δx |ω| θ̂ spins the vortex up (along its flow).
    let w0 = gamma / (std::f64::consts::PI * rc * rc);
    let tol = 1.5 * (g.dx / rc).powi(2);
    let mut checked = 0;
    let (mut worst_w, mut worst_cos, mut worst_f) = (0.0f64, 1.0f64, 0.0f64);
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        let p = g.cell_centre(i, j, k) - core;
        let r = p.truncate().length();
        if r > 1.5 * rc {
            continue;
        }
        let w = w0 * (-r * r / (rc * rc)).exp();
        worst_w = worst_w.max((gpu_omega[c].z - w).abs() / w0);
        assert!(
            (gpu_omega[c].z - w).abs() <= tol * w0,
            "ω_z at r = {r}: {} vs {w}",
            gpu_omega[c].z
        );
        assert!(gpu_omega[c].truncate().length() <= 1e-4 * w0);
        let theta = DVec3::new(-p.y, p.x, 0.0) / r;
        let fc = gpu_conf[c];
        let cos = fc.dot(theta) / fc.length();
        worst_cos = worst_cos.min(cos);
        assert!(cos > 0.999, "f at r = {r} is off θ̂: cos {cos}");
        let want = params.vorticity * g.dx * w;
        worst_f = worst_f.max((fc.length() - want).abs() / (params.vorticity * g.dx * w0));
        assert!(
            (fc.length() - want).abs() <= tol * params.vorticity * g.dx * w0,
            "|f| at r = {r}: {} vs {want}",
            fc.length()
        );
        checked += 1;
    }
    eprintln!("G8 analytic over {checked} cells: ω_z err {worst_w:.3e} of ω(0), |f| err {worst_f:.3e}, min cos(f, θ̂) {worst_cos:.6} (tol {tol:.3e})");
    assert!(checked >= 4 * 40, "{checked}");
    // N itself (the direction the force is built on) points to the core: |ω| grows inwards.
    let mag: Vec<f64> = omega.iter().map(|w| w.length()).collect();
    let c = g.cell_index(10, 9, 1);
    let eta = DVec3::new(
        (mag[g.cell_index(11, 9, 1)] - mag[g.cell_index(9, 9, 1)]) / (2.0 * g.dx),
        (mag[g.cell_index(10, 10, 1)] - mag[g.cell_index(10, 8, 1)]) / (2.0 * g.dx),
        0.0,
    );
    let to_core = (core - g.cell_centre(10, 9, 1))
        .truncate()
        .extend(0.0)
        .normalize();
    assert!(
        reference::confinement_direction(eta).dot(to_core) > 0.99,
        "{c}"
    );

    // ε = 0: no force at all, the face velocities come back bit for bit.
    let off = AirParams {
        vorticity: 0.0,
        ..params
    };
    let air = AirBuffers::new(&ctx, &g, &off, &[], &f.to_f32());
    air.write_dt(&ctx, dt as f32);
    let forces = ForcesPass::new(&ctx, &air).unwrap();
    submit(&ctx, |p| {
        forces.encode_vorticity(p);
        forces.encode_forces(p);
    });
    let conf = read_vec4(&ctx, &forces.confinement, g.cell_count());
    assert!(conf.iter().all(|v| *v == DVec3::ZERO));
    assert_eq!(
        air.download(&ctx).unwrap().to_f64().velocity,
        f64_in.velocity
    );
}

#[test]
fn two_gpu_runs_are_bit_identical() {
    let s = scene([FaceBoundary::Closed; 6]);
    let params = moving_params();
    let ctx = gpu();
    let run = || {
        let (a, b) = gpu_scene(&ctx, &s, &params, 0.004);
        (a.to_f32(), b.to_f32())
    };
    let (a1, b1) = run();
    let (a2, b2) = run();
    let bits = |f: &AirFields<f32>| -> Vec<u32> {
        f.velocity
            .iter()
            .flatten()
            .chain(&f.temperature)
            .chain(&f.vapour)
            .chain(f.cell_velocity.iter().flatten())
            .map(|x| x.to_bits())
            .collect()
    };
    assert_eq!(bits(&a1), bits(&a2));
    assert_eq!(bits(&b1), bits(&b2));
    assert_eq!(b1.kind, b2.kind);
}

/// Trilinear sample of a field stored at points `origin + (index + offset) Δx` of a
/// `dims` lattice, clamped to it (test-local semi-Lagrangian helper).
fn sample(g: &AirGrid, values: &[f64], dims: UVec3, offset: DVec3, p: DVec3) -> f64 {
    let q = (p - g.origin) / g.dx - offset;
    let max = dims.as_dvec3() - 1.0;
    let q = q.clamp(DVec3::ZERO, max);
    let i0 = q.floor().min(max - 1.0).max(DVec3::ZERO);
    let t = q - i0;
    let at = |i: usize, j: usize, k: usize| {
        let c = [i, j, k];
        let c: Vec<usize> = (0..3).map(|a| c[a].min(dims[a] as usize - 1)).collect();
        values[c[0] + dims.x as usize * (c[1] + dims.y as usize * c[2])]
    };
    let (i, j, k) = (i0.x as usize, i0.y as usize, i0.z as usize);
    let mut v = 0.0;
    for (dk, wk) in [(0, 1.0 - t.z), (1, t.z)] {
        for (dj, wj) in [(0, 1.0 - t.y), (1, t.y)] {
            for (di, wi) in [(0, 1.0 - t.x), (1, t.x)] {
                v += wi * wj * wk * at(i + di, j + dj, k + dk);
            }
        }
    }
    v
}

#[test]
fn a_warm_blob_rises_and_a_humid_blob_sinks() {
    // G7 over 0.5 s on the f64 reference: forces, projection, and a first-order
    // semi-Lagrangian advection of T_c and ρ_c (test-local; velocity itself is not advected,
    // which only removes the nonlinear term). The (T − T_amb)-weighted centroid climbs every
    // step and the (ρ − ρ_amb)-weighted one falls (α > 0).
    let params = AirParams {
        alpha: 20.0,
        ambient_vapour: 0.003,
        ..AirParams::default()
    };
    let (g, mut f) = uniform_box(params.ambient_temperature, params.ambient_vapour);
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        if (2..5).contains(&i) && (3..6).contains(&j) && (4..7).contains(&k) {
            f.temperature[c] += 6.0;
        }
        if (7..10).contains(&i) && (6..9).contains(&j) && (4..7).contains(&k) {
            f.vapour[c] += 0.01;
        }
    }
    let centroid = |f: &AirFields<f64>| {
        let (mut wt, mut yt, mut wr, mut yr) = (0.0, 0.0, 0.0, 0.0);
        for c in 0..g.cell_count() {
            let (i, j, k) = g.cell_coords(c);
            let y = g.cell_centre(i, j, k).y;
            let dt = f.temperature[c] - params.ambient_temperature;
            let dr = f.vapour[c] - params.ambient_vapour;
            wt += dt;
            yt += dt * y;
            wr += dr;
            yr += dr * y;
        }
        (yt / wt, yr / wr)
    };
    let dt = 0.01;
    let (mut warm, mut humid) = centroid(&f);
    let start = (warm, humid);
    let none = vec![DVec3::ZERO; g.cell_count()];
    for _ in 0..50 {
        reference::enforce_boundary(&g, &mut f);
        reference::apply_forces(&g, &params, &none, dt, &mut f);
        pressure::project(&g, &mut f, 1e-10, 500);
        let uc = reference::centre_velocity(&g, &f);
        let old = f.clone();
        for c in 0..g.cell_count() {
            let (i, j, k) = g.cell_coords(c);
            let back = g.cell_centre(i, j, k) - dt * uc[c];
            f.temperature[c] = sample(&g, &old.temperature, g.dims, DVec3::splat(0.5), back);
            f.vapour[c] = sample(&g, &old.vapour, g.dims, DVec3::splat(0.5), back);
        }
        let (w, h) = centroid(&f);
        assert!(
            w > warm && h < humid,
            "warm {warm} → {w}, humid {humid} → {h}"
        );
        (warm, humid) = (w, h);
    }
    eprintln!(
        "G7 over 0.5 s: warm centroid {:.4} → {warm:.4} m, humid {:.4} → {humid:.4} m",
        start.0, start.1
    );
    assert!(warm - start.0 > 0.1 * g.dx && start.1 - humid > 0.1 * g.dx);
}
