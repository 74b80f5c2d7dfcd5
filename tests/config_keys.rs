//! The valid-range table covers every numeric key of the model config, once, and
//! docs/CONFIG_KEYS.md is generated from it (`CRASHSWEEP_BLESS=1` rewrites the file).

use crashsweep::config::ranges::{markdown, range_of, KEY_RANGES};
use std::path::Path;

fn numeric_keys(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => numeric_keys(sub, &key, out),
            toml::Value::Float(_) | toml::Value::Integer(_) => out.push(key),
            toml::Value::Array(a) if a.iter().all(|x| x.is_float() || x.is_integer()) => {
                out.push(key)
            }
            _ => {}
        }
    }
}

#[test]
fn every_numeric_key_has_exactly_one_range() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("configs/paper.toml")).unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    let mut keys = Vec::new();
    numeric_keys(&table, "", &mut keys);
    assert!(keys.len() > 90, "{keys:?}");
    for k in &keys {
        assert!(range_of(k).is_some(), "{k} has no declared valid range");
    }
    for r in KEY_RANGES.iter() {
        assert!(
            keys.iter().any(|k| k == r.key),
            "{} is not a config key",
            r.key
        );
        assert_eq!(
            KEY_RANGES.iter().filter(|o| o.key == r.key).count(),
            1,
            "{} declared twice",
            r.key
        );
    }
}

#[test]
fn config_keys_doc_is_generated_from_the_table() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/CONFIG_KEYS.md");
    let want = markdown();
    if std::env::var_os("CRASHSWEEP_BLESS").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "docs/CONFIG_KEYS.md is stale: run CRASHSWEEP_BLESS=1 cargo test --release --test integration config_keys"
    );
}

/// `CONFIG_TABLES` (how a missing top-level table is named) is `Config`'s top level.
#[test]
fn config_tables_are_the_configs_top_level() {
    let cfg = crate::common::paper_config(&[]);
    let table = toml::Table::try_from(&cfg.config).unwrap();
    let mut top: Vec<&str> = table.keys().map(String::as_str).collect();
    let mut listed = crashsweep::config::CONFIG_TABLES.to_vec();
    top.sort();
    listed.sort();
    assert_eq!(top, listed);
}
