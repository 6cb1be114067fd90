//! From a scene's settings to what the solvers (GPU and CPU reference) start from: solver
//! parameters, fluid particles, boundary particles (Akinci et al. 2012) and the domain.

use glam::{DVec3, Vec3};

use crate::scene::{sample_particles, ParticleSet};
use crate::settings::{Boundary, Settings};

/// Per-material constants the solver needs.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialParams {
    pub rest_density: f64,
    /// Artificial kinematic viscosity ν in m²/s (Eq. 3.15).
    pub viscosity: f64,
    /// Surface tension γ (Eq. 3.16).
    pub surface_tension: f64,
    /// Adhesion β to boundaries (Akinci et al. 2013).
    pub adhesion: f64,
    /// Diffusivity D in m²/s (Eq. 3.19).
    pub diffusivity: f64,
    /// Heat conductivity κ in W/(m·K) (Eq. 3.20).
    pub heat_conductivity: f64,
    /// Specific heat capacity C in J/(kg·K).
    pub heat_capacity: f64,
}

/// Solver parameters derived from the settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverParams {
    /// Rest particle spacing s.
    pub spacing: f64,
    /// Support radius h.
    pub h: f64,
    pub gravity: DVec3,
    pub materials: Vec<MaterialParams>,
    /// PCISPH: stop when the average density error is below `eta` (fraction of ρ0).
    pub eta: f64,
    pub min_iterations: u32,
    pub max_iterations: u32,
    /// Largest compression a step may end with before the following steps are shortened.
    pub max_density_error: f64,
    pub dt_min: f64,
    pub dt_max: f64,
    pub cfl_velocity: f64,
    pub cfl_acceleration: f64,
    /// Particles are kept inside this box (clamped and counted when they leave it).
    pub domain_min: DVec3,
    pub domain_max: DVec3,
    /// Body forces besides `gravity` and the dye inlet (all off by default).
    pub body: BodyForces,
}

/// Central gravity of a softened point mass (see [`crate::settings::CentralGravity`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CentralGravityParams {
    pub center: DVec3,
    /// G·M in m³/s².
    pub strength: f64,
    /// Softening length ε.
    pub softening: f64,
}

/// A stirring body force (see [`crate::settings::Stirrer`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StirrerParams {
    pub center: DVec3,
    /// Unit axis direction.
    pub axis: DVec3,
    pub radius: f64,
    /// Largest tangential acceleration in m/s².
    pub strength: f64,
}

/// A dye inlet (see [`crate::settings::DyeSource`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DyeSourceParams {
    pub center: DVec3,
    pub radius: f64,
    pub value: f64,
}

/// Position-dependent body forces and the dye inlet (`simulation.central_gravity`,
/// `simulation.stirrer`, `simulation.dye_source`). The GPU twin is `body_acceleration` and the
/// dye test in `shaders/common/sph.wgsl` and `shaders/sph_integrate.wgsl`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyForces {
    pub central: Option<CentralGravityParams>,
    pub stirrer: Option<StirrerParams>,
    pub dye: Option<DyeSourceParams>,
}

impl BodyForces {
    /// From the settings (f32 values widened, the stirrer axis normalised in f64).
    pub fn from_settings(sim: &crate::settings::SimulationSettings) -> Self {
        let v = |a: [f32; 3]| Vec3::from(a).as_dvec3();
        Self {
            central: sim.central_gravity.as_ref().map(|g| CentralGravityParams {
                center: v(g.center),
                strength: g.strength as f64,
                softening: g.softening as f64,
            }),
            stirrer: sim.stirrer.as_ref().map(|s| StirrerParams {
                center: v(s.center),
                axis: v(s.axis).normalize(),
                radius: s.radius as f64,
                strength: s.strength as f64,
            }),
            dye: sim.dye_source.as_ref().map(|d| DyeSourceParams {
                center: v(d.center),
                radius: d.radius as f64,
                value: d.value as f64,
            }),
        }
    }

    /// True when a body force acts (besides the uniform gravity).
    pub fn any_force(&self) -> bool {
        self.central.is_some() || self.stirrer.is_some()
    }

