//! The air's state on its grid: face velocities, T_c, ρ_c and the cell kinds.

use super::grid::{AirGrid, Axis, CellKind};

/// Fields of the air grid, in the layouts of [`AirGrid`]. `T = f64` for the CPU reference,
/// `T = f32` for what goes to and comes from the GPU.
#[derive(Clone, Debug, PartialEq)]
pub struct AirFields<T> {
    /// Face velocities [m/s] per axis (x faces, y faces, z faces).
    pub velocity: [Vec<T>; 3],
    /// Air temperature T_c per cell [°C] (Eq. 4.1).
    pub temperature: Vec<T>,
    /// Vapour density ρ_c per cell [kg/m³] (Eq. 4.2); the cell's vapour mass is ρ_c Δx³.
    pub vapour: Vec<T>,
    /// Cell kinds (Alg. 4.1 line 7).
    pub kind: Vec<CellKind>,
    /// Boundary velocity of liquid cells (the mean particle velocity, [m/s]); zero elsewhere.
    pub cell_velocity: Vec<[T; 3]>,
}

impl<T: Copy + Default> AirFields<T> {
    /// Still air of uniform temperature and vapour density, every cell air.
    pub fn uniform(grid: &AirGrid, temperature: T, vapour: T) -> Self {
        let n = grid.cell_count();
        AirFields {
            velocity: Axis::ALL.map(|a| vec![T::default(); grid.face_count(a)]),
            temperature: vec![temperature; n],
            vapour: vec![vapour; n],
            kind: vec![CellKind::Air; n],
            cell_velocity: vec![[T::default(); 3]; n],
        }
    }
}

impl AirFields<f64> {
    pub fn to_f32(&self) -> AirFields<f32> {
        let v = |x: &Vec<f64>| x.iter().map(|&a| a as f32).collect::<Vec<f32>>();
        AirFields {
            velocity: [
                v(&self.velocity[0]),
                v(&self.velocity[1]),
                v(&self.velocity[2]),
            ],
            temperature: v(&self.temperature),
            vapour: v(&self.vapour),
            kind: self.kind.clone(),
            cell_velocity: self
                .cell_velocity
                .iter()
                .map(|c| c.map(|a| a as f32))
                .collect(),
        }
    }
}

impl AirFields<f32> {
    pub fn to_f64(&self) -> AirFields<f64> {
        let v = |x: &Vec<f32>| x.iter().map(|&a| a as f64).collect::<Vec<f64>>();
        AirFields {
            velocity: [
                v(&self.velocity[0]),
                v(&self.velocity[1]),
                v(&self.velocity[2]),
            ],
            temperature: v(&self.temperature),
            vapour: v(&self.vapour),
            kind: self.kind.clone(),
            cell_velocity: self
                .cell_velocity
                .iter()
                .map(|c| c.map(|a| a as f64))
                .collect(),
        }
    }
}
