//! The window's panels. Every control edits the one settings tree (`Settings`), so whatever is
//! set here a scene file and `--set key.path=value` can set too; buttons that do something
//! (reset, screenshot, save) come back as [`Action`]s for the window to carry out.

use crate::phase::sim::WaterRecord;
use std::collections::{BTreeMap, VecDeque};

use glam::{Vec2, Vec3};

use super::history::{Axis, History};
use super::status::{Measurement, SimStatus};
use crate::camera::Camera;
use crate::feathers::decompose::FluxKind;
use crate::gpu::PassTiming;
use crate::render::raycast::gpu_types::FrameCounters;
use crate::settings::{
    Quantity, RecordFormat, RenderMode, Settings, VideoClock, VideoCodec, VideoSettings,
    VolumeDiagnostic, DEFAULT_OPACITY,
};

/// What a panel asks the window to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Advance one output frame (1/fps of scene time) while paused.
    Step,
    /// Start the scene again from the settings.
    Reset,
    /// Load a built-in scene or scene file.
    LoadScene(String),
    Screenshot,
    ToggleRecording,
    /// Write the settings and camera as a scene file (path in [`PanelState::scene_file`]).
    SaveScene,
    ResetCamera,
    /// Append the current camera as a keyframe at the current scene time.
    AddKeyframe,
    ClearKeyframes,
    SaveCameraPath,
    LoadCameraPath,
    /// Measure the current frame against full rate.
    Measure,
    /// Choose a scene file in the native file dialog.
    OpenSceneDialog,
    /// Choose a camera-path file in the native file dialog.
    OpenCameraDialog,
    /// Open a scene or camera-path file (from the recent files).
    OpenFile(String),
    /// Write the plots' history as CSV to the capture folder.
    SavePlotsCsv,
}

/// Panel state that is not a setting (text being typed, messages, the last measurement).
pub struct PanelState {
    pub scenes: Vec<(String, String)>,
    pub scene_choice: String,
    pub scene_file: String,
    pub camera_file: String,
    pub messages: VecDeque<String>,
    pub measurement: Option<Result<Measurement, String>>,
    pub ffmpeg: bool,
    /// Where the side panel was drawn last (points), so the window leaves input there to it.
    pub panel_rect: Option<egui::Rect>,
    /// What the Plots window draws (the window fills it; headless frames leave it empty).
    pub history: History,
    pub plots_open: bool,
    pub plots_axis: Axis,
    /// Recently opened scene and camera-path files, newest first.
    pub recent: Vec<String>,
    /// Sections by title: open or closed (remembered between runs; the default where absent).
    pub sections: BTreeMap<String, bool>,
}

impl PanelState {
    /// Whether the panel covers `pos` (points).
    pub fn covers(&self, pos: egui::Pos2) -> bool {
        self.panel_rect.is_some_and(|r| r.contains(pos))
    }

    pub fn new(scene: &str, capture_dir: &str) -> Self {
        Self {
            scenes: crate::scene::list_builtin(),
            scene_choice: scene.to_string(),
            scene_file: format!("{capture_dir}/scene.toml"),
            camera_file: format!("{capture_dir}/camera_path.toml"),
            messages: VecDeque::new(),
            measurement: None,
            ffmpeg: crate::video::ffmpeg_available(),
            panel_rect: None,
            history: History::default(),
            plots_open: false,
            plots_axis: Axis::Time,
            recent: Vec::new(),
            sections: BTreeMap::new(),
        }
    }

    /// Whether section `title` starts open: as last time, else `default`.
    fn starts_open(&self, title: &str, default: bool) -> bool {
        self.sections.get(title).copied().unwrap_or(default)
    }

    /// Notes whether section `title` is open now (for the next run).
    fn note_open<R>(
        &mut self,
        title: &str,
        shown: &egui::collapsing_header::CollapsingResponse<R>,
    ) {
        self.sections
            .insert(title.to_string(), shown.openness > 0.5);
    }

    /// Shows `text` in the panel (and logs it).
    pub fn say(&mut self, text: impl Into<String>) {
        let text = text.into();
        log::info!("{text}");
        self.messages.push_front(text);
        self.messages.truncate(6);
    }
}

/// Read-only facts the panels show.
pub struct PanelInfo<'a> {
    pub status: &'a SimStatus,
    pub simulated: bool,
    pub particles: u32,
    pub frame_ms: f32,
    pub adapter: &'a str,
    pub scene: &'a str,
    pub pass_times: &'a [PassTiming],
    pub timestamps: bool,
    pub counters: Option<FrameCounters>,
    /// The recording in progress: where to, and frames so far.
    pub recording: Option<(String, u32)>,
    pub camera: Camera,
    /// The frame's size in pixels and egui's points per pixel.
    pub size: (u32, u32),
    pub pixels_per_point: f32,
    /// Where the water is (ch. 4), at the start of the run and now; None without
    /// `phase.enabled`.
    pub water: Option<(WaterRecord, WaterRecord)>,
}

