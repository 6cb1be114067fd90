//! The window's machinery without a window: settings edits reach the solver and the renderer,
//! "Save scene" replays to the same image headless, and the panels edit the settings tree.

#[allow(dead_code)]
mod common;

use egui_kittest::kittest::Queryable;
use sphlux::app::replay;
use sphlux::camera::{Camera, OrbitController};
use sphlux::gpu::{GpuContext, GpuOptions};
use sphlux::render::OFFSCREEN_FORMAT;
use sphlux::runtime::measure::against_full_rate;
use sphlux::runtime::{Runtime, SyncOutcome};
use sphlux::settings::{RenderMode, Settings};
use sphlux::ui::panel::{self, Action, PanelInfo, PanelState};

fn gpu() -> GpuContext {
    GpuContext::new_headless(&GpuOptions::default())
        .expect("a GPU adapter (on machines without a GPU: apt-get install mesa-vulkan-drivers)")
}

fn tiny() -> sphlux::scene::LoadedScene {
    sphlux::scene::load("tiny").expect("the built-in tiny scene")
}

fn mean_velocity(live: &Runtime, ctx: &GpuContext) -> glam::Vec3 {
    let snap = live.solver().unwrap().snapshot(ctx).unwrap();
    let n = snap.velocity.len() as f32;
    snap.velocity
        .iter()
        .map(|v| v.truncate())
        .sum::<glam::Vec3>()
        / n
}

/// Gravity and viscosity edited on a running solver: the free-falling fluid's mean velocity
/// follows the new gravity (internal SPH forces are pairwise and cancel: v̄ = g t), and the
/// state equals that of a solver built with the edited settings.
#[test]
fn live_edits_reach_the_solver() {
    let ctx = gpu();
    let base = tiny().settings;
    let mut edited = base.clone();
    edited.simulation.gravity = [2.0, -3.0, 0.5];
    edited.materials[0].viscosity *= 10.0;
    edited.materials[0].surface_tension *= 0.5;
    let t = 0.05;

    let mut live = Runtime::new(&ctx, &base, OFFSCREEN_FORMAT).unwrap();
    assert_eq!(live.sync(&ctx, &base).unwrap(), SyncOutcome::Unchanged);
    assert_eq!(live.sync(&ctx, &edited).unwrap(), SyncOutcome::Updated);
    live.source
        .solver_mut()
        .unwrap()
        .advance_to(&ctx, t)
        .unwrap();
    let v = mean_velocity(&live, &ctx);
    let expected = glam::Vec3::from(edited.simulation.gravity) * t;
    assert!(
        (v - expected).abs().max_element() < 2e-3,
        "mean velocity {v} after {t} s under the edited gravity, expected g t = {expected}"
    );

    let mut fresh = Runtime::new(&ctx, &edited, OFFSCREEN_FORMAT).unwrap();
    fresh
        .source
        .solver_mut()
        .unwrap()
        .advance_to(&ctx, t)
        .unwrap();
    let a = live.solver().unwrap().snapshot(&ctx).unwrap();
    let b = fresh.solver().unwrap().snapshot(&ctx).unwrap();
    let max_dx = a
        .position
        .iter()
        .zip(&b.position)
        .map(|(p, q)| (p.truncate() - q.truncate()).abs().max_element())
        .fold(0.0f32, f32::max);
    assert!(
        max_dx < 1e-6,
        "edited solver and a solver built with the edits differ by {max_dx} m"
    );

    // Particles, spacing or boundaries need a new solver: the scene starts again.
    let mut coarser = edited.clone();
    coarser.simulation.particle_spacing = 0.03;
    assert_eq!(live.sync(&ctx, &coarser).unwrap(), SyncOutcome::Rebuilt);
    assert_eq!(live.time(), 0.0);
    assert_eq!(
        live.particle_count(),
        64,
        "4×4×4 particles at 3 cm in a 12 cm box"
    );
    // An invalid edit is refused with the field named, and the scene keeps running.
    let mut bad = coarser.clone();
    bad.render.volume.bundle = 5;
    bad.simulation.gravity = [0.0, -1.0, 0.0];
    let err = live.sync(&ctx, &bad);
    assert!(
        format!("{:#}", err.unwrap_err()).contains("render.volume.bundle"),
        "the error names the field"
    );
}

