//! E7 on the f64 references (design note §3.4 E7, §2.7–2.11, P3, P4): the global water balance
//! of a closed scene in which every process of ch. 4's phase model happens. A closed box of air
//! cells (vapour masses m_c), a cold plate of texels that condenses and emits particles from
//! its seeds' footprints, warm texels whose films evaporate, and liquid particles (weights w,
//! m0 = ρ0 s³) that evaporate, some of them down to w_min and away, and merge and redistribute
//! with their neighbours. Each step in the order of a run (Alg. 4.1 l. 15–18):
//!
//! 1. particle evaporation (`phase::particles::evaporate_particles`);
//! 2. Alg. 4.2, texels ↔ cells (`phase::exchange::exchange_step`);
//! 3. emission (`phase::emit::emit`): the new particles join the list;
//! 4. merging and redistribution (`phase::adjust::reference`: the f32 decisions of the GPU's
//!    passes, applied to the f64 state), then the dead particles are dropped.
//!
//! Over the run Σ_i w_i m0 + Σ_c m_c + Σ_t m_t stays within 1e-10 (relative) of its start and
//! after every step 0 ≤ m_t ≤ m^max_t, m_c ≥ 0 and 0 < w_i ≤ 1 for the live particles. The
//! particles do not move (no SPH step: the balance does not depend on it); their areas are
//! A_i = A_full w_i^{2/3} (a sphere's scaling; the run computes them from Eq. 3.18).

use glam::{DVec3, UVec3, Vec3, Vec4};
use sphlux::air::humidity::vapour_density;
use sphlux::air::{AirFields, AirGrid, Axis, FaceBoundary};
use sphlux::phase::adjust::reference::{
    adjust, apply_operations, sort_into_cells, AdjustInput, Adjusted, CellList, Kind, Operation,
};
use sphlux::phase::adjust::AdjustParams;
use sphlux::phase::emit::{emit, EmitParams, Footprints, TexelState};
use sphlux::phase::exchange::{exchange_step, texel_stencils, CellStencil, ExchangeAir, Texel};
use sphlux::phase::particles::{evaporate_particles, EvapParticle};
use sphlux::phase::PhaseParams;
use sphlux::sim::gpu::grid::NeighbourGrid;

/// splitmix64: a reproducible stream of uniforms in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Particle spacing s [m] and the mass of a full particle m0 [kg]: 10⁻³ of ρ0 s³, so that the
/// particles, the films and the vapour hold water of one order (ρ0 s³ = 0.125 g would be 40×
/// the box's vapour; the balance does not depend on it).
const S: f64 = 0.005;
const M0: f64 = 1.25e-7;
/// The air-exposed area of a full particle [m²].
const A_FULL: f64 = 0.3 * S * S;
/// Time step [s] and steps.
const DT: f64 = 2e-3;
const STEPS: usize = 200;
/// The air: 20 °C at RH 0.8, moving at 0.1 m/s along x (so that b of Eq. 4.6 acts).
const T_AIR: f64 = 20.0;
const RH_AIR: f64 = 0.8;
const WIND: f64 = 0.1;
/// The cold plate: 8 × 8 texels at 2 °C, 3 mm apart, one seed per 2 × 2 texels (seeds 6 mm
/// apart: beyond the contact radius s, within the merge radius 1.5 s).
const PLATE: usize = 8;
const PITCH: f64 = 0.003;
const T_PLATE: f64 = 2.0;
const PLATE_MAX: f64 = 1e-8;
const PLATE_Z: f64 = 0.02;
/// The warm film: 16 texels at 45 °C, half to fully wet, no seeds.
const T_FILM: f64 = 45.0;

/// A closed box of 3³ cells of Δx = 2 cm.
fn grid() -> AirGrid {
    let g = AirGrid::new(
        DVec3::ZERO,
        DVec3::splat(0.06),
        0.01,
        2,
        [FaceBoundary::Closed; 6],
    );
    assert_eq!(g.dims, UVec3::splat(3));
    g
}

