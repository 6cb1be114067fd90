// Non-pressure accelerations and transport (Alg. 3.1 lines 8–12): gravity and the body
// forces (central gravity, stirrer; body_acceleration in common/sph.wgsl), artificial
// viscosity between approaching particles (Eq. 3.15, also against boundaries as friction; the
// material's viscosity arrives as K ν, with the K of setup::viscosity_factor that makes ν the
// kinematic viscosity of a shear flow on the rest lattice), Akinci 2013 surface tension
// with cohesion and curvature terms (Eq. 3.16) and adhesion to boundaries; the predicted
// velocity v* (Eq. 3.13); concentration and heat rates from the conservative Laplacian
// (Eq. 3.19, 3.20, harmonic means between materials, and with walls at a fixed temperature)
// and the diffusive flux j_d (Eq. 6.13, with the pressure gradient's lattice correction).
// Resets the pressure for the PCISPH solve.
//!include common/kernels.wgsl
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> state: StepState;
@group(0) @binding(2) var<storage, read> cells: array<u32>;
@group(0) @binding(3) var<storage, read> boundary_cells: array<u32>;
@group(0) @binding(4) var<storage, read> boundary: array<vec2<u32>>;
@group(0) @binding(5) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> concentration: array<f32>;
@group(0) @binding(8) var<storage, read> temperature: array<f32>;
@group(0) @binding(9) var<storage, read_write> fields: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read> normals: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read_write> v_star: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read_write> dc_dt: array<f32>;
@group(0) @binding(13) var<storage, read_write> dtemp_dt: array<f32>;
@group(0) @binding(14) var<storage, read_write> jd: array<vec2<u32>>;
// (wall temperature, conductivity) per boundary particle; conductivity 0 = adiabatic.
@group(0) @binding(15) var<storage, read> boundary_thermal: array<vec2<f32>>;
// Boundary volumes V_b (Akinci et al. 2012), beside the packed positions.
@group(0) @binding(16) var<storage, read> boundary_volume: array<f32>;
// The live particle count (first word of ParticleBuffers::live): the bound of this pass.
@group(0) @binding(17) var<storage, read> live: array<u32>;
// (m_k C_k, air-facing) per boundary particle, capacity 0 for fixed walls; read only when
// some solid's temperature is dynamic (params.rigid_stable_dt > 0).
@group(0) @binding(18) var<storage, read> boundary_rigid: array<vec2<f32>>;

//!include common/sph_grid.wgsl
//!include common/sph_boundary_grid.wgsl

//!include common/sph_volume.wgsl

@compute @workgroup_size(WG)
fn forces(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = linear_id(gid, groups);
    if i >= live[0] {
        return;
    }
    let h = params.h;
    let mi = params.materials[material_of(i)];
    let xi = position[i].xyz;
    let vi = velocity[i].xyz;
    let rho_i = fields[i].x;
    let vol_i = volume(i);
    let ni = normals[i].xyz;
    let ci = concentration[i];
    let ti = temperature[i];
    let c = cell_of(xi);
    var a = params.gravity;
    if (params.body_flags & (BODY_CENTRAL | BODY_STIRRER)) != 0u {
        a += body_acceleration(xi);
    }
    var flux_c = 0.0;
    var flux_t = 0.0;
    var j_d = vec3<f32>(0.0);
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            let rr = fluid_row_near(xi, c, dy, dz);
            for (var j = rr.x; j < rr.y; j++) {
                let xij = xi - position[j].xyz;
                let r = length(xij);
                if j == i || r >= h || r <= 0.0 {
                    continue;
                }
                let mj = params.materials[material_of(j)];
                let grad = grad_spiky(xij, r, h);
                let vol_j = volume(j);
                let vx = dot(vi - velocity[j].xyz, xij);
                if vx < 0.0 {
                    let nu = 0.5 * (mi.viscosity + mj.viscosity);
                    a += (nu * vol_j * vx / (r * r + 0.01 * h * h)) * grad;
                }
                let k_ij = 2.0 * mi.rest_density / (rho_i + fields[j].x);
                let gamma = 0.5 * (mi.surface_tension + mj.surface_tension);
                let mass_j = position[j].w * mj.rest_density * params.rest_volume;
                a -= k_ij * gamma * (mass_j * w_cohesion(r, h) * xij / r + (ni - normals[j].xyz));
                let lap = vol_i * vol_j * grad_spiky_norm(r, h) / r;
                let d_ij = harmonic(mi.diffusivity, mj.diffusivity);
                flux_c += 2.0 * d_ij * (concentration[j] - ci) * lap;
                let kappa = 2.0 * harmonic(mi.heat_conductivity, mj.heat_conductivity);
                flux_t += kappa * (temperature[j] - ti) * lap;
                j_d -= (d_ij * (concentration[j] - ci) * 0.5 * (vol_i + vol_j)) * grad;
            }
            let rb = boundary_row_near(xi, c, dy, dz);
            for (var b = rb.x; b < rb.y; b++) {
                let xib = xi - boundary_position(b);
                let r = length(xib);
                if r >= h || r <= 0.0 {
                    continue;
                }
                let vb = boundary_volume[b];
                let vx = dot(vi, xib);
                if vx < 0.0 {
                    a += (mi.viscosity * vb * vx / (r * r + 0.01 * h * h)) * grad_spiky(xib, r, h);
                }
                if mi.adhesion != 0.0 {
                    a -= (mi.adhesion * mi.rest_density * vb * w_adhesion(r, h) / r) * xib;
                }
                // Heat exchange with a wall at a fixed temperature, or with a dynamic solid at
                // its start-of-step T_k (Eq. 3.20; sph_rigid_rates.wgsl evaluates the same
                // pair flow with the opposite sign, so the pair is exactly antisymmetric).
                var th = vec2<f32>(0.0);
                if params.boundary_conducts != 0u {
                    th = boundary_thermal[b];
                }
                if th.y > 0.0 {
                    let lap = vol_i * vb * grad_spiky_norm(r, h) / r;
                    var flow = 2.0 * harmonic(mi.heat_conductivity, th.y) * (th.x - ti) * lap;
                    if params.rigid_stable_dt > 0.0 && boundary_rigid[b].x > 0.0 {
                        // The stability clamp of setup::rigid_stable_dt (1 while dt <= tau).
                        flow = flow * min(1.0, params.rigid_stable_dt / state.dt);
                    }
                    flux_t += flow;
                }
            }
        }
    }
    v_star[i] = vec4<f32>(vi + state.dt * a, 0.0);
    let w = position[i].w;
    dc_dt[i] = flux_c / (w * params.rest_volume);
    dtemp_dt[i] = flux_t / (w * mi.rest_density * params.rest_volume * mi.heat_capacity);
    // The pressure gradient's lattice correction makes j_d exact for a linear field on the rest
    // lattice (5.3 % short at h = 2s without it).
    jd[i] = encode_flux(params.pressure_gradient_scale * j_d);
    fields[i].y = 0.0;
}
