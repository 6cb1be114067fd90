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
            return Ok(Self::Simulated(simulated(ctx, settings)?));
        }
        crate::sim::guard::check_size(settings, &ctx.device.limits())?;
        Ok(Self::still(ctx, settings)?)
    }

    /// The phase coupling stepping with the solver, if `phase.enabled` (and air).
    pub fn phase(&self) -> Option<&crate::phase::sim::PhaseSim> {
        self.solver()
            .and_then(|s| s.extension::<crate::phase::sim::PhaseSim>())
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

/// A solver with the couplings of ch. 4 built on it, not yet attached (the bench times them
/// apart; a run attaches them, [`CoupledSolver::attach`]).
pub struct CoupledSolver {
    pub solver: GpuSolver,
    /// `air.enabled`.
    pub air: Option<std::sync::Arc<crate::air::sim::AirSim>>,
    /// `phase.enabled` with air.
    pub phase: Option<crate::phase::sim::PhaseSim>,
}

impl CoupledSolver {
    /// The solver with the air and then the phase coupling stepping after every SPH step.
    pub fn attach(self) -> GpuSolver {
        let mut solver = self.solver;
        if let Some(air) = self.air {
            solver.attach(air);
        }
        if let Some(phase) = self.phase {
            solver.attach(std::sync::Arc::new(phase));
        }
        solver
    }
}

/// The solver of `settings` with the air of ch. 4 (`air.enabled`) and the phase coupling
/// (`phase.enabled`) attached: each steps after every SPH step, on the solver's buffers.
fn simulated(ctx: &GpuContext, settings: &Settings) -> Result<GpuSolver, SimError> {
    Ok(build_coupled(ctx, settings)?.attach())
}

/// The solver of `settings` and, built on its buffers, the air (`air.enabled`) and the phase
/// coupling (`phase.enabled` with air), as a run has them.
pub fn build_coupled(ctx: &GpuContext, settings: &Settings) -> Result<CoupledSolver, SimError> {
    use crate::phase::atlas::TexelAtlas;
    let setup_error = |path: &str, message: &str| SimError::Setup(format!("{path}: {message}"));
    let air = crate::air::setup::AirSetup::from_settings(settings)
        .map_err(|e| setup_error(&e.path, &e.message))?;
    let phase_on = settings.phase.enabled && air.is_some();
    // The atlas needs the sampled boundary particles; the solver's capacity needs the atlas's
    // seeds (one emitted particle per seed at a time, or `phase.extra_particles`).
    let mut atlas: Option<TexelAtlas> = None;
    let mut particle_mass = 0.0;
    let material = water_material(settings);
    let mut solver = GpuSolver::from_settings_with_room(ctx, settings, |setup| {
        if !phase_on {
            return Ok(0);
        }
        let p = &setup.params;
        particle_mass = p.rest_volume()
            * p.materials
                .get(material as usize)
                .map_or(1000.0, |m| m.rest_density);
        let built = TexelAtlas::build(&settings.boundaries, p.spacing, p.h, None, &setup.boundary)
            .map_err(|e| setup_error(&e.path, &e.message))?;
        let room = match settings.phase.extra_particles {
            0 => built.seeds.len(),
            n => n as usize,
        };
        atlas = Some(built);
        Ok(room)
    })?;
    let Some(setup) = air else {
        return Ok(CoupledSolver {
            solver,
            air: None,
            phase: None,
        });
    };
    log::info!("air: {}", setup.describe());
    let air = std::sync::Arc::new(crate::air::sim::AirSim::new(ctx, setup, &solver)?);
    let mut phase = None;
    if let Some(atlas) = atlas {
        if settings.phase.emission {
            let threshold = settings.phase.emit_weight as f64 * particle_mass;
            for w in atlas.emission_warnings(threshold) {
                let (field, message) = w.split_once(": ").unwrap_or(("phase", &w));
                solver.add_warning(crate::settings::Warning::new(field, message));
            }
        }
        log::info!(
            "phase: {} texels on {} charts, {} seeds, room for {} particles",
            atlas.texel_count(),
            atlas.charts.len(),
            atlas.seeds.len(),
            solver.particles.capacity
        );
        phase = Some(crate::phase::sim::PhaseSim::new(
            ctx,
            settings,
            atlas,
            air.clone(),
            &solver,
            material,
            particle_mass,
        )?);
    }
    Ok(CoupledSolver {
        solver,
        air: Some(air),
        phase,
    })
}

/// The material emitted particles are made of: the one named "water", else the first fluid
/// block's, else the first.
pub fn water_material(settings: &Settings) -> u32 {
    let named = |name: &str| settings.materials.iter().position(|m| m.name == name);
    named("water")
        .or_else(|| settings.fluids.first().and_then(|f| named(&f.material)))
        .unwrap_or(0) as u32
}
