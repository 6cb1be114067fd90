//! Command line (clap derive). The completions and the man page are generated from this same
//! definition ([`Cli::command`](clap::CommandFactory::command)).

use std::path::PathBuf;

use clap::{Parser, ValueHint};

/// The exit-code table of `--help` (the same as [`crate::exit`]).
pub const EXIT_CODES: &str = "\
Exit codes:
  0    success
  2    bad input: command line, scene file, camera path, particle file, settings (--set)
  3    no usable GPU adapter or window surface, or the GPU device was lost / out of memory
  4    the simulation stopped: it blew up or ran away
  5    output or encoder failure: output folder in use or holding files sphlux did not
       write, disk full, PNG / VTK / run.json write, ffmpeg missing or failing
  130  interrupted (Ctrl+C / SIGINT, SIGTERM); run.json says how far it got
`sphlux compare` exits 1 when the images differ by more than --max-mean.";

/// The one-line reminder under `-h`.
const EXIT_CODES_SHORT: &str =
    "Exit codes: 0 ok, 2 bad input, 3 GPU, 4 simulation stopped, 5 output/encoder, 130 \
     interrupted (--help for details).";

/// The flags that only headless output uses; any of them makes the run headless.
const HEADLESS_ONLY: &str = "--out, --frames, --frame-start, --frame-end, --frame-step, \
     --output-pattern, --export, --overwrite, --ui, --video, --video-codec, --video-crf, \
     --video-yuv444";

