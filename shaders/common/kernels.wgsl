// SPH kernels (dissertation Sec. 3.1; Müller et al. 2003; Akinci et al. 2013), support radius h.
// Rust twin: src/sim/kernels.rs. Included by passes through `//!include common/kernels.wgsl`.

const PI: f32 = 3.14159265358979;

// Integer powers by multiplication: pow() is exp2(y·log2(x)) on many GPUs, a few ulp off,
// and PCISPH turns density errors of 1e-6 into visible pressure differences.
fn pow6(h: f32) -> f32 {
    let h3 = h * h * h;
    return h3 * h3;
}

fn pow9(h: f32) -> f32 {
    let h3 = h * h * h;
    return h3 * h3 * h3;
}

// poly6: 315 / (64 π h⁹) (h² − r²)³, r ≤ h.
fn w_poly6(r2: f32, h: f32) -> f32 {
    let h2 = h * h;
    if r2 >= h2 {
        return 0.0;
    }
    let d = h2 - r2;
    return 315.0 / (64.0 * PI * pow9(h)) * d * d * d;
}

// Gradient of poly6 with respect to x_i: −945 / (32 π h⁹) (h² − r²)² x_ij.
fn grad_poly6(xij: vec3<f32>, h: f32) -> vec3<f32> {
    let r2 = dot(xij, xij);
    let h2 = h * h;
    if r2 >= h2 {
        return vec3(0.0);
    }
    let d = h2 - r2;
    return (-945.0 / (32.0 * PI * pow9(h)) * d * d) * xij;
}

// Gradient of the spiky kernel 15 / (π h⁶) (h − r)³ with respect to x_i, for x_ij = x_i − x_j.
fn grad_spiky(xij: vec3<f32>, r: f32, h: f32) -> vec3<f32> {
    if r >= h || r <= 1e-9 * h {
        return vec3(0.0);
    }
    let d = h - r;
    return (-45.0 / (PI * pow6(h)) * d * d / r) * xij;
}

// |∇W| of the spiky kernel at distance r (the Laplacian discretisation of Eq. 3.9 uses it).
fn grad_spiky_norm(r: f32, h: f32) -> f32 {
    if r >= h {
        return 0.0;
    }
    let d = h - r;
    return 45.0 / (PI * pow6(h)) * d * d;
}

// Akinci 2013 cohesion kernel C(r).
fn w_cohesion(r: f32, h: f32) -> f32 {
    if r >= h || r <= 0.0 {
        return 0.0;
    }
    let a = (h - r) * (h - r) * (h - r) * r * r * r;
    let s = 32.0 / (PI * pow9(h));
    if 2.0 * r > h {
        return s * a;
    }
    return s * (2.0 * a - pow6(h) / 64.0);
}

// Akinci 2013 adhesion kernel A(r), non-zero for h/2 < r < h.
fn w_adhesion(r: f32, h: f32) -> f32 {
    if r >= h || 2.0 * r <= h {
        return 0.0;
    }
    // The base vanishes at both ends of the support; rounding can make it slightly negative
    // there, and pow() of a negative number is NaN (which 0 · NaN would carry on).
    return 0.007 / pow(h, 3.25) * pow(max(-4.0 * r * r / h + 6.0 * r - 2.0 * h, 0.0), 0.25);
}
