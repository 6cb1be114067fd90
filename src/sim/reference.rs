//! Plain-Rust CPU reference of one SPH step (Alg. 3.1 of the dissertation), in f64. Tests compare
//! the GPU solver with it; it follows the same passes in the same order:
//!
//! 1. time step from the CFL conditions (Eq. 2.13);
//! 2. number density and volume (Eq. 3.10, 3.11), boundary volumes after Akinci et al. 2012;
//!    surface indicator and area (Eq. 3.17, 3.18) of the step's start positions;
//! 3. surface normals, non-pressure accelerations (gravity, the body forces of
//!    `setup::BodyForces`, artificial viscosity Eq. 3.15,
//!    Akinci 2013 surface tension Eq. 3.16 and adhesion), predicted velocity v* (Eq. 3.13);
//!    concentration and heat fluxes (Eq. 3.19, 3.20) and the diffusive flux j_d (Eq. 6.13);
//! 4. PCISPH (Solenthaler & Pajarola 2009) until the average density error is below η;
//! 5. Euler–Cromer integration (Eq. 3.14), clamping to the domain; the dye inlet sets the
//!    concentration inside its sphere.
//!
//! Sign conventions: x_ij = x_i − x_j and ∇W_ij is the gradient with respect to x_i. The
//! Laplacian terms are written so that diffusion smooths (Eq. 3.19 and 3.20 print the pair
//! difference the other way round together with |∇W|), and with the symmetric weight V_i V_j,
//! so that Σ v_i c_i and Σ m_i C_i T_i are conserved exactly.
//!
//! A resting tank at ν = 6.5·10⁻⁴ m²/s keeps particle noise of about 0.1 m/s (the collapse of
//! the cubic start lattice is damped slowly); at ν = 3.2·10⁻³ it settles, with the hydrostatic
//! pressure gradient within 1 % of ρ0 g.

use glam::{DVec3, Vec3};

use super::kernels::{grad_spiky, grad_spiky_norm, w_adhesion, w_cohesion, w_poly6};
use super::neighbours::Grid;
use super::setup::{SolverParams, SolverSetup};
use super::snapshot::Snapshot;

/// Figures of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    pub dt: f64,
    pub iterations: u32,
    /// Average and largest compression (ρ − ρ0)/ρ0 over fluid particles at the last iteration.
    pub avg_density_error: f64,
    pub max_density_error: f64,
    /// Particles clamped back into the domain in this step.
    pub clamped: u32,
}

/// Fluid state and derived quantities, structure of arrays.
#[derive(Clone, Debug, Default)]
pub struct CpuState {
    pub x: Vec<DVec3>,
    pub v: Vec<DVec3>,
    /// Mass weight w ∈ (0, 1] (Sec. 4.2.1): mass w·m and rest volume w·v.
    pub w: Vec<f64>,
    pub material: Vec<u32>,
    pub c: Vec<f64>,
    pub t: Vec<f64>,
    /// Dynamic volume V (Eq. 3.11), density ρ, pressure p.
    pub volume: Vec<f64>,
    pub density: Vec<f64>,
    pub pressure: Vec<f64>,
    /// Surface area (Eq. 3.18) and surface flag.
    pub area: Vec<f64>,
    pub surface: Vec<bool>,
    /// Diffusive concentration flux j_d (Eq. 6.13).
    pub jd: Vec<DVec3>,
    /// Largest acceleration of the last step (for the next CFL time step).
    pub a_max: f64,
    /// Factor on the largest time step (adaptive time stepping, as sph_pcisph_control.wgsl).
    pub dt_scale: f64,
    pub time: f64,
}

/// The CPU reference solver.
pub struct CpuSolver {
    pub params: SolverParams,
    pub boundary_x: Vec<DVec3>,
    pub boundary_v: Vec<f64>,
    /// (wall temperature, conductivity); conductivity 0 = adiabatic. The temperature of a
    /// dynamic solid's particle changes (design note §2.3).
    pub boundary_thermal: Vec<[f64; 2]>,
    /// m_k C_k [J/K] per boundary particle: 0 for fixed walls (thermostats, adiabatic), empty
    /// when no boundary is dynamic.
    pub boundary_capacity: Vec<f64>,
    /// The stability bound τ of `setup::rigid_stable_dt` (0: no dynamic solid).
    pub rigid_stable_dt: f64,
    boundary_grid: Grid,
    pub state: CpuState,
    /// PCISPH scaling δ·Δt² (Δt-independent), per material.
    delta_dt2: Vec<f64>,
    /// Pressure-gradient correction (see `setup::pressure_gradient_scale`).
    grad_scale: f64,
}

