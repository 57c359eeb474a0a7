//! The module graph of the library, as the README's code map states it:
//! each module imports only the modules listed for it here, and so the graph
//! has no cycle. Read from the sources (`crate::<module>` paths outside the
//! `#[cfg(test)]` part of each file).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// What each top-level module may import (README, "Map of the code").
const ALLOWED: &[(&str, &[&str])] = &[
    ("util", &[]),
    ("ltl", &[]),
    ("buchi", &["ltl"]),
    ("workspace", &[]),
    ("problem", &["ltl", "buchi", "workspace"]),
    ("plan", &["buchi", "workspace"]),
    ("tree", &["buchi", "workspace"]),
    ("check", &["ltl", "workspace", "plan"]),
    ("optimum", &["buchi", "workspace", "problem", "plan"]),
    ("generate", &["ltl", "buchi", "workspace", "problem"]),
    (
        "nn",
        &[
            "util",
            "buchi",
            "workspace",
            "problem",
            "plan",
            "optimum",
            "generate",
        ],
    ),
    (
        "sampling",
        &[
            "util",
            "buchi",
            "workspace",
            "problem",
            "tree",
            "optimum",
            "nn",
        ],
    ),
    (
        "planner",
        &[
            "buchi",
            "workspace",
            "problem",
            "tree",
            "plan",
            "check",
            "sampling",
        ],
    ),
    ("progress", &["planner", "plan"]),
    (
        "recording",
        &[
            "util",
            "buchi",
            "workspace",
            "problem",
            "tree",
            "plan",
            "nn",
            "sampling",
            "planner",
        ],
    ),
    (
        "debug",
        &[
            "util",
            "buchi",
            "workspace",
            "problem",
            "tree",
            "plan",
            "sampling",
            "planner",
            "recording",
        ],
    ),
    (
        "bench",
        &[
            "util",
            "ltl",
            "buchi",
            "workspace",
            "problem",
            "tree",
            "plan",
            "check",
            "optimum",
            "generate",
            "nn",
            "sampling",
            "planner",
        ],
    ),
];

/// `crate::<name>` imports of every top-level module, outside tests and comments.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut stack = vec![src.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("src readable") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let rel = path.strip_prefix(&src).expect("under src");
            let first = rel.components().next().expect("a component");
            let module = first
                .as_os_str()
                .to_string_lossy()
                .trim_end_matches(".rs")
                .to_string();
            // The binary (`main.rs` and its `cli/`) may use the whole library.
            if module == "lib" || module == "main" || module == "cli" {
                continue;
            }
            let text = std::fs::read_to_string(&path).expect("source readable");
            let code = text.split("#[cfg(test)]").next().unwrap_or("");
            let set = out.entry(module.clone()).or_default();
            for line in code.lines() {
                let line = line.split("//").next().unwrap_or("");
                for part in line.split("crate::").skip(1) {
                    let name: String = part
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    if !name.is_empty() && name != module {
                        set.insert(name);
                    }
                }
            }
        }
    }
    out
}

#[test]
fn every_module_imports_only_what_the_code_map_allows() {
    let allowed: BTreeMap<&str, BTreeSet<&str>> = ALLOWED
        .iter()
        .map(|(m, a)| (*m, a.iter().copied().collect()))
        .collect();
    let found = imports();
    let mut faults = Vec::new();
    for (module, uses) in &found {
        let Some(ok) = allowed.get(module.as_str()) else {
            faults.push(format!("{module}: a module the code map does not list"));
            continue;
        };
        for u in uses {
            if !ok.contains(u.as_str()) {
                faults.push(format!("{module} imports {u}"));
            }
        }
    }
    assert!(faults.is_empty(), "outside the code map: {faults:?}");
    // Every listed module exists (the table is not stale).
    for m in allowed.keys() {
        assert!(found.contains_key(*m), "{m} is listed but not in src/");
    }
}

#[test]
fn the_allowed_imports_form_no_cycle() {
    // Each module may import only modules listed before it: a topological order.
    let order: Vec<&str> = ALLOWED.iter().map(|(m, _)| *m).collect();
    for (i, (m, uses)) in ALLOWED.iter().enumerate() {
        for u in *uses {
            let j = order.iter().position(|x| x == u).expect("listed");
            assert!(j < i, "{m} may import {u}, listed after it");
        }
    }
}

/// The functions of `dir` (under `src/`, tests aside) longer than `most`
/// lines: (lines, file, name). A function runs from its `fn` line to the
/// first line that closes it at its own indentation (rustfmt's layout).
fn long_functions(dir: &str, most: usize) -> Vec<(usize, String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(dir);
    let mut out = Vec::new();
    let mut stack = vec![root];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("src readable") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let text = std::fs::read_to_string(&path).expect("source readable");
            let code = text.split("\n#[cfg(test)]").next().unwrap_or("");
            let lines: Vec<&str> = code.lines().collect();
            for (i, line) in lines.iter().enumerate() {
                let trimmed = line.trim_start();
                let indent = &line[..line.len() - trimmed.len()];
                let rest = ["pub(crate) ", "pub(super) ", "pub ", "const ", "unsafe "]
                    .iter()
                    .fold(trimmed, |t, p| t.strip_prefix(p).unwrap_or(t));
                let Some(sig) = rest.strip_prefix("fn ") else {
                    continue;
                };
                // A declaration without a body (a trait's) ends with `;`
                // before any line opens a body.
                let opens = lines[i..]
                    .iter()
                    .map(|l| l.trim_end())
                    .find(|l| l.ends_with('{') || l.ends_with(';'));
                // A one-line function closes on its own line.
                if opens.is_none_or(|l| l.ends_with(';')) || line.trim_end().ends_with('}') {
                    continue;
                }
                let name: String = sig
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                let close = format!("{indent}}}");
                if let Some(end) = lines[i..].iter().position(|l| l.trim_end() == close) {
                    let n = end + 1;
                    if n > most {
                        out.push((n, path.display().to_string(), name));
                    }
                }
            }
        }
    }
    out
}

#[test]
fn no_function_in_the_planner_sampling_or_workspace_is_over_100_lines() {
    let long: Vec<_> = ["planner", "sampling", "workspace"]
        .iter()
        .flat_map(|d| long_functions(d, 100))
        .collect();
    assert!(
        long.is_empty(),
        "functions over 100 lines (split them into their named steps): {long:?}"
    );
    // The count itself works: the workspace has functions, some over 30 lines.
    assert!(!long_functions("workspace", 30).is_empty());
}
