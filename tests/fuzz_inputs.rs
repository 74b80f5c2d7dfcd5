//! The fuzzer's inputs (a submodule of tests/fuzz.rs): structure-aware mutations of a parsed
//! document, the proptest strategies that draw them, raw-text damage and `--set` strings.
//!
//! Every document is mutated as a JSON value: a partial.json is one, a TOML config is
//! converted (`from_toml`, `to_toml`; TOML's non-finite floats and datetimes, which JSON lacks,
//! travel as tagged strings). A mutation picks its target by an `Index` into the document's
//! nodes, so one recipe applies to any seed, and proptest's shrinking of an index moves it.

use proptest::prelude::*;
use proptest::sample::Index;
use serde_json::Value as J;

/// A step into a document: a table's key or a list's index.
#[derive(Debug, Clone, PartialEq)]
pub enum Seg {
    Key(String),
    Idx(usize),
}

impl Seg {
    pub fn key(&self) -> Option<&str> {
        match self {
            Seg::Key(k) => Some(k),
            Seg::Idx(_) => None,
        }
    }
}

/// The dotted key of a path, list indices dropped (`cases.id`): how errors name keys.
pub fn dotted(p: &[Seg]) -> String {
    p.iter().filter_map(Seg::key).collect::<Vec<_>>().join(".")
}

/// Tags of the TOML values JSON has no form for.
const FLOAT_TAG: &str = "\0f:";
const DATE_TAG: &str = "\0d:";

pub fn from_toml(v: &toml::Value) -> J {
    match v {
        toml::Value::String(s) => s.clone().into(),
        toml::Value::Integer(i) => (*i).into(),
        toml::Value::Float(x) => float(*x),
        toml::Value::Boolean(b) => (*b).into(),
        toml::Value::Datetime(d) => format!("{DATE_TAG}{d}").into(),
        toml::Value::Array(a) => a.iter().map(from_toml).collect(),
        toml::Value::Table(t) => {
            J::Object(t.iter().map(|(k, v)| (k.clone(), from_toml(v))).collect())
        }
    }
}

/// The TOML of a JSON value (`None`: null, which TOML lacks, or a list of them).
pub fn to_toml(v: &J) -> Option<toml::Value> {
    Some(match v {
        J::Null => return None,
        J::Bool(b) => toml::Value::Boolean(*b),
        J::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => toml::Value::Float(n.as_f64()?),
        },
        J::String(s) => match (s.strip_prefix(FLOAT_TAG), s.strip_prefix(DATE_TAG)) {
            (Some(x), _) => toml::Value::Float(x.parse().ok()?),
            (_, Some(d)) => toml::Value::Datetime(d.parse().ok()?),
            _ => toml::Value::String(s.clone()),
        },
        J::Array(a) => toml::Value::Array(a.iter().filter_map(to_toml).collect()),
        J::Object(t) => toml::Value::Table(
            t.iter()
                .filter_map(|(k, v)| Some((k.clone(), to_toml(v)?)))
                .collect(),
        ),
    })
}

fn float(x: f64) -> J {
    if x.is_finite() {
        x.into()
    } else {
        format!("{FLOAT_TAG}{x}").into()
    }
}

fn int(v: i128) -> J {
    match (u64::try_from(v), i64::try_from(v)) {
        (Ok(u), _) => u.into(),
        (_, Ok(i)) => i.into(),
        _ => float(v as f64),
    }
}

/// The number and whether it is an integer.
fn num(v: &J) -> Option<(f64, bool)> {
    match v {
        J::Number(n) => Some((n.as_f64()?, n.is_i64() || n.is_u64())),
        J::String(s) => Some((s.strip_prefix(FLOAT_TAG)?.parse().ok()?, false)),
        _ => None,
    }
}

pub fn node_mut<'a>(root: &'a mut J, p: &[Seg]) -> Option<&'a mut J> {
    p.iter().try_fold(root, |n, s| match (n, s) {
        (J::Object(t), Seg::Key(k)) => t.get_mut(k),
        (J::Array(a), Seg::Idx(i)) => a.get_mut(*i),
        _ => None,
    })
}

