//! What the window remembers between runs: its size and position, which panel sections and
//! plots were open, and the recently opened files. A small JSON file in the platform config
//! directory (`SPHLUX_CONFIG_DIR` overrides it; set to an empty string it turns memory off).
//! It is not part of the settings tree: it never changes what a run renders. A corrupt or
//! unreadable file is ignored with a warning.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The file in the config directory.
pub const FILE: &str = "window.json";
/// Recently opened scene and camera-path files kept.
pub const RECENT_MAX: usize = 10;
/// The variable that moves (or, empty, turns off) the config directory.
pub const CONFIG_DIR_VAR: &str = "SPHLUX_CONFIG_DIR";

/// The window's outer position (where the platform tells it) and inner size, physical pixels.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Placement {
    pub position: Option<[i32; 2]>,
    pub size: [u32; 2],
}

#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq)]
#[serde(default)]
pub struct Remembered {
    pub window: Option<Placement>,
    /// Panel sections by title: open (true) or closed.
    pub sections: BTreeMap<String, bool>,
    /// The Plots window was open.
    pub plots: bool,
    /// Plots over frame number rather than simulated time.
    pub plots_by_frame: bool,
    /// Recently opened scene and camera-path files, newest first.
    pub recent: Vec<String>,
}

/// The directory the window's memory lives in: `$SPHLUX_CONFIG_DIR` when set (none when set
/// empty), else the platform's config directory for sphlux (`~/.config/sphlux` on Linux).
pub fn config_dir() -> Option<PathBuf> {
    match std::env::var_os(CONFIG_DIR_VAR) {
        Some(d) if d.is_empty() => None,
        Some(d) => Some(PathBuf::from(d)),
        None => directories::ProjectDirs::from("", "", "sphlux").map(|p| p.config_dir().into()),
    }
}

impl Remembered {
    /// Reads `dir/window.json`; nothing remembered when there is no directory or file, and a
    /// warning (never an error) when the file cannot be read or parsed.
    pub fn load(dir: Option<&Path>) -> Self {
        let Some(dir) = dir else {
            return Self::default();
        };
        let file = dir.join(FILE);
        let text = match std::fs::read_to_string(&file) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Self::default(),
            Err(e) => {
                log::warn!(
                    "ignoring the remembered window state {}: {e}",
                    file.display()
                );
                return Self::default();
            }
        };
        match serde_json::from_str(&text) {
            Ok(r) => r,
            Err(e) => {
                log::warn!(
                    "ignoring the remembered window state {} (not valid: {e}); it is rewritten on exit",
                    file.display()
                );
                Self::default()
            }
        }
    }

    /// Writes `dir/window.json` atomically (nothing without a directory).
    pub fn save(&self, dir: Option<&Path>) -> Result<(), String> {
        let Some(dir) = dir else { return Ok(()) };
        let file = dir.join(FILE);
        let text = serde_json::to_string_pretty(self).map_err(|e| e.to_string())?;
        crate::output::create_dir(dir).map_err(|e| e.to_string())?;
        crate::output::write_atomic(&file, text.as_bytes())
            .map_err(|e| format!("writing {}: {e}", file.display()))
    }

    /// Puts `file` first in the recent files.
    pub fn add_recent(&mut self, file: &Path) {
        push_recent(&mut self.recent, file);
    }
}

/// Puts `file` first in `recent` (absolute where it can be, once), at most [`RECENT_MAX`].
pub fn push_recent(recent: &mut Vec<String>, file: &Path) {
    let file = std::path::absolute(file).unwrap_or_else(|_| file.to_path_buf());
    let file = file.to_string_lossy().into_owned();
    recent.retain(|f| *f != file);
    recent.insert(0, file);
    recent.truncate(RECENT_MAX);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_ignores_a_corrupt_file() {
        let dir = tempfile::tempdir().unwrap();
        let d = Some(dir.path());
        assert_eq!(Remembered::load(d), Remembered::default(), "no file yet");
        let mut r = Remembered {
            window: Some(Placement {
                position: Some([10, -5]),
                size: [1200, 700],
            }),
            plots: true,
            ..Default::default()
        };
        r.sections.insert("Statistics".into(), true);
        r.add_recent(Path::new("/a/scene.toml"));
        r.save(d).unwrap();
        assert_eq!(Remembered::load(d), r);
        std::fs::write(dir.path().join(FILE), "{ not json").unwrap();
        assert_eq!(Remembered::load(d), Remembered::default());
        // Unknown keys (a newer version's) are ignored, known ones kept.
        std::fs::write(dir.path().join(FILE), r#"{"plots": true, "future": 1}"#).unwrap();
        assert!(Remembered::load(d).plots);
        assert_eq!(Remembered::load(None), Remembered::default());
        r.save(None).unwrap();
    }

    #[test]
    fn recent_files_are_newest_first_without_repeats_and_bounded() {
        let mut r = Remembered::default();
        for i in 0..15 {
            r.add_recent(Path::new(&format!("/s/{i}.toml")));
        }
        r.add_recent(Path::new("/s/10.toml"));
        assert_eq!(r.recent.len(), RECENT_MAX);
        assert_eq!(r.recent[0], "/s/10.toml");
        assert_eq!(r.recent[1], "/s/14.toml");
        assert_eq!(r.recent.iter().filter(|f| *f == "/s/10.toml").count(), 1);
    }
}
