// The camera of every pass that draws in world space (particles, bounds, feathers).
// Keep in sync with `CameraUniform` in src/render/particles.rs.
struct Camera {
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
    // x, y: target size in pixels; z, w: 1 / size.
    viewport: vec4<f32>,
}