/// sphlux: SPH fluid transport on the GPU with volume, particle and stream-feather views: a
/// window when a display is reachable, else (or with --headless) PNG frames and run.json in --out.
///
/// Window or headless: with --headless, or with a headless-only flag (--out, --frames,
/// --frame-start/-end/-step, --output-pattern, --export, --overwrite, --ui, --video*), sphlux
/// renders headless and says which flag implied it. Otherwise it opens a window when a display
/// is reachable (DISPLAY or WAYLAND_DISPLAY on Linux) and falls back to headless output when
/// none is. Window-only flags (--screenshot-after, --screenshot, --exit) together with
/// headless ones are an error.
///
/// SCENE is a built-in scene name (--list-scenes), a scene .toml file, or a run.json to replay.
/// `sphlux --print-scene tiny > my.toml` gives a scene file to start from.
#[derive(Parser, Debug, Clone, Default)]
#[command(
    name = "sphlux",
    version,
    after_help = EXIT_CODES_SHORT,
    after_long_help = EXIT_CODES,
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,

    /// Built-in scene name (see --list-scenes), scene .toml file, or a run.json to replay
    /// (default: dam_break).
    #[arg(value_name = "SCENE", help_heading = "Scene", conflicts_with = "scene",
          value_hint = ValueHint::FilePath)]
    pub scene_arg: Option<String>,

    /// The scene as a flag: the same as the positional SCENE (give one of the two).
    #[arg(long, value_name = "NAME|PATH", help_heading = "Scene",
          value_hint = ValueHint::FilePath)]
    pub scene: Option<String>,

    /// Camera path file (overrides the scene's camera).
    #[arg(long, value_name = "PATH", help_heading = "Scene", value_hint = ValueHint::FilePath)]
    pub camera_path: Option<PathBuf>,

    /// Override a setting by its dotted path, e.g. --set render.color_by=temperature.
    /// Repeatable; applied after the other flags.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE", help_heading = "Scene")]
    pub set: Vec<String>,

    /// Render the camera path to image files instead of opening a window.
    #[arg(long, help_heading = "Frames and output")]
    pub headless: bool,

    /// Output directory for frames and run.json (headless; implies --headless).
    #[arg(long, value_name = "DIR", help_heading = "Frames and output",
          value_hint = ValueHint::DirPath)]
    pub out: Option<PathBuf>,

    /// Number of frames, at least 1 (default: the camera path's duration × fps; headless).
    #[arg(long, value_name = "N", help_heading = "Frames and output",
          value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub frames: Option<u32>,

    /// First frame written (output.frame_start); earlier frames are simulated, not rendered.
    #[arg(long, value_name = "N", help_heading = "Frames and output")]
    pub frame_start: Option<u32>,

    /// Last frame written, inclusive (output.frame_end; default: the path's last frame).
    #[arg(long, value_name = "N", help_heading = "Frames and output")]
    pub frame_end: Option<u32>,

    /// Write every Nth frame from --frame-start, at least 1 (output.frame_step).
    #[arg(long, value_name = "N", help_heading = "Frames and output",
          value_parser = clap::value_parser!(u32).range(1..))]
    pub frame_step: Option<u32>,

    /// Frame file names: a run of # is the zero-padded frame index (output.pattern; default
    /// frame_#####.png).
    #[arg(long, value_name = "PATTERN", help_heading = "Frames and output")]
    pub output_pattern: Option<String>,

    /// Image size, e.g. 1280x720 (also the window's size when it is at least 640x400).
    #[arg(long, value_name = "WxH", value_parser = parse_size, help_heading = "Frames and output")]
    pub size: Option<(u32, u32)>,

    /// Frames per second of simulated and camera time.
    #[arg(long, value_name = "F", help_heading = "Frames and output")]
    pub fps: Option<f32>,

    /// Also write the particle state of every rendered frame as VTK files to this directory
    /// (headless).
    #[arg(long, value_name = "DIR", help_heading = "Frames and output",
          value_hint = ValueHint::DirPath)]
    pub export: Option<PathBuf>,

    /// Overwrite files in the output folders that no sphlux run wrote (files of an earlier
    /// sphlux run are always replaced; headless).
    #[arg(long, help_heading = "Frames and output")]
    pub overwrite: bool,

    /// Draw the window's panels into every frame (demo recordings; headless).
    #[arg(long, help_heading = "Frames and output")]
    pub ui: bool,

    /// Also encode the frames as an MP4 (needs ffmpeg on PATH; headless).
    #[arg(long, value_name = "FILE.mp4", help_heading = "Video", value_hint = ValueHint::FilePath)]
    pub video: Option<PathBuf>,

    /// Video codec (output.video.codec): libx264, libx265, or lossless (for feathers' thin
    /// colour lines).
    #[arg(long, value_name = "CODEC", help_heading = "Video",
          value_parser = ["libx264", "libx265", "lossless"])]
    pub video_codec: Option<String>,

    /// Constant rate factor, 0 (best) to 51 (output.video.crf; default 18).
    #[arg(long, value_name = "N", help_heading = "Video",
          value_parser = clap::value_parser!(u32).range(0..=51))]
    pub video_crf: Option<u32>,

    /// Full-resolution colour (yuv444) instead of yuv420 (output.video.yuv444).
    #[arg(long, help_heading = "Video")]
    pub video_yuv444: bool,

    /// Window: take a screenshot (panels included) after N drawn frames.
    #[arg(long, value_name = "N", help_heading = "Window")]
    pub screenshot_after: Option<u32>,

    /// Window: the file for the --screenshot-after screenshot (default: the next free
    /// captures/screenshot_NNNN.png).
    #[arg(long, value_name = "FILE.png", help_heading = "Window", value_hint = ValueHint::FilePath)]
    pub screenshot: Option<PathBuf>,

    /// Window: close once the --screenshot-after screenshot is written.
    #[arg(long, help_heading = "Window")]
    pub exit: bool,

    /// Use the first GPU adapter whose name contains this text (also WGPU_ADAPTER_NAME;
    /// see --list-adapters).
    #[arg(long, value_name = "NAME", help_heading = "GPU", global = true)]
    pub adapter: Option<String>,

    /// List the built-in scenes and exit.
    #[arg(long, help_heading = "Info")]
    pub list_scenes: bool,

    /// Print a built-in scene's TOML (a scene file to start from) and exit.
    #[arg(long, value_name = "NAME", help_heading = "Info")]
    pub print_scene: Option<String>,

    /// List the GPU adapters wgpu finds, marking the one sphlux would pick, and exit.
    #[arg(long, help_heading = "Info")]
    pub list_adapters: bool,

    /// Only warnings and errors in the log (RUST_LOG, when set, wins).
    #[arg(
        short,
        long,
        help_heading = "Info",
        global = true,
        conflicts_with = "verbose"
    )]
    pub quiet: bool,

    /// More log: -v debug, -vv trace (RUST_LOG, when set, wins).
    #[arg(short, long, help_heading = "Info", global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
}

