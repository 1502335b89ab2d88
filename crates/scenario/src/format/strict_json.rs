//! Strict JSON: serde_json's reading of a file, but a key given twice in one object is refused
//! (with its path, line and column) and a leading byte-order mark skipped.

use serde_json::Value;

/// Parses JSON text like `serde_json::from_str::<Value>`, but skips a leading byte-order mark
/// and refuses a key that appears twice in one object: `Value` would keep the last silently,
/// and a typo must not be silently ignored (docs/format.md §3). The error carries the line and
/// column of the second key. For every file stopgo reads as JSON (scenarios, sweeps).
pub fn parse_json_strict(text: &str) -> Result<Value, serde_json::Error> {
    use serde::de::DeserializeSeed;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut de = serde_json::Deserializer::from_str(text);
    let value = StrictValue {
        at: &JsonPath::Root,
    }
    .deserialize(&mut de)?;
    de.end()?;
    Ok(value)
}

/// Where a value sits, built only as deep as the parser is, rendered only for a message.
enum JsonPath<'a> {
    Root,
    Key(&'a JsonPath<'a>, &'a str),
    Index(&'a JsonPath<'a>, usize),
}

impl std::fmt::Display for JsonPath<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JsonPath::Root => Ok(()),
            JsonPath::Key(JsonPath::Root, k) => write!(f, "{k}"),
            JsonPath::Key(parent, k) => write!(f, "{parent}.{k}"),
            JsonPath::Index(parent, i) => write!(f, "{parent}[{i}]"),
        }
    }
}

/// A `Value` seed that checks for duplicate keys on the way.
struct StrictValue<'a> {
    at: &'a JsonPath<'a>,
}

impl<'de> serde::de::DeserializeSeed<'de> for StrictValue<'_> {
    type Value = Value;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for StrictValue<'_> {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, b: bool) -> Result<Value, E> {
        Ok(Value::Bool(b))
    }
    fn visit_i64<E>(self, x: i64) -> Result<Value, E> {
        Ok(Value::from(x))
    }
    fn visit_u64<E>(self, x: u64) -> Result<Value, E> {
        Ok(Value::from(x))
    }
    fn visit_f64<E>(self, x: f64) -> Result<Value, E> {
        // serde_json never hands over a non-finite number; Null mirrors `Value::from`.
        Ok(serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number))
    }
    fn visit_str<E>(self, s: &str) -> Result<Value, E> {
        Ok(Value::String(s.to_owned()))
    }
    fn visit_string<E>(self, s: String) -> Result<Value, E> {
        Ok(Value::String(s))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        loop {
            let at = JsonPath::Index(self.at, items.len());
            match seq.next_element_seed(StrictValue { at: &at })? {
                Some(v) => items.push(v),
                None => return Ok(Value::Array(items)),
            }
        }
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut obj = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if obj.contains_key(&key) {
                let at = JsonPath::Key(self.at, &key);
                return Err(serde::de::Error::custom(format_args!(
                    "`{at}` is given twice (the first value would be silently ignored)"
                )));
            }
            let value = {
                let at = JsonPath::Key(self.at, &key);
                map.next_value_seed(StrictValue { at: &at })?
            };
            obj.insert(key, value);
        }
        Ok(Value::Object(obj))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_given_twice_is_refused_with_its_path_and_place() {
        let text = "{\"a\": 1,\n \"vehicles\": [{}, {\"model\": {\"tau_s\": 1, \"tau_s\": 2}}]}";
        let e = parse_json_strict(text).unwrap_err();
        let shown = e.to_string();
        assert!(
            shown.contains("`vehicles[1].model.tau_s` is given twice"),
            "{shown}"
        );
        // The second `"tau_s"` spans columns 42 to 48 of line 2: the error points at its end.
        assert_eq!((e.line(), e.column()), (2, 48));
        // Same value as serde_json otherwise, numbers included.
        let ok = "\u{feff}{\"x\": [1, -2, 0.5, 1e300, null, true, \"s\", {}]}";
        let expected: Value = serde_json::from_str(&ok[3..]).unwrap();
        assert_eq!(parse_json_strict(ok).unwrap(), expected);
    }
}
