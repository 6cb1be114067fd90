//! WGSL sources of every pass, compiled in, and their composition: `//!include` pieces
//! resolved (each piece once, at any depth) behind a prelude of constants generated from Rust.
//!
//! Constants that both Rust and WGSL use (workgroup sizes, bundle size, samples per cell, flag
//! bits, failure codes, indirect-argument offsets) are declared once in Rust, by the module
//! that owns them, as a [`Constant`] list. [`compose`] writes them as WGSL `const`
//! declarations in front of the pass, so a shader uses them without declaring them and a
//! variant (another bundle size, say) is another value in the list, not an edit of the text.
//! `tests/shaders.rs` fails when a shader declares one of them itself.

/// Every WGSL file under `shaders/`, by path relative to it. The naga test checks this table
/// against the directory.
pub const FILES: &[(&str, &str)] = &[
    ("blit.wgsl", include_str!("../../shaders/blit.wgsl")),
    ("bounds.wgsl", include_str!("../../shaders/bounds.wgsl")),
    (
        "particles.wgsl",
        include_str!("../../shaders/particles.wgsl"),
    ),
    (
        "live_args.wgsl",
        include_str!("../../shaders/live_args.wgsl"),
    ),
    (
        "common/camera.wgsl",
        include_str!("../../shaders/common/camera.wgsl"),
    ),
    (
        "common/kernels.wgsl",
        include_str!("../../shaders/common/kernels.wgsl"),
    ),
    (
        "common/sph.wgsl",
        include_str!("../../shaders/common/sph.wgsl"),
    ),
    (
        "common/sph_grid.wgsl",
        include_str!("../../shaders/common/sph_grid.wgsl"),
    ),
    (
        "common/sph_boundary_grid.wgsl",
        include_str!("../../shaders/common/sph_boundary_grid.wgsl"),
    ),
    (
        "common/sph_volume.wgsl",
        include_str!("../../shaders/common/sph_volume.wgsl"),
    ),
    (
        "common/scan.wgsl",
        include_str!("../../shaders/common/scan.wgsl"),
    ),
    (
        "common/raycast.wgsl",
        include_str!("../../shaders/common/raycast.wgsl"),
    ),
    (
        "common/raycast_cells.wgsl",
        include_str!("../../shaders/common/raycast_cells.wgsl"),
    ),
    (
        "common/feathers.wgsl",
        include_str!("../../shaders/common/feathers.wgsl"),
    ),
    (
        "common/feathers_line.wgsl",
        include_str!("../../shaders/common/feathers_line.wgsl"),
    ),
    (
        "feathers_trace.wgsl",
        include_str!("../../shaders/feathers_trace.wgsl"),
    ),
    (
        "feathers_draw.wgsl",
        include_str!("../../shaders/feathers_draw.wgsl"),
    ),
    (
        "sph_time_step.wgsl",
        include_str!("../../shaders/sph_time_step.wgsl"),
    ),
    (
        "sph_grid_count.wgsl",
        include_str!("../../shaders/sph_grid_count.wgsl"),
    ),
    ("sph_scan.wgsl", include_str!("../../shaders/sph_scan.wgsl")),
    (
        "sph_grid_scatter.wgsl",
        include_str!("../../shaders/sph_grid_scatter.wgsl"),
    ),
    (
        "sph_grid_sort_cells.wgsl",
        include_str!("../../shaders/sph_grid_sort_cells.wgsl"),
    ),
    (
        "sph_grid_live.wgsl",
        include_str!("../../shaders/sph_grid_live.wgsl"),
    ),
    (
        "sph_append.wgsl",
        include_str!("../../shaders/sph_append.wgsl"),
    ),
    (
        "common/phase_adjust.wgsl",
        include_str!("../../shaders/common/phase_adjust.wgsl"),
    ),
    (
        "phase_adjust_propose.wgsl",
        include_str!("../../shaders/phase_adjust_propose.wgsl"),
    ),
    (
        "phase_adjust_accept.wgsl",
        include_str!("../../shaders/phase_adjust_accept.wgsl"),
    ),
    (
        "phase_adjust_apply.wgsl",
        include_str!("../../shaders/phase_adjust_apply.wgsl"),
    ),
    (
        "sph_reorder.wgsl",
        include_str!("../../shaders/sph_reorder.wgsl"),
    ),
    (
        "sph_density.wgsl",
        include_str!("../../shaders/sph_density.wgsl"),
    ),
    (
        "sph_normals.wgsl",
        include_str!("../../shaders/sph_normals.wgsl"),
    ),
    (
        "sph_surface_area.wgsl",
        include_str!("../../shaders/sph_surface_area.wgsl"),
    ),
    (
        "sph_forces.wgsl",
        include_str!("../../shaders/sph_forces.wgsl"),
    ),
    (
        "sph_rigid_rates.wgsl",
        include_str!("../../shaders/sph_rigid_rates.wgsl"),
    ),
    (
        "sph_rigid_commit.wgsl",
        include_str!("../../shaders/sph_rigid_commit.wgsl"),
    ),
    (
        "air_heat_rigid.wgsl",
        include_str!("../../shaders/air_heat_rigid.wgsl"),
    ),
    (
        "sph_pcisph_predict.wgsl",
        include_str!("../../shaders/sph_pcisph_predict.wgsl"),
    ),
    (
        "sph_pcisph_control.wgsl",
        include_str!("../../shaders/sph_pcisph_control.wgsl"),
    ),
    (
        "sph_pcisph_accel.wgsl",
        include_str!("../../shaders/sph_pcisph_accel.wgsl"),
    ),
    (
        "sph_integrate.wgsl",
        include_str!("../../shaders/sph_integrate.wgsl"),
    ),
    (
        "raycast_prepare.wgsl",
        include_str!("../../shaders/raycast_prepare.wgsl"),
    ),
    (
        "raycast_frame.wgsl",
        include_str!("../../shaders/raycast_frame.wgsl"),
    ),
    (
        "raycast_grid.wgsl",
        include_str!("../../shaders/raycast_grid.wgsl"),
    ),
    (
        "raycast_scan.wgsl",
        include_str!("../../shaders/raycast_scan.wgsl"),
    ),
    (
        "raycast_compact.wgsl",
        include_str!("../../shaders/raycast_compact.wgsl"),
    ),
    (
        "raycast_analyse.wgsl",
        include_str!("../../shaders/raycast_analyse.wgsl"),
    ),
    (
        "raycast_greedy.wgsl",
        include_str!("../../shaders/raycast_greedy.wgsl"),
    ),
    (
        "raycast_march.wgsl",
        include_str!("../../shaders/raycast_march.wgsl"),
    ),
    (
        "raycast_composite.wgsl",
        include_str!("../../shaders/raycast_composite.wgsl"),
    ),
    (
        "common/air.wgsl",
        include_str!("../../shaders/common/air.wgsl"),
    ),
    (
        "common/phase_chart.wgsl",
        include_str!("../../shaders/common/phase_chart.wgsl"),
    ),
    (
        "common/phase_air_cells.wgsl",
        include_str!("../../shaders/common/phase_air_cells.wgsl"),
    ),
    (
        "common/phase_liquid_near.wgsl",
        include_str!("../../shaders/common/phase_liquid_near.wgsl"),
    ),
    (
        "common/phase_emit.wgsl",
        include_str!("../../shaders/common/phase_emit.wgsl"),
    ),
    (
        "phase_emit_select.wgsl",
        include_str!("../../shaders/phase_emit_select.wgsl"),
    ),
    (
        "phase_emit_scan.wgsl",
        include_str!("../../shaders/phase_emit_scan.wgsl"),
    ),
    (
        "phase_emit_write.wgsl",
        include_str!("../../shaders/phase_emit_write.wgsl"),
    ),
    (
        "phase_emit_take.wgsl",
        include_str!("../../shaders/phase_emit_take.wgsl"),
    ),
    (
        "phase_texel_contact.wgsl",
        include_str!("../../shaders/phase_texel_contact.wgsl"),
    ),
    (
        "phase_texel_temperature.wgsl",
        include_str!("../../shaders/phase_texel_temperature.wgsl"),
    ),
    (
        "common/rigid_film.wgsl",
        include_str!("../../shaders/common/rigid_film.wgsl"),
    ),
    ("rigid.wgsl", include_str!("../../shaders/rigid.wgsl")),
    (
        "air_render.wgsl",
        include_str!("../../shaders/air_render.wgsl"),
    ),
    (
        "air_render_feathers.wgsl",
        include_str!("../../shaders/air_render_feathers.wgsl"),
    ),
    (
        "common/air_sample.wgsl",
        include_str!("../../shaders/common/air_sample.wgsl"),
    ),
    (
        "common/air_cg.wgsl",
        include_str!("../../shaders/common/air_cg.wgsl"),
    ),
    (
        "air_divergence.wgsl",
        include_str!("../../shaders/air_divergence.wgsl"),
    ),
    (
        "air_cg_vector.wgsl",
        include_str!("../../shaders/air_cg_vector.wgsl"),
    ),
    (
        "air_cg_control.wgsl",
        include_str!("../../shaders/air_cg_control.wgsl"),
    ),
    (
        "air_mg_coef.wgsl",
        include_str!("../../shaders/air_mg_coef.wgsl"),
    ),
    (
        "air_mg_vcycle.wgsl",
        include_str!("../../shaders/air_mg_vcycle.wgsl"),
    ),
    (
        "air_project.wgsl",
        include_str!("../../shaders/air_project.wgsl"),
    ),
    (
        "air_boundary.wgsl",
        include_str!("../../shaders/air_boundary.wgsl"),
    ),
    ("air_curl.wgsl", include_str!("../../shaders/air_curl.wgsl")),
    (
        "air_confine.wgsl",
        include_str!("../../shaders/air_confine.wgsl"),
    ),
    (
        "air_forces.wgsl",
        include_str!("../../shaders/air_forces.wgsl"),
    ),
    (
        "common/air_heat.wgsl",
        include_str!("../../shaders/common/air_heat.wgsl"),
    ),
    (
        "air_heat_args.wgsl",
        include_str!("../../shaders/air_heat_args.wgsl"),
    ),
    (
        "air_heat_cells.wgsl",
        include_str!("../../shaders/air_heat_cells.wgsl"),
    ),
    (
        "air_heat_particles.wgsl",
        include_str!("../../shaders/air_heat_particles.wgsl"),
    ),
    (
        "air_heat_commit.wgsl",
        include_str!("../../shaders/air_heat_commit.wgsl"),
    ),
    (
        "air_step_args.wgsl",
        include_str!("../../shaders/air_step_args.wgsl"),
    ),
    (
        "air_classify.wgsl",
        include_str!("../../shaders/air_classify.wgsl"),
    ),
    (
        "air_advect.wgsl",
        include_str!("../../shaders/air_advect.wgsl"),
    ),
    (
        "air_conserve.wgsl",
        include_str!("../../shaders/air_conserve.wgsl"),
    ),
    (
        "air_diffuse.wgsl",
        include_str!("../../shaders/air_diffuse.wgsl"),
    ),
    (
        "air_advect_commit.wgsl",
        include_str!("../../shaders/air_advect_commit.wgsl"),
    ),
    (
        "air_cg_reset.wgsl",
        include_str!("../../shaders/air_cg_reset.wgsl"),
    ),
    (
        "air_regions.wgsl",
        include_str!("../../shaders/air_regions.wgsl"),
    ),
    (
        "common/phase.wgsl",
        include_str!("../../shaders/common/phase.wgsl"),
    ),
    (
        "phase_texel_estimate.wgsl",
        include_str!("../../shaders/phase_texel_estimate.wgsl"),
    ),
    (
        "phase_texel_cell_balance.wgsl",
        include_str!("../../shaders/phase_texel_cell_balance.wgsl"),
    ),
    (
        "phase_texel_update.wgsl",
        include_str!("../../shaders/phase_texel_update.wgsl"),
    ),
    (
        "phase_texel_cell_update.wgsl",
        include_str!("../../shaders/phase_texel_cell_update.wgsl"),
    ),
    (
        "phase_evap_particles.wgsl",
        include_str!("../../shaders/phase_evap_particles.wgsl"),
    ),
    (
        "phase_evap_cells.wgsl",
        include_str!("../../shaders/phase_evap_cells.wgsl"),
    ),
];

