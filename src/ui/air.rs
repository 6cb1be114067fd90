//! The Air panel (dissertation ch. 4): every `air.*` setting. Drawn only while `air.enabled`
//! (a scene's `[air]` or `--set air.enabled=true`), so scenes without air keep their panels.
//! Edits marked "restarts" change the grid (its size, faces, the number of inlets) or the
//! air's heat capacity (ρ_air, C_air, κ_air; see
//! [`AirSettings::needs_restart`]); the rest apply to the running air.

use crate::settings::{
    AirInletSettings, AirSettings, FaceKind, InletShapeSettings, Settings, FACE_NAMES,
};

const TITLE: &str = "Air";

fn log_slider(ui: &mut egui::Ui, v: &mut f32, range: std::ops::RangeInclusive<f32>, text: &str) {
    ui.add(
        egui::Slider::new(v, range)
            .logarithmic(true)
            .smallest_positive(1e-9)
            .text(text),
    );
}

/// An optional value: a checkbox "auto" (None) or a slider.
fn optional(
    ui: &mut egui::Ui,
    v: &mut Option<f32>,
    auto: f32,
    range: std::ops::RangeInclusive<f32>,
    text: &str,
    hint: &str,
) {
    ui.horizontal(|ui| {
        let mut is_auto = v.is_none();
        if ui
            .checkbox(&mut is_auto, "auto")
            .on_hover_text(hint)
            .changed()
        {
            *v = if is_auto { None } else { Some(auto) };
        }
        match v {
            Some(x) => log_slider(ui, x, range, text),
            None => {
                ui.label(format!("{text}: {auto:.4}"));
            }
        }
    });
}

fn vector(ui: &mut egui::Ui, label: &str, v: &mut [f32; 3], speed: f64) {
    ui.horizontal(|ui| {
        let l = ui.label(label);
        for c in v.iter_mut() {
            ui.add(egui::DragValue::new(c).speed(speed))
                .labelled_by(l.id);
        }
    });
}

/// The Air section; `sections` remembers which sections are open (`PanelState::sections`).
pub fn panel(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    sections: &mut std::collections::BTreeMap<String, bool>,
) {
    if !settings.air.enabled {
        return;
    }
    let h = settings.simulation.particle_spacing * settings.simulation.smoothing_ratio;
    let gravity = glam::Vec3::from(settings.simulation.gravity).length();
    let (lo, hi) = crate::scene::scene_bounds(settings);
    let centre = (0.5 * (lo + hi)).to_array();
    let open = sections.get(TITLE).copied().unwrap_or(false);
    let shown = egui::CollapsingHeader::new(TITLE)
        .default_open(open)
        .show(ui, |ui| {
            body(ui, &mut settings.air, h, gravity, centre);
            // How the air is drawn (`render.air`): here, beside what it simulates.
            air_rendering(ui, &mut settings.render.air);
        });
    sections.insert(TITLE.to_string(), shown.openness > 0.5);
}

