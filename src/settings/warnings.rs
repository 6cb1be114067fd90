//! Set-ups that are valid but probably not what was meant, found from the settings alone
//! (geometry and times, no sampling).

use glam::Vec3;

use super::{Boundary, Settings, Shape, Warning};

/// An axis-aligned box.
#[derive(Clone, Copy, Debug)]
struct Aabb {
    min: Vec3,
    max: Vec3,
}

impl Aabb {
    fn new(min: [f32; 3], max: [f32; 3]) -> Self {
        Self {
            min: Vec3::from(min),
            max: Vec3::from(max),
        }
    }
    fn around(center: [f32; 3], radius: f32) -> Self {
        let c = Vec3::from(center);
        Self {
            min: c - radius,
            max: c + radius,
        }
    }
    fn contains(&self, other: &Aabb) -> bool {
        other.min.cmpge(self.min).all() && other.max.cmple(self.max).all()
    }
    fn overlaps(&self, other: &Aabb) -> bool {
        other.min.cmplt(self.max).all() && other.max.cmpgt(self.min).all()
    }
    fn size(&self) -> Vec3 {
        self.max - self.min
    }
}

/// A solid region: what the sampler fills (fluid) or keeps free (obstacles).
#[derive(Clone, Copy, Debug)]
enum Region {
    Box(Aabb),
    Sphere { center: Vec3, radius: f32 },
}

impl Region {
    fn of_shape(shape: &Shape) -> Self {
        match shape {
            Shape::Box { min, max } => Region::Box(Aabb::new(*min, *max)),
            Shape::Sphere { center, radius } => Region::Sphere {
                center: Vec3::from(*center),
                radius: *radius,
            },
        }
    }
    fn bounds(&self) -> Aabb {
        match *self {
            Region::Box(b) => b,
            Region::Sphere { center, radius } => Aabb::around(center.into(), radius),
        }
    }
    /// Whether `self` lies entirely inside `outer`.
    fn inside(&self, outer: &Region) -> bool {
        match (*self, *outer) {
            (_, Region::Box(b)) => b.contains(&self.bounds()),
            (
                Region::Sphere { center, radius },
                Region::Sphere {
                    center: c,
                    radius: r,
                },
            ) => center.distance(c) + radius <= r,
            (Region::Box(b), Region::Sphere { center, radius }) => {
                // The farthest corner of the box from the sphere's centre.
                let far = (b.min - center).abs().max((b.max - center).abs());
                far.length() <= radius
            }
        }
    }
    /// Whether `self` and `other` share some volume.
    fn overlaps(&self, other: &Region) -> bool {
        match (*self, *other) {
            (Region::Box(a), Region::Box(b)) => a.overlaps(&b),
            (Region::Sphere { center, radius }, Region::Box(b))
            | (Region::Box(b), Region::Sphere { center, radius }) => {
                center.clamp(b.min, b.max).distance(center) < radius
            }
            (
                Region::Sphere { center, radius },
                Region::Sphere {
                    center: c,
                    radius: r,
                },
            ) => center.distance(c) < radius + r,
        }
    }
}

impl Settings {
    /// Set-ups that are valid but probably not what was meant, each naming the setting to look
    /// at: fluid blocks outside every container or inside an obstacle, blocks too thin to hold a
    /// particle, blocks that overlap (the first one keeps the overlap), a minimum time step
    /// longer than a frame, CFL numbers above 1, a camera file that hides an inline camera, a
    /// colour range of width 0, the air's (`AirSettings::warnings`).
    /// Assumes `validate` passed.
    pub fn warnings(&self) -> Vec<Warning> {
        let mut out = Vec::new();
        self.fluid_block_warnings(&mut out);
        self.time_warnings(&mut out);
        self.air.warnings(self, &mut out);
        self.phase.warnings(self, &mut out);
        if !self.air.enabled {
            if self.feathers.enabled && self.feathers.flux == super::FluxKind::Air {
                out.push(Warning::new(
                    "feathers.flux",
                    "is \"air\" but air.enabled is false: there is no air to follow, so no \
                     feathers are drawn",
                ));
            }
            if self.render.air.quantity != super::AirQuantity::None {
                out.push(Warning::new(
                    "render.air.quantity",
                    "is set but air.enabled is false: the air is not drawn",
                ));
            }
        }
        if self.camera.file.is_some()
            && (self.camera.orbit.is_some() || !self.camera.keyframes.is_empty())
        {
            out.push(Warning::new(
                "camera.file",
                "is set, so the inline camera.orbit / camera.keyframes are ignored",
            ));
        }
        let [low, high] = self.render.range;
        if low == high && low != 0.0 {
            out.push(Warning::new(
                "render.range",
                format!(
                    "low and high are both {low}: every value maps to one end of the colour map \
                     ([0, 0] means: the range of the initial data)"
                ),
            ));
        }
        out
    }