    /// Acceleration at x from the central gravity and the stirrer (not the uniform gravity).
    pub fn acceleration(&self, x: DVec3) -> DVec3 {
        let mut a = DVec3::ZERO;
        if let Some(g) = &self.central {
            // Plummer: a = −G d / (|d|² + ε²)^{3/2}.
            let d = x - g.center;
            let r2 = d.length_squared() + g.softening * g.softening;
            a -= g.strength / (r2 * r2.sqrt()) * d;
        }
        if let Some(s) = &self.stirrer {
            // Tangential, |a| = strength · 4q(1 − q) at q = |r⊥| / R < 1.
            let d = x - s.center;
            let perp = d - d.dot(s.axis) * s.axis;
            let q = perp.length() / s.radius;
            if q < 1.0 {
                a += s.strength * 4.0 * (1.0 - q) / s.radius * s.axis.cross(perp);
            }
        }
        a
    }

    /// The largest acceleration the body forces can give (for the first CFL time step and
    /// the blow-up speed limit): 2|G| / (3√3 ε²) of the central gravity plus |strength|.
    pub fn max_acceleration(&self) -> f64 {
        let central = self.central.map_or(0.0, |g| {
            2.0 * g.strength.abs() / (3.0 * 3f64.sqrt() * g.softening * g.softening)
        });
        central + self.stirrer.map_or(0.0, |s| s.strength.abs())
    }

    /// The concentration a particle at x ends a step with, given its integrated value c.
    pub fn dye(&self, x: DVec3, c: f64) -> f64 {
        match &self.dye {
            Some(d) if (x - d.center).length() < d.radius => d.value,
            _ => c,
        }
    }
}

impl SolverParams {
    /// The largest uniform plus body-force acceleration: |g| when no body force is set.
    pub fn max_body_acceleration(&self) -> f64 {
        if self.body.any_force() {
            self.gravity.length() + self.body.max_acceleration()
        } else {
            self.gravity.length()
        }
    }

    /// Rest volume v of a full particle: 1 / Σ_j W_ij over the rest lattice at spacing s, so
    /// that the number density n_i = Σ_j v_j W_ij (Eq. 3.10) is exactly 1 in a resting bulk.
    /// (With s³ instead, n = 1.01 at h = 2s and a resting tank starts 1 % compressed.)
    pub fn rest_volume(&self) -> f64 {
        rest_volume(self.spacing, self.h)
    }

    /// See [`pressure_gradient_scale`].
    pub fn pressure_gradient_scale(&self) -> f64 {
        pressure_gradient_scale(self.spacing, self.h)
    }

    /// PCISPH's δ·Δt² (Solenthaler & Pajarola 2009; Δt-independent), in Pa per kg/m³ of density
    /// error times s²: 1 / (2 v² s_g Σ), with Σ the prototype gradient sum of
    /// [`super::kernels::prototype_gradient_sum`] and s_g the pressure gradient's lattice
    /// correction (the density response to a pressure step is scaled by it too).
    pub fn pcisph_delta_dt2(&self) -> f64 {
        let v = self.rest_volume();
        let k = super::kernels::prototype_gradient_sum(self.spacing, self.h)
            * self.pressure_gradient_scale();
        1.0 / (2.0 * v * v * k)
    }

    /// See [`viscosity_factor`].
    pub fn viscosity_factor(&self) -> f64 {
        viscosity_factor(self.spacing, self.h)
    }
}

/// The factor K of the artificial viscosity a_i = K ν Σ_j V_j (v_ij·x_ij)/(r² + 0.01h²) ∇W_ij
/// over approaching pairs (Eq. 3.15) that makes ν the kinematic viscosity a shear flow feels on
/// the rest lattice: 1 / S, with S that sum for u = (y²/2, 0, 0) (∇²u = 1) at the origin.
/// The continuum factor of the full sum is 2(d+2) = 10, but only approaching pairs count (half
/// of them in a shear flow) and the lattice sum at h = 2s is 0.65 of the integral: with 10, a
/// shear wave decayed at 0.33 ν (measured, tests/sph_validation.rs). K = 30.9 at h = 2s.
pub fn viscosity_factor(spacing: f64, h: f64) -> f64 {
    let n = (h / spacing).ceil() as i64;
    let v = rest_volume(spacing, h);
    let mut s = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                // x_ij = x_i − x_j with x_i at the origin, where u_i = 0.
                let xj = [i as f64 * spacing, j as f64 * spacing, k as f64 * spacing];
                let xij = xj.map(|x| -x);
                let r = (xij[0] * xij[0] + xij[1] * xij[1] + xij[2] * xij[2]).sqrt();
                if r <= 0.0 || r >= h {
                    continue;
                }
                let vx = -0.5 * xj[1] * xj[1] * xij[0];
                if vx < 0.0 {
                    s += v * vx / (r * r + 0.01 * h * h) * super::kernels::grad_spiky(xij, r, h)[0];
                }
            }
        }
    }
    1.0 / s
}

