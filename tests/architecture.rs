//! The dependency direction of ARCHITECTURE.md, checked over `cargo metadata`:
//! `redrock-schemas` depends on no internal crate; `redrock-sim`, `redrock-analyze` and
//! `redrock-replay` depend only on `redrock-schemas`; only the umbrella sees everything.

use std::collections::{BTreeMap, BTreeSet};

#[test]
fn crates_depend_only_in_the_allowed_direction() {
    let out = std::process::Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let packages = meta["packages"].as_array().unwrap();
    let internal: BTreeSet<&str> = packages
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    let mut deps: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for p in packages {
        let name = p["name"].as_str().unwrap();
        let entry = deps.entry(name).or_default();
        for d in p["dependencies"].as_array().unwrap() {
            let dep = d["name"].as_str().unwrap();
            // Dev-dependencies count too: a test must not reach across layers either.
            if internal.contains(dep) {
                entry.insert(dep);
            }
        }
    }
    assert!(internal.contains("redrock-schemas") && internal.contains("redrock-sim"));
    for (name, used) in &deps {
        match *name {
            "redrock" => {}
            "redrock-schemas" => assert!(
                used.is_empty(),
                "redrock-schemas must not depend on {used:?}"
            ),
            "redrock-sim" | "redrock-analyze" | "redrock-replay" => {
                let bad: Vec<_> = used.iter().filter(|d| **d != "redrock-schemas").collect();
                assert!(
                    bad.is_empty(),
                    "{name} may depend only on redrock-schemas, not {bad:?}"
                );
            }
            other => panic!("crate {other} is not in ARCHITECTURE.md; add it there and here"),
        }
    }
}

