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
