//! Replaying a run: the settings tree of a headless run written as a scene file
//! (`DIR/scene.toml`), and a `run.json` read back as a scene.

use std::path::{Path, PathBuf};

use crate::camera::CameraPath;
use crate::settings::{Settings, SettingsError};

use super::LoadedScene;

/// `settings` as a run used them, made to replay from any working directory: the camera path
/// written inline (the one the run followed, whether from a file, inline or the default orbit),
/// and the output folders absolute.
pub fn replayable(settings: &Settings, path: &CameraPath) -> Settings {
    let mut s = settings.clone();
    s.camera.file = None;
    match path {
        CameraPath::Orbit(o) => {
            s.camera.orbit = Some(o.clone());
            s.camera.keyframes.clear();
        }
        CameraPath::Keyframes(k) => {
            s.camera.orbit = None;
            s.camera.keyframes = k.clone();
        }
    }
    for dir in [&mut s.output.dir, &mut s.output.export_dir] {
        if !dir.is_empty() {
            *dir = absolute(Path::new(dir)).display().to_string();
        }
    }
    s
}

/// `settings` as the text of a scene file, with a header that says where it came from.
pub fn scene_file(settings: &Settings, header: &str) -> Result<String, toml::ser::Error> {
    let body = toml::to_string(settings)?;
    let header: String = header.lines().map(|l| format!("# {l}\n")).collect();
    Ok(format!("{header}\n{body}"))
}

/// The path made absolute (without `.` parts), whether or not it exists yet (for folders
/// compared or written down before a run creates them).
pub fn absolute(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let base = std::env::current_dir().unwrap_or_default();
    base.join(path)
        .components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect()
}

/// Whether `path` looks like a run record rather than a scene file.
pub fn is_run_record(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
}

/// The scene of the run recorded in `run.json` at `path` (`shown` in messages): its `settings`.
pub fn load_run_record(path: &Path, shown: &str) -> Result<LoadedScene, SettingsError> {
    let text = super::read_file(path, shown)?;
    let invalid = |field: Option<&str>, message: String| SettingsError::Invalid {
        file: shown.to_string(),
        pos: None,
        field: field.map(str::to_string),
        message,
    };
    let record: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| SettingsError::Invalid {
            file: shown.to_string(),
            pos: Some(crate::settings::SourcePos {
                line: e.line(),
                column: e.column(),
                line_text: text
                    .lines()
                    .nth(e.line().saturating_sub(1))
                    .unwrap_or("")
                    .to_string(),
            }),
            field: None,
            message: format!("not a run.json: {e}"),
        })?;
    let Some(value) = record.get("settings").filter(|v| v.is_object()) else {
        return Err(invalid(
            None,
            "has no `settings`: only a run.json written by sphlux headless replays".into(),
        ));
    };
    let mut settings: Settings = serde_json::from_value(value.clone()).map_err(|e| {
        invalid(
            Some("settings"),
            format!("{e} (was it written by another sphlux version?)"),
        )
    })?;
    if settings.name.is_empty() {
        settings.name = record["scene"].as_str().unwrap_or("replay").to_string();
    }
    settings
        .validate()
        .map_err(|inv| invalid(Some(&format!("settings.{}", inv.path)), inv.message))?;
    Ok(LoadedScene {
        settings,
        source: shown.to_string(),
        base_dir: path.parent().map(Path::to_path_buf),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_built_in_scene_round_trips_through_its_scene_file() {
        for (name, _) in super::super::list_builtin() {
            let scene = super::super::load(&name).unwrap();
            let path = scene.camera_path().unwrap();
            let settings = replayable(&scene.settings, &path);
            let text = scene_file(&settings, "a header\nof two lines").unwrap();
            assert!(text.starts_with("# a header\n# of two lines\n"), "{text}");
            let back = crate::settings::parse_settings(&text, "scene.toml", "other")
                .unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
            // Bit for bit: every float survives the text.
            assert_eq!(back, settings, "{name}");
            assert!(back.camera.file.is_none());
            assert!(Path::new(&back.output.dir).is_absolute());
            let again = LoadedScene {
                settings: back,
                source: "scene.toml".into(),
                base_dir: None,
            };
            assert_eq!(again.camera_path().unwrap(), path, "{name}");
        }
    }

    #[test]
    fn a_run_record_loads_its_settings_and_bad_ones_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let scene = super::super::load("tiny").unwrap();
        let settings = replayable(&scene.settings, &scene.camera_path().unwrap());
        let record = serde_json::json!({ "scene": "tiny", "settings": settings });
        let file = dir.path().join("run.json");
        std::fs::write(&file, serde_json::to_vec_pretty(&record).unwrap()).unwrap();
        let loaded = super::super::load(file.to_str().unwrap()).unwrap();
        assert_eq!(loaded.settings, settings);

        let mut bad = record.clone();
        bad["settings"]["output"]["frame_step"] = 0.into();
        std::fs::write(&file, serde_json::to_vec(&bad).unwrap()).unwrap();
        let e = super::super::load(file.to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("settings.output.frame_step"), "{e}");
        std::fs::write(&file, r#"{"scene": "x"}"#).unwrap();
        let e = super::super::load(file.to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("no `settings`"), "{e}");
        std::fs::write(&file, "{ not json").unwrap();
        let e = super::super::load(file.to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("run.json:1:"), "{e}");
    }
}
