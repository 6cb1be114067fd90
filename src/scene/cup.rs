//! The geometry of a cup boundary (`Boundary::Cup`, the glass of Fig. 4.8): inside tests, depth
//! below the surface and the boundary particles' lattice.

use glam::{DVec3, Vec3};

/// A cup's solid in f64 (`Boundary::Cup`): the side wall R ≤ r ≤ R + W, y0 ≤ y ≤ y1 and the
/// bottom r ≤ R, y0 ≤ y ≤ floor, with r the distance from the +y axis through `bottom`,
/// floor = bottom.y, y0 = floor − W, y1 = floor + H.
#[derive(Clone, Copy, Debug)]
pub struct CupShape {
    pub bottom: DVec3,
    pub radius: f64,
    pub height: f64,
    pub wall: f64,
}

impl CupShape {
    pub fn new(bottom: [f32; 3], radius: f32, height: f32, wall: f32) -> Self {
        Self {
            bottom: Vec3::from(bottom).as_dvec3(),
            radius: radius as f64,
            height: height as f64,
            wall: wall as f64,
        }
    }

    /// (r, y) of a point: distance from the axis and height.
    fn radial(&self, p: DVec3) -> (f64, f64) {
        let d = p - self.bottom;
        (d.x.hypot(d.z), p.y)
    }

    /// True inside the solid (wall or bottom, surfaces included).
    pub fn contains(&self, p: DVec3) -> bool {
        let (r, y) = self.radial(p);
        let (floor, y0, y1) = self.heights();
        y >= y0 && y <= y1 && r <= self.radius + self.wall && (r >= self.radius || y <= floor)
    }

    /// (floor, y0, y1): the inner bottom, the outer bottom and the rim.
    pub fn heights(&self) -> (f64, f64, f64) {
        let floor = self.bottom.y;
        (floor, floor - self.wall, floor + self.height)
    }

    /// Distance of a point of the solid to its surface (to the cavity or the outside).
    pub fn depth(&self, p: DVec3) -> f64 {
        let (r, y) = self.radial(p);
        let (floor, y0, y1) = self.heights();
        let to_cavity = (r - self.radius).max(0.0).hypot((floor - y).max(0.0));
        let to_outside = (self.radius + self.wall - r).min(y - y0).min(y1 - y);
        to_cavity.min(to_outside)
    }

    /// Calls `f` with every point of the cup's lattice, one per s³ of the solid: rings of
    /// spacing ≈ s on cylindrical shells through the side wall (rows from the outer bottom to
    /// the rim) and on discs through the bottom (r < R), with the shells, rows and rings spread
    /// evenly over the wall's thickness, height and radius.
    pub fn lattice(&self, s: f64, mut f: impl FnMut(DVec3)) {
        let (_, y0, y1) = self.heights();
        let (c, big_r, w) = (self.bottom, self.radius, self.wall);
        let shells = (w / s).round().max(1.0) as usize;
        let dr = w / shells as f64;
        let rows = ((y1 - y0) / s).round().max(1.0) as usize;
        let dy = (y1 - y0) / rows as f64;
        let ring = |r: f64, stagger: f64, f: &mut dyn FnMut(DVec3), y: f64| {
            let count = (std::f64::consts::TAU * r / s).round().max(1.0) as usize;
            for i in 0..count {
                let a = std::f64::consts::TAU * (i as f64 + stagger) / count as f64;
                f(DVec3::new(c.x + r * a.cos(), y, c.z + r * a.sin()));
            }
        };
        for k in 0..shells {
            let r = big_r + (k as f64 + 0.5) * dr;
            for j in 0..rows {
                let stagger = 0.5 * ((j + k) % 2) as f64;
                ring(r, stagger, &mut f, y0 + (j as f64 + 0.5) * dy);
            }
        }
        let discs = shells;
        let rings = (big_r / s).round().max(1.0) as usize;
        let dq = big_r / rings as f64;
        for l in 0..discs {
            let y = c.y - (l as f64 + 0.5) * dr;
            for q in 0..rings {
                let stagger = 0.5 * ((l + q) % 2) as f64;
                ring((q as f64 + 0.5) * dq, stagger, &mut f, y);
            }
        }
    }
}