/// Visit the nodes below `n` depth first (`shallow`: at most two deep) until `f` says stop.
fn visit(n: &J, at: &mut Vec<Seg>, shallow: bool, f: &mut dyn FnMut(&[Seg], &J) -> bool) -> bool {
    let kids: Box<dyn Iterator<Item = (Seg, &J)>> = match n {
        J::Object(t) => Box::new(t.iter().map(|(k, v)| (Seg::Key(k.clone()), v))),
        J::Array(a) => Box::new(a.iter().enumerate().map(|(i, v)| (Seg::Idx(i), v))),
        _ => return false,
    };
    for (s, kid) in kids {
        at.push(s);
        let stop = f(at, kid) || ((!shallow || at.len() < 2) && visit(kid, at, shallow, f));
        at.pop();
        if stop {
            return true;
        }
    }
    false
}

/// Every node's path below the root.
pub fn nodes(root: &J) -> Vec<Vec<Seg>> {
    let mut out = vec![];
    visit(root, &mut vec![], false, &mut |p, _| {
        out.push(p.to_vec());
        false
    });
    out
}

/// A mutation's target: an index into the nodes (`shallow`: into those at most two deep, a
/// partial.json's fields rather than its sketches' bins).
#[derive(Debug, Clone)]
pub struct Target(pub Index, pub bool);

#[derive(Debug, Clone)]
pub enum Num {
    Scale(f64),
    Set(f64),
    SetInt(i128),
    /// The key's declared valid range: its low end, high end, just below, just above.
    Bound(u8),
    /// An integer as a float, a float as an integer.
    Flip,
}

#[derive(Debug, Clone)]
pub enum ListEdit {
    Dup,
    Reverse,
    Truncate(usize),
    /// Continue the list to this length (a numeric list as a ramp, distinct and increasing).
    Grow(usize),
}

#[derive(Debug, Clone)]
pub enum Op {
    Replace(Target, toml::Value),
    Num(Target, Num),
    Delete(Target),
    Add(Target, String, toml::Value),
    Rename(Target, String),
    List(Target, ListEdit),
    Empty(Target),
}

/// Key names and words the configs and partial.json use, and some they do not.
const VOCAB: &str = "base dist lo hi mode mean sd mu sigma value values weights out_of_range n \
    seed plan method model cases id abs upc eb name kind criterion trajectories levels points \
    grid nominal inputs case mass_kg impact_speed_kmh rails.force_scale shard_index shard_count \
    first end identity version format checksum body backend reject sobol morris lhs random \
    ishigami g_function crash uniform normal fixed discrete triangular lognormal ideal \
    paper.toml rk4 dp5 bs3 hic15 threshold weibull cpu gpu auto";

fn pool<T: std::str::FromStr + Clone + std::fmt::Debug + 'static>(s: &str) -> Vec<T> {
    s.split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect()
}

pub fn word() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => prop::sample::select(pool::<String>(VOCAB)),
        3 => "[a-z_]{1,10}",
        1 => "\\PC{0,6}",
    ]
}

fn special_f64() -> impl Strategy<Value = f64> {
    let special = "0 -0 -1 1 0.5 1e300 -1e300 1e-300 1.7976931348623157e308 2.2e-308 NaN inf \
        -inf 1000000001 4294967296";
    prop_oneof![
        prop::sample::select(pool::<f64>(special)),
        -10.0..100.0f64,
        any::<f64>()
    ]
}

fn special_int() -> impl Strategy<Value = i128> {
    let special = "0 -1 1 2 3 7 64 1000 1048576 4294967296 9223372036854775807 \
        -9223372036854775808 9223372036854775808 18446744073709551615";
    prop_oneof![
        prop::sample::select(pool::<i128>(special)),
        -10i128..200,
        any::<i64>().prop_map(i128::from),
    ]
}