/// Every table of compiled-in WGSL (one: `include_str!` of a pass's file here keeps `gpu`
/// independent of the modules that own the passes).
pub const TABLES: &[&[(&str, &str)]] = &[FILES];

/// Every compiled-in WGSL file, as (path relative to `shaders/`, text).
pub fn all_files() -> impl Iterator<Item = &'static (&'static str, &'static str)> {
    TABLES.iter().flat_map(|t| t.iter())
}

/// A Rust constant that WGSL uses, written into the prelude of every pass composed with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constant {
    pub name: &'static str,
    pub value: ConstValue,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConstValue {
    U32(u32),
    F32(f32),
}

impl Constant {
    pub const fn u32(name: &'static str, value: u32) -> Self {
        Self {
            name,
            value: ConstValue::U32(value),
        }
    }

    pub const fn f32(name: &'static str, value: f32) -> Self {
        Self {
            name,
            value: ConstValue::F32(value),
        }
    }

    /// The WGSL declaration, e.g. `const WG: u32 = 64u;`.
    pub fn declaration(&self) -> String {
        match self.value {
            ConstValue::U32(v) => format!("const {}: u32 = {v}u;", self.name),
            // Debug formatting keeps every digit f32 needs ("0.001", "1e-10").
            ConstValue::F32(v) => format!("const {}: f32 = {v:?}f;", self.name),
        }
    }
}

