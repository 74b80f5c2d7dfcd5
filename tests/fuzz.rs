//! A fuzzed front door (issue 23 point 6): property tests, on stable proptest, of the loaders
//! and validation of everything a user hands in, never a simulation: model configs
//! (`load_config` with `base` chains and `--set` overrides, then `resolve` of every case),
//! `--set` strings (`apply_set`), sweep configs (`load_sweep`, `preflight`), sensitivity
//! configs (`load_sensitivity`, `unit_range`), merge's shards (`read_shards` through
//! `check_merge` and `check_sensitivity_merge`), calibration configs and the curve files they
//! read (`load_calibration`; fuzz_calibration.rs).
//!
//! Why: the README promises that bad input "prints an error naming the file, the key and the
//! problem and exits with code 2 before anything is integrated or written". Hand-written
//! refusal tests cover what someone thought of; a mutation engine finds the rest.
//!
//! How: the shipped configs, and seeds for the branches they do not reach, are changed
//! structurally (`fuzz_inputs.rs`), with a small share of raw damage (syntax errors). Each call
//! runs on its own thread under `catch_unwind` and a 2 s bound. A refusal must name the file
//! and a key of the input (or the mutated one) or, for a syntax error, a line. Failures are
//! collected, not stopped at: one run lists every kind, each with its smallest input. Five
//! refused inputs of each file kind also go through the binary: exit 2, the same message,
//! nothing written. The binary otherwise runs only to write seed shards (analytic studies and
//! a two-scenario sweep).
//!
//! Documented exceptions (`unclear`), each correct behaviour: a `--set` error names the `--set`
//! and its key, not a file; an empty `--set` or key has nothing to name; a required key the
//! input lacks is named where the seeds have it; a shard's own invariants (`inconsistent
//! partial.json: ...`) name the rule broken, not a field; a missing or doubled shard is the
//! set's fault, not a field's.
//!
//! Size: `CRASHSWEEP_FUZZ_CASES` (default 12,500; each test takes its share, 114 % in all, and
//! at least 11,350 distinct inputs) and `CRASHSWEEP_FUZZ_SEED` (default 23: fixed, so CI is reproducible).
//! `--nocapture` shows each test's census: inputs, distinct, accepted, refused, the slowest
//! call, refusals by kind (the message with numbers, paths and quoted names blanked: the
//! validation branches the corpus reaches).

#[path = "fuzz_inputs.rs"]
mod inputs;

use crashsweep::error::excerpt;
use crashsweep::jobs::{merge, sensitivity_merge};
use inputs::*;
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use serde_json::Value as J;
use std::collections::{BTreeMap, BTreeSet, HashSet};
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The default CRASHSWEEP_FUZZ_CASES.
const CASES: u64 = 12_500;

/// The most one loader call may take: every input is small, so a slow one is a hang.
const LIMIT: Duration = Duration::from_secs(2);

fn total_cases() -> u64 {
    let v = std::env::var("CRASHSWEEP_FUZZ_CASES").ok();
    v.and_then(|v| v.parse().ok()).unwrap_or(CASES)
}

/// A deterministic runner of `share` percent of the cases (the test's name in the seed).
fn runner(name: &str, share: u64) -> TestRunner {
    let seed = std::env::var("CRASHSWEEP_FUZZ_SEED").unwrap_or("23".into());
    let mut bytes = [0u8; 32];
    for (b, s) in bytes.iter_mut().zip(format!("{seed}/{name}").bytes()) {
        *b = s;
    }
    let mut config = Config::with_cases((total_cases() * share / 100) as u32);
    config.failure_persistence = None;
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes))
}

fn repo_text(path: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap()
}

fn table(text: &str) -> toml::Table {
    toml::from_str(text).unwrap()
}

fn json_of(text: &str) -> J {
    from_toml(&toml::Value::Table(table(text)))
}

fn toml_text(v: &J) -> Option<String> {
    toml::to_string(&to_toml(v)?).ok()
}

fn parse(bytes: &[u8]) -> Option<toml::Table> {
    toml::from_str(std::str::from_utf8(bytes).ok()?).ok()
}

static PAPER: std::sync::LazyLock<toml::Table> =
    std::sync::LazyLock::new(|| table(&repo_text("configs/paper.toml")));

#[derive(Clone, Copy, PartialEq, Debug)]
enum Loader {
    Model,
    Set,
    Sweep,
    Sensitivity,
    Shards,
    Calibration,
    Curve,
}

