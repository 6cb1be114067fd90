//! The phase transitions coupled to the solver and the air (Alg. 4.1 lines 14–18): one
//! [`PhaseSim`] step recorded after every SPH step and air step, into the same command buffer,
//! on the GPU without readback. Built from `[phase]` and the boundaries' `texture` tables when
//! `phase.enabled` and `air.enabled`; attach it after the [`AirSim`] it shares.
//!
//! A step, in order ([`PhaseStage::ALL`]):
//! 1. texel temperatures from the rigid particles (Eq. 3.12, l. 14);
//! 2. the wetting history (texels touched by liquid, A15);
//! 3. particle evaporation into the cells (Sec. 4.4.3, l. 15);
//! 4. Alg. 4.2, texels ↔ cells (l. 16);
//! 5. emission of particles from the films (Sec. 4.4.3, l. 17) and their append;
//! 6. merging and redistribution of small particles (Sec. 4.4.4, Eq. 4.12, l. 18).
//!
//! Every stage runs through the air step's dispatch arguments or checks the SPH step state, so
//! a skipped step changes nothing. [`PhaseSim::read_water_balance`] sums the water in the
//! three places it can be (liquid particles, vapour, films).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use glam::DVec3;

use crate::air::heat::area_calibration;
use crate::air::sim::AirSim;
use crate::gpu::read_buffers;
use crate::gpu::{GpuContext, ReadbackError, ShaderError};
use crate::phase::adjust::gpu::AdjustPasses;
use crate::phase::adjust::AdjustParams;
use crate::phase::atlas::{TexelAtlas, WATER_DENSITY};
use crate::phase::contact::NEVER;
use crate::phase::emit::{EmitParams, Footprints};
use crate::phase::gpu::contact::{ContactTexels, TexelContactPass};
use crate::phase::gpu::emit::{EmitPass, EmitTexels};
use crate::phase::gpu::particles::{EvapSources, ParticleEvaporation};
use crate::phase::gpu::texel_temperature::TexelTemperaturePass;
use crate::phase::gpu::texels::{PhaseParamsGpu, TexelExchange, TexelSources};
use crate::phase::PhaseParams;
use crate::settings::{PhaseSettings, Settings};
use crate::sim::gpu::append::AppendPass;
use crate::sim::gpu::{GpuSolver, StepExtension};

/// The per-texel state on the GPU (index t of [`TexelAtlas`]), with one dry texel more at
/// index `count` that no pass touches (the untextured surfaces' film when drawn).
pub struct TexelBuffers {
    /// `vec4<f32>` (x_t, A_t).
    pub position: wgpu::Buffer,
    /// `f32` m^max_t [kg].
    pub max_mass: wgpu::Buffer,
    /// `f32` m_t [kg].
    pub mass: wgpu::Buffer,
    /// `f32` time of the last liquid contact [s] ([`NEVER`]: none).
    pub last_contact: wgpu::Buffer,
    /// `u32` 1 while wetted (no condensation).
    pub wetted: wgpu::Buffer,
    pub count: u32,
}

impl TexelBuffers {
    fn new(ctx: &GpuContext, atlas: &TexelAtlas, film_density: f64) -> Self {
        let usage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let init =
            |label: &str, bytes: &[u8]| crate::phase::gpu::texels::init(ctx, label, bytes, usage);
        let n = atlas.texel_count();
        // One dry texel more at index n: the untextured boundaries' surfaces draw it.
        let position: Vec<[f32; 4]> = atlas
            .positions
            .iter()
            .zip(&atlas.areas)
            .map(|(x, a)| x.as_vec3().extend(*a as f32).to_array())
            .chain([[0.0; 4]])
            .collect();
        // The atlas is built for water of 1000 kg/m³; the film's own density scales it.
        let scale = film_density / WATER_DENSITY;
        let max_mass: Vec<f32> = atlas
            .max_masses
            .iter()
            .map(|m| (m * scale) as f32)
            .chain([0.0])
            .collect();
        TexelBuffers {
            position: init("texel position", bytemuck::cast_slice(&position)),
            max_mass: init("texel max mass", bytemuck::cast_slice(&max_mass)),
            mass: init("texel mass", bytemuck::cast_slice(&vec![0f32; n + 1])),
            last_contact: init(
                "texel last contact",
                bytemuck::cast_slice(&vec![NEVER as f32; n + 1]),
            ),
            wetted: init("texel wetted", bytemuck::cast_slice(&vec![0u32; n + 1])),
            count: n as u32,
        }
    }
}

