//! SPH kernels (dissertation Sec. 3.1; Müller et al. 2003 for poly6 and spiky; Akinci et al.
//! 2013 for cohesion and adhesion), support radius `h`. WGSL twin: `shaders/common/kernels.wgsl`.

use std::f64::consts::PI;

use glam::DVec3;

/// poly6: 315 / (64 π h⁹) (h² − r²)³ for r ≤ h, taking r².
pub fn w_poly6(r2: f64, h: f64) -> f64 {
    let h2 = h * h;
    if r2 >= h2 {
        return 0.0;
    }
    let d = h2 - r2;
    315.0 / (64.0 * PI * h.powi(9)) * d * d * d
}

/// Gradient of poly6 with respect to x_i: −945 / (32 π h⁹) (h² − r²)² x_ij.
pub fn grad_poly6(xij: [f64; 3], h: f64) -> [f64; 3] {
    let r2 = xij[0] * xij[0] + xij[1] * xij[1] + xij[2] * xij[2];
    let h2 = h * h;
    if r2 >= h2 {
        return [0.0; 3];
    }
    let d = h2 - r2;
    let s = -945.0 / (32.0 * PI * h.powi(9)) * d * d;
    xij.map(|x| s * x)
}

/// Gradient of the spiky kernel 15 / (π h⁶) (h − r)³ with respect to x_i, for x_ij = x_i − x_j.
pub fn grad_spiky(xij: [f64; 3], r: f64, h: f64) -> [f64; 3] {
    if r >= h || r <= 1e-9 * h {
        return [0.0; 3];
    }
    let d = h - r;
    let s = -45.0 / (PI * h.powi(6)) * d * d / r;
    xij.map(|x| s * x)
}

/// |∇W| of the spiky kernel at distance r.
pub fn grad_spiky_norm(r: f64, h: f64) -> f64 {
    if r >= h {
        return 0.0;
    }
    let d = h - r;
    45.0 / (PI * h.powi(6)) * d * d
}

/// Spiky kernel value 15 / (π h⁶) (h − r)³ (for normalisation checks).
pub fn w_spiky(r: f64, h: f64) -> f64 {
    if r >= h {
        return 0.0;
    }
    15.0 / (PI * h.powi(6)) * (h - r).powi(3)
}

/// Akinci 2013 cohesion kernel C(r).
pub fn w_cohesion(r: f64, h: f64) -> f64 {
    if r >= h || r <= 0.0 {
        return 0.0;
    }
    let a = (h - r).powi(3) * r.powi(3);
    let s = 32.0 / (PI * h.powi(9));
    if 2.0 * r > h {
        s * a
    } else {
        s * (2.0 * a - h.powi(6) / 64.0)
    }
}

/// Akinci 2013 adhesion kernel A(r), non-zero for h/2 < r < h.
pub fn w_adhesion(r: f64, h: f64) -> f64 {
    if r >= h || 2.0 * r <= h {
        return 0.0;
    }
    0.007 / h.powf(3.25) * (-4.0 * r * r / h + 6.0 * r - 2.0 * h).max(0.0).powf(0.25)
}

/// The PCISPH prototype term (the δ of `setup::SolverParams::pcisph_delta_dt2`) Σ_j ∇W^ρ_ij · ∇W^p_ij + |Σ_j ∇W^ρ_ij|·|Σ_j ∇W^p_ij| over a full
/// lattice neighbourhood at spacing s, with the density kernel (poly6) on one side and the
/// pressure kernel (spiky) on the other, as they enter the density change a pressure step causes.
pub fn prototype_gradient_sum(spacing: f64, h: f64) -> f64 {
    let n = (h / spacing).ceil() as i64 + 1;
    let (mut sum_rho, mut sum_p, mut dot) = (DVec3::ZERO, DVec3::ZERO, 0.0);
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let xij = DVec3::new(i as f64, j as f64, k as f64) * spacing;
                let g_rho = DVec3::from(grad_poly6(xij.to_array(), h));
                let g_p = DVec3::from(grad_spiky(xij.to_array(), xij.length(), h));
                sum_rho += g_rho;
                sum_p += g_p;
                dot += g_rho.dot(g_p);
            }
        }
    }
    dot + sum_rho.length() * sum_p.length()
}
