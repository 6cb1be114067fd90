// Euler–Cromer integration (Eq. 3.14): v = v* + Δt a_p, x += Δt v, Q += Δt dQ/dt, written back
// to the particle state (in cell order). Particles leaving the domain are clamped to it, their
// outward velocity removed, and counted; the dye inlet then sets the concentration inside its
// sphere. Largest speed and acceleration for the next CFL time step, and blow-up detection
// (non-finite values, speeds above the limit), by atomics.
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> state: StepState;
@group(0) @binding(2) var<storage, read> b_position: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> b_velocity: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> b_concentration: array<f32>;
@group(0) @binding(5) var<storage, read> b_temperature: array<f32>;
// On entry: pressure acceleration, v*, dc/dt, dT/dt. On exit: the new state.
@group(0) @binding(6) var<storage, read_write> a_position: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> a_velocity: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> a_concentration: array<f32>;
@group(0) @binding(9) var<storage, read_write> a_temperature: array<f32>;
@group(0) @binding(10) var<storage, read_write> reduce: Reduce;
// The live particle count (first word of ParticleBuffers::live): the bound of this pass.
@group(0) @binding(11) var<storage, read> live: array<u32>;

@compute @workgroup_size(WG)
fn integrate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = linear_id(gid, groups);
    if i >= live[0] {
        return;
    }
    let dt = state.dt;
    let old = b_position[i];
    let v_old = b_velocity[i].xyz;
    var v = a_velocity[i].xyz + dt * a_position[i].xyz;
    let acc = length(v - v_old) / dt;
    var x = old.xyz + dt * v;
    let clamped = clamp(x, params.domain_min, params.domain_max);
    if any(clamped != x) {
        v = select(v, vec3<f32>(0.0), clamped != x);
        x = clamped;
        atomicAdd(&reduce.clamped, 1u);
    }
    let speed = length(v);
    var c = b_concentration[i] + dt * a_concentration[i];
    // The dye inlet holds the concentration inside its sphere (simulation.dye_source).
    if (params.body_flags & BODY_DYE) != 0u && distance(x, params.dye_center) < params.dye_radius {
        c = params.dye_value;
    }
    let temp = b_temperature[i] + dt * a_temperature[i];
    if !(is_finite(speed) && is_finite(x.x) && is_finite(x.y) && is_finite(x.z) && is_finite(c) && is_finite(temp)) {
        atomicMax(&reduce.bad, FAILURE_NON_FINITE);
    } else if speed > params.speed_limit {
        atomicMax(&reduce.bad, FAILURE_TOO_FAST);
    }
    a_position[i] = vec4<f32>(x, old.w);
    // w: the material index, as it came in.
    a_velocity[i] = vec4<f32>(v, b_velocity[i].w);
    a_concentration[i] = c;
    a_temperature[i] = temp;
    if is_finite(speed) {
        atomicMax(&reduce.v_max, bitcast<u32>(speed));
    }
    if is_finite(acc) {
        atomicMax(&reduce.a_max, bitcast<u32>(acc));
    }
}
