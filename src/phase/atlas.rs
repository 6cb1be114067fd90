//! The texel atlas (dissertation Sec. 4.2.3; design note §2.4, §2.5, §2.9, A14, A34): the water
//! film on the textured rigid surfaces lives in texels of analytic charts ([`super::chart`]).
//! [`TexelAtlas::build`] lays the charts of every boundary with a `texture` table and computes
//! the static per-texel data the phase passes read:
//!
//! - position x_t (the texel centre mapped onto the surface), outward normal, exact area A_t;
//! - the maximum mass m^max_t = ρ_w A_t δ_max · mask(t) (δ_max = `film_thickness`; a texel of
//!   mask 0 holds no water at all);
//! - Poisson-disk particle seeds ([Bri07], radius r_P measured on the surface) one particle
//!   radius off the wall, and each texel's footprint: its nearest seed (a Voronoi cell);
//! - the static texel → rigid particle neighbourhood of Eq. 3.12 ([`TexelRigid`]).
//!
//! Charts per shape (normals away from the solid):
//! - box: its 6 faces;
//! - container: the inner faces (5 with an open top, normals into the interior) and the outer
//!   faces at the sampled outer surface, layers·s outside the walls (where the Glass condenses);
//! - sphere: the 6 faces of a cube-sphere;
//! - cup: the inner side, the outer side, the inner bottom, the outer bottom and the rim ring.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};

use super::chart::{Chart, ChartShape};
use crate::scene::inside_boundary;
use crate::settings::{Boundary, TextureSettings};
use crate::sim::setup::BoundaryParticles;

/// ρ_w, the density of the film's water in kg/m³ (m^max_t = ρ_w A_t δ_max).
pub const WATER_DENSITY: f64 = 1000.0;

/// Most texels an atlas may hold (a texel size far too small for its boundaries would exhaust
/// memory: every texel keeps about a dozen words on the GPU).
pub const MAX_TEXELS: u64 = 1 << 24;

/// Texels per particle spacing when `texel_size` is 0 (the thesis: 1024² texels on a mirror of
/// ~168² rigid particles, design note §2.5).
pub const TEXELS_PER_SPACING: f64 = 6.0;

/// Candidates per active seed in Bridson's algorithm ([Bri07]: k = 30).
const BRIDSON_CANDIDATES: usize = 30;

/// Two seeds or a seed and a texel belong to the same side of a surface when their normals make
/// an angle below 120°: a thin wall's two sides (opposite normals) never share a footprint nor
/// push each other's seeds away, the faces meeting at an edge do.
const SAME_SIDE_COS: f64 = -0.5;

/// A settings problem found while building the atlas, at `path` (`boundaries.0.texture.mask`).
#[derive(Clone, Debug, PartialEq)]
pub struct AtlasError {
    pub path: String,
    pub message: String,
}

impl std::fmt::Display for AtlasError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

impl std::error::Error for AtlasError {}

/// A particle seed on a textured surface (design note §2.9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seed {
    /// The point on the surface.
    pub surface: DVec3,
    /// Where an emitted particle appears: surface + (s/2)·normal, one particle radius off.
    pub position: DVec3,
    /// The surface's outward normal there.
    pub normal: DVec3,
    pub boundary: u32,
    pub chart: u32,
}

/// The texel → rigid particle neighbourhood of Eq. 3.12 (design note §2.4), in CSR form:
/// texel t's neighbours are `particle[start[t]..start[t + 1]]` with weights V_k W(x_t − x_k, h)
/// (poly6, as the boundary volumes), the rigid particles k of the texel's own boundary within
/// h, in ascending particle order. Built for the boundaries of dynamic temperature only (a
/// fixed wall's texels take its thermostat temperature), so other texels have no entries.
/// Particle indices are set-up indices (`SolverSetup::boundary`); [`TexelRigid::remapped`]
/// turns them into the GPU's cell-sorted order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TexelRigid {
    pub start: Vec<u32>,
    pub particle: Vec<u32>,
    pub weight: Vec<f64>,
}

impl TexelRigid {
    /// The neighbourhood with particle indices mapped through `sorted_of`, the sorted position
    /// of every set-up index (the inverse of `SortedBoundary::order`).
    pub fn remapped(&self, sorted_of: &[u32]) -> Self {
        Self {
            start: self.start.clone(),
            particle: self
                .particle
                .iter()
                .map(|&k| sorted_of[k as usize])
                .collect(),
            weight: self.weight.clone(),
        }
    }
}