/// A TOML value of any type, nested a little.
pub fn value() -> impl Strategy<Value = toml::Value> {
    let leaf = prop_oneof![
        any::<bool>().prop_map(toml::Value::Boolean),
        special_int().prop_map(|i| i64::try_from(i).unwrap_or(-1).into()),
        special_f64().prop_map(toml::Value::Float),
        word().prop_map(toml::Value::String),
        "\\PC{0,24}".prop_map(toml::Value::String),
        Just(toml::Value::Datetime(
            "1979-05-27T07:32:00Z".parse().unwrap()
        )),
    ];
    leaf.prop_recursive(2, 8, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(toml::Value::Array),
            prop::collection::btree_map(word(), inner, 0..3)
                .prop_map(|m| toml::Value::Table(m.into_iter().collect())),
        ]
    })
}

pub fn op() -> impl Strategy<Value = Op> {
    let t = || (any::<Index>(), any::<bool>()).prop_map(|(i, s)| Target(i, s));
    let num = prop_oneof![
        3 => prop::sample::select(pool::<f64>("-1 0 0.5 2 10 1e3 1e6 1e-6 1e12 1.000000001"))
            .prop_map(Num::Scale),
        2 => special_f64().prop_map(Num::Set),
        2 => special_int().prop_map(Num::SetInt),
        3 => (0u8..4).prop_map(Num::Bound),
        1 => Just(Num::Flip),
    ];
    let list = prop_oneof![
        10 => Just(ListEdit::Dup),
        10 => Just(ListEdit::Reverse),
        10 => (0usize..3).prop_map(ListEdit::Truncate),
        10 => prop::sample::select(vec![6usize, 9, 33, 65, 1025]).prop_map(ListEdit::Grow),
        // Past the cap of 10,000 discrete values and grid points: rare, it is slow to parse.
        1 => Just(ListEdit::Grow(20_000)),
    ];
    prop_oneof![
        15 => (t(), value()).prop_map(|(t, v)| Op::Replace(t, v)),
        30 => (t(), num).prop_map(|(t, n)| Op::Num(t, n)),
        12 => t().prop_map(Op::Delete),
        8 => (t(), word(), value()).prop_map(|(t, k, v)| Op::Add(t, k, v)),
        6 => (t(), word()).prop_map(|(t, k)| Op::Rename(t, k)),
        10 => (t(), list).prop_map(|(t, e)| Op::List(t, e)),
        4 => t().prop_map(Op::Empty),
    ]
}

/// The target among the nodes that `ok` accepts, the root too where `root` (counted, then
/// found: a partial.json has tens of thousands of nodes).
fn pick(v: &J, t: &Target, root: bool, ok: &dyn Fn(&J) -> bool) -> Option<Vec<Seg>> {
    let mut n = root as usize;
    visit(v, &mut vec![], t.1, &mut |_, x| {
        n += ok(x) as usize;
        false
    });
    let mut k = (n > 0).then(|| t.0.index(n))?;
    if root && k == 0 {
        return Some(vec![]);
    }
    k -= root as usize;
    let mut found = None;
    visit(v, &mut vec![], t.1, &mut |p, x| {
        if ok(x) && k == 0 {
            found = Some(p.to_vec());
        }
        k -= (ok(x) && k > 0) as usize;
        found.is_some()
    });
    found
}

/// A key's declared valid range, by its path.
pub type Range = dyn Fn(&[Seg]) -> Option<(f64, f64)>;

