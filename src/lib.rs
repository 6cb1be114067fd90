//! sphlux: GPU SPH fluid transport with live visualisation, after Hochstetter (2018).
//!
//! Module map (the data flow and a table from the dissertation's equations to the code are in
//! `docs/architecture.md`):
//! - [`settings`]: the one serde settings tree (scene file, `--set`, panels) and its errors;
//! - [`scene`]: built-in scenes and sampling of fluid blocks into particles;
//! - [`camera`]: cameras, camera paths (keyframes, orbit) and the mouse orbit controller;
//! - [`gpu`]: adapter/device creation, readback, timing queries, shader loading;
//! - [`phase`]: the particle side of evaporation and condensation (ch. 4): particle
//!   adjustment (merging, redistribution);
//! - [`sim`]: the SPH solver of ch. 3 on the GPU, its CPU reference and set-up;
//! - [`bench`]: `sphlux bench ...` measurements;
//! - [`phase`]: evaporation and condensation of ch. 4 (texels, particles ↔ the air's vapour);
//! - [`feathers`]: stream feathers of ch. 6 (flux fields, decompositions, streamlines);
//! - [`render`]: the render seam `FrameRenderer::render(target, ...)` and its passes;
//! - [`headless`]: camera path → frames → PNG files + `run.json`;
//! - [`app`]: the interactive winit + egui window.

pub mod air;
pub mod app;
pub mod assets;
pub mod bench;
pub mod camera;
pub mod cli;
pub mod compare;
pub mod exit;
pub mod export;
pub mod feathers;
pub mod gpu;
pub mod headless;
pub mod interrupt;
pub mod output;
pub mod phase;
pub mod progress;
pub mod render;
pub mod runtime;
pub mod scene;
pub mod settings;
pub mod sim;
pub mod ui;
pub mod video;
