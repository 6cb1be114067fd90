//! The defaults are written once, in the `Default` impls (and the `#[serde(default = …)]`
//! functions of enum variants and camera keyframes); the doc comment of every field that has a
//! default names it ("Default 0.02.", "Default [0, -9.81, 0].", "Default absent."), and this
//! test holds the two together: it reads the doc comments from the source files and compares
//! each named value with the serialized default.
//!
//! A documented value is TOML; `absent` and `none` mean the field is left out. Tables compare
//! the keys they name (`[{ name = "water" }]` checks the name of the one default material).

use std::collections::{BTreeMap, BTreeSet};

use serde::Serialize;
use serde_json::Value;

use super::*;

/// Source files whose types make up the settings tree.
const SOURCES: &[(&str, &str)] = &[
    ("settings/mod.rs", include_str!("mod.rs")),
    ("settings/simulation.rs", include_str!("simulation.rs")),
    ("settings/fluids.rs", include_str!("fluids.rs")),
    ("settings/boundaries.rs", include_str!("boundaries.rs")),
    ("settings/render.rs", include_str!("render.rs")),
    ("settings/feathers.rs", include_str!("feathers.rs")),
    ("settings/air.rs", include_str!("air.rs")),
    ("settings/phase.rs", include_str!("phase.rs")),
    ("settings/output.rs", include_str!("output.rs")),
    ("settings/video.rs", include_str!("video.rs")),
    ("settings/view.rs", include_str!("view.rs")),
    ("settings/camera.rs", include_str!("camera.rs")),
    ("camera/path.rs", include_str!("../camera/path.rs")),
];

/// One field as its source declares it.
#[derive(Debug)]
struct Field {
    name: String,
    ty: String,
    /// The doc comment, lines joined by spaces.
    doc: String,
    /// Serde fills it in when it is missing (`#[serde(default)]` on the field or its struct).
    defaulted: bool,
}

/// The fields of every struct and struct-like enum variant (`Boundary::Box`) in `text`.
fn fields_in(text: &str) -> BTreeMap<String, Vec<Field>> {
    let mut out: BTreeMap<String, Vec<Field>> = BTreeMap::new();
    // The struct or variant whose fields come next, its fields' indentation, and whether the
    // whole container is `#[serde(default)]`.
    let mut container: Option<(String, usize, bool)> = None;
    let mut enum_name: Option<String> = None;
    let mut doc: Vec<String> = Vec::new();
    let mut attrs: Vec<String> = Vec::new();
    for line in text.lines() {
        let indent = line.len() - line.trim_start().len();
        let t = line.trim();
        if let Some(d) = t.strip_prefix("///") {
            doc.push(d.trim().to_string());
            continue;
        }
        if t.starts_with("#[") {
            attrs.push(t.to_string());
            continue;
        }
        let serde_default = attrs
            .iter()
            .any(|a| a.starts_with("#[serde(") && a.contains("default"));
        let words: Vec<&str> = t.split_whitespace().collect();
        if indent == 0 {
            container = None;
            enum_name = None;
            if let Some(k) = words.iter().position(|w| *w == "struct") {
                let name = words[k + 1].trim_end_matches('{').to_string();
                container = Some((name, 4, serde_default));
            } else if let Some(k) = words.iter().position(|w| *w == "enum") {
                enum_name = Some(words[k + 1].trim_end_matches('{').to_string());
            }
        } else if let (Some(e), 4, [variant, "{"]) = (&enum_name, indent, words.as_slice()) {
            container = Some((format!("{e}::{variant}"), 8, false));
        } else if let Some((name, field_indent, all_default)) = &container {
            let field = t.strip_prefix("pub ").unwrap_or(t);
            if let (true, Some((ident, ty))) = (indent == *field_indent, field.split_once(": ")) {
                if ident
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c == '_' || c.is_ascii_digit())
                {
                    out.entry(name.clone()).or_default().push(Field {
                        name: ident.to_string(),
                        ty: ty.trim_end_matches(',').to_string(),
                        doc: doc.join(" "),
                        defaulted: *all_default || serde_default,
                    });
                }
            }
        }
        doc.clear();
        attrs.clear();
    }
    out
}

