//! The one panel of the minimal window: render settings and statistics. Every control edits
//! the settings tree, so what is set here can be replayed with `--set`.

use crate::settings::{Quantity, Settings};

pub struct Stats<'a> {
    /// The solver runs (stream feathers need it).
    pub simulated: bool,
    pub particles: u32,
    pub frame_ms: f32,
    pub adapter: &'a str,
    pub scene: &'a str,
}

pub fn ui(ui: &mut egui::Ui, settings: &mut Settings, stats: &Stats<'_>) {
    egui::Window::new("sphlux")
        .default_pos([12.0, 12.0])
        .resizable(false)
        .show(ui.ctx(), |ui| {
            ui.label(format!("scene: {}", stats.scene));
            ui.label(format!(
                "{} particles · {:.1} ms/frame",
                stats.particles, stats.frame_ms
            ));
            ui.label(format!("adapter: {}", stats.adapter));
            ui.separator();
            let r = &mut settings.render;
            egui::ComboBox::from_label("colour by")
                .selected_text(r.color_by.label())
                .show_ui(ui, |ui| {
                    for q in Quantity::ALL {
                        ui.selectable_value(&mut r.color_by, q, q.label());
                    }
                });
            egui::ComboBox::from_label("colour map")
                .selected_text(r.colormap.clone())
                .show_ui(ui, |ui| {
                    for a in crate::assets::TRANSFER_FUNCTIONS {
                        let name = crate::assets::stem(a.path);
                        ui.selectable_value(&mut r.colormap, name.to_string(), name);
                    }
                });
            ui.add(egui::Slider::new(&mut r.particle_scale, 0.2..=3.0).text("particle size"));
            ui.add(egui::Slider::new(&mut r.ambient, 0.0..=1.0).text("ambient"));
            ui.add(egui::Slider::new(&mut r.specular, 0.0..=1.0).text("specular"));
            ui.checkbox(&mut r.show_boundaries, "show boundaries");
            feathers(ui, settings, stats);
            ui.small("drag: orbit · wheel: zoom");
        });
}

/// Stream feathers (dissertation ch. 6): every `feathers.*` setting.
fn feathers(ui: &mut egui::Ui, settings: &mut Settings, stats: &Stats<'_>) {
    use crate::feathers::decompose::FluxKind;
    egui::CollapsingHeader::new("stream feathers").show(ui, |ui| {
        let f = &mut settings.feathers;
        ui.add_enabled(
            stats.simulated,
            egui::Checkbox::new(&mut f.enabled, "show (retraced every frame)"),
        );
        if !stats.simulated {
            ui.small("needs simulation.enabled: the lines follow the solver's fluxes");
        }
        let label = |k: FluxKind| match k {
            FluxKind::Advective => "advective",
            FluxKind::DiffusiveMean => "diffusive (mean velocity)",
            FluxKind::DiffusiveMax => "diffusive (max velocity)",
            FluxKind::UnifiedMean => "unified mean (total)",
            FluxKind::UnifiedMax => "unified max velocity",
        };
        egui::ComboBox::from_label("flux")
            .selected_text(label(f.flux))
            .show_ui(ui, |ui| {
                for k in FluxKind::ALL {
                    ui.selectable_value(&mut f.flux, k, label(k));
                }
            });
        ui.add(egui::Slider::new(&mut f.duration, 0.05..=4.0).text("duration s"));
        ui.add(
            egui::Slider::new(&mut f.step, 0.001..=0.05)
                .logarithmic(true)
                .text("step s"),
        );
        ui.add(
            egui::Slider::new(&mut f.max_diffusive_speed, 0.001..=1.0)
                .logarithmic(true)
                .text("v_d max m/s"),
        );
        ui.add(egui::Slider::new(&mut f.epsilon, 0.0..=1.0).text("barb ε"));
        ui.add(
            egui::Slider::new(&mut f.tube_radius, 0.0005..=0.02)
                .logarithmic(true)
                .text("tube radius m"),
        );
        ui.add(egui::Slider::new(&mut f.arrow_scale, 0.1..=5.0).text("arrow scale"));
        ui.add(egui::Slider::new(&mut f.barb_scale, 0.1..=10.0).text("barb scale"));
        ui.checkbox(&mut f.color_by_flux, "colour by dominant flux");
        ui.label("seed plane");
        let p = &mut f.seeds;
        ui.horizontal(|ui| {
            ui.label("centre");
            for c in &mut p.center {
                ui.add(egui::DragValue::new(c).speed(0.002));
            }
        });
        ui.horizontal(|ui| {
            ui.label("normal");
            for c in &mut p.normal {
                ui.add(egui::DragValue::new(c).speed(0.01).range(-1.0..=1.0));
            }
        });
        if p.normal.iter().all(|&c| c == 0.0) {
            p.normal = [0.0, 0.0, 1.0];
        }
        ui.horizontal(|ui| {
            ui.label("size");
            for c in &mut p.size {
                ui.add(egui::DragValue::new(c).speed(0.002).range(0.001..=10.0));
            }
        });
        ui.horizontal(|ui| {
            ui.label("seeds");
            for n in &mut p.resolution {
                ui.add(egui::DragValue::new(n).range(1..=256));
            }
        });
    });
}