/// Apply `op` to `doc`; the paths it changed (a deleted key is in no document, but an error
/// may name it). `range` gives a path's declared valid range.
pub fn apply(doc: &mut J, op: &Op, range: &Range) -> Vec<Vec<Seg>> {
    let any = &|_: &J| true;
    let table = &|n: &J| n.is_object();
    let path = match op {
        Op::Replace(t, _) | Op::Delete(t) | Op::Rename(t, _) => pick(doc, t, false, any),
        Op::Num(t, _) => pick(doc, t, false, &|n| num(n).is_some()),
        Op::Add(t, ..) => pick(doc, t, true, table),
        Op::List(t, _) => pick(doc, t, false, &J::is_array),
        Op::Empty(t) => pick(doc, t, true, &|n| n.is_object() || n.is_array()),
    };
    let Some(path) = path else { return vec![] };
    let mut changed = vec![path.clone()];
    let (parent, last) = match path.split_last() {
        Some((last, parent)) => (parent.to_vec(), Some(last.clone())),
        None => (vec![], None),
    };
    let n = node_mut(doc, &path).unwrap();
    match op {
        Op::Replace(_, v) => *n = from_toml(v),
        Op::Add(_, k, v) => {
            n.as_object_mut().unwrap().insert(k.clone(), from_toml(v));
            changed.push([path.clone(), vec![Seg::Key(k.clone())]].concat());
        }
        Op::Num(_, e) => {
            let (x, is_int) = num(n).unwrap();
            let set = |v: f64| if is_int { int(v as i128) } else { float(v) };
            *n = match (e, range(&path)) {
                (Num::Scale(f), _) => set(x * f),
                (Num::Set(v), _) => float(*v),
                (Num::SetInt(v), _) => int(*v),
                (Num::Bound(k), Some((lo, hi))) => {
                    let eps = |v: f64| v.abs().max(1.0) * 1e-9;
                    set([lo, hi, lo - eps(lo), hi + eps(hi)][*k as usize % 4])
                }
                (Num::Bound(_), None) => set(-x),
                (Num::Flip, _) if is_int => float(x),
                (Num::Flip, _) => int(x.trunc() as i128),
            };
        }
        Op::List(_, e) => {
            let l = n.as_array_mut().unwrap();
            match e {
                ListEdit::Dup => *l = l.iter().flat_map(|v| [v.clone(), v.clone()]).collect(),
                ListEdit::Reverse => l.reverse(),
                ListEdit::Truncate(k) => l.truncate(*k),
                ListEdit::Grow(k) if !l.is_empty() => grow(l, *k),
                _ => {}
            }
        }
        Op::Empty(_) if n.is_object() => *n = J::Object(Default::default()),
        Op::Empty(_) => *n = J::Array(vec![]),
        Op::Delete(_) | Op::Rename(..) => {
            let p = node_mut(doc, &parent).unwrap();
            let v = match (p, &last) {
                (J::Object(t), Some(Seg::Key(k))) => t.remove(k),
                (J::Array(a), Some(Seg::Idx(i))) => Some(a.remove(*i)),
                _ => None,
            };
            if let (Op::Rename(_, new), Some(v)) = (op, v) {
                if let Some(t) = node_mut(doc, &parent).unwrap().as_object_mut() {
                    t.insert(new.clone(), v);
                    changed.push([parent, vec![Seg::Key(new.clone())]].concat());
                }
            }
        }
    }
    changed
}

fn grow(l: &mut Vec<J>, n: usize) {
    match l.iter().map(num).collect::<Option<Vec<_>>>() {
        Some(xs) => {
            let (first, last, is_int) = (xs[0].0, xs[xs.len() - 1].0, xs[0].1);
            let step = (last - first).max(1.0) / (xs.len().max(2) - 1) as f64;
            for k in xs.len()..n {
                let v = first + step * k as f64;
                l.push(if is_int { int(v as i128) } else { float(v) });
            }
        }
        None => {
            // Tables and strings: at most 1025, and 8 times as many (a partial.json's groups are
            // 200 kB each; 20,000 tables are slow to parse, and no further test).
            let more = n.min(1025).min(8 * l.len()).saturating_sub(l.len());
            *l = l.iter().cycle().take(l.len() + more).cloned().collect();
        }
    }
}