/// How a boundary gives its texels a temperature (the texel temperature pass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryTemperature {
    /// °C: the thermostat's (fixed), or what a texel without rigid neighbours takes (dynamic:
    /// the initial temperature).
    pub value: f64,
    /// The texels gather the rigid particles' T_k (Eq. 3.12).
    pub dynamic: bool,
}

/// The texel atlas of a scene: charts and per-texel arrays (index t = `charts[c].offset + j·nu
/// + i`), per-seed arrays, and the texel → rigid neighbourhood. See the module documentation.
#[derive(Clone, Debug, Default)]
pub struct TexelAtlas {
    pub charts: Vec<Chart>,
    /// x_t: the texel centre on the surface [m].
    pub positions: Vec<DVec3>,
    /// The unit normal at x_t, away from the solid.
    pub normals: Vec<DVec3>,
    /// A_t, exact [m²].
    pub areas: Vec<f64>,
    /// m^max_t = ρ_w A_t δ_max · mask [kg].
    pub max_masses: Vec<f64>,
    /// The boundary of each texel.
    pub boundaries: Vec<u32>,
    /// The chart of each texel (index into `charts`).
    pub texel_charts: Vec<u32>,
    /// The footprint of each texel: the index of its nearest seed (same boundary and side).
    pub footprints: Vec<u32>,
    pub seeds: Vec<Seed>,
    /// r_P of each boundary (0 for untextured ones).
    pub seed_radii: Vec<f64>,
    pub rigid: TexelRigid,
}

impl TexelAtlas {
    /// The atlas of `boundaries` at particle spacing `spacing` and support radius `h`: the
    /// charts of every boundary with a `texture` table, their texels, seeds and footprints, and
    /// the texel → rigid neighbourhood over `rigid` (the set-up's boundary particles, sampled
    /// from the same boundaries). Mask files are read relative to `scene_dir` (the scene file's
    /// folder; None = the working directory), or else from the embedded masks of that path
    /// ([`crate::assets::MASKS`], for the built-in scenes). Errors name the settings key (a missing or
    /// unreadable mask, an atlas of more than [`MAX_TEXELS`] texels).
    pub fn build(
        boundaries: &[Boundary],
        spacing: f64,
        h: f64,
        scene_dir: Option<&Path>,
        rigid: &BoundaryParticles,
    ) -> Result<Self, AtlasError> {
        let layers = (h / spacing).ceil().max(1.0) as usize;
        let mut atlas = TexelAtlas {
            seed_radii: vec![0.0; boundaries.len()],
            ..Default::default()
        };
        let mut total = 0u64;
        for (b, boundary) in boundaries.iter().enumerate() {
            let Some(texture) = boundary.texture() else {
                continue;
            };
            let path = format!("boundaries.{b}.texture");
            let texel = texel_size(texture, spacing);
            let shapes = chart_shapes(boundary, spacing, layers);
            let count: u64 = shapes
                .iter()
                .map(|(shape, _)| {
                    let (nu, nv) = resolution(shape, texel);
                    nu as u64 * nv as u64
                })
                .sum();
            total += count;
            if total > MAX_TEXELS {
                return Err(AtlasError {
                    path: format!("{path}.texel_size"),
                    message: format!(
                        "the texel atlas would hold {total} texels (at most {MAX_TEXELS}): \
                         choose a larger texel size than {texel} m"
                    ),
                });
            }
            let mask = match &texture.mask {
                Some(file) => Some(Mask::find(scene_dir, file, &path)?),
                None => None,
            };
            let mask_normal = texture
                .mask_normal
                .map(|n| Vec3::from(n).as_dvec3().normalize());
            let first_chart = atlas.charts.len();
            for (shape, outward) in shapes {
                let (nu, nv) = resolution(&shape, texel);
                let chart = Chart {
                    shape,
                    nu,
                    nv,
                    offset: atlas.positions.len() as u32,
                    boundary: b as u32,
                    outward,
                };
                // The mask lies on the charts facing `mask_normal` (all without one).
                let masked = mask.as_ref().filter(|_| {
                    mask_normal.is_none_or(|n| chart.normal(0.5, 0.5).dot(n) > 1.0 - 1e-6)
                });
                atlas.add_texels(&chart, texture, masked);
                atlas.charts.push(chart);
            }
            let radius = if texture.seed_radius > 0.0 {
                texture.seed_radius as f64
            } else {
                spacing
            };
            atlas.seed_radii[b] = radius;
            atlas.seed_boundary(b as u32, first_chart, radius, spacing);
        }
        atlas.clear_covered_texels(boundaries, spacing);
        atlas.rigid = texel_rigid(&atlas, boundaries, h, rigid)?;
        Ok(atlas)
    }