/// One input: the files it writes into the work directory (the first is the one loaded), its
/// `--set` strings, and what a refusal may name.
#[derive(Clone, Debug, Default)]
pub struct Case {
    pub files: Vec<(String, Vec<u8>)>,
    pub sets: Vec<String>,
    /// The keys of every document involved and the mutated ones (shards: the mutated fields).
    pub keys: BTreeSet<String>,
    /// The input does not parse (as TOML, JSON): a line is enough.
    pub syntax: bool,
    pub shards: Vec<String>,
    pub recipe: String,
}

enum Verdict {
    Accepted,
    Refused(String),
    Panicked(String),
    Hung,
}

/// `f` on a thread of its own (8 MiB, as the binary's main thread): its panic caught, its time
/// bounded by `LIMIT` (a thread past it is left behind and reported as a hang).
fn guarded(f: impl FnOnce() -> Result<(), String> + Send + 'static) -> (Verdict, Duration) {
    let (tx, rx) = std::sync::mpsc::channel();
    let run = move || {
        let t = Instant::now();
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
        let _ = tx.send((r, t.elapsed()));
    };
    let thread = std::thread::Builder::new().stack_size(8 << 20);
    thread.spawn(run).unwrap();
    match rx.recv_timeout(LIMIT) {
        Ok((Ok(Ok(())), t)) => (Verdict::Accepted, t),
        Ok((Ok(Err(m)), t)) => (Verdict::Refused(m), t),
        Ok((Err(p), t)) => {
            let m = p.downcast_ref::<&str>().map(|s| s.to_string());
            let m = m.or(p.downcast_ref::<String>().cloned());
            (Verdict::Panicked(m.unwrap_or_default()), t)
        }
        Err(_) => (Verdict::Hung, LIMIT),
    }
}

