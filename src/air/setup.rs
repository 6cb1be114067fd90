//! The air grid and its initial state from the settings and the scene (`[air]`, Sec. 4.1.1,
//! 4.2.2): the grid over the SPH domain, the constants of the air step, the inlets, the
//! static solid cells and the initial fields.
//!
//! **Grid.** The SPH neighbour grid has cells of size h from `SolverParams::domain_min`
//! (`sim::gpu::grid::NeighbourGrid::over_domain`); the air grid starts at the same corner with
//! cells of Δx = k·h, k ≥ 2 (Sec. 4.2.2: "larger than two times the particle support
//! radius"), so an air cell is exactly k³ SPH cells. Without `air.cell_size`, k is the smallest
//! with at most `air.cells` cells along the longest axis (design note A29).
//!
//! **Solid cells** (static, Alg. 4.1 line 7: "rigid"). The boundary particles of a container
//! lie in layers just *outside* its walls (`sim::setup::sample_boundaries`), and the domain has
//! a margin of 2h around the scene, so with k = 2 the first air cell lies exactly outside the
//! container's lower walls; for other k or sizes a cell may straddle a wall. The rule:
//! - a cell whose centre lies inside a box or sphere obstacle, or that holds one of its
//!   boundary particles, is solid (a plate thinner than a cell still blocks the air);
//! - a cell that holds a container's wall particles is solid when its centre lies outside that
//!   container's interior (for an open-top container the interior reaches up to the top of
//!   the domain), so the air inside a container stays air;
//! - when the scene has a closed container, every cell whose centre lies outside every
//!   container's interior is solid: the air lives in the room, and the headroom the solver
//!   keeps above it (`SolverParams`: half the scene's height) is no pocket of its own.
//!
//! **Inlets** (design note A31): the air cells whose centres an inlet holds become
//! [`CellKind::Inlet`] cells with the inlet's velocity, temperature and vapour density (its
//! relative humidity at its temperature, Eq. 4.4 and 4.5); a cell held by two inlets belongs to
//! the first.

use glam::{DVec3, Vec3};

use super::humidity;
use super::InletShape;
use super::{AirFields, AirGrid, AirInlet, AirParams, CellKind, DomainFace, FaceBoundary};
use crate::settings::{
    Boundary, FaceKind, InletShapeSettings, Invalid, Settings, MAX_AIR_CELLS_PER_AXIS,
};
use crate::sim::setup::{sample_boundaries, SolverParams};

/// The air phase's set-up: what the air step (GPU and f64 reference) starts from.
#[derive(Clone, Debug, PartialEq)]
pub struct AirSetup {
    pub grid: AirGrid,
    pub params: AirParams,
    pub inlets: Vec<AirInlet>,
    /// Still air at `air.temperature` and the vapour density of `air.relative_humidity`;
    /// `kind` holds the static solid cells and the inlet cells (inlet cells at their inlet's
    /// velocity, temperature and vapour), every other cell is air.
    pub fields: AirFields<f64>,
    /// The static solid cells (rigid bodies, outside closed containers), per cell.
    pub solid: Vec<bool>,
    /// The cells of each inlet (indices into the grid's cells), in `inlets` order.
    pub inlet_cells: Vec<Vec<usize>>,
    /// Specific heat capacity of air C_air [J/(kg·K)] (a cell's heat capacity is
    /// ρ_air C_air Δx³, Eq. 4.9 with design note A3).
    pub heat_capacity: f64,
    /// Heat conductivity of air κ_air [W/(m·K)] (the heat transfer coefficient of Sec. 4.3.1).
    pub heat_conductivity: f64,
    /// Initial relative humidity (what `fields.vapour` was converted from).
    pub relative_humidity: f64,
}

/// An error at settings field `path`.
fn invalid(path: &str, message: impl Into<String>) -> Invalid {
    Invalid {
        path: path.to_string(),
        message: message.into(),
    }
}

/// The cell of `grid` holding `p`, if any.
pub fn cell_of(grid: &AirGrid, p: DVec3) -> Option<usize> {
    let q = ((p - grid.origin) / grid.dx).floor();
    let d = grid.dims.as_dvec3();
    if q.cmplt(DVec3::ZERO).any() || q.cmpge(d).any() {
        return None;
    }
    Some(grid.cell_index(q.x as usize, q.y as usize, q.z as usize))
}

