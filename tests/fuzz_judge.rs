//! The fuzz harness's judgment of a refusal (tests/fuzz.rs): whether its message names the
//! file and the key (or the line of a syntax error), and its template for the census.

use super::*;

pub(super) fn set_key(s: &str) -> &str {
    s.split_once('=').map_or(s, |(k, _)| k).trim()
}

/// The key an error's Display names (`SOURCE: key `K`: ...`), canonical: list indices
/// dropped, TOML-quoted segments read as TOML reads them, stray quotes dropped.
pub(super) fn key_named(msg: &str) -> Option<String> {
    key_parts(msg).map(|parts| parts.join("."))
}

/// `key_named`'s key as its parts (a quoted part may hold a dot).
fn key_parts(msg: &str) -> Option<Vec<String>> {
    let rest = &msg[msg.find(": key `")? + 7..];
    let mut key = rest[..rest.find("`: ")?].to_string();
    // List indices outside quotes (`targets[3].metric`); inside, brackets are the name's own
    // (`parameters."rails.upper.force_kn[2]"`).
    let unquoted = |key: &str, i: usize| key[..i].matches('"').count().is_multiple_of(2);
    while let Some((i, j)) = key.find('[').zip(key.find(']')) {
        if i > j || !key[i + 1..j].chars().all(|c| c.is_ascii_digit()) || !unquoted(&key, i) {
            break;
        }
        key.replace_range(i..=j, "");
    }
    let parsed = toml::from_str::<toml::Table>(&format!("{key} = 0"))
        .ok()
        .map(|t| {
            let (mut v, mut parts) = (toml::Value::Table(t), vec![]);
            while let Some((k, next)) = v.as_table().and_then(|t| t.iter().next()) {
                parts.push(k.clone());
                v = next.clone();
            }
            parts
        });
    Some(parsed.unwrap_or_else(|| {
        key.replace(['"', '\''], "")
            .split('.')
            .map(String::from)
            .collect()
    }))
}

pub(super) fn has_line(msg: &str) -> bool {
    let mut at = msg.match_indices("line ").map(|(i, _)| &msg[i + 5..]);
    at.any(|r| r.starts_with(|c: char| c.is_ascii_digit()))
}

/// `word` in `msg` as a word of its own, or with its underscores as spaces.
pub(super) fn mentions(msg: &str, word: &str) -> bool {
    let w = |c: char| c.is_alphanumeric() || c == '_';
    [word.to_string(), word.replace('_', " ")].iter().any(|x| {
        let mut at = msg.match_indices(x.as_str()).map(|(i, _)| i);
        !x.is_empty() && at.any(|i| !msg[..i].ends_with(w) && !msg[i + x.len()..].starts_with(w))
    })
}

/// Why a refusal is not a clear error (`None`: it is one).
pub(super) fn unclear(loader: Loader, dir: &Path, case: &Case, msg: &str) -> Option<&'static str> {
    if msg.starts_with("--set: ") {
        // A --set is no file: its error names the --set and its key (or the whole string).
        let named = |k: &str| match k {
            "" => !msg.starts_with("--set: key `"), // an empty --set: nothing to name
            k => msg.starts_with(&format!("--set: key `{}`: ", excerpt(k, 200))),
        };
        let ok = case.sets.iter().any(|s| named(set_key(s)) || named(s));
        return (!ok).then_some("a --set error that names no key of the --set");
    }
    if loader == Loader::Set {
        return Some("a --set error that does not name the --set");
    }
    if loader == Loader::Shards {
        let dirs = case
            .shards
            .iter()
            .map(|s| dir.join(s).display().to_string());
        if !dirs.into_iter().any(|d| msg.contains(&d)) {
            return Some("names no shard's file");
        }
        let named = case.keys.iter().any(|k| mentions(msg, k));
        // A shard's own invariants (`check`) name the rule broken, not a field: documented.
        let rule = msg.contains(": inconsistent partial.json: ");
        // Shards of two configs: the refusal names where the recorded configs first differ
        // (the fuzzer's mixed sets pair shards of different studies), not the mutated field.
        let config = msg.contains("shard of a different") && msg.contains("(its ");
        let clear = named || rule || config || has_line(msg);
        return (!clear).then_some("names neither the changed field nor a line");
    }
    if !msg.contains(&dir.display().to_string()) {
        return Some("names no file");
    }
    // A required key the input lacks, in a table the input has: at the depth the seeds have it
    // (the message's key counted by its parts, which a quoted name with a dot keeps whole).
    let depth = |k: &str| k.matches('.').count();
    let named_depth = key_parts(msg).map_or(usize::MAX, |p| p.len().saturating_sub(1));
    let like = |k: &str, f: &str| {
        let want = if Some(k) == key_named(msg).as_deref() {
            named_depth
        } else {
            depth(k)
        };
        case.keys.iter().any(|s| s.ends_with(f) && depth(s) == want)
    };
    let missing = |k: &str| {
        let (table, field) = k.rsplit_once('.').unwrap_or(("", k));
        msg.contains("missing") && case.keys.contains(table) && like(k, &format!(".{field}"))
    };
    // Documented: a table that exists only as the parent of a sub-table's header (no header,
    // no keys of its own) and lacks a required field: serde's span is the sub-table's, the
    // same as for a field the sub-table lacks, so the sub-table is named (the parent is the
    // prefix of the key named).
    let implicit_parent = |k: &str| {
        let (table, field) = k.rsplit_once('.').unwrap_or(("", k));
        msg.contains("missing")
            && table.rsplit_once('.').is_some_and(|(parent, _)| {
                case.keys.contains(parent)
                    && like(&format!("{parent}.{field}"), &format!(".{field}"))
            })
    };
    match key_named(msg) {
        Some(k) if case.keys.contains(&k) || missing(&k) || implicit_parent(&k) => None,
        // An empty key (`"" = 1`): the message quotes it, the Display cannot.
        None if msg.contains("unknown field ``") => None,
        _ if case.syntax && has_line(msg) => None,
        Some(_) => Some("names a key that is not in the input"),
        None if has_line(msg) => Some("names a line but no key, and it is no syntax error"),
        None => Some("names neither a key nor a line"),
    }
}

