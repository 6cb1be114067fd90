//! The air phase coupled to the SPH solver: one air step (Alg. 4.1 lines 7–11) recorded after
//! every SPH step, into the same command buffer, reading the solver's buffers on the GPU
//! (no readback). Built from [`AirSetup`] when `air.enabled`; the renderer and the statistics
//! read its [`AirBuffers`].

use crate::air::gpu::classify::{ClassifyInputs, ClassifyPass};
use crate::air::gpu::forces::ForcesPass;
use crate::air::gpu::heat::{solver_materials, HeatCoupling, HeatSources};
use crate::air::gpu::projection::{
    next_recorded_iterations, GpuPressureReport, Projection, ProjectionOptions,
};
use crate::air::gpu::step::StepArgsPass;
use crate::air::gpu::transport::{Advection, Diffusion};
use crate::air::gpu::AirBuffers;
use crate::air::heat::{area_calibration, HeatParams};
use crate::air::setup::AirSetup;
use crate::gpu::{GpuContext, ShaderError};
use crate::sim::gpu::{GpuSolver, StepExtension};

pub struct AirSim {
    pub setup: AirSetup,
    pub buffers: AirBuffers,
    step_args: StepArgsPass,
    classify: ClassifyPass,
    forces: ForcesPass,
    advection: Advection,
    diffusion: Diffusion,
    pub projection: Projection,
    /// Line 13: heat exchange air ↔ liquid particles and thermostat walls.
    heat: HeatCoupling,
    /// `air.pressure.max_iterations` now (live edits change it).
    max_iterations: std::sync::atomic::AtomicU32,
}

impl AirSim {
    /// The air of `setup` bound to `solver`'s buffers (attach it with [`GpuSolver::attach`]).
    pub fn new(ctx: &GpuContext, setup: AirSetup, solver: &GpuSolver) -> Result<Self, ShaderError> {
        let fields = setup.fields.to_f32();
        let buffers = AirBuffers::new(ctx, &setup.grid, &setup.params, &setup.inlets, &fields);
        let sources = solver.coupling_sources();
        let classify = ClassifyPass::new(
            ctx,
            &buffers,
            &ClassifyInputs {
                sph_cells: sources.cells,
                sorted_velocity: sources.sorted_velocity,
                sph_dims: sources.grid_dims,
            },
        )?;
        let forces = ForcesPass::new(ctx, &buffers)?;
        let advection = Advection::new(ctx, &buffers)?;
        let diffusion = Diffusion::new(ctx, &buffers)?;
        let projection = Projection::new(
            ctx,
            &buffers,
            &ProjectionOptions {
                recorded_iterations: setup.params.pressure_max_iterations,
                ..Default::default()
            },
        )?;
        let h = sources.h as f64;
        let heat = HeatCoupling::new(
            ctx,
            &buffers,
            &HeatSources::from_coupling(&sources, solver.particles.capacity),
            &solver_materials(&solver.params),
            &HeatParams {
                air_heat_capacity: setup.heat_capacity,
                air_conductivity: setup.heat_conductivity,
                ..HeatParams::air(setup.params.density, h)
            },
            1.0 / area_calibration(sources.spacing as f64, h),
        )?;
        let step_args = StepArgsPass::new(ctx, &buffers, sources.state)?;
        Ok(AirSim {
            max_iterations: setup.params.pressure_max_iterations.into(),
            setup,
            buffers,
            step_args,
            classify,
            forces,
            advection,
            diffusion,
            projection,
            heat,
        })
    }

    /// The recording policy ([`next_recorded_iterations`]) after the solve `report`.
    pub fn adapt_recorded_iterations(&self, ctx: &GpuContext, report: &GpuPressureReport) {
        let max = self
            .max_iterations
            .load(std::sync::atomic::Ordering::Relaxed);
        let next = next_recorded_iterations(report, max);
        if next != self.projection.recorded_iterations() {
            self.projection.set_recorded_iterations(ctx, next);
        }
    }

    /// A live edit of `air.pressure.max_iterations`: the next batch records that many.
    pub fn set_max_iterations(&self, ctx: &GpuContext, n: u32) {
        use std::sync::atomic::Ordering;
        if self.max_iterations.swap(n, Ordering::Relaxed) != n {
            self.projection.set_recorded_iterations(ctx, n);
        }
    }
}

