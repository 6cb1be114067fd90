// Boundary outlines: the edges of container and box boundaries and three great circles of each
// sphere, drawn as depth-tested lines. Line vertices come from src/render/bounds.rs
// (`boundary_lines`, the CPU side that tests project to check where lines land).

//!include common/camera.wgsl

// Keep in sync with `BoundsParams` in src/render/bounds.rs.
struct BoundsParams {
    // rgb: line colour in linear light; a unused.
    color: vec4<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;
@group(0) @binding(1) var<uniform> params: BoundsParams;

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return camera.proj * camera.view * vec4(position, 1.0);
}

@fragment
fn fs_main() -> @location(0) vec4<f32> {
    return vec4(params.color.rgb, 1.0);
}