/// Eq. 4.6 with a, b × 200 (the demo scenes' ×10³ would empty the particles in a few steps).
fn params() -> PhaseParams {
    PhaseParams {
        exaggeration: 200.0,
        ..Default::default()
    }
}

const EMIT: EmitParams = EmitParams {
    particle_mass: M0,
    emit_weight: 0.25,
    wetting_time: 0.5,
    contact_radius: S,
};

/// One liquid particle of the pipeline (f64).
#[derive(Clone, Copy, Debug)]
struct Particle {
    x: DVec3,
    w: f64,
    t: f64,
}

/// The scene's state.
struct Scene {
    grid: AirGrid,
    air: AirFields<f64>,
    vapour_mass: Vec<f64>,
    texels: Vec<Texel>,
    stencils: Vec<CellStencil>,
    seeds: Footprints,
    particles: Vec<Particle>,
}

fn scene() -> Scene {
    let grid = grid();
    let mut air = AirFields::uniform(&grid, T_AIR, vapour_density(RH_AIR, T_AIR));
    for v in &mut air.velocity[Axis::X.index()] {
        *v = WIND;
    }
    let vapour_mass = air.vapour.iter().map(|r| r * grid.cell_volume()).collect();
    let mut r = Rng(2018);
    // The cold plate, halfway between the lowest two layers of cell centres (it shares the
    // middle layer with the liquid), centred in x and y; texel (i, j) belongs to seed
    // (i / 2, j / 2), which sits one particle radius above the plate.
    let corner = 0.03 - 0.5 * PITCH * (PLATE - 1) as f64;
    let mut texels = Vec::new();
    let mut seed_of = Vec::new();
    for j in 0..PLATE {
        for i in 0..PLATE {
            texels.push(Texel {
                x: DVec3::new(
                    corner + PITCH * i as f64,
                    corner + PITCH * j as f64,
                    PLATE_Z,
                ),
                // One texel of each footprint condenses twice as fast as the others: it
                // reaches m^max_t before its footprint emits.
                area: if i % 2 == 0 && j % 2 == 0 { 3.0 } else { 1.5 } * PITCH * PITCH,
                max_mass: PLATE_MAX,
                mass: 0.0,
                t: T_PLATE,
                wetted: false,
            });
            seed_of.push(((j / 2) * (PLATE / 2) + i / 2) as u32);
        }
    }
    let seed_positions = (0..(PLATE / 2) * (PLATE / 2))
        .map(|k| {
            let (i, j) = (k % (PLATE / 2), k / (PLATE / 2));
            DVec3::new(
                corner + PITCH * (2 * i) as f64 + 0.5 * PITCH,
                corner + PITCH * (2 * j) as f64 + 0.5 * PITCH,
                PLATE_Z + 0.5 * S,
            )
        })
        .collect();
    // The warm film under the lid.
    for k in 0..16 {
        let max_mass = 2e-8;
        texels.push(Texel {
            x: DVec3::new(
                0.015 + 0.01 * (k % 4) as f64,
                0.015 + 0.01 * (k / 4) as f64,
                0.056,
            ),
            area: 2e-5,
            max_mass,
            mass: max_mass * r.range(0.5, 1.0),
            t: T_FILM,
            wetted: false,
        });
        seed_of.push(u32::MAX);
    }
    let stencils = texel_stencils(&grid, &texels.iter().map(|t| t.x).collect::<Vec<_>>());
    // The liquid: a 4 × 4 × 3 block at spacing s in the middle of the box; a fifth full, a
    // tenth just above w_min, the rest in (0.2, 0.95); 70 % warm (40–70 °C), the rest at 15 °C
    // (below the air's dew point: they do not evaporate).
    let mut particles = Vec::new();
    for k in 0..48 {
        let (i, j, l) = (k % 4, (k / 4) % 4, k / 16);
        let u = r.next();
        let w = if u < 0.2 {
            1.0
        } else if u < 0.3 {
            r.range(0.021, 0.03)
        } else {
            r.range(0.2, 0.95)
        };
        let t = if r.next() < 0.7 {
            r.range(40.0, 70.0)
        } else {
            15.0
        };
        particles.push(Particle {
            x: DVec3::new(
                0.0225 + S * i as f64,
                0.0225 + S * j as f64,
                0.033 + S * l as f64,
            ),
            w,
            t,
        });
    }
    // Six lone pairs 6 mm apart, away from the block: three merge (w_i + w_j ≤ 1), three
    // redistribute (|w_i − w_j| > 0.2).
    for k in 0..6 {
        let x = DVec3::new(0.008 + 0.009 * k as f64, 0.008, 0.048);
        let (wa, wb) = if k < 3 { (0.3, 0.45) } else { (0.5, 1.0) };
        particles.push(Particle { x, w: wa, t: 50.0 });
        particles.push(Particle {
            x: x + DVec3::new(0.0, 0.006, 0.0),
            w: wb,
            t: 30.0,
        });
    }
    Scene {
        grid,
        air,
        vapour_mass,
        texels,
        stencils,
        seeds: Footprints::from_texel_seeds(seed_positions, &seed_of),
        particles,
    }
}

