// Explicit Euler of the dynamic solids' temperatures (design note §2.3): T_k += Δt dT_k/dt,
// after sph_forces.wgsl and sph_rigid_rates.wgsl have read the start-of-step T_k. Fixed
// particles (capacity 0) keep their temperature. Dispatched through ARGS_RIGID (zero on a
// skipped step).
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> state: StepState;
@group(0) @binding(2) var<storage, read> boundary_rigid: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> rate: array<f32>;
@group(0) @binding(4) var<storage, read_write> boundary_thermal: array<vec2<f32>>;

@compute @workgroup_size(WG)
fn rigid_commit(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let k = linear_id(gid, groups);
    if k >= params.boundary_count || !(boundary_rigid[k].x > 0.0) {
        return;
    }
    boundary_thermal[k].x = boundary_thermal[k].x + state.dt * rate[k];
}
