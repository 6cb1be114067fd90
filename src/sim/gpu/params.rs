//! [`SimParams`], the solver's uniform, from the set-up, the grid and the boundary packing:
//! pure functions (no GPU), so that every field is unit-tested.

use bytemuck::Zeroable;

use super::boundary::SortedBoundary;
use super::grid::NeighbourGrid;
use super::SimError;
use crate::sim::gpu_types::{
    body, dispatch_2d, MaterialGpu, SimParams, MAX_MATERIALS, SCAN_BLOCK, WORKGROUP,
};
use crate::sim::setup::{
    BodyForces, CentralGravityParams, DyeSourceParams, SolverParams, SolverSetup, StirrerParams,
};

/// Speeds above this mean the run exploded: ten times the free-fall speed over the domain
/// height, plus the fastest initial particle.
pub fn speed_limit(gravity: f32, height: f32, v0_max: f32) -> f32 {
    10.0 * (2.0 * gravity * height).sqrt() + 2.0 * v0_max + 1.0
}

/// The fastest initial particle (the first CFL time step and the speed limit).
pub fn max_initial_speed(setup: &SolverSetup) -> f32 {
    setup
        .fluid
        .velocity
        .iter()
        .map(|v| v.length())
        .fold(0.0f32, f32::max)
}

/// The materials as the GPU reads them; the viscosity includes the factor K of
/// `setup::viscosity_factor`.
pub fn gpu_materials(params: &SolverParams) -> [MaterialGpu; MAX_MATERIALS] {
    let mut out = [MaterialGpu::zeroed(); MAX_MATERIALS];
    let k_visc = params.viscosity_factor();
    for (g, m) in out.iter_mut().zip(&params.materials) {
        *g = MaterialGpu {
            rest_density: m.rest_density as f32,
            viscosity: (k_visc * m.viscosity) as f32,
            surface_tension: m.surface_tension as f32,
            adhesion: m.adhesion as f32,
            diffusivity: m.diffusivity as f32,
            heat_conductivity: m.heat_conductivity as f32,
            heat_capacity: m.heat_capacity as f32,
            _pad: 0.0,
        };
    }
    out
}

/// Writes the body forces and the dye inlet (and their flags) into `params`.
pub fn set_body_forces(params: &mut SimParams, forces: &BodyForces) {
    let f3 = |v: glam::DVec3| v.as_vec3().to_array();
    params.body_flags = forces.central.map_or(0, |_| body::CENTRAL)
        | forces.stirrer.map_or(0, |_| body::STIRRER)
        | forces.dye.map_or(0, |_| body::DYE);
    // Off: neutral values (the flag keeps the shaders from reading them).
    let central = forces.central.unwrap_or(CentralGravityParams {
        center: glam::DVec3::ZERO,
        strength: 0.0,
        softening: 1.0,
    });
    let stirrer = forces.stirrer.unwrap_or(StirrerParams {
        center: glam::DVec3::ZERO,
        axis: glam::DVec3::Y,
        radius: 1.0,
        strength: 0.0,
    });
    let dye = forces.dye.unwrap_or(DyeSourceParams {
        center: glam::DVec3::ZERO,
        radius: 0.0,
        value: 0.0,
    });
    params.central_center = f3(central.center);
    params.central_strength = central.strength as f32;
    params.central_softening = central.softening as f32;
    params.stirrer_center = f3(stirrer.center);
    params.stirrer_strength = stirrer.strength as f32;
    params.stirrer_axis = f3(stirrer.axis);
    params.stirrer_radius = stirrer.radius as f32;
    params.dye_center = f3(dye.center);
    params.dye_radius = dye.radius as f32;
    params.dye_value = dye.value as f32;
}

/// Fails when the scene has more materials than the GPU holds.
pub fn check_materials(p: &SolverParams) -> Result<(), SimError> {
    if p.materials.len() > MAX_MATERIALS {
        return Err(SimError::Setup(format!(
            "{} materials given, at most {MAX_MATERIALS} are supported",
            p.materials.len()
        )));
    }
    Ok(())
}

