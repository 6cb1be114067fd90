// Particles as lit sphere impostors: one view-aligned quad per particle (instanced, 6 vertices,
// one instance per live particle from an indirect draw), shaded as a sphere with depth written
// per fragment. CPU twin: src/render/reference.rs.

//!include common/camera.wgsl

// Keep in sync with `ParticleParams` in src/render/particles.rs.
struct ParticleParams {
    // Impostor radius in metres.
    radius: f32,
    // 0 concentration, 1 temperature, 2 speed, 3 material.
    quantity: u32,
    range_min: f32,
    range_max: f32,
    // xyz: direction towards the light in view space (normalised); w: ambient fraction.
    light: vec4<f32>,
    // x: specular strength, y: shininess exponent; z, w unused.
    shading: vec4<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;
@group(0) @binding(1) var<uniform> params: ParticleParams;
@group(0) @binding(2) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> velocities: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> concentration: array<f32>;
@group(0) @binding(5) var<storage, read> temperature: array<f32>;
// 256 colours, linear RGB (a unused for now).
@group(0) @binding(7) var<storage, read> colormap: array<vec4<f32>>;
// The solver's fields (ρ, p, q, A): the density quantity.
@group(0) @binding(8) var<storage, read> fields: array<vec4<f32>>;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    // Position on the quad in units of the radius, in [-1, 1]².
    @location(0) uv: vec2<f32>,
    // Sphere centre in view space.
    @location(1) @interpolate(flat) center: vec3<f32>,
    // Quantity mapped to [0, 1].
    @location(2) @interpolate(flat) t: f32,
    // This particle's radius: the impostor radius times w^(1/3), so that a particle of mass
    // weight w (ch. 4: evaporating, merged, emitted) shows its volume; w <= 0 (dead) shows none.
    @location(3) @interpolate(flat) radius: f32,
}

fn quantity_value(i: u32) -> f32 {
    switch params.quantity {
        case 0u: { return concentration[i]; }
        case 1u: { return temperature[i]; }
        case 2u: { return length(velocities[i].xyz); }
        case 3u: { return f32(bitcast<u32>(velocities[i].w)); }
        // Without a solver the fields buffer holds one entry (1000 kg/m³).
        default: { return fields[min(i, arrayLength(&fields) - 1u)].x; }
    }
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, @builtin(instance_index) ii: u32) -> VsOut {
    var corners = array<vec2<f32>, 6>(
        vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(1.0, 1.0),
        vec2(-1.0, -1.0), vec2(1.0, 1.0), vec2(-1.0, 1.0),
    );
    let corner = corners[vi];
    let center = (camera.view * vec4(positions[ii].xyz, 1.0)).xyz;
    let span = max(params.range_max - params.range_min, 1e-12);
    let radius = params.radius * pow(clamp(positions[ii].w, 0.0, 1.0), 1.0 / 3.0);
    var out: VsOut;
    out.radius = radius;
    out.clip = camera.proj * vec4(center + vec3(corner * radius, 0.0), 1.0);
    out.uv = corner;
    out.center = center;
    out.t = clamp((quantity_value(ii) - params.range_min) / span, 0.0, 1.0);
    return out;
}

fn sample_colormap(t: f32) -> vec3<f32> {
    let x = clamp(t, 0.0, 1.0) * 255.0;
    let i = min(u32(floor(x)), 254u);
    let f = x - f32(i);
    return mix(colormap[i].rgb, colormap[i + 1u].rgb, f);
}

// Lambert with ambient plus a Blinn highlight for a viewer along +z (view space).
fn shade(n: vec3<f32>, base: vec3<f32>) -> vec3<f32> {
    let l = params.light.xyz;
    let ambient = params.light.w;
    let diffuse = max(dot(n, l), 0.0);
    let h = normalize(l + vec3(0.0, 0.0, 1.0));
    let spec = params.shading.x * pow(max(dot(n, h), 0.0), params.shading.y);
    return clamp(base * (ambient + (1.0 - ambient) * diffuse) + vec3(spec), vec3(0.0), vec3(1.0));
}

struct FsOut {
    @location(0) color: vec4<f32>,
    @builtin(frag_depth) depth: f32,
}

@fragment
fn fs_main(in: VsOut) -> FsOut {
    let d2 = dot(in.uv, in.uv);
    if d2 > 1.0 {
        discard;
    }
    let n = vec3(in.uv, sqrt(1.0 - d2));
    let surface = in.center + in.radius * n;
    let clip = camera.proj * vec4(surface, 1.0);
    var out: FsOut;
    out.color = vec4(shade(n, sample_colormap(in.t)), 1.0);
    out.depth = clamp(clip.z / clip.w, 0.0, 1.0);
    return out;
}
