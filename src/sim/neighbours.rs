//! The CPU neighbour grid that the set-up (boundary volumes) and the CPU reference search with.

use glam::{DVec3, Vec3};

/// A uniform grid of cell size h over a point set, built by counting sort.
pub struct Grid {
    cell: f64,
    origin: DVec3,
    dims: [i64; 3],
    /// `start[c]..start[c + 1]` indexes `order` for cell c.
    start: Vec<u32>,
    order: Vec<u32>,
}

impl Grid {
    pub fn build(points: &[Vec3], cell: f64) -> Self {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for p in points {
            lo = lo.min(p.as_dvec3());
            hi = hi.max(p.as_dvec3());
        }
        if points.is_empty() {
            lo = DVec3::ZERO;
            hi = DVec3::ZERO;
        }
        let dims_v = ((hi - lo) / cell).floor() + 1.0;
        let dims = [dims_v.x as i64, dims_v.y as i64, dims_v.z as i64];
        let mut grid = Self {
            cell,
            origin: lo,
            dims,
            start: vec![0; (dims[0] * dims[1] * dims[2]) as usize + 1],
            order: vec![0; points.len()],
        };
        let keys: Vec<usize> = points
            .iter()
            .map(|p| grid.key(grid.coord(*p)).unwrap())
            .collect();
        for &k in &keys {
            grid.start[k + 1] += 1;
        }
        for c in 0..grid.start.len() - 1 {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        for (i, &k) in keys.iter().enumerate() {
            grid.order[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        grid
    }

    fn coord(&self, p: Vec3) -> [i64; 3] {
        let q = ((p.as_dvec3() - self.origin) / self.cell).floor();
        [q.x as i64, q.y as i64, q.z as i64]
    }

    fn key(&self, c: [i64; 3]) -> Option<usize> {
        if (0..3).any(|k| c[k] < 0 || c[k] >= self.dims[k]) {
            return None;
        }
        Some((c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])) as usize)
    }

    /// Calls `f` with every point in the 27 cells around `p` (a superset of its neighbours).
    pub fn for_neighbours(&self, p: Vec3, mut f: impl FnMut(usize)) {
        let c = self.coord(p);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(k) = self.key([c[0] + dx, c[1] + dy, c[2] + dz]) {
                        for &j in &self.order[self.start[k] as usize..self.start[k + 1] as usize] {
                            f(j as usize);
                        }
                    }
                }
            }
        }
    }
}
