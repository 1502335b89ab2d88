//! Refuses a JSON list where the format has an object (`"time": [0.1, 5]`).
//!
//! serde's derived `Deserialize` also builds a struct from the list of its fields in order,
//! and an internally tagged enum from a list whose first item is the tag, so without this
//! `"time": [0.1, 5]` and `"road": ["ring", 1000]` would be accepted. The derive has no switch
//! for it, and tagged enums deserialise their variants from serde's private buffer, where no
//! wrapping deserializer reaches. So the document is walked beside the JSON Schema that
//! schemars derives from the same types (what `stopgo schema` prints): a list is refused where
//! the schema expects an object and no alternative allows a list. Whatever the schema does not describe (a free
//! JSON value, an unknown key) is left to serde.

use std::fmt::Write;

use serde_json::Value;

/// The message, after the path.
pub const MESSAGE: &str = "expected an object with named fields, got a list";

/// A list where an object is expected, at `path`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ListForObject {
    /// JSON path, written as serde_path_to_error writes it (`vehicles[0].model`); empty: the
    /// whole document.
    pub path: String,
}

/// The JSON Schema of `T` as a value, for [`check`] (`null`, which checks nothing, if it
/// cannot be written).
pub fn schema_of<T: schemars::JsonSchema>() -> Value {
    serde_json::to_value(schemars::schema_for!(T)).unwrap_or(Value::Null)
}

/// Checks `value` against `schema` (a root schema: `$ref`s are resolved inside it).
pub fn check(value: &Value, schema: &Value) -> Result<(), ListForObject> {
    let mut pieces = Vec::new();
    flatten(schema, schema, &mut pieces, 0);
    walk(value, &pieces, schema, &mut String::new())
}

static ANYTHING: Value = Value::Bool(true);

/// Deepest `$ref` chain followed (the generated schemas nest a few levels; a cycle of bare
/// references would otherwise loop).
const MAX_REF_DEPTH: usize = 32;

/// `value` must match one of `pieces` (the alternatives, flattened; see [`flatten`]).
fn walk(
    value: &Value,
    pieces: &[&Value],
    root: &Value,
    path: &mut String,
) -> Result<(), ListForObject> {
    if pieces.is_empty() {
        return Ok(());
    }
    let at = path.len();
    match value {
        Value::Array(items) => {
            // Only where an object is expected: a list for a number is serde's usual
            // "invalid type" error.
            if !pieces.iter().any(|p| allows_list(p))
                && pieces.iter().any(|p| has_type(p, "object"))
            {
                return Err(ListForObject { path: path.clone() });
            }
            for (i, item) in items.iter().enumerate() {
                if !(item.is_array() || item.is_object()) {
                    continue;
                }
                let sub = sub_pieces(pieces, root, |p, out| item_schema(p, i, out));
                let _ = write!(path, "[{i}]");
                walk(item, &sub, root, path)?;
                path.truncate(at);
            }
        }
        Value::Object(map) => {
            for (key, v) in map {
                if !(v.is_array() || v.is_object()) {
                    continue;
                }
                let sub = sub_pieces(pieces, root, |p, out| property_schema(p, key, out));
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(key);
                walk(v, &sub, root, path)?;
                path.truncate(at);
            }
        }
        _ => {}
    }
    Ok(())
}

/// The flattened schemas of a child, from every piece of its parent.
fn sub_pieces<'a>(
    pieces: &[&'a Value],
    root: &'a Value,
    child: impl Fn(&'a Value, &mut Vec<&'a Value>),
) -> Vec<&'a Value> {
    let mut direct = Vec::new();
    for p in pieces {
        child(p, &mut direct);
    }
    let mut out = Vec::new();
    for s in direct {
        flatten(s, root, &mut out, 0);
    }
    out
}

/// `s` and every schema it refers to or combines (`$ref`, `allOf`, `anyOf`, `oneOf`), as one
/// list of alternatives. Taking a conjunction (`allOf`) as alternatives can only allow more,
/// so a valid document is never refused.
fn flatten<'a>(s: &'a Value, root: &'a Value, out: &mut Vec<&'a Value>, depth: usize) {
    out.push(s);
    let Some(obj) = s.as_object() else { return };
    if let Some(r) = obj.get("$ref").and_then(Value::as_str) {
        match r.strip_prefix('#').and_then(|p| root.pointer(p)) {
            Some(target) if depth < MAX_REF_DEPTH => flatten(target, root, out, depth + 1),
            _ => out.push(&ANYTHING),
        }
    }
    for k in ["allOf", "anyOf", "oneOf"] {
        for m in obj.get(k).and_then(Value::as_array).into_iter().flatten() {
            flatten(m, root, out, depth + 1);
        }
    }
}

