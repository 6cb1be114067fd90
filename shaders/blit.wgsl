// Copies the window's canvas (the frame as headless output renders it, panels included) onto
// the window surface: one full-screen triangle, one texel per pixel. The canvas is sRGB, so the
// load yields linear light and the sRGB surface view encodes it again: the bytes match.
// `fs_upscale` instead samples a smaller scene texture bilinearly (`view.render_scale` < 1).

@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var linear_sampler: sampler;

struct VsOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> VsOut {
    // (-1,-1), (3,-1), (-1,3): one triangle covering the screen.
    let x = f32((index << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(index & 2u) * 2.0 - 1.0;
    var out: VsOut;
    out.position = vec4<f32>(x, y, 0.0, 1.0);
    out.uv = vec2<f32>(0.5 * (x + 1.0), 0.5 * (1.0 - y));
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let size = textureDimensions(source);
    let p = min(vec2<u32>(in.position.xy), size - vec2<u32>(1u));
    return textureLoad(source, p, 0);
}

@fragment
fn fs_upscale(in: VsOut) -> @location(0) vec4<f32> {
    return textureSample(source, linear_sampler, in.uv);
}