/// A rendering edit made in the window gives the frame that `--set` gives headless.
#[test]
fn rendering_edits_reach_the_renderer() {
    let ctx = gpu();
    let mut scene = tiny();
    scene.settings.simulation.enabled = false;
    let path = scene.camera_path().unwrap();
    let camera = path.camera_at(0.0);
    let size = (64, 64);
    let mut live = Runtime::new(&ctx, &scene.settings, OFFSCREEN_FORMAT).unwrap();
    let before = live
        .render_image(&ctx, &camera, &scene.settings, size)
        .unwrap();

    let mut edited = scene.settings.clone();
    edited.render.colormap = "coolwarm".into();
    edited.render.particle_scale = 1.5;
    assert_eq!(live.sync(&ctx, &edited).unwrap(), SyncOutcome::Unchanged);
    let after = live.render_image(&ctx, &camera, &edited, size).unwrap();
    assert_ne!(
        before, after,
        "the colour map and particle size change the frame"
    );

    let dir = tempfile::tempdir().unwrap();
    let mut replayed = scene.clone();
    replayed.settings = sphlux::settings::apply_overrides(
        scene.settings.clone(),
        &[
            "render.colormap=\"coolwarm\"".into(),
            "render.particle_scale=1.5".into(),
            "output.frames=1".into(),
            "output.width=64".into(),
            "output.height=64".into(),
            format!("output.dir={:?}", dir.path().to_string_lossy()),
        ],
    )
    .unwrap();
    sphlux::headless::run(&replayed, &path, &GpuOptions::default()).unwrap();
    let headless = image::open(dir.path().join("frame_00000.png"))
        .unwrap()
        .to_rgba8();
    assert_eq!(
        after, headless,
        "window edit and --set give different frames"
    );
}

/// The window's live stepping (queued frame times, no readback waits) reaches the states
/// headless output renders, and "Save scene" writes a file that renders the same image.
#[test]
fn saved_scene_replays_the_window_frame() {
    let ctx = gpu();
    let mut settings: Settings = tiny().settings;
    settings.render.mode = RenderMode::Particles;
    settings.view.playing = false;
    let scene = tiny();
    let path = scene.camera_path().unwrap();
    let mut live = Runtime::new(&ctx, &settings, OFFSCREEN_FORMAT).unwrap();
    // Three "step" presses, then draws until the solver got there, as the window does.
    for _ in 0..3 {
        live.step_frame();
    }
    let canvas = sphlux::render::OffscreenTarget::new(&ctx, 32, 32);
    let mut orbit = OrbitController::from_camera(&path.camera_at(0.0));
    orbit.drag(40.0, -25.0);
    orbit.zoom(1.5);
    orbit.pan(5.0, 3.0, 64.0);
    let camera: Camera = orbit.camera();
    let frame = 3;
    let goal = frame as f32 / settings.output.fps;
    let mut draws = 0;
    while live.time() < goal {
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        live.advance(&ctx, &mut encoder, &settings, 0.0, false);
        live.record_frame(
            &ctx,
            &mut encoder,
            &canvas.view,
            canvas.size,
            &camera,
            &settings,
        )
        .unwrap();
        live.encode_readbacks(&mut encoder, &settings);
        ctx.queue.submit([encoder.finish()]);
        live.after_submit(&ctx).unwrap();
        draws += 1;
        assert!(draws < 2000, "the live solver never reached t = {goal}");
    }
    assert_eq!(
        live.time(),
        goal,
        "live stepping stops exactly at the frame time"
    );
    let size = (96, 64);
    let window_image = live.render_image(&ctx, &camera, &settings, size).unwrap();

    let dir = tempfile::tempdir().unwrap();
    let mut saved = replay::replay_settings(&settings, &path, Some(&camera), frame);
    saved.output.width = size.0;
    saved.output.height = size.1;
    saved.output.dir = dir.path().join("out").to_string_lossy().into_owned();
    let file = dir.path().join("saved.toml");
    replay::save_scene(&file, &saved).unwrap();
    let loaded = sphlux::scene::load(file.to_str().unwrap()).unwrap();
    assert_eq!(loaded.settings.output.frames, frame + 1);
    let replay_path = loaded.camera_path().unwrap();
    sphlux::headless::run(&loaded, &replay_path, &GpuOptions::default()).unwrap();
    let headless = image::open(dir.path().join("out/frame_00003.png"))
        .unwrap()
        .to_rgba8();
    let max_diff = window_image
        .as_raw()
        .iter()
        .zip(headless.as_raw())
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap_or(0);
    if max_diff > 0 {
        let dir = common::flip::failure_dir();
        window_image.save(dir.join("replay_window.png")).unwrap();
        headless.save(dir.join("replay_headless.png")).unwrap();
    }
    assert_eq!(
        max_diff, 0,
        "the replayed headless frame differs from the window's (see the failure images)"
    );
}