impl CpuSolver {
    pub fn new(setup: &SolverSetup) -> Self {
        let p = &setup.params;
        let f = &setup.fluid;
        let n = f.len();
        let state = CpuState {
            x: f.position.iter().map(|p| p.as_dvec3()).collect(),
            v: f.velocity.iter().map(|v| v.as_dvec3()).collect(),
            w: vec![1.0; n],
            material: f.material.clone(),
            c: f.concentration.iter().map(|&c| c as f64).collect(),
            t: f.temperature.iter().map(|&t| t as f64).collect(),
            volume: vec![p.rest_volume(); n],
            density: p_density(p, &f.material),
            pressure: vec![0.0; n],
            area: vec![0.0; n],
            surface: vec![false; n],
            jd: vec![DVec3::ZERO; n],
            a_max: p.max_body_acceleration(),
            dt_scale: 1.0,
            time: 0.0,
        };
        let grad_scale = p.pressure_gradient_scale();
        let delta_dt2 = p.materials.iter().map(|_| p.pcisph_delta_dt2()).collect();
        Self {
            params: p.clone(),
            boundary_x: setup
                .boundary
                .position
                .iter()
                .map(|p| p.as_dvec3())
                .collect(),
            boundary_v: setup.boundary.volume.iter().map(|&v| v as f64).collect(),
            boundary_thermal: setup
                .boundary
                .thermal
                .iter()
                .map(|t| [t[0] as f64, t[1] as f64])
                .collect(),
            boundary_capacity: setup.boundary.rigid.iter().map(|r| r[0] as f64).collect(),
            rigid_stable_dt: setup.boundary.rigid_stable_dt,
            boundary_grid: Grid::build(&setup.boundary.position, p.h),
            state,
            delta_dt2,
            grad_scale,
        }
    }

    /// PCISPH's δ·Δt² of `material` (see [`SolverParams::pcisph_delta_dt2`]).
    pub fn pcisph_delta_dt2(&self, material: usize) -> f64 {
        self.delta_dt2[material]
    }

    /// A CPU solver continuing from a GPU state (e.g. to time the reference on a warmed-up
    /// scene): positions, velocities, mass weights, materials, concentrations, temperatures.
    pub fn from_snapshot(setup: &SolverSetup, snap: &Snapshot, time: f64) -> Self {
        let mut s = Self::new(setup);
        let st = &mut s.state;
        st.x = snap
            .position
            .iter()
            .map(|p| p.truncate().as_dvec3())
            .collect();
        st.w = snap.position.iter().map(|p| p.w as f64).collect();
        st.v = snap
            .velocity
            .iter()
            .map(|v| v.truncate().as_dvec3())
            .collect();
        st.material = snap.material.clone();
        st.c = snap.concentration.iter().map(|&c| c as f64).collect();
        st.t = snap.temperature.iter().map(|&t| t as f64).collect();
        let n = st.x.len();
        st.volume = vec![s.params.rest_volume(); n];
        st.density = p_density(&s.params, &st.material);
        st.pressure = vec![0.0; n];
        st.area = vec![0.0; n];
        st.surface = vec![false; n];
        st.jd = vec![DVec3::ZERO; n];
        st.time = time;
        s
    }

    /// The CFL time step (Eq. 2.13) within the limits, spread evenly over the steps needed to
    /// cover `remaining` seconds (as the GPU's sph_time_step.wgsl does), so that no step is tiny.
    pub fn time_step(&self, remaining: f64) -> f64 {
        let p = &self.params;
        let v_max = self.state.v.iter().map(|v| v.length()).fold(0.0, f64::max);
        let mut dt = p.dt_max * self.state.dt_scale;
        if v_max > 0.0 {
            dt = dt.min(p.cfl_velocity * p.h / v_max);
        }
        if self.state.a_max > 0.0 {
            dt = dt.min(p.cfl_acceleration * (p.h / self.state.a_max).sqrt());
        }
        dt = dt.max(p.dt_min);
        let remaining = remaining.max(0.0);
        let steps = (remaining / dt - 1e-3).ceil();
        if steps <= 1.0 {
            remaining
        } else {
            remaining / steps
        }
    }