/// The solver's uniform for `setup` on `grid` with `boundary` (sorted and packed).
pub fn sim_params(
    setup: &SolverSetup,
    grid: &NeighbourGrid,
    boundary: &SortedBoundary,
) -> SimParams {
    let p = &setup.params;
    let n = setup.fluid.len() as u32;
    let (pgx, pgy) = dispatch_2d(n.div_ceil(WORKGROUP));
    let (cgx, cgy) = dispatch_2d(grid.cell_count.div_ceil(WORKGROUP));
    let height = (p.domain_max.y - p.domain_min.y) as f32;
    // The largest body acceleration (|g| without body forces) bounds the blow-up speed.
    let g = p.max_body_acceleration() as f32;
    let mut params = SimParams {
        grid_origin: grid.origin.to_array(),
        h: grid.h,
        grid_dims: grid.dims.to_array(),
        cell_count: grid.cell_count,
        domain_min: p.domain_min.as_vec3().to_array(),
        rest_volume: p.rest_volume() as f32,
        domain_max: p.domain_max.as_vec3().to_array(),
        spacing: p.spacing as f32,
        gravity: p.gravity.as_vec3().to_array(),
        particle_count: n,
        boundary_count: boundary.len(),
        eta: p.eta as f32,
        min_iterations: p.min_iterations,
        max_iterations: p.max_iterations,
        dt_min: p.dt_min as f32,
        dt_max: p.dt_max as f32,
        cfl_velocity: p.cfl_velocity as f32,
        cfl_acceleration: p.cfl_acceleration as f32,
        delta_dt2: p.pcisph_delta_dt2() as f32,
        speed_limit: speed_limit(g, height, max_initial_speed(setup)),
        material_count: p.materials.len() as u32,
        partial_count: pgx * pgy,
        scan_blocks: grid.cell_count.div_ceil(SCAN_BLOCK),
        particle_groups_x: pgx,
        particle_groups_y: pgy,
        cell_groups_x: cgx,
        cell_groups_y: cgy,
        pressure_gradient_scale: p.pressure_gradient_scale() as f32,
        max_density_error: p.max_density_error as f32,
        boundary_conducts: boundary.conducts as u32,
        boundary_origin: boundary.packing.origin.to_array(),
        boundary_step: boundary.packing.step,
        rigid_stable_dt: if boundary.dynamic {
            setup.boundary.rigid_stable_dt as f32
        } else {
            0.0
        },
        materials: gpu_materials(p),
        ..SimParams::zeroed()
    };
    set_body_forces(&mut params, &p.body);
    params
}

