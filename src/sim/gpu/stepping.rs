//! The start of each step and the step bookkeeping.
//!
//! `sph_time_step` (one thread) picks the CFL time step (Eq. 2.13) and writes the step's
//! indirect dispatch arguments from the live particle count: all zero once the frame's target
//! time is reached, so a batch of recorded steps ends early for free. The CPU side
//! ([`Stepping`]) is the one path every entry point of the solver takes after a batch: it
//! keeps the last step state read back, the live count, the time step that sizes the next
//! batch and the PCISPH iterations the next batch records, and turns a failure into an error.

use super::buffers::SolverBuffers;
use super::{shader, SimError};
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, ShaderError};
use crate::sim::gpu_types::{failure, ReduceGpu, SimParams, StepState};
use crate::sim::ParticleBuffers;

/// Most steps recorded into one batch of [`super::GpuSolver::advance_to`].
pub const MAX_BATCH: u32 = 64;

/// Particle-steps per batch of a large scene: a batch of [`MAX_BATCH`] steps up to this many
/// particles / 64, fewer above (one step from about 1 M particles), so that a large scene reads
/// its state back, and logs its progress, every few seconds even on a software GPU. Depends on
/// the count only, so runs stay deterministic.
pub const BATCH_PARTICLES: u64 = 16 * 1024;

/// Frame times the GPU goes on to by itself (`StepState::next_targets`).
pub const QUEUED_TARGETS: usize = 4;

/// Bytes of the live count buffer read back with the step state (`ParticleBuffers::live`).
pub const LIVE_BYTES: u64 = 16;

pub struct TimeStepPass {
    time_step: BoundKernel,
}

impl TimeStepPass {
    pub fn new(
        ctx: &GpuContext,
        b: &SolverBuffers,
        a: &ParticleBuffers,
    ) -> Result<Self, ShaderError> {
        let time_step = shader(ctx, "sph_time_step.wgsl")?
            .compute(
                ctx,
                "time_step",
                &[
                    uniform("params"),
                    storage_rw("state"),
                    storage_rw("reduce"),
                    storage_rw("args"),
                    storage_read("live"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("state", &b.state),
                    ("reduce", &b.reduce),
                    ("args", &b.args),
                    ("live", &a.live),
                ],
            )?;
        Ok(Self { time_step })
    }

    /// Records the step's start (one thread).
    pub fn encode(&self, c: &mut wgpu::ComputePass<'_>) {
        self.time_step.dispatch(c, 1, 1, 1);
    }
}

/// The step state before the first step: nothing to solve, and the maximum of iterations
/// recorded until a batch tells how many are needed.
pub fn initial_state(params: &SimParams) -> StepState {
    StepState {
        done: 1,
        recorded_iterations: params.max_iterations,
        dt_scale: 1.0,
        ..Default::default()
    }
}

/// The reductions before the first step: the fastest initial particle and the largest body
/// acceleration set the first CFL time step.
pub fn initial_reduce(v0_max: f32, max_acceleration: f32) -> ReduceGpu {
    ReduceGpu {
        v_max: v0_max.to_bits(),
        a_max: max_acceleration.to_bits(),
        ..Default::default()
    }
}

/// One readback of the step bookkeeping: the step state, the reductions and the live count,
/// in the order of [`super::GpuSolver::state_sources`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateReadback {
    pub state: StepState,
    pub reduce: ReduceGpu,
    pub live: u32,
}

impl StateReadback {
    pub const STATE_BYTES: usize = std::mem::size_of::<StepState>();
    pub const REDUCE_BYTES: usize = std::mem::size_of::<ReduceGpu>();
    pub const BYTES: usize = Self::STATE_BYTES + Self::REDUCE_BYTES + LIVE_BYTES as usize;

    /// Parses the concatenated bytes (any alignment; longer input is fine).
    pub fn parse(bytes: &[u8]) -> Result<Self, SimError> {
        if bytes.len() < Self::BYTES {
            return Err(SimError::Readback(format!(
                "the step state readback holds {} bytes, expected {}",
                bytes.len(),
                Self::BYTES
            )));
        }
        let (s, rest) = bytes.split_at(Self::STATE_BYTES);
        let (r, live) = rest.split_at(Self::REDUCE_BYTES);
        Ok(Self {
            state: bytemuck::pod_read_unaligned(s),
            reduce: bytemuck::pod_read_unaligned(r),
            live: bytemuck::pod_read_unaligned(&live[..4]),
        })
    }
}

