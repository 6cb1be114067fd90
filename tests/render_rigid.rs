//! The rigid surface pass (`render::rigid`, shaders/rigid.wgsl) on the software GPU, on small
//! images: boxes and spheres land where their analytic projections say, opaque surfaces hide
//! what is behind them from the particles and the volume ray caster alike, containers are cut
//! away, a film fogs a surface as the CPU shading twin says, and the WGSL chart and film
//! functions match their Rust twins.

use glam::{DVec3, Vec2, Vec3};
use sphlux::camera::Camera;
use sphlux::gpu::pass::{storage_read, storage_rw};
use sphlux::gpu::{read_buffer, GpuContext, GpuTimer, Shader};
use sphlux::phase::chart::{Chart, ChartShape};
use sphlux::render::particles::CameraUniform;
use sphlux::render::rigid::{
    fog_fraction, shade, texel_area, trail_weight, RigidTexels, RigidView, Shading,
};
use sphlux::render::{
    linear_to_srgb, srgb_to_linear, FrameInputs, FrameRenderer, OffscreenTarget, OFFSCREEN_FORMAT,
};
use sphlux::scene::ParticleSet;
use sphlux::settings::{Boundary, RenderMode, RenderSettings};
use sphlux::sim::ParticleBuffers;
use wgpu::util::DeviceExt;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (install mesa-vulkan-drivers)")
}

const BACKGROUND: [u8; 3] = [0, 0, 0];

/// Black background, no outlines: only the rigid pass (and what the test adds) draws.
fn settings() -> RenderSettings {
    let mut s = RenderSettings {
        background: [0.0; 3],
        show_boundaries: false,
        ..Default::default()
    };
    s.rigid.show = true;
    s.rigid.color = [0.7, 0.3, 0.2];
    s
}

fn box_boundary(min: [f32; 3], max: [f32; 3]) -> Boundary {
    toml::from_str(&format!("kind = \"box\"\nmin = {min:?}\nmax = {max:?}\n")).unwrap()
}

fn container(min: [f32; 3], max: [f32; 3]) -> Boundary {
    toml::from_str(&format!(
        "kind = \"container\"\nmin = {min:?}\nmax = {max:?}\n"
    ))
    .unwrap()
}

fn sphere(center: [f32; 3], radius: f32) -> Boundary {
    toml::from_str(&format!(
        "kind = \"sphere\"\ncenter = {center:?}\nradius = {radius:?}\n"
    ))
    .unwrap()
}

struct Scene<'a> {
    camera: Camera,
    settings: RenderSettings,
    boundaries: Vec<Boundary>,
    particles: ParticleSet,
    rigid: Option<RigidView<'a>>,
    size: (u32, u32),
}

fn render(ctx: &GpuContext, scene: &Scene<'_>) -> image::RgbaImage {
    let buffers =
        ParticleBuffers::upload(ctx, &scene.particles, scene.particles.len().max(1)).unwrap();
    let mut renderer = FrameRenderer::new(ctx, OFFSCREEN_FORMAT);
    let target = OffscreenTarget::new(ctx, scene.size.0, scene.size.1);
    let mut timer = GpuTimer::new(ctx, 8);
    let inputs = FrameInputs {
        camera: &scene.camera,
        settings: &scene.settings,
        boundaries: &scene.boundaries,
        particle_spacing: 0.05,
        particles: &buffers,
        fields: None,
        feathers: None,
        air: None,
        rigid: scene.rigid,
    };
    renderer
        .render_offscreen_unread(ctx, &target, &inputs, &mut timer)
        .unwrap();
    let image = target.read(ctx).unwrap();
    ctx.check_errors().unwrap();
    image
}

fn is_background(p: &image::Rgba<u8>) -> bool {
    p[0] == BACKGROUND[0] && p[1] == BACKGROUND[1] && p[2] == BACKGROUND[2]
}

/// Pixel coordinates (y down) of world point `p`.
fn project(camera: &Camera, size: (u32, u32), p: Vec3) -> Vec2 {
    let u = CameraUniform::new(camera, size.0, size.1);
    let clip = u.proj() * u.view() * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    Vec2::new(
        (ndc.x * 0.5 + 0.5) * size.0 as f32,
        (0.5 - ndc.y * 0.5) * size.1 as f32,
    )
}

