//! Golden image: frame 0 of the dam break, compared with a committed reference through the
//! FLIP perceptual metric. On failure the actual image and a FLIP error map are written next to
//! the test's target directory. `SPHLUX_BLESS=1 cargo test --test golden` rewrites the reference.

use std::path::Path;

mod common;
use common::flip::{check_reference, flip, render_frame0};

const REFERENCE: &str = "assets/reference/dam_break_frame0_192x108.png";
/// Mean FLIP error allowed. Renders on other GPUs differ by rasterisation ties at sphere edges;
/// a wrong colour map or camera gives several times this (see the second test).
const MAX_MEAN_FLIP: f32 = 0.03;

fn render(dir: &Path, extra: &[&str]) -> image::RgbaImage {
    render_frame0("dam_break", (192, 108), dir, extra)
}

#[test]
fn dam_break_frame_matches_reference() {
    let tmp = tempfile::tempdir().unwrap();
    let actual = render(tmp.path(), &[]);
    check_reference("dam_break", REFERENCE, &actual, MAX_MEAN_FLIP);
}

#[test]
fn metric_separates_a_different_rendering() {
    // The threshold must be able to fail: a different colour map, or a camera a little later on
    // its path, both exceed it against the reference.
    let reference_path = Path::new(env!("CARGO_MANIFEST_DIR")).join(REFERENCE);
    let Ok(reference) = image::open(&reference_path) else {
        panic!("{REFERENCE} missing (SPHLUX_BLESS=1 writes it)");
    };
    let reference = reference.to_rgba8();
    for extra in ["render.colormap=grayscale", "camera.orbit.start_deg=-5.0"] {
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
