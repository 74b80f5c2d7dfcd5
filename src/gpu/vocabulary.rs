//! The vocabulary the WGSL twin shares with Rust (the flat structs, the constants, the
//! bindings), generated from the Rust definitions so that each exists once. The physics stays
//! hand-written on both sides.
//!
//! `generated_files()` renders shaders/params.wgsl, shaders/outputs.wgsl,
//! shaders/constants.wgsl and shaders/tableaux.wgsl (the solvers' coefficients as f32); `tests/wgsl_vocabulary.rs` proves the checked-in files current
//! (`CRASHSWEEP_BLESS=1` rewrites them), so the shaders can be read and diffed as files.

use super::bindings::{Access, BINDINGS};
use super::buffers::Control;
use super::kernels::{PASS_ALL, PASS_CONTACT, PASS_PRECRASH, PASS_SOLVE};
use crate::model::criteria::{ASI_RING, CLIP_RING, HIC_RING};
use crate::model::events::EVENT_BISECTIONS;
use crate::model::fuzzy::FUZZY_SETS;
use crate::model::history::HISTORY_CHANNELS;
use crate::model::layout::FieldLayout;
use crate::model::observe::{PEAK_GOLDEN_STEPS, PEAK_SAMPLES};
use crate::model::occupant::CONTACTS;
use crate::model::outputs::STATUS_BITS;
use crate::model::params::*;
use crate::model::risk::*;
use crate::model::schedule::PHASES;
use crate::model::state::STATE_GROUP_IDS;
use crate::model::vehicle::AXLE_MODES;
use crate::model::{bs3, controller, dopri};
use crate::model::{Outputs, Params};
use std::fmt::Write;

/// A named `u32` constant and the comment it carries in WGSL.
struct Constant {
    name: &'static str,
    value: u32,
    doc: &'static str,
}

macro_rules! constants {
    ($($name:ident $(: $doc:literal)?),* $(,)?) => {
        &[$(Constant {
            name: stringify!($name),
            value: $name as u32,
            doc: concat!($($doc)?),
        }),*]
    };
}

/// The shared constants by group: the comment the group carries in WGSL and its list
/// (`shared_consts!` in the model files), in the file each goes to.
const PARAMS_GROUPS: &[(&str, &[(&str, u32)])] = &[
    (
        "sizes (src/model/params.rs)",
        &[
            ("CURVE_POINTS", CURVE_POINTS as u32),
            ("RISK_SLOTS", RISK_SLOTS as u32),
            ("STATE_GROUPS", STATE_GROUPS as u32),
        ],
    ),
    ("option values (src/model/params.rs)", OPTION_VALUES),
];

const OUTPUTS_GROUPS: &[(&str, &[(&str, u32)])] = &[(
    "status bits (src/model/outputs.rs): a scenario with any of them set is counted as failed",
    STATUS_BITS,
)];

const MODEL_GROUPS: &[(&str, &[(&str, u32)])] = &[
    ("schedule phases (src/model/schedule.rs)", PHASES),
    (
        "the adaptive solver's event and peak searches (src/model/events.rs, observe.rs)",
        &[
            ("EVENT_BISECTIONS", EVENT_BISECTIONS),
            ("PEAK_SAMPLES", PEAK_SAMPLES),
            ("PEAK_GOLDEN_STEPS", PEAK_GOLDEN_STEPS),
        ],
    ),
    (
        "error-control groups of the state (src/model/state.rs)",
        STATE_GROUP_IDS,
    ),
    (
        "one-sided occupant contacts (src/model/occupant.rs)",
        &[("CONTACTS", CONTACTS as u32)],
    ),
    (
        "how an axle meets the road (src/model/vehicle.rs)",
        AXLE_MODES,
    ),
    ("risk-curve kinds (src/model/risk.rs)", RISK_KINDS),
    (
        "criterion indices of risks and limits (src/model/risk.rs)",
        CRITERIA,
    ),
    (
        "criteria ring buffers, in samples (src/model/criteria.rs)",
        &[
            ("HIC_RING", HIC_RING as u32),
            ("CLIP_RING", CLIP_RING as u32),
            ("ASI_RING", ASI_RING as u32),
        ],
    ),
    (
        "fuzzy sets per UPC input (src/model/fuzzy.rs)",
        &[("FUZZY_SETS", FUZZY_SETS as u32)],
    ),
    (
        "time-history channels (src/model/history.rs)",
        &[("HISTORY_CHANNELS", HISTORY_CHANNELS as u32)],
    ),
];

