//! Textured rigid surfaces (ch. 4 Sec. 4.2.3, 4.3.2): the cup boundary (sampling, a cup of
//! water on the GPU), the texel atlas (exact areas, normals, mask, max masses), the Poisson
//! seeds and footprints (check P5) and the texel temperatures of Eq. 3.12 (check H5, GPU
//! against the f64 twin).

use std::f64::consts::PI;

use glam::{DVec3, Vec3};
use sphlux::gpu::{read_buffer, GpuContext};
use sphlux::phase::atlas::{TexelAtlas, WATER_DENSITY};
use sphlux::phase::gpu::texel_temperature::TexelTemperaturePass;
use sphlux::scene::CupShape;
use sphlux::settings::{parse_settings, Boundary, Settings, TextureSettings, Thermal};
use sphlux::sim::setup::{sample_boundaries_marked, SolverSetup};
use wgpu::util::DeviceExt;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

fn cup(bottom: [f32; 3], radius: f32, height: f32, wall: f32) -> Boundary {
    Boundary::Cup {
        bottom,
        radius,
        height,
        wall,
        temperature: None,
        heat_conductivity: 1.0,
        thermal: Thermal::Fixed,
        density: 2500.0,
        heat_capacity: 840.0,
        texture: None,
    }
}

fn radial(p: DVec3, c: DVec3) -> f64 {
    (p.x - c.x).hypot(p.z - c.z)
}

#[test]
fn a_cup_samples_one_particle_per_s3_of_its_wall_and_none_in_the_cavity() {
    let (s, h) = (0.01, 0.02);
    let (r, hgt, w) = (0.05, 0.08, 0.02);
    let c = DVec3::new(0.1, 0.2, -0.1);
    let b = cup(c.as_vec3().to_array(), r as f32, hgt as f32, w as f32);
    let points = sample_boundaries_marked(std::slice::from_ref(&b), s, h);
    // The solid: the side wall and the bottom.
    let volume = PI * ((r + w) * (r + w) - r * r) * (hgt + w) + PI * r * r * w;
    let n = points.len() as f64;
    assert!(
        (n / (volume / (s * s * s)) - 1.0).abs() < 0.02,
        "{n} particles for {} s³",
        volume / s.powi(3)
    );
    // Per side layer k at r_k = R + (k + ½)s: one particle per s² of its cylinder.
    for k in 0..2 {
        let rk = r + (k as f64 + 0.5) * s;
        let layer = points
            .iter()
            .filter(|(p, _)| (radial(p.as_dvec3(), c) - rk).abs() < 0.25 * s)
            .count() as f64;
        let want = 2.0 * PI * rk * (hgt + w) / (s * s);
        assert!(
            (layer / want - 1.0).abs() < 0.02,
            "layer {k}: {layer} for {want}"
        );
    }
    let shape = CupShape::new(c.as_vec3().to_array(), r as f32, hgt as f32, w as f32);
    for (p, outer) in &points {
        let p = p.as_dvec3();
        let in_cavity = radial(p, c) < r - 1e-6 && p.y > c.y + 1e-6;
        assert!(!in_cavity, "{p} lies in the cavity");
        assert!(shape.contains(p), "{p} lies outside the cup's solid");
        assert!(outer, "a wall of two layers is all outer layers");
    }
    // A thick wall keeps only the layers within ⌈h/s⌉·s of a surface; a dynamic one is filled.
    let thick = cup(c.as_vec3().to_array(), r as f32, hgt as f32, 0.06);
    let shell = sample_boundaries_marked(std::slice::from_ref(&thick), s, h);
    let shape = CupShape::new(c.as_vec3().to_array(), r as f32, hgt as f32, 0.06);
    assert!(shell
        .iter()
        .all(|(p, _)| shape.depth(p.as_dvec3()) < 2.0 * s));
    let mut filled = thick.clone();
    *filled.thermal_mut().mode = Thermal::Dynamic;
    *filled.thermal_mut().temperature = Some(20.0);
    let all = sample_boundaries_marked(std::slice::from_ref(&filled), s, h).len() as f64;
    let volume = PI * ((r + 0.06f64).powi(2) - r * r) * (hgt + 0.06) + PI * r * r * 0.06;
    assert!((all / (volume / s.powi(3)) - 1.0).abs() < 0.02, "{all}");
    assert!((shell.len() as f64) < 0.9 * all);
}

