// The air grid of ch. 4 (src/air/grid.rs): a MAC grid, scalars at cell centres, velocity
// component a on the faces normal to axis a. Types and indexing only; a pass binds the grid
// as a uniform of type AirGrid and passes it in.
//
// Layouts (kept in sync with src/air/grid.rs):
//   cell (i, j, k)   -> i + nx (j + ny k)
//   x face (i, j, k) -> i + (nx+1) (j + ny k)      (face at x = origin.x + i dx)
//   y face (i, j, k) -> i + nx (j + (ny+1) k)
//   z face (i, j, k) -> i + nx (j + ny k)

// Kept in sync with AirGridGpu in src/air/gpu_types.rs.
struct AirGrid {
    origin: vec3<f32>,
    dx: f32,
    dims: vec3<u32>,
    cell_count: u32,
    // Bit f set: domain face f (-x, +x, -y, +y, -z, +z) is open (p = 0 outside).
    open_faces: u32,
    // Air cell edge in SPH cells (dx = k h).
    k: u32,
    face_count_x: u32,
    face_count_y: u32,
}

fn air_cell_index(g: AirGrid, c: vec3<u32>) -> u32 {
    return c.x + g.dims.x * (c.y + g.dims.y * c.z);
}

fn air_cell_coords(g: AirGrid, c: u32) -> vec3<u32> {
    return vec3<u32>(c % g.dims.x, (c / g.dims.x) % g.dims.y, c / (g.dims.x * g.dims.y));
}

// Face counts along each axis of the faces normal to `axis`.
fn air_face_dims(g: AirGrid, axis: u32) -> vec3<u32> {
    var d = g.dims;
    d[axis] = d[axis] + 1u;
    return d;
}

fn air_face_index(g: AirGrid, axis: u32, f: vec3<u32>) -> u32 {
    let d = air_face_dims(g, axis);
    return f.x + d.x * (f.y + d.y * f.z);
}

fn air_face_coords(g: AirGrid, axis: u32, f: u32) -> vec3<u32> {
    let d = air_face_dims(g, axis);
    return vec3<u32>(f % d.x, (f / d.x) % d.y, f / (d.x * d.y));
}

fn air_face_is_open(g: AirGrid, face: u32) -> bool {
    return (g.open_faces & (1u << face)) != 0u;
}

fn air_cell_centre(g: AirGrid, c: vec3<u32>) -> vec3<f32> {
    return g.origin + (vec3<f32>(c) + vec3<f32>(0.5)) * g.dx;
}

// Kept in sync with AirParamsGpu in src/air/gpu_types.rs. Δτ is the SPH step's (a storage word
// of its own, copied from the solver's StepState each step).
struct AirParams {
    gravity: vec3<f32>,
    // Eq. 4.3, implementation form: a = alpha (rho_c - rho_amb) g_hat - beta (T_c - T_amb) g_hat.
    alpha: f32,
    beta: f32,
    ambient_temperature: f32,
    ambient_vapour: f32,
    // Vorticity confinement epsilon [FSJ01].
    vorticity: f32,
    heat_diffusivity: f32,
    vapour_diffusivity: f32,
    density: f32,
    pressure_tolerance: f32,
    pressure_max_iterations: u32,
    inlet_count: u32,
    _pad0: u32,
    _pad1: u32,
}

// Kept in sync with AirInletGpu in src/air/gpu_types.rs.
struct AirInlet {
    // Box: lower corner; disc: centre.
    a: vec3<f32>,
    // 0 box, 1 disc.
    shape: u32,
    // Box: upper corner; disc: unit normal.
    b: vec3<f32>,
    radius: f32,
    velocity: vec3<f32>,
    temperature: f32,
    vapour: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// Does inlet `inlet` hold point p (a cell centre) for cell edge dx? (InletShape::contains)
fn air_inlet_contains(inlet: AirInlet, p: vec3<f32>, dx: f32) -> bool {
    if inlet.shape == 0u {
        return all(p >= inlet.a) && all(p <= inlet.b);
    }
    let d = p - inlet.a;
    let along = dot(d, inlet.b);
    return abs(along) <= 0.5 * dx && length(d - along * inlet.b) <= inlet.radius;
}
