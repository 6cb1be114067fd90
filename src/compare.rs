//! `sphlux compare`: two images' mean FLIP error (Andersson et al. 2020, NVIDIA's nv-flip), for
//! a CI job that checks a rendered screenshot against a reference.

use std::path::{Path, PathBuf};

/// Pixels whose FLIP error is above this are counted as visibly different.
pub const PIXEL_THRESHOLD: f32 = 0.1;

/// Why two images could not be compared (bad input: exit 2).
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("{}: cannot read the image: {error}", file.display())]
    Read {
        file: PathBuf,
        #[source]
        error: image::ImageError,
    },
    #[error(
        "{} is {}x{} but {} is {}x{}: FLIP compares images of one size (render the test image \
         with --size {}x{})",
        reference.display(), ref_size.0, ref_size.1, test.display(), test_size.0, test_size.1,
        ref_size.0, ref_size.1
    )]
    SizeMismatch {
        reference: PathBuf,
        ref_size: (u32, u32),
        test: PathBuf,
        test_size: (u32, u32),
    },
}

/// The result of one comparison.
#[derive(Clone, Copy, Debug)]
pub struct Comparison {
    pub mean: f32,
    /// Pixels with an error above [`PIXEL_THRESHOLD`], of `pixels`.
    pub over_threshold: u64,
    pub pixels: u64,
}

fn read(file: &Path) -> Result<image::RgbaImage, CompareError> {
    image::open(file)
        .map(|i| i.to_rgba8())
        .map_err(|error| CompareError::Read {
            file: file.to_path_buf(),
            error,
        })
}

fn rgb(img: &image::RgbaImage) -> nv_flip::FlipImageRgb8 {
    let data: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    nv_flip::FlipImageRgb8::with_data(img.width(), img.height(), &data)
}

/// Compares the images in two files; writes the error map to `heatmap` when given.
pub fn compare_files(
    reference: &Path,
    test: &Path,
    heatmap: Option<&Path>,
) -> anyhow::Result<Comparison> {
    let (a, b) = (read(reference)?, read(test)?);
    if a.dimensions() != b.dimensions() {
        return Err(CompareError::SizeMismatch {
            reference: reference.to_path_buf(),
            ref_size: a.dimensions(),
            test: test.to_path_buf(),
            test_size: b.dimensions(),
        }
        .into());
    }
    let map = nv_flip::flip(rgb(&a), rgb(&b), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let values = map.to_vec();
    let comparison = Comparison {
        mean: nv_flip::FlipPool::from_image(&map).mean(),
        over_threshold: values.iter().filter(|&&e| e > PIXEL_THRESHOLD).count() as u64,
        pixels: values.len() as u64,
    };
    if let Some(file) = heatmap {
        let colours = map.apply_color_lut(&nv_flip::magma_lut());
        let rgba: Vec<u8> = colours
            .to_vec()
            .chunks_exact(3)
            .flat_map(|c| [c[0], c[1], c[2], 255])
            .collect();
        let rgba = image::RgbaImage::from_raw(colours.width(), colours.height(), rgba)
            .expect("the FLIP map has width × height pixels");
        crate::output::write_png_atomic(file, &rgba)?;
    }
    Ok(comparison)
}