const CUP_SCENE: &str = r#"
[simulation]
particle_spacing = 0.02
time_step = { max = 0.004 }

[[fluids]]
shape = { kind = "box", min = [-0.04, 0.0, -0.04], max = [0.04, 0.04, 0.04] }

[[boundaries]]
kind = "cup"
bottom = [0.0, 0.0, 0.0]
radius = 0.06
height = 0.12
wall = 0.04
"#;

#[test]
fn a_cup_too_thin_for_its_layers_is_refused_at_its_wall() {
    let text = CUP_SCENE.replace("wall = 0.04", "wall = 0.03");
    let err = parse_settings(&text, "cup.toml", "cup")
        .unwrap_err()
        .to_string();
    assert!(err.contains("boundaries.0.wall"), "{err}");
    assert!(err.contains("cup.toml"), "{err}");
    assert!(parse_settings(CUP_SCENE, "cup.toml", "cup").is_ok());
}

#[test]
fn a_cup_of_water_stays_in_the_cup_on_the_gpu() {
    let settings = parse_settings(CUP_SCENE, "cup.toml", "cup").unwrap();
    let setup = SolverSetup::from_settings(&settings);
    assert!(setup.fluid.len() >= 27, "{}", setup.fluid.len());
    let ctx = gpu();
    let mut solver = sphlux::sim::gpu::GpuSolver::new(&ctx, &setup).unwrap();
    // Checked every 0.05 s: inside the inner radius and above the floor (fluid particles
    // keep about s from the first layer of boundary particles, R + s/2 and s/2 below).
    let mut snap = solver.snapshot(&ctx).unwrap();
    for k in 1..=6 {
        solver.advance_to(&ctx, 0.05 * k as f32).unwrap();
        snap = solver.snapshot(&ctx).unwrap();
        assert_eq!(snap.position.len(), setup.fluid.len());
        for p in &snap.position {
            let p = p.truncate().as_dvec3();
            let r = p.x.hypot(p.z);
            assert!(r < 0.06 && p.y > 0.0 && p.y < 0.12, "{p} left the cup");
        }
    }
    // And it flowed: the block (two layers, top at y = 0.03, r ≤ 0.042) spread over the floor.
    let top = snap.position.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    let wide = snap
        .position
        .iter()
        .map(|p| p.x.hypot(p.z))
        .fold(0.0, f32::max);
    assert!(top < 0.02 && wide > 0.045, "top {top}, radius {wide}");
}

fn textured(mut b: Boundary, texture: TextureSettings) -> Boundary {
    match &mut b {
        Boundary::Container { texture: t, .. }
        | Boundary::Box { texture: t, .. }
        | Boundary::Sphere { texture: t, .. }
        | Boundary::Cup { texture: t, .. } => *t = Some(texture),
    }
    b
}

fn texture(texel: f32) -> TextureSettings {
    TextureSettings {
        texel_size: texel,
        ..Default::default()
    }
}

fn boxed(min: [f32; 3], max: [f32; 3]) -> Boundary {
    Boundary::Box {
        min,
        max,
        temperature: None,
        heat_conductivity: 1.0,
        thermal: Thermal::Fixed,
        density: 2500.0,
        heat_capacity: 840.0,
        texture: None,
    }
}

fn container(min: [f32; 3], max: [f32; 3], open_top: bool) -> Boundary {
    Boundary::Container {
        min,
        max,
        open_top,
        temperature: None,
        heat_conductivity: 1.0,
        thermal: Thermal::Fixed,
        density: 2500.0,
        heat_capacity: 840.0,
        texture: None,
    }
}

fn sphere(center: [f32; 3], radius: f32) -> Boundary {
    Boundary::Sphere {
        center,
        radius,
        temperature: None,
        heat_conductivity: 1.0,
        thermal: Thermal::Fixed,
        density: 2500.0,
        heat_capacity: 840.0,
        texture: None,
    }
}

/// The f64 value of an f32 setting (the atlas reads the settings' f32 values).
fn f(x: f32) -> f64 {
    x as f64
}

/// Edge lengths of min..max from the f32 settings.
fn size(min: [f32; 3], max: [f32; 3]) -> DVec3 {
    Vec3::from(max).as_dvec3() - Vec3::from(min).as_dvec3()
}

