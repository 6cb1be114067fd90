//! The "Plots" window: the session's history (density error, Δt, PCISPH iterations, solver
//! steps/s, frame and GPU pass times) over simulated time or frame number, with a CSV export.

use egui_plot::{Legend, Line, Plot};

use super::history::{Axis, History, Series};

/// Draws the Plots window while `open`; true when "Save CSV" was clicked.
pub fn window(ctx: &egui::Context, open: &mut bool, history: &History, axis: &mut Axis) -> bool {
    let mut save = false;
    egui::Window::new("Plots")
        .open(open)
        .default_size([440.0, 620.0])
        .default_pos([340.0, 20.0])
        .show(ctx, |ui| {
            ui.horizontal(|ui| {
                ui.label("x:");
                ui.radio_value(axis, Axis::Time, "simulated time (s)");
                ui.radio_value(axis, Axis::Frame, "frame");
                if ui
                    .add_enabled(!history.is_empty(), egui::Button::new("Save CSV"))
                    .on_hover_text("writes plots_NNNN.csv to the capture folder")
                    .clicked()
                {
                    save = true;
                }
            });
            ui.small(format!("{} frames kept", history.len()));
            let axis = *axis;
            let group = egui::Id::unique("sphlux plots x");
            let plot =
                |ui: &mut egui::Ui, id: &str, unit: &str, lines: Vec<(String, Vec<[f64; 2]>)>| {
                    ui.label(id);
                    Plot::new(id)
                        .height(90.0)
                        .legend(Legend::default())
                        .link_axis(group, [true, false])
                        .y_axis_label(unit)
                        .show(ui, |p| {
                            for (name, points) in lines {
                                p.line(Line::new(name, points));
                            }
                        });
                };
            egui::ScrollArea::vertical().show(ui, |ui| {
                plot(
                    ui,
                    "density error",
                    "%",
                    vec![
                        (
                            "average".into(),
                            history.points(Series::AvgDensityError, axis),
                        ),
                        (
                            "maximum".into(),
                            history.points(Series::MaxDensityError, axis),
                        ),
                    ],
                );
                plot(
                    ui,
                    "time step Δt",
                    "ms",
                    vec![("Δt".into(), history.points(Series::Dt, axis))],
                );
                plot(
                    ui,
                    "PCISPH iterations",
                    "",
                    vec![(
                        "iterations".into(),
                        history.points(Series::Iterations, axis),
                    )],
                );
                plot(
                    ui,
                    "solver steps per second",
                    "1/s",
                    vec![("steps/s".into(), history.points(Series::StepsPerS, axis))],
                );
                let mut times = vec![("frame".to_string(), history.points(Series::FrameMs, axis))];
                times.extend(
                    history
                        .pass_names()
                        .iter()
                        .map(|p| (p.to_string(), history.pass_points(p, axis))),
                );
                plot(ui, "frame and GPU pass times", "ms", times);
            });
        });
    save
}
