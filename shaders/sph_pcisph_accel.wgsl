// PCISPH, step 3 of an iteration: pressure accelerations from the corrected pressures,
// a_i = −Σ_j m_j (p_i/ρ0_i² + p_j/ρ0_j²) ∇W_ij − Σ_b ψ_b 2 p_i/ρ0_i² ∇W_ib (Eq. 3.7 with ρ0 in
// the denominators, as PCISPH derives δ; the boundary mirrors the fluid pressure, Akinci 2012),
// scaled so that the gradient of a linear pressure field is exact on the rest lattice.
//!include common/kernels.wgsl
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> cells: array<u32>;
@group(0) @binding(2) var<storage, read> boundary_cells: array<u32>;
@group(0) @binding(3) var<storage, read> boundary: array<vec2<u32>>;
@group(0) @binding(4) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> fields: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> a_pressure: array<vec4<f32>>;
// Boundary volumes V_b (Akinci et al. 2012), beside the packed positions.
@group(0) @binding(8) var<storage, read> boundary_volume: array<f32>;
// The live particle count (first word of ParticleBuffers::live): the bound of this pass.
@group(0) @binding(9) var<storage, read> live: array<u32>;

//!include common/sph_grid.wgsl
//!include common/sph_boundary_grid.wgsl

@compute @workgroup_size(WG)
fn accel(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = linear_id(gid, groups);
    if i >= live[0] {
        return;
    }
    let h = params.h;
    let xi = position[i].xyz;
    let rho_i = params.materials[bitcast<u32>(velocity[i].w)].rest_density;
    let pi = fields[i].y / (rho_i * rho_i);
    let c = cell_of(xi);
    var a = vec3<f32>(0.0);
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            let r = fluid_row_near(xi, c, dy, dz);
            for (var j = r.x; j < r.y; j++) {
                if j == i {
                    continue;
                }
                let xij = xi - position[j].xyz;
                let rho_j = params.materials[bitcast<u32>(velocity[j].w)].rest_density;
                let mass_j = position[j].w * rho_j * params.rest_volume;
                a -= (mass_j * (pi + fields[j].y / (rho_j * rho_j))) * grad_spiky(xij, length(xij), h);
            }
            let rb = boundary_row_near(xi, c, dy, dz);
            for (var b = rb.x; b < rb.y; b++) {
                let xib = xi - boundary_position(b);
                a -= (rho_i * boundary_volume[b] * 2.0 * pi) * grad_spiky(xib, length(xib), h);
            }
        }
    }
    a_pressure[i] = vec4<f32>(params.pressure_gradient_scale * a, 0.0);
}
