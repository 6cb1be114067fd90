// Surface area A_i = V_i Σ_j δ_j V_j W_ij / Σ_j V_j W_ij (Eq. 3.18, corrected SPH), from the
// δ of sph_normals.wgsl; stored in fields.w.
//!include common/kernels.wgsl
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> cells: array<u32>;
@group(0) @binding(2) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> fields: array<vec4<f32>>;
// The live particle count (first word of ParticleBuffers::live): the bound of this pass.
@group(0) @binding(5) var<storage, read> live: array<u32>;

//!include common/sph_grid.wgsl

//!include common/sph_volume.wgsl

@compute @workgroup_size(WG)
fn surface_area(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = linear_id(gid, groups);
    if i >= live[0] {
        return;
    }
    let h = params.h;
    let xi = position[i].xyz;
    let c = cell_of(xi);
    var shepard = 0.0;
    var a = 0.0;
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            let r = fluid_row_near(xi, c, dy, dz);
            for (var j = r.x; j < r.y; j++) {
                let d = xi - position[j].xyz;
                let w = volume(j) * w_poly6(dot(d, d), h);
                shepard += w;
                a += surface_delta(fields[j].z) * w;
            }
        }
    }
    fields[i].w = volume(i) * a / shepard;
}