/// Write the case's files and run its loader, and the validation the binary does next.
fn call(loader: Loader, dir: &Path, case: &Case) -> (Verdict, Duration) {
    for (name, bytes) in &case.files {
        std::fs::create_dir_all(dir.join(name).parent().unwrap()).unwrap();
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let input = dir.join(case.files.first().map_or("", |f| f.0.as_str()));
    let sets = case.sets.clone();
    let shards: Vec<PathBuf> = case.shards.iter().map(|s| dir.join(s)).collect();
    fn s(e: impl std::fmt::Display) -> String {
        e.to_string()
    }
    guarded(move || match loader {
        Loader::Model => {
            let c = crashsweep::config::load_config(&input, &sets).map_err(s)?;
            let mut ids = c.config.cases.iter().map(|k| k.id);
            ids.try_for_each(|id| c.resolve(id).map(drop)).map_err(s)
        }
        Loader::Set => {
            let mut t = PAPER.clone();
            crashsweep::config::apply_set(&mut t, &sets[0]).map_err(s)?;
            // Accepted: the key was there and keeps its type (an integer may become a float).
            let mut key = set_key(&sets[0]).split('.');
            let first = key.next().unwrap();
            let at = |t: &toml::Table| {
                let v = key.clone().try_fold(t.get(first)?, |v, k| v.get(k))?;
                Some(v.type_str().replace("integer", "float"))
            };
            assert!(at(&t).is_some(), "--set {}: accepted, no such key", sets[0]);
            assert_eq!(at(&PAPER), at(&t), "--set {}: another type", sets[0]);
            Ok(())
        }
        Loader::Sweep => {
            let w = crashsweep::sweep::config::load_sweep(&input).map_err(s)?;
            crashsweep::sweep::run::preflight(&w).map_err(s)
        }
        Loader::Sensitivity => {
            use crashsweep::{jobs::sensitivity::unit_range, sweep::run::Shard};
            let st = crashsweep::sensitivity::config::load_sensitivity(&input).map_err(s)?;
            unit_range(&st, Shard::WHOLE).map(drop).map_err(s)
        }
        Loader::Calibration | Loader::Curve => crashsweep::calibrate::load_calibration(&input)
            .map(drop)
            .map_err(s),
        Loader::Shards => match sensitivity_merge::is_sensitivity(&shards) {
            Ok(true) => sensitivity_merge::check_sensitivity_merge(&shards, false).map(drop),
            Ok(false) => merge::check_merge(&shards, false).map(drop),
            Err(e) => Err(e),
        }
        .map_err(s),
    })
}

#[path = "fuzz_judge.rs"]
mod judge_rules;

#[path = "fuzz_calibration.rs"]
mod calibration;
use judge_rules::{cli, kind, set_key, through_binary, unclear, Census};

/// Run a case: the verdict, the time, and `(failure class, message)` for a panic, a hang or an
/// unclear refusal.
fn judge(loader: Loader, dir: &Path, case: &Case) -> (Verdict, Duration, Option<(String, String)>) {
    let (v, t) = call(loader, dir, case);
    let fail = match &v {
        Verdict::Accepted => None,
        Verdict::Refused(m) => {
            unclear(loader, dir, case, m).map(|w| (format!("{w}: {}", kind(m, dir)), m.clone()))
        }
        Verdict::Panicked(m) => Some((format!("panic: {}", kind(m, dir)), m.clone())),
        Verdict::Hung => Some((format!("hang (over {LIMIT:?})"), String::new())),
    };
    (v, t, fail)
}

/// Each test's part of the cases (percent), of 10,000 distinct inputs at the default size, and
/// the fewest refusal kinds it may see (fewer: a generator gone blind).
fn plan(loader: Loader) -> (u64, u64, usize) {
    match loader {
        Loader::Model => (30, 3000, 40),
        Loader::Set => (20, 2300, 6),
        Loader::Sweep => (20, 1900, 30),
        Loader::Sensitivity => (20, 1800, 30),
        Loader::Shards => (10, 1000, 10),
        Loader::Calibration => (10, 1000, 30),
        Loader::Curve => (4, 350, 6),
    }
}

/// Run the loader's part of the cases of `strategy`, and the first clear refusals through the
/// binary; print the census; fail on any panic, hang or unclear refusal (with reproducers),
/// and on fewer distinct inputs or refusal kinds than `plan` asks.
fn fuzz<S: Strategy>(
    loader: Loader,
    dir: &Path,
    strategy: S,
    build: impl Fn(&S::Value) -> Option<Case>,
) {
    let census = std::cell::RefCell::new(Census::default());
    let (name, (share, quota, min_kinds)) = (format!("{loader:?}"), plan(loader));
    let (t, mut runner) = (Instant::now(), runner(&name, share));
    let each = |input: S::Value| {
        if let Some(case) = build(&input) {
            census.borrow_mut().record(loader, dir, case);
        }
        Ok(())
    };
    runner.run(&strategy, each).unwrap();
    let c = census.into_inner();
    let cases = runner.config().cases as usize;
    let (refused, distinct) = (c.kinds.values().sum::<usize>(), c.distinct.len());
    let failed: usize = c.failures.values().map(|f| f.0).sum();
    println!(
        "fuzz {name}: {cases} inputs, {distinct} distinct, {} accepted, {refused} refused, \
         {failed} failed, slowest call {:?}, {} refusal kinds, {:.1} s",
        c.accepted,
        c.max_time,
        c.kinds.len(),
        t.elapsed().as_secs_f64()
    );
    let mut kinds: Vec<_> = c.kinds.iter().collect();
    kinds.sort_by(|a, b| b.1.cmp(a.1));
    kinds.iter().for_each(|(k, n)| println!("  {n:6}  {k}"));
    if loader != Loader::Set {
        assert_eq!(c.samples.len(), 5, "{name}: too few clear refusals");
        through_binary(loader, dir, &c.samples);
    }
    let mut report = String::new();
    for (class, (count, msg, case)) in &c.failures {
        report += &format!("\n== {class} ({count} inputs)\nmessage: {msg}\n");
        for (file, bytes) in &case.files {
            let text = excerpt(&String::from_utf8_lossy(bytes), 1500);
            report += &format!("--- {file}\n{text}\n");
        }
        let recipe = excerpt(&case.recipe, 800);
        report += &format!("sets: {:?}\nrecipe: {recipe}\n", case.sets);
    }
    assert!(report.is_empty(), "fuzz {name}: failures:{report}");
    // Other sizes: 80 % distinct (the --set strings' pools run dry first).
    let quota = if total_cases() == CASES {
        quota as usize
    } else {
        cases * 4 / 5
    };
    assert!(distinct >= quota, "{name}: {distinct} distinct");
    assert!(c.accepted > 0 && refused > 0, "{name}: all inputs alike");
    assert!(c.kinds.len() >= min_kinds, "{name}: too few kinds");
}

/// What a `base` names: files `setup` writes, one a case writes (`base_mut.toml`, the paper
/// config mutated), a missing file, loops, a chain too deep, a directory, other types.
const BASE_REFS: &str = r#"v = ["paper.toml", "mid.toml", "deep_6.toml", "deep_0.toml",
    "missing.toml", "input.toml", "loop_a.toml", "base_mut.toml", "base_mut.toml", "",
    "sub/../paper.toml", "/nonexistent/paper.toml", "broken.toml", "sub", 5, ["paper.toml"]]"#;

