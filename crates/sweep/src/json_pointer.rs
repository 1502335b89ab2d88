//! RFC 6901 JSON pointers, for setting one axis value in a scenario.
//!
//! A pointer must name something in the base scenario, with one allowance: its last token may
//! name a key that an existing object does not have yet (`/seed` in a scenario that leaves
//! the seed at its default). The scenario parser then refuses a key the format does not know,
//! so a typo is still bad input before any run.

use serde_json::Value;
use stopgo_scenario::format::kind_of;

/// The pointer's reference tokens, unescaped (`~1` is `/`, `~0` is `~`).
pub fn tokens(pointer: &str) -> Result<Vec<String>, String> {
    if pointer.is_empty() {
        return Err("an empty pointer names the whole scenario: point at a field".into());
    }
    let Some(rest) = pointer.strip_prefix('/') else {
        return Err(format!(
            "\"{pointer}\" is not a JSON pointer (it starts with '/')"
        ));
    };
    rest.split('/').map(unescape).collect()
}

fn unescape(token: &str) -> Result<String, String> {
    let mut out = String::with_capacity(token.len());
    let mut chars = token.chars();
    while let Some(c) = chars.next() {
        if c == '~' {
            match chars.next() {
                Some('0') => out.push('~'),
                Some('1') => out.push('/'),
                _ => return Err(format!("`~` in \"{token}\" must be followed by 0 or 1")),
            }
        } else {
            out.push(c);
        }
    }
    Ok(out)
}

/// An array index token: digits, no leading zero (RFC 6901 §4).
fn index(token: &str) -> Option<usize> {
    let digits = !token.is_empty() && token.bytes().all(|b| b.is_ascii_digit());
    if !digits || (token.len() > 1 && token.starts_with('0')) {
        return None;
    }
    token.parse().ok()
}

/// The slot `pointer` names in `doc`, created as `null` when it is a missing key of an
/// existing object; the message says which prefix names nothing.
fn slot<'a>(doc: &'a mut Value, pointer: &str) -> Result<&'a mut Value, String> {
    let tokens = tokens(pointer)?;
    let last = tokens.len() - 1;
    let mut here = doc;
    let mut walked = String::new();
    for (k, token) in tokens.iter().enumerate() {
        walked.push('/');
        walked.push_str(&token.replace('~', "~0").replace('/', "~1"));
        let nothing = |what: String| format!("names nothing in the scenario: {what}");
        here = match here {
            Value::Object(map) => {
                if k == last && !map.contains_key(token) {
                    map.insert(token.clone(), Value::Null);
                }
                match map.get_mut(token) {
                    Some(v) => v,
                    None => return Err(nothing(format!("there is no \"{walked}\""))),
                }
            }
            Value::Array(items) => {
                let len = items.len();
                match index(token).and_then(|i| items.get_mut(i)) {
                    Some(v) => v,
                    None => {
                        return Err(nothing(format!(
                            "\"{walked}\": the list has {len} items (indices 0..{})",
                            len.saturating_sub(1)
                        )))
                    }
                }
            }
            other => {
                return Err(nothing(format!(
                    "\"{walked}\" goes inside {}, which has no fields",
                    kind_of(other)
                )))
            }
        };
    }
    Ok(here)
}

/// Checks that `pointer` can be set in `doc` (see the module docs).
pub fn check(doc: &Value, pointer: &str) -> Result<(), String> {
    // A scratch copy keeps `doc` untouched; scenarios are small.
    let mut scratch = doc.clone();
    slot(&mut scratch, pointer).map(|_| ())
}

/// Sets the value `pointer` names in `doc` to `value`.
pub fn set(doc: &mut Value, pointer: &str, value: Value) -> Result<(), String> {
    *slot(doc, pointer)? = value;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn rfc6901_escapes() {
        // RFC 6901 §3: "~01" is "~1" (not "/"), "a~1b" is "a/b".
        assert_eq!(tokens("/a~1b/m~0n/~01").unwrap(), ["a/b", "m~n", "~1"]);
        assert_eq!(tokens("/").unwrap(), [""]);
        assert!(tokens("a/b").is_err());
        assert!(tokens("").is_err());
        assert!(tokens("/a~2").is_err());
    }

    #[test]
    fn sets_existing_values_and_new_keys_only() {
        let mut doc = json!({"vehicles": [{"count": 1}, {"model": {"tau_s": 1.0}}]});
        set(&mut doc, "/vehicles/1/model/tau_s", json!(0.5)).unwrap();
        set(&mut doc, "/seed", json!(7)).unwrap();
        assert_eq!(doc["vehicles"][1]["model"]["tau_s"], json!(0.5));
        assert_eq!(doc["seed"], json!(7));
        // An index past the end, a leading zero, a field of a number, a missing parent.
        for bad in [
            "/vehicles/2/count",
            "/vehicles/01/count",
            "/vehicles/0/count/x",
            "/leader/perturbation",
        ] {
            let err = check(&doc, bad).unwrap_err();
            assert!(err.starts_with("names nothing"), "{bad}: {err}");
        }
        assert!(check(&doc, "/vehicles/0/count").is_ok());
    }
}
