use std::process::ExitCode;

use clap::Parser;

use sphlux::cli::{BenchWhat, Cli, Command};
use sphlux::gpu::GpuOptions;
use sphlux::{app, assets, bench, headless, scene, settings};

fn main() -> ExitCode {
    env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or("info,wgpu_core=warn,wgpu_hal=warn,naga=warn"),
    )
    .format_timestamp(None)
    .init();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(exit_code(&e))
        }
    }
}

/// The exit code of a failed run: what a script can act on without reading the message.
fn exit_code(e: &anyhow::Error) -> u8 {
    use sphlux::output::FolderError;
    if headless::is_interrupted(e) {
        return sphlux::interrupt::EXIT_CODE;
    }
    match e.downcast_ref::<FolderError>() {
        // EX_TEMPFAIL: try again once the other run is done.
        Some(FolderError::Busy { .. }) => 75,
        // EX_CANTCREAT: the output would replace files that are not sphlux's.
        Some(FolderError::WouldOverwrite { .. } | FolderError::NotAFolder { .. }) => 73,
        _ => 1,
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let gpu = GpuOptions {
        adapter_name: cli.adapter.clone(),
    };
    if let Some(Command::Bench(b)) = &cli.command {
        if b.what == BenchWhat::Feathers {
            let opts = sphlux::bench::feathers::FeatherBenchOptions {
                scene: b.scene.clone(),
                time: b.time,
                size: b.size.unwrap_or((1280, 720)),
                cpu_lines: b.cpu_lines,
                overrides: b.set.clone(),
            };
            let report = sphlux::bench::feathers::run(&gpu, &opts, !b.json)?;
            if b.json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", sphlux::bench::feathers::format_report(&report));
            }
            return Ok(());
        }
        if b.what == BenchWhat::Raycast {
            let opts = bench::RaycastBenchOptions {
                scene: b.scene.clone().unwrap_or(assets::DEFAULT_SCENE.into()),
                frames: b.frames,
                size: b.size.unwrap_or((1024, 1024)),
                overrides: b.set.clone(),
                images: b.images.clone(),
            };
            let report = bench::run_raycast(&gpu, &opts, !b.json)?;
            if b.json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", bench::format_raycast_report(&report));
            }
            return Ok(());
        }
        let mut opts = bench::SphBenchOptions {
            steps: b.steps,
            dt_max: b.dt_max,
            overrides: b.set.clone(),
            ..Default::default()
        };
        if !b.particles.is_empty() {
            opts.particles = b.particles.clone();
        }
        let report = bench::run_sph(&gpu, &opts, !b.json)?;
        if b.json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", bench::format_report(&report));
        }
        return Ok(());
    }
    if cli.list_scenes {
        let scenes = scene::list_builtin();
        let width = scenes.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
        for (name, description) in scenes {
            println!("{name:width$}  {description}");
        }
        return Ok(());
    }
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
    let name = cli.scene.as_deref().unwrap_or(assets::DEFAULT_SCENE);
    let mut loaded = scene::load(name)?;
    let mut overrides = cli.setting_overrides();
    overrides.extend(cli.set.iter().cloned());
    loaded.settings = settings::apply_overrides(loaded.settings, &overrides)?;
    // Resolve the camera path before anything is written, so a bad one leaves no frames.
    let path = loaded.camera_path()?;
    if cli.exit && cli.screenshot_after.is_none() {
        anyhow::bail!("--exit closes the window after the --screenshot-after screenshot: give --screenshot-after N too");
    }
    if let Some(v) = &cli.video {
        if v.extension().and_then(|e| e.to_str()) != Some("mp4") {
            anyhow::bail!("--video {}: the file needs the extension .mp4", v.display());
        }
        if let Err(e) = sphlux::video::check_ffmpeg() {
            anyhow::bail!("--video {}: {e}", v.display());
        }
    }
    if !cli.headless {
        match app::display_available() {
            Ok(event_loop) => {
                let options = app::WindowOptions {
                    screenshot_after: cli.screenshot_after,
                    screenshot_file: cli.screenshot.clone(),
                    exit_after_screenshot: cli.exit,
                };
                return app::run_window(event_loop, loaded, path, gpu, options);
            }
            Err(why) => {
                if cli.screenshot_after.is_some() {
                    anyhow::bail!("--screenshot-after needs a window, and there is no display ({why}); run under `xvfb-run -a` or use --headless");
                }
                eprintln!(
                    "no display ({why}): rendering headless to {}",
                    loaded.settings.output.dir
                )
            }
        }
    }
    let extras = headless::HeadlessExtras {
        ui: cli.ui,
        video: cli.video.clone(),
        overwrite: cli.overwrite,
    };
    let report = headless::run_with(&loaded, &path, &gpu, &extras)?;
    eprintln!(
        "wrote {} frames of \"{}\" ({} particles, {}x{}) to {} in {:.1} s",
        report.frames.len(),
        report.scene,
        report.particles,
        report.width,
        report.height,
        loaded.settings.output.dir,
        report.total_s
    );
    Ok(())
}