#[derive(clap::Subcommand, Debug, Clone)]
pub enum Command {
    /// Measure a stage: the SPH solver, the volume ray caster, stream feathers, the air grid or
    /// the phase coupling.
    Bench {
        #[command(subcommand)]
        what: Bench,
    },
    /// Print shell completions (e.g. `sphlux completions bash > ~/.local/share/bash-completion/completions/sphlux`).
    Completions {
        #[arg(value_name = "SHELL")]
        shell: clap_complete::Shell,
    },
    /// Print the man page (roff) to stdout (e.g. `sphlux man > sphlux.1; man ./sphlux.1`).
    Man,
    /// Compare two images by their mean FLIP error (exit 0 within --max-mean, 1 over).
    ///
    /// Prints the mean FLIP error (0 = identical, 1 = as different as can be) and how many
    /// pixels differ by more than 0.1. For CI: render a screenshot, compare it with a reference.
    /// Exits 0 when the mean is at most --max-mean, 1 when over, 2 when an image cannot be read
    /// or the sizes differ.
    Compare(CompareArgs),
}

#[derive(clap::Subcommand, Debug, Clone)]
pub enum Bench {
    /// The SPH solver on dam breaks of several sizes.
    Sph(BenchSphArgs),
    /// The volume ray caster on frames of a scene (adaptive against full rate).
    Raycast(BenchRaycastArgs),
    /// Stream feathers: the rows of the thesis's Table 6.1 (GPU tracer, frame rate, CPU
    /// reference tracer).
    Feathers(BenchFeathersArgs),
    /// The air grid of ch. 4: ms per air step by phase beside the SPH step of the same scene
    /// (Table 4.1), and the pressure solve's CG iterations with and without the multigrid
    /// preconditioner.
    Air(BenchAirArgs),
    /// The phase coupling of ch. 4: Table 4.1's columns (SPH, grid, neighbour search, heat,
    /// evaporation, time step) per scene beside the thesis's, and the coupling's share of the
    /// SPH step.
    Evaporation(BenchEvaporationArgs),
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchEvaporationArgs {
    /// Scene names or files, e.g. --scenes evaporating_drop,cold_glass (default: the ch. 4
    /// scenes evaporating_drop, steamed_mirror, mirror_condensation, cold_glass).
    #[arg(long, value_delimiter = ',', num_args = 1.., value_name = "NAME|PATH",
          value_hint = ValueHint::FilePath)]
    pub scenes: Vec<String>,
    /// Steps measured per scene (the medians are over these).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub steps: u32,
    /// Whole coupled steps before measuring.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=100_000))]
    pub warmup: u32,
    /// Print the report as JSON, to FILE when given.
    #[arg(long, num_args = 0..=1, value_name = "FILE", value_hint = ValueHint::FilePath)]
    pub json: Option<Option<PathBuf>>,
    /// Settings overrides for every scene, as with the main command.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchAirArgs {
    /// Air cells per axis of the plume scene and the solve's box, e.g. --sizes 32,64 (at
    /// least 4: the scene's plate, puddle and inlet need the room).
    #[arg(long, value_delimiter = ',', num_args = 1.., value_name = "N",
          value_parser = clap::value_parser!(u32).range(4..=256))]
    pub sizes: Vec<u32>,
    /// Steps measured per size (the medians are over these), and solves per preconditioner.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub steps: u32,
    /// Print the report as JSON, to FILE when given.
    #[arg(long, num_args = 0..=1, value_name = "FILE", value_hint = ValueHint::FilePath)]
    pub json: Option<Option<PathBuf>>,
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchSphArgs {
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
    /// Settings overrides for the benchmark scene, as with the main command.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchRaycastArgs {
    /// Scene name or file (default: the default scene).
    #[arg(value_name = "SCENE", conflicts_with = "scene", value_hint = ValueHint::FilePath)]
    pub scene_arg: Option<String>,
    /// The scene as a flag: the same as the positional SCENE.
    #[arg(long, value_name = "NAME|PATH", value_hint = ValueHint::FilePath)]
    pub scene: Option<String>,
    /// Frames rendered.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    pub frames: u32,
    /// Image size.
    #[arg(long, value_name = "WxH", value_parser = parse_size, default_value = "1024x1024")]
    pub size: (u32, u32),
    /// Also write every frame, its error heat map and its cell classes to DIR.
    #[arg(long, value_name = "DIR", value_hint = ValueHint::DirPath)]
    pub images: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Settings overrides for the benchmark scene, as with the main command.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
}