impl AirSim {
    /// Every buffer besides [`Self::buffers`]' fields that an air step writes and a caller
    /// may read (the step's reports: conservation balance, diffusion plan, CG state, heat
    /// exchange scratch), named, for tests that check a skipped step changes nothing.
    pub fn report_buffers(&self) -> Vec<(&'static str, &wgpu::Buffer)> {
        vec![
            ("advection report", self.advection.report_buffer()),
            ("diffusion plan", self.diffusion.plan_buffer()),
            ("cg state", self.projection.state()),
            ("heat next T_c", &self.heat.next),
            ("heat s_c", &self.heat.limits),
        ]
    }
}

impl StepExtension for AirSim {
    fn encode_step(&self, encoder: &mut wgpu::CommandEncoder) {
        {
            let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("air classify + forces"),
                timestamp_writes: None,
            });
            self.step_args.encode(&mut c);
            // Line 7, then line 8 (boundary faces, vorticity confinement, buoyancy).
            self.classify.encode(&mut c);
            self.forces.encode(&mut c);
        }
        // Lines 9–11.
        self.advection.encode(encoder);
        self.diffusion.encode(encoder);
        self.projection.encode(encoder);
        let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("air heat exchange"),
            timestamp_writes: None,
        });
        self.heat.encode(&mut c);
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }

    /// Records only as many CG iterations as the last solve needed and a margin
    /// ([`next_recorded_iterations`]): the GPU stops the solve itself, but each recorded
    /// iteration after the stop still costs its empty dispatches (about 190 of the 200 by
    /// default: 462 → 132 ms per projection at 32³ on llvmpipe, `sphlux bench air`). A solve that
    /// runs out of recorded iterations gets the maximum again in the next batch.
    fn after_batch(&self, ctx: &GpuContext) -> Result<(), crate::gpu::ReadbackError> {
        let report = self.projection.read_report(ctx)?;
        self.adapt_recorded_iterations(ctx, &report);
        Ok(())
    }
}

/// The phases of one air step in [`StepExtension::encode_step`]'s order, each recordable alone
/// with [`AirSim::encode_phase`] (the bench times them one by one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AirPhase {
    /// Δτ and the dispatch arguments from the SPH step state (no line of Alg. 4.1: the
    /// coupling's bookkeeping).
    StepArgs,
    /// Line 7: cell classes from the particles.
    Classify,
    /// Line 8: boundary faces, vorticity confinement, buoyancy.
    Forces,
    /// Line 9 with the conservation correction.
    Advection,
    /// Line 10.
    Diffusion,
    /// Line 11: MG-PCG with the GPU-side stop.
    Projection,
    /// Line 13: heat exchange with the particles and thermostat walls.
    Heat,
}

impl AirPhase {
    pub const ALL: [AirPhase; 7] = [
        AirPhase::StepArgs,
        AirPhase::Classify,
        AirPhase::Forces,
        AirPhase::Advection,
        AirPhase::Diffusion,
        AirPhase::Projection,
        AirPhase::Heat,
    ];

    pub fn name(self) -> &'static str {
        match self {
            AirPhase::StepArgs => "step args",
            AirPhase::Classify => "classify",
            AirPhase::Forces => "forces",
            AirPhase::Advection => "advection",
            AirPhase::Diffusion => "diffusion",
            AirPhase::Projection => "projection",
            AirPhase::Heat => "heat",
        }
    }
}

impl AirSim {
    /// Records `phase` alone, as [`StepExtension::encode_step`] records it; recording every
    /// phase of [`AirPhase::ALL`] in order is one air step. The phases read the dispatch
    /// arguments [`AirPhase::StepArgs`] last wrote.
    pub fn encode_phase(&self, phase: AirPhase, encoder: &mut wgpu::CommandEncoder) {
        let pass = |encoder: &mut wgpu::CommandEncoder| {
            encoder
                .begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(phase.name()),
                    timestamp_writes: None,
                })
                .forget_lifetime()
        };
        match phase {
            AirPhase::StepArgs => self.step_args.encode(&mut pass(encoder)),
            AirPhase::Classify => self.classify.encode(&mut pass(encoder)),
            AirPhase::Forces => self.forces.encode(&mut pass(encoder)),
            AirPhase::Advection => self.advection.encode(encoder),
            AirPhase::Diffusion => self.diffusion.encode(encoder),
            AirPhase::Projection => self.projection.encode(encoder),
            AirPhase::Heat => self.heat.encode(&mut pass(encoder)),
        }
    }
}
