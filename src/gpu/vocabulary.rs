//! The vocabulary the WGSL twin shares with Rust (the flat structs, the constants, the
//! bindings), generated from the Rust definitions so that each exists once. The physics stays
//! hand-written on both sides.
//!
//! `generated_files()` renders shaders/params.wgsl, shaders/outputs.wgsl and
//! shaders/constants.wgsl; `tests/wgsl_vocabulary.rs` proves the checked-in files current
//! (`CRASHSWEEP_BLESS=1` rewrites them), so the shaders can be read and diffed as files.

use super::batch::{Control, PASS_ALL, PASS_CONTACT, PASS_PRECRASH, PASS_SOLVE};
use super::bindings::{Access, BINDINGS};
use crate::model::criteria::{ASI_RING, CLIP_RING, HIC_RING};
use crate::model::fuzzy::FUZZY_SETS;
use crate::model::history::HISTORY_CHANNELS;
use crate::model::integrate::{PHASE_CRASH, PHASE_DONE, PHASE_POST, PHASE_PRECRASH};
use crate::model::layout::FieldLayout;
use crate::model::outputs::{STATUS_ENERGY_RESIDUAL, STATUS_NAN, STATUS_V0_NOT_CONVERGED};
use crate::model::params::*;
use crate::model::risk::*;
use crate::model::vehicle::{AXLE_FREE, AXLE_SLIDE, AXLE_WHEEL};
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

const PARAMS_CONSTANTS: &[Constant] = constants![
    CURVE_POINTS,
    RISK_SLOTS,
    ABS_MODEL_SLIP,
    ABS_MODEL_IDEAL,
    D1_MODE_FIX,
    D1_MODE_PAPER,
    RESTRAINT_MODE_CONSISTENT,
    RESTRAINT_MODE_PAPER,
];

const OUTPUTS_CONSTANTS: &[Constant] = constants![
    STATUS_NAN: "status bits: a scenario with any of them set is counted as failed",
    STATUS_V0_NOT_CONVERGED,
    STATUS_ENERGY_RESIDUAL,
];

const MODEL_CONSTANTS: &[Constant] = constants![
    PHASE_PRECRASH: "schedule phases (src/model/integrate.rs)",
    PHASE_CRASH,
    PHASE_POST,
    PHASE_DONE,
    AXLE_FREE: "how an axle meets the road (src/model/vehicle.rs)",
    AXLE_SLIDE,
    AXLE_WHEEL,
    RISK_LOGNORMAL: "risk-curve kinds (src/model/risk.rs)",
    RISK_LOGISTIC,
    RISK_WEIBULL,
    RISK_THRESHOLD,
    CRITERION_HIC15: "criterion indices of risks and limits (src/model/risk.rs)",
    CRITERION_BRIC,
    CRITERION_HEAD_ANG_ACC,
    CRITERION_CHEST_CLIP,
    CRITERION_ASI,
    HIC_RING: "criteria ring buffers, in samples (src/model/criteria.rs)",
    CLIP_RING,
    ASI_RING,
    FUZZY_SETS: "fuzzy sets per UPC input (src/model/fuzzy.rs)",
    HISTORY_CHANNELS: "time-history channels (src/model/history.rs)",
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
--test wgsl_vocabulary` rewrites it.\n";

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
    write_constants(&mut params, PARAMS_CONSTANTS);
    write_struct(&mut params, "Params", "src/model/params.rs", Params::FIELDS);
    let mut outputs = String::from(HEADER);
    write_constants(&mut outputs, OUTPUTS_CONSTANTS);
    write_struct(
        &mut outputs,
        "Outputs",
        "src/model/outputs.rs",
        Outputs::FIELDS,
    );
    let mut constants = String::from(HEADER);
    write_constants(&mut constants, MODEL_CONSTANTS);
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
