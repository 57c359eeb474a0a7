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