#[derive(clap::Args, Debug, Clone)]
pub struct BenchFeathersArgs {
    /// Only the Table 6.1 rows of this built-in scene (default: every row).
    #[arg(long, value_name = "NAME")]
    pub scene: Option<String>,
    /// Simulated time before tracing, in seconds.
    #[arg(long, default_value_t = 0.3, value_parser = non_negative_seconds)]
    pub time: f32,
    /// Image size.
    #[arg(long, value_name = "WxH", value_parser = parse_size, default_value = "1280x720")]
    pub size: (u32, u32),
    /// Lines the CPU reference tracer traces per row (scaled to all seeds).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub cpu_lines: u32,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Settings overrides for the benchmark scene, as with the main command.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
}

#[derive(clap::Args, Debug, Clone)]
pub struct CompareArgs {
    /// The reference image (PNG).
    #[arg(value_name = "REF.png", value_hint = ValueHint::FilePath)]
    pub reference: PathBuf,
    /// The image to check against it.
    #[arg(value_name = "TEST.png", value_hint = ValueHint::FilePath)]
    pub test: PathBuf,
    /// The largest mean FLIP error that passes.
    #[arg(long, value_name = "F", default_value_t = 0.05, value_parser = unit_interval)]
    pub max_mean: f32,
    /// Also write the FLIP error map (magma colours) to this PNG.
    #[arg(long, value_name = "OUT.png", value_hint = ValueHint::FilePath)]
    pub heatmap: Option<PathBuf>,
}

/// A number in [0, 1].
fn unit_interval(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        Ok(_) => Err(format!("{s}: must lie in [0, 1]")),
        Err(_) => Err(format!("\"{s}\" is not a number")),
    }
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

/// Window or headless, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Mode {
    /// A window when a display is reachable, else headless.
    WindowIfDisplay,
    /// `--headless`.
    Headless,
    /// Headless because of these headless-only flags.
    ImpliedHeadless(Vec<&'static str>),
}

impl Cli {
    /// The scene to load: the positional SCENE or `--scene` (clap refuses both).
    pub fn scene_name(&self) -> Option<&str> {
        self.scene_arg.as_deref().or(self.scene.as_deref())
    }

