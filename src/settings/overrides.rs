//! `--set key.path=value`: edit the settings tree by dotted path. Array entries are addressed by
//! index (`fluids.0.material=oil`). Values are TOML (`1.5`, `true`, `[0, 1]`, `"text"`); a bare
//! word that is not TOML is taken as a string (`render.color_by=temperature`).

use super::source::with_valid_values;
use super::{Settings, SettingsError};

/// Splits `key.path=value` into the path and the TOML value.
pub fn parse_override(assignment: &str) -> Result<(Vec<String>, toml::Value), SettingsError> {
    let err = |message: &str| SettingsError::Override {
        assignment: assignment.to_string(),
        message: message.to_string(),
    };
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| err("expected key.path=value"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
        return Err(err("the key path is empty or has an empty part"));
    }
    let raw = raw.trim();
    let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(raw.into())),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    Ok((
        key.split('.').map(|s| s.trim().to_string()).collect(),
        value,
    ))
}

/// Applies one `key.path=value` to `settings`, returning the new, validated tree.
pub fn apply_override(settings: &Settings, assignment: &str) -> Result<Settings, SettingsError> {
    let err = |message: String| SettingsError::Override {
        assignment: assignment.to_string(),
        message,
    };
    let (path, value) = parse_override(assignment)?;
    let mut tree = toml::Value::try_from(settings).map_err(|e| err(e.to_string()))?;
    let mut node = &mut tree;
    let mut walked = String::new();
    for (i, part) in path.iter().enumerate() {
        let last = i + 1 == path.len();
        node = match node {
            toml::Value::Table(t) => {
                if !t.contains_key(part) {
                    // Optional fields are left out when unset; serde rejects unknown ones below.
                    t.insert(part.clone(), toml::Value::Table(Default::default()));
                }
                t.get_mut(part).expect("inserted above")
            }
            toml::Value::Array(a) => {
                let idx: usize = part.parse().map_err(|_| {
                    err(format!(
                        "`{walked}` is a list: address its entries by index, e.g. `{walked}.0`"
                    ))
                })?;
                let len = a.len();
                a.get_mut(idx).ok_or_else(|| {
                    err(format!(
                        "`{walked}` has {len} entries, index {idx} is out of range"
                    ))
                })?
            }
            _ => {
                return Err(err(format!(
                    "`{walked}` is a value, not a table: it has no field `{part}`"
                )))
            }
        };
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(part);
        if last {
            *node = value.clone();
        }
    }
    let new: Settings = tree.clone().try_into().map_err(|e: toml::de::Error| {
        let message = with_valid_values::<Settings>(&tree, &path, e.message().trim().to_string());
        err(format!("{message} (while setting `{walked}`)"))
    })?;
    new.validate()
        .map_err(|inv| err(format!("field `{}`: {}", inv.path, inv.message)))?;
    Ok(new)
}

/// Applies several overrides in order.
pub fn apply_overrides(
    settings: Settings,
    assignments: &[String],
) -> Result<Settings, SettingsError> {
    assignments
        .iter()
        .try_fold(settings, |s, a| apply_override(&s, a))
}
