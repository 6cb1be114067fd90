//! Mouse input of the window: orbiting, panning and zooming the camera where the pointer is
//! not over the panels.

use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::keyboard::ModifiersState;

use crate::camera::OrbitController;

pub struct CameraInput {
    pub orbit: OrbitController,
    /// The camera the scene starts with ("reset camera").
    pub home: OrbitController,
    /// The mouse button dragging the camera, if any.
    drag: Option<MouseButton>,
    modifiers: ModifiersState,
    pub cursor: Option<(f64, f64)>,
}

impl CameraInput {
    pub fn new(home: OrbitController) -> Self {
        Self {
            orbit: home.clone(),
            home,
            drag: None,
            modifiers: ModifiersState::empty(),
            cursor: None,
        }
    }

    /// Starts again from `home`.
    pub fn set_home(&mut self, home: OrbitController) {
        self.orbit = home.clone();
        self.home = home;
    }

    /// Handles a window event; `on_ui` says whether egui took it or the pointer is over the
    /// panels (then it does not move the camera). `height` is the window height in pixels.
    pub fn handle(&mut self, event: &WindowEvent, on_ui: bool, height: f32) {
        match event {
            WindowEvent::ModifiersChanged(m) => self.modifiers = m.state(),
            WindowEvent::MouseInput { state, button, .. } => {
                if *state == ElementState::Pressed {
                    if !on_ui {
                        self.drag = Some(*button);
                    }
                } else if self.drag == Some(*button) {
                    self.drag = None;
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (Some(button), Some((x, y))) = (self.drag, self.cursor) {
                    let (dx, dy) = ((position.x - x) as f32, (position.y - y) as f32);
                    let pan = matches!(button, MouseButton::Right | MouseButton::Middle)
                        || self.modifiers.shift_key();
                    if pan {
                        self.orbit.pan(dx, dy, height);
                    } else if button == MouseButton::Left {
                        self.orbit.drag(dx, dy);
                    }
                }
                self.cursor = Some((position.x, position.y));
            }
            WindowEvent::MouseWheel { delta, .. } if !on_ui => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => *y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.orbit.zoom(lines);
            }
            _ => {}
        }
    }
}