    /// The headless-only flags given (see [`HEADLESS_ONLY`]).
    pub fn headless_only_flags(&self) -> Vec<&'static str> {
        let given = [
            ("--out", self.out.is_some()),
            ("--frames", self.frames.is_some()),
            ("--frame-start", self.frame_start.is_some()),
            ("--frame-end", self.frame_end.is_some()),
            ("--frame-step", self.frame_step.is_some()),
            ("--output-pattern", self.output_pattern.is_some()),
            ("--export", self.export.is_some()),
            ("--overwrite", self.overwrite),
            ("--ui", self.ui),
            ("--video", self.video.is_some()),
            ("--video-codec", self.video_codec.is_some()),
            ("--video-crf", self.video_crf.is_some()),
            ("--video-yuv444", self.video_yuv444),
        ];
        given.into_iter().filter(|g| g.1).map(|g| g.0).collect()
    }

    /// The window-only flags given.
    pub fn window_only_flags(&self) -> Vec<&'static str> {
        let given = [
            ("--screenshot-after", self.screenshot_after.is_some()),
            ("--screenshot", self.screenshot.is_some()),
            ("--exit", self.exit),
        ];
        given.into_iter().filter(|g| g.1).map(|g| g.0).collect()
    }

    /// Window or headless, or why the flags cannot go together (a usage error: exit 2).
    pub fn mode(&self) -> Result<Mode, String> {
        let headless = self.headless_only_flags();
        let window = self.window_only_flags();
        if let Some(w) = window.first() {
            if self.headless {
                return Err(format!(
                    "{w} needs the window, but --headless renders without one: give one or the \
                     other"
                ));
            }
            if let Some(h) = headless.first() {
                return Err(format!(
                    "{w} needs the window, but {h} renders headless (headless-only flags: \
                     {HEADLESS_ONLY}): give one or the other"
                ));
            }
        }
        if self.exit && self.screenshot_after.is_none() {
            return Err(
                "--exit closes the window after the --screenshot-after screenshot: \
                        give --screenshot-after N too"
                    .into(),
            );
        }
        Ok(if self.headless {
            Mode::Headless
        } else if !headless.is_empty() {
            Mode::ImpliedHeadless(headless)
        } else {
            Mode::WindowIfDisplay
        })
    }

    /// The flags that stand for settings, as `--set` assignments (applied before `--set`).
    pub fn setting_overrides(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(n) = self.frames {
            out.push(format!("output.frames={n}"));
        }
        if let Some(n) = self.frame_start {
            out.push(format!("output.frame_start={n}"));
        }
        if let Some(n) = self.frame_end {
            out.push(format!("output.frame_end={n}"));
        }
        if let Some(n) = self.frame_step {
            out.push(format!("output.frame_step={n}"));
        }
        if let Some(p) = &self.output_pattern {
            out.push(format!("output.pattern={}", toml_string(p)));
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
        if let Some(c) = &self.video_codec {
            out.push(format!("output.video.codec={}", toml_string(c)));
        }
        if let Some(n) = self.video_crf {
            out.push(format!("output.video.crf={n}"));
        }
        if self.video_yuv444 {
            out.push("output.video.yuv444=true".into());
        }
        if let Some(p) = &self.camera_path {
            // Relative to the working directory, whatever the scene's directory.
            let p = std::fs::canonicalize(p).unwrap_or_else(|_| p.clone());
            out.push(format!("camera.file={}", toml_string(&p.to_string_lossy())));
        }
        out
    }

    /// The log filter for `-q` / `-v` (RUST_LOG, when set, replaces it).
    pub fn log_filter(&self) -> &'static str {
        match (self.quiet, self.verbose) {
            (true, _) => "warn",
            (false, 0) => "info,wgpu_core=warn,wgpu_hal=warn,naga=warn",
            (false, 1) => "debug,wgpu_core=warn,wgpu_hal=warn,naga=warn",
            _ => "trace",
        }
    }
}