fn body(ui: &mut egui::Ui, air: &mut AirSettings, h: f32, gravity: f32, centre: [f32; 3]) {
    ui.checkbox(&mut air.enabled, "simulate the air (restarts)");
    ui.label("grid (restarts)");
    let mut fixed = air.cell_size.is_some();
    ui.horizontal(|ui| {
        if ui
            .checkbox(&mut fixed, "cell size")
            .on_hover_text("off: the cell size follows from the most cells along the longest axis")
            .changed()
        {
            air.cell_size = fixed.then_some(2.0 * h);
        }
        match &mut air.cell_size {
            Some(dx) => {
                let mut k = (*dx / h).round().max(2.0) as u32;
                if ui
                    .add(egui::Slider::new(&mut k, 2..=16).text("× h"))
                    .changed()
                {
                    *dx = k as f32 * h;
                }
            }
            None => {
                ui.add(
                    egui::Slider::new(&mut air.cells, 4..=crate::settings::MAX_AIR_CELLS_PER_AXIS)
                        .text("most cells"),
                );
            }
        }
    });
    ui.horizontal_wrapped(|ui| {
        for name in FACE_NAMES {
            let Some(face) = air.boundary.get_mut(name) else {
                continue;
            };
            let mut is_open = *face == FaceKind::Open;
            if ui
                .checkbox(&mut is_open, name)
                .on_hover_text("open face (restarts)")
                .changed()
            {
                *face = if is_open {
                    FaceKind::Open
                } else {
                    FaceKind::Closed
                };
            }
        }
    });
    ui.label("air");
    ui.add(egui::Slider::new(&mut air.temperature, -20.0..=60.0).text("T °C (initial, ambient)"));
    ui.add(egui::Slider::new(&mut air.relative_humidity, 0.0..=1.0).text("RH (initial)"));
    log_slider(ui, &mut air.density, 0.1..=10.0, "ρ_air kg/m³ (restarts)");
    log_slider(
        ui,
        &mut air.heat_capacity,
        100.0..=10_000.0,
        "C_air J/(kg·K) (restarts)",
    );
    log_slider(
        ui,
        &mut air.heat_conductivity,
        1e-3..=10.0,
        "κ_air W/(m·K) (restarts)",
    );
    let derived = air.heat_conductivity / (air.density * air.heat_capacity);
    optional(
        ui,
        &mut air.heat_diffusivity,
        derived,
        1e-7..=1e-1,
        "heat diffusivity m²/s",
        "auto: κ_air / (ρ_air C_air)",
    );
    log_slider(ui, &mut air.vapour_diffusivity, 1e-7..=1e-1, "D_v m²/s");
    ui.label("forces (Eq. 4.3)");
    ui.add(egui::Slider::new(&mut air.buoyancy.alpha, -10.0..=10.0).text("α (vapour) m⁴/(kg·s²)"));
    let boussinesq = gravity / (air.temperature + 273.15).max(1.0);
    optional(
        ui,
        &mut air.buoyancy.beta,
        boussinesq,
        1e-4..=10.0,
        "β (heat) m/(s²·K)",
        "auto: |g| / T_amb in kelvin",
    );
    ui.add(egui::Slider::new(&mut air.vorticity, 0.0..=2.0).text("vorticity ε"));
    ui.label("pressure projection");
    log_slider(
        ui,
        &mut air.pressure.tolerance,
        1e-8..=1e-1,
        "tolerance ‖r‖/‖b‖",
    );
    ui.add(egui::Slider::new(&mut air.pressure.max_iterations, 1..=2000).text("max CG iterations"));
    let (t, rh) = (air.temperature, air.relative_humidity);
    let mut remove = None;
    for (i, inlet) in air.inlets.iter_mut().enumerate() {
        egui::CollapsingHeader::new(format!("inlet {i}"))
            .default_open(false)
            .show(ui, |ui| {
                inlet_ui(ui, inlet, t, rh);
                if ui.small_button("remove (restarts)").clicked() {
                    remove = Some(i);
                }
            });
    }
    if let Some(i) = remove {
        air.inlets.remove(i);
    }
    if air.inlets.len() < crate::settings::MAX_LIST_ENTRIES
        && ui
            .button("add inlet (restarts)")
            .on_hover_text("a box of two cells' edge at the scene's centre, blowing upwards")
            .clicked()
    {
        let dx = air.cell_size.unwrap_or(2.0 * h);
        air.inlets.push(AirInletSettings {
            shape: InletShapeSettings::Box {
                min: centre.map(|c| c - dx),
                max: centre.map(|c| c + dx),
            },
            velocity: [0.0, 0.1, 0.0],
            temperature: None,
            relative_humidity: None,
        });
    }
}