    fn fluid_block_warnings(&self, out: &mut Vec<Warning>) {
        let spacing = self.simulation.particle_spacing;
        let containers: Vec<(usize, Region)> = self
            .boundaries
            .iter()
            .enumerate()
            .filter_map(|(i, b)| match b {
                Boundary::Container { min, max, .. } => {
                    Some((i, Region::Box(Aabb::new(*min, *max))))
                }
                _ => None,
            })
            .collect();
        let obstacles: Vec<(usize, Region)> = self
            .boundaries
            .iter()
            .enumerate()
            .filter_map(|(i, b)| match b {
                Boundary::Box { min, max, .. } => Some((i, Region::Box(Aabb::new(*min, *max)))),
                Boundary::Sphere { center, radius, .. } => Some((
                    i,
                    Region::Sphere {
                        center: Vec3::from(*center),
                        radius: *radius,
                    },
                )),
                // Fluid may fill a cup: its inside is not an obstacle.
                Boundary::Container { .. } | Boundary::Cup { .. } => None,
            })
            .collect();
        let blocks: Vec<Region> = self
            .fluids
            .iter()
            .map(|f| Region::of_shape(&f.shape))
            .collect();
        for (i, block) in blocks.iter().enumerate() {
            let shape = format!("fluids.{i}.shape");
            if !containers.is_empty() && !containers.iter().any(|(_, c)| block.inside(c)) {
                let list = containers
                    .iter()
                    .map(|(k, _)| format!("boundaries.{k}"))
                    .collect::<Vec<_>>()
                    .join(", ");
                let how = if containers.iter().any(|(_, c)| block.overlaps(c)) {
                    "lies partly outside every container"
                } else {
                    "lies outside every container"
                };
                out.push(Warning::new(
                    &shape,
                    format!(
                        "{how} ({list}): its particles there fall to the edge of the solver's \
                         domain and are clamped there every step"
                    ),
                ));
            }
            if let Some((k, _)) = obstacles.iter().find(|(_, o)| block.inside(o)) {
                out.push(Warning::new(
                    &shape,
                    format!(
                        "lies inside the obstacle boundaries.{k}: it samples no particles (points \
                         inside obstacles are left out)"
                    ),
                ));
            } else if let Some((k, _)) = obstacles.iter().find(|(_, o)| block.overlaps(o)) {
                out.push(Warning::new(
                    &shape,
                    format!(
                        "reaches into the obstacle boundaries.{k}: the part inside it samples no \
                         particles"
                    ),
                ));
            }
            let size = block.bounds().size();
            if size.min_element() < spacing {
                out.push(Warning::new(
                    &shape,
                    format!(
                        "is thinner ({:.3e} m) than simulation.particle_spacing ({spacing:.3e} m): \
                         it samples no particles",
                        size.min_element()
                    ),
                ));
            }
            if let Some(j) = blocks[..i].iter().position(|b| b.overlaps(block)) {
                out.push(Warning::new(
                    &shape,
                    format!(
                        "overlaps fluids.{j}: the overlap holds the particles of fluids.{j} only"
                    ),
                ));
            }
        }
    }