/// The convex hull of `points` (counter-clockwise in y-up terms), Andrew's monotone chain.
fn hull(mut points: Vec<Vec2>) -> Vec<Vec2> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp_dot(b - o);
    let mut lower: Vec<Vec2> = Vec::new();
    for &p in &points {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<Vec2> = Vec::new();
    for &p in points.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// Signed distance of `p` from the convex polygon `poly` (negative inside).
fn signed_distance(poly: &[Vec2], p: Vec2) -> f32 {
    let mut outside = f32::MIN;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let edge = b - a;
        // Outward normal of a counter-clockwise polygon.
        let n = Vec2::new(edge.y, -edge.x).normalize();
        outside = outside.max((p - a).dot(n));
    }
    outside
}

#[test]
fn a_box_covers_exactly_its_projected_outline_and_is_lit() {
    let ctx = gpu();
    let (lo, hi) = ([-0.3, -0.25, -0.2], [0.3, 0.25, 0.2]);
    let scene = Scene {
        camera: Camera {
            eye: Vec3::new(1.2, 0.9, 1.6),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_deg: 45.0,
        },
        settings: settings(),
        boundaries: vec![box_boundary(lo, hi)],
        particles: ParticleSet::default(),
        rigid: None,
        size: (96, 72),
    };
    let img = render(&ctx, &scene);
    let corners: Vec<Vec2> = (0..8)
        .map(|i| {
            let c = Vec3::new(
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            );
            project(&scene.camera, scene.size, c)
        })
        .collect();
    // Hull in pixel coordinates (y down): flip y for the orientation, back for the test.
    let flipped = hull(corners.iter().map(|p| Vec2::new(p.x, -p.y)).collect());
    let (mut inside, mut outside) = (0, 0);
    let mut colours = std::collections::BTreeSet::new();
    for (x, y, p) in img.enumerate_pixels() {
        let centre = Vec2::new(x as f32 + 0.5, -(y as f32 + 0.5));
        let d = signed_distance(&flipped, centre);
        if d < -1.0 {
            assert!(
                !is_background(p),
                "pixel ({x}, {y}) inside the box is empty"
            );
            colours.insert((p[0] / 8, p[1] / 8, p[2] / 8));
            inside += 1;
        } else if d > 1.0 {
            assert!(
                is_background(p),
                "pixel ({x}, {y}) outside the box is {p:?}"
            );
            outside += 1;
        }
    }
    assert!(inside > 400 && outside > 2000, "{inside} in, {outside} out");
    // Lit: the three visible faces face the light differently.
    assert!(colours.len() >= 3, "face colours {colours:?}");
}

#[test]
fn a_spheres_silhouette_is_the_analytic_circle() {
    let ctx = gpu();
    let (radius, distance, fov) = (0.4f64, 2.0f64, 45.0f64);
    let size = (96u32, 96u32);
    let scene = Scene {
        camera: Camera {
            eye: Vec3::new(0.0, 0.0, distance as f32),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_deg: fov as f32,
        },
        settings: settings(),
        boundaries: vec![sphere([0.0; 3], radius as f32)],
        particles: ParticleSet::default(),
        rigid: None,
        size,
    };
    let img = render(&ctx, &scene);
    // A sphere on the optical axis projects to a circle of angular radius asin(R/d).
    let alpha = (radius / distance).asin();
    let r_px = alpha.tan() / (fov.to_radians() / 2.0).tan() * size.1 as f64 / 2.0;
    let (mut worst_in, mut worst_out) = (f64::MAX, 0.0f64);
    let mut covered = 0;
    for (x, y, p) in img.enumerate_pixels() {
        let d = ((x as f64 + 0.5 - 48.0).powi(2) + (y as f64 + 0.5 - 48.0).powi(2)).sqrt();
        if is_background(p) {
            worst_in = worst_in.min(d);
        } else {
            worst_out = worst_out.max(d);
            covered += 1;
        }
    }
    println!(
        "analytic radius {r_px:.2} px: nearest empty pixel at {worst_in:.2}, farthest covered \
         at {worst_out:.2}, covered {covered} of π r² = {:.0}",
        std::f64::consts::PI * r_px * r_px
    );
    assert!(worst_in > r_px - 1.5, "empty pixel at {worst_in} < {r_px}");
    assert!(
        worst_out < r_px + 1.5,
        "covered pixel at {worst_out} > {r_px}"
    );
    let area = std::f64::consts::PI * r_px * r_px;
    assert!(
        (covered as f64 / area - 1.0).abs() < 0.03,
        "{covered} vs {area}"
    );
}

