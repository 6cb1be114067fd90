// Heat exchange air grid <-> particles (Sec. 4.3.1, Eq. 4.7-4.9), the pieces both sides
// evaluate identically so that every pair flow is antisymmetric (Rust twin: src/air/heat.rs).
// A pass that includes this declares `grid` (AirGrid), `heat` (HeatParams), `kind` (cell
// kinds), `position` and `velocity` (sorted SPH state, material bits in velocity.w) and
// `fields` ((rho, p, q, A) per particle); include common/air.wgsl first.

// Kept in sync with HeatParamsGpu in src/air/gpu/heat.rs.
struct HeatParams {
    // The SPH neighbour grid (cell edge h) the particles are sorted by.
    sph_origin: vec3<f32>,
    h: f32,
    sph_dims: vec3<u32>,
    material_count: u32,
    // rho_air C_air dx^3 [J/K].
    cell_capacity: f32,
    air_conductivity: f32,
    // 1 / c_A: Eq. 3.18's A over-counts a flat face by c_A (design note 3.5).
    area_scale: f32,
    // No side moves more than this fraction of the way to its partners in one step.
    max_fraction: f32,
    // Rigid particles (the solver's boundary, packed as in common/sph_boundary_grid.wgsl):
    // unpacking origin and step, the area of one (s^2 over the sampled layers, design note
    // A33/A37), and 1 when some wall conducts (boundary_thermal holds (T, kappa) per particle).
    boundary_origin: vec3<f32>,
    rigid_area: f32,
    boundary_step: f32,
    rigid: u32,
    // Boundary particles when some solid's temperature is dynamic (boundary_rigid holds
    // (m_k C_k, air-facing) per particle, design note 2.3), else 0.
    rigid_count: u32,
    _pad1: u32,
    // Per material: (rho0 v [kg per unit mass weight], C [J/(kg K)], kappa [W/(m K)], 0).
    materials: array<vec4<f32>, HEAT_MAX_MATERIALS>,
}

// The trilinear stencil of x over the cell centres (Eq. 4.8): the lower corner cell, the
// fractions, and the sum of the weights of its air cells (0: the particle does not exchange).
struct HeatStencil {
    base: vec3<i32>,
    f: vec3<f32>,
    air_sum: f32,
}

fn heat_corner(n: u32) -> vec3<i32> {
    return vec3<i32>(i32(n & 1u), i32((n >> 1u) & 1u), i32((n >> 2u) & 1u));
}

fn heat_corner_weight(st: HeatStencil, o: vec3<i32>) -> f32 {
    let w = select(vec3<f32>(1.0) - st.f, st.f, o == vec3<i32>(1));
    return w.x * w.y * w.z;
}

// The cell index of corner offset o, or -1 where it is outside the grid or not an air cell.
fn heat_corner_cell(st: HeatStencil, o: vec3<i32>) -> i32 {
    let c = st.base + o;
    if any(c < vec3<i32>(0)) || any(c >= vec3<i32>(grid.dims)) {
        return -1;
    }
    let idx = air_cell_index(grid, vec3<u32>(c));
    if kind[idx] != CELL_AIR {
        return -1;
    }
    return i32(idx);
}

fn heat_stencil(x: vec3<f32>) -> HeatStencil {
    let u = (x - grid.origin) / grid.dx - vec3<f32>(0.5);
    let b = floor(u);
    var st = HeatStencil(vec3<i32>(b), u - b, 0.0);
    var sum = 0.0;
    for (var n = 0u; n < 8u; n++) {
        let o = heat_corner(n);
        let w = heat_corner_weight(st, o);
        if w > 0.0 && heat_corner_cell(st, o) >= 0 {
            sum += w;
        }
    }
    st.air_sum = sum;
    return st;
}

fn heat_material(j: u32) -> vec4<f32> {
    return heat.materials[min(bitcast<u32>(velocity[j].w), heat.material_count - 1u)];
}

// U = 2 kappa kappa_air / (h (kappa + kappa_air)) (Sec. 4.3.1) [W/(m^2 K)].
fn heat_u(kappa: f32) -> f32 {
    let ka = heat.air_conductivity;
    if kappa + ka > 0.0 {
        return 2.0 * kappa * ka / (heat.h * (kappa + ka));
    }
    return 0.0;
}

// U_j A_j [W/K] of liquid particle j, A calibrated.
fn heat_ua(j: u32) -> f32 {
    return heat_u(heat_material(j).z) * max(fields[j].w, 0.0) * heat.area_scale;
}

// m_j C_j [J/K] (mass w rho0 v, as sph_forces.wgsl).
fn heat_particle_capacity(j: u32) -> f32 {
    let m = heat_material(j);
    return position[j].w * m.x * m.y;
}

// The stability bound of one side (capacity [J/K], coupling ua [W/K]).
fn heat_limit(capacity: f32, ua: f32, dt: f32) -> f32 {
    if ua <= 0.0 || dt <= 0.0 {
        return 1.0;
    }
    return min(heat.max_fraction * capacity / (dt * ua), 1.0);
}

// The pair flow Q_jc = A_j U_j alpha_jc s_jc (T_c - T_j) [W], into the particle.
fn heat_pair_flow(ua: f32, w: f32, air_sum: f32, s: f32, tc: f32, tj: f32) -> f32 {
    return ((ua * (w / air_sum)) * s) * (tc - tj);
}
