//! The vocabulary the WGSL twin shares with Rust (the flat structs, the constants, the
//! bindings), generated from the Rust definitions so that each exists once. The physics stays
//! hand-written on both sides.
//!
//! `generated_files()` renders shaders/params.wgsl, shaders/outputs.wgsl and
//! shaders/constants.wgsl; `tests/wgsl_vocabulary.rs` proves the checked-in files current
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
    vec![
        ("params.wgsl", params),
        ("outputs.wgsl", outputs),
        ("constants.wgsl", constants),
    ]
}
