//! "Save scene": the settings tree as it is now, with the camera, as a scene file that
//! `sphlux --headless --scene FILE` renders to the same image as the window's current frame.

use std::path::Path;

use crate::camera::{Camera, CameraPath, CameraPathFile, Keyframe};
use crate::settings::Settings;

/// A keyframe holding `camera` at `time`.
pub fn keyframe(camera: &Camera, time: f32) -> Keyframe {
    Keyframe {
        time,
        eye: camera.eye.to_array(),
        target: camera.target.to_array(),
        up: camera.up.to_array(),
        fov_deg: camera.fov_deg,
    }
}

/// The settings `path` is written inline (no camera file), so the scene file stands alone.
pub fn inline_camera(settings: &mut Settings, path: &CameraPath) {
    let cam = &mut settings.camera;
    cam.file = None;
    match path {
        CameraPath::Orbit(o) => {
            cam.orbit = Some(o.clone());
            cam.keyframes.clear();
        }
        CameraPath::Keyframes(k) => {
            cam.orbit = None;
            cam.keyframes = k.clone();
        }
    }
}

/// The scene that replays output frame `frame` of the window: its settings, the camera path
/// when the view follows it, else the current `camera` held still, and `output.frames` ending
/// at this frame (headless renders frames 0..=`frame`; the last one is this view).
pub fn replay_settings(
    settings: &Settings,
    path: &CameraPath,
    camera: Option<&Camera>,
    frame: u32,
) -> Settings {
    let mut s = settings.clone();
    match camera {
        Some(c) => {
            s.camera.file = None;
            s.camera.orbit = None;
            s.camera.keyframes = vec![keyframe(c, 0.0)];
        }
        None => inline_camera(&mut s, path),
    }
    s.output.frames = frame + 1;
    s
}

/// Why a scene or camera path file could not be saved.
#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    #[error("cannot write the {what} as TOML: {error}")]
    Toml {
        what: &'static str,
        error: toml::ser::Error,
    },
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
}

/// The settings tree as TOML (the scene file format).
pub fn to_toml(settings: &Settings) -> Result<String, SaveError> {
    let body = toml::to_string_pretty(settings).map_err(|error| SaveError::Toml {
        what: "settings",
        error,
    })?;
    Ok(format!(
        "# Saved by the sphlux window. Replay: sphlux --headless --scene <this file>\n{body}"
    ))
}

/// Writes `settings` as a scene file at `path`, atomically.
pub fn save_scene(path: &Path, settings: &Settings) -> Result<(), SaveError> {
    let text = to_toml(settings)?;
    write_text(path, &text)
}

fn write_text(path: &Path, text: &str) -> Result<(), SaveError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        crate::output::create_dir(dir)?;
    }
    Ok(crate::output::write_file(path, text.as_bytes())?)
}

/// Writes a camera path file (`[orbit]` or `[[keyframes]]`).
pub fn save_camera_path(path: &Path, camera: &CameraPath) -> Result<(), SaveError> {
    let file = match camera {
        CameraPath::Orbit(o) => CameraPathFile {
            orbit: Some(o.clone()),
            keyframes: Vec::new(),
        },
        CameraPath::Keyframes(k) => CameraPathFile {
            orbit: None,
            keyframes: k.clone(),
        },
    };
    let text = toml::to_string_pretty(&file).map_err(|error| SaveError::Toml {
        what: "camera path",
        error,
    })?;
    write_text(path, &text)
}
