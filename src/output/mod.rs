//! Output files are written atomically: into a temporary file in the same directory, then renamed,
//! so that a reader never sees a half-written frame or report. [`folder`]: an output folder belongs
//! to one run at a time, and a run removes or overwrites only what a sphlux run wrote.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Why an output file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("creating {}: {error}", dir.display())]
    CreateDir { dir: PathBuf, error: std::io::Error },
    #[error("encoding {}: {error}", path.display())]
    Encode {
        path: PathBuf,
        error: image::ImageError,
    },
    #[error("writing {}: {error}", path.display())]
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
}

/// Creates `dir` and its parents.
pub fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|error| OutputError::CreateDir {
        dir: dir.to_path_buf(),
        error,
    })
}

/// [`write_atomic`], the error naming the file.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic(path, bytes).map_err(|error| OutputError::Write {
        path: path.to_path_buf(),
        error,
    })
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_tagged(path, bytes, "")
}

/// [`write_atomic`] through a temporary file of its own (`.NAME.TAG.tmpPID`), for a writer on
/// another thread of this process.
pub fn write_atomic_tagged(path: &Path, bytes: &[u8], tag: &str) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("output");
    let tag = if tag.is_empty() {
        String::new()
    } else {
        format!(".{tag}")
    };
    let tmp = dir.join(format!(".{name}{tag}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_data()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Encodes `image` as PNG and writes it atomically.
pub fn write_png_atomic(path: &Path, image: &image::RgbaImage) -> Result<(), OutputError> {
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut bytes,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    )
    .write_image(
        image.as_raw(),
        image.width(),
        image.height(),
        image::ExtendedColorType::Rgba8,
    )
    .map_err(|error| OutputError::Encode {
        path: path.to_path_buf(),
        error,
    })?;
    write_file(path, &bytes)
}

use image::ImageEncoder;

pub mod folder;
pub mod provenance;
pub use folder::{Cleanup, FolderError, Manifest, OutputFolder, Sequence};
