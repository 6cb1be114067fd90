//! Guards against runs that cannot end well, each turned into an error or a
//! [`Warning`] that names the setting to change:
//!
//! - scenes too large for the adapter, estimated from the settings before any particle is
//!   sampled ([`SizeEstimate`]);
//! - frames that need absurdly many steps, estimated up front ([`steps_per_frame`]), and body
//!   forces the time step cannot resolve at `simulation.time_step.min`;
//! - runaways the GPU counts per step (Δt pinned at its minimum, a pressure solve far from
//!   converged, every particle clamped; `StepState::*_streak`), explained by the strongest
//!   force ([`strongest_force`]).
//!
//! Pure functions: the solver ([`super::GpuSolver`]) calls them; the unit tests below and
//! tests/runaway.rs check them.

use glam::{DVec3, Vec3};

use super::grid::MAX_CELLS;
use super::SimError;
pub use crate::progress::{Progress, PROGRESS_INTERVAL};
use crate::settings::{Settings, Warning};
use crate::sim::estimate::{estimate_boundary_count, estimate_fluid_count, product};
use crate::sim::gpu_types::{body, failure, SimParams, StepState, RUNAWAY_ERROR, RUNAWAY_STEPS};
use crate::sim::setup::SolverParams;

/// A frame that needs more solver steps than this is refused up front.
pub const MAX_STEPS_PER_FRAME: f64 = 1e6;

/// A frame that needs more solver steps than this is warned about (it is slow, not wrong).
pub const SLOW_STEPS_PER_FRAME: f64 = 1e4;

/// The rate quoted in the refusal: an optimistic figure for a small scene on a fast GPU, so
/// that the time quoted is a lower bound.
pub const OPTIMISTIC_STEPS_PER_S: f64 = 1e4;

/// A frame whose every step was a runaway step (pinned, unconverged, all clamped) stops the
/// run once it has at least this many steps (fewer is a short first-transport frame).
pub const MIN_FRAME_STEPS: u32 = 8;

/// Bytes of GPU memory per fluid particle: state A (position, velocity 16 each,
/// concentration, temperature 4 each), the sorted copy B (the same 40), fields (16), j_d (8);
/// the PCISPH partial sums add 4 per workgroup of [`crate::sim::gpu_types::WORKGROUP`].
pub const FLUID_BYTES: u64 = 40 + 40 + 16 + 8;

/// Bytes per boundary particle: packed position (8), volume (4), and (temperature,
/// conductivity) (8) when a wall conducts heat.
pub const BOUNDARY_BYTES: u64 = 8 + 4;
pub const BOUNDARY_THERMAL_BYTES: u64 = 8;

/// Bytes per grid cell: the fluid and the boundary cell ends (4 each).
pub const CELL_BYTES: u64 = 8;

/// What the solver of a scene will allocate, estimated from the settings alone: upper bounds
/// on the particle counts (overlaps and obstacles only remove particles), the grid's cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SizeEstimate {
    pub fluid: u64,
    pub boundary: u64,
    pub cells: u64,
    /// All solver buffers together.
    pub bytes: u64,
}

impl SizeEstimate {
    /// The estimate for `settings` (cheap: no sampling).
    pub fn of(settings: &Settings, params: &SolverParams) -> Self {
        let fluid = estimate_fluid_count(settings);
        let boundary = estimate_boundary_count(&settings.boundaries, params.spacing, params.h);
        // As `NeighbourGrid::over_domain` sizes it, without its limit.
        let dims = ((params.domain_max - params.domain_min).as_vec3() / params.h as f32)
            .ceil()
            .max(Vec3::ONE);
        let cells = product([dims.x as u64, dims.y as u64, dims.z as u64]);
        let conducts = settings.boundaries.iter().any(|b| b.heat().1 > 0.0);
        let boundary_bytes = BOUNDARY_BYTES + if conducts { BOUNDARY_THERMAL_BYTES } else { 0 };
        let bytes = fluid
            .saturating_mul(FLUID_BYTES)
            .saturating_add(fluid.div_ceil(crate::sim::gpu_types::WORKGROUP as u64) * 4)
            .saturating_add(boundary.saturating_mul(boundary_bytes))
            .saturating_add(cells * CELL_BYTES);
        Self {
            fluid,
            boundary,
            cells,
            bytes,
        }
    }