/// Applies a live edit of the settings to `q`: materials, gravity and body forces, PCISPH η
/// and iteration bounds, time-step limits. What changes the particles, the grid or the
/// boundaries needs a new solver; this fails naming it when `params` differs there.
pub fn apply_live_edit(q: &mut SimParams, params: &SolverParams) -> Result<(), SimError> {
    if params.materials.len() as u32 != q.material_count {
        return Err(SimError::Setup(
            "the number of materials changed: reset the simulation".into(),
        ));
    }
    if (params.spacing as f32 - q.spacing).abs() > 0.0 || (params.h as f32 - q.h).abs() > 0.0 {
        return Err(SimError::Setup(
            "the particle spacing or smoothing ratio changed: reset the simulation".into(),
        ));
    }
    q.gravity = params.gravity.as_vec3().to_array();
    q.eta = params.eta as f32;
    q.min_iterations = params.min_iterations;
    q.max_iterations = params.max_iterations;
    q.max_density_error = params.max_density_error as f32;
    q.dt_min = params.dt_min as f32;
    q.dt_max = params.dt_max as f32;
    q.cfl_velocity = params.cfl_velocity as f32;
    q.cfl_acceleration = params.cfl_acceleration as f32;
    q.materials = gpu_materials(params);
    set_body_forces(q, &params.body);
    // The blow-up guard follows the strongest acceleration (stronger gravity, faster fluid).
    let height = q.domain_max[1] - q.domain_min[1];
    q.speed_limit = q.speed_limit.max(speed_limit(
        params.max_body_acceleration() as f32,
        height,
        0.0,
    ));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::parse_settings;

    fn setup(extra: &str, fluid_max: f64) -> SolverSetup {
        let text = format!(
            "[simulation]\nparticle_spacing = 0.02\n{extra}\n\n[[materials]]\nname = \"a\"\n\n\
             [[materials]]\nname = \"b\"\nviscosity = 4e-4\n\n\
             [[fluids]]\nmaterial = \"b\"\nvelocity = [0.0, 0.0, -3.0]\n\
             shape = {{ kind = \"box\", min = [0, 0, 0], max = [{fluid_max}, 0.1, 0.1] }}\n\n\
             [[boundaries]]\nkind = \"container\"\nmin = [0, 0, 0]\nmax = [0.2, 0.3, 0.2]\n"
        );
        SolverSetup::from_settings(&parse_settings(&text, "params.toml", "params").unwrap())
    }

    fn build(s: &SolverSetup) -> SimParams {
        let grid = NeighbourGrid::over_domain(&s.params).unwrap();
        let boundary = SortedBoundary::sort(&s.boundary, grid.cell_count, |q| grid.cell_of(q));
        sim_params(s, &grid, &boundary)
    }

    #[test]
    fn counts_dims_and_dispatch_sizes_follow_the_scene() {
        let s = setup("", 0.1);
        let n = s.fluid.len() as u32;
        assert!(n > 64, "{n} particles");
        let q = build(&s);
        let grid = NeighbourGrid::over_domain(&s.params).unwrap();
        assert_eq!(q.grid_dims, grid.dims.to_array());
        assert_eq!(q.grid_origin, s.params.domain_min.as_vec3().to_array());
        assert_eq!(q.h, s.params.h as f32);
        assert_eq!(q.cell_count, grid.dims.x * grid.dims.y * grid.dims.z);
        assert_eq!(q.particle_count, n);
        assert_eq!(q.boundary_count as usize, s.boundary.position.len());
        assert_eq!(q.material_count, 2);
        assert_eq!(
            (q.particle_groups_x, q.particle_groups_y),
            (n.div_ceil(WORKGROUP), 1)
        );
        assert_eq!(q.partial_count, n.div_ceil(WORKGROUP));
        assert_eq!(q.cell_groups_x, q.cell_count.div_ceil(WORKGROUP));
        assert_eq!(q.scan_blocks, q.cell_count.div_ceil(SCAN_BLOCK));
        assert_eq!(q.boundary_conducts, 0);
        // Material b's viscosity arrives with the lattice factor K.
        let k = s.params.viscosity_factor();
        assert_eq!(q.materials[1].viscosity, (k * 4e-4) as f32);
        assert_eq!(q.materials[2].rest_density, 0.0, "unused slots stay zero");
    }

    #[test]
    fn delta_and_speed_limit_come_from_the_setup() {
        let s = setup("", 0.1);
        let q = build(&s);
        assert_eq!(q.delta_dt2, s.params.pcisph_delta_dt2() as f32);
        assert!(q.delta_dt2 > 0.0);
        assert_eq!(max_initial_speed(&s), 3.0);
        let height = (s.params.domain_max.y - s.params.domain_min.y) as f32;
        let g = s.params.max_body_acceleration() as f32;
        assert_eq!(q.speed_limit, speed_limit(g, height, 3.0));
        assert_eq!(
            speed_limit(9.81, 0.5, 3.0),
            10.0 * (9.81f32).sqrt() + 7.0,
            "ten free-fall speeds, twice the fastest start, one m/s"
        );
    }

    #[test]
    fn body_force_flags_match_the_forces_that_are_on() {
        assert_eq!(build(&setup("", 0.1)).body_flags, 0);
        let q = build(&setup(
            "central_gravity = { center = [0.1, 0.05, 0.1], strength = 0.05, softening = 0.05 }\n\
             dye_source = { center = [0.1, 0.06, 0.08], radius = 0.04, value = 0.6 }",
            0.1,
        ));
        assert_eq!(q.body_flags, body::CENTRAL | body::DYE);
        assert_eq!(q.central_strength, 0.05);
        assert_eq!(q.dye_value, 0.6);
        let q = build(&setup(
            "stirrer = { center = [0.1, 0, 0.1], axis = [0, 1, 0], radius = 0.09, strength = 4.0 }",
            0.1,
        ));
        assert_eq!(q.body_flags, body::STIRRER);
        assert_eq!(q.stirrer_axis, [0.0, 1.0, 0.0]);
        assert_eq!(q.stirrer_radius, 0.09);
    }

    #[test]
    fn a_live_edit_changes_materials_and_limits_but_not_the_lattice() {
        let s = setup("", 0.1);
        let mut q = build(&s);
        let mut p = s.params.clone();
        p.gravity = glam::DVec3::new(0.0, -20.0, 0.0);
        p.max_iterations = 7;
        apply_live_edit(&mut q, &p).unwrap();
        assert_eq!(q.gravity, [0.0, -20.0, 0.0]);
        assert_eq!(q.max_iterations, 7);
        let before = build(&s).speed_limit;
        assert!(q.speed_limit > before, "stronger gravity raises the limit");
        let mut p2 = p.clone();
        p2.spacing *= 2.0;
        assert!(apply_live_edit(&mut q, &p2).is_err());
        let mut p3 = p.clone();
        p3.materials.pop();
        assert!(apply_live_edit(&mut q, &p3).is_err());
    }
}