/// True when the piece says nothing about the value's shape (`true`, `{}`, annotations).
fn unconstrained(p: &Value) -> bool {
    match p {
        Value::Bool(b) => *b,
        Value::Object(o) => ![
            "type",
            "$ref",
            "allOf",
            "anyOf",
            "oneOf",
            "properties",
            "items",
        ]
        .iter()
        .any(|k| o.contains_key(*k)),
        _ => true,
    }
}

fn has_type(p: &Value, name: &str) -> bool {
    match p.get("type") {
        Some(Value::String(t)) => t == name,
        Some(Value::Array(ts)) => ts.iter().any(|t| t == name),
        _ => false,
    }
}

/// May the value be a list, as far as this piece alone says? A piece that only refers or
/// combines leaves it to the pieces flattened from it.
fn allows_list(p: &Value) -> bool {
    unconstrained(p) || has_type(p, "array")
}

fn property_schema<'a>(p: &'a Value, key: &str, out: &mut Vec<&'a Value>) {
    if unconstrained(p) {
        out.push(&ANYTHING);
        return;
    }
    if let Some(s) = p.get("properties").and_then(|ps| ps.get(key)) {
        out.push(s);
    } else if p.get("properties").is_some() || has_type(p, "object") {
        match p.get("additionalProperties") {
            None | Some(Value::Bool(true)) => out.push(&ANYTHING),
            Some(Value::Bool(false)) => {}
            Some(s) => out.push(s),
        }
    }
}

fn item_schema<'a>(p: &'a Value, i: usize, out: &mut Vec<&'a Value>) {
    if unconstrained(p) {
        out.push(&ANYTHING);
        return;
    }
    if let Some(s) = p
        .get("prefixItems")
        .and_then(Value::as_array)
        .and_then(|ps| ps.get(i))
    {
        out.push(s);
    } else if let Some(s) = p.get("items") {
        out.push(s);
    } else if has_type(p, "array") {
        out.push(&ANYTHING);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn schema() -> Value {
        json!({
            "type": "object",
            "properties": {
                "time": {"$ref": "#/$defs/Time"},
                "road": {"oneOf": [
                    {"type": "object", "properties": {"type": {"const": "open"}}},
                    {"type": "object", "properties": {"length_m": {"type": "number"}}}]},
                "grid": {"anyOf": [{"type": "array", "items": {"type": "number"}},
                                   {"type": "object", "properties": {"geomspace": {
                                       "type": "array", "prefixItems": [{"type": "number"}]}}}]},
                "groups": {"type": "array", "items": {"$ref": "#/$defs/Time"}},
                "free": true
            },
            "$defs": {"Time": {"type": "object", "properties": {"dt_s": {"type": "number"}}}}
        })
    }

    fn at(v: Value) -> Option<String> {
        check(&v, &schema()).err().map(|e| e.path)
    }

    #[test]
    fn a_list_is_refused_only_where_no_alternative_takes_one() {
        assert_eq!(at(json!([1])), Some(String::new()));
        assert_eq!(at(json!({"time": [0.1, 5]})), Some("time".into()));
        assert_eq!(at(json!({"road": ["ring", 1000]})), Some("road".into()));
        assert_eq!(
            at(json!({"groups": [{"dt_s": 1}, [1]]})),
            Some("groups[1]".into())
        );
        assert_eq!(at(json!({"grid": [1, 2]})), None);
        // A list for a number is serde's to refuse, with its own message.
        assert_eq!(at(json!({"grid": [[1, 2]]})), None);
        assert_eq!(at(json!({"time": {"dt_s": [0.1]}})), None);
        assert_eq!(at(json!({"grid": {"geomspace": [1, 2, 3]}})), None);
        assert_eq!(at(json!({"free": [[1], {"a": [2]}]})), None);
        // Unknown keys are serde's to refuse.
        assert_eq!(at(json!({"tyme": [1]})), None);
        assert_eq!(at(json!({"time": {"dt_s": 0.1}})), None);
    }

    #[test]
    fn a_reference_cycle_ends() {
        let s = json!({"$defs": {"A": {"$ref": "#/$defs/A"}}, "$ref": "#/$defs/A"});
        assert_eq!(check(&json!([1]), &s), Ok(()));
    }
}
