//! The WGSL vocabulary (flat structs, constants, bindings) is generated from the Rust
//! definitions: the checked-in shaders/params.wgsl, outputs.wgsl and constants.wgsl equal the
//! generator's output (`CRASHSWEEP_BLESS=1` rewrites them), and no hand-written shader file
//! defines a constant or struct of its own that the generated files hold.

use crashsweep::gpu::shader::SHADER_FILES;
use crashsweep::gpu::vocabulary::generated_files;
use std::path::Path;

#[test]
fn generated_shader_files_are_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let bless = std::env::var_os("CRASHSWEEP_BLESS").is_some();
    let mut stale = Vec::new();
    for (name, text) in generated_files() {
        let path = dir.join(name);
        if bless {
            std::fs::write(&path, &text).unwrap();
        }
        if std::fs::read_to_string(&path).unwrap_or_default() != text {
            stale.push(name);
        }
    }
    assert!(
        stale.is_empty(),
        "{stale:?} are stale: run CRASHSWEEP_BLESS=1 cargo test --release --test integration wgsl_vocabulary"
    );
}

/// `const NAME` and `struct NAME` definitions of a WGSL text.
fn definitions(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| {
            let l = l.trim_start();
            l.strip_prefix("const ")
                .or_else(|| l.strip_prefix("struct "))
                .map(|rest| {
                    rest.split(|c: char| !c.is_alphanumeric() && c != '_')
                        .next()
                        .unwrap_or("")
                        .to_string()
                })
        })
        .collect()
}

#[test]
fn every_shared_name_is_defined_once_in_the_generated_files() {
    let generated: Vec<(&str, String)> = generated_files();
    let names: Vec<String> = generated.iter().flat_map(|(_, t)| definitions(t)).collect();
    assert!(names.len() > 30, "{names:?}");
    let mut seen = std::collections::BTreeSet::new();
    for n in &names {
        assert!(seen.insert(n.clone()), "{n} generated twice");
    }
    for (file, text) in SHADER_FILES {
        if generated.iter().any(|(g, _)| g == file) {
            continue;
        }
        for d in definitions(text) {
            assert!(
                !names.contains(&d),
                "shaders/{file} defines {d}, which is generated from the Rust definitions"
            );
        }
        assert!(
            !text.contains("@binding("),
            "shaders/{file} declares a binding: they are generated (src/gpu/bindings.rs)"
        );
    }
}

#[test]
fn the_risk_slots_are_unrolled_for_every_slot() {
    // risk.wgsl writes each slot with a literal index (a computed index spills the scenario
    // state to scratch memory on lavapipe): one line per slot, for every slot there is.
    let (_, risk) = SHADER_FILES
        .iter()
        .find(|(f, _)| *f == "risk.wgsl")
        .unwrap();
    let slots = crashsweep::model::params::RISK_SLOTS;
    for k in 0..slots {
        for field in ["risk", "exceeds"] {
            let line = format!("(*o).{field}[{k}] =");
            assert_eq!(risk.matches(&line).count(), 1, "risk.wgsl: `{line}`");
        }
    }
    assert!(!risk.contains(&format!("(*o).risk[{slots}]")));
}
