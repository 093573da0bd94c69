//! The layers of `src/`, checked from the source text: each top-level
//! module uses only the layers before it (so there is no dependency
//! circle), and the command line's crates appear only in it.
//! ARCHITECTURE.md describes the layers.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The layers, lowest first; a module may use those at its own position or before.
const LAYERS: [&[&str]; 9] = [
    &["num", "random"],
    &["model"],
    &["estimators"],
    &["propagation"],
    &["engine"],
    &["studies"],
    &["io"],
    &["error"],
    &["cli"],
];

fn layer(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The source of every file under `src/`, by top-level module, with
/// comments and unit-test modules removed.
fn sources() -> BTreeMap<String, Vec<(PathBuf, String)>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut by = BTreeMap::<String, Vec<_>>::new();
    for f in files {
        let rel = f.strip_prefix(&src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = top.trim_end_matches(".rs").to_string();
        let text = std::fs::read_to_string(&f).unwrap();
        let code: String = text
            .lines()
            .map(|l| l.split("//").next().unwrap_or(""))
            .collect::<Vec<_>>()
            .join("\n");
        let code = code.split("#[cfg(test)]").next().unwrap().to_string();
        by.entry(module)
            .or_default()
            .push((rel.to_path_buf(), code));
    }
    by
}

/// The top-level modules `code` names as `crate::module`.
fn uses(code: &str) -> Vec<String> {
    code.match_indices("crate::")
        .map(|(i, _)| {
            code[i + 7..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect()
        })
        .collect()
}

#[test]
fn every_module_uses_only_the_layers_before_it() {
    let mut bad = Vec::new();
    for (module, files) in sources() {
        if module == "lib" || module == "main" {
            continue;
        }
        let own = layer(&module).unwrap_or_else(|| panic!("src/{module} is in no layer"));
        for (path, code) in files {
            for used in uses(&code) {
                match layer(&used) {
                    Some(l) if l > own => {
                        bad.push(format!("{} uses crate::{used}", path.display()))
                    }
                    None => bad.push(format!(
                        "{} uses crate::{used}, in no layer",
                        path.display()
                    )),
                    _ => {}
                }
            }
        }
    }
    assert!(bad.is_empty(), "upward dependencies:\n{}", bad.join("\n"));
}

/// The compiler holds the library to it too: these crates are optional
/// dependencies of the `cli` feature, and `.ci/run` checks the library
/// without it.
#[test]
fn the_command_line_crates_are_only_in_the_command_line() {
    let mut bad = Vec::new();
    for (module, files) in sources() {
        for (path, code) in files {
            for lib in [
                "clap",
                "clap_complete",
                "clap_mangen",
                "indicatif",
                "signal_hook",
            ] {
                if code.contains(&format!("{lib}::")) && module != "cli" && module != "main" {
                    bad.push(format!("{} uses {lib}", path.display()));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The check itself can fail: an upward use is seen.
#[test]
fn an_upward_use_is_seen() {
    assert_eq!(
        uses("use crate::cli::run; crate::model::earth"),
        ["cli", "model"]
    );
    assert!(layer("cli") > layer("model"));
}

/// Issue 35: the integration tests are one binary (`tests/suite.rs`,
/// `autotests = false`), so a file of `tests/` that `suite.rs` does not
/// declare would never be compiled nor run: every one is declared.
#[test]
fn every_test_file_is_a_module_of_the_suite() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let suite = std::fs::read_to_string(dir.join("suite.rs")).unwrap();
    let declared: Vec<&str> = suite
        .lines()
        .filter_map(|l| l.strip_prefix("mod ")?.strip_suffix(';'))
        .collect();
    let mut files = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let Some(name) = p
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_suffix(".rs"))
        else {
            continue;
        };
        if name == "suite" {
            continue;
        }
        files += 1;
        assert!(
            declared.contains(&name),
            "tests/{name}.rs is not declared in tests/suite.rs (`mod {name};`): it would never run"
        );
    }
    assert!(files >= 20, "{files} test files");
}