/// The base configs every TOML case may name, besides the paper config (`setup`): each after a
/// line `# NAME`.
const BASES: &str = r#"
# mid.toml
base = "paper.toml"
vehicle.mass_kg = 1300.0
# loop_a.toml
base = "loop_b.toml"
# loop_b.toml
base = "loop_a.toml"
# broken.toml
[vehicle
mass_kg = 1
"#;

/// The base configs, a chain of ten and the `sub` directory in `dir`.
fn setup(dir: &Path) {
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let deep = (0..10).map(|k| format!("# deep_{k}.toml\nbase = \"deep_{}.toml\"\n", k + 1));
    let text = format!("{BASES}{}", deep.collect::<String>()).replace("deep_10", "paper");
    for file in text.split("# ").skip(1) {
        let (name, body) = file.split_once('\n').unwrap();
        std::fs::write(dir.join(name), body).unwrap();
    }
    std::fs::write(dir.join("paper.toml"), repo_text("configs/paper.toml")).unwrap();
    calibration::curve_files(dir);
}

/// The declared valid range of the key at `p` (model keys; sweep and sensitivity inputs).
fn range(p: &[Seg]) -> Option<(f64, f64)> {
    let model = crashsweep::config::ranges::range_of(&dotted(p));
    let input = match p {
        [Seg::Key(t), Seg::Key(name), ..] if t != "sweep" && t != "sensitivity" => {
            crashsweep::sweep::config::input_range(name)
        }
        _ => None,
    };
    model.or(input).map(|r| r.bounds())
}

/// A TOML case's recipe: (the seed, its mutations, raw damage), a `base` (of BASE_REFS) with,
/// for a model config, the paper's keys its child config gives, the mutations of
/// `base_mut.toml`, the `--set` strings.
type DocInput = (
    (Index, Vec<Op>, Option<Raw>),
    Option<(Index, Vec<Index>)>,
    Vec<Op>,
    Vec<String>,
);

fn doc_input(sets: BoxedStrategy<Vec<String>>) -> impl Strategy<Value = DocInput> {
    let ops = |n| prop::collection::vec(op(), n);
    let base = (any::<Index>(), prop::collection::vec(any::<Index>(), 1..6));
    let doc = (
        any::<Index>(),
        ops(1..5),
        prop::option::weighted(0.08, raw()),
    );
    (doc, prop::option::weighted(0.35, base), ops(1..3), sets)
}

fn keys_of(keys: &mut BTreeSet<String>, v: &J) {
    keys.extend(nodes(v).iter().map(|p| dotted(p)));
}

/// A TOML case from `seeds`; `base_at` is the table of its `base` (`None`: a model config,
/// whose base comes with a child config). An error may name a key of `schema` too.
fn build_doc(seeds: &[J], schema: &Keys, base_at: Option<&str>, inp: &DocInput) -> Option<Case> {
    let ((seed, ops, raw), base, base_ops, sets) = inp;
    let mut keys = schema.clone();
    let paper = from_toml(&toml::Value::Table(PAPER.clone()));
    let mut doc = seed.get(seeds).clone();
    let refs = json_of(BASE_REFS)["v"].as_array()?.clone();
    let base_ref = base.as_ref().map(|(b, _)| b.get(&refs).clone());
    match (base, base_at) {
        (Some((_, copied)), None) => {
            // A child config: a base and a few of the paper's values (the ops change them).
            doc = serde_json::json!({ "base": base_ref });
            for [section, key] in copied.iter().map(|i| i.get(&PAPER_LEAVES)) {
                let t = doc
                    .as_object_mut()?
                    .entry(section)
                    .or_insert(J::Object(Default::default()));
                t[key] = paper[section][key].clone();
            }
        }
        (Some(_), Some(section)) => {
            let t = doc.get_mut(section).and_then(J::as_object_mut);
            t.map(|t| t.insert("base".into(), base_ref.clone().unwrap()));
        }
        _ => {}
    }
    keys_of(&mut keys, &doc);
    let mut mutate = |doc: &mut J, ops: &[Op]| {
        let changed: Vec<_> = ops.iter().flat_map(|op| apply(doc, op, &range)).collect();
        keys.extend(changed.iter().map(|p| dotted(p)));
        keys_of(&mut keys, doc);
    };
    mutate(&mut doc, ops);
    let mut files = vec![];
    if base_ref == Some(J::from("base_mut.toml")) {
        let mut base = paper.clone();
        mutate(&mut base, base_ops);
        files.push(("base_mut.toml".to_string(), toml_text(&base)?.into_bytes()));
    }
    let mut bytes = toml_text(&doc)?.into_bytes();
    if let Some(r) = raw {
        bytes = apply_raw(&bytes, r);
        if let Some(t) = parse(&bytes) {
            keys_of(&mut keys, &from_toml(&toml::Value::Table(t)));
        }
    }
    keys.extend(sets.iter().map(|s| set_key(s).to_string()));
    let keys = keys
        .iter()
        .flat_map(|k| [k.clone(), k.replace(['"', '\''], "")])
        .collect();
    let syntax = parse(&bytes).is_none();
    files.insert(0, ("input.toml".to_string(), bytes));
    let (sets, recipe) = (sets.clone(), format!("{inp:?}"));
    Some(Case {
        files,
        sets,
        keys,
        syntax,
        recipe,
        ..Case::default()
    })
}

/// The paper config's `[section, key]` of every value: what a child config copies and a
/// `--set` names.
static PAPER_LEAVES: std::sync::LazyLock<Vec<[String; 2]>> = std::sync::LazyLock::new(|| {
    let sections = PAPER.iter().filter_map(|(s, v)| Some((s, v.as_table()?)));
    let leaves = sections.flat_map(|(s, t)| t.iter().map(move |(k, v)| (s, k, v)));
    leaves
        .filter(|l| !l.2.is_table())
        .map(|(s, k, _)| [s.clone(), k.clone()])
        .collect()
});

type Keys = BTreeSet<String>;

/// A TOML family's fuzz test: its seeds, each accepted as it stands, and `--set`s.
fn family(loader: Loader, seeds: &[&str], sets: BoxedStrategy<Vec<String>>) {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let seeds: Vec<J> = seeds.iter().map(|s| json_of(s)).collect();
    for s in &seeds {
        let mut case = Case::default();
        case.files
            .push(("input.toml".into(), toml_text(s).unwrap().into()));
        let v = call(loader, dir.path(), &case).0;
        assert!(matches!(v, Verdict::Accepted), "a seed is refused: {s}");
    }
    // The keys an error may name besides a case's own: those of every seed (a required key the
    // case lacks), of the paper config and of the chains of `setup`.
    let mut schema: Keys = ["base", "vehicle.mass_kg"].map(String::from).into();
    let paper = json_of(&repo_text("configs/paper.toml"));
    for s in seeds.iter().chain([&paper]) {
        keys_of(&mut schema, s);
    }
    let at = match loader {
        Loader::Sweep => Some("sweep"),
        Loader::Sensitivity => Some("sensitivity"),
        Loader::Calibration => Some("calibration"),
        _ => None,
    };
    let build = |i: &DocInput| build_doc(&seeds, &schema, at, i);
    fuzz(loader, dir.path(), doc_input(sets), build);
}

fn set_strings() -> BoxedStrategy<String> {
    let leaves = PAPER_LEAVES.iter().map(|p| p.join(".")).collect();
    let tables = PAPER.iter().filter(|(_, v)| v.is_table());
    let tables = tables.map(|(k, _)| k.clone()).chain(["rails.upper".into()]);
    set_string(leaves, tables.collect()).boxed()
}

fn no_sets() -> BoxedStrategy<Vec<String>> {
    Just(vec![]).boxed()
}

#[test]
fn model_configs_are_refused_naming_file_and_key() {
    let paper = repo_text("configs/paper.toml");
    // The other value of every choice key: the branches the paper config does not take.
    let swaps = r#""dp5"|"rk4"|"slip"|"ideal"|"fix"|"paper"|"consistent"|"paper"|= false|= true"#;
    let swaps: Vec<&str> = swaps.split('|').collect();
    let swap = |t: String, ab: &[&str]| t.replacen(ab[0], ab[1], 1);
    let variant = swaps.chunks(2).fold(paper.clone(), swap);
    let sets = prop::collection::vec(set_strings(), 1..3);
    let sets = prop_oneof![8 => Just(vec![]), 2 => sets].boxed();
    family(Loader::Model, &[&paper, &variant], sets);
}

#[test]
fn set_overrides_are_refused_naming_the_set_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let case = |s: &String| {
        let (sets, recipe) = (vec![s.clone()], s.clone());
        Some(Case {
            sets,
            recipe,
            ..Case::default()
        })
    };
    fuzz(Loader::Set, dir.path(), set_strings(), case);
}

