// Sampling the air grid (ch. 4) at any point, for the air renderer (air_render.wgsl) and the
// stream feathers' air flux (air_render_feathers.wgsl). Functions only: the including pass
// declares the globals they read, with these names:
//   air_grid: AirGrid (uniform), air_temperature, air_vapour: array<f32> per cell,
//   air_kind: array<u32> per cell, air_velocity_x/_y/_z: array<f32> per face.
// CPU twin: src/render/air.rs (sample_cells, velocity_at, relative_humidity).
//!include common/air.wgsl

//!include common/phase.wgsl

// Saturation vapour pressure p_sat(T) [Pa], T in °C (Eq. 4.5, common/phase.wgsl).
fn air_saturation_pressure(t: f32) -> f32 {
    return phase_saturation_pressure(t);
}

// Relative humidity p_c / p_sat(T_c): the ideal gas p_c = ρ_c R_w T_K (Eq. 4.4 with kelvin,
// design note A1) over Eq. 4.5.
fn air_relative_humidity(rho: f32, t: f32) -> f32 {
    return phase_vapour_pressure(rho, t) / phase_saturation_pressure(t);
}

// The cell fields at p, trilinear between cell centres (clamped at the grid's edge), over the
// cells that hold air (air and inlet cells; liquid and solid cells weigh nothing):
// (T_c, ρ_c, coverage = the weight of air cells in [0, 1], 0).
fn air_sample_cells(p: vec3<f32>) -> vec4<f32> {
    let g = (p - air_grid.origin) / air_grid.dx - vec3<f32>(0.5);
    let base = floor(g);
    let f = g - base;
    let i0 = vec3<i32>(base);
    let top = vec3<i32>(air_grid.dims) - vec3<i32>(1);
    var sum = vec3<f32>(0.0);
    for (var c = 0u; c < 8u; c++) {
        let o = vec3<u32>(c & 1u, (c >> 1u) & 1u, (c >> 2u) & 1u);
        let w3 = select(vec3<f32>(1.0) - f, f, o == vec3<u32>(1u));
        let w = w3.x * w3.y * w3.z;
        let q = vec3<u32>(clamp(i0 + vec3<i32>(o), vec3<i32>(0), top));
        let cell = air_cell_index(air_grid, q);
        let k = air_kind[cell];
        if (k == CELL_AIR || k == CELL_INLET) && w > 0.0 {
            sum += w * vec3<f32>(air_temperature[cell], air_vapour[cell], 1.0);
        }
    }
    if sum.z <= 0.0 {
        return vec4<f32>(0.0);
    }
    return vec4<f32>(sum.x / sum.z, sum.y / sum.z, sum.z, 0.0);
}

// One face velocity component.
fn air_face_value(axis: u32, index: u32) -> f32 {
    switch axis {
        case 0u: {
            return air_velocity_x[index];
        }
        case 1u: {
            return air_velocity_y[index];
        }
        default: {
            return air_velocity_z[index];
        }
    }
}

// Velocity component `axis` at p, trilinear on its own staggered grid (faces normal to axis
// at whole cells along it, half cells across), clamped at the grid's edge ([FSJ01]'s MAC
// interpolation, as the advection backtrace reads it).
fn air_velocity_component(p: vec3<f32>, axis: u32) -> f32 {
    var shift = vec3<f32>(0.5);
    shift[axis] = 0.0;
    let g = (p - air_grid.origin) / air_grid.dx - shift;
    let base = floor(g);
    let f = g - base;
    let i0 = vec3<i32>(base);
    let top = vec3<i32>(air_face_dims(air_grid, axis)) - vec3<i32>(1);
    var sum = 0.0;
    for (var c = 0u; c < 8u; c++) {
        let o = vec3<u32>(c & 1u, (c >> 1u) & 1u, (c >> 2u) & 1u);
        let w3 = select(vec3<f32>(1.0) - f, f, o == vec3<u32>(1u));
        let q = vec3<u32>(clamp(i0 + vec3<i32>(o), vec3<i32>(0), top));
        sum += w3.x * w3.y * w3.z * air_face_value(axis, air_face_index(air_grid, axis, q));
    }
    return sum;
}

fn air_velocity_at(p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(
        air_velocity_component(p, 0u),
        air_velocity_component(p, 1u),
        air_velocity_component(p, 2u),
    );
}

// Whether p lies in the grid box, outside solid cells (where the air's stream lines may go).
fn air_holds(p: vec3<f32>) -> bool {
    let g = (p - air_grid.origin) / air_grid.dx;
    if any(g < vec3<f32>(0.0)) || any(g >= vec3<f32>(air_grid.dims)) {
        return false;
    }
    let cell = air_cell_index(air_grid, vec3<u32>(g));
    return air_kind[cell] != CELL_SOLID;
}