/// One boundary of each kind, textured, at s = 0.02, h = 0.04 (two layers), and the analytic
/// area of each one's textured surface.
fn scene() -> (Vec<Boundary>, Vec<f64>, f64, f64) {
    let (s, h) = (0.02, 0.04);
    let pad = 2.0 * s;
    let t = texture(0.01);
    let (bmin, bmax) = ([0.0, 0.0, 0.0], [0.1, 0.06, 0.08]);
    let (omin, omax) = ([-1.0, 0.0, -1.0], [-0.7, 0.2, -0.75]);
    let (cmin, cmax) = ([1.0, 0.0, 1.0], [1.3, 0.2, 1.25]);
    let (rs, r, hgt, w) = (0.045f32, 0.05f32, 0.07f32, 0.04f32);
    let boundaries = vec![
        textured(boxed(bmin, bmax), t.clone()),
        textured(container(omin, omax, true), t.clone()),
        textured(container(cmin, cmax, false), t.clone()),
        textured(sphere([0.0, 1.0, 0.0], rs), t.clone()),
        textured(cup([2.0, 0.0, 0.0], r, hgt, w), t.clone()),
        // Untextured: no charts.
        sphere([0.0, -1.0, 0.0], 0.05),
    ];
    let faces = |d: DVec3| 2.0 * (d.x * d.y + d.y * d.z + d.z * d.x);
    let open = size(omin, omax);
    let padded_open = open + DVec3::new(2.0 * pad, pad, 2.0 * pad);
    let closed = size(cmin, cmax);
    let (r, hgt, w) = (f(r), f(hgt), f(w));
    let areas = vec![
        faces(size(bmin, bmax)),
        // Open top: the inner floor and four walls; outside, the padded bottom and the walls
        // up to the rim.
        faces(open) - open.x * open.z + faces(padded_open) - padded_open.x * padded_open.z,
        faces(closed) + faces(closed + 2.0 * pad),
        4.0 * PI * f(rs) * f(rs),
        // Inner side, outer side, floor, outer bottom, rim.
        2.0 * PI * r * hgt
            + 2.0 * PI * (r + w) * (hgt + w)
            + PI * r * r
            + PI * (r + w) * (r + w)
            + PI * ((r + w) * (r + w) - r * r),
        0.0,
    ];
    (boundaries, areas, s, h)
}

fn build(boundaries: &[Boundary], s: f64, h: f64) -> TexelAtlas {
    TexelAtlas::build(boundaries, s, h, None, &Default::default()).unwrap()
}

#[test]
fn texel_areas_sum_to_each_boundarys_analytic_surface_and_normals_point_out() {
    let (boundaries, areas, s, h) = scene();
    let atlas = build(&boundaries, s, h);
    for (b, want) in areas.iter().enumerate() {
        let sum: f64 = (0..atlas.texel_count())
            .filter(|&t| atlas.boundaries[t] == b as u32)
            .map(|t| atlas.areas[t])
            .sum();
        if *want == 0.0 {
            assert_eq!(sum, 0.0);
        } else {
            assert!(
                (sum / want - 1.0).abs() < 1e-9,
                "boundary {b}: {sum} for {want}"
            );
        }
    }
    // Film: m^max_t = ρ_w A_t δ_max without a mask (δ_max = 1e-4 by default).
    for t in 0..atlas.texel_count() {
        let want = WATER_DENSITY * atlas.areas[t] * f(1e-4);
        assert!((atlas.max_masses[t] / want - 1.0).abs() < 1e-12);
    }
    // Normals point away from the solid: a step along them leaves it, a step against enters.
    let e = 1e-4;
    for t in 0..atlas.texel_count() {
        let (x, n) = (atlas.positions[t], atlas.normals[t]);
        let solid = |p: DVec3| match &boundaries[atlas.boundaries[t] as usize] {
            Boundary::Box { min, max, .. } => {
                p.cmpge(Vec3::from(*min).as_dvec3()).all()
                    && p.cmple(Vec3::from(*max).as_dvec3()).all()
            }
            Boundary::Sphere { center, radius, .. } => {
                p.distance(Vec3::from(*center).as_dvec3()) <= *radius as f64
            }
            Boundary::Cup {
                bottom,
                radius,
                height,
                wall,
                ..
            } => CupShape::new(*bottom, *radius, *height, *wall).contains(p),
            Boundary::Container { min, max, .. } => {
                // The walls: outside the inner box, inside the padded one.
                let (lo, hi) = (Vec3::from(*min).as_dvec3(), Vec3::from(*max).as_dvec3());
                let inside = p.cmpgt(lo).all() && p.cmplt(hi).all();
                let pad = DVec3::splat(2.0 * s);
                let outer = p.cmpge(lo - pad).all() && p.cmple(hi + pad).all();
                !inside && outer
            }
        };
        assert!(
            !solid(x + e * n),
            "texel {t} at {x}: {n} points into the solid"
        );
        assert!(solid(x - e * n), "texel {t} at {x}: −{n} leaves the solid");
    }
    // Texel centres lie on the surface: the sphere's at its radius.
    for t in (0..atlas.texel_count()).filter(|&t| atlas.boundaries[t] == 3) {
        assert!((atlas.positions[t].distance(DVec3::new(0.0, 1.0, 0.0)) - f(0.045)).abs() < 1e-12);
    }
    // Default texel size s/6.
    let auto = build(&[textured(sphere([0.0; 3], 0.045), texture(0.0))], s, h);
    let edge = (auto.areas.iter().sum::<f64>() / auto.texel_count() as f64).sqrt();
    assert!((edge / (s / 6.0) - 1.0).abs() < 0.15, "{edge}");
}