/// Draws the panels (when `settings.view.panels`) and the seed-plane handle; returns the
/// actions asked for. Keyboard shortcuts are read here too.
pub fn ui(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    state: &mut PanelState,
    info: &PanelInfo<'_>,
) -> Vec<Action> {
    let ctx = ui.ctx().clone();
    let mut actions = keyboard(&ctx, settings);
    state.panel_rect = None;
    if !settings.view.panels {
        return actions;
    }
    let shown = egui::Panel::left("sphlux panels")
        .resizable(true)
        .default_size(300.0)
        .show(ui, |ui| {
            ui.heading("sphlux");
            ui.small(format!("{} · {}", info.scene, info.adapter));
            egui::ScrollArea::vertical().show(ui, |ui| {
                simulation(ui, settings, state, info, &mut actions);
                rendering(ui, settings, state);
                feathers(ui, settings, state, info);
                super::air::panel(ui, settings, &mut state.sections);
                super::phase::panel(ui, settings, &mut state.sections);
                super::heat::panel(ui, settings, &mut state.sections);
                statistics(ui, settings, state, info, &mut actions);
                camera(ui, settings, state, &mut actions);
                capture(ui, settings, state, info, &mut actions);
                if !state.messages.is_empty() {
                    ui.separator();
                    for m in &state.messages {
                        ui.small(m);
                    }
                }
            });
        });
    state.panel_rect = Some(shown.response.rect);
    if settings.feathers.enabled {
        seed_handle(&ctx, settings, info);
    }
    if state.plots_open
        && super::plots::window(
            &ctx,
            &mut state.plots_open,
            &state.history,
            &mut state.plots_axis,
        )
    {
        actions.push(Action::SavePlotsCsv);
    }
    actions
}

/// Space play/pause, S screenshot, Ctrl+S save scene, R record, F1 panels, Home camera reset
/// (not while typing).
pub fn keyboard(ctx: &egui::Context, settings: &mut Settings) -> Vec<Action> {
    let mut actions = Vec::new();
    if ctx.egui_wants_keyboard_input() {
        return actions;
    }
    ctx.input(|i| {
        if i.key_pressed(egui::Key::Space) {
            settings.view.playing = !settings.view.playing;
        }
        if i.key_pressed(egui::Key::S) {
            actions.push(if i.modifiers.command {
                Action::SaveScene
            } else {
                Action::Screenshot
            });
        }
        if i.key_pressed(egui::Key::R) {
            actions.push(Action::ToggleRecording);
        }
        if i.key_pressed(egui::Key::F1) {
            settings.view.panels = !settings.view.panels;
        }
        if i.key_pressed(egui::Key::Home) {
            actions.push(Action::ResetCamera);
        }
    });
    actions
}

fn log_slider(ui: &mut egui::Ui, v: &mut f32, range: std::ops::RangeInclusive<f32>, text: &str) {
    ui.add(
        egui::Slider::new(v, range)
            .logarithmic(true)
            .smallest_positive(1e-9)
            .text(text),
    );
}

