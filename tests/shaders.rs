//! Every WGSL file in shaders/ parses and validates with naga, and every `#[repr(C)]` GPU struct
//! matches its WGSL twin in size and member offsets.

use std::mem::{offset_of, size_of};
use std::path::Path;

use sphlux::gpu::shaders::{ConstValue, Constant};
use sphlux::render::raycast::gpu_types::{
    wgsl_constants as raycast_constants, DEFAULT_BUNDLE, DEFAULT_SAMPLES,
};

use sphlux::feathers::gpu_types::{StreamVertex, TraceParams};
use sphlux::render::bounds::BoundsParams;
use sphlux::render::feathers::DrawParams;
use sphlux::render::particles::{CameraUniform, ParticleParams};
use sphlux::render::raycast::gpu_types::{FrameCounters, FrameInfo, RaycastParams};
use sphlux::sim::gpu_types::{MaterialGpu, ReduceGpu, SimParams, StepState};

/// The prelude constants a pass is composed with at run time, by its owner.
fn constants_for(file: &str) -> Vec<Constant> {
    let name = file.rsplit('/').next().unwrap_or(file);
    if name.starts_with("sph_") {
        sphlux::sim::gpu_types::WGSL_CONSTANTS.to_vec()
    } else if name.starts_with("raycast_") {
        raycast_constants(DEFAULT_BUNDLE, DEFAULT_SAMPLES)
    } else if name == "feathers_draw.wgsl" {
        sphlux::render::feathers::wgsl_constants()
    } else if name.starts_with("feathers_") {
        sphlux::feathers::gpu::wgsl_constants()
    } else if name == "air_render_feathers.wgsl" {
        sphlux::feathers::gpu::air_trace_constants()
    } else if name.starts_with("air_") {
        sphlux::air::wgsl_constants()
    } else if name == "rigid.wgsl" {
        sphlux::render::rigid::wgsl_constants()
    } else if name.starts_with("phase_emit") || name == "phase_texel_contact.wgsl" {
        sphlux::phase::gpu::emit::wgsl_constants()
    } else if name.starts_with("phase_adjust") {
        sphlux::phase::adjust::wgsl_constants()
    } else if name == "phase_texel_temperature.wgsl" {
        sphlux::phase::gpu::texel_temperature::CONSTANTS.to_vec()
    } else if name.starts_with("phase_") {
        sphlux::phase::wgsl_constants()
    } else if name == "live_args.wgsl" {
        sphlux::gpu::live::WGSL_CONSTANTS.to_vec()
    } else {
        Vec::new()
    }
}

/// Every constant list that reaches a prelude.
fn all_constants() -> Vec<Constant> {
    let mut all = sphlux::sim::gpu_types::WGSL_CONSTANTS.to_vec();
    all.extend(raycast_constants(DEFAULT_BUNDLE, DEFAULT_SAMPLES));
    all.extend(sphlux::render::feathers::wgsl_constants());
    all.extend(sphlux::gpu::live::WGSL_CONSTANTS.iter().copied());
    all.extend(sphlux::air::wgsl_constants());
    all.extend(sphlux::phase::adjust::wgsl_constants());
    all.extend(sphlux::phase::gpu::CONSTANTS.iter().copied());
    all.extend(
        sphlux::phase::gpu::texel_temperature::CONSTANTS
            .iter()
            .copied(),
    );
    all.extend(sphlux::render::rigid::wgsl_constants());
    all
}

/// Reads a WGSL file behind its prelude, with its `//!include` pieces resolved from the files
/// in shaders/.
fn composed(path: &Path) -> Result<String, String> {
    let src = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    sphlux::gpu::shaders::compose_with(&name, &src, &constants_for(&name), &|p: &str| {
        std::fs::read_to_string(root.join(p)).ok()
    })
    .map_err(|e| e.to_string())
}

fn validate(path: &Path) -> Result<naga::Module, String> {
    let src = composed(path)?;
    validate_source(&src)
}

fn validate_source(src: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(src).map_err(|e| e.emit_to_string(src))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(src))?;
    Ok(module)
}