/// The texel side of a step: only when some boundary is textured.
struct TexelSide {
    temperature: TexelTemperaturePass,
    contact: TexelContactPass,
    exchange: TexelExchange,
    /// None without seeds.
    emit: Option<(EmitPass, AppendPass)>,
}

/// The stages of one phase step in [`StepExtension::encode_step`]'s order, each recordable alone
/// with [`PhaseSim::encode_stage`] (the bench times them one by one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PhaseStage {
    /// Eq. 3.12: T_t from the rigid particles (l. 14).
    TexelTemperature,
    /// The wetting history (A15).
    Contact,
    /// Sec. 4.4.3: liquid particles into the cells (l. 15).
    ParticleEvaporation,
    /// Alg. 4.2: texels ↔ cells (l. 16).
    TexelExchange,
    /// Sec. 4.4.3: films → particles, with the append (l. 17).
    Emission,
    /// Sec. 4.4.4, Eq. 4.12: merge and redistribute (l. 18).
    Adjust,
}

impl PhaseStage {
    pub const ALL: [PhaseStage; 6] = [
        PhaseStage::TexelTemperature,
        PhaseStage::Contact,
        PhaseStage::ParticleEvaporation,
        PhaseStage::TexelExchange,
        PhaseStage::Emission,
        PhaseStage::Adjust,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PhaseStage::TexelTemperature => "texel temperature",
            PhaseStage::Contact => "wetting history",
            PhaseStage::ParticleEvaporation => "particle evaporation",
            PhaseStage::TexelExchange => "texel exchange",
            PhaseStage::Emission => "emission",
            PhaseStage::Adjust => "merge",
        }
    }
}

/// Water in each of its three places [kg] (f64 sums of the GPU's f32 values).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WaterBalance {
    /// Σ_i w_i m0 over the live liquid particles.
    pub liquid: f64,
    /// Σ_c (ρ_c + residual_c) V_c over the air cells.
    pub vapour: f64,
    /// Σ_t m_t over the texels.
    pub film: f64,
}

impl WaterBalance {
    pub fn total(&self) -> f64 {
        self.liquid + self.vapour + self.film
    }
}

/// One frame's water (`run.json` `frames[].water`, the Statistics panel): where it is and
/// the particles condensation added.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct WaterRecord {
    /// Σ w_i m0 over the live particles.
    pub liquid_kg: f64,
    /// Σ (ρ_c + residual) V_c over every cell.
    pub vapour_kg: f64,
    /// Σ m_t over the texels.
    pub film_kg: f64,
    /// The sum of the three: constant but for what open air faces and inlets let in or out.
    pub total_kg: f64,
    /// Live particles (merged and evaporated ones gone, emitted ones added).
    pub particles: u32,
    /// Particles the films emitted since the start, and emissions dropped for want of room.
    pub emitted: u32,
    pub emission_dropped: u32,
}

/// `[phase]` as the passes take it.
pub fn phase_params(s: &PhaseSettings) -> PhaseParams {
    PhaseParams {
        a: s.a,
        b: s.b,
        exaggeration: s.exaggeration,
        min_weight: s.min_weight as f64,
    }
}

fn adjust_params(s: &PhaseSettings, spacing: f64, h: f64) -> AdjustParams {
    AdjustParams {
        enabled: s.merge,
        // The proposal search covers the 27 cells of edge h around a particle.
        merge_radius: (s.merge_radius as f64).min(h / spacing),
        redistribute_threshold: s.redistribute_threshold as f64,
    }
}