const PASS_CONSTANTS: &[Constant] = constants![
    PASS_ALL: "the whole schedule in one kernel (the reference)",
    PASS_SOLVE: "the speed solve's non-final pre-crash iterations: the vehicle alone, nothing observed",
    PASS_PRECRASH: "the final iteration's pre-crash phase: occupant and observation, no contact",
    PASS_CONTACT: "from contact to the end",
];

const HEADER: &str =
    "// GENERATED from the Rust definitions by src/gpu/vocabulary.rs: do not edit.\n\
// tests/wgsl_vocabulary.rs proves this file current; `CRASHSWEEP_BLESS=1 cargo test --release \
--test integration wgsl_vocabulary` rewrites it.\n";

fn write_groups(s: &mut String, groups: &[(&str, &[(&str, u32)])]) {
    for (doc, list) in groups {
        let _ = writeln!(s, "\n// {doc}");
        for (name, value) in *list {
            let _ = writeln!(s, "const {name}: u32 = {value}u;");
        }
    }
}

fn write_constants(s: &mut String, list: &[Constant]) {
    for c in list {
        if !c.doc.is_empty() {
            let _ = writeln!(s, "\n// {}", c.doc);
        }
        let _ = writeln!(s, "const {}: u32 = {}u;", c.name, c.value);
    }
}

/// `[f32; CURVE_POINTS]` → `array<f32, CURVE_POINTS>`; scalars as they are.
fn wgsl_type(rust: &str) -> String {
    let t = rust.replace(' ', "");
    match t.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
        Some(inner) => {
            let (elem, len) = inner.split_once(';').expect("array type [T; N]");
            format!("array<{}, {len}>", wgsl_type(elem))
        }
        None => t,
    }
}

/// The doc attributes of a member as WGSL comment lines.
fn doc_lines(doc: &str) -> Vec<String> {
    doc.lines()
        .filter_map(|l| l.trim().strip_prefix("doc = \""))
        .map(|l| l.trim_end_matches('"').trim().replace("\\\"", "\""))
        .collect()
}

fn write_struct(s: &mut String, name: &str, source: &str, fields: &[FieldLayout]) {
    let _ = writeln!(s, "\n// The flat struct of {source}, member for member.");
    let _ = writeln!(s, "struct {name} {{");
    for f in fields {
        for line in doc_lines(f.doc) {
            let _ = writeln!(s, "    // {line}");
        }
        let _ = writeln!(s, "    {}: {},", f.name, wgsl_type(f.ty));
    }
    s.push_str("}\n");
}

fn bindings(s: &mut String) {
    s.push_str("\n// The batch kernel's bindings (src/gpu/bindings.rs: the host's layout and bind group\n// come from the same table).\n");
    for b in BINDINGS {
        let space = match b.access {
            Access::Read => "storage, read",
            Access::ReadWrite => "storage, read_write",
            Access::Uniform => "uniform",
        };
        let _ = writeln!(
            s,
            "@group(0) @binding({}) var<{space}> {}: {};",
            b.binding as u32, b.var, b.wgsl_type
        );
    }
}

