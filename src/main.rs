use std::process::ExitCode;

use clap::{CommandFactory, Parser};

use sphlux::cli::{Bench, Cli, Command, CompareArgs, Mode};
use sphlux::gpu::{GpuContext, GpuOptions};
use sphlux::{app, assets, bench, exit, headless, scene, settings};

fn main() -> ExitCode {
    // Usage errors exit 2, --help and --version 0 (clap's own codes).
    let cli = Cli::parse();
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(cli.log_filter()))
        .format_timestamp(None)
        .init();
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(exit::code_of(&e))
        }
    }
}

/// Runs the command; the exit code of a run that did not fail.
fn run(cli: Cli) -> anyhow::Result<u8> {
    let gpu = GpuOptions {
        adapter_name: cli.adapter.clone(),
    };
    match &cli.command {
        Some(Command::Bench { what }) => return run_bench(what, &gpu).map(|()| exit::SUCCESS),
        Some(Command::Completions { shell }) => {
            clap_complete::generate(
                *shell,
                &mut Cli::command(),
                "sphlux",
                &mut std::io::stdout(),
            );
            return Ok(exit::SUCCESS);
        }
        Some(Command::Man) => {
            clap_mangen::Man::new(Cli::command()).render(&mut std::io::stdout())?;
            return Ok(exit::SUCCESS);
        }
        Some(Command::Compare(args)) => return compare(args),
        None => {}
    }
    if cli.list_scenes {
        let scenes = scene::list_builtin();
        let width = scenes.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
        for (name, description) in scenes {
            println!("{name:width$}  {description}");
        }
        return Ok(exit::SUCCESS);
    }
    if let Some(name) = &cli.print_scene {
        let asset = assets::find(assets::SCENES, name).ok_or_else(|| {
            settings::SettingsError::UnknownScene {
                name: name.clone(),
                available: scene::list_builtin().into_iter().map(|(n, _)| n).collect(),
            }
        })?;
        print!("{}", asset.text);
        return Ok(exit::SUCCESS);
    }
    if cli.list_adapters {
        list_adapters(&gpu)?;
        return Ok(exit::SUCCESS);
    }
    let mode = match cli.mode() {
        Ok(m) => m,
        // A usage error, shown as clap shows its own (exit 2).
        Err(why) => Cli::command()
            .error(clap::error::ErrorKind::ArgumentConflict, why)
            .exit(),
    };
    if let Some(p) = &cli.camera_path {
        if p.is_dir() {
            anyhow::bail!(
                "--camera-path {}: is a directory, not a camera path file",
                p.display()
            );
        }
        if !p.exists() {
            anyhow::bail!("--camera-path {}: no such file", p.display());
        }
    }
    let name = cli.scene_name().unwrap_or(assets::DEFAULT_SCENE);
    let mut loaded = scene::load(name)?;
    let mut overrides = cli.setting_overrides();
    overrides.extend(cli.set.iter().cloned());
    loaded.settings = settings::apply_overrides(loaded.settings, &overrides)?;
    // Resolve the camera path before anything is written, so a bad one leaves no frames.
    let path = loaded.camera_path()?;
    if let Some(v) = &cli.video {
        if v.extension().and_then(|e| e.to_str()) != Some("mp4") {
            anyhow::bail!("--video {}: the file needs the extension .mp4", v.display());
        }
        // Kept typed: a missing or broken ffmpeg is an encoder failure (exit 5).
        if let Err(e) = sphlux::video::check_ffmpeg() {
            return Err(anyhow::Error::new(e).context(format!("--video {}", v.display())));
        }
    }
    match &mode {
        Mode::WindowIfDisplay => match app::display_available() {
            Ok(event_loop) => {
                let options = app::WindowOptions {
                    screenshot_after: cli.screenshot_after,
                    screenshot_file: cli.screenshot.clone(),
                    exit_after_screenshot: cli.exit,
                };
                app::run_window(event_loop, loaded, path, gpu, options)?;
                return Ok(exit::SUCCESS);
            }
            Err(why) => {
                if let Some(flag) = cli.window_only_flags().first() {
                    anyhow::bail!("{flag} needs a window, and there is no display ({why}); run under `xvfb-run -a` or leave {flag} out to render headless");
                }
                log::info!(
                    "no display ({why}): rendering headless to {}",
                    loaded.settings.output.dir
                );
            }
        },
        Mode::ImpliedHeadless(flags) => {
            let verb = if flags.len() == 1 { "implies" } else { "imply" };
            log::info!(
                "{} {verb} --headless: rendering to {}",
                flags.join(", "),
                loaded.settings.output.dir
            );
        }
        Mode::Headless => {}
    }
    let extras = headless::HeadlessExtras {
        ui: cli.ui,
        video: cli.video.clone(),
        overwrite: cli.overwrite,
    };
    let report = headless::run_with(&loaded, &path, &gpu, &extras)?;
    log::info!(
        "wrote {} frame{} of \"{}\" ({} particles, {}x{}) to {} in {:.1} s",
        report.frames.len(),
        if report.frames.len() == 1 { "" } else { "s" },
        report.scene,
        report.particles,
        report.width,
        report.height,
        loaded.settings.output.dir,
        report.total_s
    );
    Ok(exit::SUCCESS)
}

