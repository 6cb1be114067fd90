// Air step, Alg. 4.1 line 8, vorticity confinement [FSJ01] part 2: at every cell centre
// eta = grad |omega| (the differences of air_curl.wgsl), N = eta / (|eta| + tiny) (FSJ01
// Eq. 11) and f = epsilon dx (N x omega) (Eq. 12), a force per unit mass [m/s^2] that
// air_forces.wgsl averages to the free faces. One invocation per cell; f64 twin:
// air::reference::forces::confinement.
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<uniform> params: AirParams;
// From air_curl.wgsl: xyz omega, w |omega|.
@group(0) @binding(2) var<storage, read> omega: array<vec4<f32>>;
// xyz: f [m/s^2]; w unused (0).
@group(0) @binding(3) var<storage, read_write> confinement: array<vec4<f32>>;

// d|omega|/dx_b at cell c (central inside, one-sided at the edge, 0 along one cell).
fn magnitude_derivative(c: vec3<u32>, b: u32) -> f32 {
    let n = grid.dims[b];
    if n < 2u {
        return 0.0;
    }
    var lo = c;
    var hi = c;
    if c[b] > 0u {
        lo[b] = c[b] - 1u;
    }
    if c[b] + 1u < n {
        hi[b] = c[b] + 1u;
    }
    let span = f32(hi[b] - lo[b]) * grid.dx;
    return (omega[air_cell_index(grid, hi)].w - omega[air_cell_index(grid, lo)].w) * (1.0 / span);
}

@compute @workgroup_size(AIR_WG)
fn confine(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = gid.x + gid.y * groups.x * AIR_WG;
    if c >= grid.cell_count {
        return;
    }
    let ijk = air_cell_coords(grid, c);
    let eta = vec3<f32>(
        magnitude_derivative(ijk, 0u),
        magnitude_derivative(ijk, 1u),
        magnitude_derivative(ijk, 2u),
    );
    // eta scaled by its largest component first, so that |eta| neither underflows nor
    // overflows in f32 (reference::forces::confinement_direction).
    let m = max(max(abs(eta.x), abs(eta.y)), abs(eta.z));
    var n = vec3<f32>(0.0);
    if m > 0.0 {
        let s = eta / m;
        n = s / (length(s) + FORCES_CONFINE_TINY / m);
    }
    let f = cross(n, omega[c].xyz) * (params.vorticity * grid.dx);
    confinement[c] = vec4<f32>(f, 0.0);
}
