//! Stream feathers in headless frames: a golden image of `feather_gradient` (tubes, arrows and
//! barbs over the volume), and the composition with the volume — a tube inside the fluid is
//! seen through the fluid in front of it, and the volume elsewhere is untouched.
//! `SPHLUX_BLESS=1 cargo test --test feathers_render` rewrites the reference.

use std::path::Path;

mod common;
use common::flip::{check_reference, flip, render_frame0};

const REFERENCE: &str = "assets/reference/feather_gradient_frame0_256x160.png";
/// Mean FLIP error allowed (as for the dam break golden image).
const MAX_MEAN_FLIP: f32 = 0.03;

fn render(dir: &Path, extra: &[&str]) -> image::RgbaImage {
    render_frame0("feather_gradient", (256, 160), dir, extra)
}

fn frame(extra: &[&str]) -> image::RgbaImage {
    let tmp = tempfile::tempdir().unwrap();
    render(tmp.path(), extra)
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
    let Some(reference) = check_reference("feathers", REFERENCE, &actual, MAX_MEAN_FLIP) else {
        return;
    };
    // The metric can fail here: the frame without feathers, or with lines along another
    // flux, differs from the reference by more than the threshold.
    for extra in ["feathers.enabled=false", "feathers.flux=\"diffusive_max\""] {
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