#[test]
fn a_mask_png_scales_the_max_mass_on_the_charts_facing_its_normal() {
    let dir = tempfile::tempdir().unwrap();
    // 2 × 2 pixels, top row first: black, white / grey 128, white.
    let img = image::GrayImage::from_raw(2, 2, vec![0, 255, 128, 255]).unwrap();
    img.save(dir.path().join("logo.png")).unwrap();
    let t = TextureSettings {
        texel_size: 0.01,
        film_thickness: 2e-4,
        mask: Some("logo.png".into()),
        mask_normal: Some([0.0, 0.0, 1.0]),
        ..Default::default()
    };
    let b = textured(boxed([0.0; 3], [0.1, 0.06, 0.08]), t);
    let atlas = TexelAtlas::build(
        std::slice::from_ref(&b),
        0.02,
        0.04,
        Some(dir.path()),
        &Default::default(),
    )
    .unwrap();
    let mut seen = [0; 4];
    for t in 0..atlas.texel_count() {
        let full = WATER_DENSITY * atlas.areas[t] * 2e-4;
        let (x, n) = (atlas.positions[t], atlas.normals[t]);
        // The +z face: u along x, v along y, the image's top row at v = 1 (+y).
        let want = if n.z > 0.5 {
            let (left, top) = (x.x < 0.05, x.y > 0.03);
            seen[(left as usize) * 2 + top as usize] += 1;
            match (left, top) {
                (true, true) => 0.0,
                (true, false) => 128.0 / 255.0,
                _ => 1.0,
            }
        } else {
            1.0
        };
        assert!(
            (atlas.max_masses[t] - want * full).abs() <= 1e-6 * full,
            "texel {t} at {x}: {} for {}",
            atlas.max_masses[t],
            want * full
        );
    }
    assert!(seen.iter().all(|&k| k > 0), "{seen:?}");
    // Errors name the field and the file.
    let mut missing = b.clone();
    if let Boundary::Box { texture, .. } = &mut missing {
        texture.as_mut().unwrap().mask = Some("nope.png".into());
    }
    let err = TexelAtlas::build(
        &[missing],
        0.02,
        0.04,
        Some(dir.path()),
        &Default::default(),
    )
    .unwrap_err();
    assert_eq!(err.path, "boundaries.0.texture.mask");
    assert!(err.message.contains("nope.png"), "{err}");
    // A texel size that would need too many texels is refused at the key.
    let tiny = textured(boxed([0.0; 3], [1.0; 3]), texture(1e-5));
    let err = TexelAtlas::build(&[tiny], 0.02, 0.04, None, &Default::default()).unwrap_err();
    assert_eq!(err.path, "boundaries.0.texture.texel_size");
}