/// The solvers' numbers as f32, by group: the tableaux (their coefficients are f64 in Rust and
/// reach each float type by `as`), the controller's constants and exponents.
const NUMERIC_GROUPS: &[(&str, &[(&str, f64)])] = &[
    (
        "Dormand–Prince 5(4) (src/model/dopri.rs): a_ij, the 5th-order weights b_i, the error \
         weights e_i, the dense output's d_i",
        &[
            ("A21", dopri::A21),
            ("A31", dopri::A31),
            ("A32", dopri::A32),
            ("A41", dopri::A41),
            ("A42", dopri::A42),
            ("A43", dopri::A43),
            ("A51", dopri::A51),
            ("A52", dopri::A52),
            ("A53", dopri::A53),
            ("A54", dopri::A54),
            ("A61", dopri::A61),
            ("A62", dopri::A62),
            ("A63", dopri::A63),
            ("A64", dopri::A64),
            ("A65", dopri::A65),
            ("B1", dopri::B1),
            ("B3", dopri::B3),
            ("B4", dopri::B4),
            ("B5", dopri::B5),
            ("B6", dopri::B6),
            ("E1", dopri::E1),
            ("E3", dopri::E3),
            ("E4", dopri::E4),
            ("E5", dopri::E5),
            ("E6", dopri::E6),
            ("E7", dopri::E7),
            ("D1", dopri::D1),
            ("D3", dopri::D3),
            ("D4", dopri::D4),
            ("D5", dopri::D5),
            ("D6", dopri::D6),
            ("D7", dopri::D7),
            ("DP5_PI_ALPHA", dopri::DP5_PI_ALPHA),
        ],
    ),
    (
        "Bogacki–Shampine 3(2) (src/model/bs3.rs)",
        &[
            ("BS3_A21", bs3::A21),
            ("BS3_A32", bs3::A32),
            ("BS3_B1", bs3::B1),
            ("BS3_B2", bs3::B2),
            ("BS3_B3", bs3::B3),
            ("BS3_E1", bs3::E1),
            ("BS3_E2", bs3::E2),
            ("BS3_E3", bs3::E3),
            ("BS3_E4", bs3::E4),
            ("BS3_PI_ALPHA", bs3::BS3_PI_ALPHA),
        ],
    ),
    (
        "the step-size controller (src/model/controller.rs)",
        &[
            ("PI_BETA", controller::PI_BETA),
            ("SAFETY", controller::SAFETY),
            ("GROW_MAX", controller::GROW_MAX),
            ("SHRINK_MAX", controller::SHRINK_MAX),
            ("ERR_FLOOR", controller::ERR_FLOOR),
        ],
    ),
];

/// An f64 as the f32 Rust's `as f32` makes of it, written out exactly (every f32 is a finite
/// decimal): WGSL reads the same f32 whichever way it parses the literal. The shortest form
/// follows in a comment.
fn f32_literal(v: f64) -> String {
    let x = v as f32;
    let exact = format!("{:.60}", x as f64);
    let exact = exact.trim_end_matches('0');
    let exact = if exact.ends_with('.') {
        format!("{exact}0")
    } else {
        exact.to_string()
    };
    format!("{exact}; // {x:?}")
}

fn write_numbers(s: &mut String) {
    for (doc, list) in NUMERIC_GROUPS {
        let _ = writeln!(s, "\n// {doc}");
        for (name, value) in *list {
            let _ = writeln!(s, "const {name}: f32 = {}", f32_literal(*value));
        }
    }
    let _ = writeln!(
        s,
        "\n// Right-hand sides per step of each pair (FSAL: k1 is the last step's last stage)."
    );
    let _ = writeln!(
        s,
        "const DP5_RHS_PER_STEP: u32 = {}u;",
        dopri::DP5_RHS_PER_STEP
    );
    let _ = writeln!(
        s,
        "const BS3_RHS_PER_STEP: u32 = {}u;",
        bs3::BS3_RHS_PER_STEP
    );
    let _ = writeln!(
        s,
        "\n// RTOL_EPSILONS ({}) times f32's epsilon: the smallest relative tolerance f32 honours \
         (src/model/dopri.rs).",
        dopri::RTOL_EPSILONS
    );
    let floor = (dopri::RTOL_EPSILONS as f32 * f32::EPSILON) as f64;
    let _ = writeln!(s, "const RTOL_FLOOR: f32 = {}", f32_literal(floor));
}

/// (file name under shaders/, contents) of every generated file.
pub fn generated_files() -> Vec<(&'static str, String)> {
    let mut params = String::from(HEADER);
    write_groups(&mut params, PARAMS_GROUPS);
    write_struct(&mut params, "Params", "src/model/params.rs", Params::FIELDS);
    let mut outputs = String::from(HEADER);
    write_groups(&mut outputs, OUTPUTS_GROUPS);
    write_struct(
        &mut outputs,
        "Outputs",
        "src/model/outputs.rs",
        Outputs::FIELDS,
    );
    let mut constants = String::from(HEADER);
    write_groups(&mut constants, MODEL_GROUPS);
    constants.push_str(
        "\n// Which part of the schedule a pipeline runs (`override PASS`, src/gpu/batch.rs).",
    );
    write_constants(&mut constants, PASS_CONSTANTS);
    write_struct(
        &mut constants,
        "Control",
        "src/gpu/batch.rs",
        Control::FIELDS,
    );
    bindings(&mut constants);
    let mut tableaux = String::from(HEADER);
    write_numbers(&mut tableaux);
    vec![
        ("params.wgsl", params),
        ("outputs.wgsl", outputs),
        ("constants.wgsl", constants),
        ("tableaux.wgsl", tableaux),
    ]
}