fn shader_files() -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut files = Vec::new();
    let mut dirs = vec![dir.clone()];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).expect("shaders/ exists").flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "wgsl") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_shader_validates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    // Passes at the top validate with their prelude and includes; shared pieces (common/) are
    // checked through the passes that include them, and each must be included somewhere.
    let files = shader_files();
    assert!(
        files.len() >= 3,
        "expected the passes and common/ pieces in {}",
        dir.display()
    );
    let (passes, common): (Vec<_>, Vec<_>) = files.iter().partition(|f| f.parent() == Some(&dir));
    let failures: Vec<String> = passes
        .iter()
        .filter_map(|f| validate(f).err().map(|e| format!("{}:\n{e}", f.display())))
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    let sources: Vec<String> = files
        .iter()
        .map(|f| std::fs::read_to_string(f).unwrap())
        .collect();
    for piece in common {
        let name = piece
            .strip_prefix(&dir)
            .unwrap()
            .to_string_lossy()
            .to_string();
        assert!(
            sources
                .iter()
                .any(|s| s.contains(&format!("//!include {name}"))),
            "{name} is included by no pass"
        );
    }
}

#[test]
fn every_bundle_and_sample_variant_validates() {
    // The ray caster builds one pipeline per (D_xy, D_z) the settings allow: each composes.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    for (bundle, samples) in [(4, 8), (8, 16), (16, 32), (16, 2)] {
        for file in [
            "raycast_grid.wgsl",
            "raycast_analyse.wgsl",
            "raycast_march.wgsl",
        ] {
            let src = std::fs::read_to_string(dir.join(file)).unwrap();
            let text = sphlux::gpu::shaders::compose_with(
                file,
                &src,
                &raycast_constants(bundle, samples),
                &|p: &str| std::fs::read_to_string(dir.join(p)).ok(),
            )
            .unwrap();
            assert!(text.contains(&format!("const BUNDLE: u32 = {bundle}u;")));
            validate_source(&text).unwrap_or_else(|e| panic!("{file} at {bundle}/{samples}: {e}"));
        }
    }
}

#[test]
fn no_shader_declares_a_rust_constant_itself() {
    // A constant that Rust owns reaches WGSL only through the prelude: a shader that declares
    // one itself (a stale copy that could disagree) fails here, and so does a prelude value
    // that differs from its Rust constant.
    let all = all_constants();
    for f in shader_files() {
        let text = std::fs::read_to_string(&f).unwrap();
        for c in &all {
            for pattern in [format!("const {}:", c.name), format!("const {} ", c.name)] {
                assert!(
                    !text.contains(&pattern),
                    "{} declares {} itself; it comes from the prelude",
                    f.display(),
                    c.name
                );
            }
        }
    }
    use sphlux::sim::gpu_types as sim;
    let value = |list: &[Constant], name: &str| {
        list.iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("{name} is in no prelude"))
            .value
    };
    let u = ConstValue::U32;
    let s = sim::WGSL_CONSTANTS;
    assert_eq!(value(s, "WG"), u(sim::WORKGROUP));
    assert_eq!(value(s, "ARGS_ACCEL"), u(sim::args::ACCEL as u32 / 4));
    assert_eq!(value(s, "FAILURE_TOO_FAST"), u(sim::failure::TOO_FAST));
    let r = raycast_constants(4, 32);
    assert_eq!(value(&r, "BUNDLE"), u(4));
    assert_eq!(value(&r, "SAMPLES"), u(32));
    assert_eq!(
        value(&r, "RC_CLIP"),
        u(sphlux::render::raycast::gpu_types::RC_CLIP)
    );
    let f = sphlux::feathers::gpu::wgsl_constants();
    assert_eq!(value(&f, "SIDES"), u(sphlux::feathers::gpu::TUBE_SIDES));
    assert_eq!(
        value(&f, "BARB_LENGTH"),
        ConstValue::F32(sphlux::feathers::barbs::BARB_LENGTH as f32)
    );
}

