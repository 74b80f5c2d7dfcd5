//! The command line's reference and help, proved current and complete:
//! - docs/CLI.md is every command's `--help`, generated here (`CRASHSWEEP_BLESS=1` rewrites
//!   it), so no flag exists without its documentation there;
//! - every flag has a description, and every command's help ends with one example that uses
//!   only that command's flags;
//! - every `--flag` the README and the hand-written docs name exists on some command.

use crate::common;
use std::collections::BTreeSet;
use std::path::Path;

fn help(args: &[&str]) -> String {
    let o = common::cli().args(args).arg("--help").output().unwrap();
    assert!(o.status.success(), "{args:?} --help failed");
    String::from_utf8(o.stdout).unwrap()
}

/// The subcommands `crashsweep --help` lists (not clap's `help`).
fn commands() -> Vec<String> {
    let top = help(&[]);
    let list = top
        .split("Commands:\n")
        .nth(1)
        .expect("a Commands: section");
    list.lines()
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(String::from)
        .collect()
}

/// The `--flags` a help text defines (its option lines).
fn defined_flags(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for l in text.lines() {
        let t = l.trim_start();
        let t = t
            .strip_prefix("-h, ")
            .or_else(|| t.strip_prefix("-V, "))
            .unwrap_or(t);
        if l.starts_with("  ") && t.starts_with("--") {
            out.insert(t.split([' ', '=', '<']).next().unwrap().to_string());
        }
    }
    out
}

fn reference() -> String {
    let mut md = String::from(
        "# crashsweep command reference\n\n\
         Generated from the command line's own help (`crashsweep CMD --help`) by \
         `tests/cli_reference.rs`, which fails when this file is stale; \
         `CRASHSWEEP_BLESS=1 cargo test --release --test integration cli_reference` rewrites it. \
         What the commands do and how to read their files: [the README](../README.md), \
         [running jobs](RUNNING.md), [sweeps](SWEEPS.md), [sensitivity](SENSITIVITY.md).\n\n",
    );
    md.push_str("## `crashsweep`\n\n```text\n");
    md.push_str(&help(&[]));
    md.push_str("```\n");
    for c in commands() {
        md.push_str(&format!("\n## `crashsweep {c}`\n\n```text\n"));
        md.push_str(&help(&[&c]));
        md.push_str("```\n");
    }
    md
}

#[test]
fn docs_cli_md_is_every_commands_help() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/CLI.md");
    let want = reference();
    if std::env::var_os("CRASHSWEEP_BLESS").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "docs/CLI.md is stale: run CRASHSWEEP_BLESS=1 cargo test --release --test integration cli_reference"
    );
    assert!(commands().len() >= 9, "{:?}", commands());
}

#[test]
fn every_flag_is_described_and_every_help_ends_with_an_example() {
    for c in commands() {
        let text = help(&[&c]);
        let lines: Vec<&str> = text.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            let t = l.trim_start();
            let short = t.len() > 3 && t.as_bytes()[0] == b'-' && t.as_bytes()[2] == b',';
            if !(l.starts_with("  ") && (t.starts_with("--") || short)) {
                continue;
            }
            // `--flag <V>  description` on one line, or the description on the next.
            let same_line = t.split("  ").skip(1).any(|s| !s.trim().is_empty());
            let next = lines
                .get(i + 1)
                .is_some_and(|n| n.starts_with("          ") && !n.trim().is_empty());
            assert!(
                same_line || next,
                "`crashsweep {c}`: {t} has no description"
            );
        }
        let example = text
            .trim_end()
            .rsplit_once("Example:\n")
            .unwrap_or_else(|| panic!("`crashsweep {c} --help` ends without an example"))
            .1
            .trim();
        assert!(
            example.starts_with(&format!("crashsweep {c} ")) && !example.contains('\n'),
            "`crashsweep {c}`'s example is one command of its own: {example}"
        );
        let flags = defined_flags(&text);
        for w in example.split_whitespace().filter(|w| w.starts_with("--")) {
            assert!(
                flags.contains(w),
                "`crashsweep {c}`'s example uses {w}, which it has not"
            );
        }
    }
}