#[test]
fn poisson_seeds_keep_r_p_apart_cover_every_texel_and_their_footprints_partition_the_texels() {
    let (boundaries, areas, s, h) = scene();
    let atlas = build(&boundaries, s, h);
    let same_side = |a: DVec3, b: DVec3| a.dot(b) > -0.5;
    for (b, area) in areas.iter().enumerate().take(5) {
        let r = atlas.seed_radii[b];
        assert_eq!(r, s, "r_P defaults to the spacing");
        let seeds: Vec<usize> = (0..atlas.seeds.len())
            .filter(|&k| atlas.seeds[k].boundary == b as u32)
            .collect();
        // Discs of radius r_P around the seeds cover the surface: N π r_P² ≥ A.
        assert!(
            seeds.len() as f64 * PI * r * r >= *area,
            "boundary {b}: {}",
            seeds.len()
        );
        let mut closest = f64::INFINITY;
        for (i, &a) in seeds.iter().enumerate() {
            let sa = &atlas.seeds[a];
            assert!((sa.position - (sa.surface + 0.5 * s * sa.normal)).length() < 1e-12);
            for &c in &seeds[i + 1..] {
                let sc = &atlas.seeds[c];
                if same_side(sa.normal, sc.normal) {
                    closest = closest.min(sa.surface.distance(sc.surface));
                }
            }
        }
        assert!(
            closest >= r,
            "boundary {b}: seeds {closest} apart, r_P = {r}"
        );
        for t in (0..atlas.texel_count()).filter(|&t| atlas.boundaries[t] == b as u32) {
            let (x, n) = (atlas.positions[t], atlas.normals[t]);
            let f = atlas.footprints[t] as usize;
            assert_eq!(atlas.seeds[f].boundary, b as u32);
            let d = atlas.seeds[f].surface.distance(x);
            assert!(d <= 2.0 * r, "texel {t}: its seed is {d} away");
            // The footprint is the nearest seed of the texel's side (brute force).
            let nearest = seeds
                .iter()
                .filter(|&&k| same_side(atlas.seeds[k].normal, n))
                .map(|&k| atlas.seeds[k].surface.distance(x))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(d, nearest, "texel {t}");
        }
    }
    // Every texel has exactly one footprint, and every seed's footprint holds texels.
    assert_eq!(atlas.footprints.len(), atlas.texel_count());
    let masses = atlas.footprint_max_masses();
    assert!(masses.iter().all(|&m| m > 0.0));
    let total: f64 = masses.iter().sum();
    let want: f64 = atlas.max_masses.iter().sum();
    assert!((total / want - 1.0).abs() < 1e-12);
    // A footprint lies within r_P of its seed: at most ρ_w δ_max π (r_P + a texel)².
    let bound = WATER_DENSITY * 1e-4 * PI * (s + 0.01 * 2f64.sqrt()).powi(2);
    assert!(atlas.max_footprint_mass() <= bound);
    assert_eq!(atlas.emission_warnings(0.0), Vec::<String>::new());
    let warnings = atlas.emission_warnings(1.0);
    assert_eq!(warnings.len(), 5, "{warnings:?}");
    assert!(warnings[0].starts_with("boundaries.0.texture"));
    // Deterministic.
    let again = build(&boundaries, s, h);
    assert_eq!(again.seeds, atlas.seeds);
    assert_eq!(again.footprints, atlas.footprints);
}

/// A dynamic textured box (and a fixed and an adiabatic one) sampled by the solver's set-up.
fn thermal_scene() -> (Settings, SolverSetup) {
    let text = r#"
[simulation]
particle_spacing = 0.02

[[boundaries]]
kind = "box"
min = [0.0, 0.0, 0.0]
max = [0.2, 0.12, 0.16]
temperature = 30.0
thermal = "dynamic"
texture = { texel_size = 0.01 }

[[boundaries]]
kind = "box"
min = [0.4, 0.0, 0.0]
max = [0.5, 0.1, 0.1]
temperature = 5.0
texture = { texel_size = 0.02 }

[[boundaries]]
kind = "sphere"
center = [0.7, 0.1, 0.1]
radius = 0.05
texture = { texel_size = 0.02 }
"#;
    let settings = parse_settings(text, "thermal.toml", "thermal").unwrap();
    let setup = SolverSetup::from_settings(&settings);
    (settings, setup)
}

