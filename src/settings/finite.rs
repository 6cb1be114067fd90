//! One check for every float of a tree: finite. It walks the serialised tree, so a field added
//! later is covered without code; each branch then checks its own ranges.

use serde::Serialize;

use super::Invalid;

/// The first non-finite float in `value`, named by its dotted path below `prefix` (`""` for
/// the root): `fluids.0.velocity.1`. Array entries are named by index, as `--set` addresses them.
pub(crate) fn check_finite<T: Serialize>(value: &T, prefix: &str) -> Result<(), Invalid> {
    // TOML keeps NaN and ±inf as floats (JSON would turn them into null).
    let tree = toml::Value::try_from(value).map_err(|e| Invalid {
        path: prefix.to_string(),
        message: format!("cannot be checked: {e}"),
    })?;
    let mut path = prefix.to_string();
    match first_non_finite(&tree, &mut path) {
        Some(v) => Err(Invalid {
            path,
            message: format!("must be a finite number, not {}", spell(v)),
        }),
        None => Ok(()),
    }
}

/// How TOML spells a non-finite float (what the user would have written).
fn spell(v: f64) -> &'static str {
    if v.is_nan() {
        "nan"
    } else if v > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}

/// Depth-first in serialisation order; `path` ends as the path of the value found, or as it
/// started when there is none.
fn first_non_finite(value: &toml::Value, path: &mut String) -> Option<f64> {
    let visit = |key: &str, child: &toml::Value, path: &mut String| {
        let len = path.len();
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(key);
        let found = first_non_finite(child, path);
        if found.is_none() {
            path.truncate(len);
        }
        found
    };
    match value {
        toml::Value::Float(v) if !v.is_finite() => Some(*v),
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| visit(k, v, path)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, v)| visit(&i.to_string(), v, path)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Inner {
        v: [f32; 3],
    }
    #[derive(Serialize)]
    struct Outer {
        a: f32,
        list: Vec<Inner>,
    }

    #[test]
    fn names_the_first_non_finite_leaf_by_its_dotted_path() {
        let mut t = Outer {
            a: 1.0,
            list: vec![Inner { v: [0.0; 3] }, Inner { v: [0.0; 3] }],
        };
        assert_eq!(check_finite(&t, ""), Ok(()));
        t.list[1].v[2] = f32::NEG_INFINITY;
        let e = check_finite(&t, "").unwrap_err();
        assert_eq!(e.path, "list.1.v.2");
        assert_eq!(e.message, "must be a finite number, not -inf");
        t.a = f32::NAN;
        assert_eq!(check_finite(&t, "root").unwrap_err().path, "root.a");
    }
}
