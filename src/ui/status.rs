//! What the panels show about a run: filled by the runtime (window and headless `--ui`), read
//! by the panels.

/// The simulation as of the last state read back.
#[derive(Clone, Debug, Default)]
pub struct SimStatus {
    pub time: f32,
    pub dt: f32,
    pub steps: u32,
    /// PCISPH iterations of the last step.
    pub iterations: u32,
    pub avg_density_error: f32,
    pub max_density_error: f32,
    /// Solver steps per wall-clock second (smoothed).
    pub steps_per_s: f32,
    /// The run blew up (paused until reset).
    pub failure: Option<String>,
}

/// The current frame against full rate (the Statistics panel's "measure").
#[derive(Clone, Debug)]
pub struct Measurement {
    pub error_tolerance: f32,
    pub adaptive_ms: f64,
    pub full_ms: f64,
    pub speedup: f64,
    /// Samples taken relative to full rate.
    pub samples_ratio: f64,
    /// Particle reads relative to full rate.
    pub reads_ratio: f64,
    /// Largest and mean colour difference to the full-rate frame (linear, 0..1).
    pub max_error: f32,
    pub mean_error: f32,
    pub non_empty_cells: u32,
    /// Share of non-empty cells per sampling class.
    pub class_share: Vec<(String, f32)>,
}