/// A message as a template (a validation branch): quoted names, paths and words with a digit
/// (numbers, checksums) blanked.
pub(super) fn kind(msg: &str, dir: &Path) -> String {
    let msg = msg.replace(&dir.display().to_string(), "");
    let (mut out, mut word, mut quote) = (String::new(), String::new(), None);
    for ch in msg.chars().chain(['\n']) {
        if let Some(q) = quote {
            quote = (ch != q).then_some(q);
            out.extend(quote.is_none().then_some(ch));
        } else if ch.is_alphanumeric()
            || (ch == '.' && word.ends_with(|c: char| c.is_ascii_digit()))
        {
            word.push(ch);
        } else {
            let digit = word.contains(|c: char| c.is_ascii_digit());
            out += if digit { "N" } else { &word };
            word.clear();
            out.push(ch);
            if ch == '`' || ch == '"' {
                (quote, out) = (Some(ch), out + "_");
            }
        }
    }
    out.trim_end().chars().take(150).collect()
}

#[derive(Default)]
pub(super) struct Census {
    pub(super) distinct: HashSet<u64>,
    pub(super) accepted: usize,
    pub(super) kinds: BTreeMap<String, usize>,
    pub(super) max_time: Duration,
    /// Per failure class: how many, and the smallest case with its message.
    pub(super) failures: BTreeMap<String, (usize, String, Case)>,
    /// The first clear refusals, for the binary.
    pub(super) samples: Vec<(Case, String)>,
}

impl Census {
    pub(super) fn record(&mut self, loader: Loader, dir: &Path, case: Case) {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        (&case.files, &case.sets).hash(&mut h);
        self.distinct.insert(h.finish());
        let (v, t, fail) = judge(loader, dir, &case);
        self.max_time = self.max_time.max(t);
        match v {
            Verdict::Accepted => self.accepted += 1,
            Verdict::Refused(m) => {
                // A --set's key is the user's text: blanked, as quoted names are.
                let mut k = m.clone();
                for s in case.sets.iter().flat_map(|s| [set_key(s), s]) {
                    k = k.replacen(
                        &format!("--set: key `{}`", excerpt(s, 200)),
                        "--set: key `_`",
                        1,
                    );
                }
                *self.kinds.entry(kind(&k, dir)).or_default() += 1;
                if fail.is_none() && self.samples.len() < 5 {
                    self.samples.push((case.clone(), m));
                }
            }
            _ => {}
        }
        let Some((class, msg)) = fail else { return };
        let size = |c: &Case| c.files.iter().map(|f| f.1.len()).sum::<usize>();
        let f = self
            .failures
            .entry(class)
            .or_insert((0, msg.clone(), case.clone()));
        f.0 += 1;
        if size(&case) < size(&f.2) {
            (f.1, f.2) = (msg, case);
        }
    }
}

/// The binary, in no shard of a batch array.
pub(super) fn cli() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_crashsweep"));
    for v in "SLURM_ARRAY_TASK_ID JOB_COMPLETION_INDEX CRASHSWEEP_SHARDS".split(' ') {
        c.env_remove(v);
    }
    c
}

/// Refused cases through the binary (`run`, `sweep`, `sensitivity`, `merge`): exit 2, the
/// loader's message on stderr, nothing written in `--out` or beside it.
pub(super) fn through_binary(loader: Loader, dir: &Path, samples: &[(Case, String)]) {
    let listing = || {
        let names = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name());
        names.collect::<BTreeSet<_>>()
    };
    for (case, msg) in samples {
        call(loader, dir, case); // its files, as the loader saw them
        let (before, d) = (listing(), dir.display());
        let args = match loader {
            Loader::Model => format!("run\n--config\n{d}/input.toml\n--case\n1\n--out\n{d}/out"),
            Loader::Sweep => format!("sweep\n{d}/input.toml\n--out\n{d}/out"),
            Loader::Sensitivity => format!("sensitivity\n{d}/input.toml\n--out\n{d}/out"),
            Loader::Calibration | Loader::Curve => {
                format!("calibrate\n{d}/input.toml\n--out\n{d}/out")
            }
            _ => format!(
                "merge\n{d}/out\n{d}/{}",
                case.shards.join(&format!("\n{d}/"))
            ),
        };
        let sets = case.sets.iter().map(|s| format!("--set={s}"));
        let o = cli().args(args.split('\n')).args(sets).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", case.recipe);
        assert!(err.contains(msg.as_str()), "{loader:?}: {err} lacks {msg}");
        assert_eq!(listing(), before, "{loader:?}: something was written");
    }
}
