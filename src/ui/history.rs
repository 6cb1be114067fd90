//! The window's time series: one [`Sample`] per drawn frame in a bounded ring buffer, drawn by
//! the Plots window (egui_plot) and written as CSV. Plain data, so it is tested without a GPU.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use super::status::SimStatus;
use crate::gpu::PassTiming;

/// What one drawn frame showed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sample {
    /// Frames drawn before this one in the session.
    pub frame: u64,
    /// Simulated time, s.
    pub time: f32,
    /// Time step, s.
    pub dt: f32,
    pub iterations: u32,
    /// Relative density errors (fractions, 0.01 = 1 %).
    pub avg_density_error: f32,
    pub max_density_error: f32,
    pub steps_per_s: f32,
    /// Wall-clock time per drawn frame, ms (smoothed).
    pub frame_ms: f32,
    /// GPU time per pass, ms (empty without timestamp queries).
    pub passes: Vec<(&'static str, f64)>,
}

impl Sample {
    pub fn new(frame: u64, status: &SimStatus, frame_ms: f32, passes: &[PassTiming]) -> Self {
        Self {
            frame,
            time: status.time,
            dt: status.dt,
            iterations: status.iterations,
            avg_density_error: status.avg_density_error,
            max_density_error: status.max_density_error,
            steps_per_s: status.steps_per_s,
            frame_ms,
            passes: passes.iter().map(|p| (p.pass, p.ms)).collect(),
        }
    }
}

/// The x axis of the plots.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Axis {
    #[default]
    Time,
    Frame,
}

/// A quantity over the history, as the plots draw it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Series {
    AvgDensityError,
    MaxDensityError,
    Dt,
    Iterations,
    StepsPerS,
    FrameMs,
}

impl Series {
    /// The value in the unit the plots and the CSV show (%, ms, …), scaled in f32 so the CSV
    /// shows the value the panel does (0.5, not 0.4999999888).
    fn value(self, s: &Sample) -> f32 {
        match self {
            Self::AvgDensityError => 100.0 * s.avg_density_error,
            Self::MaxDensityError => 100.0 * s.max_density_error,
            Self::Dt => 1e3 * s.dt,
            Self::Iterations => s.iterations as f32,
            Self::StepsPerS => s.steps_per_s,
            Self::FrameMs => s.frame_ms,
        }
    }
}

/// The CSV columns before the pass times: header (with units) and value.
const COLUMNS: &[(&str, Option<Series>)] = &[
    ("frame", None),
    ("time_s", None),
    ("dt_ms", Some(Series::Dt)),
    ("pcisph_iterations", Some(Series::Iterations)),
    ("avg_density_error_percent", Some(Series::AvgDensityError)),
    ("max_density_error_percent", Some(Series::MaxDensityError)),
    ("steps_per_s", Some(Series::StepsPerS)),
    ("frame_ms", Some(Series::FrameMs)),
];

/// The last `capacity` samples, oldest first.
#[derive(Clone, Debug)]
pub struct History {
    capacity: usize,
    samples: VecDeque<Sample>,
    /// Every pass seen, in order of first appearance (the CSV's last columns).
    passes: Vec<&'static str>,
}

/// About five minutes at 60 frames per second.
pub const DEFAULT_CAPACITY: usize = 18_000;

impl Default for History {
    fn default() -> Self {
        Self::new(DEFAULT_CAPACITY)
    }
}