/// Interior of a container: strictly inside its walls; an open top reaches up forever.
fn inside_container(p: DVec3, min: DVec3, max: DVec3, open_top: bool) -> bool {
    let max = if open_top {
        DVec3::new(max.x, f64::INFINITY, max.z)
    } else {
        max
    };
    p.cmpgt(min).all() && p.cmplt(max).all()
}

fn v3(a: [f32; 3]) -> DVec3 {
    Vec3::from(a).as_dvec3()
}

/// The static solid cells of `grid` for `boundaries` (the rule in the module's doc), sampling
/// each boundary's particles at `spacing` and `h` as the solver does.
pub fn solid_cells(grid: &AirGrid, boundaries: &[Boundary], spacing: f64, h: f64) -> Vec<bool> {
    let n = grid.cell_count();
    let centres: Vec<DVec3> = (0..n)
        .map(|c| {
            let (i, j, k) = grid.cell_coords(c);
            grid.cell_centre(i, j, k)
        })
        .collect();
    let mut solid = vec![false; n];
    let containers: Vec<(DVec3, DVec3, bool)> = boundaries
        .iter()
        .filter_map(|b| match b {
            Boundary::Container {
                min, max, open_top, ..
            } => Some((v3(*min), v3(*max), *open_top)),
            _ => None,
        })
        .collect();
    if containers.iter().any(|c| !c.2) {
        for (c, p) in centres.iter().enumerate() {
            if !containers
                .iter()
                .any(|&(lo, hi, open)| inside_container(*p, lo, hi, open))
            {
                solid[c] = true;
            }
        }
    }
    for b in boundaries {
        // Obstacles: the cells whose centre they hold (their inside has no particles).
        match *b {
            Boundary::Box { min, max, .. } => {
                let (lo, hi) = (v3(min), v3(max));
                for (c, p) in centres.iter().enumerate() {
                    if p.cmpge(lo).all() && p.cmple(hi).all() {
                        solid[c] = true;
                    }
                }
            }
            Boundary::Sphere { center, radius, .. } => {
                let (o, r) = (v3(center), radius as f64);
                for (c, p) in centres.iter().enumerate() {
                    if p.distance(o) <= r {
                        solid[c] = true;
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
                let cup = crate::scene::CupShape::new(bottom, radius, height, wall);
                for (c, p) in centres.iter().enumerate() {
                    if cup.contains(*p) {
                        solid[c] = true;
                    }
                }
            }
            Boundary::Container { .. } => {}
        }
        // Cells holding the boundary's particles.
        for q in sample_boundaries(std::slice::from_ref(b), spacing, h) {
            let Some(c) = cell_of(grid, q.as_dvec3()) else {
                continue;
            };
            let holds = match *b {
                Boundary::Container {
                    min, max, open_top, ..
                } => !inside_container(centres[c], v3(min), v3(max), open_top),
                _ => true,
            };
            if holds {
                solid[c] = true;
            }
        }
    }
    solid
}

impl AirSetup {
    /// The air of `settings`; `None` when `air.enabled` is false. Errors name the settings
    /// field (`air.cell_size`, `air.inlets.0.shape`) for what needs the solver's domain to
    /// check (the rest `Settings::validate` checked already).
    pub fn from_settings(settings: &Settings) -> Result<Option<AirSetup>, Invalid> {
        if !settings.air.enabled {
            return Ok(None);
        }
        settings.air.validate("air", settings)?;
        let sp = SolverParams::from_settings(settings);
        Self::over_domain(settings, sp.domain_min, sp.domain_max).map(Some)
    }

    /// The air of `settings` over `[domain_min, domain_max]` (the solver's domain), whether or
    /// not `air.enabled`.
    pub fn over_domain(
        settings: &Settings,
        domain_min: DVec3,
        domain_max: DVec3,
    ) -> Result<AirSetup, Invalid> {
        let air = &settings.air;
        let sim = &settings.simulation;
        let spacing = sim.particle_spacing as f64;
        let h = spacing * sim.smoothing_ratio as f64;
        let longest = (domain_max - domain_min).max_element();
        // The largest useful k: one cell over the whole domain.
        let k_max = ((longest / h).ceil().max(2.0)).min(u32::MAX as f64) as u32;
        let k = match air.cell_size {
            Some(dx) => {
                let r = dx as f64 / h;
                if r < 2.0 * (1.0 - 1e-6) {
                    return Err(invalid(
                        "air.cell_size",
                        format!("{dx} m is less than 2h = {:.4} m", 2.0 * h),
                    ));
                }
                (r.round().min(k_max as f64) as u32).max(2)
            }
            None => AirGrid::auto_k(domain_min, domain_max, h, air.cells, 2),
        };
        let faces = air.boundary.as_array().map(|f| match f {
            FaceKind::Closed => FaceBoundary::Closed,
            FaceKind::Open => FaceBoundary::Open,
        });
        // The domain comes from f32 settings, so its extent may lie a few f32 ulps past a
        // whole number of cells (0.44 m over 2 cm cells: 22.000 000 5 cells); a last cell
        // that would stick out by all but 1e-4 Δx is not added (the grid then falls short of
        // `domain_max` by less than 1e-4 Δx).
        let dx = k as f64 * h;
        let grid = AirGrid::new(domain_min, domain_max - 1e-4 * dx, h, k, faces);
        if grid.dims.max_element() > MAX_AIR_CELLS_PER_AXIS {
            return Err(invalid(
                if air.cell_size.is_some() {
                    "air.cell_size"
                } else {
                    "air.cells"
                },
                format!(
                    "the air grid would have {}×{}×{} cells, more than the \
                     {MAX_AIR_CELLS_PER_AXIS} per axis sphlux allows",
                    grid.dims.x, grid.dims.y, grid.dims.z
                ),
            ));
        }
        let temperature = air.temperature as f64;
        let rh = air.relative_humidity as f64;
        let (params, inlets) = Self::live_params(settings);
        let ambient_vapour = params.ambient_vapour;
        let heat_capacity = air.heat_capacity as f64;
        let heat_conductivity = air.heat_conductivity as f64;
        let solid = solid_cells(&grid, &settings.boundaries, spacing, h);
        let mut fields = AirFields::uniform(&grid, temperature, ambient_vapour);
        for (c, s) in solid.iter().enumerate() {
            if *s {
                fields.kind[c] = CellKind::Solid;
            }
        }
        let mut inlet_cells = Vec::with_capacity(inlets.len());
        for (i, inlet) in inlets.iter().enumerate() {
            let path = format!("air.inlets.{i}.shape");
            let mut held = 0;
            let mut cells = Vec::new();
            for c in 0..grid.cell_count() {
                let (a, b, d) = grid.cell_coords(c);
                if !inlet.shape.contains(grid.cell_centre(a, b, d), grid.dx) {
                    continue;
                }
                held += 1;
                if fields.kind[c] == CellKind::Air {
                    fields.kind[c] = CellKind::Inlet;
                    fields.temperature[c] = inlet.temperature;
                    fields.vapour[c] = inlet.vapour;
                    fields.cell_velocity[c] = inlet.velocity.to_array();
                    cells.push(c);
                }
            }
            if held == 0 {
                return Err(invalid(
                    &path,
                    format!(
                        "holds no cell centre of the air grid ({} to {} m, cells of {:.4} m): \
                         move it into the domain or make it larger",
                        fmt_vec(grid.origin),
                        fmt_vec(grid.max_corner()),
                        grid.dx
                    ),
                ));
            }
            if cells.is_empty() {
                return Err(invalid(
                    &path,
                    "lies in solid cells only (a rigid body, or outside the closed container) \
                     or inside earlier inlets: it blows no air",
                ));
            }
            inlet_cells.push(cells);
        }
        Ok(AirSetup {
            grid,
            params,
            inlets,
            fields,
            solid,
            inlet_cells,
            heat_capacity,
            heat_conductivity,
            relative_humidity: rh,
        })
    }

    /// What a live edit rewrites (`Runtime::sync`): the step's constants and the inlets, from
    /// the settings alone (no grid, no boundary sampling: those changes restart the run,
    /// `AirSettings::needs_restart`).
    pub fn live_params(settings: &Settings) -> (AirParams, Vec<AirInlet>) {
        let air = &settings.air;
        let sim = &settings.simulation;
        let temperature = air.temperature as f64;
        let rh = air.relative_humidity as f64;
        let ambient_vapour = humidity::vapour_density(rh, temperature);
        let gravity = v3(sim.gravity);
        let density = air.density as f64;
        let heat_capacity = air.heat_capacity as f64;
        let heat_conductivity = air.heat_conductivity as f64;
        let params = AirParams {
            gravity: gravity.to_array(),
            ambient_temperature: temperature,
            alpha: air.buoyancy.alpha as f64,
            // Boussinesq: a parcel ΔT warmer is ΔT / T_amb lighter (ideal gas at constant p).
            beta: air.buoyancy.beta.map_or_else(
                || gravity.length() / (temperature + humidity::KELVIN),
                |b| b as f64,
            ),
            ambient_vapour,
            vorticity: air.vorticity as f64,
            heat_diffusivity: air.heat_diffusivity.map_or_else(
                || heat_conductivity / (density * heat_capacity),
                |a| a as f64,
            ),
            vapour_diffusivity: air.vapour_diffusivity as f64,
            density,
            pressure_tolerance: air.pressure.tolerance as f64,
            pressure_max_iterations: air.pressure.max_iterations,
        };
        let inlets: Vec<AirInlet> = air
            .inlets
            .iter()
            .map(|s| {
                let t = s.temperature.unwrap_or(air.temperature) as f64;
                let rh = s.relative_humidity.unwrap_or(air.relative_humidity) as f64;
                AirInlet {
                    shape: match s.shape {
                        InletShapeSettings::Box { min, max } => InletShape::Box {
                            min: v3(min),
                            max: v3(max),
                        },
                        InletShapeSettings::Disc {
                            center,
                            normal,
                            radius,
                        } => InletShape::Disc {
                            centre: v3(center),
                            normal: v3(normal).normalize_or_zero(),
                            radius: radius as f64,
                        },
                    },
                    velocity: v3(s.velocity),
                    temperature: t,
                    vapour: humidity::vapour_density(rh, t),
                }
            })
            .collect();
        (params, inlets)
    }

    /// A one-line summary for logs: dims, Δx, k, faces, inlets, the initial air.
    pub fn describe(&self) -> String {
        let g = &self.grid;
        let solid = self.solid.iter().filter(|s| **s).count();
        format!(
            "air: {}×{}×{} cells of {:.4} m (k = {} h) from {}, faces {}, {} inlet{}, \
             {} solid cells, T {} °C, RH {:.0} % (ρ_c {:.2} g/m³)",
            g.dims.x,
            g.dims.y,
            g.dims.z,
            g.dx,
            g.k,
            fmt_vec(g.origin),
            faces_summary(&g.faces),
            self.inlets.len(),
            if self.inlets.len() == 1 { "" } else { "s" },
            solid,
            self.params.ambient_temperature,
            100.0 * self.relative_humidity,
            1e3 * self.params.ambient_vapour,
        )
    }

    /// The number of air cells at the start (neither solid nor inlet).
    pub fn air_cell_count(&self) -> usize {
        self.fields.kind.iter().filter(|k| k.is_air()).count()
    }
}

fn fmt_vec(v: DVec3) -> String {
    format!("({:.3}, {:.3}, {:.3})", v.x, v.y, v.z)
}

/// "closed", "open" or "closed, open max_y" (the faces that differ from the majority named).
fn faces_summary(faces: &[FaceBoundary; 6]) -> String {
    let open: Vec<&str> = DomainFace::ALL
        .iter()
        .filter(|f| faces[**f as usize] == FaceBoundary::Open)
        .map(|f| face_name(*f))
        .collect();
    match open.len() {
        0 => "closed".into(),
        6 => "open".into(),
        n if n <= 3 => format!("closed, open {}", open.join(" ")),
        _ => {
            let closed: Vec<&str> = DomainFace::ALL
                .iter()
                .filter(|f| faces[**f as usize] == FaceBoundary::Closed)
                .map(|f| face_name(*f))
                .collect();
            format!("open, closed {}", closed.join(" "))
        }
    }
}

/// The settings' name of a domain face (`min_x` …).
pub fn face_name(f: DomainFace) -> &'static str {
    crate::settings::FACE_NAMES[f as usize]
}