/// Inside each crate, library modules sit below the command line: no module outside
/// `commands/`, `cli.rs` and `main.rs` names `commands::` (a command parses its arguments,
/// calls the library and prints; domain types and functions live in library modules).
#[test]
fn library_modules_do_not_reach_into_commands() {
    fn rust_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                rust_files(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut offenders = Vec::new();
    for krate in ["schemas", "sim", "analyze", "replay"] {
        let src = root.join(krate).join("src");
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        assert!(!files.is_empty(), "{}", src.display());
        for f in files {
            let rel = f.strip_prefix(&src).unwrap();
            let top = rel.components().next().unwrap().as_os_str();
            if top == "commands" || top == "cli.rs" || top == "main.rs" {
                continue;
            }
            let text = std::fs::read_to_string(&f).unwrap();
            for (k, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or_default();
                if code.contains("commands::") {
                    offenders.push(format!("{}:{}: {}", f.display(), k + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        offenders.is_empty(),
        "library modules importing commands:\n{}",
        offenders.join("\n")
    );
}

/// Imports run one way inside each crate: error, commands, cli, main. No command module
/// (the umbrella's too) names `cli::`: the errors and exit codes a command needs are in
/// its crate's `error.rs` (the policy itself in `redrock_schemas::exit`), and the argument
/// types in the commands themselves.
#[test]
fn command_modules_do_not_import_the_command_line() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut offenders = Vec::new();
    let mut seen = 0;
    for src in ["schemas/src", "sim/src", "analyze/src", "replay/src", "src"] {
        let dir = root.join(src).join("commands");
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries {
            let f = e.unwrap().path();
            if f.extension().is_none_or(|x| x != "rs") {
                continue;
            }
            seen += 1;
            let text = std::fs::read_to_string(&f).unwrap();
            for (k, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or_default();
                if code.contains("cli::") || code.contains("crate::cli") {
                    offenders.push(format!("{}:{}: {}", f.display(), k + 1, line.trim()));
                }
            }
        }
    }
    assert!(seen >= 15, "only {seen} command files found");
    assert!(
        offenders.is_empty(),
        "command modules importing cli:\n{}",
        offenders.join("\n")
    );
}

fn rust_files_but_tests(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "tests") {
                rust_files_but_tests(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs")
            && p.file_name().is_some_and(|n| n != "tests.rs")
        {
            out.push(p);
        }
    }
}

/// The module path of a file under src/: a/b.rs and a/b/mod.rs are [a, b].
fn module_of(rel: &std::path::Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().trim_end_matches(".rs").to_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// One module's reference to another.
struct Import {
    from: Vec<String>,
    to: Vec<String>,
    /// `file:line: code`, for messages.
    at: String,
}

/// The modules of the crate whose sources are in `src` (path -> file), and every reference
/// (`crate::a::b` or `super::b`, outside comments, resolved to the longest path that names a
/// module file) from one module to another that is neither its ancestor nor its descendant
/// (a child uses its parent's items by design). Test modules are left out.
fn imports(src: &std::path::Path) -> (BTreeMap<Vec<String>, String>, Vec<Import>) {
    let mut files = Vec::new();
    rust_files_but_tests(src, &mut files);
    let modules: BTreeMap<Vec<String>, String> = files
        .iter()
        .map(|f| {
            let rel = f.strip_prefix(src).unwrap();
            (module_of(rel), rel.display().to_string())
        })
        .collect();
    let related = |a: &[String], b: &[String]| a.starts_with(b) || b.starts_with(a);
    let mut found = Vec::new();
    for f in &files {
        let from = module_of(f.strip_prefix(src).unwrap());
        let text = std::fs::read_to_string(f).unwrap();
        for (k, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or_default();
            for (prefix, base) in [
                ("crate::", Vec::new()),
                ("super::", from[..from.len().saturating_sub(1)].to_vec()),
            ] {
                for (at, _) in code.match_indices(prefix) {
                    // `redrock_schemas::crate::` never occurs; skip `foo_super::`.
                    if code[..at].ends_with(|c: char| c.is_alphanumeric() || c == '_') {
                        continue;
                    }
                    let rest = &code[at + prefix.len()..];
                    let path: Vec<String> = rest
                        .split("::")
                        .map(|s| {
                            s.chars()
                                .take_while(|c| c.is_alphanumeric() || *c == '_')
                                .collect::<String>()
                        })
                        .take_while(|s| !s.is_empty())
                        .collect();
                    let mut target = base.clone();
                    let mut best = None;
                    for p in path {
                        target.push(p);
                        if modules.contains_key(&target) {
                            best = Some(target.clone());
                        }
                    }
                    if let Some(to) = best
                        && !related(&from, &to)
                    {
                        found.push(Import {
                            from: from.clone(),
                            to,
                            at: format!("{}:{}: {}", f.display(), k + 1, line.trim()),
                        });
                    }
                }
            }
        }
    }
    (modules, found)
}

const CRATES: [&str; 5] = ["schemas/src", "sim/src", "analyze/src", "replay/src", "src"];

/// No import circles between the modules of a crate: the references [`imports`] finds form
/// a graph without a cycle. Two circles in sim were broken by the circles issue:
/// `commands/run.rs` and `commands/resume.rs` (`print_outcome` now lives in
/// `commands/mod.rs`), and a 12-module one through `error.rs` (library modules take
/// `UsageError` from `redrock_schemas::exit`). A circle hidden behind the crate root's
/// re-exports is found too: see [`modules_reach_names_through_their_owners`].
#[test]
fn modules_import_one_way() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut circles = Vec::new();
    for krate in CRATES {
        let (modules, found) = imports(&root.join(krate));
        let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
        for i in found {
            edges.entry(i.from).or_default().insert(i.to);
        }
        // Strongly connected components with more than one module are circles.
        let names: Vec<&Vec<String>> = modules.keys().collect();
        let reach = |start: &Vec<String>| {
            let mut seen = BTreeSet::new();
            let mut stack = vec![start.clone()];
            while let Some(m) = stack.pop() {
                for n in edges.get(&m).into_iter().flatten() {
                    if seen.insert(n.clone()) {
                        stack.push(n.clone());
                    }
                }
            }
            seen
        };
        let reachable: BTreeMap<&Vec<String>, BTreeSet<Vec<String>>> =
            names.iter().map(|m| (*m, reach(m))).collect();
        let mut done = BTreeSet::new();
        for m in &names {
            if done.contains(*m) || !reachable[m].contains(*m) {
                continue;
            }
            let circle: Vec<String> = names
                .iter()
                .filter(|n| reachable[m].contains(**n) && reachable[*n].contains(*m))
                .map(|n| {
                    done.insert((*n).clone());
                    format!("{krate}/{}", modules[*n])
                })
                .collect();
            circles.push(circle.join(" <-> "));
        }
    }
    assert!(
        circles.is_empty(),
        "import circles:\n{}",
        circles.join("\n")
    );
}

/// The layers of each crate's top-level modules, lowest first (ARCHITECTURE.md, "Layers
/// inside each crate"). A module may import from its own layer and the layers below.
const LAYERS: [(&str, &[&[&str]]); 5] = [
    (
        "schemas/src",
        &[
            &["exit", "fast", "roles", "topic", "violation"],
            &["reader", "writer"],
            &["validate"],
            &["config", "synthetic"],
        ],
    ),
    (
        "sim/src",
        &[
            &["rng", "spatial", "world", "memory", "groups"],
            &["sim", "neural", "heuristic", "evolution", "parallel"],
            &["record", "ne", "sidecar", "presets", "spec", "resume"],
            &["experiment"],
            &["status"],
            &["error"],
            &["commands"],
            &["cli"],
            &["main"],
        ],
    ),
    (
        "analyze/src",
        &[
            &["stats", "roles", "plots", "config_diff", "sweep"],
            &["ingest"],
            &["error"],
            &["runs"],
            &["claims", "cycle", "headroom"],
            &["baselines"],
            &["report", "calibrate"],
            &["compare", "sensitivity"],
            &["commands"],
            &["cli"],
            &["main"],
        ],
    ),
    (
        "replay/src",
        &[
            &["catalog", "display"],
            &["error", "scene"],
            &["epoch", "blueprint"],
            &["foxglove"],
            &["export"],
            &["commands"],
            &["cli"],
            &["main"],
        ],
    ),
    ("src", &[&["commands"], &["main"]]),
];

/// Inside each crate, imports point down its layers ([`LAYERS`]): no module imports from a
/// module of a higher layer, and every top-level module has a layer (a new one must be
/// placed in ARCHITECTURE.md and here).
#[test]
fn imports_point_down_the_layers() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut upward = Vec::new();
    let mut unplaced = BTreeSet::new();
    for (krate, layers) in LAYERS {
        let layer_of = |m: &[String]| {
            let top = m.first()?;
            layers.iter().position(|l| l.contains(&top.as_str()))
        };
        let (modules, found) = imports(&root.join(krate));
        for m in modules.keys().filter(|m| !m.is_empty()) {
            if layer_of(m).is_none() {
                unplaced.insert(format!("{krate}/{}", m[0]));
            }
        }
        for i in found {
            if let (Some(from), Some(to)) = (layer_of(&i.from), layer_of(&i.to))
                && to > from
            {
                upward.push(format!(
                    "{} (layer {from}) imports {} (layer {to}): {}",
                    i.from.join("::"),
                    i.to.join("::"),
                    i.at
                ));
            }
        }
    }
    assert!(
        unplaced.is_empty(),
        "modules in no layer (add them to ARCHITECTURE.md and LAYERS): {unplaced:?}"
    );
    assert!(
        upward.is_empty(),
        "imports up the layers:\n{}",
        upward.join("\n")
    );
}

/// Modules take what they need from the module that owns it, not through the names the
/// crate root re-exports (`pub use` in lib.rs) for other crates: a path through the root
/// hides which module a module depends on, and with it a circle from the tests above.
#[test]
fn modules_reach_names_through_their_owners() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut offenders = Vec::new();
    for krate in CRATES {
        let src = root.join(krate);
        let Ok(lib) = std::fs::read_to_string(src.join("lib.rs")) else {
            continue;
        };
        // The names of `pub use a::{B, C};` and `pub use a::B;` in the root.
        let mut exported = BTreeSet::new();
        for item in lib.split("pub use ").skip(1) {
            let item = &item[..item.find(';').unwrap_or(item.len())];
            let names = item.rsplit_once("::{").map_or_else(
                || item.rsplit("::").next().unwrap_or_default().to_owned(),
                |(_, group)| group.trim_end_matches('}').to_owned(),
            );
            exported.extend(
                names
                    .split(',')
                    .map(|n| n.trim().to_owned())
                    .filter(|n| !n.is_empty()),
            );
        }
        let mut files = Vec::new();
        rust_files_but_tests(&src, &mut files);
        for f in files.iter().filter(|f| !f.ends_with("lib.rs")) {
            let text = std::fs::read_to_string(f).unwrap();
            let code: String = text
                .lines()
                .map(|l| l.split("//").next().unwrap_or_default())
                .collect::<Vec<_>>()
                .join("\n");
            let mut used = Vec::new();
            for (at, _) in code.match_indices("crate::") {
                let rest = &code[at + "crate::".len()..];
                if let Some(group) = rest.strip_prefix('{') {
                    let group = &group[..group.find('}').unwrap_or(group.len())];
                    used.extend(group.split(',').map(|n| n.trim().to_owned()));
                } else {
                    used.push(
                        rest.chars()
                            .take_while(|c| c.is_alphanumeric() || *c == '_')
                            .collect(),
                    );
                }
            }
            for name in used.into_iter().filter(|n| exported.contains(n)) {
                offenders.push(format!("{}: crate::{name}", f.display()));
            }
        }
    }
    assert!(
        offenders.is_empty(),
        "names taken through the crate root's re-exports:\n{}",
        offenders.join("\n")
    );
}

/// No source file outside the tests holds more than 800 lines: a file that grows past that
/// usually holds two jobs, and is split by job (ARCHITECTURE.md, "Files by job").
#[test]
fn no_source_file_is_over_800_lines() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for krate in CRATES {
        rust_files_but_tests(&root.join(krate), &mut files);
    }
    assert!(files.len() > 100, "the crates' sources are found");
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let lines = std::fs::read_to_string(f).unwrap().lines().count();
            (lines > 800).then(|| format!("{} ({lines} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "split by job:\n{}", long.join("\n"));
}
