//! The one panel of the minimal window: render settings and statistics. Every control edits
//! the settings tree, so what is set here can be replayed with `--set`.

use crate::settings::{Quantity, Settings};

pub struct Stats<'a> {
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
            ui.small("drag: orbit · wheel: zoom");
        });
}
