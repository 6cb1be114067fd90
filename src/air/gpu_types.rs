//! `#[repr(C)]` twins of the WGSL structs in `shaders/common/air.wgsl` (keep in sync;
//! `tests/shaders.rs` compares sizes and member offsets with naga's layout), and the constants
//! every `air_*.wgsl` pass is composed with.

use bytemuck::{Pod, Zeroable};

use super::grid::{AirGrid, CellKind, FaceBoundary};
use crate::gpu::live::dispatch_for;
use crate::gpu::Constant;
use crate::sim::gpu_types::StepState;

/// Threads per workgroup of the per-cell and per-face air passes (`AIR_WG` in WGSL).
pub const AIR_WORKGROUP: u32 = 64;

/// Byte offsets of the indirect dispatch arguments of the air passes in `AirBuffers::args`
/// (`AIR_ARGS_*` in WGSL, in words). All zero when the SPH step is skipped
/// (`shaders/air_step_args.wgsl`), so a skipped step costs the air nothing either.
pub mod args {
    /// One thread per cell, `AIR_WG` per group.
    pub const CELLS: u64 = 0;
    /// One thread per x, y, z face.
    pub const FACES_X: u64 = 12;
    pub const FACES_Y: u64 = 24;
    pub const FACES_Z: u64 = 36;
    /// One group.
    pub const ONE: u64 = 48;
    /// Bytes of one slot (x, y, z groups).
    pub const SLOT: u64 = 12;
    /// Slots in all: the fixed ones above, then those passes register
    /// (`AirBuffers::dispatch_slot`) for the other sizes they dispatch (coarse levels,
    /// reduction partials).
    pub const SLOTS: u64 = 64;
    pub const BYTES: u64 = SLOTS * SLOT;
    pub const WORD: u64 = 4;
}

/// Constants shared by every air pass.
pub const COMMON_CONSTANTS: &[Constant] = &[
    Constant::u32("AIR_WG", AIR_WORKGROUP),
    Constant::u32("CELL_AIR", CellKind::Air as u32),
    Constant::u32("CELL_LIQUID", CellKind::Liquid as u32),
    Constant::u32("CELL_SOLID", CellKind::Solid as u32),
    Constant::u32("CELL_INLET", CellKind::Inlet as u32),
    Constant::u32("AIR_ARGS_CELLS", (args::CELLS / args::WORD) as u32),
    Constant::u32("AIR_ARGS_FACES_X", (args::FACES_X / args::WORD) as u32),
    Constant::u32("AIR_ARGS_FACES_Y", (args::FACES_Y / args::WORD) as u32),
    Constant::u32("AIR_ARGS_FACES_Z", (args::FACES_Z / args::WORD) as u32),
    Constant::u32("AIR_ARGS_ONE", (args::ONE / args::WORD) as u32),
    Constant::u32("AIR_ARGS_WORDS", (args::BYTES / args::WORD) as u32),
    Constant::u32(
        "STEP_DT_WORD",
        (std::mem::offset_of!(StepState, dt) / 4) as u32,
    ),
    Constant::u32(
        "STEP_STEPPING_WORD",
        (std::mem::offset_of!(StepState, stepping) / 4) as u32,
    ),
];

/// The dispatch arguments of a step that runs, in `args` order (what
/// `air_step_args.wgsl` writes when the SPH step runs, and `AirBuffers::new` starts with).
pub fn step_args(grid: &AirGrid) -> [u32; (args::BYTES / args::WORD) as usize] {
    let mut out = [0u32; (args::BYTES / args::WORD) as usize];
    let mut put = |offset: u64, n: usize| {
        let d = dispatch_for(n as u32, AIR_WORKGROUP);
        out[(offset / args::WORD) as usize..][..3].copy_from_slice(&d);
    };
    put(args::CELLS, grid.cell_count());
    put(args::FACES_X, grid.face_count(super::Axis::X));
    put(args::FACES_Y, grid.face_count(super::Axis::Y));
    put(args::FACES_Z, grid.face_count(super::Axis::Z));
    out[(args::ONE / args::WORD) as usize..][..3].copy_from_slice(&[1, 1, 1]);
    out
}

