//! The Evaporation panel (dissertation ch. 4, Sec. 4.4): every `phase.*` setting. Drawn only
//! while `air.enabled` (evaporation needs the air's vapour). All of them apply to the running
//! simulation, except `extra_particles`, which sizes the particle buffers (restarts).

use crate::settings::{PhaseSettings, Settings};

const TITLE: &str = "Evaporation and condensation";

fn log_slider(ui: &mut egui::Ui, v: &mut f64, range: std::ops::RangeInclusive<f64>, text: &str) {
    ui.add(
        egui::Slider::new(v, range)
            .logarithmic(true)
            .smallest_positive(1e-12)
            .text(text),
    );
}

/// The section; `sections` remembers which sections are open (`PanelState::sections`).
pub fn panel(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    sections: &mut std::collections::BTreeMap<String, bool>,
) {
    if !settings.air.enabled {
        return;
    }
    let open = sections.get(TITLE).copied().unwrap_or(false);
    let shown = egui::CollapsingHeader::new(TITLE)
        .default_open(open)
        .show(ui, |ui| body(ui, &mut settings.phase));
    sections.insert(TITLE.to_string(), shown.openness > 0.5);
}

fn body(ui: &mut egui::Ui, p: &mut PhaseSettings) {
    ui.checkbox(&mut p.enabled, "enabled")
        .on_hover_text("evaporate liquid into the air, condense vapour onto textured solids");
    ui.add_enabled_ui(p.enabled, |ui| {
        ui.label("Eq. 4.6: ṁ = A (a + b‖u‖)(p_sat(T) − p)");
        log_slider(ui, &mut p.a, 1e-10..=1e-4, "a (s/m)");
        log_slider(ui, &mut p.b, 1e-10..=1e-4, "b (s²/m², evaporation only)");
        log_slider(ui, &mut p.exaggeration, 1.0..=1e6, "exaggeration × a, b");
        let (a, b) = p.rates();
        ui.small(format!("effective a = {a:.3e} s/m, b = {b:.3e} s²/m²"));
        ui.add(
            egui::Slider::new(&mut p.min_weight, 0.0..=0.5)
                .text("vanish below weight")
                .fixed_decimals(3),
        );
        ui.separator();
        ui.checkbox(&mut p.merge, "merge and share (Eq. 4.12)");
        ui.add_enabled_ui(p.merge, |ui| {
            ui.add(egui::Slider::new(&mut p.merge_radius, 0.5..=3.0).text("partner radius (× s)"));
            ui.add(
                egui::Slider::new(&mut p.redistribute_threshold, 0.0..=1.0)
                    .text("share above |w_i − w_j|"),
            );
        });
        ui.separator();
        ui.checkbox(&mut p.emission, "films emit particles");
        ui.add_enabled_ui(p.emission, |ui| {
            ui.add(egui::Slider::new(&mut p.emit_weight, 0.0..=1.0).text("emit at (× a particle)"));
        });
        ui.add(egui::Slider::new(&mut p.wetting_time, 0.0..=5.0).text("wetting time (s)"));
        ui.add(egui::Slider::new(&mut p.film_density, 500.0..=2000.0).text("film density (kg/m³)"));
        ui.horizontal(|ui| {
            ui.label("extra particles (restarts)");
            ui.add(egui::DragValue::new(&mut p.extra_particles).range(0..=4_000_000));
        })
        .response
        .on_hover_text("room for emitted particles; 0 = one per seed");
    });
}