/// The factor that makes the SPH pressure gradient Σ_j v (p_j − p_i) ∇W_ij (spiky kernel)
/// exact for a linear pressure field on the rest lattice: 1 / (−Σ_j v (x_ij)_y (∇W_ij)_y). At
/// h = 2s the uncorrected gradient is 5.3 % short, so a resting column would need 5.6 % more
/// than hydrostatic pressure to stand (measured in the hydrostatic tank before the correction).
pub fn pressure_gradient_scale(spacing: f64, h: f64) -> f64 {
    let n = (h / spacing).ceil() as i64;
    let v = rest_volume(spacing, h);
    let mut g = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let x = [i as f64 * spacing, j as f64 * spacing, k as f64 * spacing];
                let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
                g -= v * x[1] * super::kernels::grad_spiky(x, r, h)[1];
            }
        }
    }
    1.0 / g
}

/// See [`SolverParams::rest_volume`].
pub fn rest_volume(spacing: f64, h: f64) -> f64 {
    let n = (h / spacing).ceil() as i64;
    let mut sum = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let r2 = (i * i + j * j + k * k) as f64 * spacing * spacing;
                sum += super::kernels::w_poly6(r2, h);
            }
        }
    }
    1.0 / sum
}

/// Static boundary particles; their volumes ψ/ρ0 = 1 / Σ_k W_bk over boundary neighbours k.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BoundaryParticles {
    pub position: Vec<Vec3>,
    pub volume: Vec<f32>,
    /// (wall temperature, conductivity) per particle; conductivity 0 = adiabatic. For a
    /// dynamic solid (design note §2.3) the temperature is the initial one.
    pub thermal: Vec<[f32; 2]>,
    /// Per particle (m_k C_k = ρ_s V_k C_s in J/K, air-facing 1/0) of dynamic solids; empty
    /// when no boundary is dynamic, capacity 0 for fixed walls (thermostats and adiabatic).
    pub rigid: Vec<[f32; 2]>,
    /// The explicit-Euler bound τ of the dynamic solids' heat exchange (Eq. 3.20, see
    /// [`rigid_stable_dt`]); 0 when no boundary is dynamic.
    pub rigid_stable_dt: f64,
    /// The index of the boundary (`settings.boundaries[...]`) each particle belongs to.
    pub boundary: Vec<u32>,
}

impl BoundaryParticles {
    /// True when some boundary has a dynamic temperature.
    pub fn has_dynamic(&self) -> bool {
        self.rigid.iter().any(|r| r[0] > 0.0)
    }
}

/// Σ_j |∇W_j| / r_j over the rest lattice within h (the Laplacian weight of Eq. 3.20 summed
/// over a full neighbourhood).
fn lattice_laplacian_weight(spacing: f64, h: f64) -> f64 {
    let n = (h / spacing).ceil() as i64;
    let mut sum = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let r = ((i * i + j * j + k * k) as f64).sqrt() * spacing;
                if r > 0.0 && r < h {
                    sum += super::kernels::grad_spiky_norm(r, h) / r;
                }
            }
        }
    }
    sum
}

