//! An output folder belongs to one run at a time, and holds what sphlux runs wrote there.
//!
//! - **Lock**: `.sphlux.lock` holds the pid of the run writing the folder. It is made atomically
//!   (a hard link of a finished file, so nobody reads a half-written pid), removed when the
//!   [`OutputFolder`] is dropped, and taken over with a message when its process is gone.
//! - **Manifest**: `.sphlux-manifest.json` lists what the run plans to write there (numbered
//!   sequences such as `frame_00000.png`…, and single files such as `run.json`), and the files
//!   of earlier runs still there. A run replaces an earlier run's file only by writing the same
//!   name, and deletes nothing else unless `--overwrite` asks it to start from a folder of its own
//!   output (then it removes the earlier runs' files at the start). A file that no sphlux run
//!   listed is never deleted, and overwriting one needs `--overwrite`. A folder written by a
//!   sphlux from before the manifest counts the files its `run.json` lists as that run's.
//! - **Temporary files** of [`write_atomic`](super::write_atomic) (`.NAME.tmpPID`) and of the
//!   video encoder (`.NAME.tmpPID.mp4`) left by a killed run are swept when the folder is claimed;
//!   this run's own are removed on drop, whatever the exit path.

use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The lock file's name in a claimed folder.
pub const LOCK_FILE: &str = ".sphlux.lock";
/// The manifest's name in a claimed folder.
pub const MANIFEST_FILE: &str = ".sphlux-manifest.json";
/// Disk space held back while a run writes, so that on a full disk its last record still fits.
pub const RESERVE_FILE: &str = ".sphlux-reserve";

/// Numbered files `{prefix}{index, zero-padded to digits}{suffix}` for `first`, `first + step`,
/// … (`count` of them).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Eq)]
pub struct Sequence {
    pub prefix: String,
    pub digits: u32,
    pub suffix: String,
    pub first: u32,
    pub count: u32,
    /// Manifests from before frame ranges have none: every index.
    #[serde(default = "one")]
    pub step: u32,
}

fn one() -> u32 {
    1
}

impl Sequence {
    pub fn new(prefix: &str, digits: u32, suffix: &str, count: u32) -> Self {
        Self {
            prefix: prefix.into(),
            digits,
            suffix: suffix.into(),
            first: 0,
            count,
            step: 1,
        }
    }

    /// `count` files from `first`, every `step`th index.
    pub fn with_range(mut self, first: u32, step: u32) -> Self {
        self.first = first;
        self.step = step.max(1);
        self
    }

    /// The file name of `index`.
    pub fn name(&self, index: u32) -> String {
        format!(
            "{}{index:0width$}{}",
            self.prefix,
            self.suffix,
            width = self.digits as usize
        )
    }

    /// The index `name` stands for, if it has this sequence's shape (whatever the range).
    fn index_of(&self, name: &str) -> Option<u32> {
        let digits = name
            .strip_prefix(&self.prefix)?
            .strip_suffix(&self.suffix)?;
        if digits.len() < self.digits as usize || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        digits.parse().ok()
    }

    /// Whether `name` has this sequence's shape (`frame_99999.png` for `frame_00000.png`…).
    pub fn looks_like(&self, name: &str) -> bool {
        self.index_of(name).is_some()
    }

    /// Whether `name` is one of this sequence's files.
    pub fn contains(&self, name: &str) -> bool {
        let step = self.step.max(1);
        self.index_of(name).is_some_and(|i| {
            i >= self.first
                && (i - self.first).is_multiple_of(step)
                && (i - self.first) / step < self.count
        })
    }

    /// Whether `other` numbers files of the same shape.
    fn same_shape(&self, other: &Sequence) -> bool {
        self.prefix == other.prefix && self.digits == other.digits && self.suffix == other.suffix
    }
}

/// What one run writes into one folder.
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq, Eq)]
#[serde(default)]
pub struct Manifest {
    pub sequences: Vec<Sequence>,
    pub files: Vec<String>,
}

