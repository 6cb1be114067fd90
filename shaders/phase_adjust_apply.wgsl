// Particle adjustment, step 3 (design note §2.11, A17), by the proposer i of an accepted pair
// (i, j), which alone touches both:
// - merge (w_i + w_j ≤ 1): w_n = w_i + w_j, x_n = (x_i w_i + x_j w_j) / w_n (Eq. 4.12), v, T,
//   c the same w-weighted averages (momentum, heat at equal C and dye conserved); j dead
//   (w = 0), dropped by the next step's grid build;
// - redistribute: the larger particle b gives Δw = w_b − (w_i + w_j)/2 to the smaller s,
//   whose v, T, c become (w_s q_s + Δw q_b) / (w_s + Δw); positions stay (A17).
//!include common/phase_adjust.wgsl

@group(0) @binding(0) var<storage, read> live: array<u32>;
@group(0) @binding(1) var<storage, read> accepted: array<u32>;
@group(0) @binding(2) var<storage, read_write> position: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> velocity: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> temperature: array<f32>;
@group(0) @binding(5) var<storage, read_write> concentration: array<f32>;

@compute @workgroup_size(ADJUST_WG)
fn apply(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = adjust_thread(gid, groups);
    if i >= live[0] {
        return;
    }
    let j = accepted[i];
    if j == ADJUST_NONE {
        return;
    }
    let pi = position[i];
    let pj = position[j];
    let vi = velocity[i];
    let vj = velocity[j];
    let wi = pi.w;
    let wj = pj.w;
    if wi + wj <= 1.0 {
        let w = wi + wj;
        position[i] = vec4<f32>((pi.xyz * wi + pj.xyz * wj) / w, w);
        velocity[i] = vec4<f32>((vi.xyz * wi + vj.xyz * wj) / w, vi.w);
        temperature[i] = (temperature[i] * wi + temperature[j] * wj) / w;
        concentration[i] = (concentration[i] * wi + concentration[j] * wj) / w;
        position[j] = vec4<f32>(pj.xyz, 0.0);
        return;
    }
    var b = i;
    var s = j;
    if wj > wi {
        b = j;
        s = i;
    }
    let wb = position[b].w;
    let ws = position[s].w;
    let half = 0.5 * (wb + ws);
    let dw = wb - half;
    let w = ws + dw;
    let vb = velocity[b];
    let vs = velocity[s];
    velocity[s] = vec4<f32>((vs.xyz * ws + vb.xyz * dw) / w, vs.w);
    temperature[s] = (temperature[s] * ws + temperature[b] * dw) / w;
    concentration[s] = (concentration[s] * ws + concentration[b] * dw) / w;
    // Both end at exactly the same weight (P2).
    position[s] = vec4<f32>(position[s].xyz, half);
    position[b] = vec4<f32>(position[b].xyz, half);
}