/// Why a pass's source could not be put together.
#[derive(Debug, thiserror::Error)]
pub enum ShaderError {
    #[error("no compiled-in shader `{0}`")]
    UnknownFile(String),
    #[error("{file}: unknown include `{include}`")]
    UnknownInclude { file: String, include: String },
    #[error("{file}: the constant {name} is given twice to the prelude")]
    DuplicateConstant { file: String, name: String },
    #[error("{file}: the constant {name} = {value} is not a finite f32")]
    NonFinite {
        file: String,
        name: String,
        value: f32,
    },
    #[error("{file} (entry `{entry}`): {what}")]
    Binding {
        file: String,
        entry: String,
        what: String,
    },
    #[error("{file} does not parse or validate: {message}")]
    Invalid { file: String, message: String },
}

/// The compiled-in text of `file` (a path relative to `shaders/`).
pub fn file(name: &str) -> Result<&'static str, ShaderError> {
    all_files()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
        .ok_or_else(|| ShaderError::UnknownFile(name.to_string()))
}

/// `file` composed from the compiled-in sources behind a prelude of `constants`.
pub fn source(name: &str, constants: &[Constant]) -> Result<String, ShaderError> {
    compose_with(name, file(name)?, constants, &|p| {
        file(p).ok().map(str::to_string)
    })
}