    /// Fails when a buffer would exceed what the adapter can bind: the fluid's vec4 buffers,
    /// the boundary's positions, the grid's cells. The message gives the estimate, the limit
    /// and the spacing that would fit.
    pub fn check(&self, limits: &wgpu::Limits, spacing: f32) -> Result<(), SimError> {
        let allowed = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
        let too_big = |what: &str, count: u64, per: u64, setting: &str, power: f64| {
            let bytes = count.saturating_mul(per);
            if bytes <= allowed {
                return Ok(());
            }
            // Counts scale as spacing^-power: the spacing at which the buffer just fits.
            let fits = spacing as f64 * (bytes as f64 / allowed as f64).powf(1.0 / power) * 1.01;
            Err(SimError::Setup(format!(
                "the scene would have about {count} {what} at simulation.particle_spacing = \
                 {spacing} ({:.1} MiB in one buffer, {:.1} MiB of solver memory in all), but this \
                 GPU binds at most {:.1} MiB per buffer (max_storage_buffer_binding_size): set \
                 simulation.particle_spacing to {fits:.3e} or more, or shrink {setting}",
                mib(bytes),
                mib(self.bytes),
                mib(allowed),
            )))
        };
        too_big(
            "fluid particles",
            self.fluid,
            16,
            "the fluids[] blocks",
            3.0,
        )?;
        too_big(
            "boundary particles",
            self.boundary,
            8,
            "the boundaries[]",
            2.0,
        )?;
        too_big(
            "neighbour grid cells",
            self.cells,
            4,
            "the scene's extent",
            3.0,
        )?;
        if self.cells > MAX_CELLS {
            return Err(SimError::Setup(format!(
                "the neighbour grid would have {} cells at simulation.particle_spacing = \
                 {spacing} (at most {MAX_CELLS}): increase simulation.particle_spacing or shrink \
                 the scene",
                self.cells
            )));
        }
        if self.fluid > u32::MAX as u64 {
            return Err(SimError::Setup(format!(
                "the scene would have about {} fluid particles at simulation.particle_spacing = \
                 {spacing}: at most {} are supported; increase simulation.particle_spacing",
                self.fluid,
                u32::MAX
            )));
        }
        Ok(())
    }
}

/// Δt the acceleration CFL condition (Eq. 2.13) allows at acceleration `a`.
fn cfl_acceleration_dt(p: &SolverParams, a: f64) -> f64 {
    if a > 0.0 {
        p.cfl_acceleration * (p.h / a).sqrt()
    } else {
        f64::INFINITY
    }
}

/// Solver steps a frame of `frame_time` seconds needs, about: the frame over the time step
/// the CFL conditions allow for the fastest initial particle plus the free-fall speed over
/// the domain height, and the largest body acceleration, within the time-step limits.
pub fn steps_per_frame(p: &SolverParams, frame_time: f64, v0_max: f64) -> f64 {
    let g = p.max_body_acceleration();
    let height = (p.domain_max.y - p.domain_min.y).max(0.0);
    let v = v0_max + (2.0 * g * height).sqrt();
    let mut dt = p.dt_max.min(cfl_acceleration_dt(p, g));
    if v > 0.0 {
        dt = dt.min(p.cfl_velocity * p.h / v);
    }
    frame_time / dt.max(p.dt_min)
}

/// [`steps_per_frame`] from the running solver: the speed and acceleration of the last step
/// (or the initial ones, `v0_max` and `body_acceleration`, before the first).
pub fn steps_left(
    p: &SimParams,
    now: &StepState,
    frame_time: f64,
    v0_max: f32,
    body_acceleration: f32,
) -> f64 {
    let v = now.v_max.max(v0_max) as f64;
    let a = now.a_max.max(body_acceleration) as f64;
    let h = p.h as f64;
    let mut dt = p.dt_max as f64;
    if v > 0.0 {
        dt = dt.min(p.cfl_velocity as f64 * h / v);
    }
    if a > 0.0 {
        dt = dt.min(p.cfl_acceleration as f64 * (h / a).sqrt());
    }
    frame_time.max(0.0) / dt.max(p.dt_min as f64)
}