/// A blob of particles around `centre` (spacing 0.05).
fn blob(centre: Vec3) -> ParticleSet {
    let mut s = ParticleSet::default();
    for i in -1..=1 {
        for j in -1..=1 {
            for k in -1..=1 {
                s.position
                    .push(centre + 0.05 * Vec3::new(i as f32, j as f32, k as f32));
                s.velocity.push(Vec3::ZERO);
                s.concentration.push(1.0);
                s.temperature.push(20.0);
                s.material.push(0);
            }
        }
    }
    s
}

/// The largest channel difference between two images.
fn max_difference(a: &image::RgbaImage, b: &image::RgbaImage) -> u8 {
    a.pixels()
        .zip(b.pixels())
        .flat_map(|(p, q)| (0..3).map(move |c| p[c].abs_diff(q[c])))
        .max()
        .unwrap_or(0)
}

#[test]
fn an_opaque_box_hides_fluid_behind_it_from_particles_and_volume() {
    let ctx = gpu();
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, 2.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 45.0,
    };
    for mode in [RenderMode::Particles, RenderMode::Volume] {
        let mut settings = settings();
        settings.mode = mode;
        settings.range = [0.0, 1.0];
        let scene = |particles| Scene {
            camera,
            settings: settings.clone(),
            boundaries: vec![box_boundary([-0.2; 3], [0.2; 3])],
            particles,
            rigid: None,
            size: (64, 64),
        };
        let alone = render(&ctx, &scene(ParticleSet::default()));
        let behind = render(&ctx, &scene(blob(Vec3::new(0.0, 0.0, -0.5))));
        let in_front = render(&ctx, &scene(blob(Vec3::new(0.0, 0.0, 0.5))));
        let hidden = max_difference(&alone, &behind);
        let shown = max_difference(&alone, &in_front);
        println!("{mode:?}: behind differs by {hidden}, in front by {shown}");
        assert!(
            hidden <= 1,
            "{mode:?}: fluid behind the box shows ({hidden})"
        );
        assert!(
            shown > 40,
            "{mode:?}: fluid in front is not drawn ({shown})"
        );
        // Without the box the blob behind it is seen.
        let mut open = scene(blob(Vec3::new(0.0, 0.0, -0.5)));
        open.boundaries.clear();
        let seen = render(&ctx, &open);
        let background = image::RgbaImage::from_pixel(64, 64, image::Rgba([0, 0, 0, 255]));
        assert!(max_difference(&seen, &background) > 40, "{mode:?}");
    }
}

#[test]
fn a_containers_near_walls_are_cut_away() {
    let ctx = gpu();
    let camera = Camera {
        eye: Vec3::new(0.4, 0.5, 2.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 45.0,
    };
    let scene = |cutaway: bool, particles| {
        let mut settings = settings();
        settings.rigid.cutaway = cutaway;
        settings.range = [0.0, 1.0];
        Scene {
            camera,
            settings,
            boundaries: vec![container([-0.3; 3], [0.3; 3])],
            particles,
            rigid: None,
            size: (64, 64),
        }
    };
    let inside = blob(Vec3::ZERO);
    let cut = max_difference(
        &render(&ctx, &scene(true, ParticleSet::default())),
        &render(&ctx, &scene(true, inside.clone())),
    );
    let closed = max_difference(
        &render(&ctx, &scene(false, ParticleSet::default())),
        &render(&ctx, &scene(false, inside)),
    );
    println!("fluid inside: cut away differs by {cut}, closed by {closed}");
    assert!(
        cut > 40,
        "the fluid inside a cut-away container is hidden ({cut})"
    );
    assert!(
        closed <= 1,
        "a closed container shows its inside ({closed})"
    );
    // The far walls are drawn: the cut-away container is not just background.
    let img = render(&ctx, &scene(true, ParticleSet::default()));
    let drawn = img.pixels().filter(|p| !is_background(p)).count();
    assert!(drawn > 500, "{drawn} wall pixels");
}

fn storage(ctx: &GpuContext, data: &[f32]) -> wgpu::Buffer {
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(data),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        })
}

