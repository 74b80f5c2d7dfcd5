//! A model config may name a `base` and give only what it changes: defaults come from the base
//! (so a new parameter in the shipped config breaks no user's file), unknown keys are still
//! refused with file, key and line, and lists replace the base's whole.

use crate::common;
use common::scratch_dir;
use crashsweep::config::load_config;
use std::path::Path;

fn paper() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/paper.toml")
        .display()
        .to_string()
}

#[test]
fn a_config_over_a_base_resolves_like_the_base_with_its_changes() {
    let dir = scratch_dir("base-config");
    let child = dir.join("heavy.toml");
    std::fs::write(
        &child,
        format!(
            "base = \"{}\"\n\n[vehicle]\nmass_kg = 1300.0\n\n[upc]\ngrid_points = 51\n",
            paper()
        ),
    )
    .unwrap();
    let via_base = load_config(&child, &[]).unwrap();
    let sets = [
        "vehicle.mass_kg=1300.0".to_string(),
        "upc.grid_points=51".to_string(),
    ];
    let via_set = load_config(Path::new(&paper()), &sets).unwrap();
    assert_eq!(via_base.config, via_set.config);
    for case in 1..=6 {
        assert_eq!(
            via_base.resolve(case).unwrap(),
            via_set.resolve(case).unwrap()
        );
    }
    // A chain of bases, relative to each file, and --set on top of it all.
    let grandchild = dir.join("heavier.toml");
    std::fs::write(
        &grandchild,
        "base = \"heavy.toml\"\n[scenario]\nimpact_speed_kmh = 50.0\n",
    )
    .unwrap();
    let c = load_config(&grandchild, &["rails.force_scale=1.1".into()]).unwrap();
    assert_eq!(c.config.vehicle.mass_kg, 1300.0);
    assert_eq!(c.config.scenario.impact_speed_kmh, 50.0);
    assert_eq!(c.config.rails.force_scale, 1.1);
    assert_eq!(c.config.tyre, via_set.config.tyre);
    // Lists replace the base's whole: one case here.
    let one = dir.join("one_case.toml");
    std::fs::write(
        &one,
        format!(
            "base = \"{}\"\n[[cases]]\nid = 2\nname = \"ABS\"\nabs = true\nupc = false\neb = false\n",
            paper()
        ),
    )
    .unwrap();
    let c = load_config(&one, &[]).unwrap();
    assert_eq!(c.config.cases.len(), 1);
    assert!(c.resolve(1).is_err() && c.resolve(2).is_ok());
}

#[test]
fn bad_bases_and_unknown_keys_are_refused_naming_file_key_and_line() {
    let dir = scratch_dir("base-bad");
    let cases: [(&str, String, &[&str]); 4] = [
        (
            "unknown.toml",
            format!("base = \"{}\"\n\n[vehicle]\nmass_lb = 2600.0\n", paper()),
            &[
                "unknown.toml",
                "vehicle.mass_lb",
                "unknown field",
                "(line 4)",
            ],
        ),
        (
            "loop.toml",
            "base = \"loop.toml\"\n".into(),
            &["loop.toml", "`base`", "loop"],
        ),
        (
            "missing.toml",
            "base = \"nowhere.toml\"\n".into(),
            &[
                "missing.toml",
                "`base`",
                "cannot read the base config",
                "nowhere.toml",
            ],
        ),
        (
            "number.toml",
            "base = 3\n".into(),
            &["number.toml", "`base`", "file name"],
        ),
    ];
    for (name, text, needles) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let e = load_config(&path, &[]).unwrap_err().to_string();
        for n in needles {
            assert!(e.contains(n), "{name}: `{n}` missing from: {e}");
        }
    }
    // A value outside its range is still refused through a base.
    let path = dir.join("range.toml");
    std::fs::write(
        &path,
        format!("base = \"{}\"\n[vehicle]\nmass_kg = 1e-9\n", paper()),
    )
    .unwrap();
    let e = load_config(&path, &[]).unwrap_err().to_string();
    assert!(
        e.contains("vehicle.mass_kg") && e.contains("outside the valid range"),
        "{e}"
    );
}

#[test]
fn a_sweep_samples_dotted_keys_of_a_base_chained_model_config() {
    let dir = scratch_dir("base-sweep");
    std::fs::write(
        dir.join("model.toml"),
        format!("base = \"{}\"\n[vehicle]\nmass_kg = 1300.0\n", paper()),
    )
    .unwrap();
    let sweep = dir.join("sweep.toml");
    std::fs::write(
        &sweep,
        "[sweep]\nbase = \"model.toml\"\nn = 4\nseed = 1\nplan = \"random\"\nbackend = \"cpu\"\n\
         batch_size = 0\nscenarios_csv = false\nhistogram_bins = 4\n\n\
         [inputs.\"tyre.burckhardt_c1\"]\ndist = \"uniform\"\nlo = 1.0\nhi = 1.3\n",
    )
    .unwrap();
    let s = crashsweep::sweep::config::load_sweep(&sweep).unwrap();
    let d = crashsweep::sweep::run::draw(&s, 2);
    let p = crashsweep::sweep::run::resolve(&s, &d).unwrap();
    assert_eq!(p.mass_kg, 1300.0);
    assert_eq!(p.burckhardt_c1, d.values[0] as f32);
}