/// The time step up to which explicit Euler of a dynamic solid's temperature is stable with
/// margin: τ = ½ ρ_s C_s / (2 κ̄ v L), with κ̄ the harmonic mean of its conductivity and the
/// largest conductivity anywhere (fluid or boundary), v the rest volume (Akinci volumes are
/// capped at it) and L = Σ |∇W|/r over a full rest-lattice neighbourhood: then Δτ Σ_j G_kj /
/// (m_k C_k) ≤ ½ for every particle. Steps longer than τ scale every pair flow of a dynamic
/// particle by τ/Δτ (both sides alike, so heat stays conserved): a stability clamp that only
/// binds for tiny ρ_s C_s or huge κ (glass next to water: τ ≈ 26 s at s = 1 cm). The minimum
/// over the dynamic boundaries; 0 when there is none.
pub fn rigid_stable_dt(settings: &Settings, spacing: f64, h: f64) -> f64 {
    let kappa_max = settings
        .materials
        .iter()
        .map(|m| m.heat_conductivity as f64)
        .chain(
            settings
                .boundaries
                .iter()
                .map(|b| b.thermal().conductivity as f64),
        )
        .fold(0.0, f64::max);
    let l = lattice_laplacian_weight(spacing, h);
    let v = rest_volume(spacing, h);
    settings
        .boundaries
        .iter()
        .filter_map(|b| {
            let th = b.thermal();
            let rho_c = th.dynamic_capacity()?;
            let k = harmonic(th.conductivity as f64, kappa_max);
            Some(if k > 0.0 {
                0.5 * rho_c / (2.0 * k * v * l)
            } else {
                f64::INFINITY
            })
        })
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))))
        .map_or(0.0, |t| t.min(f32::MAX as f64))
}

/// 2ab / (a + b), 0 when both are 0.
fn harmonic(a: f64, b: f64) -> f64 {
    if a + b > 0.0 {
        2.0 * a * b / (a + b)
    } else {
        0.0
    }
}

/// Everything a solver starts from.
#[derive(Clone, Debug)]
pub struct SolverSetup {
    pub params: SolverParams,
    pub fluid: ParticleSet,
    pub boundary: BoundaryParticles,
}

/// Layers of boundary particles: enough to fill the kernel support next to a wall, so that a
/// fluid particle at a flat wall sees the same lattice as in the bulk.
fn boundary_layers(spacing: f64, h: f64) -> usize {
    (h / spacing).ceil().max(1.0) as usize
}

/// Samples boundary particles on lattices just outside each wall / inside each solid. A solid
/// with a dynamic temperature (design note §2.3) is filled (a box's whole lattice, a sphere's
/// shells down to the centre), so that it holds the heat of its whole volume; a container's
/// walls stay ⌈h/s⌉ layers thick.
pub fn sample_boundaries(boundaries: &[Boundary], spacing: f64, h: f64) -> Vec<Vec3> {
    sample_boundaries_marked(boundaries, spacing, h)
        .into_iter()
        .map(|(p, _)| p)
        .collect()
}