/// The grid's geometry for the GPU (`AirGrid` in `common/air.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct AirGridGpu {
    pub origin: [f32; 3],
    pub dx: f32,
    pub dims: [u32; 3],
    pub cell_count: u32,
    /// Bit f set: domain face f (in `DomainFace` order) is open.
    pub open_faces: u32,
    pub k: u32,
    pub face_count_x: u32,
    pub face_count_y: u32,
}

impl AirGridGpu {
    pub fn new(grid: &AirGrid) -> Self {
        let open_faces = grid
            .faces
            .iter()
            .enumerate()
            .filter(|(_, f)| **f == FaceBoundary::Open)
            .fold(0u32, |bits, (i, _)| bits | 1 << i);
        AirGridGpu {
            origin: grid.origin.as_vec3().to_array(),
            dx: grid.dx as f32,
            dims: grid.dims.to_array(),
            cell_count: grid.cell_count() as u32,
            open_faces,
            k: grid.k,
            face_count_x: grid.face_count(super::Axis::X) as u32,
            face_count_y: grid.face_count(super::Axis::Y) as u32,
        }
    }
}

/// The air step's constants for the GPU (`AirParams` in `common/air.wgsl`), from
/// [`super::AirParams`]. Δτ is not here: it is the SPH step's, in `AirBuffers::dt`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct AirParamsGpu {
    pub gravity: [f32; 3],
    pub alpha: f32,
    pub beta: f32,
    pub ambient_temperature: f32,
    pub ambient_vapour: f32,
    pub vorticity: f32,
    pub heat_diffusivity: f32,
    pub vapour_diffusivity: f32,
    pub density: f32,
    pub pressure_tolerance: f32,
    pub pressure_max_iterations: u32,
    pub inlet_count: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

impl AirParamsGpu {
    pub fn new(p: &super::AirParams, inlet_count: usize) -> Self {
        AirParamsGpu {
            gravity: p.gravity.map(|g| g as f32),
            alpha: p.alpha as f32,
            beta: p.beta as f32,
            ambient_temperature: p.ambient_temperature as f32,
            ambient_vapour: p.ambient_vapour as f32,
            vorticity: p.vorticity as f32,
            heat_diffusivity: p.heat_diffusivity as f32,
            vapour_diffusivity: p.vapour_diffusivity as f32,
            density: p.density as f32,
            pressure_tolerance: p.pressure_tolerance as f32,
            pressure_max_iterations: p.pressure_max_iterations,
            inlet_count: inlet_count as u32,
            _pad0: 0,
            _pad1: 0,
        }
    }
}

/// One air inlet for the GPU (`AirInlet` in `common/air.wgsl`), from [`super::AirInlet`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct AirInletGpu {
    /// Box: lower corner. Disc: centre.
    pub a: [f32; 3],
    /// 0 box, 1 disc.
    pub shape: u32,
    /// Box: upper corner. Disc: unit normal (the blowing direction's axis).
    pub b: [f32; 3],
    /// Disc: radius (its thickness is one cell). Box: 0.
    pub radius: f32,
    pub velocity: [f32; 3],
    pub temperature: f32,
    pub vapour: f32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

impl AirInletGpu {
    pub fn new(inlet: &super::AirInlet) -> Self {
        let (a, b, shape, radius) = match inlet.shape {
            super::InletShape::Box { min, max } => (min, max, 0, 0.0),
            super::InletShape::Disc {
                centre,
                normal,
                radius,
            } => (centre, normal.normalize_or_zero(), 1, radius),
        };
        AirInletGpu {
            a: a.as_vec3().to_array(),
            shape,
            b: b.as_vec3().to_array(),
            radius: radius as f32,
            velocity: inlet.velocity.as_vec3().to_array(),
            temperature: inlet.temperature as f32,
            vapour: inlet.vapour as f32,
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        }
    }
}