    /// Texels pressed against another body hold no film (m^max_t = 0): those where a particle
    /// half a spacing off the surface would lie in that body's solid (the mirror's underside on
    /// the counter), and the footprints of seeds that lie in one. Such a seed then never emits:
    /// a particle emitted inside the counter blew `mirror_condensation` up once the underside
    /// could condense.
    fn clear_covered_texels(&mut self, boundaries: &[Boundary], spacing: f64) {
        let covered = |own: u32, p: DVec3| {
            boundaries
                .iter()
                .enumerate()
                .any(|(b, other)| b != own as usize && inside_boundary(other, p.as_vec3()))
        };
        let blocked: Vec<bool> = self
            .seeds
            .iter()
            .map(|s| covered(s.boundary, s.position))
            .collect();
        for t in 0..self.positions.len() {
            let off = self.positions[t] + 0.5 * spacing * self.normals[t];
            let seed_blocked = self.footprints.get(t).is_some_and(|&s| blocked[s as usize]);
            if seed_blocked || covered(self.boundaries[t], off) {
                self.max_masses[t] = 0.0;
            }
        }
    }

    pub fn texel_count(&self) -> usize {
        self.positions.len()
    }

    /// Appends the texels of `chart` (its offset is the current texel count).
    fn add_texels(&mut self, chart: &Chart, texture: &TextureSettings, mask: Option<&Mask>) {
        let chart_index = self.charts.len() as u32;
        let delta = texture.film_thickness as f64;
        for j in 0..chart.nv {
            for i in 0..chart.nu {
                let (u, v) = chart.texel_centre(i, j);
                let area = chart.texel_area(i, j);
                let factor = mask.map_or(1.0, |m| m.at(u, v));
                self.positions.push(chart.point(u, v));
                self.normals.push(chart.normal(u, v));
                self.areas.push(area);
                // m^max_t = ρ_w A_t δ_max · mask (design note §2.5, A34).
                self.max_masses.push(WATER_DENSITY * area * delta * factor);
                self.boundaries.push(chart.boundary);
                self.texel_charts.push(chart_index);
            }
        }
    }

