//! Stream feathers in headless frames: golden images of `feather_gradient` (a uniform flow:
//! straight tubes, arrows and barbs over the volume) and of a rigid rotation (circles, which
//! RK4 closes and Euler would spiral out), and the composition with the volume — a tube inside
//! the fluid is seen through the fluid in front of it, and the volume elsewhere is untouched.
//! `SPHLUX_BLESS=1 cargo test --test feathers_render` rewrites the references.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

mod common;
use common::flip::{check_reference, flip, render_frame0};

const REFERENCE: &str = "assets/reference/feather_gradient_frame0_256x160.png";
/// Mean FLIP error allowed for `feather_gradient`. Measured on llvmpipe: a second render and
/// bundles of 4 pixels 0.0000; the camera turned by 0.005° (0.02 px, like rasterisation ties
/// on other GPUs) 0.0013, by 0.05° (0.2 px) 0.0056. Lines 10 % shorter give 0.0062 (not
/// caught), tubes 10 % thicker 0.0095, arrows 1.5× 0.012 (asserted), no feathers 0.045, the
/// diffusive flux 0.072 (both asserted).
const MAX_MEAN_FLIP: f32 = 0.007;
const ROTATION_REFERENCE: &str = "assets/reference/feather_rotation_frame0_256x160.png";
/// Mean FLIP error allowed for the rotation. Measured on llvmpipe: a second render and
/// bundles of 4 pixels 0.0000; the camera turned by 0.005° 0.0011, by 0.05° 0.0070. Arcs 8 %
/// shorter give 0.0094, tubes 10 % thicker 0.022 (asserted), RK4 steps of 0.01 s instead of
/// 0.02 s (barbs elsewhere) 0.039, no feathers 0.093 (asserted), the diffusive flux 0.106,
/// Euler instead of RK4 in the tracer 0.111.
const ROTATION_MAX_MEAN_FLIP: f32 = 0.009;

fn render(dir: &Path, extra: &[&str]) -> image::RgbaImage {
    render_frame0("feather_gradient", (256, 160), dir, extra)
}

fn frame(extra: &[&str]) -> image::RgbaImage {
    let tmp = tempfile::tempdir().unwrap();
    render(tmp.path(), extra)
}