/// What the run saw happen, summed over its steps.
#[derive(Debug, Default)]
struct Counts {
    /// Particles that evaporated away (w below w_min, A18).
    vanished: usize,
    emitted: usize,
    merged: usize,
    redistributed: usize,
    /// Texel steps in which Alg. 4.2 added to / took from a film.
    film_gains: usize,
    film_losses: usize,
    /// Steps in which a film was at its m^max_t, or emptied by evaporation.
    film_full: usize,
    film_emptied: usize,
    /// Cell steps in which condensation was limited by the cell's vapour (w^cond_c < 1).
    cells_limited: usize,
    /// Water evaporated from particles, condensed into and evaporated from films, emitted [kg].
    particle_evaporated: f64,
    condensed: f64,
    film_evaporated: f64,
    emitted_mass: f64,
}

/// Σ_i w_i m0 + Σ_c m_c + Σ_t m_t [kg].
fn total(sc: &Scene) -> f64 {
    sc.particles.iter().map(|q| q.w * M0).sum::<f64>()
        + sc.vapour_mass.iter().sum::<f64>()
        + sc.texels.iter().map(|t| t.mass).sum::<f64>()
}

/// The ADJUST grid: cells of h = 2s over the box.
fn neighbour_grid() -> NeighbourGrid {
    NeighbourGrid {
        origin: Vec3::ZERO,
        h: (2.0 * S) as f32,
        dims: UVec3::splat(6),
        cell_count: 216,
    }
}