    /// Poisson-disk seeds on the charts `first_chart..` of boundary `b` (Bridson per chart,
    /// then a seed at every texel centre still farther than r_P from the seeds of its side, so
    /// that the set is maximal on the texel centres) and the footprints of their texels.
    fn seed_boundary(&mut self, b: u32, first_chart: usize, radius: f64, spacing: f64) {
        let mut grid = SeedGrid::new(radius);
        let first_seed = self.seeds.len();
        for c in first_chart..self.charts.len() {
            let chart = self.charts[c];
            let mut rng = SplitMix64::new(0x5EED_0000_0000_0000 ^ ((b as u64) << 32) ^ c as u64);
            let add = |atlas: &mut Self, grid: &mut SeedGrid, surface: DVec3, normal| {
                grid.insert(surface, atlas.seeds.len() as u32);
                atlas.seeds.push(Seed {
                    surface,
                    position: surface + 0.5 * spacing * normal,
                    normal,
                    boundary: b,
                    chart: c as u32,
                });
            };
            let fits = |atlas: &Self, grid: &SeedGrid, x: DVec3, n: DVec3| {
                grid.nearest(&atlas.seeds, x, n)
                    .is_none_or(|(_, d)| d >= radius)
            };
            // Bridson [Bri07] in the chart's parameters, distances measured in 3-D.
            let start = (0.5, 0.5);
            let (x, n) = (
                chart.point(start.0, start.1),
                chart.normal(start.0, start.1),
            );
            let mut active: Vec<(f64, f64)> = Vec::new();
            if fits(self, &grid, x, n) {
                add(self, &mut grid, x, n);
                active.push(start);
            }
            while !active.is_empty() {
                let k = (rng.next_f64() * active.len() as f64) as usize % active.len();
                let (u, v) = active[k];
                let (xu, xv) = tangents(&chart, u, v);
                let mut placed = false;
                for _ in 0..BRIDSON_CANDIDATES {
                    let d = radius * (1.0 + rng.next_f64());
                    let a = std::f64::consts::TAU * rng.next_f64();
                    let Some((cu, cv)) = wrap(&chart, u + d * a.cos() / xu, v + d * a.sin() / xv)
                    else {
                        continue;
                    };
                    let (x, n) = (chart.point(cu, cv), chart.normal(cu, cv));
                    if fits(self, &grid, x, n) {
                        add(self, &mut grid, x, n);
                        active.push((cu, cv));
                        placed = true;
                        break;
                    }
                }
                if !placed {
                    active.swap_remove(k);
                }
            }
            // Fill the gaps Bridson left (chart borders, distorted metrics).
            for t in chart.offset..chart.offset + chart.texel_count() {
                let (x, n) = (self.positions[t as usize], self.normals[t as usize]);
                if fits(self, &grid, x, n) {
                    add(self, &mut grid, x, n);
                }
            }
        }
        debug_assert!(self.seeds.len() > first_seed);
        let (lo, hi) = (
            self.charts[first_chart].offset as usize,
            self.positions.len(),
        );
        self.footprints.resize(hi, 0);
        for t in lo..hi {
            // Every texel centre lies within r_P of a seed of its side (the fill above).
            let (s, _) = grid
                .nearest(&self.seeds, self.positions[t], self.normals[t])
                .expect("a seed within r_P of every texel");
            self.footprints[t] = s;
        }
    }

    /// Σ m^max_t over the texels of each seed's footprint [kg].
    pub fn footprint_max_masses(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.seeds.len()];
        for (t, &s) in self.footprints.iter().enumerate() {
            out[s as usize] += self.max_masses[t];
        }
        out
    }

    /// The most water any footprint can hold [kg]: Σ m^max_t over the fullest footprint (0
    /// without texels). Particles emerge from a footprint holding ≥ w_emit m0 (design note §2.9,
    /// A14).
    pub fn max_footprint_mass(&self) -> f64 {
        self.footprint_max_masses().into_iter().fold(0.0, f64::max)
    }

    /// One warning per textured boundary none of whose footprints can ever hold
    /// `threshold` kg (w_emit m0: the emission threshold), so that it never emits a particle
    /// (design note A14).
    pub fn emission_warnings(&self, threshold: f64) -> Vec<String> {
        let masses = self.footprint_max_masses();
        let mut best: Vec<Option<f64>> = vec![None; self.seed_radii.len()];
        for (seed, m) in self.seeds.iter().zip(masses) {
            let b = &mut best[seed.boundary as usize];
            *b = Some(b.map_or(m, |x: f64| x.max(m)));
        }
        best.iter()
            .enumerate()
            .filter_map(|(b, m)| {
                let m = (*m)?;
                (m < threshold).then(|| {
                    format!(
                        "boundaries.{b}.texture: a seed's footprint holds at most {m:.3e} kg of \
                         film, less than the {threshold:.3e} kg a particle needs to emerge: no \
                         particle will ever condense out (raise film_thickness or seed_radius)"
                    )
                })
            })
            .collect()
    }

    /// How each boundary gives its texels a temperature: dynamic solids gather their rigid
    /// particles' T_k; fixed walls hold their thermostat temperature, adiabatic ones
    /// `adiabatic` °C (they have none of their own).
    pub fn boundary_temperatures(
        boundaries: &[Boundary],
        adiabatic: f64,
    ) -> Vec<BoundaryTemperature> {
        boundaries
            .iter()
            .map(|b| {
                let th = b.thermal();
                BoundaryTemperature {
                    value: th.temperature.map_or(adiabatic, |t| t as f64),
                    dynamic: b.is_dynamic(),
                }
            })
            .collect()
    }

    /// T_t of every texel (Eq. 3.12, design note §2.4; the f64 twin of
    /// `shaders/phase_texel_temperature.wgsl`): T_t = Σ_k T_k V_k W / Σ_k V_k W over the
    /// texel's rigid neighbours for dynamic boundaries (`rigid_temperature` per set-up particle),
    /// the boundary's value for fixed ones and for texels without neighbours.
    pub fn texel_temperatures(
        &self,
        per_boundary: &[BoundaryTemperature],
        rigid_temperature: &[f64],
    ) -> Vec<f64> {
        (0..self.texel_count())
            .map(|t| {
                let bt = per_boundary[self.boundaries[t] as usize];
                let (a, b) = (
                    self.rigid.start[t] as usize,
                    self.rigid.start[t + 1] as usize,
                );
                if !bt.dynamic || a == b {
                    return bt.value;
                }
                let (mut num, mut den) = (0.0, 0.0);
                for e in a..b {
                    let w = self.rigid.weight[e];
                    num += w * rigid_temperature[self.rigid.particle[e] as usize];
                    den += w;
                }
                num / den
            })
            .collect()
    }
}