impl History {
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity: capacity.max(1),
            samples: VecDeque::new(),
            passes: Vec::new(),
        }
    }

    /// Appends a sample, dropping the oldest when full.
    pub fn push(&mut self, sample: Sample) {
        for (name, _) in &sample.passes {
            if !self.passes.contains(name) {
                self.passes.push(name);
            }
        }
        if self.samples.len() == self.capacity {
            self.samples.pop_front();
        }
        self.samples.push_back(sample);
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    pub fn clear(&mut self) {
        self.samples.clear();
        self.passes.clear();
    }

    pub fn samples(&self) -> impl Iterator<Item = &Sample> {
        self.samples.iter()
    }

    /// The passes with GPU times, in order of first appearance.
    pub fn pass_names(&self) -> &[&'static str] {
        &self.passes
    }

    fn x(axis: Axis, s: &Sample) -> f64 {
        match axis {
            Axis::Time => s.time as f64,
            Axis::Frame => s.frame as f64,
        }
    }

    /// `series` as (x, value) points.
    pub fn points(&self, series: Series, axis: Axis) -> Vec<[f64; 2]> {
        self.samples
            .iter()
            .map(|s| [Self::x(axis, s), series.value(s) as f64])
            .collect()
    }

    /// One pass's GPU time in ms, where a sample has it.
    pub fn pass_points(&self, pass: &str, axis: Axis) -> Vec<[f64; 2]> {
        self.samples
            .iter()
            .filter_map(|s| {
                let (_, ms) = s.passes.iter().find(|(p, _)| *p == pass)?;
                Some([Self::x(axis, s), *ms])
            })
            .collect()
    }

    /// The history as CSV: a header row with units, one row per sample; a pass a sample has no
    /// time for is an empty cell.
    pub fn to_csv(&self) -> String {
        let mut header: Vec<String> = COLUMNS.iter().map(|(h, _)| h.to_string()).collect();
        header.extend(
            self.passes
                .iter()
                .map(|p| format!("gpu_{}_ms", column_name(p))),
        );
        let mut out = header.join(",");
        out.push('\n');
        for s in &self.samples {
            let mut row: Vec<String> = COLUMNS
                .iter()
                .map(|(h, series)| match (series, *h) {
                    (Some(v), _) => format!("{}", v.value(s)),
                    (None, "frame") => s.frame.to_string(),
                    (None, _) => format!("{}", s.time),
                })
                .collect();
            for pass in &self.passes {
                row.push(
                    s.passes
                        .iter()
                        .find(|(p, _)| p == pass)
                        .map(|(_, ms)| format!("{ms}"))
                        .unwrap_or_default(),
                );
            }
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }

    /// Writes the CSV atomically as the first free `plots_NNNN.csv` in `dir`.
    pub fn save_csv(&self, dir: &Path) -> Result<PathBuf, String> {
        let file = (1..100_000)
            .map(|n| dir.join(format!("plots_{n:04}.csv")))
            .find(|p| !p.exists())
            .ok_or_else(|| format!("{}: no free plots_NNNN.csv name", dir.display()))?;
        crate::output::create_dir(dir).map_err(|e| e.to_string())?;
        crate::output::write_atomic(&file, self.to_csv().as_bytes())
            .map_err(|e| format!("writing {}: {e}", file.display()))?;
        Ok(file)
    }
}

/// A pass name as a CSV column: lower case, runs of anything else than letters and digits as
/// one `_` (no commas or quotes to escape).
fn column_name(pass: &str) -> String {
    let mut out = String::new();
    for c in pass.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    out.trim_matches('_').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(frame: u64, passes: Vec<(&'static str, f64)>) -> Sample {
        Sample {
            frame,
            time: frame as f32 / 30.0,
            dt: 0.002,
            iterations: 3 + frame as u32,
            avg_density_error: 0.005,
            max_density_error: 0.02,
            steps_per_s: 100.0,
            frame_ms: 16.5,
            passes,
        }
    }

    #[test]
    fn the_ring_buffer_keeps_the_newest_samples() {
        let mut h = History::new(3);
        for f in 0..5 {
            h.push(sample(f, vec![]));
        }
        assert_eq!(h.len(), 3);
        let frames: Vec<u64> = h.samples().map(|s| s.frame).collect();
        assert_eq!(frames, vec![2, 3, 4]);
        assert_eq!(
            h.points(Series::Iterations, Axis::Frame),
            vec![[2.0, 5.0], [3.0, 6.0], [4.0, 7.0]]
        );
    }

    #[test]
    fn csv_has_a_header_with_units_and_a_row_per_sample() {
        let mut h = History::new(10);
        h.push(sample(0, vec![("sph: neighbours", 1.5)]));
        h.push(sample(
            1,
            vec![("sph: neighbours", 1.25), ("ray cast", 4.0)],
        ));
        let csv = h.to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3, "{csv}");
        assert_eq!(
            lines[0],
            "frame,time_s,dt_ms,pcisph_iterations,avg_density_error_percent,\
             max_density_error_percent,steps_per_s,frame_ms,gpu_sph_neighbours_ms,gpu_ray_cast_ms"
        );
        let row: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(row.len(), 10);
        assert_eq!(row[0], "0");
        assert_eq!(row[2], "2", "dt in ms");
        assert_eq!(row[3], "3");
        assert_eq!(row[4], "0.5", "density error in %");
        assert_eq!(row[8], "1.5");
        assert_eq!(row[9], "", "no ray cast time in the first frame");
        let row: Vec<&str> = lines[2].split(',').collect();
        assert_eq!((row[0], row[8], row[9]), ("1", "1.25", "4"));
        assert!(row[1].starts_with("0.0333"), "{}", row[1]);
    }

    #[test]
    fn csv_is_saved_under_a_free_name() {
        let dir = tempfile::tempdir().unwrap();
        let mut h = History::new(4);
        h.push(sample(0, vec![]));
        let a = h.save_csv(&dir.path().join("caps")).unwrap();
        let b = h.save_csv(&dir.path().join("caps")).unwrap();
        assert_eq!(a.file_name().unwrap(), "plots_0001.csv");
        assert_eq!(b.file_name().unwrap(), "plots_0002.csv");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), h.to_csv());
    }
}
