// Declarations shared by the stream feather passes (dissertation ch. 6). Rust twins:
// src/feathers/gpu_types.rs (keep in sync; tests/shaders.rs compares the layouts).
// Included through `//!include common/feathers.wgsl`.

// One traced point of a streamline: where it is, the decomposed flux it follows there
// (j = c · v, Sec. 6.3) and both fluxes (for the barbs and the colour).
struct StreamVertex {
    position: vec3<f32>,
    // Transported concentration c of the traced flux.
    concentration: f32,
    // Transport velocity v of the traced flux.
    velocity: vec3<f32>,
    // Integration time of this point since the seed (s).
    time: f32,
    // Advective flux j_a (Eq. 6.12) and diffusive flux j_d (Eq. 6.14) here.
    advective: vec3<f32>,
    _pad0: f32,
    diffusive: vec3<f32>,
    _pad1: f32,
}

// From the prelude (feathers::gpu_types::WGSL_CONSTANTS): FLUX_* (which flux a line follows,
// FluxKind in order) and BARB_EVERY (a barb may grow at every BARB_EVERY-th point of a line, at
// k % BARB_EVERY == 1).