#[test]
fn sweep_configs_are_refused_naming_file_and_key() {
    let seeds = [&repo_text("configs/sweep_default.toml"), SWEEP_SEED];
    family(Loader::Sweep, &seeds, no_sets());
}

#[test]
fn sensitivity_configs_are_refused_naming_file_and_key() {
    let default = repo_text("configs/sensitivity_default.toml");
    let seeds = SENSITIVITY_SEEDS.split("---").chain([default.as_str()]);
    family(Loader::Sensitivity, &seeds.collect::<Vec<_>>(), no_sets());
}

/// The studies of the seed shards, each split in two: a two-scenario sweep of a short run, an
/// analytic Morris study of two trajectories, an analytic Sobol study of two blocks.
const STUDIES: &str = r#"
sweep = { base = "short.toml", n = 2, seed = 1, plan = "random", backend = "cpu", batch_size = 0, scenarios_csv = false, histogram_bins = 4 }
inputs.impact_speed_kmh = { dist = "uniform", lo = 40.0, hi = 64.0 }
---
sensitivity = { seed = 1, method = "morris", model = "ishigami", trajectories = 2 }
---
sensitivity = { seed = 1, method = "sobol", model = "ishigami", n = 128, resamples = 2 }
"#;

#[test]
fn shards_are_refused_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let short = repo_text("configs/paper.toml").replace("t0_s = -1.5 ", "t0_s = -0.2 ");
    let short = short.replace("t_end_s = 1.5 ", "t_end_s = 0.3 ");
    std::fs::write(d.join("short.toml"), short).unwrap();
    let study = |(k, text): (usize, &str)| -> Vec<ShardSeed> {
        let config = d.join(format!("study{k}.toml"));
        std::fs::write(&config, text).unwrap();
        let job = table(text).keys().max().unwrap().clone(); // sweep | sensitivity
        let shard = |i: usize| {
            let (to, i) = (d.join(format!("s{k}_{i}")), format!("{i}/2"));
            let mut c = cli();
            c.arg(&job)
                .arg(&config)
                .arg("--out")
                .arg(&to)
                .args(["--shard", &i]);
            assert!(c.status().unwrap().success());
            let text = std::fs::read_to_string(to.join("partial.json")).unwrap();
            let mut env: J = serde_json::from_str(&text).unwrap();
            let format = env["format"].as_str().unwrap().to_string();
            ShardSeed {
                format,
                body: env["body"].take(),
            }
        };
        (0..2).map(shard).collect()
    };
    let seeds: Vec<_> = STUDIES.split("---").enumerate().map(study).collect();
    let build = |i: &ShardInput| Some(build_shards(&seeds, i));
    fuzz(Loader::Shards, d, shard_input(), build);
}

/// The judge itself: a refusal without file or key fails, as do panics and hangs.
#[test]
fn the_judge_fails_unclear_errors_panics_and_hangs() {
    let mut case = Case::default();
    case.keys.insert("vehicle.mass_kg".into());
    let judge = |m: &str| unclear(Loader::Model, Path::new("/w"), &case, m);
    assert_eq!(judge("/w/in.toml: key `vehicle.mass_kg`: is 0"), None);
    assert!(judge("/w/in.toml: is 0").is_some());
    assert!(judge("/w/in.toml: key `vehicle.iyy`: is 0").is_some());
    assert!(judge("in.toml: key `vehicle.mass_kg`: is 0").is_some());
    assert!(judge("/w/in.toml: expected `=` (line 3)").is_some());
    assert!(matches!(guarded(|| panic!("boom")).0, Verdict::Panicked(m) if m == "boom"));
    let slow = || {
        std::thread::sleep(LIMIT + Duration::from_millis(300));
        Ok(())
    };
    assert!(matches!(guarded(slow).0, Verdict::Hung));
}
