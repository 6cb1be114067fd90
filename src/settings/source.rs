//! Parsing TOML files into the settings tree, with positions for every error.

use serde::de::DeserializeOwned;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::{Invalid, SettingsError, SourcePos};

/// Parses `text` (read from `file`, used in messages) as `T`, mapping errors to
/// file:line:column and the dotted field path at that position.
pub fn parse_with_spans<T: DeserializeOwned>(text: &str, file: &str) -> Result<T, SettingsError> {
    toml::from_str::<T>(text).map_err(|e| {
        let span = e.span();
        let field = span
            .clone()
            .and_then(|s| DeTable::parse(text).ok().map(|t| path_at(&t, s.start)))
            .filter(|p| !p.is_empty());
        let mut message = e.message().trim().to_string();
        // Only a wrong type or a missing field can be an enum's (and is worth a second parse).
        let maybe_enum = ["invalid type", "wanted string", "missing field"]
            .iter()
            .any(|m| message.contains(m));
        if let (true, Some(f)) = (maybe_enum, &field) {
            if let Ok(tree) = toml::from_str::<toml::Value>(text) {
                let path: Vec<String> = f.split('.').map(str::to_string).collect();
                message = with_valid_values::<T>(&tree, &path, message);
            }
        }
        SettingsError::Invalid {
            file: file.to_string(),
            pos: span.map(|s| SourcePos::from_offset(text, s.start)),
            field,
            message,
        }
    })
}

/// A value no enum of the tree has: its "unknown variant" error lists the valid ones.
const PROBE: &str = "\u{1}";

/// `message`, an error at `path` of `tree`, with the valid values added where the field is an
/// enum and the message does not list them (a number given for `render.mode`, a shape without
/// its `kind`). The values are found by deserialising `tree` again with `PROBE` at `path` (or
/// as the missing field), so every enum of the tree is covered without a list of them here.
pub(crate) fn with_valid_values<T: DeserializeOwned>(
    tree: &toml::Value,
    path: &[String],
    message: String,
) -> String {
    if message.contains("unknown variant") {
        return message;
    }
    let missing = message
        .strip_prefix("missing field `")
        .and_then(|m| m.split_once('`'))
        .map(|(name, _)| name.to_string());
    let mut probe = tree.clone();
    let Some(node) = node_at(&mut probe, path) else {
        return message;
    };
    let probe_value = toml::Value::String(PROBE.into());
    match (&missing, node) {
        (Some(name), toml::Value::Table(t)) => {
            t.insert(name.clone(), probe_value);
        }
        (Some(_), _) => return message,
        (None, node) => *node = probe_value,
    }
    let Err(e) = probe.try_into::<T>() else {
        return message;
    };
    let Some((_, valid)) = e
        .message()
        .split_once(&format!("unknown variant `{PROBE}`, expected "))
    else {
        return message;
    };
    let valid = valid.trim();
    match &missing {
        Some(name) => format!("{message}: `{name}` must be {valid}"),
        None if message.contains("expected variant identifier") => {
            message.replace("variant identifier", valid)
        }
        // What the TOML deserializers say for a number or boolean where a unit enum's name
        // belongs: it says nothing about the field, so it is replaced.
        None if message.contains("expected string only") || message.contains("wanted string") => {
            format!("expected a string, {valid}")
        }
        None => format!("{message}: expected {valid}"),
    }
}

/// The value at a dotted path (array entries by index), if the tree has one there.
fn node_at<'a>(tree: &'a mut toml::Value, path: &[String]) -> Option<&'a mut toml::Value> {
    path.iter().try_fold(tree, |node, part| match node {
        toml::Value::Table(t) => t.get_mut(part),
        toml::Value::Array(a) => part.parse::<usize>().ok().and_then(|i| a.get_mut(i)),
        _ => None,
    })
}

/// Parses and validates a scene file. `file` names the source in messages; the scene name
/// defaults to `default_name` when the file sets none.
pub fn parse_settings(
    text: &str,
    file: &str,
    default_name: &str,
) -> Result<super::Settings, SettingsError> {
    check_size(text, file)?;
    let mut settings: super::Settings = parse_with_spans(text, file)?;
    if settings.name.is_empty() {
        settings.name = default_name.to_string();
    }
    settings
        .validate()
        .map_err(|inv| invalid_at(text, file, inv))?;
    Ok(settings)
}

/// Loads a camera path file (top level `[orbit]` or `[[keyframes]]`).
pub fn load_camera_path_file(
    text: &str,
    file: &str,
) -> Result<crate::camera::CameraPath, SettingsError> {
    check_size(text, file)?;
    let spec: crate::camera::CameraPathFile = parse_with_spans(text, file)?;
    super::check_count("keyframes", spec.keyframes.len(), super::MAX_KEYFRAMES)
        .and_then(|()| super::finite::check_finite(&spec, ""))
        .map_err(|inv| invalid_at(text, file, inv))?;
    if let Some(orbit) = &spec.orbit {
        orbit.validate().map_err(|(f, m)| {
            invalid_at(
                text,
                file,
                Invalid {
                    path: format!("orbit.{f}"),
                    message: m,
                },
            )
        })?;
    }
    crate::camera::validate_keyframes(&spec.keyframes).map_err(|(i, f, m)| {
        invalid_at(
            text,
            file,
            Invalid {
                path: format!("keyframes.{i}.{f}"),
                message: m,
            },
        )
    })?;
    crate::camera::CameraPath::from_parts(spec.orbit, spec.keyframes).map_err(|e| {
        // Both: point at the orbit; neither: name the list that is missing.
        let path = match e {
            crate::camera::PathShapeError::Both => "orbit",
            crate::camera::PathShapeError::Neither => "keyframes",
        };
        invalid_at(
            text,
            file,
            Invalid {
                path: path.into(),
                message: e.to_string(),
            },
        )
    })
}