/// The CPU's side of the step bookkeeping.
#[derive(Clone, Debug)]
pub struct Stepping {
    /// PCISPH iterations recorded per step of the next batch (see sph_pcisph_control.wgsl).
    recorded_iterations: u32,
    /// The step state as last read back (only the GPU changes it between readbacks).
    last_state: StepState,
    /// Time step of the last batch (sizes the next one).
    last_dt: f32,
    /// The live particle count at the last readback (or the upload).
    live_count: u32,
}

impl Stepping {
    pub fn new(params: &SimParams, initial: StepState) -> Self {
        Self {
            recorded_iterations: params.max_iterations,
            last_state: initial,
            last_dt: params.dt_max,
            live_count: params.particle_count,
        }
    }

    pub fn last_state(&self) -> &StepState {
        &self.last_state
    }

    pub fn live_count(&self) -> u32 {
        self.live_count
    }

    pub fn recorded_iterations(&self) -> u32 {
        self.recorded_iterations
    }

    /// Sets the time the next recorded steps advance to, then on to each of `next` (at most
    /// [`QUEUED_TARGETS`], increasing) without waiting for the CPU.
    pub fn write_targets(ctx: &GpuContext, state: &wgpu::Buffer, target: f32, next: &[f32]) {
        let target_offset = std::mem::offset_of!(StepState, target_time) as u64;
        ctx.queue
            .write_buffer(state, target_offset, bytemuck::bytes_of(&target));
        let mut queued = [0.0f32; QUEUED_TARGETS];
        for (q, t) in queued.iter_mut().zip(next) {
            *q = *t;
        }
        let queued_offset = std::mem::offset_of!(StepState, next_targets) as u64;
        ctx.queue
            .write_buffer(state, queued_offset, bytemuck::bytes_of(&queued));
    }

    /// Before a batch: tells the GPU how many PCISPH iterations it records per step, and
    /// resets the peak-iteration counter.
    pub fn begin_batch(&self, ctx: &GpuContext, state: &wgpu::Buffer) {
        let offset = std::mem::offset_of!(StepState, recorded_iterations) as u64;
        ctx.queue
            .write_buffer(state, offset, bytemuck::bytes_of(&self.recorded_iterations));
        let peak = std::mem::offset_of!(StepState, peak_iterations) as u64;
        ctx.queue
            .write_buffer(state, peak, bytemuck::bytes_of(&0u32));
    }

    /// Steps to record for reaching `target`: the time left over the last time step, one
    /// more for rounding, at most [`MAX_BATCH`] and fewer for large scenes
    /// ([`BATCH_PARTICLES`]; steps past the target cost nothing).
    pub fn batch_len(&self, target: f32, dt_min: f32) -> u32 {
        let remaining = target - self.last_state.time;
        let most = (MAX_BATCH as u64 * BATCH_PARTICLES / self.live_count.max(1) as u64)
            .clamp(1, MAX_BATCH as u64) as u32;
        ((remaining / self.last_dt.max(dt_min).max(1e-6)).ceil() as u32 + 1).clamp(1, most)
    }

    /// After a batch, whichever entry point recorded it: takes the state read back (a read
    /// older than the last one is ignored), adapts the recorded iterations and reports a
    /// blow-up.
    pub fn accept(
        &mut self,
        read: StateReadback,
        params: &SimParams,
    ) -> Result<StepState, SimError> {
        let state = read.state;
        if state.step < self.last_state.step {
            // Read before a blocking advance that has since moved on.
            return Ok(self.last_state);
        }
        self.recorded_iterations = next_recorded_iterations(&self.last_state, &state, params);
        self.last_state = state;
        self.last_dt = state.dt.max(params.dt_min);
        self.live_count = read.live;
        match failure_of(&state, params) {
            Some(e) => Err(e),
            None => Ok(state),
        }
    }

    /// Keeps the recorded iterations within new iteration bounds (a live edit).
    pub fn clamp_recorded_iterations(&mut self, params: &SimParams) {
        self.recorded_iterations = self
            .recorded_iterations
            .clamp(params.min_iterations.max(1), params.max_iterations.max(1));
    }
}

/// The maximum after a batch in which a step ran out of recorded iterations, otherwise a few
/// more than the most any step of the batch needed.
pub fn next_recorded_iterations(before: &StepState, after: &StepState, params: &SimParams) -> u32 {
    let max = params.max_iterations;
    if after.capped_steps > before.capped_steps {
        max
    } else {
        (after.peak_iterations + 3)
            .max(params.min_iterations + 2)
            .min(max)
    }
}