fn run_bench(what: &Bench, gpu: &GpuOptions) -> anyhow::Result<()> {
    match what {
        Bench::Sph(b) => {
            let mut opts = bench::SphBenchOptions {
                steps: b.steps,
                dt_max: b.dt_max,
                overrides: b.set.clone(),
                ..Default::default()
            };
            if !b.particles.is_empty() {
                opts.particles = b.particles.clone();
            }
            let report = bench::run_sph(gpu, &opts, !b.json)?;
            if b.json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", bench::format_report(&report));
            }
        }
        Bench::Raycast(b) => {
            let scene = b.scene_arg.as_ref().or(b.scene.as_ref());
            let opts = bench::RaycastBenchOptions {
                scene: scene.cloned().unwrap_or(assets::DEFAULT_SCENE.into()),
                frames: b.frames,
                size: b.size,
                overrides: b.set.clone(),
                images: b.images.clone(),
            };
            let report = bench::run_raycast(gpu, &opts, !b.json)?;
            if b.json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", bench::format_raycast_report(&report));
            }
        }
        Bench::Feathers(b) => {
            let opts = bench::feathers::FeatherBenchOptions {
                scene: b.scene.clone(),
                time: b.time,
                size: b.size,
                cpu_lines: b.cpu_lines,
                overrides: b.set.clone(),
            };
            let report = bench::feathers::run(gpu, &opts, !b.json)?;
            if b.json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", bench::feathers::format_report(&report));
            }
        }
        Bench::Air(b) => {
            let mut opts = bench::air::AirBenchOptions {
                steps: b.steps,
                ..Default::default()
            };
            if !b.sizes.is_empty() {
                opts.sizes = b.sizes.clone();
            }
            let report = bench::air::run(gpu, &opts, b.json.is_none())?;
            match &b.json {
                Some(Some(path)) => {
                    std::fs::write(path, serde_json::to_string_pretty(&report)?)
                        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
                    print!("{}", bench::air::format_report(&report));
                }
                Some(None) => println!("{}", serde_json::to_string_pretty(&report)?),
                None => print!("{}", bench::air::format_report(&report)),
            }
        }
        Bench::Evaporation(b) => {
            let mut opts = bench::evaporation::EvaporationBenchOptions {
                steps: b.steps,
                warmup_steps: b.warmup,
                overrides: b.set.clone(),
                ..Default::default()
            };
            if !b.scenes.is_empty() {
                opts.scenes = b.scenes.clone();
            }
            let report = bench::evaporation::run(gpu, &opts, b.json.is_none())?;
            let table = bench::evaporation::format_report(&report);
            match &b.json {
                Some(Some(path)) => {
                    std::fs::write(path, serde_json::to_string_pretty(&report)?)
                        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
                    print!("{table}");
                }
                Some(None) => println!("{}", serde_json::to_string_pretty(&report)?),
                None => print!("{table}"),
            }
        }
    }
    Ok(())
}

/// `--list-adapters`: one line per adapter, `*` on the one sphlux would pick.
fn list_adapters(gpu: &GpuOptions) -> anyhow::Result<()> {
    let (adapters, why_none) = GpuContext::list_adapters(gpu);
    if adapters.is_empty() {
        return Err(why_none.unwrap_or(sphlux::gpu::GpuError::NoAdapter).into());
    }
    for a in &adapters {
        let s = &a.summary;
        println!(
            "{} {}  (backend {}, type {}, driver {})",
            if a.picked { "*" } else { " " },
            s.name,
            s.backend,
            s.device_type,
            s.driver
        );
    }
    match why_none {
        None => println!("* = the adapter sphlux picks (choose another with --adapter NAME or WGPU_ADAPTER_NAME)"),
        Some(e) => println!("none is picked: {e}"),
    }
    Ok(())
}

/// `sphlux compare`: 0 within `--max-mean`, 1 over.
fn compare(args: &CompareArgs) -> anyhow::Result<u8> {
    let c = sphlux::compare::compare_files(&args.reference, &args.test, args.heatmap.as_deref())?;
    let within = c.mean <= args.max_mean;
    println!(
        "mean FLIP error {:.5} ({} --max-mean {}); {} of {} pixels ({:.2}%) over {}",
        c.mean,
        if within { "within" } else { "over" },
        args.max_mean,
        c.over_threshold,
        c.pixels,
        100.0 * c.over_threshold as f64 / c.pixels.max(1) as f64,
        sphlux::compare::PIXEL_THRESHOLD
    );
    if let Some(h) = &args.heatmap {
        println!("error map: {}", h.display());
    }
    Ok(if within { exit::SUCCESS } else { 1 })
}