/// What a doc comment says the default is: the text after "Default" up to the end of the value.
fn documented_default(doc: &str) -> Option<String> {
    let at = doc.find("Default ").or_else(|| doc.find("Default:"))?;
    assert!(
        !doc[at + 7..].contains("Default"),
        "names two defaults: {doc}"
    );
    let rest = doc[at + "Default".len()..]
        .trim_start_matches(':')
        .trim_start();
    let (open, close) = match rest.chars().next()? {
        '[' => ('[', ']'),
        '{' => ('{', '}'),
        '"' => {
            let end = rest[1..].find('"')? + 2;
            return Some(rest[..end].to_string());
        }
        _ => {
            let word = rest.split_whitespace().next()?;
            return Some(word.trim_end_matches(['.', ',', ';', ':']).to_string());
        }
    };
    let mut depth = 0;
    for (i, c) in rest.char_indices() {
        if c == open {
            depth += 1;
        } else if c == close {
            depth -= 1;
            if depth == 0 {
                return Some(rest[..=i].to_string());
            }
        }
    }
    None
}

/// `documented` (TOML, or `absent` / `none`) against the serialized default (None: left out).
fn agrees(documented: &str, actual: Option<&Value>) -> Result<(), String> {
    if documented == "absent" || documented == "none" {
        return match actual {
            None | Some(Value::Null) => Ok(()),
            Some(v) => Err(format!(
                "documented {documented}, but the default is {}",
                f32s(v)
            )),
        };
    }
    let table: toml::Table = toml::from_str(&format!("v = {documented}"))
        .map_err(|e| format!("documented \"{documented}\" is not a TOML value: {e}"))?;
    let Some(actual) = actual else {
        return Err(format!(
            "documented {documented}, but the default is left out"
        ));
    };
    if same(&table["v"], actual) {
        Ok(())
    } else {
        Err(format!(
            "documented {documented}, but the default is {}",
            f32s(actual)
        ))
    }
}

fn same(doc: &toml::Value, actual: &Value) -> bool {
    use toml::Value as T;
    match (doc, actual) {
        (T::Boolean(a), Value::Bool(b)) => a == b,
        (T::String(a), Value::String(b)) => a == b,
        // Compared at the precision of the f32 fields.
        (T::Integer(a), Value::Number(b)) => Some(*a as f32) == b.as_f64().map(|b| b as f32),
        (T::Float(a), Value::Number(b)) => Some(*a as f32) == b.as_f64().map(|b| b as f32),
        (T::Array(a), Value::Array(b)) => {
            a.len() == b.len() && a.iter().zip(b).all(|(a, b)| same(a, b))
        }
        (T::Table(a), Value::Object(b)) => {
            a.iter().all(|(k, v)| b.get(k).is_some_and(|b| same(v, b)))
        }
        _ => false,
    }
}

/// `v` with its numbers as the f32 they came from (0.02, not 0.019999999552965164).
fn f32s(v: &Value) -> String {
    match v {
        Value::Number(n) if n.is_f64() => format!("{}", n.as_f64().unwrap() as f32),
        Value::Array(a) => format!("[{}]", a.iter().map(f32s).collect::<Vec<_>>().join(", ")),
        Value::Object(o) => {
            let fields: Vec<String> = o
                .iter()
                .map(|(k, v)| format!("{k} = {}", f32s(v)))
                .collect();
            format!("{{ {} }}", fields.join(", "))
        }
        other => other.to_string(),
    }
}

fn json(v: impl Serialize) -> Value {
    serde_json::to_value(v).unwrap()
}