    fn time_warnings(&self, out: &mut Vec<Warning>) {
        let frame = 1.0 / self.output.fps;
        let min = self.simulation.time_step.min;
        if self.simulation.enabled && min > frame {
            out.push(Warning::new(
                "simulation.time_step.min",
                format!(
                    "{min} s is longer than one output frame (1 / output.fps = {frame:.4} s): \
                     every frame steps at least that long, so the simulation runs ahead of the \
                     frames' times"
                ),
            ));
        }
        // Eq. 2.13: a step moves a particle by at most λ·h; above 1 it may jump past its
        // neighbours within one step.
        let ts = &self.simulation.time_step;
        for (field, v) in [
            ("cfl_velocity", ts.cfl_velocity),
            ("cfl_acceleration", ts.cfl_acceleration),
        ] {
            if self.simulation.enabled && v > 1.0 {
                out.push(Warning::new(
                    format!("simulation.time_step.{field}"),
                    format!(
                        "{v} is above 1: a step may move a particle past its neighbours \
                         (Eq. 2.13), which usually blows the run up"
                    ),
                ));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::FluidBlock;

    fn block(min: [f32; 3], max: [f32; 3]) -> FluidBlock {
        FluidBlock {
            shape: Shape::Box { min, max },
            ..FluidBlock::default()
        }
    }

    fn container(min: [f32; 3], max: [f32; 3]) -> Boundary {
        Boundary::Container {
            min,
            max,
            open_top: true,
            temperature: None,
            heat_conductivity: 1.0,
            thermal: Default::default(),
            density: 2500.0,
            heat_capacity: 840.0,
            texture: None,
        }
    }

    /// A tank with one block of fluid inside it: no warnings.
    fn tank() -> Settings {
        Settings {
            fluids: vec![block([0.0; 3], [0.2, 0.2, 0.2])],
            boundaries: vec![container([0.0; 3], [0.5, 0.5, 0.5])],
            ..Settings::default()
        }
    }

    fn fields(s: &Settings) -> Vec<String> {
        assert_eq!(s.validate(), Ok(()));
        s.warnings().into_iter().map(|w| w.field).collect()
    }

    #[test]
    fn a_block_inside_its_tank_warns_of_nothing() {
        assert_eq!(fields(&tank()), Vec::<String>::new());
    }

    #[test]
    fn drawing_or_following_air_without_air_is_named() {
        let mut s = tank();
        s.feathers.enabled = true;
        s.feathers.flux = crate::settings::FluxKind::Air;
        s.render.air.quantity = crate::settings::AirQuantity::Speed;
        assert_eq!(fields(&s), ["feathers.flux", "render.air.quantity"]);
        // The particles' fluxes need no air.
        s.feathers.flux = crate::settings::FluxKind::Advective;
        s.render.air.quantity = crate::settings::AirQuantity::None;
        assert_eq!(fields(&s), Vec::<String>::new());
    }

    #[test]
    fn a_block_outside_every_container_is_named() {
        let mut s = tank();
        s.fluids.push(block([0.6, 0.0, 0.0], [0.8, 0.2, 0.2]));
        assert_eq!(fields(&s), ["fluids.1.shape"]);
        assert!(s.warnings()[0]
            .message
            .contains("lies outside every container (boundaries.0)"));
        // Partly outside.
        s.fluids[1] = block([0.4, 0.0, 0.0], [0.6, 0.2, 0.2]);
        assert!(s.warnings()[0].message.contains("partly outside"));
        // Inside a second container: fine.
        s.boundaries
            .push(container([0.35, 0.0, 0.0], [1.0, 0.5, 0.5]));
        assert_eq!(fields(&s), Vec::<String>::new());
        // Without any container the fluid is free (an orbit, a drop on a plate).
        s.boundaries.clear();
        assert_eq!(fields(&s), Vec::<String>::new());
    }

    #[test]
    fn a_sphere_block_is_inside_a_container_by_its_radius() {
        let mut s = tank();
        s.fluids[0].shape = Shape::Sphere {
            center: [0.25; 3],
            radius: 0.25,
        };
        assert_eq!(fields(&s), Vec::<String>::new());
        s.fluids[0].shape = Shape::Sphere {
            center: [0.25; 3],
            radius: 0.26,
        };
        assert_eq!(fields(&s), ["fluids.0.shape"]);
    }

    #[test]
    fn a_block_in_an_obstacle_is_named() {
        let mut s = tank();
        s.boundaries.push(Boundary::Sphere {
            center: [0.1; 3],
            radius: 0.5,
            temperature: None,
            heat_conductivity: 1.0,
            thermal: Default::default(),
            density: 2500.0,
            heat_capacity: 840.0,
            texture: None,
        });
        assert_eq!(fields(&s), ["fluids.0.shape"]);
        assert!(s.warnings()[0]
            .message
            .contains("inside the obstacle boundaries.1"));
        s.boundaries[1] = Boundary::Box {
            min: [0.15, 0.0, 0.0],
            max: [0.3, 0.1, 0.1],
            temperature: None,
            heat_conductivity: 1.0,
            thermal: Default::default(),
            density: 2500.0,
            heat_capacity: 840.0,
            texture: None,
        };
        assert!(s.warnings()[0]
            .message
            .contains("reaches into the obstacle boundaries.1"));
        // Touching is not overlapping.
        s.boundaries[1] = Boundary::Box {
            min: [0.2, 0.0, 0.0],
            max: [0.3, 0.1, 0.1],
            temperature: None,
            heat_conductivity: 1.0,
            thermal: Default::default(),
            density: 2500.0,
            heat_capacity: 840.0,
            texture: None,
        };
        assert_eq!(fields(&s), Vec::<String>::new());
    }

    #[test]
    fn a_block_thinner_than_the_spacing_is_named() {
        let mut s = tank();
        s.fluids[0] = block([0.0; 3], [0.2, 0.01, 0.2]);
        assert_eq!(fields(&s), ["fluids.0.shape"]);
        assert!(s.warnings()[0].message.contains("thinner"));
    }

    #[test]
    fn overlapping_blocks_are_named() {
        let mut s = tank();
        s.fluids.push(block([0.1; 3], [0.3; 3]));
        assert_eq!(fields(&s), ["fluids.1.shape"]);
        assert!(s.warnings()[0].message.contains("overlaps fluids.0"));
    }

    #[test]
    fn a_minimum_time_step_longer_than_a_frame_is_named() {
        let mut s = tank();
        s.simulation.time_step.min = 0.04;
        s.simulation.time_step.max = 0.04;
        assert_eq!(fields(&s), ["simulation.time_step.min"]);
        s.output.fps = 20.0;
        assert_eq!(fields(&s), Vec::<String>::new());
        // A still scene takes no steps.
        s.output.fps = 30.0;
        s.simulation.enabled = false;
        assert_eq!(fields(&s), Vec::<String>::new());
    }

    #[test]
    fn cfl_numbers_above_one_are_named() {
        let mut s = tank();
        s.simulation.time_step.cfl_velocity = 1.0;
        assert_eq!(fields(&s), Vec::<String>::new());
        s.simulation.time_step.cfl_velocity = 20.0;
        s.simulation.time_step.cfl_acceleration = 1.5;
        assert_eq!(
            fields(&s),
            [
                "simulation.time_step.cfl_velocity",
                "simulation.time_step.cfl_acceleration"
            ]
        );
    }

    #[test]
    fn a_camera_file_hiding_an_inline_camera_is_named() {
        let mut s = tank();
        s.camera.file = Some("flyby".into());
        assert_eq!(fields(&s), Vec::<String>::new());
        s.camera.orbit = Some(crate::camera::Orbit {
            center: [0.0; 3],
            radius: 1.0,
            elevation_deg: 20.0,
            turns: 1.0,
            duration: 4.0,
            start_deg: 0.0,
            fov_deg: 45.0,
        });
        assert_eq!(fields(&s), ["camera.file"]);
    }

    #[test]
    fn a_colour_range_of_width_zero_is_named() {
        let mut s = tank();
        s.render.range = [0.5, 0.5];
        assert_eq!(fields(&s), ["render.range"]);
        s.render.range = [0.0, 0.0];
        assert_eq!(fields(&s), Vec::<String>::new());
    }
}