fn inlet_ui(ui: &mut egui::Ui, inlet: &mut AirInletSettings, t: f32, rh: f32) {
    match &mut inlet.shape {
        InletShapeSettings::Box { min, max } => {
            vector(ui, "min m", min, 0.002);
            vector(ui, "max m", max, 0.002);
            for k in 0..3 {
                max[k] = max[k].max(min[k] + 1e-4);
            }
        }
        InletShapeSettings::Disc {
            center,
            normal,
            radius,
        } => {
            vector(ui, "centre m", center, 0.002);
            vector(ui, "normal", normal, 0.01);
            if normal.iter().all(|&c| c == 0.0) {
                *normal = [0.0, 1.0, 0.0];
            }
            log_slider(ui, radius, 1e-3..=1.0, "radius m");
        }
    }
    vector(ui, "velocity m/s", &mut inlet.velocity, 0.005);
    let mut own_t = inlet.temperature.is_some();
    ui.horizontal(|ui| {
        if ui.checkbox(&mut own_t, "own T").changed() {
            inlet.temperature = own_t.then_some(t);
        }
        match &mut inlet.temperature {
            Some(v) => {
                ui.add(egui::Slider::new(v, -20.0..=100.0).text("°C"));
            }
            None => {
                ui.label(format!("the air's, {t} °C"));
            }
        }
    });
    let mut own_rh = inlet.relative_humidity.is_some();
    ui.horizontal(|ui| {
        if ui.checkbox(&mut own_rh, "own RH").changed() {
            inlet.relative_humidity = own_rh.then_some(rh);
        }
        match &mut inlet.relative_humidity {
            Some(v) => {
                ui.add(egui::Slider::new(v, 0.0..=1.0).text("RH"));
            }
            None => {
                ui.label(format!("the air's, {rh:.2}"));
            }
        }
    });
}

/// The air ray caster's settings (`render.air`, ch. 4), drawn in the Air panel (which is shown
/// only when the scene simulates air, so the default panels stay as they are).
fn air_rendering(ui: &mut egui::Ui, a: &mut crate::settings::AirRenderSettings) {
    use crate::settings::AirQuantity;
    egui::CollapsingHeader::new("air volume")
        .default_open(true)
        .show(ui, |ui| {
            egui::ComboBox::from_label("air quantity")
                .selected_text(a.quantity.label())
                .show_ui(ui, |ui| {
                    for q in AirQuantity::ALL {
                        ui.selectable_value(&mut a.quantity, q, q.label());
                    }
                });
            if a.quantity == AirQuantity::None {
                return;
            }
            egui::ComboBox::from_label("air colour map")
                .selected_text(a.colormap.clone())
                .show_ui(ui, |ui| {
                    for asset in crate::assets::TRANSFER_FUNCTIONS {
                        let name = crate::assets::stem(asset.path);
                        if ui.selectable_label(a.colormap == name, name).clicked() {
                            a.colormap = name.to_string();
                        }
                    }
                });
            ui.horizontal(|ui| {
                let mut manual = a.range != [0.0, 0.0];
                if ui.checkbox(&mut manual, "air range").changed() {
                    a.range = if manual {
                        a.quantity.preset_range()
                    } else {
                        [0.0, 0.0]
                    };
                }
                if manual {
                    let speed = ((a.range[1] - a.range[0]).abs() * 0.005).max(1e-4);
                    ui.add(egui::DragValue::new(&mut a.range[0]).speed(speed));
                    ui.add(egui::DragValue::new(&mut a.range[1]).speed(speed));
                    if a.range[1] < a.range[0] {
                        a.range[1] = a.range[0];
                    }
                } else {
                    let [lo, hi] = a.quantity.preset_range();
                    ui.small(format!("preset {lo} .. {hi}"));
                }
            });
            log_slider(ui, &mut a.absorption, 0.1..=1000.0, "air absorption 1/m");
            ui.add(egui::Slider::new(&mut a.step, 0.05..=4.0).text("air step (cells)"));
            if !a.opacity.is_empty() && ui.button("default opacity ramp").clicked() {
                a.opacity.clear();
            }
        });
}