/// One step of the pipeline at time `now`.
fn step(sc: &mut Scene, p: &PhaseParams, now: f64, n: &mut Counts) {
    // 1. Particle evaporation (Alg. 4.1 l. 15).
    let mut evap: Vec<EvapParticle> = sc
        .particles
        .iter()
        .map(|q| EvapParticle {
            x: q.x,
            v: DVec3::ZERO,
            w: q.w,
            t: q.t,
            area: A_FULL * q.w.powf(2.0 / 3.0),
        })
        .collect();
    let mut ea = ExchangeAir {
        grid: &sc.grid,
        vapour_mass: &mut sc.vapour_mass,
        temperature: &sc.air.temperature,
        velocity: &sc.air.velocity,
    };
    let lost = evaporate_particles(&mut ea, &mut evap, p, M0, DT);
    n.particle_evaporated += lost.iter().sum::<f64>();
    for (q, e) in sc.particles.iter_mut().zip(&evap) {
        if q.w > 0.0 && e.w == 0.0 {
            n.vanished += 1;
        }
        q.w = e.w;
    }
    // 2. Alg. 4.2 (l. 16).
    let before: Vec<f64> = sc.texels.iter().map(|t| t.mass).collect();
    let ex = exchange_step(&mut ea, &mut sc.texels, &sc.stencils, p, DT);
    for (t, texel) in sc.texels.iter().enumerate() {
        let d = texel.mass - before[t];
        n.film_gains += (d > 0.0) as usize;
        n.film_losses += (d < 0.0) as usize;
        n.film_full += (texel.mass >= texel.max_mass) as usize;
        n.film_emptied += (before[t] > 0.0 && texel.mass == 0.0) as usize;
    }
    n.cells_limited += ex.w_cond_cell.iter().filter(|w| **w < 1.0).count();
    n.film_evaporated += ex.evaporated.iter().sum::<f64>();
    n.condensed += sc
        .texels
        .iter()
        .zip(&before)
        .zip(&ex.evaporated)
        .map(|((t, b), e)| t.mass - b + e)
        .sum::<f64>();
    // 3. Emission (l. 17): the live particles block their seeds; the new ones join the list.
    let mut mass: Vec<f64> = sc.texels.iter().map(|t| t.mass).collect();
    let temperature: Vec<f64> = sc.texels.iter().map(|t| t.t).collect();
    let never = vec![-1e30; sc.texels.len()];
    let liquid: Vec<DVec3> = sc
        .particles
        .iter()
        .filter(|q| q.w > 0.0)
        .map(|q| q.x)
        .collect();
    let born = emit(
        &sc.seeds,
        TexelState {
            mass: &mut mass,
            temperature: &temperature,
            last_contact: &never,
        },
        &liquid,
        now,
        &EMIT,
    );
    for (t, m) in sc.texels.iter_mut().zip(&mass) {
        t.mass = *m;
    }
    for e in &born {
        n.emitted += 1;
        n.emitted_mass += e.weight * M0;
        sc.particles.push(Particle {
            x: e.position,
            w: e.weight,
            t: e.temperature,
        });
    }
    // 4. Merging and redistribution (l. 18), on the live particles in the order of the grid
    // build (f32, as the GPU's passes see them), applied to the f64 state.
    let position: Vec<Vec4> = sc
        .particles
        .iter()
        .map(|q| q.x.as_vec3().extend(q.w as f32))
        .collect();
    let g = neighbour_grid();
    let (order, ends) = sort_into_cells(&g, &position);
    let pick = |i: &u32| sc.particles[*i as usize];
    let sorted_position: Vec<Vec4> = order.iter().map(|&i| position[i as usize]).collect();
    let sorted_velocity = vec![Vec4::new(0.0, 0.0, 0.0, f32::from_bits(0)); order.len()];
    let sorted_temperature: Vec<f32> = order.iter().map(|i| pick(i).t as f32).collect();
    let sorted_concentration = vec![0.0f32; order.len()];
    let decided = adjust(
        &AdjustInput {
            position: &sorted_position,
            velocity: &sorted_velocity,
            temperature: &sorted_temperature,
            concentration: &sorted_concentration,
        },
        &CellList {
            grid: g,
            ends: &ends,
        },
        S as f32,
        &AdjustParams::default(),
    );
    let operations: Vec<Operation> = decided
        .operations
        .iter()
        .map(|op| Operation {
            proposer: order[op.proposer as usize],
            partner: order[op.partner as usize],
            kind: op.kind,
        })
        .collect();
    for op in &operations {
        match op.kind {
            Kind::Merge => n.merged += 1,
            Kind::Redistribute => n.redistributed += 1,
        }
    }
    let count = sc.particles.len();
    let mut state = Adjusted {
        position: sc.particles.iter().map(|q| q.x).collect(),
        weight: sc.particles.iter().map(|q| q.w).collect(),
        velocity: vec![DVec3::ZERO; count],
        temperature: sc.particles.iter().map(|q| q.t).collect(),
        concentration: vec![0.0; count],
        operations: Vec::new(),
    };
    apply_operations(&mut state, &operations);
    // The next grid build drops the dead (merged partners, evaporated particles).
    sc.particles = (0..count)
        .filter(|&i| state.weight[i] > 0.0)
        .map(|i| Particle {
            x: state.position[i],
            w: state.weight[i],
            t: state.temperature[i],
        })
        .collect();
}