fn simulation(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    state: &mut PanelState,
    info: &PanelInfo<'_>,
    actions: &mut Vec<Action>,
) {
    let shown = egui::CollapsingHeader::new("Simulation")
        .default_open(state.starts_open("Simulation", true))
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                let v = &mut settings.view;
                let label = if v.playing { "Pause" } else { "Play" };
                if ui.button(label).on_hover_text("space").clicked() {
                    v.playing = !v.playing;
                }
                if ui
                    .add_enabled(!v.playing, egui::Button::new("Step"))
                    .on_hover_text("one output frame (1/fps) of scene time")
                    .clicked()
                {
                    actions.push(Action::Step);
                }
                if ui.button("Reset").clicked() {
                    actions.push(Action::Reset);
                }
            });
            ui.horizontal(|ui| {
                let label = ui.label("scene");
                egui::ComboBox::from_id_salt("scene picker")
                    .selected_text(state.scene_choice.clone())
                    .show_ui(ui, |ui| {
                        for (name, description) in &state.scenes {
                            ui.selectable_value(&mut state.scene_choice, name.clone(), name)
                                .on_hover_text(description);
                        }
                    })
                    .response
                    .labelled_by(label.id);
                if ui.button("load scene").clicked() {
                    actions.push(Action::LoadScene(state.scene_choice.clone()));
                }
                if ui
                    .button("Open…")
                    .on_hover_text("a scene file or run.json (or drop one on the window)")
                    .clicked()
                {
                    actions.push(Action::OpenSceneDialog);
                }
            });
            if !state.recent.is_empty() {
                egui::CollapsingHeader::new("recent files").show(ui, |ui| {
                    for f in &state.recent {
                        let name = std::path::Path::new(f)
                            .file_name()
                            .map_or(f.clone(), |n| n.to_string_lossy().into_owned());
                        if ui.small_button(name).on_hover_text(f).clicked() {
                            actions.push(Action::OpenFile(f.clone()));
                        }
                    }
                });
            }
            let s = info.status;
            if info.simulated {
                ui.label(format!(
                    "t = {:.3} s · dt = {:.2} ms · step {}",
                    s.time,
                    s.dt * 1e3,
                    s.steps
                ));
                ui.label(format!(
                    "{} particles · PCISPH {} iterations · ρ error {:.2} % (max {:.2} %)",
                    info.particles,
                    s.iterations,
                    100.0 * s.avg_density_error,
                    100.0 * s.max_density_error
                ));
            } else {
                ui.label(format!(
                    "{} still particles (simulation off)",
                    info.particles
                ));
            }
            if let Some(f) = &s.failure {
                ui.colored_label(egui::Color32::LIGHT_RED, format!("stopped: {f}"));
                ui.small("change the settings and reset");
            }
            let v = &mut settings.view;
            ui.add(egui::Slider::new(&mut v.steps_per_frame, 1..=64).text("steps per frame"));
            ui.add(
                egui::Slider::new(&mut v.speed, 0.0..=4.0)
                    .text("speed × real time")
                    .custom_formatter(|x, _| {
                        if x == 0.0 {
                            "max".into()
                        } else {
                            format!("{x:.2}")
                        }
                    }),
            )
            .on_hover_text("0 = as fast as the steps per frame allow");
            let sim = &mut settings.simulation;
            ui.checkbox(&mut sim.enabled, "simulate (off: still particles)");
            ui.horizontal(|ui| {
                let label = ui.label("gravity");
                for g in &mut sim.gravity {
                    ui.add(egui::DragValue::new(g).speed(0.05).range(-100.0..=100.0))
                        .labelled_by(label.id);
                }
            });
            log_slider(ui, &mut sim.pressure.eta, 1e-4..=0.1, "η (density error)");
            ui.add(
                egui::Slider::new(&mut sim.pressure.max_iterations, 3..=200)
                    .text("max PCISPH iterations"),
            );
            sim.pressure.min_iterations =
                sim.pressure.min_iterations.min(sim.pressure.max_iterations);
            let mut spacing_mm = sim.particle_spacing * 1e3;
            if ui
                .add(
                    egui::DragValue::new(&mut spacing_mm)
                        .speed(0.05)
                        .range(0.5..=100.0)
                        .prefix("spacing ")
                        .suffix(" mm"),
                )
                .on_hover_text("restarts the scene")
                .changed()
            {
                sim.particle_spacing = spacing_mm * 1e-3;
            }
            let many = settings.materials.len() > 1;
            for m in &mut settings.materials {
                let title = if many {
                    format!("material “{}”", m.name)
                } else {
                    "material".into()
                };
                egui::CollapsingHeader::new(title)
                    .default_open(!many)
                    .show(ui, |ui| {
                        log_slider(ui, &mut m.viscosity, 0.0..=0.1, "viscosity ν m²/s");
                        ui.add(
                            egui::Slider::new(&mut m.surface_tension, 0.0..=5.0)
                                .text("surface tension γ"),
                        );
                        ui.add(egui::Slider::new(&mut m.adhesion, 0.0..=5.0).text("adhesion β"));
                        log_slider(ui, &mut m.diffusivity, 0.0..=1e-2, "D m²/s (diffusivity)");
                        log_slider(ui, &mut m.heat_conductivity, 0.0..=100.0, "κ W/(m·K)");
                    });
            }
        });
    state.note_open("Simulation", &shown);
}

