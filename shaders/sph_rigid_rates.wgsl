// Heat rates of the dynamic solids (design note §2.3; Eq. 3.20; Alg. 4.1 line 4 "including
// rigid particles"): per boundary particle k of a solid with a dynamic temperature,
// dT_k/dt = Σ Q_kj / (m_k C_k), m_k = ρ_s V_k with the Akinci volume V_k, over
//   * the fluid particles j: the negative of sph_forces.wgsl's wall term, the same f32
//     expression from the same operands (x_j − x_k, V_j V_k, harmonic(κ_j, κ_k), T_k − T_j),
//     so that each pair is exactly antisymmetric (both sides gather, no float atomics);
//   * the other boundary particles l (static boundary grid, also of other boundaries):
//     2 harmonic(κ_k, κ_l) (T_l − T_k) V_k V_l |∇W|/r, antisymmetric by the commutativity of
//     every product; a fixed partner (thermostat) is a reservoir, an adiabatic one (κ = 0)
//     takes no part.
// All from the start-of-step temperatures (the sorted state B, boundary_thermal before
// sph_rigid_commit). Pair flows are scaled by min(1, τ/Δt) (setup::rigid_stable_dt) as in
// sph_forces.wgsl. Fixed particles (capacity 0) get rate 0. Dispatched through ARGS_RIGID
// (zero on a skipped step).
//!include common/kernels.wgsl
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> state: StepState;
@group(0) @binding(2) var<storage, read> cells: array<u32>;
@group(0) @binding(3) var<storage, read> boundary_cells: array<u32>;
@group(0) @binding(4) var<storage, read> boundary: array<vec2<u32>>;
@group(0) @binding(5) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> fields: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> temperature: array<f32>;
@group(0) @binding(9) var<storage, read> boundary_volume: array<f32>;
@group(0) @binding(10) var<storage, read> boundary_thermal: array<vec2<f32>>;
@group(0) @binding(11) var<storage, read> boundary_rigid: array<vec2<f32>>;
@group(0) @binding(12) var<storage, read_write> rate: array<f32>;

//!include common/sph_grid.wgsl
//!include common/sph_boundary_grid.wgsl

//!include common/sph_volume.wgsl

@compute @workgroup_size(WG)
fn rigid_rates(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let k = linear_id(gid, groups);
    if k >= params.boundary_count {
        return;
    }
    let capacity = boundary_rigid[k].x;
    if !(capacity > 0.0) {
        rate[k] = 0.0;
        return;
    }
    let h = params.h;
    let xk = boundary_position(k);
    let vk = boundary_volume[k];
    let th = boundary_thermal[k];
    let s = min(1.0, params.rigid_stable_dt / state.dt);
    let c = cell_of(xk);
    var gain = 0.0;
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            // Full rows (not the `near` spans: a boundary particle may lie outside its clamped
            // cell); they only add candidates beyond h.
            if th.y > 0.0 {
                let rr = fluid_row(c, dy, dz);
                for (var j = rr.x; j < rr.y; j++) {
                    let xib = position[j].xyz - boundary_position(k);
                    let r = length(xib);
                    if r >= h || r <= 0.0 {
                        continue;
                    }
                    let mj = params.materials[material_of(j)];
                    let lap = volume(j) * vk * grad_spiky_norm(r, h) / r;
                    var flow = 2.0 * harmonic(mj.heat_conductivity, th.y) * (th.x - temperature[j]) * lap;
                    flow = flow * s;
                    gain -= flow;
                }
            }
            let rb = boundary_row(c, dy, dz);
            for (var l = rb.x; l < rb.y; l++) {
                let tl = boundary_thermal[l];
                if l == k || !(tl.y > 0.0) {
                    continue;
                }
                let r = length(xk - boundary_position(l));
                if r >= h || r <= 0.0 {
                    continue;
                }
                let lap = vk * boundary_volume[l] * grad_spiky_norm(r, h) / r;
                gain += s * (2.0 * harmonic(th.y, tl.y) * (tl.x - th.x) * lap);
            }
        }
    }
    rate[k] = gain / capacity;
}
