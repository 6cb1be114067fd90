//! The FLIP comparison and the frame-0 render of the golden-image tests (golden.rs,
//! feathers_render.rs).

use std::path::{Path, PathBuf};

fn rgb(img: &image::RgbaImage) -> nv_flip::FlipImageRgb8 {
    let data: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    nv_flip::FlipImageRgb8::with_data(img.width(), img.height(), &data)
}

/// Mean FLIP error and the error map.
pub fn flip(
    reference: &image::RgbaImage,
    test: &image::RgbaImage,
) -> (f32, nv_flip::FlipImageFloat) {
    let map = nv_flip::flip(
        rgb(reference),
        rgb(test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    (nv_flip::FlipPool::from_image(&map).mean(), map)
}

/// Where a failing test writes its actual image and FLIP map.
pub fn failure_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("golden-failures");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `actual` and the FLIP `map` as `NAME_actual.png` and `NAME_flip.png` and returns
/// the directory.
pub fn write_failure(
    name: &str,
    actual: &image::RgbaImage,
    map: &nv_flip::FlipImageFloat,
) -> PathBuf {
    let dir = failure_dir();
    actual.save(dir.join(format!("{name}_actual.png"))).unwrap();
    let d = map.apply_color_lut(&nv_flip::magma_lut());
    image::RgbImage::from_raw(d.width(), d.height(), d.to_vec())
        .unwrap()
        .save(dir.join(format!("{name}_flip.png")))
        .unwrap();
    dir
}

/// Frame 0 of `scene` (built-in name or file) rendered headless at `size` into `dir`, with
/// `extra` overrides.
pub fn render_frame0(
    scene: &str,
    size: (u32, u32),
    dir: &Path,
    extra: &[&str],
) -> image::RgbaImage {
    render_frame(scene, size, dir, extra, 0)
}

/// Frame `index` of `scene` (at t = index / output.fps, after simulating there), as
/// [`render_frame0`].
pub fn render_frame(
    scene: &str,
    size: (u32, u32),
    dir: &Path,
    extra: &[&str],
    index: u32,
) -> image::RgbaImage {
    let mut loaded = sphlux::scene::load(scene).unwrap();
    let mut sets = vec![
        format!("output.frames={}", index + 1),
        format!("output.width={}", size.0),
        format!("output.height={}", size.1),
        format!(
            "output.dir={}",
            toml::Value::String(dir.to_string_lossy().into_owned())
        ),
    ];
    sets.extend(extra.iter().map(|s| s.to_string()));
    loaded.settings = sphlux::settings::apply_overrides(loaded.settings, &sets).unwrap();
    let path = loaded.camera_path().unwrap();
    sphlux::headless::run(&loaded, &path, &sphlux::gpu::GpuOptions::default()).unwrap();
    image::open(dir.join(format!("frame_{index:05}.png")))
        .unwrap()
        .to_rgba8()
}

/// Compares `actual` with the committed reference image `reference` (relative to the crate)
/// through FLIP, panicking above `max_mean` with the actual image and error map written out.
/// `SPHLUX_BLESS=1` prints the FLIP against the old reference (where there is one) and
/// rewrites it. Returns the reference in effect (the new one when blessed).
pub fn check_reference(
    name: &str,
    reference: &str,
    actual: &image::RgbaImage,
    max_mean: f32,
) -> image::RgbaImage {
    let reference_path = Path::new(env!("CARGO_MANIFEST_DIR")).join(reference);
    let old = image::open(&reference_path).map(|i| i.to_rgba8());
    if std::env::var_os("SPHLUX_BLESS").is_some() {
        match &old {
            Ok(old) if old.dimensions() == actual.dimensions() => {
                let (mean, map) = flip(old, actual);
                let dir = write_failure(&format!("{name}_blessed"), actual, &map);
                let verdict = if mean > max_mean {
                    "above the limit: the image changed"
                } else {
                    "within the limit"
                };
                eprintln!(
                    "{name}: blessing {reference}: mean FLIP {mean:.5} against the old reference, \
                     {verdict} ({max_mean}; map in {}/{name}_blessed_flip.png)",
                    dir.display()
                );
            }
            Ok(old) => eprintln!(
                "{name}: blessing {reference}: the old reference is {:?}, the new {:?}",
                old.dimensions(),
                actual.dimensions()
            ),
            Err(e) => eprintln!("{name}: blessing {reference}: no old reference ({e})"),
        }
        sphlux::output::write_png_atomic(&reference_path, actual).unwrap();
        return actual.clone();
    }
    let expected = old.unwrap_or_else(|e| panic!("{reference}: {e} (SPHLUX_BLESS=1 writes it)"));
    assert_eq!(expected.dimensions(), actual.dimensions());
    let (mean, map) = flip(&expected, actual);
    eprintln!("{name}: mean FLIP {mean:.5} against {reference} (limit {max_mean})");
    if mean > max_mean {
        let dir = write_failure(name, actual, &map);
        panic!(
            "mean FLIP {mean:.4} > {max_mean}: see {}/{name}_actual.png and {name}_flip.png",
            dir.display()
        );
    }
    expected
}