fn rendering(ui: &mut egui::Ui, settings: &mut Settings, state: &mut PanelState) {
    let shown = egui::CollapsingHeader::new("Rendering")
        .default_open(state.starts_open("Rendering", true))
        .show(ui, |ui| {
            let r = &mut settings.render;
            let mode_label = |m: RenderMode| match m {
                RenderMode::Particles => "particles",
                RenderMode::Volume => "volume",
                RenderMode::Surface => "surface",
                RenderMode::VolumeSurface => "volume + surface",
            };
            egui::ComboBox::from_label("mode")
                .selected_text(mode_label(r.mode))
                .show_ui(ui, |ui| {
                    for m in [
                        RenderMode::Particles,
                        RenderMode::Volume,
                        RenderMode::Surface,
                        RenderMode::VolumeSurface,
                    ] {
                        ui.selectable_value(&mut r.mode, m, mode_label(m));
                    }
                });
            egui::ComboBox::from_label("quantity")
                .selected_text(r.color_by.label())
                .show_ui(ui, |ui| {
                    for q in Quantity::ALL {
                        ui.selectable_value(&mut r.color_by, q, q.label());
                    }
                });
            transfer_function(ui, r);
            let auto = r.range == [0.0, 0.0];
            ui.horizontal(|ui| {
                let mut manual = !auto;
                if ui.checkbox(&mut manual, "range").changed() {
                    r.range = if manual { [0.0, 1.0] } else { [0.0, 0.0] };
                }
                if manual {
                    ui.add(egui::DragValue::new(&mut r.range[0]).speed(0.01));
                    ui.add(egui::DragValue::new(&mut r.range[1]).speed(0.01));
                } else {
                    ui.small("auto (initial data)");
                }
            });
            if r.mode == RenderMode::Particles {
                ui.add(egui::Slider::new(&mut r.particle_scale, 0.2..=3.0).text("particle size"));
            }
            ui.add(egui::Slider::new(&mut r.ambient, 0.0..=1.0).text("ambient"));
            ui.add(egui::Slider::new(&mut r.specular, 0.0..=1.0).text("specular"));
            ui.horizontal(|ui| {
                ui.color_edit_button_rgb(&mut r.background);
                ui.label("background");
                ui.checkbox(&mut r.show_boundaries, "boundaries");
            });
            rigid_surfaces(ui, &mut r.rigid);
            if r.mode.ray_cast() {
                let v = &mut r.volume;
                egui::CollapsingHeader::new("adaptive ray casting")
                    .default_open(true)
                    .show(ui, |ui| {
                        ui.add(
                            egui::Slider::new(&mut v.error_tolerance, 0.0..=0.5)
                                .logarithmic(true)
                                .smallest_positive(1e-4)
                                .text("E_I")
                                .custom_formatter(|x, _| {
                                    if x == 0.0 {
                                        "off".into()
                                    } else {
                                        format!("{x:.4}")
                                    }
                                }),
                        )
                        .on_hover_text("screen-space error tolerance; far left = off (full rate)");
                        ui.add(egui::Slider::new(&mut v.relax, 0.0..=1.0).text("E_relax"));
                        ui.checkbox(&mut v.super_pixels, "super-pixels");
                        ui.checkbox(&mut v.greedy, "greedy sampling levels");
                        ui.checkbox(&mut v.surface_detection, "surface detection");
                        ui.checkbox(&mut v.adapt_surface_cells, "adapt surface cells");
                        ui.checkbox(&mut v.merge_cells, "merge cells");
                        egui::ComboBox::from_label("D_xy (bundle px)")
                            .selected_text(v.bundle.to_string())
                            .show_ui(ui, |ui| {
                                for b in [4, 8, 16] {
                                    ui.selectable_value(&mut v.bundle, b, b.to_string());
                                }
                            });
                        egui::ComboBox::from_label("D_z (samples per cell)")
                            .selected_text(v.samples_per_cell.to_string())
                            .show_ui(ui, |ui| {
                                for d in [2, 4, 8, 16, 32] {
                                    ui.selectable_value(&mut v.samples_per_cell, d, d.to_string());
                                }
                            });
                        log_slider(ui, &mut v.absorption, 1.0..=1000.0, "absorption 1/m");
                        let diag_label = |d: VolumeDiagnostic| match d {
                            VolumeDiagnostic::None => "none",
                            VolumeDiagnostic::Cells => "cell classes",
                            VolumeDiagnostic::Error => "error heat map",
                        };
                        egui::ComboBox::from_label("overlay")
                            .selected_text(diag_label(v.diagnostic))
                            .show_ui(ui, |ui| {
                                for d in [
                                    VolumeDiagnostic::None,
                                    VolumeDiagnostic::Cells,
                                    VolumeDiagnostic::Error,
                                ] {
                                    ui.selectable_value(&mut v.diagnostic, d, diag_label(d));
                                }
                            });
                    });
                if r.mode.shows_surface() {
                    let s = &mut r.surface;
                    ui.add(egui::Slider::new(&mut s.iso, 0.05..=0.95).text("surface iso"));
                    ui.add(egui::Slider::new(&mut s.opacity, 0.0..=1.0).text("surface opacity"));
                }
            }
        });
    state.note_open("Rendering", &shown);
}

/// The rigid surfaces' look (`render.rigid`): shown or not, dry and fog colours, roughness,
/// trails, the reference film and the containers' cut-away.
fn rigid_surfaces(ui: &mut egui::Ui, g: &mut crate::settings::RigidRenderSettings) {
    egui::CollapsingHeader::new("rigid surfaces")
        .default_open(false)
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.checkbox(&mut g.show, "surfaces");
                ui.checkbox(&mut g.cutaway, "cut containers away");
            });
            if !g.show {
                return;
            }
            ui.horizontal(|ui| {
                ui.color_edit_button_rgb(&mut g.color);
                ui.label("dry");
                ui.color_edit_button_rgb(&mut g.fog_color);
                ui.label("fogged");
            });
            ui.add(egui::Slider::new(&mut g.roughness[0], 0.02..=1.0).text("roughness dry"));
            ui.add(egui::Slider::new(&mut g.roughness[1], 0.02..=1.0).text("roughness wet"));
            ui.add(egui::Slider::new(&mut g.trail_time, 0.0..=20.0).text("trail time s"));
            log_slider(
                ui,
                &mut g.reference_film,
                1e-4..=1.0,
                "reference film kg/m²",
            );
        });
}

