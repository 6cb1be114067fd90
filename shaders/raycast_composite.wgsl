// Volume ray casting, step 8: the ray-cast image over what the frame drew before it. Blending
// (One, SrcAlpha) gives I + T · background.
//!include common/raycast.wgsl

@group(0) @binding(0) var<uniform> params: RaycastParams;
@group(0) @binding(1) var<storage, read> image: array<vec4<f32>>;

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the viewport.
    let uv = vec2<f32>(f32((vi << 1u) & 2u), f32(vi & 2u));
    return vec4<f32>(uv * 2.0 - vec2<f32>(1.0), 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<u32>(frag.xy);
    let v = image[min(p.y, params.size.y - 1u) * params.size.x + min(p.x, params.size.x - 1u)];
    return v;
}