/// [`sample_boundaries`] with, per particle, whether it lies in the outer ⌈h/s⌉ layers (the
/// ones that face the outside: design note A33).
pub fn sample_boundaries_marked(
    boundaries: &[Boundary],
    spacing: f64,
    h: f64,
) -> Vec<(Vec3, bool)> {
    let s = spacing;
    let layers = boundary_layers(s, h);
    let mut out = Vec::new();
    for b in boundaries {
        let filled = b.is_dynamic();
        match b {
            Boundary::Container {
                min, max, open_top, ..
            } => {
                // Layer k lies at distance (k + ½)s outside the wall, so the first one sits s
                // from the first fluid layer, as on the fluid lattice.
                let lo = Vec3::from(*min).as_dvec3();
                let hi = Vec3::from(*max).as_dvec3();
                let pad = layers as f64 * s;
                // Whole lattice cells inside (the last one may stick out past `hi` when the
                // size is not a multiple of s), plus the layers on both sides, so that the far
                // walls get as many layers as the near ones.
                let inside = ((hi - lo) / s - 1e-3).ceil().max(DVec3::ONE);
                let n = (inside + 2.0 * layers as f64).as_uvec3();
                for k in 0..n.z {
                    for j in 0..n.y {
                        for i in 0..n.x {
                            let p = lo - pad + s * (DVec3::new(i as f64, j as f64, k as f64) + 0.5);
                            let inside = p.cmpgt(lo).all() && p.cmplt(hi).all();
                            if inside {
                                continue;
                            }
                            // Open top: no lid, and the walls stop at the rim.
                            if *open_top && p.y > hi.y {
                                continue;
                            }
                            out.push((p.as_vec3(), true));
                        }
                    }
                }
            }
            Boundary::Box { min, max, .. } => {
                let lo = Vec3::from(*min).as_dvec3();
                let hi = Vec3::from(*max).as_dvec3();
                let n = ((hi - lo) / s + 1e-3).floor().as_uvec3();
                for k in 0..n.z {
                    for j in 0..n.y {
                        for i in 0..n.x {
                            let p = lo + s * (DVec3::new(i as f64, j as f64, k as f64) + 0.5);
                            let depth = (p - lo).min(hi - p).min_element();
                            let outer = depth < layers as f64 * s;
                            if outer || filled {
                                out.push((p.as_vec3(), outer));
                            }
                        }
                    }
                }
            }
            Boundary::Sphere { center, radius, .. } => {
                let c = Vec3::from(*center).as_dvec3();
                let shells = if filled {
                    (*radius as f64 / s).ceil().max(1.0) as usize
                } else {
                    layers
                };
                for layer in 0..shells {
                    let r = *radius as f64 - (layer as f64 + 0.5) * s;
                    if r <= 0.0 {
                        break;
                    }
                    // Fibonacci sphere with one point per s² of surface.
                    let count = ((4.0 * std::f64::consts::PI * r * r) / (s * s))
                        .round()
                        .max(1.0) as usize;
                    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
                    for i in 0..count {
                        let y = 1.0 - 2.0 * (i as f64 + 0.5) / count as f64;
                        let rr = (1.0 - y * y).sqrt();
                        let a = golden * i as f64;
                        let p = c + r * DVec3::new(rr * a.cos(), y, rr * a.sin());
                        out.push((p.as_vec3(), layer < layers));
                    }
                }
            }
            Boundary::Cup {
                bottom,
                radius,
                height,
                wall,
                ..
            } => {
                let cup = crate::scene::CupShape::new(*bottom, *radius, *height, *wall);
                cup.lattice(s, |p| {
                    let outer = cup.depth(p) < layers as f64 * s;
                    if outer || filled {
                        out.push((p.as_vec3(), outer));
                    }
                });
            }
        }
    }
    out
}

/// Boundary volumes V_b = 1 / Σ_k W_bk over boundary neighbours k (Akinci et al. 2012), capped at
/// the rest volume v. Akinci's volumes correct uneven sampling (denser sampling, smaller
/// volumes); with several layers the innermost one has boundary neighbours on one side only, and
/// its uncapped volume of about 2v would count the wall twice (measured: 26 % initial
/// compression at tank corners without the cap, 1 % with it).
pub fn boundary_volumes(position: &[Vec3], spacing: f64, h: f64) -> Vec<f32> {
    let grid = super::neighbours::Grid::build(position, h);
    let mut progress = crate::progress::Progress::new();
    position
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            if i % 65536 == 0 && progress.due() {
                log::info!(
                    "set-up: boundary volumes, {i} of {} particles",
                    position.len()
                );
            }
            let mut sum = 0.0;
            grid.for_neighbours(p, |k| {
                let d = (p - position[k]).as_dvec3();
                sum += super::kernels::w_poly6(d.length_squared(), h);
            });
            (1.0 / sum).min(rest_volume(spacing, h)) as f32
        })
        .collect()
}