/// τ_x in m: the setting, or s/6.
fn texel_size(texture: &TextureSettings, spacing: f64) -> f64 {
    if texture.texel_size > 0.0 {
        texture.texel_size as f64
    } else {
        spacing / TEXELS_PER_SPACING
    }
}

/// A mask file relative to the scene's folder.
fn resolve(scene_dir: Option<&Path>, file: &str) -> PathBuf {
    match scene_dir {
        Some(dir) => dir.join(file),
        None => PathBuf::from(file),
    }
}

/// The charts of one boundary with their `outward` signs (see the module documentation).
/// The charts' shapes of boundary `b` with their `outward` signs (a container's outer faces lie
/// `layers`·`spacing` outside its inner ones).
pub fn chart_shapes(b: &Boundary, spacing: f64, layers: usize) -> Vec<(ChartShape, f64)> {
    let v = |a: [f32; 3]| Vec3::from(a).as_dvec3();
    match b {
        Boundary::Box { min, max, .. } => box_faces(v(*min), v(*max), 1.0, false),
        Boundary::Container {
            min, max, open_top, ..
        } => {
            let (lo, hi) = (v(*min), v(*max));
            let mut out = box_faces(lo, hi, -1.0, *open_top);
            // The outer surface of the sampled walls, layers·s outside (open top: the walls
            // stop at the rim, as `sample_boundaries` samples them).
            let pad = DVec3::splat(layers as f64 * spacing);
            let mut outer_hi = hi + pad;
            if *open_top {
                outer_hi.y = hi.y;
            }
            out.extend(box_faces(lo - pad, outer_hi, 1.0, *open_top));
            out
        }
        Boundary::Sphere { center, radius, .. } => {
            let c = v(*center);
            let r = *radius as f64;
            let mut out = Vec::new();
            for a in 0..3 {
                let (e, eu, ev) = axes(a);
                for sign in [1.0, -1.0] {
                    out.push((
                        ChartShape::SphereFace {
                            centre: c,
                            radius: r,
                            face: sign * e,
                            axis_u: eu,
                            axis_v: sign * ev,
                        },
                        1.0,
                    ));
                }
            }
            out
        }
        Boundary::Cup {
            bottom,
            radius,
            height,
            wall,
            ..
        } => {
            let c = v(*bottom);
            let (r, hgt, w) = (*radius as f64, *height as f64, *wall as f64);
            let ring = |centre: DVec3, r0: f64, r1: f64, outward: f64| {
                (
                    ChartShape::Annulus {
                        centre,
                        normal: DVec3::Y,
                        e1: DVec3::X,
                        r0,
                        r1,
                    },
                    outward,
                )
            };
            vec![
                // The inner side, its normal into the cavity.
                (
                    ChartShape::Cylinder {
                        base: c,
                        radius: r,
                        axis: DVec3::new(0.0, hgt, 0.0),
                        e1: DVec3::X,
                    },
                    -1.0,
                ),
                // The outer side, from the outer bottom to the rim.
                (
                    ChartShape::Cylinder {
                        base: c - DVec3::new(0.0, w, 0.0),
                        radius: r + w,
                        axis: DVec3::new(0.0, hgt + w, 0.0),
                        e1: DVec3::X,
                    },
                    1.0,
                ),
                // The inner bottom (the floor, facing up), the outer bottom (facing down).
                ring(c, 0.0, r, 1.0),
                ring(c - DVec3::new(0.0, w, 0.0), 0.0, r + w, -1.0),
                // The rim.
                ring(c + DVec3::new(0.0, hgt, 0.0), r, r + w, 1.0),
            ]
        }
    }
}