    /// One step of at most `remaining` seconds.
    pub fn step(&mut self, remaining: f64) -> StepStats {
        let dt = self.time_step(remaining);
        if dt <= 0.0 {
            // Nothing left to simulate (PCISPH's δ/Δt² would divide by zero).
            return StepStats::default();
        }
        // 2. Density and volume, then the surface indicator and area for the step's start
        // positions (the GPU computes them at the same point).
        self.update_density();
        self.surface_area();
        let p = self.params.clone();
        let h = p.h;
        let s3 = p.rest_volume();
        let n = self.state.x.len();
        let pos32: Vec<Vec3> = self.state.x.iter().map(|x| x.as_vec3()).collect();
        let grid = Grid::build(&pos32, h);
        let st = &mut self.state;
        let mat = |i: usize| &p.materials[st_material(&st.material, i)];
        let rest_v = |w: f64| w * s3;

        // 3. Normals, non-pressure accelerations, predicted velocities, transport fluxes.
        let mut normal = vec![DVec3::ZERO; n];
        for i in 0..n {
            let mut sum = DVec3::ZERO;
            grid.for_neighbours(pos32[i], |j| {
                let xij = st.x[i] - st.x[j];
                sum += st.volume[j] * DVec3::from(grad_spiky(xij.to_array(), xij.length(), h));
            });
            normal[i] = h * sum;
        }
        let k_visc = p.viscosity_factor();
        // j_d's SPH gradient gets the pressure gradient's lattice correction, so that it is
        // exact for a linear field on the rest lattice (5.3 % short at h = 2s without it).
        let jd_scale = self.grad_scale;
        let mut v_star = vec![DVec3::ZERO; n];
        let mut dc = vec![0.0; n];
        let mut dtemp = vec![0.0; n];
        let mut a_np = vec![DVec3::ZERO; n];
        // Heat gained by each dynamic solid particle [W] (Eq. 3.20, design note §2.3): the
        // negative of the fluid's wall term pair by pair, then the solid ↔ solid term below.
        let capacity = &self.boundary_capacity;
        let dynamic = |b: usize| capacity.get(b).is_some_and(|&c| c > 0.0);
        // The stability clamp of `setup::rigid_stable_dt` on every pair flow of a dynamic
        // particle (1 while Δτ ≤ τ).
        let clamp = if self.rigid_stable_dt > 0.0 {
            (self.rigid_stable_dt / dt).min(1.0)
        } else {
            1.0
        };
        let mut rigid_gain = vec![0.0; capacity.len()];
        for i in 0..n {
            let mi = mat(i);
            let (xi, vi, rho_i) = (st.x[i], st.v[i], st.density[i]);
            let mass_i = st.w[i] * mi.rest_density * s3;
            let mut a = p.gravity;
            if p.body.any_force() {
                a += p.body.acceleration(xi);
            }
            let mut flux_c = 0.0;
            let mut flux_t = 0.0;
            let mut jd = DVec3::ZERO;
            grid.for_neighbours(pos32[i], |j| {
                if j == i {
                    return;
                }
                let xij = xi - st.x[j];
                let r = xij.length();
                if r >= h || r <= 0.0 {
                    return;
                }
                let mj = mat(j);
                let grad = DVec3::from(grad_spiky(xij.to_array(), r, h));
                let vij = vi - st.v[j];
                let vx = vij.dot(xij);
                // Artificial viscosity (Eq. 3.15) between approaching particles, in the form
                // K ν Σ V_j (v_ij·x_ij)/(r² + 0.01h²) ∇W_ij whose K makes ν kinematic
                // (`setup::viscosity_factor`).
                if vx < 0.0 {
                    let nu = 0.5 * (mi.viscosity + mj.viscosity);
                    a += k_visc * nu * st.volume[j] * vx / (r * r + 0.01 * h * h) * grad;
                }
                // Surface tension (Eq. 3.16): cohesion and curvature, weighted by K_ij.
                let k_ij = 2.0 * mi.rest_density / (rho_i + st.density[j]);
                let gamma = 0.5 * (mi.surface_tension + mj.surface_tension);
                let mass_j = st.w[j] * mj.rest_density * s3;
                a -= k_ij * gamma * (mass_j * w_cohesion(r, h) * xij / r + (normal[i] - normal[j]));
                // Transport: Laplacian with symmetric weights (conservative), harmonic means
                // of diffusivity and conductivity between materials.
                let lap = st.volume[i] * st.volume[j] * grad_spiky_norm(r, h) / r;
                let d_ij = harmonic(mi.diffusivity, mj.diffusivity);
                flux_c += 2.0 * d_ij * (st.c[j] - st.c[i]) * lap;
                let kappa = 2.0 * harmonic(mi.heat_conductivity, mj.heat_conductivity);
                flux_t += kappa * (st.t[j] - st.t[i]) * lap;
                // Diffusive flux j_d = −D ∇c (Eq. 6.13 with the difference gradient, Eq. 3.6).
                jd -= d_ij * (st.c[j] - st.c[i]) * 0.5 * (st.volume[i] + st.volume[j]) * grad;
            });
            // Boundaries: friction through viscosity, adhesion (Akinci 2013).
            self.boundary_grid.for_neighbours(pos32[i], |b| {
                let xib = xi - self.boundary_x[b];
                let r = xib.length();
                if r >= h || r <= 0.0 {
                    return;
                }
                let vb = self.boundary_v[b];
                let vx = vi.dot(xib);
                if vx < 0.0 {
                    let grad = DVec3::from(grad_spiky(xib.to_array(), r, h));
                    a += k_visc * mi.viscosity * vb * vx / (r * r + 0.01 * h * h) * grad;
                }
                a -= mi.adhesion * mi.rest_density * vb * w_adhesion(r, h) * xib / r;
                // Heat exchange with a wall at a fixed temperature, or with a dynamic solid
                // from its start-of-step temperature (Eq. 3.20).
                let [t_b, kappa_b] = self.boundary_thermal[b];
                if kappa_b > 0.0 {
                    let lap = st.volume[i] * vb * grad_spiky_norm(r, h) / r;
                    let mut flow =
                        2.0 * harmonic(mi.heat_conductivity, kappa_b) * (t_b - st.t[i]) * lap;
                    if dynamic(b) {
                        flow *= clamp;
                        rigid_gain[b] -= flow;
                    }
                    flux_t += flow;
                }
            });
            a_np[i] = a;
            v_star[i] = vi + dt * a;
            dc[i] = flux_c / rest_v(st.w[i]);
            dtemp[i] = flux_t / (mass_i * mi.heat_capacity);
            st.jd[i] = jd_scale * jd;
        }

        // Solid ↔ solid (Eq. 3.20 over the static boundary grid, harmonic mean of the
        // conductivities, also between particles of different boundaries; a fixed partner
        // is a reservoir).
        for b in (0..capacity.len()).filter(|&b| dynamic(b)) {
            let [t_b, kappa_b] = self.boundary_thermal[b];
            let xb = self.boundary_x[b];
            let pb = xb.as_vec3();
            let vb = self.boundary_v[b];
            self.boundary_grid.for_neighbours(pb, |l| {
                let xbl = xb - self.boundary_x[l];
                let r = xbl.length();
                let [t_l, kappa_l] = self.boundary_thermal[l];
                if l == b || r >= h || r <= 0.0 || kappa_l <= 0.0 {
                    return;
                }
                let lap = vb * self.boundary_v[l] * grad_spiky_norm(r, h) / r;
                rigid_gain[b] += clamp * 2.0 * harmonic(kappa_b, kappa_l) * (t_l - t_b) * lap;
            });
        }
        let rigid_rate: Vec<f64> = rigid_gain
            .iter()
            .zip(capacity)
            .map(|(&q, &c)| if c > 0.0 { q / c } else { 0.0 })
            .collect();

        // 4. PCISPH from zero pressure (Solenthaler & Pajarola 2009). (A warm start from the
        // last step's pressures was tried: it halved the mean compression of a resting tank
        // but left its pressure noisier, and did not make a 50k-particle dam break stable at
        // 5 ms steps.)
        let grad_scale = self.grad_scale;
        let (boundary_grid, boundary_x, boundary_v) =
            (&self.boundary_grid, &self.boundary_x, &self.boundary_v);
        let materials = &p.materials;
        let accel = |x: &[DVec3], w: &[f64], material: &[u32], pressure: &[f64]| -> Vec<DVec3> {
            (0..x.len())
                .map(|i| {
                    let rho_i = materials[material[i] as usize].rest_density;
                    let pi = pressure[i] / (rho_i * rho_i);
                    let mut a = DVec3::ZERO;
                    grid.for_neighbours(pos32[i], |j| {
                        if j == i {
                            return;
                        }
                        let xij = x[i] - x[j];
                        let rho_j = materials[material[j] as usize].rest_density;
                        let mass_j = w[j] * rho_j * s3;
                        a -= mass_j
                            * (pi + pressure[j] / (rho_j * rho_j))
                            * DVec3::from(grad_spiky(xij.to_array(), xij.length(), h));
                    });
                    // Boundaries mirror the fluid pressure: ψ_b (p_i/ρ_i² + p_i/ρ_i²) ∇W_ib.
                    boundary_grid.for_neighbours(pos32[i], |b| {
                        let xib = x[i] - boundary_x[b];
                        a -= rho_i
                            * boundary_v[b]
                            * 2.0
                            * pi
                            * DVec3::from(grad_spiky(xib.to_array(), xib.length(), h));
                    });
                    grad_scale * a
                })
                .collect()
        };
        st.pressure.iter_mut().for_each(|p| *p = 0.0);
        let mut a_p = vec![DVec3::ZERO; n];
        let mut stats = StepStats {
            dt,
            ..Default::default()
        };
        for iter in 0..p.max_iterations {
            let xs: Vec<DVec3> = (0..n)
                .map(|i| st.x[i] + dt * (v_star[i] + dt * a_p[i]))
                .collect();
            let (mut err_sum, mut err_max) = (0.0, 0.0f64);
            for i in 0..n {
                let mut sum = 0.0;
                grid.for_neighbours(pos32[i], |j| {
                    sum += rest_v(st.w[j]) * w_poly6((xs[i] - xs[j]).length_squared(), h);
                });
                boundary_grid.for_neighbours(pos32[i], |b| {
                    sum += boundary_v[b] * w_poly6((xs[i] - boundary_x[b]).length_squared(), h);
                });
                let rho0 = mat(i).rest_density;
                // The pressure follows the signed error and is clamped at zero (no tension),
                // so an overshoot can be taken back; only compression counts as error.
                let signed = rho0 * sum - rho0;
                let err = signed.max(0.0);
                let delta = self.delta_dt2[st_material(&st.material, i)] / (dt * dt);
                st.pressure[i] = (st.pressure[i] + delta * signed).max(0.0);
                err_sum += err / rho0;
                err_max = err_max.max(err / rho0);
            }
            stats.iterations = iter + 1;
            stats.avg_density_error = if n > 0 { err_sum / n as f64 } else { 0.0 };
            stats.max_density_error = err_max;
            // Pressure accelerations from the updated pressures (ρ0 in the denominators).
            a_p = accel(&st.x, &st.w, &st.material, &st.pressure);
            if stats.iterations >= p.min_iterations && stats.avg_density_error < p.eta {
                break;
            }
        }
        // Adaptive time step (Ihmsen et al. 2010): too compressed → halve the next steps.
        if stats.max_density_error > p.max_density_error {
            st.dt_scale = (0.5 * st.dt_scale).max(p.dt_min / p.dt_max);
        } else if stats.max_density_error < 0.5 * p.max_density_error {
            st.dt_scale = (1.05 * st.dt_scale).min(1.0);
        }

        // 5. Euler–Cromer integration, clamped to the domain.
        let mut a_max = 0.0f64;
        for i in 0..n {
            let v = v_star[i] + dt * a_p[i];
            a_max = a_max.max((a_np[i] + a_p[i]).length());
            let mut x = st.x[i] + dt * v;
            let mut v = v;
            let clamped = x.clamp(p.domain_min, p.domain_max);
            if clamped != x {
                stats.clamped += 1;
                for k in 0..3 {
                    if clamped[k] != x[k] {
                        v[k] = 0.0;
                    }
                }
                x = clamped;
            }
            st.x[i] = x;
            st.v[i] = v;
            st.c[i] = p.body.dye(x, st.c[i] + dt * dc[i]);
            st.t[i] += dt * dtemp[i];
        }
        // Explicit Euler of the dynamic solids (design note §2.3), after both sides read the
        // start-of-step temperatures.
        for (th, &rate) in self.boundary_thermal.iter_mut().zip(&rigid_rate) {
            th[0] += dt * rate;
        }
        st.a_max = a_max;
        st.time += dt;
        stats
    }