#[test]
fn compiled_in_sources_match_files() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let table: Vec<_> = sphlux::gpu::shaders::all_files().collect();
    for (name, source) in &table {
        let file = std::fs::read_to_string(dir.join(name)).unwrap();
        assert_eq!(&file, source, "{name} differs from its compiled-in copy");
    }
    // Every file under shaders/ is compiled in.
    for f in shader_files() {
        let name = f.strip_prefix(&dir).unwrap().to_string_lossy().to_string();
        assert!(
            table.iter().any(|(n, _)| *n == name),
            "{name} is not in any of gpu::shaders::TABLES"
        );
    }
}

/// Size and (name, offset) of every member of WGSL struct `name`.
fn wgsl_layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    for (_, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                return (
                    *span,
                    members
                        .iter()
                        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                        .collect(),
                );
            }
        }
    }
    panic!("struct {name} not found in WGSL");
}

macro_rules! assert_layout {
    ($module:expr, $wgsl:literal, $rust:ty, [$($field:ident),* $(,)?]) => {{
        let (size, members) = wgsl_layout($module, $wgsl);
        assert_eq!(size as usize, size_of::<$rust>(), "size of {} vs WGSL {}", stringify!($rust), $wgsl);
        let rust: Vec<(String, u32)> = vec![$((stringify!($field).to_string(), offset_of!($rust, $field) as u32)),*];
        assert_eq!(members, rust, "members of {} vs WGSL {}", stringify!($rust), $wgsl);
    }};
}

#[test]
fn gpu_structs_match_wgsl() {
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/particles.wgsl")).unwrap();
    assert_layout!(&module, "Camera", CameraUniform, [view, proj, viewport]);
    assert_layout!(
        &module,
        "ParticleParams",
        ParticleParams,
        [radius, quantity, range_min, range_max, light, shading]
    );
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/bounds.wgsl")).unwrap();
    assert_layout!(&module, "Camera", CameraUniform, [view, proj, viewport]);
    assert_layout!(&module, "BoundsParams", BoundsParams, [color]);

    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/sph_time_step.wgsl"))
            .unwrap();
    assert_layout!(
        &module,
        "Material",
        MaterialGpu,
        [
            rest_density,
            viscosity,
            surface_tension,
            adhesion,
            diffusivity,
            heat_conductivity,
            heat_capacity,
            _pad
        ]
    );
    assert_layout!(
        &module,
        "SimParams",
        SimParams,
        [
            grid_origin,
            h,
            grid_dims,
            cell_count,
            domain_min,
            rest_volume,
            domain_max,
            spacing,
            gravity,
            particle_count,
            boundary_count,
            eta,
            min_iterations,
            max_iterations,
            dt_min,
            dt_max,
            cfl_velocity,
            cfl_acceleration,
            delta_dt2,
            speed_limit,
            material_count,
            partial_count,
            scan_blocks,
            particle_groups_x,
            particle_groups_y,
            cell_groups_x,
            cell_groups_y,
            pressure_gradient_scale,
            max_density_error,
            boundary_conducts,
            boundary_origin,
            boundary_step,
            central_center,
            central_strength,
            stirrer_center,
            stirrer_strength,
            stirrer_axis,
            stirrer_radius,
            dye_center,
            dye_radius,
            central_softening,
            dye_value,
            body_flags,
            rigid_stable_dt,
            materials
        ]
    );
    assert_layout!(
        &module,
        "StepState",
        StepState,
        [
            dt,
            time,
            target_time,
            iteration,
            avg_error,
            max_error,
            done,
            step,
            total_iterations,
            last_iterations,
            failure,
            failed_step,
            clamped_total,
            v_max,
            a_max,
            stepping,
            recorded_iterations,
            capped_steps,
            peak_iterations,
            dt_scale,
            next_targets,
            pinned_streak,
            pinned_steps,
            unconverged_streak,
            unconverged_steps,
            clamped_streak,
            all_clamped_steps
        ]
    );
    assert_layout!(
        &module,
        "Reduce",
        ReduceGpu,
        [v_max, a_max, clamped, bad, err_max, _pad0, _pad1, _pad2]
    );
}

#[test]
fn a_broken_shader_is_rejected() {
    // The validator above must be able to fail: a type error in otherwise valid WGSL.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.wgsl");
    std::fs::write(
        &bad,
        "@fragment fn fs() -> @location(0) vec4<f32> { return vec3(1.0); }",
    )
    .unwrap();
    assert!(validate(&bad).is_err());
}

