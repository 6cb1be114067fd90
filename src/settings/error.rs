use std::fmt;

/// A 1-based line and column in a source file, with the text of that line for context.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourcePos {
    pub line: usize,
    pub column: usize,
    pub line_text: String,
}

impl SourcePos {
    /// Position of byte `offset` in `text`.
    pub fn from_offset(text: &str, offset: usize) -> Self {
        let offset = offset.min(text.len());
        let before = &text[..text.floor_char_boundary(offset)];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        let line_text = text[line_start..].lines().next().unwrap_or("").to_string();
        Self {
            line,
            column,
            line_text,
        }
    }
}

/// Errors in scene files, camera path files and `--set` overrides.
///
/// Each message is complete on its own (the cause is part of it), so `source()` is `None`:
/// printing the chain (`{:#}`) does not repeat the cause.
#[derive(Debug)]
pub enum SettingsError {
    /// The file parses badly or holds a bad value; `field` is the dotted path where known.
    Invalid {
        file: String,
        pos: Option<SourcePos>,
        field: Option<String>,
        message: String,
    },
    /// Reading `file` failed.
    Io {
        file: String,
        source: std::io::Error,
    },
    Override {
        assignment: String,
        message: String,
    },
    UnknownScene {
        name: String,
        available: Vec<String>,
    },
}

impl fmt::Display for SettingsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SettingsError::Invalid {
                file,
                pos,
                field,
                message,
            } => f.write_str(&fmt_parse(file, pos.as_ref(), field.as_deref(), message)),
            SettingsError::Io { file, source } => write!(f, "cannot read {file}: {source}"),
            SettingsError::Override {
                assignment,
                message,
            } => write!(f, "--set {assignment}: {message}"),
            SettingsError::UnknownScene { name, available } => write!(
                f,
                "unknown scene \"{name}\": not a file and not a built-in scene (built in: {})",
                available.join(", ")
            ),
        }
    }
}

impl std::error::Error for SettingsError {}

fn fmt_parse(file: &str, pos: Option<&SourcePos>, field: Option<&str>, message: &str) -> String {
    let mut s = String::new();
    use fmt::Write;
    let _ = match pos {
        Some(p) => write!(s, "{file}:{}:{}: ", p.line, p.column),
        None => write!(s, "{file}: "),
    };
    if let Some(f) = field {
        let _ = write!(s, "field `{f}`: ");
    }
    s.push_str(message);
    if let Some(p) = pos {
        let gutter = p.line.to_string();
        let caret_pad: String = p
            .line_text
            .chars()
            .take(p.column.saturating_sub(1))
            .map(|c| if c == '\t' { '\t' } else { ' ' })
            .collect();
        let _ = write!(
            s,
            "\n {gutter} | {}\n {} | {caret_pad}^",
            p.line_text,
            " ".repeat(gutter.len())
        );
    }
    s
}

impl SettingsError {
    /// Line and column of the problem, where it has one.
    pub fn position(&self) -> Option<(usize, usize)> {
        match self {
            SettingsError::Invalid { pos: Some(p), .. } => Some((p.line, p.column)),
            _ => None,
        }
    }
    /// Dotted field path of the problem, where it has one.
    pub fn field(&self) -> Option<&str> {
        match self {
            SettingsError::Invalid { field, .. } => field.as_deref(),
            _ => None,
        }
    }
}

/// A set-up that is valid but probably not what was meant (a fluid block outside every
/// container), or a bounded degradation during a run: logged, and kept in `run.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Warning {
    /// Dotted path of the setting to look at, as `--set` spells it, e.g. `fluids.0.shape`.
    pub field: String,
    pub message: String,
}

impl Warning {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}
