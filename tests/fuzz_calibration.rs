//! The fuzz harness's calibration inputs (tests/fuzz.rs): calibration configs mutated as the
//! other TOML families are (seeds: the shipped paper calibration, the pulse example and one of
//! every target kind and parameter form), and curve files mutated row by row and byte by byte
//! under a config that reads them. Every refusal names the config and a key of it (a curve
//! file's own errors come under the `targets[i].file` key that names it, with its line).

use super::*;

/// A seed of every target kind and parameter form the shipped configs do not use: a
/// first-class input on a log scale, a list element, an L2 curve with its tolerance, weights,
/// names and margins, the optional search keys.
pub(super) const CALIBRATION_SEED: &str = r#"
[calibration]
base = "paper.toml"
seed = 4
budget = 100
global = 10
population = 6
restarts = 1
sigma0 = 0.3
tol_fun = 1e-8
tol_x = 1e-5
target_objective = 0.5
profile_points = 5
backend = "cpu"

[parameters.belt_total_stiffness_npm]
lo = 70000.0
hi = 130000.0
scale = "log"

[parameters."rails.upper.force_kn[3]"]
lo = 140.0
hi = 400.0

[parameters."restraints.belt_zeta"]
lo = 0.1
hi = 0.3

[[targets]]
kind = "curve"
name = "pulse_l2"
file = "pulse_decel_g.csv"
channel = "decel_g"
case = 1
window_s = [0.0, 0.12]
rating = "l2"
tolerance = 1.5
weight = 2.0

[[targets]]
kind = "difference"
metric = "max_head_angle_deg"
case = 2
minus_case = 3
value = 5.0
abs_tol = 0.5

[[targets]]
kind = "ordering"
name = "pelvis"
metric = "max_pelvis_disp_m"
below = 4
above = 1
margin = 0.01
abs_tol = 0.005

[[targets]]
kind = "boolean"
metric = "rear_wheel_lifted"
case = 6
value = true
weight = 3.0
"#;

/// The curve files the seeds read, beside them in the work directory.
pub(super) fn curve_files(dir: &Path) {
    for name in ["pulse_decel_g.csv", "pulse_pitch_deg.csv"] {
        let text = repo_text(&format!("configs/examples/{name}"));
        std::fs::write(dir.join(name), text).unwrap();
    }
}

#[test]
fn calibration_configs_are_refused_naming_file_and_key() {
    let paper = repo_text("configs/calibrate_paper.toml");
    let pulse =
        repo_text("configs/examples/calibrate_pulse.toml").replace("../paper.toml", "paper.toml");
    family(
        Loader::Calibration,
        &[&paper, &pulse, CALIBRATION_SEED],
        no_sets(),
    );
}

/// A curve file's mutations: rows swapped, repeated or dropped, a cell set to a value a curve
/// must not hold, a column added, the rows cut short, or raw damage.
#[derive(Debug, Clone)]
pub(super) enum CurveOp {
    Swap(Index, Index),
    Repeat(Index),
    Drop(Index),
    Cell(Index, bool, &'static str),
    /// A cell set to another number, `n` × 10⁻⁴ (an out-of-order time, a spike).
    Number(Index, bool, i32),
    Column(Index),
    Keep(usize),
    Raw(Raw),
}

fn curve_op() -> impl Strategy<Value = CurveOp> {
    let i = any::<Index>;
    let junk = "nan inf -inf 1e999 x 0x1F -0.0 1e-320 , ;".split(' ');
    let junk: Vec<&'static str> = junk.chain([""]).collect();
    prop_oneof![
        3 => (i(), i()).prop_map(|(a, b)| CurveOp::Swap(a, b)),
        3 => i().prop_map(CurveOp::Repeat),
        3 => i().prop_map(CurveOp::Drop),
        3 => (i(), any::<bool>(), prop::sample::select(junk))
            .prop_map(|(r, c, v)| CurveOp::Cell(r, c, v)),
        6 => (i(), any::<bool>(), any::<i32>()).prop_map(|(r, c, v)| CurveOp::Number(r, c, v)),
        3 => i().prop_map(CurveOp::Column),
        1 => (0usize..4).prop_map(CurveOp::Keep),
        3 => raw().prop_map(CurveOp::Raw),
    ]
}

fn set_cell(lines: &mut [String], row: &Index, second: bool, v: String) {
    let k = row.index(lines.len());
    let mut cells: Vec<String> = lines[k].split(',').map(String::from).collect();
    let c = (second as usize).min(cells.len() - 1);
    cells[c] = v;
    lines[k] = cells.join(",");
}

fn mutate_curve(text: &str, ops: &[CurveOp]) -> Vec<u8> {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut bytes = None;
    for op in ops {
        let n = lines.len().max(1);
        match op {
            CurveOp::Swap(a, b) if !lines.is_empty() => lines.swap(a.index(n), b.index(n)),
            CurveOp::Repeat(a) => {
                let k = a.index(n).min(lines.len().saturating_sub(1));
                if let Some(l) = lines.get(k).cloned() {
                    lines.insert(k, l);
                }
            }
            CurveOp::Drop(a) if !lines.is_empty() => {
                lines.remove(a.index(lines.len()));
            }
            CurveOp::Cell(a, second, v) if !lines.is_empty() => {
                set_cell(&mut lines, a, *second, v.to_string())
            }
            CurveOp::Number(a, second, v) if !lines.is_empty() => {
                set_cell(&mut lines, a, *second, format!("{}", *v as f64 * 1e-4))
            }
            CurveOp::Column(a) if !lines.is_empty() => {
                let k = a.index(lines.len());
                lines[k].push_str(",1");
            }
            CurveOp::Keep(k) => lines.truncate(*k),
            CurveOp::Raw(r) => {
                bytes = Some(apply_raw(lines.join("\n").as_bytes(), r));
            }
            _ => {}
        }
    }
    bytes.unwrap_or_else(|| (lines.join("\n") + "\n").into_bytes())
}

/// A calibration that reads `curve.csv` over a window its seed covers.
const CURVE_CONFIG: &str = r#"
[calibration]
base = "paper.toml"
seed = 1
budget = 40
global = 8

[parameters."rails.force_scale"]
lo = 0.8
hi = 1.2

[[targets]]
kind = "curve"
file = "curve.csv"
channel = "decel_g"
case = 1
window_s = [0.0, 0.1]
rating = "iso18571"
"#;

#[test]
fn curve_files_are_refused_naming_file_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let seeds = [
        repo_text("configs/examples/pulse_decel_g.csv"),
        "t_s,decel_g\n-0.01,0.0\n0.02,15.5\n0.05,30.0\n0.08,12.0\n0.11,0.0\n".to_string(),
    ];
    let mut keys = Keys::new();
    keys_of(&mut keys, &json_of(CURVE_CONFIG));
    let strategy = (any::<Index>(), prop::collection::vec(curve_op(), 1..6));
    let build = |(seed, ops): &(Index, Vec<CurveOp>)| {
        let curve = mutate_curve(seed.get(&seeds[..]).as_str(), ops);
        Some(Case {
            files: vec![
                ("input.toml".into(), CURVE_CONFIG.as_bytes().to_vec()),
                ("curve.csv".into(), curve),
            ],
            keys: keys.clone(),
            recipe: format!("{ops:?}"),
            ..Case::default()
        })
    };
    fuzz(Loader::Curve, dir.path(), strategy, build);
}
