// PCISPH (Solenthaler & Pajarola 2009), step 1 of an iteration: predict positions
// x* = x + Δt (v* + Δt a_p), the number density there, and correct the pressure by the signed
// compression, p ← max(p + δ (ρ* − ρ0), 0), δ = 1 / (2 Δt² v² K) from the prototype
// neighbourhood. Only compression counts as error: per-workgroup sums (added up in a fixed
// order by sph_pcisph_control.wgsl) and an atomic maximum.
//!include common/kernels.wgsl
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> state: StepState;
@group(0) @binding(2) var<storage, read> cells: array<u32>;
@group(0) @binding(3) var<storage, read> boundary_cells: array<u32>;
@group(0) @binding(4) var<storage, read> boundary: array<vec2<u32>>;
@group(0) @binding(5) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> v_star: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> a_pressure: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> fields: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read_write> partials: array<f32>;
@group(0) @binding(11) var<storage, read_write> reduce: Reduce;
// Boundary volumes V_b (Akinci et al. 2012), beside the packed positions.
@group(0) @binding(12) var<storage, read> boundary_volume: array<f32>;
// The live particle count (first word of ParticleBuffers::live): the bound of this pass.
@group(0) @binding(13) var<storage, read> live: array<u32>;

//!include common/sph_grid.wgsl
//!include common/sph_boundary_grid.wgsl

var<workgroup> sums: array<f32, WG>;

fn predicted(j: u32) -> vec3<f32> {
    let dt = state.dt;
    var ap = vec3<f32>(0.0);
    // Iteration 0 has no pressure yet (the buffer still holds the normals).
    if state.iteration > 0u {
        ap = a_pressure[j].xyz;
    }
    return position[j].xyz + dt * (v_star[j].xyz + dt * ap);
}

@compute @workgroup_size(WG)
fn predict(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let i = linear_id(gid, groups);
    var err = 0.0;
    if i < live[0] {
        let h = params.h;
        let xi = predicted(i);
        let c = cell_of(position[i].xyz);
        var n = 0.0;
        for (var dz = -1; dz <= 1; dz++) {
            for (var dy = -1; dy <= 1; dy++) {
                let r = fluid_row(c, dy, dz);
                for (var j = r.x; j < r.y; j++) {
                    let d = xi - predicted(j);
                    n += position[j].w * params.rest_volume * w_poly6(dot(d, d), h);
                }
                let rb = boundary_row(c, dy, dz);
                for (var b = rb.x; b < rb.y; b++) {
                    let d = xi - boundary_position(b);
                    n += boundary_volume[b] * w_poly6(dot(d, d), h);
                }
            }
        }
        let rho0 = params.materials[bitcast<u32>(velocity[i].w)].rest_density;
        let signed = rho0 * n - rho0;
        let delta = params.delta_dt2 / (state.dt * state.dt);
        fields[i].y = max(fields[i].y + delta * signed, 0.0);
        err = max(signed, 0.0) / rho0;
        atomicMax(&reduce.err_max, bitcast<u32>(err));
    }
    // Fixed-order tree sum of the workgroup's errors.
    sums[t] = err;
    workgroupBarrier();
    for (var o = WG / 2u; o > 0u; o = o / 2u) {
        if t < o {
            sums[t] += sums[t + o];
        }
        workgroupBarrier();
    }
    if t == 0u {
        partials[wid.x + wid.y * groups.x] = sums[0];
    }
}
