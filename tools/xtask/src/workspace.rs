//! What the xtask needs to know about the workspace's packages, read from
//! `cargo metadata --format-version 1 --no-deps`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde_json::Value;

/// Target kinds that make a target a library (its `src_path` is the crate root
/// that would carry `#![no_std]`).
const LIB_KINDS: &[&str] = &["lib", "rlib", "dylib", "staticlib", "cdylib"];

/// One workspace package, as far as the xtask cares.
#[derive(Debug)]
pub struct Package {
    /// The package name (what `cargo -p` takes).
    pub name: String,
    /// The package's build targets.
    pub targets: Vec<Target>,
}

/// One build target of a package.
#[derive(Debug)]
pub struct Target {
    /// The target name (what `cargo --bench`, `--bin`, ... take).
    pub name: String,
    /// Its kinds as cargo reports them (`lib`, `bin`, `bench`, `test`, ...).
    pub kinds: Vec<String>,
    /// The target's root source file.
    pub src_path: PathBuf,
}

impl Package {
    /// Whether the package has a target of this kind and name.
    pub fn has_target(&self, kind: &str, name: &str) -> bool {
        self.targets
            .iter()
            .any(|t| t.name == name && t.kinds.iter().any(|k| k == kind))
    }

    /// The library target, if the package has one.
    pub fn lib(&self) -> Option<&Target> {
        self.targets
            .iter()
            .find(|t| t.kinds.iter().any(|k| LIB_KINDS.contains(&k.as_str())))
    }

    /// Whether the package's library is `#![no_std]` (reads its crate root).
    pub fn is_no_std(&self) -> Result<bool> {
        let Some(lib) = self.lib() else {
            return Ok(false);
        };
        let source = std::fs::read_to_string(&lib.src_path)
            .with_context(|| format!("could not read {}", lib.src_path.display()))?;
        Ok(declares_no_std(&source))
    }
}

/// Whether a crate root declares `#![no_std]` for the robot build: a line
/// that is exactly the attribute, or `#![cfg_attr(not(feature = "std"), no_std)]`
/// (`no_std` unless the `std` feature is on; CI builds such crates with
/// `--no-default-features`). Spaces inside the attribute do not matter; a
/// trailing `//` comment is allowed.
pub fn declares_no_std(source: &str) -> bool {
    source.lines().any(|line| {
        let code: String = line
            .split("//")
            .next()
            .unwrap_or_default()
            .chars()
            .filter(|c| !c.is_whitespace())
            .collect();
        code == "#![no_std]" || code == r#"#![cfg_attr(not(feature="std"),no_std)]"#
    })
}

/// The workspace's packages, from `cargo metadata` run in `root`.
pub fn packages(root: &Path) -> Result<Vec<Package>> {
    let shown = "cargo metadata --format-version 1 --no-deps";
    let output = crate::cargo(root)
        .args(["metadata", "--format-version", "1", "--no-deps"])
        .output()
        .with_context(|| format!("could not start `{shown}`"))?;
    if !output.status.success() {
        bail!(
            "`{shown}` failed ({}):\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr).trim_end()
        );
    }
    let json: Value = serde_json::from_slice(&output.stdout)
        .with_context(|| format!("`{shown}` printed invalid JSON"))?;
    parse_packages(&json).with_context(|| format!("unexpected `{shown}` output"))
}

/// Extracts the packages from `cargo metadata` JSON.
fn parse_packages(json: &Value) -> Result<Vec<Package>> {
    let str_field = |v: &Value, key: &str| -> Result<String> {
        v.get(key)
            .and_then(Value::as_str)
            .map(str::to_owned)
            .with_context(|| format!("missing string field `{key}`"))
    };
    let array = |v: &Value, key: &str| -> Result<Vec<Value>> {
        v.get(key)
            .and_then(Value::as_array)
            .cloned()
            .with_context(|| format!("missing array field `{key}`"))
    };

    let mut packages = Vec::new();
    for package in array(json, "packages")? {
        let mut targets = Vec::new();
        for target in array(&package, "targets")? {
            let kinds = array(&target, "kind")?
                .iter()
                .filter_map(|k| k.as_str().map(str::to_owned))
                .collect();
            targets.push(Target {
                name: str_field(&target, "name")?,
                kinds,
                src_path: PathBuf::from(str_field(&target, "src_path")?),
            });
        }
        packages.push(Package {
            name: str_field(&package, "name")?,
            targets,
        });
    }
    Ok(packages)
}

/// Checks of the metadata parsing and the `#![no_std]` detection.
#[cfg(test)]
mod tests {
    use super::*;

    /// `#![no_std]` counts only as a line of its own, not in docs or comments.
    #[test]
    fn no_std_is_found_only_as_its_own_line() {
        assert!(declares_no_std("//! Docs.\n#![no_std]\n\npub mod a;\n"));
        assert!(declares_no_std("  #![no_std] // robot side\n"));
        assert!(!declares_no_std(
            "//! Works without `#![no_std]`.\nfn main() {}\n"
        ));
        assert!(!declares_no_std("// #![no_std]\n"));
        assert!(!declares_no_std("#![cfg_attr(not(test), no_std)]\n"));
        assert!(!declares_no_std(""));
    }

    /// `no_std` unless the `std` feature is on counts too (such crates are
    /// built for the robot with `--no-default-features`); other conditions
    /// and mentions in comments do not.
    #[test]
    fn no_std_without_the_std_feature_is_found() {
        assert!(declares_no_std(
            "//! Docs.\n#![cfg_attr(not(feature = \"std\"), no_std)]\n#![forbid(unsafe_code)]\n"
        ));
        assert!(declares_no_std(
            "#![cfg_attr( not( feature = \"std\" ), no_std )] // robot side\n"
        ));
        assert!(!declares_no_std(
            "// #![cfg_attr(not(feature = \"std\"), no_std)]\n"
        ));
        assert!(!declares_no_std(
            "#![cfg_attr(not(feature = \"alloc\"), no_std)]\n"
        ));
        assert!(!declares_no_std(
            "#![cfg_attr(feature = \"std\", no_std)]\n"
        ));
    }

    /// Packages, targets and kinds are read from `cargo metadata` JSON.
    #[test]
    fn parses_cargo_metadata() {
        let json: Value = serde_json::from_str(
            r#"{"packages": [
                {"name": "fuzzy-nostd", "targets": [
                    {"name": "fuzzy_nostd", "kind": ["lib"], "src_path": "/w/fuzzy-nostd/src/lib.rs"},
                    {"name": "fuzzy", "kind": ["bench"], "src_path": "/w/fuzzy-nostd/benches/fuzzy.rs"}]},
                {"name": "gaitlab", "targets": [
                    {"name": "gaitlab", "kind": ["bin"], "src_path": "/w/tools/gaitlab/src/main.rs"}]}
            ], "workspace_root": "/w"}"#,
        )
        .unwrap();
        let packages = parse_packages(&json).unwrap();
        assert_eq!(packages.len(), 2);
        assert!(packages[0].has_target("bench", "fuzzy"));
        assert!(!packages[0].has_target("bin", "fuzzy"));
        assert_eq!(packages[0].lib().unwrap().name, "fuzzy_nostd");
        assert!(packages[1].lib().is_none());
        assert!(!packages[1].is_no_std().unwrap());
    }
}
