// Texel temperatures (Eq. 3.12, CSPH; design note §2.4; Alg. 4.1 l. 14): per texel t of a
// dynamic solid, T_t = sum_k T_k V_k W(x_t - x_k, h) / sum_k V_k W over the static CSR list of
// its boundary's rigid particles within h (weights precomputed at set-up); a texel of a fixed
// wall, or without neighbours, takes its boundary's temperature. A pure gather of the current
// T_k: rerunning it (a skipped step) changes nothing. Twin: TexelAtlas::texel_temperatures.

// Kept in sync with TexelTemperatureParams in src/phase/gpu/texel_temperature.rs.
struct TexelTemperatureParams {
    texel_count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: TexelTemperatureParams;
// The boundary of each texel.
@group(0) @binding(1) var<storage, read> texel_boundary: array<u32>;
// Per boundary: (temperature in degrees C, 1 = dynamic: gather T_k).
@group(0) @binding(2) var<storage, read> boundary_temperature: array<vec2<f32>>;
// CSR: texel t's neighbours are rigid_particle[rigid_start[t]..rigid_start[t + 1]].
@group(0) @binding(3) var<storage, read> rigid_start: array<u32>;
@group(0) @binding(4) var<storage, read> rigid_particle: array<u32>;
// V_k W(x_t - x_k, h) per entry.
@group(0) @binding(5) var<storage, read> rigid_weight: array<f32>;
// The solver's (T_k, kappa) per boundary particle, in its sorted order.
@group(0) @binding(6) var<storage, read> boundary_thermal: array<vec2<f32>>;
@group(0) @binding(7) var<storage, read_write> texel_temperature: array<f32>;

@compute @workgroup_size(TEXEL_WG)
fn texel_temperature_main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let t = gid.x + gid.y * groups.x * TEXEL_WG;
    if t >= params.texel_count {
        return;
    }
    let own = boundary_temperature[texel_boundary[t]];
    let a = rigid_start[t];
    let b = rigid_start[t + 1u];
    if own.y == 0.0 || a == b {
        texel_temperature[t] = own.x;
        return;
    }
    var num = 0.0;
    var den = 0.0;
    for (var e = a; e < b; e++) {
        let w = rigid_weight[e];
        num += w * boundary_thermal[rigid_particle[e]].x;
        den += w;
    }
    texel_temperature[t] = num / den;
}
