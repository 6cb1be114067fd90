// The evaporation / condensation model of ch. 4 (Sec. 4.1.2, 4.4.1): Eq. 4.4, 4.5, 4.6, 4.10,
// 4.11 in the design note's implementation forms, and the trilinear stencil of the exchanges.
// Types and functions only, no globals (Rust twins: src/air/humidity.rs for Eq. 4.4/4.5,
// src/phase/model.rs and src/phase/exchange.rs for the rest).
//!include common/air.wgsl

// Specific gas constant of water vapour R_w [J/(kg K)].
const PHASE_R_W: f32 = 461.5;
// Magnus formula (Sonntag/WMO over water): 611.2 Pa · exp(17.62 T / (243.12 °C + T)).
const PHASE_MAGNUS_P: f32 = 611.2;
const PHASE_MAGNUS_A: f32 = 17.62;
const PHASE_MAGNUS_B: f32 = 243.12;
const PHASE_KELVIN: f32 = 273.15;

// Saturation vapour pressure p_sat(T) [Pa], T in °C (Eq. 4.5); clamped above the pole at
// -243.12 °C as the Rust twin.
fn phase_saturation_pressure(t: f32) -> f32 {
    let tc = max(t, -PHASE_MAGNUS_B + 1e-3);
    return PHASE_MAGNUS_P * exp(PHASE_MAGNUS_A * tc / (PHASE_MAGNUS_B + tc));
}

// Vapour pressure of vapour density rho [kg/m^3] at T °C: rho R_w T_K (Eq. 4.4 with kelvin,
// design note A1).
fn phase_vapour_pressure(rho: f32, t: f32) -> f32 {
    return rho * PHASE_R_W * (t + PHASE_KELVIN);
}

// Eq. 4.6: r = A (a + b speed)(p_sat(T_s) - p_c) [kg/s]; a, b already exaggerated.
fn phase_surface_rate(a: f32, b: f32, area: f32, speed: f32, t_s: f32, p_c: f32) -> f32 {
    return area * (a + b * speed) * (phase_saturation_pressure(t_s) - p_c);
}

// Eq. 4.10: max(r, 0).
fn phase_evaporation_rate(a: f32, b: f32, area: f32, speed: f32, t_s: f32, p_c: f32) -> f32 {
    return max(phase_surface_rate(a, b, area, speed, t_s, p_c), 0.0);
}

// Eq. 4.11: max(-A a (p_sat - p_c), 0), b = 0.
fn phase_condensation_rate(a: f32, area: f32, t_s: f32, p_c: f32) -> f32 {
    return max(-phase_surface_rate(a, 0.0, area, 0.0, t_s, p_c), 0.0);
}

// min(x / y, 1) with min(x / 0, 1) := 1 (design note A5), clamped at 0 (Alg. 4.2 l. 8, 9, 16).
fn phase_balance_factor(x: f32, y: f32) -> f32 {
    if y > 0.0 {
        return clamp(x / y, 0.0, 1.0);
    }
    return 1.0;
}

// Kept in sync with PhaseParamsGpu in src/phase/gpu/texels.rs.
struct PhaseParams {
    // a, b of Eq. 4.6 times the exaggeration [s/m], [s^2/m^2].
    a: f32,
    b: f32,
    // dx^3 [m^3]: m_c = rho_c V_c.
    cell_volume: f32,
    // Particles below this mass weight evaporate completely (design note A18).
    min_weight: f32,
    // Texels of the exchange (threads of the per-texel passes).
    texel_count: u32,
    // 1: the cell update carries its f32 rounding in a per-cell residual (Kahan), 0: plain.
    compensate: u32,
    // m0 = rho0 v, the mass of a full particle [kg].
    particle_mass: f32,
    // 1 / c_A: Eq. 3.18's A over-counts a flat face by c_A (design note 3.5).
    area_scale: f32,
}

