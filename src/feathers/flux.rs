//! Concentration fluxes of the particle fluid at any position (dissertation Sec. 6.5), in f64:
//! the plain-Rust reference of the GPU flux lookups.
//!
//! With corrected SPH Ŵ_j(x) = W(x − x_j) / Σ_k V_k W(x − x_k) (Eq. 3.12):
//! - advective flux j_a(x) = (Σ c_j V_j Ŵ_j(x)) (Σ v_j V_j Ŵ_j(x))  (Eq. 6.12);
//! - diffusive flux at particle i: j_d(x_i) = −D Σ_j (c_j − c_i) (V_i + V_j) / 2 ∇_i W_ij
//!   (Eq. 6.13 with the difference gradient of Eq. 3.6, so that j_d = −D ∇c; the same sum as
//!   the solver's transport pass);
//! - diffusive flux at x: j_d(x) = Σ j_d(x_j) V_j Ŵ_j(x)  (Eq. 6.14).

use std::collections::HashMap;

use glam::{DVec3, IVec3};

use crate::sim::kernels::{grad_spiky, w_poly6};

/// Σ V W below which a position counts as outside the fluid (relative to a full neighbourhood,
/// which sums to about 1 with the normalised poly6 and volumes V = s³).
pub const MIN_COVERAGE: f64 = 0.05;

/// The fluid as the flux lookups see it.
pub struct ParticleFluid {
    pub position: Vec<DVec3>,
    pub velocity: Vec<DVec3>,
    pub concentration: Vec<f64>,
    /// Particle volumes V_j (m³).
    pub volume: Vec<f64>,
    /// Diffusive flux per particle (Eq. 6.13).
    pub diffusive_flux: Vec<DVec3>,
    /// Support radius h.
    pub h: f64,
    grid: HashMap<IVec3, Vec<u32>>,
}

/// The fields at one position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluxSample {
    /// Corrected-SPH concentration c(x) and velocity v(x).
    pub concentration: f64,
    pub velocity: DVec3,
    /// Advective flux j_a = c v (Eq. 6.12) and diffusive flux j_d (Eq. 6.14).
    pub advective: DVec3,
    pub diffusive: DVec3,
}

impl ParticleFluid {
    /// A fluid of particles with the diffusive flux of Eq. 6.13 computed here for diffusivity
    /// `diffusivity` (m²/s).
    pub fn new(
        position: Vec<DVec3>,
        velocity: Vec<DVec3>,
        concentration: Vec<f64>,
        volume: Vec<f64>,
        h: f64,
        diffusivity: f64,
    ) -> Self {
        let n = position.len();
        let mut fluid = Self::with_diffusive_flux(
            position,
            velocity,
            concentration,
            volume,
            vec![DVec3::ZERO; n],
            h,
        );
        fluid.diffusive_flux = (0..fluid.position.len())
            .map(|i| fluid.particle_diffusive_flux(i, diffusivity))
            .collect();
        fluid
    }

    /// A fluid whose diffusive flux per particle is given (the solver's transport pass).
    pub fn with_diffusive_flux(
        position: Vec<DVec3>,
        velocity: Vec<DVec3>,
        concentration: Vec<f64>,
        volume: Vec<f64>,
        diffusive_flux: Vec<DVec3>,
        h: f64,
    ) -> Self {
        let mut fluid = Self {
            diffusive_flux,
            position,
            velocity,
            concentration,
            volume,
            h,
            grid: HashMap::new(),
        };
        for (i, p) in fluid.position.iter().enumerate() {
            fluid.grid.entry(fluid.cell(*p)).or_default().push(i as u32);
        }
        fluid
    }

    /// The fluid the solver's flux lookups see (its state at the start of the last step, with
    /// its own j_d), in f64.
    pub fn from_snapshot(snap: &crate::sim::gpu::FluxSnapshot) -> Self {
        Self::with_diffusive_flux(
            snap.position.iter().map(|p| p.as_dvec3()).collect(),
            snap.velocity.iter().map(|v| v.as_dvec3()).collect(),
            snap.concentration.iter().map(|&c| c as f64).collect(),
            snap.volume.iter().map(|&v| v as f64).collect(),
            snap.jd.iter().map(|j| j.as_dvec3()).collect(),
            snap.h as f64,
        )
    }

    fn cell(&self, p: DVec3) -> IVec3 {
        (p / self.h).floor().as_ivec3()
    }

    /// The particles within h of `x`, with x − x_j.
    fn neighbours(&self, x: DVec3) -> impl Iterator<Item = (usize, DVec3)> + '_ {
        let c = self.cell(x);
        let h2 = self.h * self.h;
        (-1..=1)
            .flat_map(move |dz| {
                (-1..=1).flat_map(move |dy| (-1..=1).map(move |dx| IVec3::new(dx, dy, dz)))
            })
            .filter_map(move |d| self.grid.get(&(c + d)))
            .flatten()
            .filter_map(move |&j| {
                let d = x - self.position[j as usize];
                (d.length_squared() < h2).then_some((j as usize, d))
            })
    }

    /// Eq. 6.13 at particle `i` (spiky gradient, as the solver's transport pass).
    /// Solver runs carry their own j_d per particle; this is for fluids built from data.
    fn particle_diffusive_flux(&self, i: usize, diffusivity: f64) -> DVec3 {
        let xi = self.position[i];
        let mut j_d = DVec3::ZERO;
        for (j, d) in self.neighbours(xi) {
            if j == i {
                continue;
            }
            let g = DVec3::from(grad_spiky(d.to_array(), d.length(), self.h));
            j_d += (self.concentration[j] - self.concentration[i])
                * 0.5
                * (self.volume[i] + self.volume[j])
                * g;
        }
        -diffusivity * j_d
    }

    /// The fluxes at `x`, or None outside the fluid (Σ V W below [`MIN_COVERAGE`]).
    pub fn sample(&self, x: DVec3) -> Option<FluxSample> {
        let (mut sum_w, mut c, mut v, mut j_d) = (0.0, 0.0, DVec3::ZERO, DVec3::ZERO);
        for (j, d) in self.neighbours(x) {
            let w = self.volume[j] * w_poly6(d.length_squared(), self.h);
            sum_w += w;
            c += w * self.concentration[j];
            v += w * self.velocity[j];
            j_d += w * self.diffusive_flux[j];
        }
        if sum_w < MIN_COVERAGE {
            return None;
        }
        let (c, v) = (c / sum_w, v / sum_w);
        Some(FluxSample {
            concentration: c,
            velocity: v,
            advective: c * v,
            diffusive: j_d / sum_w,
        })
    }
}

/// The air grid (ch. 4) as a flux for the stream feathers (`feathers.flux = "air"`): the air
/// carries no concentration, so c = 1 and j = u, the face velocities trilinear per component
/// (`air::sample::velocity_at`, the twin of common/air_sample.wgsl). Undefined outside the grid
/// box and in solid cells.
pub struct AirFlux<'a> {
    pub grid: &'a crate::air::AirGrid,
    pub fields: &'a crate::air::AirFields<f64>,
}

impl AirFlux<'_> {
    /// The air's flux at `x`, or None where the air does not reach.
    pub fn sample(&self, x: DVec3) -> Option<FluxSample> {
        use crate::air::sample::{holds, velocity_at};
        if !holds(self.grid, &self.fields.kind, x) {
            return None;
        }
        let u = velocity_at(self.grid, &self.fields.velocity, x);
        Some(FluxSample {
            concentration: 1.0,
            velocity: u,
            advective: u,
            diffusive: DVec3::ZERO,
        })
    }
}