/// Flags of the other tools the docs show (cargo, pytest, maturin, pip, sbatch, the scripts).
const OTHER_TOOLS: &[&str] = &[
    // cargo
    "--release",
    "--test",
    "--workspace",
    "--all-targets",
    "--bench",
    "--noplot",
    "--path",
    // benches/device.sh
    "--accept-cpu-adapter",
    // sbatch
    "--parsable",
    "--dependency",
    "--cpus-per-task",
    "--gpus-per-task",
    "--requeue",
    "--open-mode",
    "--array",
];

#[test]
fn every_flag_the_docs_name_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut known: BTreeSet<String> = defined_flags(&help(&[]));
    for c in commands() {
        known.extend(defined_flags(&help(&[&c])));
    }
    let mut files = vec![root.join("README.md")];
    for e in std::fs::read_dir(root.join("docs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") && !p.ends_with("CLI.md") {
            files.push(p);
        }
    }
    let mut unknown = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let bytes = text.as_bytes();
        for (i, _) in text.match_indices("--") {
            // A flag starts a word: `--name`, lowercase, not inside a longer dash run.
            if i > 0 && !matches!(bytes[i - 1], b' ' | b'`' | b'(' | b'[' | b'\n' | b'"') {
                continue;
            }
            let name: String = text[i + 2..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '-')
                .collect();
            if name.is_empty() || !name.starts_with(|c: char| c.is_ascii_lowercase()) {
                continue;
            }
            let flag = format!("--{}", name.trim_end_matches('-'));
            if !known.contains(&flag) && !OTHER_TOOLS.contains(&flag.as_str()) {
                unknown.push(format!(
                    "{}: {flag}",
                    f.strip_prefix(root).unwrap().display()
                ));
            }
        }
    }
    assert!(
        unknown.is_empty(),
        "flags the docs name that no command has: {unknown:#?}"
    );
}

/// GitHub's anchor of a heading: lowercase, punctuation dropped but `-` and `_`, spaces to `-`.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

fn anchors(text: &str) -> BTreeSet<String> {
    let mut fenced = false;
    let mut out = BTreeSet::new();
    for l in text.lines() {
        if l.starts_with("```") {
            fenced = !fenced;
        } else if !fenced && l.starts_with('#') {
            out.insert(slug(l.trim_start_matches('#')));
        }
    }
    out
}

/// Every relative link and anchor of the README and docs/ resolves: the file exists, and the
/// `#anchor` is one of its headings.
#[test]
fn every_relative_link_and_anchor_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md"), root.join("python/README.md")];
    for e in std::fs::read_dir(root.join("docs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") {
            files.push(p);
        }
    }
    let mut broken = Vec::new();
    let mut checked = 0;
    for f in files.iter().filter(|f| f.exists()) {
        let text = std::fs::read_to_string(f).unwrap();
        let mut fenced = false;
        for line in text.lines() {
            if line.starts_with("```") {
                fenced = !fenced;
            }
            if fenced {
                continue;
            }
            for (i, _) in line.match_indices("](") {
                let rest = &line[i + 2..];
                let Some(end) = rest.find(')') else { continue };
                let target = &rest[..end];
                if target.contains("://") || target.starts_with("mailto:") {
                    continue;
                }
                checked += 1;
                let (path, anchor) = target.split_once('#').unwrap_or((target, ""));
                let file = if path.is_empty() {
                    f.clone()
                } else {
                    f.parent().unwrap().join(path)
                };
                let name = f.strip_prefix(root).unwrap().display().to_string();
                if !file.exists() {
                    broken.push(format!("{name}: {target} (no such file)"));
                } else if !anchor.is_empty()
                    && !anchors(&std::fs::read_to_string(&file).unwrap()).contains(anchor)
                {
                    broken.push(format!("{name}: {target} (no such heading)"));
                }
            }
        }
    }
    assert!(checked > 20, "only {checked} links found");
    assert!(broken.is_empty(), "broken links: {broken:#?}");
}

/// Every status a run can carry has its row in docs/RUNNING.md's table.
#[test]
fn every_status_is_documented() {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/RUNNING.md"))
            .unwrap();
    let names: BTreeSet<String> = (0..32)
        .map(|k| crashsweep::catalogue::status_name(1 << k))
        .filter(|n| n != "ok")
        .collect();
    assert!(names.len() >= 5, "{names:?}");
    for n in names {
        assert!(
            text.contains(&format!("| `{n}` |")),
            "docs/RUNNING.md has no row for `{n}`"
        );
    }
}
