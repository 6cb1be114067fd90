// The water film of a rigid surface as the rigid pass shows it (Sec. 4.2.3, Fig. 4.6: "a rough
// material where the roughness was controlled by the water mass textures"): a texel's exact
// area, its fog fraction and its wetting-history trail. Twin of the CPU functions in
// src/render/rigid.rs (`texel_area`, `fog_fraction`, `trail_weight`, `shade`); types and
// functions only. Needs common/phase_chart.wgsl.

// Exact area of texel `texel` of `ch` (as Chart::texel_area; the solid angle of a gnomonic
// rectangle for sphere faces).
fn rigid_texel_area(ch: Chart, texel: u32) -> f32 {
    let local = texel - ch.offset;
    let i = f32(local % ch.nu);
    let j = f32(local / ch.nu);
    let du = 1.0 / f32(ch.nu);
    let dv = 1.0 / f32(ch.nv);
    switch ch.kind {
        case 1u: {
            let x0 = 2.0 * i * du - 1.0;
            let x1 = x0 + 2.0 * du;
            let y0 = 2.0 * j * dv - 1.0;
            let y1 = y0 + 2.0 * dv;
            let r2 = ch.r0 * ch.r0;
            return r2 * (rigid_gnomonic(x1, y1) - rigid_gnomonic(x0, y1) - rigid_gnomonic(x1, y0) + rigid_gnomonic(x0, y0));
        }
        case 2u: {
            return CHART_TAU * ch.r0 * length(ch.c) * du * dv;
        }
        case 3u: {
            return 0.5 * CHART_TAU * (ch.r1 * ch.r1 - ch.r0 * ch.r0) * du * dv;
        }
        default: {
            return length(cross(ch.b, ch.c)) * du * dv;
        }
    }
}

// F(x, y) = atan(xy / sqrt(1 + x² + y²)): the solid angle of [0, x] × [0, y] on a cube face.
fn rigid_gnomonic(x: f32, y: f32) -> f32 {
    return atan(x * y / sqrt(1.0 + x * x + y * y));
}

// Fog fraction f = clamp(m_t / m_ref, 0, 1) with m_ref = m^max_t, or the reference film mass
// reference_film · A_t where m^max_t is 0 (so that a masked texel without film shows dry).
fn rigid_fog(mass: f32, max_mass: f32, area: f32, reference_film: f32) -> f32 {
    let reference = select(reference_film * area, max_mass, max_mass > 0.0);
    if !(reference > 0.0) {
        return 0.0;
    }
    return clamp(mass / reference, 0.0, 1.0);
}

// Trail weight of a texel last touched `age` = τ − t_contact seconds ago: 1 at the contact,
// fading linearly to 0 at trail_time (design note §2.10); none for a future or absent contact.
fn rigid_trail(age: f32, trail_time: f32) -> f32 {
    if !(trail_time > 0.0) || !(age >= 0.0) || age >= trail_time {
        return 0.0;
    }
    return 1.0 - age / trail_time;
}

// The lit colour (linear) of a rigid surface point: Lambert with ambient plus a Blinn
// highlight, as the particles and feathers are lit. `n` and `view_dir` (towards the eye) and
// `light` (towards the light) are unit vectors in one space. The film fraction `fog` blends the
// albedo towards `fog_color` and the roughness from rough.x (dry) to rough.y (wet); a trail
// (weight `trail`) darkens the albedo by trail_look.x and shrinks the roughness to
// trail_look.y × dry (glossier). Roughness r gives the exponent 2/r² − 2 and a peak ∝ 1/r²
// (Beckmann's), relative to the dry surface's and at most 2: a fogged highlight broadens and
// dims.
fn rigid_shade(base: vec3<f32>, fog_color: vec3<f32>, n: vec3<f32>, view_dir: vec3<f32>, light: vec3<f32>, ambient: f32, specular: f32, rough: vec2<f32>, trail_look: vec2<f32>, fog: f32, trail: f32) -> vec3<f32> {
    let albedo = mix(base, fog_color, fog) * (1.0 - trail_look.x * trail);
    let r = mix(mix(rough.x, rough.y, fog), trail_look.y * rough.x, trail);
    let shininess = max(2.0 / (r * r) - 2.0, 1.0);
    let peak = min((rough.x / r) * (rough.x / r), 2.0);
    let diffuse = max(dot(n, light), 0.0);
    let h = normalize(light + view_dir);
    let spec = specular * peak * pow(max(dot(n, h), 0.0), shininess);
    return clamp(albedo * (ambient + (1.0 - ambient) * diffuse) + vec3<f32>(spec), vec3<f32>(0.0), vec3<f32>(1.0));
}