impl Manifest {
    /// Whether the manifest lists `name`.
    pub fn lists(&self, name: &str) -> bool {
        self.files.iter().any(|f| f == name) || self.sequences.iter().any(|s| s.contains(name))
    }

    /// Whether `name` looks like one of this manifest's files without being listed.
    fn resembles(&self, name: &str) -> bool {
        !self.lists(name) && self.sequences.iter().any(|s| s.looks_like(name))
    }

    /// Adds `name`, listed by `previous`: as an index of the sequence of its shape (runs of
    /// consecutive indices stay one entry, in ascending calls), else as a single file.
    fn add_file(&mut self, previous: &Manifest, name: &str) {
        let Some((shape, index)) = previous
            .sequences
            .iter()
            .find(|s| s.contains(name))
            .and_then(|s| Some((s, s.index_of(name)?)))
        else {
            self.files.push(name.to_string());
            return;
        };
        let extends = |s: &Sequence| {
            s.same_shape(shape) && s.step == 1 && s.first.checked_add(s.count) == Some(index)
        };
        match self.sequences.iter_mut().find(|s| extends(s)) {
            Some(s) => s.count += 1,
            None => self.sequences.push(Sequence {
                first: index,
                count: 1,
                step: 1,
                ..shape.clone()
            }),
        }
    }

    /// Adds `other`'s entries.
    pub fn extend(&mut self, other: Manifest) {
        for s in other.sequences {
            if !self.sequences.contains(&s) {
                self.sequences.push(s);
            }
        }
        for f in other.files {
            if !self.files.contains(&f) {
                self.files.push(f);
            }
        }
    }
}

/// The manifest file's contents.
#[derive(Serialize, Deserialize, Debug)]
struct ManifestFile {
    sphlux_version: String,
    pid: u32,
    #[serde(flatten)]
    manifest: Manifest,
}

/// Why an output folder cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    #[error(
        "{} is in use by another sphlux run (process {pid}, lock file {}): wait for it to finish, \
         or choose another output folder",
        dir.display(),
        dir.join(LOCK_FILE).display()
    )]
    Busy { dir: PathBuf, pid: u32 },
    #[error(
        "{} holds {} that no earlier sphlux run wrote and this run would overwrite ({}{}): move \
         them, choose another output folder, or pass --overwrite",
        dir.display(),
        if files.len() == 1 { "a file".to_string() } else { format!("{} files", files.len()) },
        files.iter().take(5).cloned().collect::<Vec<_>>().join(", "),
        if files.len() > 5 { ", …" } else { "" }
    )]
    WouldOverwrite { dir: PathBuf, files: Vec<String> },
    #[error("{} is not a folder", dir.display())]
    NotAFolder { dir: PathBuf },
    #[error("{what} {}: {error}", path.display())]
    Io {
        what: &'static str,
        path: PathBuf,
        error: std::io::Error,
    },
}

fn io<'a>(what: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> FolderError + 'a {
    move |error| FolderError::Io {
        what,
        path: path.to_path_buf(),
        error,
    }
}

/// Whether process `pid` is running (on systems where that cannot be asked: assume it is).
pub fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    #[cfg(target_os = "linux")]
    {
        Path::new(&format!("/proc/{pid}")).exists()
    }
    #[cfg(all(unix, not(target_os = "linux")))]
    {
        // `kill -0` asks whether the process exists without touching it.
        std::process::Command::new("kill")
            .args(["-0", &pid.to_string()])
            .stderr(std::process::Stdio::null())
            .status()
            .map_or(true, |s| s.success())
    }
    #[cfg(not(unix))]
    {
        true
    }
}

/// The pid in a temporary file's name (`.NAME.tmpPID` or `.NAME.tmpPID.mp4`), with `NAME`.
fn temporary_file(name: &str) -> Option<(&str, u32)> {
    let rest = name.strip_prefix('.')?;
    let rest = rest.strip_suffix(".mp4").unwrap_or(rest);
    let at = rest.rfind(".tmp")?;
    let pid = &rest[at + 4..];
    if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((&rest[..at], pid.parse().ok()?))
}