/// Damage to the text itself: syntax errors, truncation, bytes that are not UTF-8.
#[derive(Debug, Clone)]
pub enum Raw {
    Truncate(Index),
    DelLine(Index),
    DupLine(Index),
    Insert(Index, Vec<u8>),
    Byte(Index, u8),
}

pub fn raw() -> impl Strategy<Value = Raw> {
    let mut junk: Vec<Vec<u8>> =
        pool::<String>("= [ ]] \" ''' [x] [[cases]] {\"a\": \\ # , 1e999 nan +inf 0x1F 1979-05-27")
            .into_iter()
            .chain(["\n[x]\n", "= =", "\0", "\u{feff}", "\r", "\n\"\" = 1\n"].map(String::from))
            .map(String::into_bytes)
            .collect();
    junk.extend([b"\xff\xfe".to_vec(), b"\xc3".to_vec()]);
    junk.extend(["\nx = ", "\n{\"a\": "].map(|h| format!("{h}{}", "[".repeat(400)).into_bytes()));
    prop_oneof![
        any::<Index>().prop_map(Raw::Truncate),
        any::<Index>().prop_map(Raw::DelLine),
        any::<Index>().prop_map(Raw::DupLine),
        (any::<Index>(), prop::sample::select(junk)).prop_map(|(i, j)| Raw::Insert(i, j)),
        (any::<Index>(), any::<u8>()).prop_map(|(i, b)| Raw::Byte(i, b)),
    ]
}

pub fn apply_raw(text: &[u8], r: &Raw) -> Vec<u8> {
    let at = |i: &Index| {
        // A char boundary, so that only the junk of `Insert` and `Byte` breaks UTF-8.
        let mut p = i.index(text.len() + 1);
        while p < text.len() && (text[p] & 0xC0) == 0x80 {
            p += 1;
        }
        p
    };
    let lines: Vec<&[u8]> = text.split(|b| *b == b'\n').collect();
    let k = |i: &Index| i.index(lines.len());
    match r {
        Raw::Truncate(i) => text[..at(i)].to_vec(),
        Raw::DelLine(i) => [&lines[..k(i)], &lines[k(i) + 1..]].concat().join(&b'\n'),
        Raw::DupLine(i) => [&lines[..=k(i)], &lines[k(i)..]].concat().join(&b'\n'),
        Raw::Insert(i, j) => [&text[..at(i)], &j[..], &text[at(i)..]].concat(),
        Raw::Byte(i, b) => {
            let mut t = text.to_vec();
            if let Some(x) = (!t.is_empty()).then(|| i.index(t.len())) {
                t[x] = *b;
            }
            t
        }
    }
}

/// A `--set` string over the config's scalar keys `leaves` and tables `tables`: well formed or
/// not (no `=`, unknown key, a table, past a scalar, a bad TOML value, another type).
pub fn set_string(leaves: Vec<String>, tables: Vec<String>) -> impl Strategy<Value = String> {
    let odd = pool::<String>("cases.id risks.mu . a..b \"vehicle\".mass_kg vehicle.mass_kg.x");
    let key = prop_oneof![
        8 => prop::sample::select(leaves.clone()),
        2 => prop::sample::select(tables),
        1 => prop::sample::select(leaves).prop_map(|k| format!(" {} ", k.replace('.', " . "))),
        1 => prop::sample::select(odd),
        2 => "[a-z_.]{0,20}",
        1 => "\\PC{0,12}",
    ];
    let sep = prop::sample::select(vec!["=", "=", "=", " = ", "==", ":", "", "=\n"]);
    let vals =
        "1300 1.5e3 -1 0 1e999 nan inf -inf true [0,120,170,215,700] [] [1,\"a\"] \"ideal\" \
        ideal bare-word_1 {a=1} [1, \"open 1979-05-27 0x10 1_000 0.0001 1e-6 rk4 paper [[1]] \
        [0.0,0.1,0.5,0.6,0.7]";
    let val = prop_oneof![
        6 => prop::sample::select(pool::<String>(vals)),
        1 => prop::sample::select(vec!["", " ", "1 2", "\"x\" # comment"]).prop_map(String::from),
        3 => value().prop_map(|v| v.to_string()),
        1 => "\\PC{0,16}",
    ];
    prop_oneof![
        12 => (key, sep, val).prop_map(|(k, s, v)| format!("{k}{s}{v}")),
        1 => "\\PC{0,40}",
    ]
}