/// The sRGB byte of a linear value, as the target stores it.
fn srgb_byte(v: f64) -> i32 {
    (linear_to_srgb(v as f32) * 255.0).round() as i32
}

#[test]
fn a_film_fogs_the_surface_and_a_masked_region_stays_dry() {
    let ctx = gpu();
    // A square plate facing the camera, 8 × 1 texels in four stripes of two columns: wet
    // (m = m_max), masked (m = m_max = 0), half the reference film (m_max = 0), dry with a
    // fresh trail (m = 0 < m_max, touched 0.5 s ago).
    let plate = Chart {
        shape: ChartShape::Plane {
            origin: DVec3::new(-0.4, -0.4, 0.0),
            axis_u: DVec3::new(0.8, 0.0, 0.0),
            axis_v: DVec3::new(0.0, 0.8, 0.0),
        },
        nu: 8,
        nv: 1,
        offset: 2,
        boundary: 0,
        outward: 1.0,
    };
    let mut settings = settings();
    // Without a highlight the plate's colour is uniform per stripe (n · l is constant).
    settings.specular = 0.0;
    let reference = settings.rigid.reference_film as f64;
    let area = texel_area(&plate, plate.offset);
    let time = 10.0f32;
    let mut mass = vec![0.0f32; 10];
    let mut max = vec![0.0f32; 10];
    let mut contact = vec![-1e30f32; 10];
    for i in 0..8 {
        let t = plate.offset as usize + i;
        match i / 2 {
            0 => (mass[t], max[t]) = (1e-3, 1e-3),
            1 => {}
            2 => mass[t] = (0.5 * reference * area) as f32,
            _ => {
                max[t] = 1e-3;
                contact[t] = time - 0.5;
            }
        }
    }
    let (m, mx, c) = (
        storage(&ctx, &mass),
        storage(&ctx, &max),
        storage(&ctx, &contact),
    );
    let charts = [plate];
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, 1.5),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 45.0,
    };
    let size = (64u32, 32u32);
    let scene = Scene {
        camera,
        settings: settings.clone(),
        boundaries: vec![box_boundary([-1.0; 3], [-0.9; 3])],
        particles: ParticleSet::default(),
        rigid: Some(RigidView {
            charts: &charts,
            texels: Some(RigidTexels {
                film_mass: &m,
                max_mass: &mx,
                last_contact: &c,
            }),
            time,
        }),
        size,
    };
    let img = render(&ctx, &scene);
    let light = Vec3::from(settings.light_direction).normalize().as_dvec3();
    let s = Shading {
        light,
        ambient: settings.ambient as f64,
        specular: 0.0,
        fog_color: DVec3::from_array(settings.rigid.fog_color.map(|c| srgb_to_linear(c) as f64)),
        roughness: settings.rigid.roughness.map(|r| r as f64),
    };
    let base = DVec3::from_array(settings.rigid.color.map(|c| srgb_to_linear(c) as f64));
    let n = DVec3::Z;
    let view = DVec3::Z;
    let fog_of = |i: usize| {
        let t = plate.offset as usize + i;
        fog_fraction(mass[t] as f64, max[t] as f64, area, reference)
    };
    let trail_of = |i: usize| {
        let t = plate.offset as usize + i;
        trail_weight((time - contact[t]) as f64, settings.rigid.trail_time as f64)
    };
    assert_eq!((fog_of(0), fog_of(2), trail_of(2)), (1.0, 0.0, 0.0));
    assert!((fog_of(4) - 0.5).abs() < 1e-6 && (trail_of(6) - 0.75).abs() < 1e-6);
    // The middle of each stripe against the CPU shading twin.
    let mut stripe = Vec::new();
    for i in [0usize, 2, 4, 6] {
        let centre = project(
            &camera,
            size,
            plate.point((i as f64 + 1.0) / 8.0, 0.5).as_vec3(),
        );
        let p = img.get_pixel(centre.x as u32, centre.y as u32);
        let want = shade(&s, base, n, view, fog_of(i), trail_of(i));
        let want = [want.x, want.y, want.z].map(srgb_byte);
        println!("stripe {i}: {:?} want {want:?}", &p.0[..3]);
        for ch in 0..3 {
            assert!(
                (p[ch] as i32 - want[ch]).abs() <= 2,
                "stripe {i}: {:?} want {want:?}",
                p.0
            );
        }
        stripe.push([p[0] as i32, p[1] as i32, p[2] as i32]);
    }
    // Wet is towards the fog colour, masked is dry, the trail darker than dry.
    let fog = settings.rigid.fog_color.map(|c| (c * 255.0) as i32);
    let distance = |a: [i32; 3], b: [i32; 3]| (0..3).map(|k| (a[k] - b[k]).abs()).sum::<i32>();
    let dry = shade(&s, base, n, view, 0.0, 0.0);
    let dry = [dry.x, dry.y, dry.z].map(srgb_byte);
    assert!(
        distance(stripe[0], fog) + 60 < distance(dry, fog),
        "{stripe:?}"
    );
    assert!(
        distance(stripe[1], dry) <= 3,
        "masked {:?} vs dry {dry:?}",
        stripe[1]
    );
    assert!(stripe[3].iter().sum::<i32>() + 30 < dry.iter().sum::<i32>());
}

