//! The panels, the overlay that paints them over a frame, and the status types they show:
//! everything of the user interface that is not the window. Headless `--ui` frames and the
//! window draw the same panels; nothing here knows about winit.

pub mod air;
pub mod heat;
pub mod history;
pub mod overlay;
pub mod panel;
pub mod phase;
pub mod plots;
pub mod remembered;
pub mod status;

pub use history::History;
pub use overlay::UiOverlay;
pub use panel::{Action, PanelInfo, PanelState};
pub use remembered::Remembered;
pub use status::{Measurement, SimStatus};