/// The serialized default of every container whose fields document defaults, and for types
/// without `Default`, the fields given (the required ones).
fn defaults() -> BTreeMap<&'static str, (Value, Vec<&'static str>)> {
    let boundary = |text: &str| -> Value { json(toml::from_str::<Boundary>(text).unwrap()) };
    let box_ = "min = [0, 0, 0]\nmax = [1, 1, 1]\n";
    let mut out = BTreeMap::new();
    for (name, value) in [
        ("Settings", json(Settings::default())),
        ("SimulationSettings", json(SimulationSettings::default())),
        ("CentralGravity", json(CentralGravity::default())),
        ("Stirrer", json(Stirrer::default())),
        ("DyeSource", json(DyeSource::default())),
        ("PressureSettings", json(PressureSettings::default())),
        ("TimeStepSettings", json(TimeStepSettings::default())),
        ("Material", json(Material::default())),
        ("FluidBlock", json(FluidBlock::default())),
        ("RenderSettings", json(RenderSettings::default())),
        ("VolumeSettings", json(VolumeSettings::default())),
        ("SurfaceSettings", json(SurfaceSettings::default())),
        ("AirRenderSettings", json(AirRenderSettings::default())),
        ("RigidRenderSettings", json(RigidRenderSettings::default())),
        ("FeatherSettings", json(FeatherSettings::default())),
        ("SeedPlane", json(SeedPlane::default())),
        ("AirSettings", json(AirSettings::default())),
        ("PhaseSettings", json(PhaseSettings::default())),
        ("TextureSettings", json(TextureSettings::default())),
        ("BuoyancySettings", json(BuoyancySettings::default())),
        ("AirPressureSettings", json(AirPressureSettings::default())),
        ("OutputSettings", json(OutputSettings::default())),
        ("VideoSettings", json(VideoSettings::default())),
        ("ViewSettings", json(ViewSettings::default())),
        ("CameraSettings", json(CameraSettings::default())),
    ] {
        out.insert(name, (value, vec![]));
    }
    let required = [
        (
            "Boundary::Container",
            boundary(&format!("kind = \"container\"\n{box_}")),
            vec!["kind", "min", "max"],
        ),
        (
            "Boundary::Box",
            boundary(&format!("kind = \"box\"\n{box_}")),
            vec!["kind", "min", "max"],
        ),
        (
            "Boundary::Sphere",
            boundary("kind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n"),
            vec!["kind", "center", "radius"],
        ),
        (
            "Boundary::Cup",
            boundary("kind = \"cup\"\nbottom = [0, 0, 0]\nradius = 1\nheight = 1\nwall = 0.5\n"),
            vec!["kind", "bottom", "radius", "height", "wall"],
        ),
        (
            "FieldInit::Checker",
            json(
                toml::from_str::<FieldInit>("kind = \"checker\"\ncell = 1\nlow = 0\nhigh = 1\n")
                    .unwrap(),
            ),
            vec!["kind", "cell", "low", "high"],
        ),
        (
            "AirInletSettings",
            json(
                toml::from_str::<AirInletSettings>(
                    "shape = { kind = \"box\", min = [0, 0, 0], max = [1, 1, 1] }\n",
                )
                .unwrap(),
            ),
            vec!["shape"],
        ),
        (
            "Keyframe",
            json(
                toml::from_str::<crate::camera::Keyframe>(
                    "time = 0\neye = [1, 0, 0]\ntarget = [0, 0, 0]\n",
                )
                .unwrap(),
            ),
            vec!["time", "eye", "target"],
        ),
        (
            "Orbit",
            json(
                toml::from_str::<crate::camera::Orbit>("center = [0, 0, 0]\nradius = 1\n").unwrap(),
            ),
            vec!["center", "radius"],
        ),
    ];
    for (name, value, given) in required {
        out.insert(name, (value, given));
    }
    out
}

/// Containers of camera/path.rs that are not part of the settings tree.
const NOT_SETTINGS: &[&str] = &["CameraPathFile"];