/// The bounds after a step: 0 ≤ m_t ≤ m^max_t (to the rounding of m_t + (m^max_t − m_t)),
/// m_c ≥ 0 (to rounding), 0 < w ≤ 1 (exact).
fn check_bounds(sc: &Scene, step: usize) {
    for (t, x) in sc.texels.iter().enumerate() {
        assert!(
            x.mass >= 0.0 && x.mass <= x.max_mass * (1.0 + 1e-12),
            "step {step}: texel {t} m_t = {:e} of {:e}",
            x.mass,
            x.max_mass
        );
    }
    // A cell that Alg. 4.2's cell factor empties ends at m_c + gain − demand·w^cond_c, zero
    // to f64 rounding (seen: −2.6e-26 kg, 3e-19 of its start): allowed below 0 by 1e-15 of
    // the cells' initial vapour.
    let floor = -1e-15 * vapour_density(RH_AIR, T_AIR) * sc.grid.cell_volume();
    for (c, m) in sc.vapour_mass.iter().enumerate() {
        assert!(*m >= floor, "step {step}: cell {c} m_c = {m:e}");
    }
    for (i, q) in sc.particles.iter().enumerate() {
        assert!(
            q.w > 0.0 && q.w <= 1.0,
            "step {step}: particle {i} w = {}",
            q.w
        );
    }
}

#[test]
fn e7_the_water_of_a_closed_scene_with_every_process_is_conserved_f64() {
    let p = params();
    let mut sc = scene();
    let start = total(&sc);
    let first = sc.particles.len();
    let mut n = Counts::default();
    let mut worst = 0.0f64;
    check_bounds(&sc, 0);
    for k in 0..STEPS {
        step(&mut sc, &p, k as f64 * DT, &mut n);
        check_bounds(&sc, k + 1);
        let drift = (total(&sc) / start - 1.0).abs();
        worst = worst.max(drift);
        assert!(drift < 1e-10, "step {}: drift {drift:e}", k + 1);
    }
    let plate: f64 = sc.texels[..PLATE * PLATE].iter().map(|t| t.mass).sum();
    let film: f64 = sc.texels[PLATE * PLATE..].iter().map(|t| t.mass).sum();
    eprintln!(
        "E7 f64, {STEPS} steps of {DT} s: total {start:.6e} kg, worst relative drift {worst:.2e}; \
         particles {first} → {} (Σw {:.3}), plate {plate:.3e} kg, warm film {film:.3e} kg, \
         vapour {:.3e} kg",
        sc.particles.len(),
        sc.particles.iter().map(|q| q.w).sum::<f64>(),
        sc.vapour_mass.iter().sum::<f64>()
    );
    eprintln!("E7 f64 counts: {n:?}");
    // Every process happened.
    assert!(n.vanished > 0, "no particle evaporated away: {n:?}");
    assert!(n.emitted > 0, "no particle emitted: {n:?}");
    assert!(n.merged > 0, "no merge: {n:?}");
    assert!(n.redistributed > 0, "no redistribution: {n:?}");
    assert!(n.film_gains > 0 && n.film_losses > 0, "{n:?}");
    assert!(n.film_full > 0 && n.film_emptied > 0, "{n:?}");
    assert!(n.cells_limited > 0, "no cell ran dry: {n:?}");
    assert!(n.particle_evaporated > 0.0 && n.condensed > 0.0 && n.film_evaporated > 0.0);
    assert!(worst < 1e-10);
}
