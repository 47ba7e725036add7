//! Every subcommand's `--help` names nothing that the documentation does not: each flag it
//! lists appears in `docs/` or the README (where the reference moved out of the README,
//! nothing was lost). The subcommands are found from the help itself, so a new one is
//! checked without being listed here.

use crate::common;

use std::collections::BTreeSet;

fn help(path: &[String]) -> String {
    let o = common::redrock()
        .args(path)
        .arg("--help")
        .output()
        .expect("redrock runs");
    assert!(o.status.success(), "{path:?} --help");
    String::from_utf8(o.stdout).unwrap()
}

/// The subcommand names of a help text's "Commands:" section.
fn subcommands(text: &str) -> Vec<String> {
    text.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_owned)
        .collect()
}

/// Every `--flag` a help text names.
fn flags(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (at, _) in text.match_indices("--") {
        let rest = &text[at + 2..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
            .collect();
        if name.len() > 1 && name.chars().next().is_some_and(|c| c.is_ascii_lowercase()) {
            out.insert(format!("--{name}"));
        }
    }
    out
}

#[test]
fn every_flag_of_every_subcommand_is_documented() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut docs = std::fs::read_to_string(root.join("README.md")).unwrap();
    for e in std::fs::read_dir(root.join("docs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") {
            docs.push_str(&std::fs::read_to_string(p).unwrap());
        }
    }
    let mut queue: Vec<Vec<String>> = vec![Vec::new()];
    let mut seen = 0;
    let mut missing = Vec::new();
    while let Some(path) = queue.pop() {
        let text = help(&path);
        seen += 1;
        for sub in subcommands(&text) {
            let mut next = path.clone();
            next.push(sub.clone());
            if !path.is_empty() && !docs.contains(&sub) {
                missing.push(format!("{}: the subcommand {sub}", path.join(" ")));
            }
            queue.push(next);
        }
        for flag in flags(&text) {
            if flag == "--help" || flag == "--version" {
                continue;
            }
            let documented = docs.match_indices(&flag).any(|(at, _)| {
                !docs[at + flag.len()..]
                    .starts_with(|c: char| c.is_ascii_alphanumeric() || c == '-')
            });
            if !documented {
                missing.push(format!("redrock {}: {flag}", path.join(" ")));
            }
        }
    }
    assert!(seen >= 15, "only {seen} help texts found");
    assert!(
        missing.is_empty(),
        "named by --help, not in docs/ or the README:\n{}",
        missing.join("\n")
    );
}
