//! Golden images, compared with committed references through the FLIP perceptual metric: frame
//! 0 of the dam break (no physics yet: the initial column), and a coarse dam break after a
//! quarter second of simulation (the collapsing column and its front). On failure the actual
//! image and a FLIP error map are written next to the test's target directory.
//! `SPHLUX_BLESS=1 cargo test --test golden` rewrites the references.

use std::path::Path;

mod common;
use common::flip::{check_reference, flip, render_frame, render_frame0};

const REFERENCE: &str = "assets/reference/dam_break_frame0_192x108.png";
/// Mean FLIP error allowed. Measured on llvmpipe: a second render 0.0000 (deterministic); the
/// camera turned by 0.005° (0.02 px, like other GPUs' rasterisation ties at sphere edges)
/// 0.0013, by 0.05° (0.2 px) 0.0052. Sprites 10 % larger give 0.012, the grayscale map 0.054,
/// the camera 15° on 0.108 (the second test).
const MAX_MEAN_FLIP: f32 = 0.007;
const LATER_REFERENCE: &str = "assets/reference/dam_break_t0.25s_192x108.png";
/// Mean FLIP error allowed after simulated time. Measured on llvmpipe: a second run 0.0000;
/// gravity changed by 1e-5 (rounding-sized, the solver's chaos) 0.0006; the camera turned by
/// 0.005° 0.0005, by 0.05° 0.0025. Gravity 5 % weaker gives 0.023 (asserted), 10 % weaker
/// 0.032, the frame at t = 0.227 s instead of 0.25 s 0.047, at 0.2 s 0.073.
const LATER_MAX_MEAN_FLIP: f32 = 0.004;

fn render(dir: &Path, extra: &[&str]) -> image::RgbaImage {
    render_frame0("dam_break", (192, 108), dir, extra)
}

/// The dam break at spacing 2.5 cm (1024 particles), frame 1 at t = 0.25 s (63 solver
/// steps, 2.5 s on llvmpipe), with `extra` overrides.
fn render_later(extra: &[&str]) -> image::RgbaImage {
    let tmp = tempfile::tempdir().unwrap();
    let mut sets = vec!["simulation.particle_spacing=0.025", "output.fps=4"];
    sets.extend_from_slice(extra);
    render_frame("dam_break", (192, 108), tmp.path(), &sets, 1)
}

#[test]
fn dam_break_frame_matches_reference() {
    let tmp = tempfile::tempdir().unwrap();
    let actual = render(tmp.path(), &[]);
    check_reference("dam_break", REFERENCE, &actual, MAX_MEAN_FLIP);
}

#[test]
fn metric_separates_a_different_rendering() {
    // The threshold must be able to fail: a different colour map, a camera a little later on
    // its path, or sprites 10 % larger all exceed it against the reference.
    let reference_path = Path::new(env!("CARGO_MANIFEST_DIR")).join(REFERENCE);
    let Ok(reference) = image::open(&reference_path) else {
        panic!("{REFERENCE} missing (SPHLUX_BLESS=1 writes it)");
    };
    let reference = reference.to_rgba8();
    for extra in [
        "render.colormap=grayscale",
        "camera.orbit.start_deg=-5.0",
        "render.particle_scale=1.1",
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let other = render(tmp.path(), &[extra]);
        let (mean, _) = flip(&reference, &other);
        eprintln!("{extra}: mean FLIP {mean:.4}");
        assert!(
            mean > MAX_MEAN_FLIP,
            "{extra}: mean FLIP {mean:.4} does not exceed {MAX_MEAN_FLIP}"
        );
    }
}

#[test]
fn dam_break_after_a_quarter_second_matches_reference() {
    // Physics in the picture: the column has collapsed and its front is halfway along the
    // tank. A dam break under 5 % weaker gravity must not pass for it.
    let actual = render_later(&[]);
    let reference = check_reference(
        "dam_break_later",
        LATER_REFERENCE,
        &actual,
        LATER_MAX_MEAN_FLIP,
    );
    let weaker = render_later(&["simulation.gravity=[0.0, -9.3, 0.0]"]);
    let (mean, _) = flip(&reference, &weaker);
    eprintln!("gravity 9.3 m/s²: mean FLIP {mean:.4}");
    assert!(
        mean > LATER_MAX_MEAN_FLIP,
        "gravity 9.3 m/s²: mean FLIP {mean:.4} does not exceed {LATER_MAX_MEAN_FLIP}"
    );
}