/// The body force behind [`SolverParams::max_body_acceleration`]'s largest term, and that term.
fn strongest_body_force(p: &SolverParams) -> (&'static str, f64) {
    let central = p.body.central.map_or(0.0, |g| {
        2.0 * g.strength.abs() / (3.0 * 3f64.sqrt() * g.softening * g.softening)
    });
    let stirrer = p.body.stirrer.map_or(0.0, |s| s.strength.abs());
    let g = p.gravity.length();
    if central >= g && central >= stirrer {
        ("simulation.central_gravity.strength", central)
    } else if stirrer >= g {
        ("simulation.stirrer.strength", stirrer)
    } else {
        ("simulation.gravity", g)
    }
}

/// Fails when the body acceleration `a` (of the setting `field`) needs time steps below
/// `dt_min` by the acceleration CFL condition: every step would be pinned at the minimum.
pub fn check_body_force(
    field: &str,
    a: f64,
    h: f64,
    cfl_acceleration: f64,
    dt_min: f64,
) -> Result<(), SimError> {
    let dt_a = if a > 0.0 {
        cfl_acceleration * (h / a).sqrt()
    } else {
        f64::INFINITY
    };
    if dt_a < dt_min {
        // The settings are f32: print them as written, not widened.
        let (cfl_acceleration, dt_min) = (cfl_acceleration as f32, dt_min as f32);
        return Err(SimError::Setup(format!(
            "{field}: an acceleration of {a:.3e} m/s² needs time steps of {dt_a:.2e} s \
             (simulation.time_step.cfl_acceleration = {cfl_acceleration}), below \
             simulation.time_step.min = {dt_min:e} s, so every step would be pinned at the \
             minimum and the run would run away: lower {field}"
        )));
    }
    Ok(())
}

/// [`check_body_force`] for the running solver's parameters.
pub fn check_body_forces(p: &SimParams) -> Result<(), SimError> {
    let (field, a) = force_estimates(p)
        .into_iter()
        .filter(|(f, _)| f.starts_with("simulation."))
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .expect("gravity is always estimated");
    check_body_force(
        &field,
        a,
        p.h as f64,
        p.cfl_acceleration as f64,
        p.dt_min as f64,
    )
}

/// The size checks alone (for a scene whose particles stand still, which has no solver):
/// fails when the estimated particle count or grid exceeds the adapter's `limits`.
pub fn check_size(settings: &Settings, limits: &wgpu::Limits) -> Result<(), SimError> {
    let p = SolverParams::from_settings(settings);
    SizeEstimate::of(settings, &p).check(limits, settings.simulation.particle_spacing)
}

/// The checks of a scene before its particles are sampled: its size against the adapter's
/// `limits`, body forces the time step cannot resolve, frames that need absurdly many steps.
/// Returns the warnings of what is only slow.
pub fn check_scene(settings: &Settings, limits: &wgpu::Limits) -> Result<Vec<Warning>, SimError> {
    check_size(settings, limits)?;
    let p = SolverParams::from_settings(settings);
    let (field, a) = strongest_body_force(&p);
    check_body_force(field, a, p.h, p.cfl_acceleration, p.dt_min)?;
    let v0 = settings
        .fluids
        .iter()
        .map(|f| Vec3::from(f.velocity).length() as f64)
        .fold(0.0, f64::max);
    let frame_time = 1.0 / settings.output.fps as f64;
    let steps = steps_per_frame(&p, frame_time, v0);
    let mut warnings = Vec::new();
    if steps > MAX_STEPS_PER_FRAME {
        return Err(too_many_steps(steps, frame_time, "output.fps"));
    }
    if steps > SLOW_STEPS_PER_FRAME {
        warnings.push(Warning::new(
            "output.fps",
            format!(
                "each frame of {frame_time:.3e} s needs about {steps:.0} solver steps: raise \
                 output.fps for shorter, quicker frames"
            ),
        ));
    }
    Ok(warnings)
}

