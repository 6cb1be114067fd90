//! Where a frame's particles come from: the GPU solver of ch. 3, or particles sampled from the
//! scene that never move. Imported particle files (another SPH code's output) join here.

use crate::gpu::{GpuContext, GpuError};
use crate::scene::sample_particles;
use crate::settings::Settings;
use crate::sim::gpu::{GpuSolver, SimError};
use crate::sim::ParticleBuffers;

// One per runtime: the size of the variants does not matter.
#[allow(clippy::large_enum_variant)]
pub enum ParticleSource {
    /// `simulation.enabled`: the solver steps the particles on the GPU.
    Simulated(GpuSolver),
    /// The scene's fluid blocks sampled once and drawn as they are.
    Still {
        particles: ParticleBuffers,
        /// (ρ, p, q, A) with q marking the surface (`sim::still_fields`), so the renderer's
        /// surface detection works without a solver.
        fields: wgpu::Buffer,
    },
}

impl ParticleSource {
    /// The source `settings` asks for: the solver when `simulation.enabled`, else still
    /// particles.
    pub fn new(ctx: &GpuContext, settings: &Settings) -> Result<Self, SimError> {
        if settings.simulation.enabled {
            // Size, forces and frame time are checked before anything is sampled.
            let mut solver = GpuSolver::from_settings(ctx, settings)?;
            // The air phase of ch. 4 steps after every SPH step, on the solver's buffers.
            let air = crate::air::setup::AirSetup::from_settings(settings)
                .map_err(|e| SimError::Setup(format!("{}: {}", e.path, e.message)))?;
            if let Some(setup) = air {
                log::info!("air: {}", setup.describe());
                let air = crate::air::sim::AirSim::new(ctx, setup, &solver)?;
                solver.attach(std::sync::Arc::new(air));
            }
            return Ok(Self::Simulated(solver));
        }
        crate::sim::guard::check_size(settings, &ctx.device.limits())?;
        Ok(Self::still(ctx, settings)?)
    }

    fn still(ctx: &GpuContext, settings: &Settings) -> Result<Self, GpuError> {
        let set = sample_particles(settings);
        let particles = ParticleBuffers::upload(ctx, &set, set.len())?;
        let fields = crate::sim::still_fields(ctx, &set, settings.simulation.particle_spacing);
        Ok(Self::Still { particles, fields })
    }

    /// The particle buffers the renderers read.
    /// The air phase stepping with the solver, if `air.enabled`.
    pub fn air(&self) -> Option<&crate::air::sim::AirSim> {
        self.solver()
            .and_then(|s| s.extension::<crate::air::sim::AirSim>())
    }

    pub fn particles(&self) -> &ParticleBuffers {
        match self {
            Self::Simulated(s) => &s.particles,
            Self::Still { particles, .. } => particles,
        }
    }

    /// Per-particle (ρ, p, q = φ/d, A).
    pub fn fields(&self) -> &wgpu::Buffer {
        match self {
            Self::Simulated(s) => s.fields(),
            Self::Still { fields, .. } => fields,
        }
    }

    pub fn solver(&self) -> Option<&GpuSolver> {
        match self {
            Self::Simulated(s) => Some(s),
            Self::Still { .. } => None,
        }
    }

    pub fn solver_mut(&mut self) -> Option<&mut GpuSolver> {
        match self {
            Self::Simulated(s) => Some(s),
            Self::Still { .. } => None,
        }
    }

    /// The particle count as of the last upload or readback.
    pub fn particle_count(&self) -> u32 {
        match self {
            Self::Simulated(s) => s.particle_count(),
            Self::Still { particles, .. } => particles.count,
        }
    }

    /// Scene time reached (0 for still particles).
    pub fn time(&self) -> f32 {
        self.solver().map_or(0.0, |s| s.time())
    }
}