#[test]
fn a_fogged_highlight_broadens_and_dims() {
    // The shading twin itself: where the dry highlight peaks, the wet one is weaker; far off
    // the peak, the wet one is stronger (broader).
    let s = Shading {
        light: DVec3::Z,
        ambient: 0.0,
        specular: 1.0,
        fog_color: DVec3::ZERO,
        roughness: [0.15, 0.6],
    };
    let n = DVec3::Z;
    let spec = |view: DVec3, fog: f64| shade(&s, DVec3::ZERO, n, view.normalize(), fog, 0.0).x;
    let (peak_dry, peak_wet) = (spec(DVec3::Z, 0.0), spec(DVec3::Z, 1.0));
    let off = DVec3::new(1.2, 0.0, 1.0);
    let (off_dry, off_wet) = (spec(off, 0.0), spec(off, 1.0));
    assert!(peak_wet < 0.2 * peak_dry, "{peak_wet} vs {peak_dry}");
    assert!(off_wet > 10.0 * off_dry, "{off_wet} vs {off_dry}");
}

/// Charts of every shape and orientation, a centre off the origin (as the atlas has them).
fn test_charts() -> Vec<Chart> {
    let c = DVec3::new(0.1, -0.2, 0.3);
    let chart = |shape, outward, offset| Chart {
        shape,
        nu: 7,
        nv: 5,
        offset,
        boundary: 0,
        outward,
    };
    vec![
        chart(
            ChartShape::Plane {
                origin: c,
                axis_u: DVec3::new(0.2, 0.0, 0.05),
                axis_v: DVec3::new(0.0, 0.0, -0.1),
            },
            1.0,
            0,
        ),
        chart(
            ChartShape::SphereFace {
                centre: c,
                radius: 0.05,
                face: DVec3::Y,
                axis_u: DVec3::Z,
                axis_v: DVec3::X,
            },
            1.0,
            35,
        ),
        chart(
            ChartShape::SphereFace {
                centre: c,
                radius: 0.05,
                face: DVec3::NEG_X,
                axis_u: DVec3::Y,
                axis_v: DVec3::NEG_Z,
            },
            -1.0,
            70,
        ),
        chart(
            ChartShape::Cylinder {
                base: c,
                radius: 0.04,
                axis: DVec3::new(0.0, 0.12, 0.0),
                e1: DVec3::X,
            },
            -1.0,
            105,
        ),
        chart(
            ChartShape::Annulus {
                centre: c,
                normal: DVec3::Y,
                e1: DVec3::Z,
                r0: 0.02,
                r1: 0.05,
            },
            1.0,
            140,
        ),
        chart(
            ChartShape::Annulus {
                centre: c,
                normal: DVec3::NEG_Z,
                e1: DVec3::X,
                r0: 0.0,
                r1: 0.03,
            },
            -1.0,
            175,
        ),
    ]
}

/// A chart's size: what the 1e-5 tolerance is relative to.
fn chart_size(chart: &Chart) -> f64 {
    match chart.shape {
        ChartShape::Plane { axis_u, axis_v, .. } => axis_u.length().max(axis_v.length()),
        ChartShape::SphereFace { radius, .. } => radius,
        ChartShape::Cylinder { radius, axis, .. } => radius.max(axis.length()),
        ChartShape::Annulus { r1, .. } => r1,
    }
}