/// (e_a, e_b, e_c) with (a, b, c) cyclic: e_b × e_c = e_a.
fn axes(a: usize) -> (DVec3, DVec3, DVec3) {
    let e = [DVec3::X, DVec3::Y, DVec3::Z];
    (e[a], e[(a + 1) % 3], e[(a + 2) % 3])
}

/// The 6 faces of the box lo..hi (without +y when `open_top`); `sign` +1 = normals outward,
/// −1 = into the box.
fn box_faces(lo: DVec3, hi: DVec3, sign: f64, open_top: bool) -> Vec<(ChartShape, f64)> {
    let size = hi - lo;
    let mut out = Vec::new();
    for a in 0..3 {
        let (e, eu, ev) = axes(a);
        for high in [false, true] {
            if open_top && high && a == 1 {
                continue;
            }
            let origin = if high { lo + size * e } else { lo };
            // The natural normal eu × ev = e points out of the high face, into the low one.
            let outward = if high { sign } else { -sign };
            out.push((
                ChartShape::Plane {
                    origin,
                    axis_u: size * eu,
                    axis_v: size * ev,
                },
                outward,
            ));
        }
    }
    out
}

/// (nu, nv): texels of about `texel` m along each parameter direction.
fn resolution(shape: &ChartShape, texel: f64) -> (u32, u32) {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    let (lu, lv) = match *shape {
        ChartShape::Plane { axis_u, axis_v, .. } => (axis_u.length(), axis_v.length()),
        ChartShape::SphereFace { radius, .. } => (FRAC_PI_2 * radius, FRAC_PI_2 * radius),
        ChartShape::Cylinder { radius, axis, .. } => (TAU * radius, axis.length()),
        ChartShape::Annulus { r0, r1, .. } => (r1 - r0, PI * (r0 + r1)),
    };
    let n = |l: f64| (l / texel).ceil().clamp(1.0, u32::MAX as f64 / 4.0) as u32;
    (n(lu), n(lv))
}

/// |∂x/∂u|, |∂x/∂v| at (u, v) (central differences).
fn tangents(chart: &Chart, u: f64, v: f64) -> (f64, f64) {
    let e = 1e-6;
    let du = (chart.point(u + e, v) - chart.point(u - e, v)).length() / (2.0 * e);
    let dv = (chart.point(u, v + e) - chart.point(u, v - e)).length() / (2.0 * e);
    (du.max(1e-12), dv.max(1e-12))
}

/// (u, v) inside the chart: periodic directions (a cylinder's u, a ring's v) wrap, others end.
fn wrap(chart: &Chart, u: f64, v: f64) -> Option<(f64, f64)> {
    let (u, v) = match chart.shape {
        ChartShape::Cylinder { .. } => (u.rem_euclid(1.0), v),
        ChartShape::Annulus { .. } => (u, v.rem_euclid(1.0)),
        _ => (u, v),
    };
    ((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v) && u.is_finite() && v.is_finite())
        .then_some((u, v))
}

/// Seeds hashed by cells of edge r_P: the seeds within r_P of a point lie in its 27 cells.
struct SeedGrid {
    cell: f64,
    cells: HashMap<[i64; 3], Vec<u32>>,
}

impl SeedGrid {
    fn new(cell: f64) -> Self {
        Self {
            cell,
            cells: HashMap::new(),
        }
    }

    fn key(&self, x: DVec3) -> [i64; 3] {
        (x / self.cell).floor().as_i64vec3().to_array()
    }

    fn insert(&mut self, x: DVec3, seed: u32) {
        self.cells.entry(self.key(x)).or_default().push(seed);
    }