#[test]
fn raycast_structs_match_wgsl() {
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/raycast_march.wgsl"))
            .unwrap();
    assert_layout!(
        &module,
        "RaycastParams",
        RaycastParams,
        [
            view,
            size,
            bundles,
            tan_half,
            h,
            inv_h2,
            grid_h,
            max_depth_cells,
            pair_capacity,
            near_clip,
            log_step,
            quantity,
            range_min,
            range_scale,
            absorption,
            error_tolerance,
            relax,
            flags,
            background,
            _pad0,
            surface_color,
            surface_h,
            light,
            surface_inv_h2,
            surface_iso,
            surface_opacity,
            ambient,
            specular
        ]
    );
    assert_layout!(
        &module,
        "FrameInfo",
        FrameInfo,
        [
            near,
            far,
            log_ratio,
            depth_cells,
            samples,
            cell_count,
            scan_blocks,
            _pad
        ]
    );
    assert_layout!(
        &module,
        "FrameCounters",
        FrameCounters,
        [
            depth_min,
            depth_max,
            pairs,
            bundle_samples,
            particle_reads,
            non_empty_cells,
            march_unfinished,
            march_dispatches
        ]
    );
}

#[test]
fn feather_structs_match_wgsl() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let trace = validate(&dir.join("feathers_trace.wgsl")).unwrap();
    let draw = validate(&dir.join("feathers_draw.wgsl")).unwrap();
    for module in [&trace, &draw] {
        assert_layout!(
            module,
            "StreamVertex",
            StreamVertex,
            [
                position,
                concentration,
                velocity,
                time,
                advective,
                _pad0,
                diffusive,
                _pad1
            ]
        );
    }
    assert_layout!(
        &trace,
        "TraceParams",
        TraceParams,
        [
            seed_center,
            seed_count,
            seed_u,
            resolution_x,
            seed_v,
            resolution_y,
            step,
            steps,
            kind,
            max_diffusive_speed,
            stagnation_speed,
            min_coverage,
            _pad0,
            _pad1
        ]
    );
    assert_layout!(
        &draw,
        "DrawParams",
        DrawParams,
        [
            view,
            proj,
            light,
            ambient,
            base_color,
            specular,
            tube_radius,
            concentration_ref,
            arrow_period,
            barb_scale,
            epsilon,
            max_diffusive_speed,
            kind,
            flags,
            size,
            max_points,
            seed_count
        ]
    );
}

#[test]
fn air_structs_match_wgsl() {
    use sphlux::air::gpu_types::AirGridGpu;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let src = "//!include common/air.wgsl\n\
        @group(0) @binding(0) var<uniform> grid: AirGrid;\n\
        @group(0) @binding(1) var<uniform> params: AirParams;\n\
        @group(0) @binding(2) var<storage, read> inlets: array<AirInlet>;\n\
        @compute @workgroup_size(1) fn main() {\n\
            _ = air_cell_index(grid, vec3<u32>(0u)) + params.inlet_count + inlets[0].shape;\n\
        }\n";
    let src = sphlux::gpu::shaders::compose_with(
        "air_layout_probe.wgsl",
        src,
        &sphlux::air::wgsl_constants(),
        &|p: &str| std::fs::read_to_string(root.join(p)).ok(),
    )
    .unwrap();
    let module = validate_source(&src).unwrap();
    assert_layout!(
        &module,
        "AirParams",
        sphlux::air::gpu_types::AirParamsGpu,
        [
            gravity,
            alpha,
            beta,
            ambient_temperature,
            ambient_vapour,
            vorticity,
            heat_diffusivity,
            vapour_diffusivity,
            density,
            pressure_tolerance,
            pressure_max_iterations,
            inlet_count,
            _pad0,
            _pad1
        ]
    );
    assert_layout!(
        &module,
        "AirInlet",
        sphlux::air::gpu_types::AirInletGpu,
        [
            a,
            shape,
            b,
            radius,
            velocity,
            temperature,
            vapour,
            _pad0,
            _pad1,
            _pad2
        ]
    );
    assert_layout!(
        &module,
        "AirGrid",
        AirGridGpu,
        [
            origin,
            dx,
            dims,
            cell_count,
            open_faces,
            k,
            face_count_x,
            face_count_y
        ]
    );
}