/// The colour map preset and an opacity curve editor over it: drag points, double-click to add
/// one, right-click to remove one.
fn transfer_function(ui: &mut egui::Ui, r: &mut crate::settings::RenderSettings) {
    egui::ComboBox::from_label("transfer function")
        .selected_text(r.colormap.clone())
        .show_ui(ui, |ui| {
            for a in crate::assets::TRANSFER_FUNCTIONS {
                let name = crate::assets::stem(a.path);
                if ui
                    .selectable_value(&mut r.colormap, name.to_string(), name)
                    .clicked()
                {
                    // A preset brings its own opacity curve.
                    r.volume.opacity.clear();
                }
            }
        });
    let Ok(map) = crate::render::colormap::ColorMap::resolve(&r.colormap) else {
        ui.colored_label(egui::Color32::LIGHT_RED, "unknown colour map");
        return;
    };
    let mut curve: Vec<[f32; 2]> = r.volume.opacity_curve(&map).to_vec();
    if curve.is_empty() {
        curve = DEFAULT_OPACITY.to_vec();
    }
    let width = ui.available_width().min(280.0);
    let (rect, response) =
        ui.allocate_exact_size(egui::vec2(width, 70.0), egui::Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    let to_srgb = |c: [f32; 3]| {
        let c = c.map(|x| (crate::render::linear_to_srgb(x) * 255.0) as u8);
        egui::Color32::from_rgb(c[0], c[1], c[2])
    };
    let columns = 64;
    for i in 0..columns {
        let t0 = i as f32 / columns as f32;
        let t1 = (i + 1) as f32 / columns as f32;
        let x0 = rect.left() + t0 * rect.width();
        let x1 = rect.left() + t1 * rect.width();
        painter.rect_filled(
            egui::Rect::from_min_max(egui::pos2(x0, rect.top()), egui::pos2(x1, rect.bottom())),
            0.0,
            to_srgb(map.sample(0.5 * (t0 + t1))),
        );
    }
    let to_screen = |p: [f32; 2]| {
        egui::pos2(
            rect.left() + p[0] * rect.width(),
            rect.bottom() - p[1] * rect.height(),
        )
    };
    let from_screen = |q: egui::Pos2| {
        [
            ((q.x - rect.left()) / rect.width()).clamp(0.0, 1.0),
            ((rect.bottom() - q.y) / rect.height()).clamp(0.0, 1.0),
        ]
    };
    let points: Vec<egui::Pos2> = curve.iter().map(|&p| to_screen(p)).collect();
    painter.add(egui::Shape::line(
        points.clone(),
        egui::Stroke::new(2.0, egui::Color32::WHITE),
    ));
    for p in &points {
        painter.circle(
            *p,
            4.0,
            egui::Color32::BLACK,
            egui::Stroke::new(1.5, egui::Color32::WHITE),
        );
    }
    let mut changed = false;
    if let Some(pos) = response.interact_pointer_pos() {
        let nearest = points
            .iter()
            .enumerate()
            .min_by(|a, b| {
                a.1.distance(pos)
                    .partial_cmp(&b.1.distance(pos))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .map(|(i, p)| (i, p.distance(pos)));
        let q = from_screen(pos);
        if response.double_clicked() {
            let at = curve.partition_point(|p| p[0] < q[0]);
            curve.insert(at, q);
            changed = true;
        } else if response.secondary_clicked() {
            if let (Some((i, d)), true) = (nearest, curve.len() > 1) {
                if d < 12.0 {
                    curve.remove(i);
                    changed = true;
                }
            }
        } else if response.dragged() {
            if let Some((i, d)) = nearest {
                if d < 24.0 {
                    // Keep the values increasing: a point stays between its neighbours.
                    let lo = if i > 0 { curve[i - 1][0] + 1e-3 } else { 0.0 };
                    let hi = if i + 1 < curve.len() {
                        curve[i + 1][0] - 1e-3
                    } else {
                        1.0
                    };
                    curve[i] = [q[0].clamp(lo, hi.max(lo)), q[1]];
                    changed = true;
                }
            }
        }
    }
    response.on_hover_text(
        "opacity over the colour map: drag points, double-click adds, right-click removes",
    );
    if changed && crate::settings::valid_opacity_curve(&curve) {
        r.volume.opacity = curve;
    }
    ui.horizontal(|ui| {
        if ui.small_button("preset curve").clicked() {
            r.volume.opacity.clear();
        }
        ui.small(if r.volume.opacity.is_empty() {
            "curve: the preset's"
        } else {
            "curve: edited"
        });
    });
}

/// Stream feathers (dissertation ch. 6): every `feathers.*` setting.
fn feathers(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    state: &mut PanelState,
    info: &PanelInfo<'_>,
) {
    let shown = egui::CollapsingHeader::new("Stream feathers")
        .default_open(state.starts_open("Stream feathers", false))
        .show(ui, |ui| {
            let f = &mut settings.feathers;
            ui.add_enabled(
                info.simulated,
                egui::Checkbox::new(&mut f.enabled, "show (retraced every frame)"),
            );
            if !info.simulated {
                ui.small("needs the simulation: the lines follow the solver's fluxes");
            }
            let label = |k: FluxKind| match k {
                FluxKind::Advective => "advective",
                FluxKind::DiffusiveMean => "diffusive (mean velocity)",
                FluxKind::DiffusiveMax => "diffusive (max velocity)",
                FluxKind::UnifiedMean => "unified mean (total)",
                FluxKind::UnifiedMax => "unified max velocity",
                FluxKind::Air => "air velocity",
            };
            egui::ComboBox::from_label("flux")
                .selected_text(label(f.flux))
                .show_ui(ui, |ui| {
                    for k in FluxKind::ALL {
                        ui.selectable_value(&mut f.flux, k, label(k));
                    }
                });
            ui.add(egui::Slider::new(&mut f.duration, 0.05..=4.0).text("duration s"));
            log_slider(ui, &mut f.step, 0.001..=0.05, "step s");
            log_slider(ui, &mut f.max_diffusive_speed, 0.001..=1.0, "v_d max m/s");
            ui.add(egui::Slider::new(&mut f.epsilon, 0.0..=1.0).text("barb ε"));
            log_slider(ui, &mut f.tube_radius, 0.0005..=0.02, "tube radius m");
            ui.add(egui::Slider::new(&mut f.arrow_scale, 0.1..=5.0).text("arrow scale"));
            ui.add(egui::Slider::new(&mut f.barb_scale, 0.1..=10.0).text("barb scale"));
            ui.checkbox(&mut f.color_by_flux, "colour by dominant flux");
            ui.label("seed plane (drag the handle in the view)");
            let p = &mut f.seeds;
            ui.horizontal(|ui| {
                let label = ui.label("centre");
                for c in &mut p.center {
                    ui.add(egui::DragValue::new(c).speed(0.002))
                        .labelled_by(label.id);
                }
            });
            ui.horizontal(|ui| {
                let label = ui.label("normal");
                for c in &mut p.normal {
                    ui.add(egui::DragValue::new(c).speed(0.01).range(-1.0..=1.0))
                        .labelled_by(label.id);
                }
            });
            if p.normal.iter().all(|&c| c == 0.0) {
                p.normal = [0.0, 0.0, 1.0];
            }
            ui.horizontal(|ui| {
                let label = ui.label("size");
                for c in &mut p.size {
                    ui.add(egui::DragValue::new(c).speed(0.002).range(0.001..=10.0))
                        .labelled_by(label.id);
                }
            });
            ui.horizontal(|ui| {
                let label = ui.label("seeds");
                for n in &mut p.resolution {
                    ui.add(egui::DragValue::new(n).range(1..=256))
                        .labelled_by(label.id);
                }
            });
        });
    state.note_open("Stream feathers", &shown);
}

/// The seed plane's outline and a handle at its centre, drawn over the scene; dragging the
/// handle moves the centre parallel to the screen.
fn seed_handle(ctx: &egui::Context, settings: &mut Settings, info: &PanelInfo<'_>) {
    let ppp = info.pixels_per_point.max(1e-3);
    let screen = Vec2::new(info.size.0 as f32, info.size.1 as f32) / ppp;
    let cam = &info.camera;
    let view_proj = cam.projection(screen.x / screen.y.max(1.0)) * cam.view();
    let project = |p: Vec3| -> Option<egui::Pos2> {
        let c = view_proj * p.extend(1.0);
        (c.w > 1e-6).then(|| {
            let n = c.truncate() / c.w;
            egui::pos2((0.5 + 0.5 * n.x) * screen.x, (0.5 - 0.5 * n.y) * screen.y)
        })
    };
    let plane = &settings.feathers.seeds;
    let center = Vec3::from(plane.center);
    // The plane's edge vectors (scaled by its size), as the tracer seeds it.
    let (_, u, v) = crate::feathers::trace::seed_axes(plane);
    let (hu, hv) = (0.5 * u.as_vec3(), 0.5 * v.as_vec3());
    let corners = [
        center - hu - hv,
        center + hu - hv,
        center + hu + hv,
        center - hu + hv,
    ];
    let Some(c) = project(center) else { return };
    let painter = ctx.layer_painter(egui::LayerId::new(
        egui::Order::Background,
        egui::Id::unique("seed plane"),
    ));
    let outline: Option<Vec<egui::Pos2>> = corners.iter().map(|&q| project(q)).collect();
    let colour = egui::Color32::from_rgb(255, 200, 60);
    if let Some(mut outline) = outline {
        outline.push(outline[0]);
        painter.add(egui::Shape::dashed_line(
            &outline,
            egui::Stroke::new(1.5, colour),
            6.0,
            4.0,
        ));
    }
    let area = egui::Area::new(egui::Id::unique("seed handle"))
        .fixed_pos(c - egui::vec2(9.0, 9.0))
        .order(egui::Order::Middle)
        .show(ctx, |ui| {
            let (rect, response) =
                ui.allocate_exact_size(egui::vec2(18.0, 18.0), egui::Sense::drag());
            let active = response.hovered() || response.dragged();
            ui.painter().circle(
                rect.center(),
                if active { 8.0 } else { 6.0 },
                colour.gamma_multiply(0.6),
                egui::Stroke::new(2.0, colour),
            );
            response.on_hover_text("seed plane: drag to move")
        });
    let response = area.inner;
    if response.dragged() {
        let d = response.drag_delta();
        // World length of one point at the centre's depth.
        let forward = (cam.target - cam.eye).normalize_or(Vec3::NEG_Z);
        let right = forward.cross(cam.up).normalize_or(Vec3::X);
        let up = right.cross(forward);
        let depth = (center - cam.eye).dot(forward).max(1e-4);
        let per_point = 2.0 * depth * (0.5 * cam.fov_deg.to_radians()).tan() / screen.y.max(1.0);
        let moved = center + per_point * (d.x * right - d.y * up);
        settings.feathers.seeds.center = moved.to_array();
    }
}

fn statistics(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    state: &mut PanelState,
    info: &PanelInfo<'_>,
    actions: &mut Vec<Action>,
) {
    let shown = egui::CollapsingHeader::new("Statistics")
        .default_open(state.starts_open("Statistics", false))
        .show(ui, |ui| {
            let fps = if info.frame_ms > 0.0 {
                1e3 / info.frame_ms
            } else {
                0.0
            };
            ui.horizontal(|ui| {
                ui.label(format!("{fps:.1} fps ({:.1} ms per frame)", info.frame_ms));
                ui.checkbox(&mut settings.view.vsync, "vsync");
            });
            ui.add(
                egui::Slider::new(&mut settings.view.render_scale, 0.25..=1.0).text("render scale"),
            )
            .on_hover_text(
                "renders the scene smaller and scales it up, for slow GPUs (1 = as headless)",
            );
            if info.simulated {
                ui.label(format!("{:.0} solver steps/s", info.status.steps_per_s));
            }
            if let Some((start, now)) = &info.water {
                water_balance(ui, start, now);
            }
            ui.checkbox(&mut state.plots_open, "Plots")
                .on_hover_text("density error, Δt, iterations, steps/s and times over the session");
            if info.pass_times.is_empty() {
                ui.small(if info.timestamps {
                    "GPU pass times: waiting for the first readback"
                } else {
                    "GPU pass times: this adapter has no timestamp queries"
                });
            } else {
                egui::Grid::new("pass times").striped(true).show(ui, |ui| {
                    for t in info.pass_times {
                        ui.label(t.pass);
                        ui.label(format!("{:.2} ms", t.ms));
                        ui.end_row();
                    }
                });
            }
            if let (Some(c), true) = (info.counters, settings.render.mode.ray_cast()) {
                let v = &settings.render.volume;
                let b = v.bundle as u64;
                let full = c.non_empty_cells as u64 * v.samples_per_cell as u64;
                ui.label(format!(
                    "{} non-empty cells · {} samples ({} per ray bundle)",
                    c.non_empty_cells,
                    c.bundle_samples as u64 * b * b,
                    c.bundle_samples
                ));
                if full > 0 {
                    ui.label(format!(
                        "samples vs full rate ≈ {:.1} % (D_z per non-empty cell)",
                        100.0 * c.bundle_samples as f64 / full as f64
                    ));
                }
            }
            let measurable = settings.render.mode.ray_cast();
            if ui
                .add_enabled(measurable, egui::Button::new("measure against full rate"))
                .on_hover_text("renders this frame at E_I and at full rate, side by side")
                .clicked()
            {
                actions.push(Action::Measure);
            }
            match &state.measurement {
                Some(Ok(m)) => {
                    ui.label(format!(
                        "E_I {:.4}: {:.1} ms vs full rate {:.1} ms, speed-up {:.2}x",
                        m.error_tolerance, m.adaptive_ms, m.full_ms, m.speedup
                    ));
                    ui.label(format!(
                        "samples {:.1} % · particle reads {:.1} % of full rate",
                        100.0 * m.samples_ratio,
                        100.0 * m.reads_ratio
                    ));
                    ui.label(format!(
                        "error vs full rate: max {:.4}, mean {:.5}{}",
                        m.max_error,
                        m.mean_error,
                        if m.error_tolerance > 0.0 && m.max_error <= m.error_tolerance {
                            " (within E_I)"
                        } else {
                            ""
                        }
                    ));
                    ui.label(format!("{} non-empty cells:", m.non_empty_cells));
                    for (class, share) in &m.class_share {
                        ui.small(format!("  {class}: {:.1} %", 100.0 * share));
                    }
                }
                Some(Err(e)) => {
                    ui.colored_label(egui::Color32::LIGHT_RED, e);
                }
                None => {}
            }
        });
    state.note_open("Statistics", &shown);
}

/// The water in its three places (ch. 4) and the total's change since the start.
fn water_balance(ui: &mut egui::Ui, start: &WaterRecord, now: &WaterRecord) {
    egui::Grid::new("water balance")
        .striped(true)
        .show(ui, |ui| {
            for (label, kg) in [
                ("liquid", now.liquid_kg),
                ("vapour", now.vapour_kg),
                ("films", now.film_kg),
                ("total water", now.total_kg),
            ] {
                ui.label(label);
                ui.label(format!("{:.6} g", kg * 1e3));
                ui.end_row();
            }
        });
    let change = if start.total_kg > 0.0 {
        (now.total_kg - start.total_kg) / start.total_kg
    } else {
        0.0
    };
    ui.small(format!(
        "total {:+.2e} of the start's · {} particles, {} emitted{}",
        change,
        now.particles,
        now.emitted,
        if now.emission_dropped > 0 {
            format!(
                ", {} emissions dropped (no room: raise phase.extra_particles)",
                now.emission_dropped
            )
        } else {
            String::new()
        }
    ))
    .on_hover_text(
        "liquid particles + vapour in the air cells + films in the texels; only open air faces \
         and inlets change the total",
    );
}

fn camera(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    state: &mut PanelState,
    actions: &mut Vec<Action>,
) {
    let shown = egui::CollapsingHeader::new("Camera")
        .default_open(state.starts_open("Camera", false))
        .show(ui, |ui| {
            ui.small("left drag: orbit · right or middle drag, or shift+drag: pan · wheel: zoom");
            ui.horizontal(|ui| {
                if ui.button("reset").on_hover_text("Home").clicked() {
                    actions.push(Action::ResetCamera);
                }
                if ui.button("add keyframe").clicked() {
                    actions.push(Action::AddKeyframe);
                }
                if ui.button("clear").clicked() {
                    actions.push(Action::ClearKeyframes);
                }
            });
            let cam = &settings.camera;
            ui.label(if let Some(f) = &cam.file {
                format!("path: file {f}")
            } else if !cam.keyframes.is_empty() {
                format!(
                    "path: {} keyframes over {:.2} s",
                    cam.keyframes.len(),
                    cam.keyframes.last().map_or(0.0, |k| k.time)
                )
            } else if cam.orbit.is_some() {
                "path: orbit".into()
            } else {
                "path: default orbit".into()
            });
            ui.checkbox(
                &mut settings.view.follow_path,
                "follow the path while playing",
            );
            ui.horizontal(|ui| {
                let label = ui.label("file");
                ui.add(egui::TextEdit::singleline(&mut state.camera_file).desired_width(130.0))
                    .labelled_by(label.id);
                if ui.button("save").clicked() {
                    actions.push(Action::SaveCameraPath);
                }
                if ui.button("load").clicked() {
                    actions.push(Action::LoadCameraPath);
                }
                if ui
                    .button("Open…")
                    .on_hover_text("choose a camera-path file")
                    .clicked()
                {
                    actions.push(Action::OpenCameraDialog);
                }
            });
        });
    state.note_open("Camera", &shown);
}

fn capture(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    state: &mut PanelState,
    info: &PanelInfo<'_>,
    actions: &mut Vec<Action>,
) {
    let shown = egui::CollapsingHeader::new("Capture")
        .default_open(state.starts_open("Capture", true))
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                let label = ui.label("folder");
                ui.add(
                    egui::TextEdit::singleline(&mut settings.view.capture_dir).desired_width(150.0),
                )
                .labelled_by(label.id);
            });
            ui.horizontal(|ui| {
                if ui.button("Screenshot").on_hover_text("S").clicked() {
                    actions.push(Action::Screenshot);
                }
                let recording = info.recording.is_some();
                let label = if recording {
                    "Stop recording"
                } else {
                    "Record"
                };
                if ui.button(label).on_hover_text("R").clicked() {
                    actions.push(Action::ToggleRecording);
                }
            });
            ui.horizontal(|ui| {
                ui.radio_value(&mut settings.view.record, RecordFormat::Png, "PNG sequence");
                ui.add_enabled_ui(state.ffmpeg, |ui| {
                    ui.radio_value(&mut settings.view.record, RecordFormat::Mp4, "MP4");
                })
                .response
                .on_disabled_hover_text(crate::video::NO_FFMPEG);
            });
            if !state.ffmpeg {
                ui.small("MP4 needs ffmpeg on PATH (not found)");
            }
            if settings.view.record == RecordFormat::Mp4 {
                video(ui, &mut settings.output.video);
            }
            if let Some((to, frames)) = &info.recording {
                ui.colored_label(
                    egui::Color32::LIGHT_RED,
                    format!("recording: {frames} frames to {to}"),
                );
            }
            ui.separator();
            ui.horizontal(|ui| {
                let label = ui.label("file");
                ui.add(egui::TextEdit::singleline(&mut state.scene_file).desired_width(130.0))
                    .labelled_by(label.id);
                if ui
                    .button("save scene")
                    .on_hover_text(
                        "settings and camera as a scene file: `sphlux --headless --scene FILE` \
                         renders this frame",
                    )
                    .clicked()
                {
                    actions.push(Action::SaveScene);
                }
            });
        });
    state.note_open("Capture", &shown);
}

/// `output.video`: the MP4's encoder, quality and clock.
fn video(ui: &mut egui::Ui, v: &mut VideoSettings) {
    egui::ComboBox::from_label("codec")
        .selected_text(v.codec.name())
        .show_ui(ui, |ui| {
            for c in VideoCodec::ALL {
                ui.selectable_value(&mut v.codec, c, c.name());
            }
        })
        .response
        .on_hover_text("lossless keeps stream feathers' thin colour lines exact (large files)");
    ui.add_enabled(
        v.codec != VideoCodec::Lossless,
        egui::Slider::new(&mut v.crf, 0..=51).text("crf (lower = better)"),
    );
    ui.checkbox(&mut v.yuv444, "full colour (yuv444)")
        .on_hover_text("4:4:4 keeps one-pixel colour lines; fewer players take it");
    ui.horizontal(|ui| {
        ui.label("clock");
        ui.radio_value(&mut v.clock, VideoClock::Simulated, "simulated")
            .on_hover_text("frame n shows scene time n / fps: plays at scene speed");
        ui.radio_value(&mut v.clock, VideoClock::Real, "real")
            .on_hover_text("frame n shows what the screen showed n / fps after the start");
    });
}
