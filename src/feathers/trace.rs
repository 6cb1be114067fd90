//! Streamlines by classic RK4 with a fixed step and duration (dissertation Sec. 6.4): the CPU
//! reference of the GPU tracer. A line ends where it leaves the fluid or stagnates.

use glam::DVec3;

use super::decompose::{decompose, Decomposed, FluxKind};
use super::flux::ParticleFluid;

/// One traced point: position and the decomposed flux there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StreamPoint {
    pub position: DVec3,
    pub concentration: f64,
    pub velocity: DVec3,
}

/// Why a line stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StreamEnd {
    /// The full duration was traced.
    Duration,
    /// A stage of the step left the fluid.
    LeftFluid,
    /// The speed fell below the stagnation threshold.
    Stagnated,
}

/// Tracing parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceSettings {
    /// Time step (s) and total duration (s).
    pub step: f64,
    pub duration: f64,
    /// v_d^max of the diffusive decompositions (m/s).
    pub max_diffusive_speed: f64,
    /// Speeds below this stop the line (m/s).
    pub stagnation_speed: f64,
}

/// Traces a line from `seed` through `field` (any velocity field that may be undefined
/// outside its domain) with classic RK4.
pub fn trace_field(
    field: impl Fn(DVec3) -> Option<Decomposed>,
    seed: DVec3,
    s: &TraceSettings,
) -> (Vec<StreamPoint>, StreamEnd) {
    let mut points = Vec::new();
    let Some(mut here) = field(seed) else {
        return (points, StreamEnd::LeftFluid);
    };
    let mut x = seed;
    let steps = (s.duration / s.step).round() as usize;
    for _ in 0..steps {
        points.push(StreamPoint {
            position: x,
            concentration: here.concentration,
            velocity: here.velocity,
        });
        if here.velocity.length() < s.stagnation_speed {
            return (points, StreamEnd::Stagnated);
        }
        let dt = s.step;
        let k1 = here.velocity;
        let Some(k2) = field(x + 0.5 * dt * k1) else {
            return (points, StreamEnd::LeftFluid);
        };
        let Some(k3) = field(x + 0.5 * dt * k2.velocity) else {
            return (points, StreamEnd::LeftFluid);
        };
        let Some(k4) = field(x + dt * k3.velocity) else {
            return (points, StreamEnd::LeftFluid);
        };
        let next = x + dt / 6.0 * (k1 + 2.0 * k2.velocity + 2.0 * k3.velocity + k4.velocity);
        let Some(at_next) = field(next) else {
            return (points, StreamEnd::LeftFluid);
        };
        x = next;
        here = at_next;
    }
    points.push(StreamPoint {
        position: x,
        concentration: here.concentration,
        velocity: here.velocity,
    });
    (points, StreamEnd::Duration)
}

/// Traces the flux `kind` of the particle fluid from `seed`.
pub fn trace(
    fluid: &ParticleFluid,
    kind: FluxKind,
    seed: DVec3,
    s: &TraceSettings,
) -> (Vec<StreamPoint>, StreamEnd) {
    trace_field(
        |x| {
            fluid
                .sample(x)
                .map(|f| decompose(kind, &f, s.max_diffusive_speed))
        },
        seed,
        s,
    )
}

/// Speeds below this end a line (m/s): it would not move a visible distance.
pub const STAGNATION_SPEED: f64 = 1e-4;

impl TraceSettings {
    /// The tracing parameters of `feathers.*`.
    pub fn of(f: &crate::settings::FeatherSettings) -> Self {
        Self {
            step: f.step as f64,
            duration: f.duration as f64,
            max_diffusive_speed: f.max_diffusive_speed as f64,
            stagnation_speed: STAGNATION_SPEED,
        }
    }
}

/// The seed plane's centre and its two in-plane axes scaled by width and height; the first
/// axis is as horizontal as the normal allows.
pub fn seed_axes(plane: &crate::settings::SeedPlane) -> (DVec3, DVec3, DVec3) {
    let n = DVec3::from(plane.normal.map(|c| c as f64)).normalize();
    let helper = if n.y.abs() < 0.9 { DVec3::Y } else { DVec3::X };
    let u = helper.cross(n).normalize();
    let v = n.cross(u);
    let [w, h] = plane.size.map(|s| s as f64);
    (DVec3::from(plane.center.map(|c| c as f64)), u * w, v * h)
}

/// The seed points of a planar grid (`feathers.seeds`): `resolution` points at the centres of
/// a regular subdivision of the `size` rectangle around `center`, perpendicular to `normal`.
pub fn seed_points(plane: &crate::settings::SeedPlane) -> Vec<DVec3> {
    let (c, u, v) = seed_axes(plane);
    let [nx, ny] = plane.resolution;
    let mut seeds = Vec::with_capacity((nx * ny) as usize);
    for j in 0..ny {
        for i in 0..nx {
            let a = (i as f64 + 0.5) / nx as f64 - 0.5;
            let b = (j as f64 + 0.5) / ny as f64 - 0.5;
            seeds.push(c + a * u + b * v);
        }
    }
    seeds
}

/// A stream line of the air from `seed` (RK4 through [`super::flux::AirFlux`]): the CPU reference of the
/// GPU air tracer (shaders/air_render_feathers.wgsl).
pub fn trace_air(
    air: &super::flux::AirFlux<'_>,
    seed: DVec3,
    s: &TraceSettings,
) -> (Vec<StreamPoint>, StreamEnd) {
    trace_field(
        |x| {
            air.sample(x).map(|f| Decomposed {
                concentration: f.concentration,
                velocity: f.velocity,
            })
        },
        seed,
        s,
    )
}
