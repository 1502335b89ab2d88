//! What a refused scenario says: [`ScenarioError`] (the file, the path of the field, the
//! message) and how serde's and serde_json's messages are turned into a scenario author's words.

use serde_json::Value;

/// Why a scenario was refused. Always bad input (exit status 2).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {}{}", location_prefix(.path, .line_col), shorten_quotes(.message))]
pub struct ScenarioError {
    /// The file (or `<inline>`).
    pub file: String,
    /// JSON path of the field, e.g. `vehicles[1].model.alpha_per_s` (empty: the whole file).
    pub path: String,
    /// Line and column of a syntax error.
    pub line_col: Option<(usize, usize)>,
    pub message: String,
}

impl ScenarioError {
    /// A refusal of the field at `path` (empty: the whole file) of `file`.
    pub fn at(file: &str, path: impl Into<String>, message: impl Into<String>) -> Self {
        ScenarioError {
            file: file.to_string(),
            path: path.into(),
            line_col: None,
            message: message.into(),
        }
    }
}

/// Longest quoted piece of the input a message repeats, in characters.
const MAX_QUOTED_CHARS: usize = 60;

/// serde quotes the offending input (`unknown variant `…``, `invalid type: string "…"`):
/// a megabyte-long string must not become a megabyte-long message.
fn shorten_quotes(message: &str) -> std::borrow::Cow<'_, str> {
    if message.len() <= 2 * MAX_QUOTED_CHARS {
        return message.into();
    }
    let mut out = String::with_capacity(4 * MAX_QUOTED_CHARS);
    let mut open: Option<char> = None;
    let mut inside = 0usize;
    for c in message.chars() {
        match open {
            Some(q) if c == q => {
                if inside > MAX_QUOTED_CHARS {
                    out.push_str(&format!("… ({inside} characters)"));
                }
                out.push(c);
                open = None;
            }
            Some(_) => {
                inside += 1;
                if inside <= MAX_QUOTED_CHARS {
                    out.push(c);
                }
            }
            None => {
                out.push(c);
                if c == '`' || c == '"' {
                    open = Some(c);
                    inside = 0;
                }
            }
        }
    }
    if inside > MAX_QUOTED_CHARS && open.is_some() {
        out.push_str(&format!("… ({inside} characters)"));
    }
    out.into()
}

fn location_prefix(path: &str, line_col: &Option<(usize, usize)>) -> String {
    match (path.is_empty(), line_col) {
        (_, Some((l, c))) => format!("line {l}, column {c}: "),
        (true, None) => String::new(),
        (false, None) => format!("{path}: "),
    }
}

/// serde names Rust's integer types (`expected usize`); a scenario's author wrote JSON.
pub(crate) fn plain_expectation(message: &str) -> String {
    let mut out = message.to_string();
    for (rust, json) in [
        ("expected usize", "expected a whole number ≥ 0"),
        ("expected u64", "expected a whole number ≥ 0"),
        ("expected u32", "expected a whole number ≥ 0"),
        ("expected f64", "expected a number"),
    ] {
        out = out.replace(rust, json);
    }
    out
}

/// The field a serde message is about (`unknown field `x``, `missing field `x``, or a parameter
/// error that starts with the field name).
pub(crate) fn field_in_message(message: &str) -> Option<String> {
    if let Some(start) = message.find('`') {
        let rest = &message[start + 1..];
        if let Some(end) = rest.find('`') {
            return Some(rest[..end].to_string());
        }
    }
    let word: String = message
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    (!word.is_empty()).then_some(word)
}

/// A JSON syntax error's message without serde_json's " at line L column C" (the position is
/// reported on its own).
pub fn syntax_message(e: &serde_json::Error) -> String {
    e.to_string()
        .split(" at line ")
        .next()
        .unwrap_or_default()
        .to_string()
}

/// What kind of JSON value `v` is, for messages ("a list", "an object", …).
pub fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "an object",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_quoted_input_is_shortened_in_messages() {
        let short = "unknown field `dt`, expected one of `dt_s`";
        assert_eq!(shorten_quotes(short), short);
        let long = format!("unknown variant `{}`, expected `rk4`", "r".repeat(1000));
        let shown = shorten_quotes(&long);
        assert!(shown.len() < 150, "{shown}");
        assert!(
            shown.contains("… (1000 characters)`, expected `rk4`"),
            "{shown}"
        );
    }
}