/// What claiming a folder found, for the log and `run.json`.
#[derive(Serialize, Clone, Debug, Default, PartialEq, Eq)]
pub struct Cleanup {
    /// Files of an earlier sphlux run removed: with `--overwrite` only, which asks for a
    /// folder that holds this run's output alone.
    pub removed: Vec<String>,
    /// Files of an earlier sphlux run this run does not write, kept (and still listed in the
    /// manifest, so a later run knows them as sphlux's).
    pub kept: Vec<String>,
    /// Temporary files of a killed run removed.
    pub temporary_removed: Vec<String>,
    /// Files that look like this run's output but no sphlux run wrote: left in place.
    pub left: Vec<String>,
    /// Files no sphlux run wrote that this run overwrites (`--overwrite`).
    pub overwritten: Vec<String>,
    /// The pid of a dead run whose lock was taken over.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stale_lock_of: Option<u32>,
}

/// A claimed output folder: locked for this run until dropped.
#[derive(Debug)]
pub struct OutputFolder {
    dir: PathBuf,
    plan: Manifest,
    previous: Manifest,
    cleanup: Cleanup,
    /// `--overwrite`: earlier sphlux files are removed at the start.
    overwrite: bool,
    begun: bool,
    /// Bytes held in [`RESERVE_FILE`].
    reserved: u64,
}

impl OutputFolder {
    /// Locks `dir` (creating it) for a run that writes `plan` there, and checks that the run
    /// overwrites nothing an earlier sphlux run did not write (unless `overwrite`). Changes
    /// nothing in the folder but the lock: [`begin`](Self::begin) cleans up.
    pub fn claim(dir: &Path, plan: Manifest, overwrite: bool) -> Result<Self, FolderError> {
        if dir.exists() && !dir.is_dir() {
            return Err(FolderError::NotAFolder {
                dir: dir.to_path_buf(),
            });
        }
        std::fs::create_dir_all(dir).map_err(io("creating", dir))?;
        let stale_lock_of = lock(dir)?;
        let mut folder = Self {
            dir: dir.to_path_buf(),
            plan,
            previous: Manifest::default(),
            cleanup: Cleanup {
                stale_lock_of,
                ..Default::default()
            },
            overwrite,
            begun: false,
            reserved: 0,
        };
        // From here on, dropping `folder` releases the lock.
        if let Some(pid) = stale_lock_of {
            log::warn!(
                "{}: took over the lock of sphlux process {pid}, which is no longer running",
                dir.display()
            );
        }
        folder.previous = previous_manifest(dir);
        let mut conflicts = Vec::new();
        for name in folder.entries()? {
            if [LOCK_FILE, MANIFEST_FILE, RESERVE_FILE].contains(&name.as_str())
                || folder.previous.lists(&name)
            {
                continue;
            }
            if folder.plan.lists(&name) {
                conflicts.push(name);
            } else if folder.plan.resembles(&name) {
                folder.cleanup.left.push(name);
            }
        }
        if !conflicts.is_empty() {
            if !overwrite {
                return Err(FolderError::WouldOverwrite {
                    dir: dir.to_path_buf(),
                    files: conflicts,
                });
            }
            folder.cleanup.overwritten = conflicts;
        }
        Ok(folder)
    }