fn info<'a>(status: &'a sphlux::ui::SimStatus) -> PanelInfo<'a> {
    PanelInfo {
        status,
        simulated: true,
        particles: 216,
        frame_ms: 33.3,
        adapter: "test adapter",
        scene: "tiny",
        pass_times: &[],
        timestamps: false,
        counters: None,
        recording: None,
        camera: Camera {
            eye: glam::Vec3::new(0.0, 0.0, 1.0),
            target: glam::Vec3::ZERO,
            up: glam::Vec3::Y,
            fov_deg: 45.0,
        },
        size: (900, 1400),
        pixels_per_point: 1.0,
        water: None,
    }
}

struct Ui {
    settings: Settings,
    panel: PanelState,
    actions: Vec<Action>,
}

/// The panels drive the settings tree: clicking and typing in them changes the fields that a
/// scene file and `--set` name, and their buttons come back as actions.
#[test]
fn panels_edit_the_settings_tree() {
    let status = sphlux::ui::SimStatus::default();
    let mut settings = tiny().settings;
    settings.render.mode = RenderMode::Volume;
    let state = Ui {
        panel: PanelState::new("tiny", "captures"),
        settings,
        actions: Vec::new(),
    };
    let mut harness = egui_kittest::Harness::builder()
        .with_size([900.0, 1400.0])
        .build_ui_state(
            |ui, s: &mut Ui| {
                let a = panel::ui(ui, &mut s.settings, &mut s.panel, &info(&status));
                s.actions.extend(a);
            },
            state,
        );
    harness.run();
    assert!(harness.state().settings.view.playing);
    harness.get_by_label("Pause").click();
    harness.run();
    assert!(!harness.state().settings.view.playing, "Pause pauses");
    harness.get_by_label("Step").click();
    harness.get_by_label("Screenshot").click();
    harness.get_by_label("save scene").click();
    harness.run();
    let actions = &harness.state().actions;
    for a in [Action::Step, Action::Screenshot, Action::SaveScene] {
        assert!(actions.contains(&a), "{a:?} missing from {actions:?}");
    }
    let before = harness.state().settings.render.volume.super_pixels;
    harness.get_by_label("super-pixels").click();
    harness.run();
    assert_ne!(
        harness.state().settings.render.volume.super_pixels,
        before,
        "the super-pixels toggle edits render.volume.super_pixels"
    );
    // Keyboard: Ctrl+S saves the scene, space plays again, F1 hides the panels.
    harness.state_mut().actions.clear();
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    harness.run();
    assert_eq!(
        harness.state().actions,
        vec![Action::SaveScene],
        "Ctrl+S saves"
    );
    harness.key_press(egui::Key::Space);
    harness.run();
    assert!(harness.state().settings.view.playing, "space toggles play");
    harness.key_press(egui::Key::F1);
    harness.run();
    assert!(!harness.state().settings.view.panels, "F1 hides the panels");
    harness.key_press(egui::Key::F1);
    harness.run();
    // Every edit is a valid settings tree that a scene file can hold.
    let s = &harness.state().settings;
    s.validate().unwrap();
    let text = replay::to_toml(s).unwrap();
    let parsed = sphlux::settings::parse_settings(&text, "saved.toml", "tiny").unwrap();
    assert_eq!(&parsed, s, "the settings survive a scene file");
}