/// Refuses a text longer than `MAX_FILE_BYTES` (before parsing it).
fn check_size(text: &str, file: &str) -> Result<(), SettingsError> {
    check_file_size(file, text.len() as u64)
}

/// Refuses a file of `bytes` bytes (its size on disk, before reading it) longer than
/// `MAX_FILE_BYTES`.
pub fn check_file_size(file: &str, bytes: u64) -> Result<(), SettingsError> {
    if bytes > super::MAX_FILE_BYTES {
        return Err(SettingsError::Invalid {
            file: file.to_string(),
            pos: None,
            field: None,
            message: format!(
                "is {:.1} MB, more than the {} MB sphlux reads (a scene file holds at most {} \
                 entries in each list)",
                bytes as f64 / 1e6,
                super::MAX_FILE_BYTES >> 20,
                super::MAX_LIST_ENTRIES
            ),
        });
    }
    Ok(())
}

/// Turns a validation problem into an error positioned at its field (or the closest
/// enclosing key that the file spells out, when the field was left at its default).
pub(crate) fn invalid_at(text: &str, file: &str, inv: Invalid) -> SettingsError {
    let pos = DeTable::parse(text)
        .ok()
        .and_then(|t| span_of(&t, &inv.path))
        .map(|start| SourcePos::from_offset(text, start));
    SettingsError::Invalid {
        file: file.to_string(),
        pos,
        field: Some(inv.path),
        message: inv.message,
    }
}

/// Byte offset of the deepest spelled-out key along a dotted path (`fluids.0.shape.max`).
fn span_of(root: &Spanned<DeTable<'_>>, path: &str) -> Option<usize> {
    let mut best = None;
    let mut table = Some(root.get_ref());
    let mut array: Option<&toml::de::DeArray<'_>> = None;
    for part in path.split('.') {
        let next: &Spanned<DeValue<'_>> = if let Some(t) = table {
            let (k, v) = t.iter().find(|(k, _)| k.get_ref().as_ref() == part)?;
            best = Some(k.span().start);
            v
        } else if let (Some(a), Ok(i)) = (array, part.parse::<usize>()) {
            let v = a.get(i)?;
            best = Some(v.span().start);
            v
        } else {
            break;
        };
        table = None;
        array = None;
        match next.get_ref() {
            DeValue::Table(t) => table = Some(t),
            DeValue::Array(a) => array = Some(a),
            _ => {}
        }
        if table.is_none() && array.is_none() {
            break;
        }
    }
    // Tables written as `[[fluids]]` have header spans; prefer a key inside when the path ends
    // at one of their fields, which the loop above already did.
    best
}

/// Dotted path of the innermost key/value whose span contains `offset`. Searches every
/// branch, since tables written as `[[fluids]]` carry only their header's span.
fn path_at(root: &Spanned<DeTable<'_>>, offset: usize) -> String {
    fn children<'a, 'i>(value: &'a DeValue<'i>) -> Vec<(String, &'a Spanned<DeValue<'i>>)> {
        match value {
            DeValue::Table(t) => t
                .iter()
                .map(|(k, v)| (k.get_ref().to_string(), v))
                .collect(),
            DeValue::Array(a) => a
                .iter()
                .enumerate()
                .map(|(i, v)| (i.to_string(), v))
                .collect(),
            _ => Vec::new(),
        }
    }
    fn find(
        value: &DeValue<'_>,
        offset: usize,
        key_spans: Option<&DeTable<'_>>,
    ) -> Option<Vec<String>> {
        for (name, v) in children(value) {
            let key_hit = key_spans
                .and_then(|t| t.iter().find(|(k, _)| k.get_ref().as_ref() == name))
                .is_some_and(|(k, _)| k.span().contains(&offset));
            let inner_keys = match v.get_ref() {
                DeValue::Table(t) => Some(t),
                _ => None,
            };
            if key_hit || v.span().contains(&offset) {
                let mut p = vec![name];
                p.extend(find(v.get_ref(), offset, inner_keys).unwrap_or_default());
                return Some(p);
            }
            if let Some(rest) = find(v.get_ref(), offset, inner_keys) {
                let mut p = vec![name];
                p.extend(rest);
                return Some(p);
            }
        }
        None
    }
    let table = DeValue::Table(root.get_ref().clone());
    find(&table, offset, Some(root.get_ref()))
        .unwrap_or_default()
        .join(".")
}