const KERNEL: &str = "//!include common/phase_chart.wgsl
//!include common/rigid_film.wgsl
struct Probe { uv: vec2<f32>, chart: u32, _pad: u32, film: vec4<f32> }
@group(0) @binding(0) var<storage, read> charts: array<Chart>;
@group(0) @binding(1) var<storage, read> probes: array<Probe>;
@group(0) @binding(2) var<storage, read_write> out: array<vec4<f32>>;
@compute @workgroup_size(1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let p = probes[id.x];
    let ch = charts[p.chart];
    let t = chart_texel(ch, p.uv);
    out[4u * id.x] = vec4<f32>(chart_point(ch, p.uv), bitcast<f32>(t));
    out[4u * id.x + 1u] = vec4<f32>(chart_normal(ch, p.uv), rigid_texel_area(ch, t));
    let fog = rigid_fog(p.film.x, p.film.y, rigid_texel_area(ch, t), p.film.z);
    let shaded = rigid_shade(vec3<f32>(0.6, 0.3, 0.2), vec3<f32>(0.9), chart_normal(ch, p.uv),
        normalize(vec3<f32>(0.3, 0.2, 1.0)), normalize(vec3<f32>(0.4, 0.6, 0.7)), 0.25, 0.3,
        vec2<f32>(0.15, 0.6), vec2<f32>(0.35, 0.6), fog, rigid_trail(p.film.w, 2.0));
    out[4u * id.x + 2u] = vec4<f32>(fog, rigid_trail(p.film.w, 2.0), 0.0, 0.0);
    out[4u * id.x + 3u] = vec4<f32>(shaded, 0.0);
}
";

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Probe {
    uv: [f32; 2],
    chart: u32,
    _pad: u32,
    film: [f32; 4],
}