/// The prelude of `constants` followed by `text` with its `//!include PATH` lines replaced by
/// `lookup(PATH)`, each piece once however deep it is included.
pub fn compose_with(
    name: &str,
    text: &str,
    constants: &[Constant],
    lookup: &dyn Fn(&str) -> Option<String>,
) -> Result<String, ShaderError> {
    let mut out = String::with_capacity(text.len() * 2);
    out.push_str("// Prelude: constants generated from Rust (gpu::shaders::Constant).\n");
    for (i, c) in constants.iter().enumerate() {
        if constants[..i].iter().any(|d| d.name == c.name) {
            return Err(ShaderError::DuplicateConstant {
                file: name.to_string(),
                name: c.name.to_string(),
            });
        }
        if let ConstValue::F32(v) = c.value {
            if !v.is_finite() {
                return Err(ShaderError::NonFinite {
                    file: name.to_string(),
                    name: c.name.to_string(),
                    value: v,
                });
            }
        }
        out.push_str(&c.declaration());
        out.push('\n');
    }
    let mut seen = Vec::new();
    include_into(name, text, lookup, &mut seen, &mut out)?;
    Ok(out)
}

fn include_into(
    name: &str,
    text: &str,
    lookup: &dyn Fn(&str) -> Option<String>,
    seen: &mut Vec<String>,
    out: &mut String,
) -> Result<(), ShaderError> {
    for line in text.lines() {
        if let Some(path) = line.trim().strip_prefix("//!include ") {
            let path = path.trim();
            if seen.iter().any(|p| p == path) {
                continue;
            }
            seen.push(path.to_string());
            let piece = lookup(path).ok_or_else(|| ShaderError::UnknownInclude {
                file: name.to_string(),
                include: path.to_string(),
            })?;
            include_into(path, &piece, lookup, seen, out)?;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_include_used_twice_at_any_depth_is_included_once() {
        let pieces = |p: &str| match p {
            "a.wgsl" => Some("//!include b.wgsl\nfn a() {}".to_string()),
            "b.wgsl" => Some("fn b() {}".to_string()),
            "c.wgsl" => Some("//!include b.wgsl\n//!include a.wgsl\nfn c() {}".to_string()),
            _ => None,
        };
        let text = "//!include c.wgsl\n//!include a.wgsl\n//!include b.wgsl\nfn main() {}";
        let out = compose_with("main.wgsl", text, &[], &pieces).unwrap();
        assert_eq!(out.matches("fn b()").count(), 1, "{out}");
        assert_eq!(out.matches("fn a()").count(), 1, "{out}");
        assert_eq!(out.matches("fn c()").count(), 1, "{out}");
        assert!(matches!(
            compose_with("m.wgsl", "//!include nope.wgsl", &[], &pieces),
            Err(ShaderError::UnknownInclude { .. })
        ));
    }

    #[test]
    fn the_prelude_declares_each_constant_once() {
        let c = [Constant::u32("WG", 64), Constant::f32("EPS", 1e-3)];
        let out = compose_with("m.wgsl", "fn f() {}", &c, &|_| None).unwrap();
        assert!(out.contains("const WG: u32 = 64u;"), "{out}");
        assert!(out.contains("const EPS: f32 = 0.001f;"), "{out}");
        let twice = [Constant::u32("WG", 64), Constant::u32("WG", 32)];
        assert!(matches!(
            compose_with("m.wgsl", "", &twice, &|_| None),
            Err(ShaderError::DuplicateConstant { .. })
        ));
        assert!(matches!(
            compose_with("m.wgsl", "", &[Constant::f32("X", f32::NAN)], &|_| None),
            Err(ShaderError::NonFinite { .. })
        ));
    }
}