#[test]
fn every_documented_default_is_the_default() {
    let defaults = defaults();
    // Fields typed as another settings struct document their own fields instead.
    let structs: BTreeSet<String> = SOURCES
        .iter()
        .flat_map(|(_, text)| fields_in(text).into_keys())
        .filter(|k| !k.contains("::"))
        .collect();
    let mut problems = Vec::new();
    let mut checked = 0;
    let mut seen = BTreeSet::new();
    for (file, text) in SOURCES {
        for (container, fields) in fields_in(text) {
            if NOT_SETTINGS.contains(&container.as_str()) {
                continue;
            }
            let has_defaults = fields.iter().any(|f| f.defaulted);
            let Some((value, given)) = defaults.get(container.as_str()) else {
                if has_defaults || fields.iter().any(|f| documented_default(&f.doc).is_some()) {
                    problems.push(format!(
                        "{file}: {container} has defaults but no entry in `defaults()`"
                    ));
                }
                continue;
            };
            seen.insert(container.clone());
            // The scan sees every serialized field (a broken scan would check nothing).
            let names: BTreeSet<&str> = fields.iter().map(|f| f.name.as_str()).collect();
            for key in value.as_object().unwrap().keys() {
                if key != "kind" && !names.contains(key.as_str()) {
                    problems.push(format!("{file}: {container}.{key} not found in the source"));
                }
            }
            for f in &fields {
                let at = format!("{file}: {container}.{}", f.name);
                // What serde fills in must agree with what the source says is defaulted.
                let filled_in = !given.contains(&f.name.as_str());
                if f.defaulted != filled_in {
                    problems.push(format!(
                        "{at}: defaulted {} in the source, {filled_in} by serde",
                        f.defaulted
                    ));
                }
                let documented = documented_default(&f.doc);
                if !f.defaulted {
                    if let Some(d) = documented {
                        problems.push(format!("{at}: required, but documents default {d}"));
                    }
                    continue;
                }
                let Some(documented) = documented else {
                    if !structs.contains(&f.ty) {
                        problems.push(format!("{at}: the doc comment names no default"));
                    }
                    continue;
                };
                checked += 1;
                if let Err(e) = agrees(&documented, value.get(&f.name)) {
                    problems.push(format!("{at}: {e}"));
                }
            }
        }
    }
    for name in defaults.keys() {
        if !seen.contains(*name) {
            problems.push(format!("{name} is in `defaults()` but not in the sources"));
        }
    }
    assert!(problems.is_empty(), "\n{}", problems.join("\n"));
    assert!(checked > 100, "only {checked} documented defaults found");
}

#[test]
fn the_default_opacity_curve_is_the_one_documented() {
    let doc = SOURCES
        .iter()
        .find_map(|(_, text)| {
            fields_in(text)
                .remove("VolumeSettings")?
                .into_iter()
                .find(|f| f.name == "opacity")
        })
        .unwrap()
        .doc;
    // "… else [[0, 0.15], [1, 1]] (`DEFAULT_OPACITY`)."
    let fallback = &doc[doc.find("else ").expect(&doc) + "else ".len()..];
    let written = documented_default(&format!("Default {fallback}")).unwrap();
    agrees(&written, Some(&json(DEFAULT_OPACITY))).unwrap();
}

#[test]
fn documented_defaults_are_read_as_written() {
    for (doc, value) in [
        ("Rest spacing in metres. Default 0.02.", Some("0.02")),
        ("Gravity. Default [0, -9.81, 0].", Some("[0, -9.81, 0]")),
        ("Default \"unified_mean\".", Some("\"unified_mean\"")),
        ("Diffusivity. Default 1e-4 (exaggerated).", Some("1e-4")),
        ("A body force. Default absent (off).", Some("absent")),
        ("Orbit. Default: none.", Some("none")),
        (
            "Region. Default { kind = \"box\", min = [0, 0, 0], max = [1, 1, 1] } (the unit box).",
            Some("{ kind = \"box\", min = [0, 0, 0], max = [1, 1, 1] }"),
        ),
        ("Iso value (the default is not named).", None),
    ] {
        assert_eq!(documented_default(doc).as_deref(), value, "{doc}");
    }
    assert!(agrees("0.02", Some(&json(0.02f32))).is_ok());
    assert!(agrees("0.03", Some(&json(0.02f32))).is_err());
    assert!(agrees("absent", None).is_ok());
    assert!(agrees("absent", Some(&json(1.0f32))).is_err());
    assert!(agrees(
        "[{ name = \"water\" }]",
        Some(&json(vec![Material::default()]))
    )
    .is_ok());
    assert!(agrees(
        "[{ name = \"oil\" }]",
        Some(&json(vec![Material::default()]))
    )
    .is_err());
}
