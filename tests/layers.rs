//! The library's layers import downwards only: a module may use its own layer and those below
//! it, never one above (src/lib.rs describes the layering).

use std::path::Path;

/// Lowest first; modules of one rank may use each other unless `APART` says not.
const LAYERS: &[(&str, u32)] = &[
    ("model", 0),
    // the model's layout macros, exported at the crate root
    ("flat_struct", 0),
    ("shared_consts", 0),
    ("error", 1),
    ("catalogue", 2),
    ("config", 3),
    ("config_section", 3), // the config schema's macro, exported at the crate root
    ("cpu", 4),
    ("gpu", 4),
    ("backend", 5),
    ("eval", 6),
    ("sweep", 7),
    ("sensitivity", 7),
    ("stats", 8),
    ("io", 9),
    ("analysis", 10),
    ("calibrate", 10),
    ("plot", 10),
    ("jobs", 11),
];

/// Modules of one rank that do not use each other either.
const APART: &[(&str, &str)] = &[("cpu", "gpu"), ("analysis", "plot"), ("calibrate", "plot")];

fn rank(module: &str) -> u32 {
    LAYERS
        .iter()
        .find(|(m, _)| *m == module)
        .map(|(_, r)| *r)
        .unwrap_or_else(|| panic!("module `{module}` has no layer in tests/layers.rs"))
}

fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_module_imports_a_layer_above_its_own() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let mut checked = 0;
    let mut upward = Vec::new();
    for path in all {
        let rel = path
            .strip_prefix(&src)
            .unwrap()
            .to_string_lossy()
            .to_string();
        // The binary (main.rs and its argument groups in cli/) stands above every layer.
        if rel == "main.rs" || rel == "lib.rs" || rel.starts_with("cli/") {
            continue;
        }
        let module = rel.split(['/', '.']).next().unwrap().to_string();
        let own = rank(&module);
        let text = std::fs::read_to_string(&path).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap();
            for part in code.split("crate::").skip(1) {
                let target: String = part
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if target.is_empty() || target == module {
                    continue;
                }
                checked += 1;
                let cross = APART
                    .iter()
                    .any(|&(a, b)| (module == a && target == b) || (module == b && target == a));
                if rank(&target) > own || cross {
                    upward.push(format!("src/{rel}:{}: {module} uses {target}", n + 1));
                }
            }
        }
    }
    assert!(checked > 50, "only {checked} imports seen");
    assert!(
        upward.is_empty(),
        "imports against the layering:\n{}",
        upward.join("\n")
    );
}