pub struct PhaseSim {
    pub settings: std::sync::Mutex<PhaseSettings>,
    pub atlas: TexelAtlas,
    /// What the rigid renderer draws: the atlas's charts and, for every untextured boundary,
    /// its surfaces on the dry texel.
    pub render_charts: Vec<crate::phase::chart::Chart>,
    pub texels: TexelBuffers,
    air: Arc<AirSim>,
    evaporation: ParticleEvaporation,
    texel_side: Option<TexelSide>,
    adjust: AdjustPasses,
    emission: AtomicBool,
    /// m0 = ρ0 v of a full water particle [kg].
    pub particle_mass: f64,
    /// 1 / c_A (Eq. 3.18's calibration).
    area_scale: f64,
    spacing: f64,
    h: f64,
    /// Particles the solver's buffers hold room for.
    particle_capacity: u32,
    /// `f32` per cell: vapour not yet added to ρ_c in f32 (part of the cell's vapour).
    vapour_residual: wgpu::Buffer,
}

impl PhaseSim {
    /// The phase coupling of `scene` (`[phase]`, the boundaries) for the texels of `atlas`, bound to
    /// `solver`'s buffers and `air`'s grid; emitted particles get `material` and full ones weigh
    /// `particle_mass`. Attach it after `air` ([`GpuSolver::attach`]).
    pub fn new(
        ctx: &GpuContext,
        scene: &Settings,
        atlas: TexelAtlas,
        air: Arc<AirSim>,
        solver: &GpuSolver,
        material: u32,
        particle_mass: f64,
    ) -> Result<Self, ShaderError> {
        let settings = &scene.phase;
        let sources = solver.coupling_sources();
        let (spacing, h) = (sources.spacing as f64, sources.h as f64);
        let params = phase_params(settings);
        let texels = TexelBuffers::new(ctx, &atlas, settings.film_density as f64);
        let a = &solver.particles;
        let area_scale = 1.0 / area_calibration(spacing, h);
        let vapour_residual;
        let texel_side = if atlas.texel_count() > 0 {
            // The rigid neighbourhood in the solver's sorted order of boundary particles.
            let order = solver.boundary_order();
            let mut sorted_of = vec![0u32; order.len()];
            for (i, &k) in order.iter().enumerate() {
                sorted_of[k as usize] = i as u32;
            }
            let rigid = if order.is_empty() {
                atlas.rigid.clone()
            } else {
                atlas.rigid.remapped(&sorted_of)
            };
            // Adiabatic walls have no temperature of their own: the room's.
            let per_boundary =
                TexelAtlas::boundary_temperatures(&scene.boundaries, scene.air.temperature as f64);
            let temperature = TexelTemperaturePass::new(
                ctx,
                &atlas,
                &per_boundary,
                &rigid,
                &sources.boundary.thermal,
            )?;
            let contact = TexelContactPass::new(
                ctx,
                &sources,
                &ContactTexels {
                    position: &texels.position,
                    last_contact: &texels.last_contact,
                    wetted: &texels.wetted,
                    texel_count: texels.count,
                },
                sources.spacing,
                settings.wetting_time,
            )?;
            let exchange = TexelExchange::new(
                ctx,
                &air.buffers,
                &TexelSources {
                    position: &texels.position,
                    max_mass: &texels.max_mass,
                    temperature: &temperature.temperature,
                    wetted: &texels.wetted,
                    mass: &texels.mass,
                    positions: &atlas.positions,
                    solid: &air.setup.solid,
                },
                &params,
            )?;
            let emit = if atlas.seeds.is_empty() {
                None
            } else {
                let footprints = Footprints::from_texel_seeds(
                    atlas.seeds.iter().map(|s| s.position).collect(),
                    &atlas.footprints,
                );
                let append = AppendPass::new(ctx, solver, atlas.seeds.len() as u32)?;
                let emit = EmitPass::new(
                    ctx,
                    &sources,
                    &append,
                    &footprints,
                    &EmitTexels {
                        mass: &texels.mass,
                        temperature: &temperature.temperature,
                        last_contact: &texels.last_contact,
                        seed_of: &atlas.footprints,
                    },
                    &emit_params(settings, particle_mass, spacing),
                    material,
                )?;
                Some((emit, append))
            };
            vapour_residual = None;
            Some(TexelSide {
                temperature,
                contact,
                exchange,
                emit,
            })
        } else {
            // No texels: the particles' evaporation still needs the cells' residual.
            vapour_residual = Some(ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("air vapour residual"),
                size: (air.buffers.grid.cell_count() as u64 * 4).max(16),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }));
            None
        };
        let residual = match (&texel_side, vapour_residual) {
            (Some(t), _) => t.exchange.buffers.vapour_residual.clone(),
            (None, Some(r)) => r,
            (None, None) => unreachable!("one of the two is built above"),
        };
        let evaporation = ParticleEvaporation::new(
            ctx,
            &air.buffers,
            &EvapSources {
                cells: sources.cells,
                position: &a.position,
                velocity: &a.velocity,
                fields: sources.fields,
                temperature: &a.temperature,
                live: &a.live,
                grid_origin: sources.grid_origin,
                h: sources.h,
                grid_dims: sources.grid_dims,
                capacity: a.capacity,
                particle_mass,
                area_scale,
            },
            &residual,
            &params,
        )?;
        let adjust = AdjustPasses::for_solver(ctx, solver, &adjust_params(settings, spacing, h))?;
        let render_charts = atlas
            .charts
            .iter()
            .copied()
            .chain(
                crate::phase::atlas::surface_charts(&scene.boundaries)
                    .into_iter()
                    .filter(|c| scene.boundaries[c.boundary as usize].texture().is_none())
                    .map(|c| crate::phase::chart::Chart {
                        offset: texels.count,
                        ..c
                    }),
            )
            .collect();
        Ok(PhaseSim {
            render_charts,
            settings: std::sync::Mutex::new(settings.clone()),
            emission: AtomicBool::new(settings.emission),
            atlas,
            texels,
            air,
            evaporation,
            texel_side,
            adjust,
            particle_mass,
            area_scale,
            spacing,
            h,
            particle_capacity: a.capacity,
            vapour_residual: residual,
        })
    }
}