#[test]
fn wgsl_chart_and_film_functions_match_their_rust_twins() {
    let ctx = gpu();
    let charts = test_charts();
    let mut probes = Vec::new();
    let mut rng = 7u32;
    let mut next = || {
        rng = rng.wrapping_mul(1664525).wrapping_add(1013904223);
        (rng >> 8) as f32 / (1u32 << 24) as f32
    };
    for (k, chart) in charts.iter().enumerate() {
        for j in 0..chart.nv {
            for i in 0..chart.nu {
                // Inside texel (i, j), away from its edges, so f32 and f64 pick the same texel.
                let u = (i as f32 + 0.15 + 0.7 * next()) / chart.nu as f32;
                let v = (j as f32 + 0.15 + 0.7 * next()) / chart.nv as f32;
                let area = texel_area(chart, chart.texel_at(u as f64, v as f64)) as f32;
                // Film: wet to over-full against m_max, or against the reference where m_max
                // is 0; ages before, inside and after the trail.
                let film = match (i + j) % 3 {
                    0 => [next() * 2e-4, 1e-4, 0.05, 3.0 * next() - 0.5],
                    1 => [next() * 0.05 * area, 0.0, 0.05, 3.0 * next()],
                    _ => [0.0, 0.0, 0.05, -1e30],
                };
                probes.push(Probe {
                    uv: [u, v],
                    chart: k as u32,
                    _pad: 0,
                    film,
                });
            }
        }
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let src = sphlux::gpu::shaders::compose_with("rigid_probe.wgsl", KERNEL, &[], &|p: &str| {
        std::fs::read_to_string(root.join(p)).ok()
    })
    .unwrap();
    let shader = Shader::from_source(&ctx, "rigid_probe.wgsl", src).unwrap();
    let kernel = shader
        .compute(
            &ctx,
            "main",
            &[
                storage_read("charts"),
                storage_read("probes"),
                storage_rw("out"),
            ],
        )
        .unwrap();
    let gpu_charts: Vec<_> = charts.iter().map(Chart::gpu).collect();
    let make = |bytes: &[u8]| {
        ctx.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: None,
                contents: bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            })
    };
    let chart_buf = make(bytemuck::cast_slice(&gpu_charts));
    let probe_buf = make(bytemuck::cast_slice(&probes));
    let out_size = (probes.len() * 64) as u64;
    let out = make(&vec![0u8; out_size as usize]);
    let bound = kernel
        .bind(
            &ctx,
            &[
                ("charts", &chart_buf),
                ("probes", &probe_buf),
                ("out", &out),
            ],
        )
        .unwrap();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        bound.dispatch(&mut pass, probes.len() as u32, 1, 1);
    }
    ctx.queue.submit([encoder.finish()]);
    let bytes = read_buffer(&ctx, &out, out_size).unwrap();
    let got: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
    ctx.check_errors().unwrap();
    let (mut worst_point, mut worst_normal, mut worst_area, mut worst_shade) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let light = DVec3::new(0.4, 0.6, 0.7).normalize();
    let shading = Shading {
        light,
        ambient: 0.25,
        specular: 0.3,
        fog_color: DVec3::splat(0.9),
        roughness: [0.15, 0.6],
    };
    for (n, p) in probes.iter().enumerate() {
        let chart = &charts[p.chart as usize];
        let (u, v) = (p.uv[0] as f64, p.uv[1] as f64);
        let [g_point, g_normal, g_film, g_shade] = [0, 1, 2, 3].map(|k| got[4 * n + k]);
        let size = chart_size(chart);
        let point = DVec3::new(g_point[0] as f64, g_point[1] as f64, g_point[2] as f64);
        worst_point = worst_point.max((point - chart.point(u, v)).length() / size);
        let normal = DVec3::new(g_normal[0] as f64, g_normal[1] as f64, g_normal[2] as f64);
        worst_normal = worst_normal.max((normal - chart.normal(u, v)).length());
        let texel = g_point[3].to_bits();
        assert_eq!(
            texel,
            chart.texel_at(u, v),
            "probe {n}: {chart:?} at ({u}, {v})"
        );
        let area = texel_area(chart, texel);
        worst_area = worst_area.max((g_normal[3] as f64 / area - 1.0).abs());
        let [m, m_max, reference, age] = p.film.map(|x| x as f64);
        let fog = fog_fraction(m, m_max, area, reference);
        let trail = trail_weight(age, 2.0);
        // The reference film's mass scales with the f32 texel area (a sphere face's is a
        // difference of four atans: ~1e-4 relative).
        assert!(
            (g_film[0] as f64 - fog).abs() < 3e-4,
            "probe {n}: fog {g_film:?} vs {fog}"
        );
        assert!(
            (g_film[1] as f64 - trail).abs() < 1e-5,
            "probe {n}: trail {g_film:?}"
        );
        let want = shade(
            &shading,
            DVec3::new(0.6, 0.3, 0.2),
            chart.normal(u, v),
            DVec3::new(0.3, 0.2, 1.0).normalize(),
            fog,
            trail,
        );
        let got_shade = DVec3::new(g_shade[0] as f64, g_shade[1] as f64, g_shade[2] as f64);
        worst_shade = worst_shade.max((got_shade - want).abs().max_element());
    }
    println!(
        "{} probes: point {worst_point:.2e} of the chart size, normal {worst_normal:.2e}, \
         texel area {worst_area:.2e} relative, shading {worst_shade:.2e}",
        probes.len()
    );
    assert!(worst_point < 1e-5, "point {worst_point}");
    assert!(worst_normal < 1e-5, "normal {worst_normal}");
    assert!(worst_area < 1e-4, "texel area {worst_area}");
    assert!(worst_shade < 1e-4, "shading {worst_shade}");
}

#[test]
fn surface_charts_follow_the_boundaries() {
    use sphlux::render::rigid::surface_charts;
    let charts = surface_charts(&[
        box_boundary([0.0; 3], [1.0, 2.0, 3.0]),
        container([0.0; 3], [1.0; 3]),
        sphere([0.5; 3], 0.25),
    ]);
    assert_eq!(charts.len(), 18);
    for chart in &charts {
        let centre = match chart.boundary {
            0 => DVec3::new(0.5, 1.0, 1.5),
            _ => DVec3::splat(0.5),
        };
        let (x, n) = (chart.point(0.5, 0.5), chart.normal(0.5, 0.5));
        // Normals point away from the solid: out of a box and a sphere, into a container.
        let out = (x - centre).dot(n);
        match chart.boundary {
            1 => assert!(out < 0.0, "{chart:?}"),
            _ => assert!(out > 0.0, "{chart:?}"),
        }
    }
    // The faces tile the box's surface: their areas sum to it.
    let box_area: f64 = charts[..6].iter().map(Chart::area).sum();
    assert!((box_area - 2.0 * (2.0 + 3.0 + 6.0)).abs() < 1e-9);
    let sphere_area: f64 = charts[12..].iter().map(Chart::area).sum();
    assert!((sphere_area / (4.0 * std::f64::consts::PI * 0.0625) - 1.0).abs() < 1e-9);
}