/// The refusal of a frame needing `steps` steps for `frame_time` seconds.
pub fn too_many_steps(steps: f64, frame_time: f64, field: &str) -> SimError {
    let hours = steps / OPTIMISTIC_STEPS_PER_S / 3600.0;
    SimError::Setup(format!(
        "{field}: a frame of {frame_time:.3e} s of scene time needs about {steps:.2e} solver \
         steps (more than {MAX_STEPS_PER_FRAME:e} per frame), {hours:.1} hours even at \
         {OPTIMISTIC_STEPS_PER_S:e} steps/s: raise {field} (--fps) for shorter frames"
    ))
}

/// The one-sided lattice sum Σ_j K(r_j) y_j / r_j over the neighbours above a flat surface
/// at spacing s: the magnitude of an Akinci force at a surface particle per unit of its
/// coefficient × mass (cohesion kernel) or × wall volume (adhesion kernel).
fn one_sided_sum(spacing: f64, h: f64, kernel: fn(f64, f64) -> f64) -> f64 {
    let n = (h / spacing).ceil() as i64;
    let mut sum = 0.0;
    for i in -n..=n {
        for j in 1..=n {
            for k in -n..=n {
                let x = DVec3::new(i as f64, j as f64, k as f64) * spacing;
                let r = x.length();
                sum += kernel(r, h) * x.y / r;
            }
        }
    }
    sum
}

/// Estimated largest acceleration of each force the settings control, by dotted path: the
/// body forces at their peak, surface tension (cohesion) and adhesion at a flat surface
/// (in f64: a gravity of 1e30 squares past f32).
pub fn force_estimates(p: &SimParams) -> Vec<(String, f64)> {
    let f = |x: f32| x as f64;
    let mut out = vec![(
        "simulation.gravity".to_string(),
        Vec3::from(p.gravity).as_dvec3().length(),
    )];
    if p.body_flags & body::CENTRAL != 0 {
        let eps = f(p.central_softening);
        out.push((
            "simulation.central_gravity.strength".into(),
            2.0 * f(p.central_strength).abs() / (3.0 * 3f64.sqrt() * eps * eps),
        ));
    }
    if p.body_flags & body::STIRRER != 0 {
        out.push((
            "simulation.stirrer.strength".into(),
            f(p.stirrer_strength).abs(),
        ));
    }
    let (s, h) = (f(p.spacing), f(p.h));
    let cohesion = one_sided_sum(s, h, crate::sim::kernels::w_cohesion);
    let adhesion = one_sided_sum(s, h, crate::sim::kernels::w_adhesion);
    let v = f(p.rest_volume);
    for (i, m) in p.materials[..p.material_count as usize].iter().enumerate() {
        let mass = f(m.rest_density) * v;
        out.push((
            format!("materials[{i}].surface_tension"),
            f(m.surface_tension).abs() * mass * cohesion,
        ));
        out.push((
            format!("materials[{i}].adhesion"),
            f(m.adhesion).abs() * mass * adhesion,
        ));
    }
    out
}

/// The setting behind the strongest force, when that force alone moves a particle more than
/// the support radius h in one step of `dt` (at least `dt_min`): then it, not the
/// discretisation, is why the run ran away.
pub fn strongest_force(p: &SimParams, dt: f32) -> Option<(String, f64)> {
    let (field, a) = force_estimates(p)
        .into_iter()
        .max_by(|x, y| x.1.total_cmp(&y.1))?;
    let dt = dt.max(p.dt_min) as f64;
    (a * dt * dt > p.h as f64).then_some((field, a))
}

/// The advice of a runaway that `field`'s force of `a` explains.
pub fn force_advice(a: f64) -> String {
    format!(
        "its force of about {a:.2e} m/s² moves a particle farther than the kernel support in one \
         time step: lower it"
    )
}