    /// Σ m C T [J relative to 0 °C] over the fluid (m = w ρ0 v) and the dynamic solid
    /// particles (H1 of the design note).
    pub fn total_heat(&self) -> f64 {
        let p = &self.params;
        let st = &self.state;
        let fluid: f64 = (0..st.x.len())
            .map(|i| {
                let m = &p.materials[st.material[i] as usize];
                st.w[i] * m.rest_density * p.rest_volume() * m.heat_capacity * st.t[i]
            })
            .sum();
        let rigid: f64 = self
            .boundary_capacity
            .iter()
            .zip(&self.boundary_thermal)
            .map(|(&c, th)| c * th[0])
            .sum();
        fluid + rigid
    }

    /// Number density n_i = Σ_j v_j W_ij + Σ_b V_b W_ib; V_i = v_i / n_i; ρ_i = ρ0 n_i.
    pub fn update_density(&mut self) {
        let p = &self.params;
        let h = p.h;
        let s3 = p.rest_volume();
        let st = &mut self.state;
        let n = st.x.len();
        let pos32: Vec<Vec3> = st.x.iter().map(|x| x.as_vec3()).collect();
        let grid = Grid::build(&pos32, h);
        let rest_v = |w: f64| w * s3;
        let mut number = vec![0.0; n];
        for i in 0..n {
            let xi = st.x[i];
            let mut sum = 0.0;
            grid.for_neighbours(pos32[i], |j| {
                sum += rest_v(st.w[j]) * w_poly6((xi - st.x[j]).length_squared(), h);
            });
            self.boundary_grid.for_neighbours(pos32[i], |b| {
                sum += self.boundary_v[b] * w_poly6((xi - self.boundary_x[b]).length_squared(), h);
            });
            number[i] = sum;
        }
        for (i, &n_i) in number.iter().enumerate() {
            st.volume[i] = rest_v(st.w[i]) / n_i;
            st.density[i] = p.materials[st.material[i] as usize].rest_density * n_i;
        }
    }