/// The panels as drawn (egui_kittest snapshot on the software GPU).
#[test]
fn panels_snapshot() {
    let status = sphlux::ui::SimStatus {
        time: 0.5,
        dt: 0.002,
        steps: 250,
        iterations: 4,
        avg_density_error: 0.004,
        max_density_error: 0.012,
        steps_per_s: 120.0,
        failure: None,
    };
    let mut settings = tiny().settings;
    settings.render.mode = RenderMode::Volume;
    settings.render.volume.error_tolerance = 0.01;
    let state = Ui {
        panel: PanelState::new("tiny", "captures"),
        settings,
        actions: Vec::new(),
    };
    let mut harness = egui_kittest::Harness::builder()
        .with_size([340.0, 1100.0])
        .wgpu()
        .build_ui_state(
            |ui, s: &mut Ui| {
                s.panel.ffmpeg = false;
                let mut i = info(&status);
                i.size = (340, 1100);
                let a = panel::ui(ui, &mut s.settings, &mut s.panel, &i);
                s.actions.extend(a);
            },
            state,
        );
    harness.run();
    harness.snapshot("panels");
}

/// The statistics panel's measurement: with the strict bound (E_relax = 0) the adaptive frame
/// stays within E_I of the full-rate frame, takes fewer samples, and the cell classes add up.
#[test]
fn measurement_against_full_rate_holds_the_bound() {
    let ctx = gpu();
    let mut scene = sphlux::scene::load("radial_concentration").unwrap();
    scene.settings.simulation.enabled = false;
    scene.settings.render.mode = RenderMode::Volume;
    scene.settings.render.volume.error_tolerance = 0.02;
    scene.settings.render.volume.relax = 0.0;
    let camera = scene.camera_path().unwrap().camera_at(0.0);
    let mut live = Runtime::new(&ctx, &scene.settings, OFFSCREEN_FORMAT).unwrap();
    let m = against_full_rate(&mut live, &ctx, &camera, &scene.settings, (96, 64)).unwrap();
    assert!(
        m.max_error <= m.error_tolerance + 1e-4,
        "max error {} above E_I {}",
        m.max_error,
        m.error_tolerance
    );
    assert!(m.samples_ratio > 0.0 && m.samples_ratio < 1.0, "{m:?}");
    assert!(m.adaptive_ms > 0.0 && m.full_ms > 0.0 && m.speedup > 0.0);
    let total: f32 = m.class_share.iter().map(|(_, s)| s).sum();
    assert!((total - 1.0).abs() < 1e-4, "class shares sum to {total}");
    assert!(m.non_empty_cells > 0);
    // Particles mode has nothing to compare: a clear refusal.
    let mut particles = scene.settings.clone();
    particles.render.mode = RenderMode::Particles;
    let err = against_full_rate(&mut live, &ctx, &camera, &particles, (96, 64)).unwrap_err();
    assert!(format!("{err}").contains("ray-cast"), "{err}");
}

/// The camera panel's files: keyframes added from cameras save to a camera path file that
/// loads back to the same path, and a scene's inline camera round-trips too.
#[test]
fn camera_path_files_round_trip() {
    let cams = [
        Camera {
            eye: glam::Vec3::new(1.0, 0.5, 2.0),
            target: glam::Vec3::new(0.1, 0.2, 0.0),
            up: glam::Vec3::Y,
            fov_deg: 40.0,
        },
        Camera {
            eye: glam::Vec3::new(-1.0, 0.7, 1.5),
            target: glam::Vec3::new(0.0, 0.1, 0.0),
            up: glam::Vec3::Y,
            fov_deg: 35.0,
        },
    ];
    let keys: Vec<_> = cams
        .iter()
        .enumerate()
        .map(|(i, c)| replay::keyframe(c, i as f32 * 1.5))
        .collect();
    let path = sphlux::camera::CameraPath::Keyframes(keys);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("cams/path.toml");
    replay::save_camera_path(&file, &path).unwrap();
    let back = sphlux::scene::load_camera_path(file.to_str().unwrap(), None).unwrap();
    assert_eq!(back, path);
    // The keyframes reproduce the cameras they were added from, at their times.
    for (i, c) in cams.iter().enumerate() {
        let at = back.camera_at(i as f32 * 1.5);
        assert!((at.eye - c.eye).length() < 1e-5 && (at.target - c.target).length() < 1e-5);
        assert!((at.fov_deg - c.fov_deg).abs() < 1e-4);
    }
    let mut settings = tiny().settings;
    replay::inline_camera(&mut settings, &back);
    assert_eq!(settings.camera.file, None);
    let mut scene = tiny();
    scene.settings = settings;
    assert_eq!(scene.camera_path().unwrap(), path);
}