#[test]
fn phase_chart_struct_matches_wgsl() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let src = "//!include common/phase_chart.wgsl\n\
        @group(0) @binding(0) var<storage, read> charts: array<Chart>;\n\
        @compute @workgroup_size(1) fn main() {\n\
            _ = chart_point(charts[0], vec2<f32>(0.5)) + chart_normal(charts[0], vec2<f32>(0.5));\n\
            _ = chart_texel(charts[0], vec2<f32>(0.5));\n\
        }\n";
    let src = sphlux::gpu::shaders::compose_with(
        "phase_chart_layout_probe.wgsl",
        src,
        &[],
        &|p: &str| std::fs::read_to_string(root.join(p)).ok(),
    )
    .unwrap();
    let module = validate_source(&src).unwrap();
    assert_layout!(
        &module,
        "Chart",
        sphlux::phase::chart::GpuChart,
        [a, kind, b, nu, c, nv, d, offset, r0, r1, outward, boundary]
    );
}

#[test]
fn phase_texel_temperature_params_match_wgsl() {
    let module = validate(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/phase_texel_temperature.wgsl"),
    )
    .unwrap();
    assert_layout!(
        &module,
        "TexelTemperatureParams",
        sphlux::phase::gpu::texel_temperature::TexelTemperatureParams,
        [texel_count, _pad0, _pad1, _pad2]
    );
}

#[test]
fn rigid_structs_match_wgsl() {
    use sphlux::render::rigid::{RigidChartDraw, RigidParams, RigidStyle};
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/rigid.wgsl")).unwrap();
    assert_layout!(
        &module,
        "RigidParams",
        RigidParams,
        [
            view,
            proj,
            light,
            ambient,
            fog_color,
            specular,
            roughness,
            trail_look,
            time,
            trail_time,
            reference_film,
            flags,
            size,
            _pad
        ]
    );
    assert_layout!(
        &module,
        "RigidStyle",
        RigidStyle,
        [color, flags, centre, _pad]
    );
    assert_layout!(&module, "RigidChartDraw", RigidChartDraw, [tess, _pad]);
    assert_layout!(
        &module,
        "Chart",
        sphlux::phase::chart::GpuChart,
        [a, kind, b, nu, c, nv, d, offset, r0, r1, outward, boundary]
    );
}

#[test]
fn air_pressure_structs_match_wgsl() {
    use sphlux::air::gpu::projection::{CgConfigGpu, CgStateGpu, MgLevelGpu};
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/air_cg_control.wgsl"))
            .unwrap();
    assert_layout!(
        &module,
        "AirCgState",
        CgStateGpu,
        [
            iteration,
            done,
            converged,
            singular,
            solvable,
            rhs_mean,
            phi_mean,
            bb,
            rr,
            rz,
            alpha,
            beta,
            relative_residual,
            recorded,
            _pad0,
            _pad1
        ]
    );
    assert_layout!(
        &module,
        "AirCgConfig",
        CgConfigGpu,
        [recorded, partial_count, level_count, _pad0]
    );
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/air_mg_vcycle.wgsl"))
            .unwrap();
    assert_layout!(
        &module,
        "AirMgLevel",
        MgLevelGpu,
        [dims, cell_count, fine_dims, fine_count]
    );
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/air_regions.wgsl")).unwrap();
    assert_layout!(
        &module,
        "AirRegionConfig",
        sphlux::air::gpu::projection::RegionConfigGpu,
        [region_count, chunk_count, cell_count, _pad0]
    );
}

#[test]
fn air_forces_structs_match_wgsl() {
    use sphlux::air::gpu::classify::ClassifyParamsGpu;
    use sphlux::air::gpu::forces::FaceAxisGpu;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let classify = validate(&dir.join("air_classify.wgsl")).unwrap();
    assert_layout!(
        &classify,
        "ClassifyParams",
        ClassifyParamsGpu,
        [sph_dims, _pad]
    );
    for file in ["air_forces.wgsl", "air_boundary.wgsl"] {
        let module = validate(&dir.join(file)).unwrap();
        assert_layout!(
            &module,
            "FaceAxis",
            FaceAxisGpu,
            [axis, _pad0, _pad1, _pad2]
        );
    }
}