/// The charts of `boundaries` at `n × n` texels each, laid out one after another.
fn textured(boundaries: &[Boundary], n: u32) -> Vec<Chart> {
    let mut offset = 0;
    sphlux::render::rigid::surface_charts(boundaries)
        .into_iter()
        .map(|mut c| {
            (c.nu, c.nv, c.offset) = (n, n, offset);
            offset += n * n;
            c
        })
        .collect()
}

/// Pictures for a look (not a check): a box and a sphere, dry, and with a synthetic film — the
/// box's faces steamed up except for a masked disc (the "logo" of Fig. 4.6), a wet band around
/// the sphere and a fresh trail down the box. `cargo test --test render_rigid -- --ignored`
/// writes them to `$SPHLUX_RIGID_OUT` (default `out-rigid/`).
#[test]
#[ignore]
fn pictures_of_a_dry_and_a_steamed_scene() {
    let ctx = gpu();
    let dir = std::env::var("SPHLUX_RIGID_OUT").unwrap_or_else(|_| "out-rigid".into());
    std::fs::create_dir_all(&dir).unwrap();
    let boundaries = vec![
        box_boundary([-0.55, -0.3, -0.3], [0.05, 0.3, 0.3]),
        sphere([0.4, 0.0, 0.0], 0.22),
    ];
    let n = 64;
    let charts = textured(&boundaries, n);
    let total = (charts.len() as u32 * n * n) as usize;
    let (mut mass, mut max, mut contact) = (
        vec![0.0f32; total],
        vec![1e-6f32; total],
        vec![-1e30f32; total],
    );
    let time = 5.0;
    for c in &charts {
        for j in 0..n {
            for i in 0..n {
                let t = (c.offset + j * n + i) as usize;
                let (u, v) = c.texel_centre(i, j);
                if c.boundary == 0 {
                    // Steamed up, but a disc where no film may form.
                    let logo = (u - 0.5).powi(2) + (v - 0.5).powi(2) < 0.09;
                    max[t] = if logo { 0.0 } else { 1e-6 };
                    mass[t] = if logo { 0.0 } else { 1e-6 };
                    // A trail running down the face.
                    if (u - 0.8).abs() < 0.04 {
                        contact[t] = time - 2.0 * v as f32;
                        mass[t] = 0.0;
                    }
                } else {
                    let x = c.point(u, v);
                    mass[t] = if x.y.abs() < 0.08 { 1e-6 } else { 0.0 };
                }
            }
        }
    }
    let (m, mx, ct) = (
        storage(&ctx, &mass),
        storage(&ctx, &max),
        storage(&ctx, &contact),
    );
    let mut settings = RenderSettings::default();
    settings.rigid.show = true;
    settings.rigid.colors = vec![[0.55, 0.6, 0.68], [0.75, 0.45, 0.3]];
    let camera = Camera {
        eye: Vec3::new(0.5, 0.9, 1.9),
        target: Vec3::new(-0.05, 0.0, 0.0),
        up: Vec3::Y,
        fov_deg: 45.0,
    };
    for (name, texels) in [
        ("rigid_dry.png", None),
        (
            "rigid_film.png",
            Some(RigidTexels {
                film_mass: &m,
                max_mass: &mx,
                last_contact: &ct,
            }),
        ),
    ] {
        let scene = Scene {
            camera,
            settings: settings.clone(),
            boundaries: boundaries.clone(),
            particles: ParticleSet::default(),
            rigid: Some(RigidView {
                charts: &charts,
                texels,
                time,
            }),
            size: (480, 320),
        };
        let path = std::path::Path::new(&dir).join(name);
        render(&ctx, &scene).save(&path).unwrap();
        println!("wrote {}", path.display());
    }
}