fn harness_with(
    panel: PanelState,
    status: &sphlux::ui::SimStatus,
) -> egui_kittest::Harness<'_, Ui> {
    let state = Ui {
        panel,
        settings: tiny().settings,
        actions: Vec::new(),
    };
    egui_kittest::Harness::builder()
        .with_size([1000.0, 1400.0])
        .build_ui_state(
            move |ui, s: &mut Ui| {
                let a = panel::ui(ui, &mut s.settings, &mut s.panel, &info(status));
                s.actions.extend(a);
            },
            state,
        )
}

/// The Plots window: opened from the Statistics section, it draws the history the window
/// collects and its "Save CSV" comes back as an action; the CSV holds every sample.
#[test]
fn plots_window_shows_the_history_and_saves_it() {
    use sphlux::ui::history::{History, Sample};
    let status = sphlux::ui::SimStatus::default();
    let mut panel = PanelState::new("tiny", "captures");
    panel.sections.insert("Statistics".into(), true);
    let mut h = History::new(100);
    for f in 0..40u64 {
        let s = sphlux::ui::SimStatus {
            time: f as f32 / 30.0,
            dt: 0.002,
            steps: 10 * f as u32,
            iterations: 3 + (f % 4) as u32,
            avg_density_error: 0.004,
            max_density_error: 0.01 + 0.001 * (f % 5) as f32,
            steps_per_s: 150.0,
            failure: None,
        };
        let passes = [sphlux::gpu::PassTiming {
            pass: "sph step",
            ms: 2.5,
        }];
        h.push(Sample::new(f, &s, 16.7, &passes));
    }
    panel.history = h;
    let mut harness = harness_with(panel, &status);
    harness.run();
    assert!(!harness.state().panel.plots_open);
    harness.get_by_label("Plots").click();
    harness.run();
    assert!(
        harness.state().panel.plots_open,
        "the checkbox opens the plots"
    );
    harness.run();
    for title in [
        "density error",
        "PCISPH iterations",
        "frame and GPU pass times",
    ] {
        harness.get_by_label(title);
    }
    harness.get_by_label("Save CSV").click();
    harness.run();
    assert!(
        harness.state().actions.contains(&Action::SavePlotsCsv),
        "{:?}",
        harness.state().actions
    );
    let csv = harness.state().panel.history.to_csv();
    assert_eq!(csv.lines().count(), 41, "a header and 40 rows");
    assert!(csv.lines().next().unwrap().ends_with(",gpu_sph_step_ms"));
}

/// Sections open as they were left (the remembered state), and the panel notes each
/// section's state for the next run; recent files come back as actions.
#[test]
fn sections_and_recent_files_are_remembered() {
    let status = sphlux::ui::SimStatus::default();
    let mut panel = PanelState::new("tiny", "captures");
    panel.sections.insert("Simulation".into(), false);
    panel.recent = vec!["/somewhere/my_scene.toml".into()];
    let mut harness = harness_with(panel, &status);
    harness.run();
    assert!(
        harness.query_by_label("Pause").is_none(),
        "Simulation was left closed"
    );
    harness.get_by_label("Camera").click();
    harness.run();
    harness.run();
    let sections = &harness.state().panel.sections;
    assert_eq!(sections.get("Camera"), Some(&true), "{sections:?}");
    assert_eq!(sections.get("Simulation"), Some(&false));
    assert_eq!(sections.get("Capture"), Some(&true));
    harness.get_by_label("Simulation").click();
    harness.run();
    harness.get_by_label("recent files").click();
    harness.run();
    harness.get_by_label("my_scene.toml").click();
    // The first "Open…" is the scene's (the Camera section has one for camera paths).
    harness.get_all_by_label("Open…").next().unwrap().click();
    harness.run();
    let actions = &harness.state().actions;
    assert!(
        actions.contains(&Action::OpenFile("/somewhere/my_scene.toml".into())),
        "{actions:?}"
    );
    assert!(actions.contains(&Action::OpenSceneDialog), "{actions:?}");
}