impl SolverParams {
    /// The parameters alone (no particle sampling): what a live edit of the settings changes.
    pub fn from_settings(settings: &Settings) -> Self {
        let sim = &settings.simulation;
        let spacing = sim.particle_spacing as f64;
        let h = spacing * sim.smoothing_ratio as f64;
        let (lo, hi) = crate::scene::scene_bounds(settings);
        let (mut lo, mut hi) = (lo.as_dvec3(), hi.as_dvec3());
        // Room above open containers for splashes; a margin of the kernel support elsewhere,
        // and room to move in every direction for fluid without a container.
        let contained = settings
            .boundaries
            .iter()
            .any(|b| matches!(b, Boundary::Container { .. }));
        // Fluid orbiting a centre of gravity sweeps the sphere around the centre through its
        // farthest corner: without a container the domain holds that sphere.
        if let (false, Some(g)) = (contained, &sim.central_gravity) {
            let c = Vec3::from(g.center).as_dvec3();
            let r = (lo - c).abs().max((hi - c).abs()).length();
            lo = lo.min(c - r);
            hi = hi.max(c + r);
        }
        let extent = (hi - lo).max_element();
        let margin = DVec3::splat(if contained {
            2.0 * h
        } else {
            2.0 * h + 0.5 * extent
        });
        let domain_min = lo - margin;
        let domain_max = hi + margin + DVec3::new(0.0, 0.5 * (hi.y - lo.y), 0.0);
        let materials = settings
            .materials
            .iter()
            .map(|m| MaterialParams {
                rest_density: m.rest_density as f64,
                viscosity: m.viscosity as f64,
                surface_tension: m.surface_tension as f64,
                adhesion: m.adhesion as f64,
                diffusivity: m.diffusivity as f64,
                heat_conductivity: m.heat_conductivity as f64,
                heat_capacity: m.heat_capacity as f64,
            })
            .collect();
        let ts = &sim.time_step;
        SolverParams {
            spacing,
            h,
            gravity: Vec3::from(sim.gravity).as_dvec3(),
            materials,
            eta: sim.pressure.eta as f64,
            min_iterations: sim.pressure.min_iterations,
            max_iterations: sim.pressure.max_iterations,
            max_density_error: sim.pressure.max_density_error as f64,
            dt_min: ts.min as f64,
            dt_max: ts.max as f64,
            cfl_velocity: ts.cfl_velocity as f64,
            cfl_acceleration: ts.cfl_acceleration as f64,
            domain_min,
            domain_max,
            body: BodyForces::from_settings(sim),
        }
    }
}

impl SolverSetup {
    /// Samples the scene; scenes of [`super::estimate::LARGE_SCENE`] particles or more log each
    /// stage (sampling, boundary, boundary volumes) with its time.
    pub fn from_settings(settings: &Settings) -> Self {
        let params = SolverParams::from_settings(settings);
        let (spacing, h) = (params.spacing, params.h);
        let progress = crate::progress::Progress::new();
        let estimate = super::estimate::estimate_fluid_count(settings)
            + super::estimate::estimate_boundary_count(&settings.boundaries, spacing, h);
        let large = estimate >= super::estimate::LARGE_SCENE as u64;
        if large {
            log::info!("set-up: sampling up to {estimate} particles");
        }
        let fluid = sample_particles(settings);
        if large {
            log::info!(
                "set-up: {} fluid particles sampled ({:.1} s)",
                fluid.len(),
                progress.elapsed()
            );
        }
        let mut boundary_position = Vec::new();
        let mut thermal = Vec::new();
        // (ρ_s C_s, air-facing) per particle; the capacity becomes m_k C_k below.
        let mut rigid = Vec::new();
        let mut owner = Vec::new();
        for (index, b) in settings.boundaries.iter().enumerate() {
            let points = sample_boundaries_marked(std::slice::from_ref(b), spacing, h);
            let th = match b.heat() {
                (Some(t), k) => [t, k],
                (None, _) => [0.0, 0.0],
            };
            let rho_c = b.thermal().dynamic_capacity().unwrap_or(0.0);
            thermal.extend(std::iter::repeat_n(th, points.len()));
            owner.extend(std::iter::repeat_n(index as u32, points.len()));
            rigid.extend(points.iter().map(|&(_, outer)| (rho_c, outer)));
            boundary_position.extend(points.into_iter().map(|(p, _)| p));
        }
        if large {
            log::info!(
                "set-up: {} boundary particles sampled, computing their volumes ({:.1} s)",
                boundary_position.len(),
                progress.elapsed()
            );
        }
        let volume = boundary_volumes(&boundary_position, spacing, h);
        let dynamic = rigid.iter().any(|&(c, _)| c > 0.0);
        // m_k C_k = ρ_s V_k C_s with the Akinci volume V_k (design note §2.3).
        let rigid = if dynamic {
            rigid
                .iter()
                .zip(&volume)
                .map(|(&(rho_c, outer), &v)| [(rho_c * v as f64) as f32, outer as u8 as f32])
                .collect()
        } else {
            Vec::new()
        };
        let boundary = BoundaryParticles {
            volume,
            position: boundary_position,
            thermal,
            rigid,
            rigid_stable_dt: rigid_stable_dt(settings, spacing, h),
            boundary: owner,
        };
        if large {
            log::info!(
                "set-up: boundary volumes done ({:.1} s)",
                progress.elapsed()
            );
        }
        Self {
            params,
            fluid,
            boundary,
        }
    }
}