/// A sweep seed beyond configs/sweep_default.toml: every distribution, dotted keys, lhs.
pub const SWEEP_SEED: &str = r#"
sweep = { base = "paper.toml", n = 64, seed = 7, plan = "lhs", backend = "cpu", batch_size = 16, scenarios_csv = true, histogram_bins = 10 }
[inputs]
case = { dist = "fixed", value = 3 }
impact_speed_kmh = { dist = "truncated_normal", mean = 50.0, sd = 5.0, lo = 40.0, hi = 60.0 }
mass_kg = { dist = "normal", mean = 1250.0, sd = 80.0, out_of_range = "reject" }
cg_height_m = { dist = "triangular", lo = 0.45, mode = 0.5, hi = 0.6 }
belt_total_stiffness_npm = { dist = "lognormal", mu = 11.5, sigma = 0.1, out_of_range = "reject" }
"rails.force_scale" = { dist = "discrete", values = [0.9, 1.0, 1.1], weights = [1.0, 2.0, 1.0] }
"tyre.burckhardt_c1" = { dist = "uniform", lo = 1.0, hi = 1.3 }
"#;

/// Sensitivity seeds beyond configs/sensitivity_default.toml: Morris by case, a grid, the
/// analytic models.
pub const SENSITIVITY_SEEDS: &str = r#"
sensitivity = { base = "paper.toml", seed = 3, method = "morris", trajectories = 10, levels = 4, optimal_from = 20, resamples = 100, confidence_level = 0.9, by_case = true, cases = [1, 4], backend = "cpu", batch_size = 64 }
inputs.impact_speed_kmh = { dist = "uniform", lo = 40.0, hi = 64.0 }
inputs."rails.force_scale" = { dist = "triangular", lo = 0.85, mode = 1.0, hi = 1.15 }
---
sensitivity = { base = "paper.toml", seed = 4, method = "grid", cases = [1, 2] }
grid.impact_speed_kmh = { lo = 40.0, hi = 64.0, points = 5 }
grid.mass_kg = { values = [1000.0, 1200.0, 1400.0] }
nominal.cg_height_m = 0.5
---
sensitivity = { seed = 2, method = "sobol", model = "ishigami", n = 256, second_order = true, resamples = 200 }
---
sensitivity = { seed = 5, method = "morris", model = "g_function", trajectories = 8, levels = 6 }
"#;

/// Which shards a merge is handed, as (study offset, shard) pairs: a whole set in either
/// order, one missing, one twice, shards of two studies.
const LAYOUTS: &str = "00,01 01,00 00 01 00,00 00,11 00,01,01";

/// A merge's recipe: (study, layout), each listed shard's body mutations (by position), a
/// shard count for one (index 0, count - 1 or count), mutations of one's envelope (`format`,
/// `checksum`, `body`: the checksum then no longer matches), raw damage to one.
pub type ShardInput = (
    (usize, usize),
    Vec<(usize, Vec<Op>)>,
    Option<(usize, u64, usize)>,
    Option<(usize, Vec<Op>)>,
    Option<(usize, Raw)>,
);