/// T_t on the GPU for rigid temperatures `tk` (set-up order).
fn gpu_temperatures(
    ctx: &GpuContext,
    atlas: &TexelAtlas,
    settings: &Settings,
    tk: &[f64],
) -> Vec<f32> {
    let per_boundary = TexelAtlas::boundary_temperatures(&settings.boundaries, -1.0);
    let thermal: Vec<[f32; 2]> = tk.iter().map(|&t| [t as f32, 1.0]).collect();
    let buffer = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("test boundary thermal"),
            contents: bytemuck::cast_slice(&thermal),
            usage: wgpu::BufferUsages::STORAGE,
        });
    let pass = TexelTemperaturePass::new(ctx, atlas, &per_boundary, &atlas.rigid, &buffer).unwrap();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        let mut cp = encoder.begin_compute_pass(&Default::default());
        pass.record(&mut cp);
    }
    ctx.queue.submit([encoder.finish()]);
    let bytes = read_buffer(ctx, &pass.temperature, atlas.texel_count() as u64 * 4).unwrap();
    bytemuck::cast_slice(&bytes).to_vec()
}

#[test]
fn texel_temperatures_reproduce_constant_and_linear_rigid_fields_on_cpu_and_gpu() {
    let (settings, setup) = thermal_scene();
    let (s, h) = (setup.params.spacing, setup.params.h);
    let atlas = TexelAtlas::build(&settings.boundaries, s, h, None, &setup.boundary).unwrap();
    let per_boundary = TexelAtlas::boundary_temperatures(&settings.boundaries, -1.0);
    let x: Vec<DVec3> = setup
        .boundary
        .position
        .iter()
        .map(|p| p.as_dvec3())
        .collect();
    let dynamic = |t: usize| atlas.boundaries[t] == 0;
    // Every texel of the dynamic box has rigid neighbours, the others none.
    for t in 0..atlas.texel_count() {
        let n = atlas.rigid.start[t + 1] - atlas.rigid.start[t];
        assert_eq!(n > 0, dynamic(t), "texel {t}");
    }
    let ctx = gpu();
    // A constant T_k = 37 °C is reproduced; fixed walls hold their thermostat, adiabatic ones
    // the given value.
    let constant = vec![37.0; x.len()];
    let cpu = atlas.texel_temperatures(&per_boundary, &constant);
    let gpu = gpu_temperatures(&ctx, &atlas, &settings, &constant);
    for t in 0..atlas.texel_count() {
        let want = match atlas.boundaries[t] {
            0 => 37.0,
            1 => 5.0,
            _ => -1.0,
        };
        assert!(
            (cpu[t] - want).abs() <= 1e-12 * want.abs(),
            "texel {t}: {}",
            cpu[t]
        );
        assert!(
            (gpu[t] as f64 - want).abs() <= 1e-6 * want.abs(),
            "texel {t}: {}",
            gpu[t]
        );
    }
    // A linear field along the faces (T = 20 + 100 K/m · (x + 2y + 3z), its gradient
    // tangential to the +x and −x faces only in y and z, so use g ⟂ x there): within 2 % of
    // its variation over h at texels h or more from the face's edges.
    let g = DVec3::new(0.0, 100.0, -60.0);
    let field: Vec<f64> = x.iter().map(|p| 20.0 + g.dot(*p)).collect();
    let cpu = atlas.texel_temperatures(&per_boundary, &field);
    let gpu = gpu_temperatures(&ctx, &atlas, &settings, &field);
    let (lo, hi) = (DVec3::ZERO, DVec3::new(0.2, 0.12, 0.16));
    let mut checked = 0;
    let mut worst = 0.0f64;
    for t in (0..atlas.texel_count()).filter(|&t| dynamic(t)) {
        let (p, n) = (atlas.positions[t], atlas.normals[t]);
        let interior = (p - lo).min(hi - p) + n.abs() * 1.0;
        if n.x.abs() < 0.5 || interior.min_element() < h {
            continue;
        }
        let want = 20.0 + g.dot(p);
        let err = (cpu[t] - want).abs() / (g.length() * h);
        worst = worst.max(err);
        checked += 1;
        assert!(err < 0.02, "texel {t} at {p}: {} for {want}", cpu[t]);
    }
    assert!(checked > 10, "{checked}");
    eprintln!("linear field: {checked} texels, worst error {worst:.2e} of g·h");
    // GPU against the f64 twin over all texels.
    let scale = field.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    for t in 0..atlas.texel_count() {
        assert!(
            (gpu[t] as f64 - cpu[t]).abs() <= 1e-5 * scale,
            "texel {t}: GPU {} CPU {}",
            gpu[t],
            cpu[t]
        );
    }
}