/// What the window does with a dropped (or chosen) file is found by parsing it: a scene, a
/// camera path, or a clear reason; particle files are refused as not readable yet.
#[test]
fn dropped_files_are_told_apart() {
    use sphlux::app::files::{self, Opened};
    let dir = tempfile::tempdir().unwrap();
    let scene_file = dir.path().join("mine.toml");
    let mut s = tiny().settings;
    s.name = "mine".into();
    s.simulation.gravity = [0.0, -2.0, 0.0];
    replay::save_scene(&scene_file, &s).unwrap();
    match files::open(&scene_file) {
        Ok(Opened::Scene(loaded)) => {
            assert_eq!(loaded.settings.simulation.gravity, [0.0, -2.0, 0.0])
        }
        Ok(Opened::CameraPath(_)) => panic!("a scene taken for a camera path"),
        Err(e) => panic!("{e}"),
    }
    let path_file = dir.path().join("path.toml");
    let path = tiny().camera_path().unwrap();
    replay::save_camera_path(&path_file, &path).unwrap();
    match files::open(&path_file) {
        Ok(Opened::CameraPath(p)) => assert_eq!(p, path),
        Ok(Opened::Scene(_)) => panic!("a camera path taken for a scene"),
        Err(e) => panic!("{e}"),
    }
    let junk = dir.path().join("junk.toml");
    std::fs::write(&junk, "colour = \"blue\"\n").unwrap();
    let err = files::open(&junk).err().expect("junk accepted");
    assert!(
        err.contains("neither a scene")
            && err.contains("nor a camera path")
            && err.contains("colour"),
        "both reasons: {err}"
    );
    for ext in ["vtk", "VTP", "ply"] {
        let f = dir.path().join(format!("particles.{ext}"));
        std::fs::write(&f, "whatever").unwrap();
        let err = files::open(&f).err().expect("particle file accepted");
        assert!(err.contains("cannot be read yet"), "{err}");
    }
    // A run.json replays where `scene::load` takes it; otherwise a clear "not a scene".
    let run = dir.path().join("run.json");
    std::fs::write(&run, r#"{"scene": "tiny"}"#).unwrap();
    if let Err(e) = files::open(&run) {
        assert!(e.contains("is not a scene"), "{e}");
    }
    let other = dir.path().join("notes.txt");
    std::fs::write(&other, "hello").unwrap();
    assert!(files::open(&other)
        .err()
        .unwrap()
        .contains("not a file sphlux opens"));
    assert!(files::open(&dir.path().join("gone.toml"))
        .err()
        .unwrap()
        .contains("no such file"));
}

/// The scene picker lists the user's `*.toml` scenes (from ./scenes and the config folder).
#[test]
fn user_scenes_join_the_picker() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let mut s = tiny().settings;
    s.description = "my own drop".into();
    replay::save_scene(&scenes.join("b.toml"), &s).unwrap();
    std::fs::write(scenes.join("a.toml"), "nonsense = 1\n").unwrap();
    std::fs::write(scenes.join("readme.txt"), "not a scene").unwrap();
    // More files than two, so a listing in directory order would hardly come out sorted.
    for name in ["m", "e", "z", "c", "x", "g"] {
        std::fs::copy(scenes.join("b.toml"), scenes.join(format!("{name}.toml"))).unwrap();
    }
    let dirs = sphlux::app::files::scene_dirs(Some(dir.path()));
    assert_eq!(dirs[1], scenes);
    let listed = sphlux::app::files::user_scenes(&dirs[1..]);
    let names: Vec<&str> = listed.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names.len(), 8, "{listed:?}");
    let stems: Vec<&str> = names
        .iter()
        .map(|n| n.rsplit('/').next().unwrap().trim_end_matches(".toml"))
        .collect();
    assert_eq!(stems, ["a", "b", "c", "e", "g", "m", "x", "z"], "sorted");
    assert!(listed[0].1.starts_with("does not load"), "{listed:?}");
    assert_eq!(listed[1].1, "my own drop");
}