/// A rigid rotation for the stream feathers, written as a scene file into `dir`: a cylinder
/// of water (radius 8 cm, 6 cm high, spacing 1 cm) turning at ω = 4 rad/s about its vertical
/// axis — each lattice column a fluid block moving with ω × r at its centre — with dye
/// falling off radially from the axis. The advective lines from four seeds on a radius are
/// circular arcs of 275° (ω · 1.2 s); Euler steps of ω Δt = 0.08 would widen them by 21 %.
fn rotation_scene(dir: &Path) -> PathBuf {
    let (s, radius, height, omega) = (0.01f64, 0.08f64, 0.06f64, 4.0f64);
    let (cx, cz) = (0.1f64, 0.1f64);
    let mut text = String::from(
        "name = \"feather_rotation\"\n\
         description = \"a rigid rotation with radial dye (golden image of stream feathers)\"\n\
         [simulation]\nparticle_spacing = 0.01\n\
         [[materials]]\nname = \"water\"\ndiffusivity = 5e-4\n",
    );
    for i in 0..20 {
        for k in 0..20 {
            let (x0, z0) = (i as f64 * s, k as f64 * s);
            let (rx, rz) = (x0 + 0.5 * s - cx, z0 + 0.5 * s - cz);
            if rx * rx + rz * rz > radius * radius {
                continue;
            }
            writeln!(
                text,
                "[[fluids]]\nshape = {{ kind = \"box\", min = [{x0:.3}, 0.0, {z0:.3}], max = [{:.3}, {height}, {:.3}] }}\n\
                 velocity = [{:.6}, 0.0, {:.6}]\n\
                 concentration = {{ kind = \"radial\", center = [{cx}, {}, {cz}], radius = {radius}, inner = 1.0, outer = 0.0 }}",
                x0 + s,
                z0 + s,
                omega * rz,
                -omega * rx,
                0.5 * height
            )
            .unwrap();
        }
    }
    text.push_str(
        "[[boundaries]]\nkind = \"container\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.2, 0.12, 0.2]\nopen_top = true\n\
         [render]\nmode = \"volume\"\ncolor_by = \"concentration\"\ncolormap = \"viridis\"\nrange = [0.0, 1.0]\n\
         [render.volume]\nabsorption = 8.0\nopacity = [[0.0, 0.05], [1.0, 0.4]]\n\
         [feathers]\nenabled = true\nflux = \"advective\"\nduration = 1.2\nstep = 0.02\nepsilon = 0.1\n\
         tube_radius = 0.004\nbarb_scale = 1.0\n\
         seeds = { center = [0.142, 0.03, 0.1], normal = [0.0, 0.0, 1.0], size = [0.06, 0.01], resolution = [4, 1] }\n\
         [camera.orbit]\ncenter = [0.1, 0.03, 0.1]\nradius = 0.24\nelevation_deg = 70.0\nstart_deg = 20.0\n\
         turns = 0.0\nduration = 1.0\nfov_deg = 40.0\n",
    );
    let path = dir.join("feather_rotation.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Frame 0 of the rotation with `extra` overrides.
fn rotation_frame(extra: &[&str]) -> image::RgbaImage {
    let tmp = tempfile::tempdir().unwrap();
    let scene = rotation_scene(tmp.path());
    let out = tmp.path().join("out");
    render_frame0(scene.to_str().unwrap(), (256, 160), &out, extra)
}

/// Largest channel difference of two pixels, 0..1.
fn diff(a: &image::Rgba<u8>, b: &image::Rgba<u8>) -> f32 {
    (0..3)
        .map(|c| (a[c] as f32 - b[c] as f32).abs() / 255.0)
        .fold(0.0, f32::max)
}

#[test]
fn feather_frame_matches_reference() {
    let actual = frame(&[]);
    let reference = check_reference("feathers", REFERENCE, &actual, MAX_MEAN_FLIP);
    // The metric can fail here: the frame without feathers, with lines along another flux, or
    // with larger arrows differs from the reference by more than the threshold.
    for extra in [
        "feathers.enabled=false",
        "feathers.flux=\"diffusive_max\"",
        "feathers.arrow_scale=1.5",
    ] {
        let other = frame(&[extra]);
        let (mean, _) = flip(&reference, &other);
        eprintln!("{extra}: mean FLIP {mean:.4}");
        assert!(
            mean > MAX_MEAN_FLIP,
            "{extra}: mean FLIP {mean:.4} does not exceed {MAX_MEAN_FLIP}"
        );
    }
}

#[test]
fn tubes_inside_the_fluid_are_seen_through_it() {
    let both = frame(&[]);
    // The tubes alone (the volume absorbs nothing), and the volume alone.
    let tubes = frame(&["render.volume.absorption=0.0"]);
    let volume = frame(&["feathers.enabled=false"]);
    // The volume over black and over white: its radiance I and transparency T per pixel.
    let over_black = frame(&[
        "feathers.enabled=false",
        "render.background=[0.0, 0.0, 0.0]",
    ]);
    let over_white = frame(&[
        "feathers.enabled=false",
        "render.background=[1.0, 1.0, 1.0]",
    ]);
    let lin = |p: &image::Rgba<u8>, c: usize| sphlux::render::srgb_to_linear(p[c] as f32 / 255.0);
    // What a volume composited over the tubes without stopping at them would give: the fluid
    // behind a tube drawn in front of it, I + T · tube.
    let unclipped = |x: u32, y: u32, tube: &image::Rgba<u8>| -> [f32; 3] {
        let (k, w) = (over_black.get_pixel(x, y), over_white.get_pixel(x, y));
        std::array::from_fn(|c| {
            let i = lin(k, c);
            sphlux::render::linear_to_srgb(i + (lin(w, c) - i) * lin(tube, c))
        })
    };
    let mut clip_effect = 0.0f32;
    let background = tubes.get_pixel(0, 0);
    let mut tube_pixels = 0;
    let (mut tinted, mut shown) = (0, 0);
    let (mut other_pixels, mut other_same) = (0, 0);
    let (mut red, mut blue) = (0, 0);
    for (x, y, t) in tubes.enumerate_pixels() {
        let (b, v) = (both.get_pixel(x, y), volume.get_pixel(x, y));
        if diff(t, background) > 0.1 {
            tube_pixels += 1;
            // The fluid in front changes the tube's colour, and the tube changes the volume's.
            tinted += (diff(b, t) > 0.02) as u32;
            shown += (diff(b, v) > 0.02) as u32;
            let u = unclipped(x, y, t);
            clip_effect += (0..3)
                .map(|c| (b[c] as f32 / 255.0 - u[c]).abs())
                .fold(0.0, f32::max);
            red += (t[0] as u32 > t[2] as u32 + 40) as u32;
            blue += (t[2] as u32 > t[0] as u32 + 40) as u32;
        } else {
            other_pixels += 1;
            other_same += (diff(b, v) <= 3.0 / 255.0) as u32;
        }
    }
    let clip_effect = clip_effect / tube_pixels.max(1) as f32;
    eprintln!(
        "{tube_pixels} tube pixels: {tinted} tinted by the fluid, {shown} visible in the volume, \
         {red} red (advective tubes), {blue} blue (diffusion barbs); {other_same} of \
         {other_pixels} other pixels as without feathers; mean difference to the volume drawn \
         over the tubes without stopping at them {clip_effect:.3}"
    );
    // The ray casting stops at the tubes: the fluid behind a tube does not cover it (measured
    // 0.059; with the clip switched off 0.005, the prediction's own rounding).
    assert!(clip_effect > 0.03, "{clip_effect}");
    assert!(tube_pixels > 300, "only {tube_pixels} tube pixels");
    // Every line lies inside the block: most of each tube lies behind some fluid (not all: the
    // clear water at the bottom is nearly transparent, and the volume hides the deepest parts).
    assert!(tinted as f32 > 0.7 * tube_pixels as f32);
    assert!(shown as f32 > 0.7 * tube_pixels as f32);
    // Advective tubes (red: advection dominates) with diffusion barbs (blue).
    assert!(red > 100 && blue > 20, "red {red}, blue {blue}");
    assert!(other_same as f32 > 0.99 * other_pixels as f32);
}

#[test]
fn feathers_of_a_rotation_match_reference() {
    // Circles of a rigid rotation: what RK4 traces, and what Euler (spiralling out by 21 %
    // over the arcs, FLIP 0.111) would not.
    let actual = rotation_frame(&[]);
    let reference = check_reference(
        "feather_rotation",
        ROTATION_REFERENCE,
        &actual,
        ROTATION_MAX_MEAN_FLIP,
    );
    for extra in ["feathers.enabled=false", "feathers.tube_radius=0.0044"] {
        let other = rotation_frame(&[extra]);
        let (mean, _) = flip(&reference, &other);
        eprintln!("rotation, {extra}: mean FLIP {mean:.4}");
        assert!(
            mean > ROTATION_MAX_MEAN_FLIP,
            "rotation, {extra}: mean FLIP {mean:.4} does not exceed {ROTATION_MAX_MEAN_FLIP}"
        );
    }
}