    /// Surface area (Eq. 3.17, 3.18) and surface flag, with corrected SPH weights (Eq. 3.12).
    pub fn surface_area(&mut self) {
        let h = self.params.h;
        let d = 0.5 * self.params.spacing;
        let st = &mut self.state;
        let n = st.x.len();
        let pos32: Vec<Vec3> = st.x.iter().map(|x| x.as_vec3()).collect();
        let grid = Grid::build(&pos32, h);
        let mut shepard = vec![0.0; n];
        let mut delta = vec![0.0; n];
        for i in 0..n {
            let (mut s, mut centre) = (0.0, DVec3::ZERO);
            grid.for_neighbours(pos32[i], |j| {
                let w = st.volume[j] * w_poly6((st.x[i] - st.x[j]).length_squared(), h);
                s += w;
                centre += w * st.x[j];
            });
            shepard[i] = s;
            let phi = (st.x[i] - centre / s).length() - d;
            delta[i] = if phi < 0.0 { (1.0 + phi / d) / d } else { 0.0 };
            st.surface[i] = phi > -0.5 * d;
        }
        for i in 0..n {
            let mut a = 0.0;
            grid.for_neighbours(pos32[i], |j| {
                a += delta[j] * st.volume[j] * w_poly6((st.x[i] - st.x[j]).length_squared(), h);
            });
            st.area[i] = st.volume[i] * a / shepard[i];
        }
    }
}

fn st_material(material: &[u32], i: usize) -> usize {
    material[i] as usize
}

fn p_density(p: &SolverParams, material: &[u32]) -> Vec<f64> {
    material
        .iter()
        .map(|&m| p.materials[m as usize].rest_density)
        .collect()
}

/// 2ab / (a + b), 0 when both are 0.
fn harmonic(a: f64, b: f64) -> f64 {
    if a + b > 0.0 {
        2.0 * a * b / (a + b)
    } else {
        0.0
    }
}