/// A TOML string literal.
fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("sphlux").chain(args.iter().copied()))
    }

    #[test]
    fn bench_air_takes_sizes_steps_and_an_optional_json_file() {
        let Some(Command::Bench {
            what: Bench::Air(a),
        }) = parse(&["bench", "air", "--sizes", "32,64", "--steps", "2", "--json"])
            .unwrap()
            .command
        else {
            panic!("bench air")
        };
        assert_eq!((a.sizes, a.steps, a.json), (vec![32, 64], 2, Some(None)));
        let Some(Command::Bench {
            what: Bench::Air(a),
        }) = parse(&["bench", "air", "--json", "out.json"])
            .unwrap()
            .command
        else {
            panic!("bench air")
        };
        assert_eq!(a.json, Some(Some(PathBuf::from("out.json"))));
        assert!(parse(&["bench", "air", "--sizes", "0"]).is_err());
        assert!(parse(&["bench", "air", "--sizes", "3"]).is_err());
    }

    #[test]
    fn bench_evaporation_takes_scenes_steps_warmup_overrides_and_an_optional_json_file() {
        let Some(Command::Bench {
            what: Bench::Evaporation(a),
        }) = parse(&[
            "bench",
            "evaporation",
            "--scenes",
            "evaporating_drop,tests/data/x.toml",
            "--steps",
            "2",
            "--warmup",
            "0",
            "--set",
            "phase.enabled=true",
            "--json",
        ])
        .unwrap()
        .command
        else {
            panic!("bench evaporation")
        };
        assert_eq!(a.scenes, ["evaporating_drop", "tests/data/x.toml"]);
        assert_eq!((a.steps, a.warmup, a.json), (2, 0, Some(None)));
        assert_eq!(a.set, ["phase.enabled=true"]);
        let Some(Command::Bench {
            what: Bench::Evaporation(a),
        }) = parse(&["bench", "evaporation", "--json", "out.json"])
            .unwrap()
            .command
        else {
            panic!("bench evaporation")
        };
        assert!(a.scenes.is_empty());
        assert_eq!((a.steps, a.warmup), (3, 3));
        assert_eq!(a.json, Some(Some(PathBuf::from("out.json"))));
        assert!(parse(&["bench", "evaporation", "--steps", "0"]).is_err());
    }

    #[test]
    fn the_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn a_positional_scene_or_the_flag_but_not_both() {
        assert_eq!(parse(&["tiny"]).unwrap().scene_name(), Some("tiny"));
        assert_eq!(
            parse(&["--scene", "tiny"]).unwrap().scene_name(),
            Some("tiny")
        );
        let e = parse(&["tiny", "--scene", "dye_drop"]).unwrap_err();
        assert_eq!(e.kind(), clap::error::ErrorKind::ArgumentConflict);
        let text = e.to_string();
        assert!(
            text.contains("[SCENE]") && text.contains("--scene"),
            "{text}"
        );
        // A subcommand's name is the subcommand, not a scene.
        assert!(matches!(
            parse(&["bench", "sph"]).unwrap().command,
            Some(Command::Bench {
                what: Bench::Sph(_)
            })
        ));
    }

    #[test]
    fn headless_only_flags_imply_headless_and_refuse_window_ones() {
        assert_eq!(parse(&[]).unwrap().mode(), Ok(Mode::WindowIfDisplay));
        assert_eq!(
            parse(&["--headless", "--out", "o"]).unwrap().mode(),
            Ok(Mode::Headless)
        );
        assert_eq!(
            parse(&["--video", "v.mp4", "--frame-start", "3"])
                .unwrap()
                .mode(),
            Ok(Mode::ImpliedHeadless(vec!["--frame-start", "--video"]))
        );
        let e = parse(&["--out", "o", "--screenshot-after", "3"])
            .unwrap()
            .mode()
            .unwrap_err();
        assert!(
            e.contains("--out") && e.contains("--screenshot-after"),
            "{e}"
        );
        let e = parse(&["--headless", "--screenshot", "s.png"])
            .unwrap()
            .mode()
            .unwrap_err();
        assert!(
            e.contains("--headless") && e.contains("--screenshot"),
            "{e}"
        );
    }

    #[test]
    fn flags_map_to_settings_overrides() {
        let cli = parse(&[
            "--frame-start",
            "2",
            "--frame-end",
            "9",
            "--frame-step",
            "3",
            "--output-pattern",
            "shot_#####.png",
            "--video-codec",
            "lossless",
            "--video-crf",
            "0",
            "--video-yuv444",
        ])
        .unwrap();
        assert_eq!(
            cli.setting_overrides(),
            [
                "output.frame_start=2",
                "output.frame_end=9",
                "output.frame_step=3",
                "output.pattern=\"shot_#####.png\"",
                "output.video.codec=\"lossless\"",
                "output.video.crf=0",
                "output.video.yuv444=true",
            ]
        );
        assert!(parse(&["--frame-step", "0"]).is_err());
        assert!(parse(&["--video-crf", "52"]).is_err());
        assert!(parse(&["--video-codec", "vp9"]).is_err());
    }

    #[test]
    fn quiet_and_verbose_set_the_log_level() {
        assert_eq!(parse(&["-q"]).unwrap().log_filter(), "warn");
        assert!(parse(&["-v"]).unwrap().log_filter().starts_with("debug"));
        assert_eq!(parse(&["-vv"]).unwrap().log_filter(), "trace");
        assert!(parse(&["-q", "-v"]).is_err());
        // Global: after a subcommand too.
        assert_eq!(parse(&["bench", "sph", "-q"]).unwrap().log_filter(), "warn");
    }
}
