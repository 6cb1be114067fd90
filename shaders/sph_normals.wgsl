// Surface normals n_i = h Σ_j V_j ∇W_ij (Akinci et al. 2013, used by Eq. 3.16) and the
// surface indicator of Eq. 3.17: with the corrected-SPH centre of the neighbourhood x̄_i,
// φ_i = |x_i − x̄_i| − d (d = s/2), δ_i = (1 + φ_i/d)/d for φ_i < 0 and the surface flag
// φ_i > −d/2. Normals go to the scratch buffer, q = φ_i/d to fields.z (both δ and the flag
// follow from it).
//!include common/kernels.wgsl
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> cells: array<u32>;
@group(0) @binding(2) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> fields: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> normals: array<vec4<f32>>;
// The live particle count (first word of ParticleBuffers::live): the bound of this pass.
@group(0) @binding(6) var<storage, read> live: array<u32>;

//!include common/sph_grid.wgsl

//!include common/sph_volume.wgsl

@compute @workgroup_size(WG)
fn normals_and_surface(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = linear_id(gid, groups);
    if i >= live[0] {
        return;
    }
    let h = params.h;
    let xi = position[i].xyz;
    let c = cell_of(xi);
    var normal = vec3<f32>(0.0);
    var shepard = 0.0;
    var centre = vec3<f32>(0.0);
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            let r = fluid_row_near(xi, c, dy, dz);
            for (var j = r.x; j < r.y; j++) {
                let xj = position[j].xyz;
                let d = xi - xj;
                let vj = volume(j);
                normal += vj * grad_spiky(d, length(d), h);
                let w = vj * w_poly6(dot(d, d), h);
                shepard += w;
                centre += w * xj;
            }
        }
    }
    normals[i] = vec4<f32>(h * normal, 0.0);
    let d = 0.5 * params.spacing;
    let phi = length(xi - centre / shepard) - d;
    // Stored as q = φ / d; surface_delta and is_surface (common/sph.wgsl) read it.
    fields[i].z = phi / d;
}
