//! The one loader of the repository's reference data (`reference/` at the repository root,
//! see its README): the independent implementation's results the tests compare against.
//!
//! A test helper, so a missing or malformed file panics with its path.

use std::path::{Path, PathBuf};

use serde_json::Value;

/// The reference directory, found from this crate's own manifest so that every crate's tests
/// and the end-to-end tests resolve the same files wherever the repository is.
pub fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reference")
}

/// `reference/<name>`.
pub fn reference_path(name: &str) -> PathBuf {
    reference_dir().join(name)
}

/// `reference/<name>` parsed as JSON.
///
/// # Panics
///
/// If the file cannot be read or is not JSON; the message names the path.
pub fn reference(name: &str) -> Value {
    let path = reference_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "reference data {}: {e} (the files live in the repository's reference/)",
            path.display()
        )
    });
    serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("reference data {}: not JSON: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_reference_file_loads() {
        for name in [
            "dde_exact.json",
            "fig3_recommended.json",
            "td_hdv_het_delay_w0.2.json",
            "tf_points.json",
        ] {
            let v = reference(name);
            assert!(
                v.as_object().is_some_and(|o| !o.is_empty()),
                "{name} is not a JSON object with fields"
            );
        }
    }

    #[test]
    #[should_panic(expected = "no-such-file.json")]
    fn a_missing_file_names_its_path() {
        reference("no-such-file.json");
    }
}