#[test]
fn air_render_structs_match_wgsl() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let module = validate(&dir.join("air_render.wgsl")).unwrap();
    assert_layout!(
        &module,
        "AirRenderParams",
        sphlux::render::air::AirRenderParams,
        [
            inv_view_proj,
            size,
            quantity,
            max_steps,
            range_min,
            range_max,
            absorption,
            step
        ]
    );
    // The air trace's copy of the feathers' trace parameters and stream vertices.
    let module = validate(&dir.join("air_render_feathers.wgsl")).unwrap();
    assert_layout!(
        &module,
        "TraceParams",
        TraceParams,
        [
            seed_center,
            seed_count,
            seed_u,
            resolution_x,
            seed_v,
            resolution_y,
            step,
            steps,
            kind,
            max_diffusive_speed,
            stagnation_speed,
            min_coverage,
            _pad0,
            _pad1
        ]
    );
    assert_layout!(
        &module,
        "StreamVertex",
        StreamVertex,
        [
            position,
            concentration,
            velocity,
            time,
            advective,
            _pad0,
            diffusive,
            _pad1
        ]
    );
}

#[test]
fn air_heat_structs_match_wgsl() {
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/air_heat_cells.wgsl"))
            .unwrap();
    assert_layout!(
        &module,
        "HeatParams",
        sphlux::air::gpu::heat::HeatParamsGpu,
        [
            sph_origin,
            h,
            sph_dims,
            material_count,
            cell_capacity,
            air_conductivity,
            area_scale,
            max_fraction,
            boundary_origin,
            rigid_area,
            boundary_step,
            rigid,
            rigid_count,
            _pad1,
            materials
        ]
    );
}

#[test]
fn append_structs_match_wgsl() {
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/sph_append.wgsl")).unwrap();
    assert_layout!(
        &module,
        "AppendRequest",
        sphlux::sim::gpu::append::AppendRequest,
        [
            position,
            velocity,
            material,
            temperature,
            concentration,
            _pad0,
            _pad1
        ]
    );
    assert_layout!(
        &module,
        "AppendCounters",
        sphlux::sim::gpu::append::AppendCounters,
        [base, accepted, appended_total, dropped_total]
    );
}

#[test]
fn phase_adjust_structs_match_wgsl() {
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/phase_adjust_propose.wgsl"))
            .unwrap();
    assert_layout!(
        &module,
        "AdjustParams",
        sphlux::phase::adjust::gpu::AdjustParamsGpu,
        [
            grid_origin,
            h,
            grid_dims,
            cell_count,
            radius,
            threshold,
            enabled,
            _pad
        ]
    );
}

#[test]
fn phase_contact_params_match_wgsl() {
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/phase_texel_contact.wgsl"))
            .unwrap();
    assert_layout!(
        &module,
        "ContactParams",
        sphlux::phase::gpu::contact::ContactParamsGpu,
        [texel_count, radius, wetting_time, _pad0]
    );
}

#[test]
fn phase_emit_struct_matches_wgsl() {
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/phase_emit_select.wgsl"))
            .unwrap();
    assert_layout!(
        &module,
        "EmitParams",
        sphlux::phase::gpu::emit::EmitParamsGpu,
        [
            particle_mass,
            emit_weight,
            wetting_time,
            contact_radius,
            seed_count,
            texel_count,
            material,
            scan_blocks
        ]
    );
}

#[test]
fn phase_structs_match_wgsl() {
    let module =
        validate(&Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/phase_evap_cells.wgsl"))
            .unwrap();
    assert_layout!(
        &module,
        "PhaseParams",
        sphlux::phase::gpu::texels::PhaseParamsGpu,
        [
            a,
            b,
            cell_volume,
            min_weight,
            texel_count,
            compensate,
            particle_mass,
            area_scale
        ]
    );
    assert_layout!(
        &module,
        "PhaseSphGrid",
        sphlux::phase::gpu::particles::PhaseSphGridGpu,
        [origin, h, dims, _pad0]
    );
}
