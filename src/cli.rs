//! Command line (clap derive).

use std::path::PathBuf;

use clap::Parser;

/// sphlux: SPH fluid transport on the GPU with live volume, particle and flow visualisation.
///
/// Without --headless, sphlux opens a window when a display is reachable; otherwise it says so
/// and renders the scene's camera path headlessly to --out.
#[derive(Parser, Debug, Clone, Default)]
#[command(version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,

    /// Render the camera path to image files instead of opening a window.
    #[arg(long)]
    pub headless: bool,

    /// Built-in scene name (see --list-scenes) or path to a scene file.
    #[arg(long, value_name = "NAME|PATH")]
    pub scene: Option<String>,

    /// Camera path file (overrides the scene's camera).
    #[arg(long, value_name = "PATH")]
    pub camera_path: Option<PathBuf>,

    /// Number of frames to render, at least 1 (default: the camera path's duration × fps).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub frames: Option<u32>,

    /// Image size, e.g. 1280x720.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,

    /// Frames per second of simulated and camera time.
    #[arg(long, value_name = "F")]
    pub fps: Option<f32>,

    /// Output directory for frames and run.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,

    /// Overwrite files in the output folders that no sphlux run wrote (files of an earlier
    /// sphlux run are always replaced).
    #[arg(long)]
    pub overwrite: bool,

    /// Override a setting by its dotted path, e.g. --set render.color_by=temperature.
    /// Repeatable; applied after the other flags.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,

    /// Also write the particle state of every rendered frame as VTK files to this directory.
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,

    /// List the built-in scenes and exit.
    #[arg(long)]
    pub list_scenes: bool,

    /// Window: take a screenshot (panels included) after N drawn frames.
    #[arg(long, value_name = "N")]
    pub screenshot_after: Option<u32>,

    /// Window: the file for the --screenshot-after screenshot (default: the next free
    /// captures/screenshot_NNNN.png).
    #[arg(long, value_name = "FILE.png")]
    pub screenshot: Option<PathBuf>,

    /// Window: close once the --screenshot-after screenshot is written.
    #[arg(long)]
    pub exit: bool,

    /// Headless: draw the window's panels into every frame (demo recordings).
    #[arg(long)]
    pub ui: bool,

    /// Headless: also encode the frames as an MP4 (needs ffmpeg on PATH).
    #[arg(long, value_name = "FILE.mp4")]
    pub video: Option<PathBuf>,

    /// Use the first GPU adapter whose name contains this text (also WGPU_ADAPTER_NAME).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
}

#[derive(clap::Subcommand, Debug, Clone)]
pub enum Command {
    /// Measure a stage: `sphlux bench sph [--particles N ...] [--json]`, `sphlux bench raycast
    /// [--scene S] [--frames N] [--size WxH] [--json]`, `sphlux bench feathers [--scene S]
    /// [--time T] [--size WxH] [--json]`.
    Bench(BenchArgs),
}

#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchWhat {
    /// The SPH solver on dam breaks of several sizes.
    Sph,
    /// The volume ray caster on frames of a scene.
    Raycast,
    /// Stream feathers: the rows of the thesis's Table 6.1 (GPU tracer, frame rate, CPU
    /// reference tracer).
    Feathers,
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchArgs {
    pub what: BenchWhat,
    /// Fluid particle counts (approximate), e.g. --particles 10000 50000 100000.
    #[arg(long, num_args = 1.., value_name = "N",
          value_parser = clap::value_parser!(u32).range(1..=100_000_000))]
    pub particles: Vec<u32>,
    /// Steps measured per size.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub steps: u32,
    /// Largest time step in seconds.
    #[arg(long, default_value_t = 0.005, value_parser = positive_seconds)]
    pub dt_max: f32,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// raycast: scene name or file (default: the default scene).
    #[arg(long, value_name = "NAME|PATH")]
    pub scene: Option<String>,
    /// raycast: frames rendered.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub frames: u32,
    /// Image size (raycast default 1024x1024, feathers 1280x720).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// raycast: also write every frame, its error heat map and its cell classes to DIR.
    #[arg(long, value_name = "DIR")]
    pub images: Option<std::path::PathBuf>,
    /// feathers: simulated time before tracing, in seconds.
    #[arg(long, default_value_t = 0.3, value_parser = non_negative_seconds)]
    pub time: f32,
    /// feathers: lines the CPU reference tracer traces per row (scaled to all seeds).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub cpu_lines: u32,
    /// Settings overrides for the benchmark scene, as with the main command.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
}

/// A time in seconds, finite and above 0.
fn positive_seconds(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1.0 => Ok(v),
        Ok(_) => Err(format!("{s}: must lie in (0, 1] seconds")),
        Err(_) => Err(format!("\"{s}\" is not a number of seconds")),
    }
}

/// A time in seconds, finite and at least 0.
fn non_negative_seconds(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && (0.0..=3600.0).contains(&v) => Ok(v),
        Ok(_) => Err(format!("{s}: must lie in [0, 3600] seconds")),
        Err(_) => Err(format!("\"{s}\" is not a number of seconds")),
    }
}

/// `WxH`, each side in 8..=8192 pixels (the image sizes the renderer supports).
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let shape = || format!("\"{s}\" is not WIDTHxHEIGHT, e.g. 1280x720");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(shape)?;
    let p = |v: &str| v.trim().parse::<u32>().map_err(|_| shape());
    let (w, h) = (p(w)?, p(h)?);
    if !(8..=8192).contains(&w) || !(8..=8192).contains(&h) {
        return Err(format!(
            "{w}x{h}: width and height must each lie in 8..=8192 pixels"
        ));
    }
    Ok((w, h))
}

impl Cli {
    /// The flags that stand for settings, as `--set` assignments (applied before `--set`).
    pub fn setting_overrides(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(n) = self.frames {
            out.push(format!("output.frames={n}"));
        }
        if let Some((w, h)) = self.size {
            out.push(format!("output.width={w}"));
            out.push(format!("output.height={h}"));
        }
        if let Some(f) = self.fps {
            out.push(format!("output.fps={f}"));
        }
        if let Some(dir) = &self.out {
            out.push(format!(
                "output.dir={}",
                toml_string(&dir.to_string_lossy())
            ));
        }
        if let Some(dir) = &self.export {
            out.push(format!(
                "output.export_dir={}",
                toml_string(&dir.to_string_lossy())
            ));
        }
        if let Some(p) = &self.camera_path {
            // Relative to the working directory, whatever the scene's directory.
            let p = std::fs::canonicalize(p).unwrap_or_else(|_| p.clone());
            out.push(format!("camera.file={}", toml_string(&p.to_string_lossy())));
        }
        out
    }
}

/// A TOML string literal.
fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}