/// The error a step state reports, if the run blew up or ran away. A blow-up that a force far
/// beyond what the time step resolves explains names that force's setting.
pub fn failure_of(s: &StepState, params: &SimParams) -> Option<SimError> {
    if s.failure == 0 {
        return None;
    }
    if let Some(e) = crate::sim::guard::gpu_runaway(s, params) {
        return Some(e);
    }
    let what = match s.failure {
        failure::NON_FINITE => {
            "positions, velocities, concentrations or temperatures became non-finite".to_string()
        }
        _ => format!("a particle moved faster than {:.1} m/s", params.speed_limit),
    };
    Some(match crate::sim::guard::strongest_force(params, s.dt) {
        Some((field, a)) => SimError::Runaway {
            step: s.failed_step,
            time: s.time,
            what,
            advice: super::guard::force_advice(a),
            field,
        },
        None => SimError::BlewUp {
            step: s.failed_step,
            time: s.time,
            what,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> SimParams {
        SimParams {
            min_iterations: 3,
            max_iterations: 50,
            dt_min: 1e-5,
            dt_max: 4e-3,
            speed_limit: 12.5,
            particle_count: 7,
            ..bytemuck::Zeroable::zeroed()
        }
    }

    fn read(state: StepState, live: u32) -> StateReadback {
        StateReadback {
            state,
            reduce: ReduceGpu::default(),
            live,
        }
    }

    #[test]
    fn the_readback_parses_from_unaligned_bytes_and_rejects_short_ones() {
        let state = StepState {
            step: 9,
            time: 0.25,
            ..Default::default()
        };
        let reduce = ReduceGpu {
            clamped: 4,
            ..Default::default()
        };
        let mut bytes = vec![0u8];
        bytes.extend_from_slice(bytemuck::bytes_of(&state));
        bytes.extend_from_slice(bytemuck::bytes_of(&reduce));
        bytes.extend_from_slice(bytemuck::cast_slice(&[5u32, 8, 0, 0]));
        let r = StateReadback::parse(&bytes[1..]).unwrap();
        assert_eq!(
            r,
            StateReadback {
                state,
                reduce,
                live: 5
            }
        );
        assert!(matches!(
            StateReadback::parse(&bytes[1..StateReadback::BYTES]),
            Err(SimError::Readback(_))
        ));
    }

    #[test]
    fn every_entry_point_shares_the_iteration_recording_and_the_failure_check() {
        let p = params();
        let mut s = Stepping::new(&p, initial_state(&p));
        assert_eq!(s.recorded_iterations(), 50);
        assert_eq!(s.live_count(), 7);
        // A batch whose steps needed at most 4 iterations records 7 next.
        let after = StepState {
            step: 3,
            time: 0.25,
            dt: 0.0625,
            peak_iterations: 4,
            ..Default::default()
        };
        assert_eq!(s.accept(read(after, 6), &p).unwrap(), after);
        assert_eq!(s.recorded_iterations(), 7);
        assert_eq!(s.live_count(), 6);
        // 0.75 s left at Δt = 1/16 s: 12 steps and one for rounding.
        assert_eq!(s.batch_len(1.0, p.dt_min), 13);
        assert_eq!(s.batch_len(100.0, p.dt_min), MAX_BATCH);
        // A large scene records fewer steps per batch, one from about a million particles.
        let mut large = s.clone();
        large.live_count = 256 * 1024;
        assert_eq!(large.batch_len(100.0, p.dt_min), 4);
        large.live_count = 8 << 20;
        assert_eq!(large.batch_len(100.0, p.dt_min), 1);
        // A capped step: the maximum again.
        let capped = StepState {
            step: 5,
            capped_steps: 1,
            ..after
        };
        s.accept(read(capped, 6), &p).unwrap();
        assert_eq!(s.recorded_iterations(), 50);
        // An older read changes nothing.
        assert_eq!(s.accept(read(after, 1), &p).unwrap(), capped);
        assert_eq!(s.live_count(), 6);
        // A blow-up is an error naming the step.
        let fast = StepState {
            step: 6,
            failure: failure::TOO_FAST,
            failed_step: 6,
            ..capped
        };
        let e = s.accept(read(fast, 6), &p).unwrap_err().to_string();
        assert!(e.contains("step 6") && e.contains("12.5 m/s"), "{e}");
        let nan = StepState {
            failure: failure::NON_FINITE,
            ..fast
        };
        let e = s.accept(read(nan, 6), &p).unwrap_err().to_string();
        assert!(e.contains("non-finite"), "{e}");
    }
}