    /// The nearest seed of `n`'s side (normals within 120°) among those within the 27 cells
    /// around `x`, and its distance; ties go to the lower index.
    fn nearest(&self, seeds: &[Seed], x: DVec3, n: DVec3) -> Option<(u32, f64)> {
        let k = self.key(x);
        let mut best: Option<(u32, f64)> = None;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let Some(list) = self.cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) else {
                        continue;
                    };
                    for &s in list {
                        let seed = &seeds[s as usize];
                        if seed.normal.dot(n) <= SAME_SIDE_COS {
                            continue;
                        }
                        let d = seed.surface.distance(x);
                        if best.is_none_or(|(b, bd)| d < bd || (d == bd && s < b)) {
                            best = Some((s, d));
                        }
                    }
                }
            }
        }
        best.filter(|&(_, d)| d <= self.cell)
    }
}

/// A deterministic generator (SplitMix64), so that two builds give the same seeds.
struct SplitMix64(u64);

impl SplitMix64 {
    fn new(seed: u64) -> Self {
        Self(seed)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A greyscale mask: white = 1, black = 0, image row 0 at v = 1 and column 0 at u = 0.
struct Mask {
    width: u32,
    height: u32,
    value: Vec<f32>,
}

impl Mask {
    /// The mask `file` of the texture at `path` (`boundaries.0.texture`): the PNG at `file`
    /// relative to `scene_dir`, or, where no file is there, the embedded asset of that path
    /// (`masks/sphlux_logo.png`, [`crate::assets::MASKS`]). Errors name `{path}.mask` and the
    /// file.
    fn find(scene_dir: Option<&Path>, file: &str, path: &str) -> Result<Self, AtlasError> {
        let on_disk = resolve(scene_dir, file);
        if !on_disk.exists() {
            if let Some(asset) = crate::assets::find_binary(crate::assets::MASKS, file) {
                let shown = format!("assets/{}", asset.path);
                let reader = image::ImageReader::new(std::io::Cursor::new(asset.bytes));
                return Self::decode(reader, &shown, path);
            }
        }
        Self::load(&on_disk, path)
    }

    /// Reads the PNG at `file`; errors name `{path}.mask` and the file.
    fn load(file: &Path, path: &str) -> Result<Self, AtlasError> {
        let shown = file.display().to_string();
        let reader = image::ImageReader::open(file).map_err(|e| AtlasError {
            path: format!("{path}.mask"),
            message: format!("cannot open `{shown}`: {e}"),
        })?;
        Self::decode(reader, &shown, path)
    }

    /// Decodes the image `shown` (its name in messages) from `reader`.
    fn decode<R: std::io::BufRead + std::io::Seek>(
        reader: image::ImageReader<R>,
        shown: &str,
        path: &str,
    ) -> Result<Self, AtlasError> {
        let fail = |message: String| AtlasError {
            path: format!("{path}.mask"),
            message,
        };
        let image = reader
            .with_guessed_format()
            .map_err(|e| fail(format!("cannot read `{shown}`: {e}")))?
            .decode()
            .map_err(|e| fail(format!("`{shown}` is not a readable PNG: {e}")))?;
        let grey = image.to_luma32f();
        if grey.width() == 0 || grey.height() == 0 {
            return Err(fail(format!("`{shown}` has no pixels")));
        }
        Ok(Self {
            width: grey.width(),
            height: grey.height(),
            value: grey.into_raw(),
        })
    }

    /// The mask at (u, v) (nearest pixel).
    fn at(&self, u: f64, v: f64) -> f64 {
        let x = ((u * self.width as f64) as u32).min(self.width - 1);
        let y = (((1.0 - v) * self.height as f64) as u32).min(self.height - 1);
        (self.value[(y * self.width + x) as usize] as f64).clamp(0.0, 1.0)
    }
}

/// The texel → rigid neighbourhood (see [`TexelRigid`]) for the texels of dynamic boundaries.
fn texel_rigid(
    atlas: &TexelAtlas,
    boundaries: &[Boundary],
    h: f64,
    rigid: &BoundaryParticles,
) -> Result<TexelRigid, AtlasError> {
    let mut out = TexelRigid {
        start: vec![0],
        ..Default::default()
    };
    let dynamic: Vec<bool> = boundaries.iter().map(|b| b.is_dynamic()).collect();
    let any = atlas.boundaries.iter().any(|&b| dynamic[b as usize]);
    if any && rigid.boundary.len() != rigid.position.len() {
        return Err(AtlasError {
            path: "boundaries".into(),
            message: "the boundary particles carry no boundary index (not from SolverSetup)".into(),
        });
    }
    let grid = any.then(|| crate::sim::neighbours::Grid::build(&rigid.position, h));
    let mut near: Vec<u32> = Vec::new();
    for t in 0..atlas.texel_count() {
        let b = atlas.boundaries[t];
        if let (true, Some(grid)) = (dynamic[b as usize], &grid) {
            let x = atlas.positions[t];
            near.clear();
            grid.for_neighbours(x.as_vec3(), |k| {
                if rigid.boundary[k] == b && rigid.position[k].as_dvec3().distance(x) < h {
                    near.push(k as u32);
                }
            });
            near.sort_unstable();
            for &k in &near {
                let d2 = rigid.position[k as usize].as_dvec3().distance_squared(x);
                out.particle.push(k);
                out.weight
                    .push(rigid.volume[k as usize] as f64 * crate::sim::kernels::w_poly6(d2, h));
            }
        }
        out.start.push(out.particle.len() as u32);
    }
    Ok(out)
}

/// The surfaces of `boundaries` as charts of one texel each, for frames without a texel atlas
/// (`FrameInputs::rigid` absent): the six faces of a box (normals out of the box), the inner
/// faces of a container (normals into it, the +y face left out when it is open) and the six
/// cube-sphere faces of a sphere, a cup's sides, floor, bottom and rim. With one texel per
/// chart nothing is wet.
pub fn surface_charts(boundaries: &[Boundary]) -> Vec<Chart> {
    let mut charts = Vec::new();
    for (index, b) in boundaries.iter().enumerate() {
        let chart = |shape| Chart {
            shape,
            nu: 1,
            nv: 1,
            offset: 0,
            boundary: index as u32,
            outward: 1.0,
        };
        match b {
            Boundary::Box { min, max, .. } | Boundary::Container { min, max, .. } => {
                let (lo, hi) = (
                    glam::Vec3::from(*min).as_dvec3(),
                    glam::Vec3::from(*max).as_dvec3(),
                );
                let inward = matches!(b, Boundary::Container { .. });
                let open_top = matches!(b, Boundary::Container { open_top: true, .. });
                let size = hi - lo;
                for axis in 0..3 {
                    for high in [false, true] {
                        if open_top && axis == 1 && high {
                            continue;
                        }
                        // u, v along the other two axes, ordered so that u × v points out of
                        // the box; a container's wall faces the other way.
                        let (a, c) = ((axis + 1) % 3, (axis + 2) % 3);
                        let mut axis_u = DVec3::ZERO;
                        axis_u[a] = size[a];
                        let mut axis_v = DVec3::ZERO;
                        axis_v[c] = size[c];
                        let mut origin = lo;
                        if high {
                            origin[axis] = hi[axis];
                        } else {
                            std::mem::swap(&mut axis_u, &mut axis_v);
                        }
                        let mut face = chart(ChartShape::Plane {
                            origin,
                            axis_u,
                            axis_v,
                        });
                        if inward {
                            face.outward = -1.0;
                        }
                        charts.push(face);
                    }
                }
            }
            Boundary::Sphere { center, radius, .. } => {
                let centre = glam::Vec3::from(*center).as_dvec3();
                for (face, axis_u) in [
                    (DVec3::X, DVec3::Y),
                    (DVec3::NEG_X, DVec3::Z),
                    (DVec3::Y, DVec3::Z),
                    (DVec3::NEG_Y, DVec3::X),
                    (DVec3::Z, DVec3::X),
                    (DVec3::NEG_Z, DVec3::Y),
                ] {
                    charts.push(chart(ChartShape::SphereFace {
                        centre,
                        radius: *radius as f64,
                        face,
                        axis_u,
                        axis_v: face.cross(axis_u),
                    }));
                }
            }
            // The cup's five surfaces as the atlas charts them (they do not depend on the
            // spacing).
            Boundary::Cup { .. } => {
                for (shape, outward) in crate::phase::atlas::chart_shapes(b, 0.0, 0) {
                    let mut c = chart(shape);
                    c.outward = outward;
                    charts.push(c);
                }
            }
        }
    }
    charts
}