// The thread index of a 1-D dispatch split into rows (crate::gpu::live::dispatch_for).
fn phase_thread(gid: vec3<u32>, groups: vec3<u32>, wg: u32) -> u32 {
    return gid.x + gid.y * groups.x * wg;
}

// rho + y with the rounding carried and never below 0 (what would be negative stays in the
// residual): (new rho, new residual), rho + y = new rho + new residual exactly. Knuth's
// TwoSum, exact for any magnitudes: Fast2Sum (y - (sum - rho)) needs |rho| >= |y|, which a
// cell drained by condensation or filled by a drop's evaporation breaks (the total water then
// drifted 2e-5 over 2 s of a scene with every process on).
//
// `one` must be 1.0 computed from a uniform (a value the shader compiler cannot know): without
// it the compiler may fold (sum - rho) into y for inexact float ops and the error term to 0.
// Mesa's NIR did: the residual read back 0 in every cell (tests/phase_exchange.rs
// gpu_drift_over_1000_steps checks that it works).
fn phase_compensated_add(rho: f32, y: f32, one: f32) -> vec2<f32> {
    let sum = (rho + y) * one;
    let y_part = sum - rho;
    let err = (rho - (sum - y_part)) + (y - y_part);
    if sum < 0.0 {
        return vec2<f32>(0.0, sum + err);
    }
    return vec2<f32>(sum, err);
}

// Kept in sync with PhaseSphGridGpu in src/phase/gpu/particles.rs: the SPH neighbour grid
// (cell edge h) the particles are sorted by.
struct PhaseSphGrid {
    origin: vec3<f32>,
    h: f32,
    dims: vec3<u32>,
    _pad0: u32,
}

// The trilinear stencil of x over the cell centres of grid g (A6, A9: every kind of cell):
// the lower corner cell, the fractions and the sum of the weights of the corners inside the
// grid (the weights are renormalised by it; 0: no cell). CPU twin: phase::exchange::cell_stencil.
struct PhaseStencil {
    base: vec3<i32>,
    f: vec3<f32>,
    sum: f32,
}

fn phase_corner(n: u32) -> vec3<i32> {
    return vec3<i32>(i32(n & 1u), i32((n >> 1u) & 1u), i32((n >> 2u) & 1u));
}

fn phase_corner_weight(st: PhaseStencil, o: vec3<i32>) -> f32 {
    let w = select(vec3<f32>(1.0) - st.f, st.f, o == vec3<i32>(1));
    return w.x * w.y * w.z;
}

// The cell index of corner offset o, or -1 outside the grid.
fn phase_corner_cell(g: AirGrid, st: PhaseStencil, o: vec3<i32>) -> i32 {
    let c = st.base + o;
    if any(c < vec3<i32>(0)) || any(c >= vec3<i32>(g.dims)) {
        return -1;
    }
    return i32(air_cell_index(g, vec3<u32>(c)));
}

fn phase_stencil(g: AirGrid, x: vec3<f32>) -> PhaseStencil {
    let u = (x - g.origin) / g.dx - vec3<f32>(0.5);
    let b = floor(u);
    var st = PhaseStencil(vec3<i32>(b), u - b, 0.0);
    var sum = 0.0;
    for (var n = 0u; n < 8u; n++) {
        let o = phase_corner(n);
        let w = phase_corner_weight(st, o);
        if w > 0.0 && phase_corner_cell(g, st, o) >= 0 {
            sum += w;
        }
    }
    st.sum = sum;
    return st;
}

// alpha of cell coordinates cc in st (0 when cc is not in it), renormalised.
fn phase_weight_for(st: PhaseStencil, cc: vec3<i32>) -> f32 {
    let o = cc - st.base;
    if any(o < vec3<i32>(0)) || any(o > vec3<i32>(1)) || !(st.sum > 0.0) {
        return 0.0;
    }
    return phase_corner_weight(st, o) / st.sum;
}