pub fn shard_input() -> impl Strategy<Value = ShardInput> {
    // Counts past 2^59: merge's shard table of that size overflows. (Counts of 2^26 to 2^59
    // ask for gigabytes to terabytes: left out, so that a failure is a panic, not an abort.)
    let huge = pool::<u64>("9223372036854775808 18446744073709551615");
    let count = prop_oneof![
        prop::sample::select(pool("0 1 2 3 4 64 1000")),
        prop::sample::select(huge)
    ];
    let ops = || prop::collection::vec(op(), 1..3);
    let layout = prop_oneof![5 => 0..2usize, 5 => 2..7usize];
    let edits = prop::collection::vec((any::<usize>(), ops()), 1..3);
    let reshard = prop::option::weighted(0.25, (any::<usize>(), count, 0..3usize));
    let envelope = prop::option::weighted(0.1, (any::<usize>(), ops()));
    let raw = prop::option::weighted(0.05, (any::<usize>(), raw()));
    ((0..3usize, layout), edits, reshard, envelope, raw)
}

/// A shard as written: its format tag and body.
pub struct ShardSeed {
    pub format: String,
    pub body: J,
}

/// The shard directories `k0`, `k1`, ... of a case, from `seeds[study][shard]`.
pub fn build_shards(seeds: &[Vec<ShardSeed>], inp: &ShardInput) -> super::Case {
    let ((study, layout), edits, reshard, envelope, raw) = inp;
    let layout: Vec<(usize, usize)> = (LAYOUTS.split(' ').nth(*layout).unwrap().split(','))
        .map(|p| (p.as_bytes()[0] - b'0', p.as_bytes()[1] - b'0'))
        .map(|(a, b)| (a as usize, b as usize))
        .collect();
    let mut case = super::Case {
        recipe: format!("{inp:?}"),
        ..Default::default()
    };
    // Only the set is at fault where shards are missing or given twice (the refusal names the
    // shards), or where two studies' shards meet (the second's format tag is not the first's).
    if layout.len() < 2 || layout.windows(2).any(|w| w[0] == w[1]) {
        case.keys.insert("shards".into());
    }
    if layout.iter().any(|s| s.0 != 0) {
        case.keys.insert("format".into());
    }
    let ours = |who: usize, k: usize| who % layout.len() == k;
    let mut note = |p: Vec<Seg>| {
        case.keys
            .extend(p.iter().filter_map(Seg::key).map(String::from))
    };
    for (k, &(off, shard)) in layout.iter().enumerate() {
        let seed = &seeds[(study + off) % seeds.len()][shard];
        let mut body = seed.body.clone();
        for (_, ops) in edits.iter().filter(|(who, _)| ours(*who, k)) {
            ops.iter()
                .flat_map(|op| apply(&mut body, op, &|_| None))
                .for_each(&mut note);
        }
        if let Some((_, count, which)) = reshard.filter(|r| ours(r.0, k)) {
            body["shard_count"] = count.into();
            body["shard_index"] = [0, count.saturating_sub(1), count][which].into();
            note(vec![
                Seg::Key("shard_count".into()),
                Seg::Key("shard_index".into()),
            ]);
        }
        let text = serde_json::to_string_pretty(&body).unwrap();
        let (format, sum) = (
            J::from(seed.format.clone()),
            crashsweep::io::sweep_files::checksum(&text),
        );
        let mut bytes =
            format!("{{\n\"format\": {format},\n\"checksum\": \"{sum}\",\n\"body\": {text}\n}}\n");
        if let Some((_, ops)) = envelope.as_ref().filter(|e| ours(e.0, k)) {
            let mut env = serde_json::json!({ "format": format, "checksum": sum, "body": body });
            ops.iter()
                .flat_map(|op| apply(&mut env, op, &|_| None))
                .for_each(&mut note);
            bytes = serde_json::to_string_pretty(&env).unwrap();
            note(vec![Seg::Key("checksum".into())]);
        }
        let mut bytes = bytes.into_bytes();
        if let Some((_, r)) = raw.as_ref().filter(|r| ours(r.0, k)) {
            bytes = apply_raw(&bytes, r);
            note(vec![Seg::Key("checksum".into()), Seg::Key("format".into())]);
        }
        case.syntax |= serde_json::from_slice::<J>(&bytes).is_err();
        case.files.push((format!("k{k}/partial.json"), bytes));
        case.shards.push(format!("k{k}"));
    }
    case
}