/// The runaway error for a GPU failure code of [`failure::PINNED`],
/// [`failure::UNCONVERGED`] or [`failure::ALL_CLAMPED`] (`None` for other codes), with
/// `steps` runaway steps in a row.
pub fn runaway_error(s: &StepState, p: &SimParams, code: u32, steps: u32) -> Option<SimError> {
    let (what, field, advice) = match code {
        // The density error halved the steps down to the minimum (dt_scale at its floor).
        failure::PINNED if s.dt_scale * p.dt_max <= p.dt_min * 1.001 => (
            format!(
                "the time step stayed at simulation.time_step.min = {:e} s for {steps} steps in \
                 a row: every step ended more compressed than \
                 simulation.pressure.max_density_error = {}",
                p.dt_min, p.max_density_error
            ),
            "simulation.pressure.max_density_error",
            "raise it, or raise simulation.pressure.max_iterations",
        ),
        failure::PINNED => (
            format!(
                "the time step stayed at simulation.time_step.min = {:e} s for {steps} steps in \
                 a row: the CFL condition asked for less (fastest particle {:.3e} m/s, largest \
                 acceleration {:.3e} m/s²)",
                p.dt_min, s.v_max, s.a_max
            ),
            "simulation.time_step.min",
            "lower it only if the motion is meant to be this fast; otherwise look for the \
             cause in the forces and in fluids[].velocity",
        ),
        failure::UNCONVERGED => (
            format!(
                "the mean density error stayed above {:.0} % ({RUNAWAY_ERROR} × \
                 simulation.pressure.eta) after all simulation.pressure.max_iterations = {} \
                 iterations for {steps} steps in a row (last {:.0} %)",
                100.0 * RUNAWAY_ERROR * p.eta,
                p.max_iterations,
                100.0 * s.avg_error
            ),
            "simulation.pressure.max_iterations",
            "raise it, or lower simulation.time_step.max",
        ),
        failure::ALL_CLAMPED => (
            format!(
                "every particle left the domain and was clamped to it in {steps} steps in a row"
            ),
            "fluids[].velocity",
            "the fluid is thrown out of the domain; check the initial velocities and that the \
             fluid blocks lie inside the containers",
        ),
        _ => return None,
    };
    let (field, advice) = match strongest_force(p, s.dt) {
        Some((f, a)) => (f, force_advice(a)),
        None => (field.to_string(), advice.to_string()),
    };
    Some(SimError::Runaway {
        step: s.failed_step,
        time: s.time,
        what,
        field,
        advice,
    })
}

/// Streak a failure code belongs to.
fn streak_of(s: &StepState, code: u32) -> u32 {
    match code {
        failure::PINNED => s.pinned_streak,
        failure::UNCONVERGED => s.unconverged_streak,
        failure::ALL_CLAMPED => s.clamped_streak,
        _ => 0,
    }
}

/// The runaway error of a failure the GPU flagged (its streak reached [`RUNAWAY_STEPS`]).
pub fn gpu_runaway(s: &StepState, p: &SimParams) -> Option<SimError> {
    runaway_error(s, p, s.failure, streak_of(s, s.failure).max(RUNAWAY_STEPS))
}