    /// The folder's file names, sorted.
    fn entries(&self) -> Result<Vec<String>, FolderError> {
        let mut names: Vec<String> = std::fs::read_dir(&self.dir)
            .map_err(io("reading", &self.dir))?
            .flatten()
            .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
            .filter_map(|e| e.file_name().into_string().ok())
            .collect();
        names.sort();
        Ok(names)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The path of `name` in the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Starts the run's output: sweeps temporary files of killed runs and writes this run's
    /// manifest. Files of an earlier sphlux run stay unless this run writes the same name (it
    /// replaces them as it goes), so ranges rendered one after another add up; the manifest
    /// lists the kept ones beside this run's plan. With `--overwrite` the earlier run's files
    /// are removed here instead: the folder then holds this run's output alone (files no
    /// sphlux run wrote are still never removed).
    pub fn begin(&mut self) -> Result<&Cleanup, FolderError> {
        let own = std::process::id();
        let _ = std::fs::remove_file(self.dir.join(RESERVE_FILE));
        let mut kept = Manifest::default();
        for name in self.entries()? {
            if [LOCK_FILE, MANIFEST_FILE, RESERVE_FILE].contains(&name.as_str()) {
                continue;
            }
            if self.previous.lists(&name) {
                if self.overwrite {
                    let path = self.dir.join(&name);
                    std::fs::remove_file(&path).map_err(io("removing", &path))?;
                    self.cleanup.removed.push(name);
                } else if !self.plan.lists(&name) {
                    kept.add_file(&self.previous, &name);
                    self.cleanup.kept.push(name);
                }
            } else if let Some((inner, pid)) = temporary_file(&name) {
                // Ours from a reused pid, or a dead run's: nothing live writes here (the lock).
                let inner = inner.strip_suffix(".forced").unwrap_or(inner);
                let ours = self.previous.lists(inner)
                    || self.plan.lists(inner)
                    || self.plan.resembles(inner)
                    || self.previous.resembles(inner)
                    || inner.ends_with(".mp4");
                if ours && (pid == own || !process_alive(pid)) {
                    let path = self.dir.join(&name);
                    std::fs::remove_file(&path).map_err(io("removing", &path))?;
                    self.cleanup.temporary_removed.push(name);
                }
            }
        }
        let mut manifest = self.plan.clone();
        manifest.extend(kept);
        let file = ManifestFile {
            sphlux_version: env!("CARGO_PKG_VERSION").into(),
            pid: own,
            manifest,
        };
        let bytes = serde_json::to_vec_pretty(&file).expect("a manifest serialises");
        let path = self.dir.join(MANIFEST_FILE);
        super::write_atomic(&path, &bytes).map_err(io("writing", &path))?;
        self.begun = true;
        Ok(&self.cleanup)
    }

    /// Holds at least `bytes` of disk space in a reserve file (twice as much, so it grows
    /// rarely), for [`release_reserve`](Self::release_reserve) to free before the last record is
    /// written. Best effort: on a disk already full nothing is held.
    pub fn reserve(&mut self, bytes: u64) {
        if bytes <= self.reserved {
            return;
        }
        let size = (2 * bytes).max(64 << 10);
        let path = self.dir.join(RESERVE_FILE);
        // Real bytes, not a sparse `set_len`: the space must be taken.
        match std::fs::write(&path, vec![0xa5u8; size as usize]) {
            Ok(()) => self.reserved = size,
            Err(_) => {
                let _ = std::fs::remove_file(&path);
                self.reserved = 0;
            }
        }
    }

    /// Frees the reserve.
    pub fn release_reserve(&mut self) {
        if self.reserved > 0 {
            let _ = std::fs::remove_file(self.dir.join(RESERVE_FILE));
            self.reserved = 0;
        }
    }

    /// What claiming and beginning found.
    pub fn cleanup(&self) -> &Cleanup {
        &self.cleanup
    }
}

impl Drop for OutputFolder {
    /// Every exit path: no temporary file of this run stays, and the lock is released.
    fn drop(&mut self) {
        self.release_reserve();
        abandon(&self.dir);
    }
}

/// For a process about to end on a signal: removes its temporary files in `dir` and its lock.
pub fn abandon(dir: &Path) {
    let own = std::process::id();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name();
            if name
                .to_str()
                .and_then(temporary_file)
                .is_some_and(|(_, pid)| pid == own)
            {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    release(dir);
}

/// The lock file's pid, if it holds one.
fn lock_holder(path: &Path) -> Option<u32> {
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

/// Takes the lock of `dir`; returns the pid of a dead holder whose lock was taken over.
fn lock(dir: &Path) -> Result<Option<u32>, FolderError> {
    let path = dir.join(LOCK_FILE);
    let own = std::process::id();
    // The pid is written to a private file first and linked into place: the link either
    // appears whole or fails because another run holds the lock.
    let tmp = dir.join(format!(".sphlux.lock.tmp{own}"));
    {
        let mut f = std::fs::File::create(&tmp).map_err(io("creating", &tmp))?;
        writeln!(f, "{own}").map_err(io("writing", &tmp))?;
    }
    let result = (|| {
        let mut stale = None;
        for _ in 0..3 {
            match link_or_create(&tmp, &path, own) {
                Ok(()) => return Ok(stale),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(io("creating", &path)(e)),
            }
            match lock_holder(&path) {
                Some(pid) if process_alive(pid) => {
                    return Err(FolderError::Busy {
                        dir: dir.to_path_buf(),
                        pid,
                    })
                }
                // A dead holder, or a file that is not a lock of ours: take it over. Two runs
                // doing this at once race on the next link, which only one wins.
                holder => {
                    stale = holder.or(Some(0));
                    let _ = std::fs::remove_file(&path);
                }
            }
        }
        Err(FolderError::Busy {
            dir: dir.to_path_buf(),
            pid: lock_holder(&path).unwrap_or(0),
        })
    })();
    let _ = std::fs::remove_file(&tmp);
    result
}

/// Hard-links `tmp` to `path` (failing if it exists); where links are unsupported, creates
/// `path` exclusively and writes the pid.
fn link_or_create(tmp: &Path, path: &Path, pid: u32) -> std::io::Result<()> {
    match std::fs::hard_link(tmp, path) {
        Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists => {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)?;
            writeln!(f, "{pid}")
        }
        r => r,
    }
}

/// Removes the lock of `dir` if this process holds it.
fn release(dir: &Path) {
    let path = dir.join(LOCK_FILE);
    if lock_holder(&path) == Some(std::process::id()) {
        let _ = std::fs::remove_file(path);
    }
}

/// The manifest of the run that last wrote `dir`: its manifest file, or for a folder written
/// before manifests existed, the frames its `run.json` lists. Empty when neither is there.
fn previous_manifest(dir: &Path) -> Manifest {
    if let Ok(bytes) = std::fs::read(dir.join(MANIFEST_FILE)) {
        if let Ok(file) = serde_json::from_slice::<ManifestFile>(&bytes) {
            return file.manifest;
        }
        log::warn!(
            "{}: unreadable manifest; treating the folder's files as not written by sphlux",
            dir.join(MANIFEST_FILE).display()
        );
        return Manifest::default();
    }
    #[derive(Deserialize)]
    struct LegacyFrame {
        file: String,
    }
    #[derive(Deserialize)]
    struct LegacyReport {
        #[allow(dead_code)]
        sphlux_version: String,
        frames: Vec<LegacyFrame>,
    }
    let Ok(bytes) = std::fs::read(dir.join("run.json")) else {
        return Manifest::default();
    };
    match serde_json::from_slice::<LegacyReport>(&bytes) {
        Ok(report) => {
            let mut files: BTreeSet<String> = report
                .frames
                .into_iter()
                .map(|f| f.file)
                .filter(|f| !f.contains(['/', '\\']) && f != "." && f != "..")
                .collect();
            files.insert("run.json".into());
            Manifest {
                sequences: Vec::new(),
                files: files.into_iter().collect(),
            }
        }
        Err(_) => Manifest::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(n: u32) -> Manifest {
        Manifest {
            sequences: vec![Sequence::new("frame_", 5, ".png", n)],
            files: vec!["run.json".into()],
        }
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().into_string().unwrap())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn stepped_sequences_hold_every_nth_index() {
        let s = Sequence::new("f_", 3, ".png", 3).with_range(10, 5);
        let held: Vec<u32> = (0..40).filter(|i| s.contains(&s.name(*i))).collect();
        assert_eq!(held, [10, 15, 20]);
        // A manifest from before frame ranges has no step: every index.
        let old: Sequence = serde_json::from_str(
            r#"{"prefix":"f_","digits":3,"suffix":".png","first":0,"count":2}"#,
        )
        .unwrap();
        assert!(old.contains("f_001.png") && !old.contains("f_002.png"));
    }

    #[test]
    fn sequences_name_and_match_their_files() {
        let s = Sequence::new("frame_", 5, ".png", 3);
        assert_eq!(s.name(2), "frame_00002.png");
        assert!(s.contains("frame_00002.png"));
        assert!(!s.contains("frame_00003.png"));
        assert!(s.looks_like("frame_99999.png"));
        assert!(s.looks_like("frame_123456.png"));
        assert!(!s.looks_like("frame_0001.png"));
        assert!(!s.looks_like("frame_0000x.png"));
        assert!(!s.looks_like("frame_00001.png.bak"));
    }

    #[test]
    fn temporary_names_parse() {
        assert_eq!(
            temporary_file(".frame_00001.png.tmp123"),
            Some(("frame_00001.png", 123))
        );
        assert_eq!(temporary_file(".a.mp4.tmp77.mp4"), Some(("a.mp4", 77)));
        assert_eq!(temporary_file("frame.tmp1"), None);
        assert_eq!(temporary_file(".x.tmp"), None);
        assert_eq!(temporary_file(".x.tmpab"), None);
    }

    #[test]
    fn a_second_claim_is_refused_and_the_lock_is_released_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let first = OutputFolder::claim(dir.path(), frames(2), false).unwrap();
        assert_eq!(
            lock_holder(&dir.path().join(LOCK_FILE)),
            Some(std::process::id())
        );
        let err = OutputFolder::claim(dir.path(), frames(2), false).unwrap_err();
        assert!(matches!(err, FolderError::Busy { .. }), "{err}");
        assert!(err.to_string().contains("in use by another sphlux run"));
        drop(first);
        assert!(!dir.path().join(LOCK_FILE).exists());
        OutputFolder::claim(dir.path(), frames(2), false).unwrap();
    }

    #[test]
    fn a_dead_runs_lock_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        // A pid above the kernel's limit (4194304) is never alive.
        std::fs::write(dir.path().join(LOCK_FILE), "4194399\n").unwrap();
        let folder = OutputFolder::claim(dir.path(), frames(1), false).unwrap();
        assert_eq!(folder.cleanup().stale_lock_of, Some(4194399));
        // Garbage in the lock file is taken over too.
        drop(folder);
        std::fs::write(dir.path().join(LOCK_FILE), "not a pid").unwrap();
        OutputFolder::claim(dir.path(), frames(1), false).unwrap();
    }

    /// The manifest file's entries in `dir`.
    fn manifest_in(dir: &Path) -> Manifest {
        serde_json::from_slice::<ManifestFile>(&std::fs::read(dir.join(MANIFEST_FILE)).unwrap())
            .unwrap()
            .manifest
    }

    #[test]
    fn an_earlier_runs_files_are_kept_and_listed_unless_overwrite() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        // An earlier run of 4 frames.
        let mut earlier = OutputFolder::claim(d, frames(4), false).unwrap();
        earlier.begin().unwrap();
        for i in 0..4 {
            std::fs::write(d.join(format!("frame_{i:05}.png")), "old").unwrap();
        }
        std::fs::write(d.join("run.json"), "{}").unwrap();
        drop(earlier);
        // A user's files: one that looks like a frame, one unrelated, one temporary of a dead run.
        std::fs::write(d.join("frame_99999.png"), "mine").unwrap();
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        std::fs::write(d.join(".frame_00001.png.tmp4194399"), "half").unwrap();
        // A later run of frames 4..=5: it writes none of the earlier names.
        let later_plan = Manifest {
            sequences: vec![Sequence::new("frame_", 5, ".png", 2).with_range(4, 1)],
            files: vec!["run.json".into()],
        };
        let mut later = OutputFolder::claim(d, later_plan.clone(), false).unwrap();
        assert_eq!(later.cleanup().left, ["frame_99999.png"]);
        let cleanup = later.begin().unwrap().clone();
        assert!(cleanup.removed.is_empty(), "{cleanup:?}");
        assert_eq!(cleanup.kept.len(), 4, "{cleanup:?}");
        assert_eq!(cleanup.temporary_removed, [".frame_00001.png.tmp4194399"]);
        assert_eq!(
            names(d),
            [
                ".sphlux-manifest.json",
                ".sphlux.lock",
                "frame_00000.png",
                "frame_00001.png",
                "frame_00002.png",
                "frame_00003.png",
                "frame_99999.png",
                "notes.txt",
                "run.json"
            ]
        );
        // The kept frames are listed as one run of indices beside this run's plan.
        let m = manifest_in(d);
        for i in 0..6 {
            assert!(m.lists(&format!("frame_{i:05}.png")), "{i}: {m:?}");
        }
        assert!(!m.lists("frame_99999.png") && !m.lists("notes.txt"));
        assert_eq!(m.sequences.len(), 2, "{m:?}");
        drop(later);

        // --overwrite asks for a folder of this run's output: the earlier files go.
        let mut again = OutputFolder::claim(d, later_plan, true).unwrap();
        let cleanup = again.begin().unwrap().clone();
        assert_eq!(cleanup.removed.len(), 5, "{cleanup:?}");
        assert_eq!(
            names(d),
            [
                ".sphlux-manifest.json",
                ".sphlux.lock",
                "frame_99999.png",
                "notes.txt"
            ]
        );
        drop(again);

        // A user's own frame_00000.png where a run would write: refused, then --overwrite.
        let user = tempfile::tempdir().unwrap();
        std::fs::write(user.path().join("frame_00000.png"), "mine").unwrap();
        std::fs::write(user.path().join("run.json"), "mine").unwrap();
        let err = OutputFolder::claim(user.path(), frames(2), false).unwrap_err();
        assert!(matches!(err, FolderError::WouldOverwrite { ref files, .. } if files.len() == 2));
        assert!(err.to_string().contains("--overwrite"), "{err}");
        assert!(
            !user.path().join(LOCK_FILE).exists(),
            "a refusal releases the lock"
        );
        let mut f = OutputFolder::claim(user.path(), frames(2), true).unwrap();
        assert_eq!(f.cleanup().overwritten, ["frame_00000.png", "run.json"]);
        f.begin().unwrap();
        assert_eq!(
            std::fs::read(user.path().join("frame_00000.png")).unwrap(),
            b"mine"
        );
    }

    #[test]
    fn a_folder_of_an_older_sphlux_counts_its_run_json_frames() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(
            d.join("run.json"),
            r#"{"sphlux_version":"0.1.0","frames":[{"file":"frame_00000.png"},{"file":"../x"}]}"#,
        )
        .unwrap();
        std::fs::write(d.join("frame_00000.png"), "old").unwrap();
        std::fs::write(d.join("frame_00001.png"), "user").unwrap();
        let err = OutputFolder::claim(d, frames(2), false).unwrap_err();
        assert!(
            matches!(err, FolderError::WouldOverwrite { ref files, .. } if files == &["frame_00001.png"]),
            "{err}"
        );
    }

    #[test]
    fn own_temporaries_go_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let mut f = OutputFolder::claim(dir.path(), frames(1), false).unwrap();
        f.begin().unwrap();
        let tmp = dir
            .path()
            .join(format!(".frame_00000.png.tmp{}", std::process::id()));
        std::fs::write(&tmp, "half").unwrap();
        drop(f);
        assert!(!tmp.exists());
        assert!(
            dir.path().join(MANIFEST_FILE).exists(),
            "the manifest stays"
        );
    }
}
