//! The Solid heat panel: every boundary's thermal settings (`boundaries.N.temperature`,
//! `heat_conductivity`, `thermal`, `density`, `heat_capacity`; Eq. 3.20, design note §2.3).
//! Drawn only when the scene exchanges heat with its solids (a boundary with a temperature or
//! a dynamic one) or simulates air, so the other scenes keep their panels. Every edit here
//! rebuilds the boundaries, so it restarts the scene.

use crate::settings::{Settings, Thermal};

const TITLE: &str = "Solid heat";

/// Whether the panel has anything to show for `settings`.
pub fn shown(settings: &Settings) -> bool {
    settings.air.enabled
        || settings.boundaries.iter().any(|b| {
            let t = b.thermal();
            t.temperature.is_some() || t.mode == Thermal::Dynamic
        })
}

/// The Solid heat section; `sections` remembers which sections are open.
pub fn panel(
    ui: &mut egui::Ui,
    settings: &mut Settings,
    sections: &mut std::collections::BTreeMap<String, bool>,
) {
    if !shown(settings) {
        return;
    }
    let open = sections.get(TITLE).copied().unwrap_or(false);
    let shown = egui::CollapsingHeader::new(TITLE)
        .default_open(open)
        .show(ui, |ui| {
            ui.small("every edit restarts the scene");
            for (i, b) in settings.boundaries.iter_mut().enumerate() {
                let kind = b.kind_name();
                ui.push_id(("solid heat", i), |ui| {
                    ui.separator();
                    ui.label(format!("boundaries.{i} ({kind})"));
                    let t = b.thermal_mut();
                    let mut holds = t.temperature.is_some();
                    let dynamic = *t.mode == Thermal::Dynamic;
                    let label = if dynamic {
                        "initial temperature"
                    } else {
                        "thermostat (else adiabatic)"
                    };
                    if ui.checkbox(&mut holds, label).changed() {
                        *t.temperature = holds.then_some(20.0);
                    }
                    if let Some(temperature) = t.temperature.as_mut() {
                        ui.add(egui::Slider::new(temperature, -20.0..=150.0).text("T °C"));
                    }
                    ui.add(
                        egui::Slider::new(t.conductivity, 1e-3..=500.0)
                            .logarithmic(true)
                            .text("κ_s W/(m·K)"),
                    );
                    let mut is_dynamic = dynamic;
                    if ui
                        .checkbox(&mut is_dynamic, "dynamic (its own temperature)")
                        .changed()
                    {
                        *t.mode = if is_dynamic {
                            if t.temperature.is_none() {
                                // A dynamic solid needs its initial temperature.
                                *t.temperature = Some(20.0);
                            }
                            Thermal::Dynamic
                        } else {
                            Thermal::Fixed
                        };
                    }
                    if *t.mode == Thermal::Dynamic {
                        ui.add(
                            egui::Slider::new(t.density, 1.0..=20_000.0)
                                .logarithmic(true)
                                .text("ρ_s kg/m³"),
                        );
                        ui.add(
                            egui::Slider::new(t.heat_capacity, 10.0..=10_000.0)
                                .logarithmic(true)
                                .text("C_s J/(kg·K)"),
                        );
                    }
                });
            }
        });
    sections.insert(TITLE.to_string(), shown.openness > 0.5);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_for_scenes_that_exchange_heat_with_solids_or_air() {
        let mut s = crate::scene::load("dam_break").unwrap().settings;
        assert!(!shown(&s));
        s.air.enabled = true;
        assert!(shown(&s));
        s.air.enabled = false;
        *s.boundaries[0].thermal_mut().mode = Thermal::Dynamic;
        assert!(shown(&s));
        let plume = crate::scene::load("warm_plume").unwrap().settings;
        assert!(shown(&plume));
    }
}
