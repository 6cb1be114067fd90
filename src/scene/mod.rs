//! Scene files: finding them (built-in name or path), resolving their camera path and sampling
//! their fluid blocks into particles.

mod cup;
pub mod replay;
mod sampling;

pub use cup::CupShape;
pub use sampling::{inside_boundary, sample_particles, ParticleSet};

use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::assets;
use crate::camera::CameraPath;
use crate::settings::{self, Boundary, Settings, SettingsError, Shape};

/// A parsed, validated scene and where it came from.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub settings: Settings,
    /// File name used in messages (`assets/scenes/dam_break.toml` for built-ins).
    pub source: String,
    /// Directory that relative paths in the scene are resolved against; `None` for built-ins.
    pub base_dir: Option<PathBuf>,
}

/// One line per built-in scene: `name  description`.
pub fn list_builtin() -> Vec<(String, String)> {
    assets::SCENES
        .iter()
        .map(|a| {
            let name = assets::stem(a.path).to_string();
            let desc = settings::parse_settings(a.text, a.path, &name)
                .map(|s| s.description)
                .unwrap_or_else(|e| format!("(broken: {e})"));
            (name, desc)
        })
        .collect()
}

/// Loads `name_or_path`: an existing file (a scene file, or a headless run's `run.json`, which
/// replays its settings), or else a built-in scene name.
pub fn load(name_or_path: &str) -> Result<LoadedScene, SettingsError> {
    let path = Path::new(name_or_path);
    if path.is_dir() {
        return Err(not_a_file(name_or_path, "a scene"));
    }
    if path.is_file() && replay::is_run_record(path) {
        return replay::load_run_record(path, name_or_path);
    }
    if path.is_file() {
        let text = read_file(path, name_or_path)?;
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene");
        let mut settings = settings::parse_settings(&text, name_or_path, stem)?;
        let base_dir = path.parent().map(Path::to_path_buf);
        resolve_masks(&mut settings, base_dir.as_deref());
        return Ok(LoadedScene {
            settings,
            source: name_or_path.to_string(),
            base_dir,
        });
    }
    if let Some(asset) = assets::find(assets::SCENES, name_or_path) {
        let source = format!("assets/{}", asset.path);
        let settings = settings::parse_settings(asset.text, &source, assets::stem(asset.path))?;
        return Ok(LoadedScene {
            settings,
            source,
            base_dir: None,
        });
    }
    if name_or_path.ends_with(".toml") || name_or_path.contains('/') {
        return Err(SettingsError::Io {
            file: name_or_path.to_string(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
    }
    Err(SettingsError::UnknownScene {
        name: name_or_path.to_string(),
        available: builtin_names(assets::SCENES),
    })
}

/// Rewrites every relative `boundaries.N.texture.mask` that names a file in `base_dir` (the
/// scene file's folder) to that file's absolute path, so that the atlas finds it whatever the
/// working directory, and a run's `run.json` (which records these settings) replays with it.
/// Other paths stay as written: the atlas reads them relative to the working directory, or
/// takes the embedded mask of that path (`masks/sphlux_logo.png`).
pub fn resolve_masks(settings: &mut Settings, base_dir: Option<&Path>) {
    let Some(dir) = base_dir else {
        return;
    };
    for b in &mut settings.boundaries {
        let Some(mask) = b.texture_mut().and_then(|t| t.mask.as_mut()) else {
            continue;
        };
        if Path::new(mask.as_str()).is_absolute() {
            continue;
        }
        let beside = dir.join(mask.as_str());
        if beside.is_file() {
            *mask = replay::absolute(&beside).display().to_string();
        }
    }
}

fn builtin_names(list: &[assets::EmbeddedAsset]) -> Vec<String> {
    list.iter()
        .map(|a| assets::stem(a.path).to_string())
        .collect()
}

/// The text of the scene or camera path file at `path` (`shown` in messages), refused
/// unread when it is larger than `settings::MAX_FILE_BYTES`.
fn read_file(path: &Path, shown: &str) -> Result<String, SettingsError> {
    let io = |source| SettingsError::Io {
        file: shown.to_string(),
        source,
    };
    settings::check_file_size(shown, std::fs::metadata(path).map_err(io)?.len())?;
    std::fs::read_to_string(path).map_err(io)
}

/// `file` names a directory where a file of `what` was expected.
fn not_a_file(file: &str, what: &str) -> SettingsError {
    SettingsError::Invalid {
        file: file.to_string(),
        pos: None,
        field: None,
        message: format!("is a directory, not {what} file"),
    }
}

/// Reads a camera path file: a path relative to `base_dir` or the working directory, or a
/// built-in one (`camera_paths/flyby.toml` or `flyby`).
pub fn load_camera_path(file: &str, base_dir: Option<&Path>) -> Result<CameraPath, SettingsError> {
    find_camera_path(file, base_dir)?.ok_or_else(|| SettingsError::Io {
        file: file.to_string(),
        source: std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!(
                "no such camera path file, nor a built-in one (built in: {})",
                builtin_names(assets::CAMERA_PATHS).join(", ")
            ),
        ),
    })
}

/// The camera path file `file` loaded, or `None` where no file and no built-in path has
/// that name.
fn find_camera_path(
    file: &str,
    base_dir: Option<&Path>,
) -> Result<Option<CameraPath>, SettingsError> {
    let candidates = base_dir
        .map(|d| d.join(file))
        .into_iter()
        .chain(std::iter::once(PathBuf::from(file)));
    for candidate in candidates {
        let shown = candidate.display().to_string();
        if candidate.is_dir() {
            return Err(not_a_file(&shown, "a camera path"));
        }
        if candidate.is_file() {
            let text = read_file(&candidate, &shown)?;
            return settings::load_camera_path_file(&text, &shown).map(Some);
        }
    }
    match assets::find(assets::CAMERA_PATHS, file) {
        Some(asset) => {
            settings::load_camera_path_file(asset.text, &format!("assets/{}", asset.path)).map(Some)
        }
        None => Ok(None),
    }
}

impl LoadedScene {
    /// The camera path: the file if one is named, else the inline orbit or keyframes, else an
    /// orbit that frames the scene.
    pub fn camera_path(&self) -> Result<CameraPath, SettingsError> {
        let cam = &self.settings.camera;
        if let Some(file) = &cam.file {
            let base = self.base_dir.as_deref();
            return find_camera_path(file, base)?.ok_or_else(|| {
                let mut looked: Vec<String> = base
                    .map(|d| d.join(file).display().to_string())
                    .into_iter()
                    .collect();
                if looked.first().map(String::as_str) != Some(file.as_str()) {
                    looked.push(file.clone());
                }
                SettingsError::Invalid {
                    file: self.source.clone(),
                    pos: None,
                    field: Some("camera.file".into()),
                    message: format!(
                        "no camera path file \"{file}\": no file at {} and no built-in path of \
                         that name (built in: {})",
                        looked.join(" or "),
                        builtin_names(assets::CAMERA_PATHS).join(", ")
                    ),
                }
            });
        }
        if cam.orbit.is_none() && cam.keyframes.is_empty() {
            let (min, max) = scene_bounds(&self.settings);
            return Ok(CameraPath::default_for_bounds(min, max));
        }
        CameraPath::from_parts(cam.orbit.clone(), cam.keyframes.clone()).map_err(|e| {
            SettingsError::Invalid {
                file: self.source.clone(),
                pos: None,
                field: Some("camera".into()),
                message: e.to_string(),
            }
        })
    }
}

/// Axis-aligned bounds of everything in the scene (fluid blocks and boundaries).
pub fn scene_bounds(settings: &Settings) -> (Vec3, Vec3) {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    let mut add = |lo: Vec3, hi: Vec3| {
        min = min.min(lo);
        max = max.max(hi);
    };
    let shape_box = |s: &Shape| match s {
        Shape::Box { min, max } => (Vec3::from(*min), Vec3::from(*max)),
        Shape::Sphere { center, radius } => {
            (Vec3::from(*center) - *radius, Vec3::from(*center) + *radius)
        }
    };
    for f in &settings.fluids {
        let (lo, hi) = shape_box(&f.shape);
        add(lo, hi);
    }
    for b in &settings.boundaries {
        match b {
            Boundary::Container { min, max, .. } | Boundary::Box { min, max, .. } => {
                add(Vec3::from(*min), Vec3::from(*max))
            }
            Boundary::Sphere { center, radius, .. } => {
                add(Vec3::from(*center) - *radius, Vec3::from(*center) + *radius)
            }
            Boundary::Cup {
                bottom,
                radius,
                height,
                wall,
                ..
            } => {
                let (c, r) = (Vec3::from(*bottom), radius + wall);
                add(c - Vec3::new(r, *wall, r), c + Vec3::new(r, *height, r))
            }
        }
    }
    if !min.is_finite() {
        return (Vec3::ZERO, Vec3::ONE);
    }
    (min, max)
}