fn emit_params(s: &PhaseSettings, particle_mass: f64, spacing: f64) -> EmitParams {
    EmitParams {
        particle_mass,
        emit_weight: s.emit_weight as f64,
        wetting_time: s.wetting_time as f64,
        // "No fluid particle within s of the seed" (design note §2.9).
        contact_radius: spacing,
    }
}

impl PhaseSim {
    /// Records `stage` alone, as [`StepExtension::encode_step`] records it (recording every
    /// stage of [`PhaseStage::ALL`] in order is one phase step).
    pub fn encode_stage(&self, stage: PhaseStage, encoder: &mut wgpu::CommandEncoder) {
        let air = &self.air.buffers;
        let pass = |encoder: &mut wgpu::CommandEncoder| {
            encoder
                .begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(stage.name()),
                    timestamp_writes: None,
                })
                .forget_lifetime()
        };
        let texels = self.texel_side.as_ref();
        match stage {
            PhaseStage::TexelTemperature => {
                if let Some(t) = texels {
                    t.temperature.record(&mut pass(encoder));
                }
            }
            PhaseStage::Contact => {
                if let Some(t) = texels {
                    t.contact.record(&mut pass(encoder));
                }
            }
            PhaseStage::ParticleEvaporation => self.evaporation.encode(air, &mut pass(encoder)),
            PhaseStage::TexelExchange => {
                if let Some(t) = texels {
                    t.exchange.encode(air, &mut pass(encoder));
                }
            }
            PhaseStage::Emission => {
                if let Some((emit, append)) = texels.and_then(|t| t.emit.as_ref()) {
                    if self.emission.load(Ordering::Relaxed) {
                        emit.encode(encoder);
                        append.encode(encoder);
                    }
                }
            }
            PhaseStage::Adjust => self.adjust.encode(encoder),
        }
    }

    /// Takes live edits of `[phase]` (from the next recorded step on). `enabled` and
    /// `extra_particles` need a rebuild; everything else is a uniform write.
    pub fn set_settings(&self, ctx: &GpuContext, s: &PhaseSettings) {
        let mut applied = self.settings.lock().unwrap_or_else(|p| p.into_inner());
        if *applied == *s {
            return;
        }
        let params = phase_params(s);
        let cell_volume = self.air.buffers.grid.cell_volume();
        let mut evap = PhaseParamsGpu::new(&params, cell_volume, 0, self.particle_mass);
        evap.area_scale = self.area_scale as f32;
        ctx.queue
            .write_buffer(&self.evaporation.params, 0, bytemuck::bytes_of(&evap));
        if let Some(t) = &self.texel_side {
            t.exchange
                .buffers
                .write_params(ctx, cell_volume, &params, true);
            t.contact.set_wetting_time(ctx, s.wetting_time);
            if let Some((emit, _)) = &t.emit {
                emit.set_params(ctx, &emit_params(s, self.particle_mass, self.spacing));
            }
            if s.film_density != applied.film_density {
                let scale = s.film_density as f64 / WATER_DENSITY;
                let max_mass: Vec<f32> = self
                    .atlas
                    .max_masses
                    .iter()
                    .map(|m| (m * scale) as f32)
                    .collect();
                if !max_mass.is_empty() {
                    ctx.queue.write_buffer(
                        &self.texels.max_mass,
                        0,
                        bytemuck::cast_slice(&max_mass),
                    );
                }
            }
        }
        self.adjust
            .set_params(ctx, &adjust_params(s, self.spacing, self.h));
        self.emission.store(s.emission, Ordering::Relaxed);
        *applied = s.clone();
    }

    /// The water in particles, vapour and films now (one readback that waits for the GPU).
    /// The liquid counts every live particle as water of m0 = ρ0 v per unit weight.
    pub fn read_water_balance(
        &self,
        ctx: &GpuContext,
        solver: &GpuSolver,
    ) -> Result<WaterBalance, ReadbackError> {
        let cells = self.air.buffers.grid.cell_count() as u64;
        let a = &solver.particles;
        let bytes = read_buffers(
            ctx,
            &[
                (&a.live, 4),
                (&a.position, self.particle_capacity.max(1) as u64 * 16),
                (&self.air.buffers.vapour, cells * 4),
                (&self.vapour_residual, cells * 4),
                (&self.texels.mass, self.texels.count.max(1) as u64 * 4),
            ],
        )?;
        let live: u32 = bytemuck::pod_read_unaligned(&bytes[0][..4]);
        let live = live.min(self.particle_capacity) as usize;
        let position: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&bytes[1]);
        let vapour: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes[2]);
        let residual: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes[3]);
        let film: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes[4]);
        let cell_volume = self.air.buffers.grid.cell_volume();
        Ok(WaterBalance {
            liquid: position[..live]
                .iter()
                .map(|p| p[3].max(0.0) as f64)
                .sum::<f64>()
                * self.particle_mass,
            vapour: vapour
                .iter()
                .zip(&residual)
                .map(|(r, e)| (*r as f64 + *e as f64) * cell_volume)
                .sum(),
            film: film[..self.texels.count as usize]
                .iter()
                .map(|m| *m as f64)
                .sum(),
        })
    }

    /// The frame's [`WaterRecord`] (two small readbacks that wait for the GPU).
    pub fn water_record(
        &self,
        ctx: &GpuContext,
        solver: &GpuSolver,
    ) -> Result<WaterRecord, crate::sim::gpu::SimError> {
        let b = self.read_water_balance(ctx, solver)?;
        let counters = self.read_emitted(ctx)?.unwrap_or_default();
        Ok(WaterRecord {
            liquid_kg: b.liquid,
            vapour_kg: b.vapour,
            film_kg: b.film,
            total_kg: b.total(),
            particles: solver.read_live_count(ctx)?,
            emitted: counters.appended_total,
            emission_dropped: counters.dropped_total,
        })
    }

    /// Texel positions on the CPU (x_t).
    pub fn texel_positions(&self) -> &[DVec3] {
        &self.atlas.positions
    }

    /// Particles appended and requests dropped for want of room since the start (one
    /// readback), or None without seeds.
    pub fn read_emitted(
        &self,
        ctx: &GpuContext,
    ) -> Result<Option<crate::sim::gpu::append::AppendCounters>, crate::sim::gpu::SimError> {
        match self.texel_side.as_ref().and_then(|t| t.emit.as_ref()) {
            Some((_, append)) => Ok(Some(append.read_counters(ctx)?)),
            None => Ok(None),
        }
    }
}

impl StepExtension for PhaseSim {
    fn encode_step(&self, encoder: &mut wgpu::CommandEncoder) {
        for stage in PhaseStage::ALL {
            self.encode_stage(stage, encoder);
        }
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