/// After a frame from `start` to `end`: an error when every one of its steps (at least
/// [`MIN_FRAME_STEPS`]) was a runaway step of one class, else the warnings of the classes
/// that some steps showed (bounded degradations), each kind once per run (`warned`).
pub fn frame_check(
    start: &StepState,
    end: &StepState,
    p: &SimParams,
    warned: &mut u32,
) -> Result<Vec<Warning>, SimError> {
    let steps = end.step - start.step;
    let classes = [
        (failure::PINNED, end.pinned_steps - start.pinned_steps),
        (
            failure::UNCONVERGED,
            end.unconverged_steps - start.unconverged_steps,
        ),
        (
            failure::ALL_CLAMPED,
            end.all_clamped_steps - start.all_clamped_steps,
        ),
    ];
    // Every particle clamped is a bounded degradation (the domain's edge holds the fluid, as
    // a wall would): warned about, never a stop. A fluid thrown out fast fails the speed
    // check instead.
    for (code, _) in &classes[..2] {
        let code = *code;
        let streak = streak_of(end, code);
        if steps >= MIN_FRAME_STEPS && streak >= steps {
            let s = StepState {
                failed_step: end.step,
                ..*end
            };
            return Err(runaway_error(&s, p, code, streak).expect("a runaway code"));
        }
    }
    let mut out = Vec::new();
    for (code, count) in classes {
        let bit = 1 << code;
        if count == 0 || *warned & bit != 0 {
            continue;
        }
        *warned |= bit;
        out.push(match code {
            failure::PINNED => Warning::new(
                "simulation.time_step.min",
                format!(
                    "{count} of {steps} steps up to t = {:.4} s were pinned at the minimum time \
                     step of {:e} s (the CFL condition or the density error asked for less): \
                     those steps are under-resolved",
                    end.time, p.dt_min
                ),
            ),
            failure::UNCONVERGED => Warning::new(
                "simulation.pressure.max_iterations",
                format!(
                    "{count} of {steps} steps up to t = {:.4} s ended their pressure solve after \
                     all {} iterations above {:.0} % mean density error (last {:.1} %): the \
                     fluid is compressed; raise simulation.pressure.max_iterations or lower \
                     simulation.time_step.max",
                    end.time,
                    p.max_iterations,
                    100.0 * RUNAWAY_ERROR * p.eta,
                    100.0 * end.avg_error
                ),
            ),
            _ => Warning::new(
                "boundaries",
                format!(
                    "in {count} of {steps} steps up to t = {:.4} s every particle was clamped to \
                     the domain: its edge holds the fluid like a wall; put the fluid in a \
                     container, or check fluids[].velocity if it was thrown out",
                    end.time
                ),
            ),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::parse_settings;

    fn settings(extra: &str) -> Settings {
        let text = format!(
            "[simulation]\nparticle_spacing = 0.02\n{extra}\n\n[[materials]]\nname = \"water\"\n\n\
             [[fluids]]\nshape = {{ kind = \"box\", min = [0, 0, 0], max = [0.1, 0.2, 0.1] }}\n\n\
             [[fluids]]\nshape = {{ kind = \"sphere\", center = [0.3, 0.1, 0.1], radius = 0.05 }}\n\n\
             [[boundaries]]\nkind = \"container\"\nmin = [0, 0, 0]\nmax = [0.4, 0.3, 0.2]\n\n\
             [[boundaries]]\nkind = \"box\"\nmin = [0.15, 0, 0]\nmax = [0.2, 0.1, 0.1]\n\n\
             [[boundaries]]\nkind = \"sphere\"\ncenter = [0.3, 0.25, 0.1]\nradius = 0.03\n"
        );
        parse_settings(&text, "guard.toml", "guard").unwrap()
    }

    #[test]
    fn the_size_estimate_bounds_the_sampled_counts_closely() {
        let s = settings("");
        let setup = crate::sim::setup::SolverSetup::from_settings(&s);
        let est = SizeEstimate::of(&s, &setup.params);
        let (fluid, boundary) = (
            setup.fluid.len() as u64,
            setup.boundary.position.len() as u64,
        );
        assert!(
            est.fluid >= fluid && est.fluid <= fluid * 13 / 10,
            "{est:?} vs {fluid}"
        );
        assert!(
            est.boundary >= boundary && est.boundary <= boundary * 13 / 10,
            "{est:?} vs {boundary}"
        );
        let grid = crate::sim::gpu::grid::NeighbourGrid::over_domain(&setup.params).unwrap();
        assert_eq!(est.cells, grid.cell_count as u64);
        assert!(est.bytes >= fluid * FLUID_BYTES + boundary * BOUNDARY_BYTES);
    }

    #[test]
    fn an_oversized_scene_is_refused_with_the_count_the_limit_and_the_spacing() {
        let s = settings("");
        let p = SolverParams::from_settings(&s);
        let est = SizeEstimate::of(&s, &p);
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: est.fluid * 16 - 1,
            ..Default::default()
        };
        let e = est.check(&limits, 0.02).unwrap_err().to_string();
        assert!(
            e.contains(&format!("about {} fluid particles", est.fluid))
                && e.contains("simulation.particle_spacing")
                && e.contains("max_storage_buffer_binding_size"),
            "{e}"
        );
        let fits = wgpu::Limits {
            max_storage_buffer_binding_size: (est.fluid * 16)
                .max(est.boundary * 8)
                .max(est.cells * 4),
            ..Default::default()
        };
        est.check(&fits, 0.02).unwrap();
    }

    #[test]
    fn an_absurd_frame_time_and_an_unresolvable_force_are_refused_up_front() {
        let limits = wgpu::Limits::default();
        let mut s = settings("");
        assert!(check_scene(&s, &limits).unwrap().is_empty());
        s.output.fps = 1e-6;
        let e = check_scene(&s, &limits).unwrap_err().to_string();
        assert!(e.contains("output.fps") && e.contains("hours"), "{e}");
        s.output.fps = 0.01;
        let w = check_scene(&s, &limits).unwrap();
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!(w[0].field, "output.fps");
        let s = settings("gravity = [0.0, -1e30, 0.0]");
        let e = check_scene(&s, &limits).unwrap_err().to_string();
        assert!(e.starts_with("simulation.gravity:"), "{e}");
        let s = settings(
            "central_gravity = { center = [0.2, 0.1, 0.1], strength = 1e12, softening = 0.05 }",
        );
        let e = check_scene(&s, &limits).unwrap_err().to_string();
        assert!(e.starts_with("simulation.central_gravity.strength:"), "{e}");
    }

    #[test]
    fn the_steps_per_frame_follow_the_frame_time_and_the_cfl_conditions() {
        let s = settings("");
        let p = SolverParams::from_settings(&s);
        let at_dt_max = 1.0 / 30.0 / p.dt_max;
        let n = steps_per_frame(&p, 1.0 / 30.0, 0.0);
        assert!(n >= at_dt_max && n < 3.0 * at_dt_max, "{n} vs {at_dt_max}");
        assert!(steps_per_frame(&p, 1.0 / 30.0, 100.0) > 10.0 * n);
    }

    fn sim_params(extra: &str) -> SimParams {
        let s = settings(extra);
        let setup = crate::sim::setup::SolverSetup::from_settings(&s);
        let grid = crate::sim::gpu::grid::NeighbourGrid::over_domain(&setup.params).unwrap();
        let boundary = crate::sim::gpu::boundary::SortedBoundary::sort(
            &setup.boundary,
            grid.cell_count,
            |q| grid.cell_of(q),
        );
        crate::sim::gpu::params::sim_params(&setup, &grid, &boundary)
    }

    #[test]
    fn the_strongest_force_is_named_only_when_it_outruns_the_time_step() {
        let p = sim_params("");
        assert_eq!(strongest_force(&p, p.dt_max), None);
        let mut q = p;
        q.materials[0].surface_tension = 1e12;
        assert_eq!(
            strongest_force(&q, q.dt_min).map(|f| f.0).as_deref(),
            Some("materials[0].surface_tension")
        );
        let mut q = p;
        q.gravity = [0.0, -1e30, 0.0];
        let (field, a) = strongest_force(&q, q.dt_min).unwrap();
        assert_eq!((field.as_str(), a), ("simulation.gravity", 1e30f32 as f64));
        assert!(check_body_forces(&q).is_err());
        assert!(check_body_forces(&p).is_ok());
    }

    #[test]
    fn a_whole_frame_of_runaway_steps_stops_and_some_warn_once() {
        let p = sim_params("");
        let start = StepState {
            step: 10,
            ..Default::default()
        };
        let mut warned = 0;
        let end = StepState {
            step: 20,
            unconverged_steps: 10,
            unconverged_streak: 10,
            avg_error: 8.5,
            ..start
        };
        let e = frame_check(&start, &end, &p, &mut warned)
            .unwrap_err()
            .to_string();
        assert!(e.contains("simulation.pressure.max_iterations"), "{e}");
        let some = StepState {
            unconverged_streak: 3,
            pinned_steps: 1,
            ..end
        };
        let w = frame_check(&start, &some, &p, &mut warned).unwrap();
        let fields: Vec<_> = w.iter().map(|w| w.field.as_str()).collect();
        assert_eq!(
            fields,
            [
                "simulation.time_step.min",
                "simulation.pressure.max_iterations"
            ]
        );
        assert!(frame_check(&start, &some, &p, &mut warned)
            .unwrap()
            .is_empty());
        // A short frame is not judged whole.
        let short = StepState {
            step: 12,
            clamped_streak: 2,
            all_clamped_steps: 2,
            ..start
        };
        assert!(frame_check(&start, &short, &p, &mut 0).is_ok());
    }
}
