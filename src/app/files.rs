//! Files the window opens: dropped on it, chosen in the native dialog (rfd), or picked from
//! the recent files; and the user's own scenes for the scene picker. What a file is, is found
//! by parsing it (a scene, else a camera path), so nothing here needs a window.

use std::path::{Path, PathBuf};
use std::sync::mpsc;

use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};

use crate::camera::CameraPath;
use crate::scene::LoadedScene;

/// A file the window can use.
pub enum Opened {
    /// A scene file (or a `run.json` that `scene::load` replays).
    Scene(Box<LoadedScene>),
    /// A camera-path file.
    CameraPath(CameraPath),
}

/// Particle files other codes write; reading them is issue 20.
const PARTICLE_EXTENSIONS: &[&str] = &["vtk", "vtp", "ply"];

/// What `file` is, by its extension and by parsing it; the error says why it is of no use,
/// with both parsers' reasons for a `.toml` that is neither a scene nor a camera path.
pub fn open(file: &Path) -> Result<Opened, String> {
    let shown = file.display().to_string();
    let ext = file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if PARTICLE_EXTENSIONS.contains(&ext.as_str()) {
        return Err(format!(
            "{shown}: particle files (.vtk, .vtp, .ply) cannot be read yet; open a scene \
             (.toml) whose fluids make the particles instead"
        ));
    }
    if !file.is_file() {
        return Err(format!("{shown}: no such file"));
    }
    let Some(name) = file.to_str() else {
        return Err(format!("{shown}: the file name is not valid UTF-8"));
    };
    match ext.as_str() {
        "json" => crate::scene::load(name)
            .map(|s| Opened::Scene(Box::new(s)))
            .map_err(|e| format!("{shown} is not a scene sphlux can replay: {e}")),
        "toml" => match crate::scene::load(name) {
            Ok(s) => Ok(Opened::Scene(Box::new(s))),
            Err(as_scene) => match crate::scene::load_camera_path(name, None) {
                Ok(p) => Ok(Opened::CameraPath(p)),
                Err(as_path) => Err(format!(
                    "{shown} is neither a scene ({as_scene}) nor a camera path ({as_path})"
                )),
            },
        },
        _ => Err(format!(
            "{shown}: not a file sphlux opens (a scene or camera-path .toml, a run.json, or \
             later particle files)"
        )),
    }
}

/// The folders searched for the user's scenes: `./scenes` and `scenes` in the config
/// directory.
pub fn scene_dirs(config_dir: Option<&Path>) -> Vec<PathBuf> {
    let mut dirs = vec![PathBuf::from("scenes")];
    dirs.extend(config_dir.map(|d| d.join("scenes")));
    dirs
}

/// The `*.toml` scene files in `dirs` (sorted, each folder in turn) as picker entries: the
/// path to load and, to hover, the scene's description or why it does not load.
pub fn user_scenes(dirs: &[PathBuf]) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        for f in files {
            let name = f.to_string_lossy().into_owned();
            let about = match crate::scene::load(&name) {
                Ok(s) if s.settings.description.is_empty() => {
                    format!("your scene in {}", dir.display())
                }
                Ok(s) => s.settings.description,
                Err(e) => format!("does not load: {e}"),
            };
            out.push((name, about));
        }
    }
    out
}

/// What the native file dialog is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DialogKind {
    Scene,
    CameraPath,
}

/// A file dialog shown on its own thread: the window keeps drawing meanwhile.
pub struct Dialog {
    rx: mpsc::Receiver<Option<PathBuf>>,
}

/// Why no dialog can be shown here, when that is known beforehand (rfd answers "nothing
/// chosen" alike for a cancel and for a desktop without a file chooser).
pub fn dialog_unavailable() -> Option<String> {
    #[cfg(all(unix, not(target_os = "macos")))]
    {
        let bus = std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some_and(|v| !v.is_empty());
        let zenity = std::env::var_os("PATH")
            .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join("zenity").is_file()));
        if !bus && !zenity {
            return Some(
                "no file dialog here (no desktop portal: DBUS_SESSION_BUS_ADDRESS is unset, and \
                 no zenity on PATH): type the path into the file field or drop the file on the \
                 window"
                    .into(),
            );
        }
    }
    None
}

impl Dialog {
    /// Opens the platform's file chooser for `kind` in `start_dir`, parented to `parent`.
    pub fn open(
        kind: DialogKind,
        start_dir: &Path,
        parent: &(impl HasWindowHandle + HasDisplayHandle),
    ) -> Result<Self, String> {
        if let Some(why) = dialog_unavailable() {
            return Err(why);
        }
        let dialog = rfd::AsyncFileDialog::new()
            .set_parent(parent)
            .set_directory(start_dir);
        let dialog = match kind {
            DialogKind::Scene => dialog
                .set_title("Open a scene")
                .add_filter("scene or run.json", &["toml", "json"]),
            DialogKind::CameraPath => dialog
                .set_title("Open a camera path")
                .add_filter("camera path", &["toml"]),
        }
        .add_filter("any file", &["*"]);
        let picked = dialog.pick_file();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let file = pollster::block_on(picked);
            let _ = tx.send(file.map(|f| f.path().to_path_buf()));
        });
        Ok(Self { rx })
    }

    /// The dialog's answer once it closed: `Ok(Some(file))`, `Ok(None)` when nothing was
    /// chosen, or an error when the dialog thread failed. `None` while it is still open.
    pub fn poll(&self) -> Option<Result<Option<PathBuf>, String>> {
        match self.rx.try_recv() {
            Ok(f) => Some(Ok(f)),
            Err(mpsc::TryRecvError::Empty) => None,
            Err(mpsc::TryRecvError::Disconnected) => Some(Err("the file dialog failed".into())),
        }
    }
}
