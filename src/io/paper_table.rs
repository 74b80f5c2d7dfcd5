//! The `paper` command's console table: our six cases beside the paper's figures (MODEL.md
//! section 9). The paper's values are reference data for display, not model inputs.

use super::results::CaseResult;
use crate::catalogue::{value, Value};

/// The paper's figures for one of its cases (MODEL.md section 9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperCase {
    pub peak_decel_g: f64,
    pub max_pitch_deg: f64,
    pub front_wheels_reach_barrier: bool,
    pub rear_wheel_lifts: bool,
}

const fn case(peak_decel_g: f64, max_pitch_deg: f64, front: bool, rear: bool) -> PaperCase {
    PaperCase {
        peak_decel_g,
        max_pitch_deg,
        front_wheels_reach_barrier: front,
        rear_wheel_lifts: rear,
    }
}

/// Cases 1..6 as the paper states them: the table printed here and the marks on the figures.
pub const PAPER_CASES: [PaperCase; 6] = [
    case(32.0, 9.6, true, true),
    case(32.0, 15.4, true, true),
    case(32.0, 2.9, true, false),
    case(27.0, 14.0, false, true),
    case(27.0, 20.0, false, true),
    case(27.0, 4.9, false, false),
];

/// Peak pitch acceleration: about 2,400 deg/s^2 free rolling, about 1,000 in cases 3 and 6.
pub const PAPER_PEAK_PITCH_ACC_DEGPS2: [(&str, f64); 2] =
    [("free rolling", 2400.0), ("cases 3 and 6", 1000.0)];

/// With the extendable bumper the deformation rises slowly until the bumper bottoms, at
/// 0.06–0.07 s after contact.
pub const PAPER_BUMPER_BOTTOM_S: (f64, f64) = (0.06, 0.07);

fn num(r: &CaseResult, name: &str) -> f64 {
    value(&r.outputs, name)
        .and_then(|v| v.num())
        .unwrap_or(f64::NAN)
}

fn yn(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

pub fn paper_table(results: &[CaseResult]) -> String {
    let mut s = String::new();
    s.push_str("case  name               v0    pitch0 | peak decel g  | max pitch deg | pitch acc  | max def | bumper  | front wheels | rear lift\n");
    s.push_str("                        km/h   deg    | ours   paper  | ours   paper  | deg/s^2    | m       | bottom s| ours paper  | ours paper\n");
    for r in results {
        let i = (r.case_id as usize).wrapping_sub(1);
        let paper = PAPER_CASES.get(i);
        let bottom = match value(&r.outputs, "bumper_bottom_time_s") {
            Some(Value::Num(t)) => format!("{t:.4}"),
            _ => "-".into(),
        };
        let pd = paper
            .map(|p| format!("{:>5.1}", p.peak_decel_g))
            .unwrap_or("    -".into());
        let pp = paper
            .map(|p| format!("{:>5.1}", p.max_pitch_deg))
            .unwrap_or("    -".into());
        let pf = paper
            .map(|p| yn(p.front_wheels_reach_barrier))
            .unwrap_or("-");
        let pr = paper.map(|p| yn(p.rear_wheel_lifts)).unwrap_or("-");
        s.push_str(&format!(
            "{:<5} {:<17} {:>5.1} {:>6.2} | {:>5.1}  {}  | {:>5.1}  {}  | {:>8.0}   | {:>7.3} | {:>7} | {:<4} {:<5}  | {:<4} {:<5}\n",
            r.case_id,
            r.name,
            num(r, "v0_kmh"),
            num(r, "pitch_at_impact_deg"),
            num(r, "peak_decel_g"),
            pd,
            num(r, "max_pitch_deg"),
            pp,
            num(r, "peak_pitch_acc_degps2"),
            num(r, "max_deformation_m"),
            bottom,
            yn(r.outputs.front_wheels_reached_barrier != 0),
            pf,
            yn(r.outputs.rear_wheel_lifted != 0),
            pr,
        ));
    }
    s.push_str("paper: peak pitch acc ~2400 deg/s^2 free rolling, ~1000 in cases 3 and 6, highest in case 5; bumper bottoms at 0.06-0.07 s\n\n");
    s.push_str(&occupant_table(results));
    s
}

/// Occupant rows and the paper's occupant findings (it publishes orderings and reductions).
fn occupant_table(results: &[CaseResult]) -> String {
    let mut s = String::new();
    s.push_str("case  name               pelvis  pelvis | chest  head  | head acc  head w | HIC15  BrIC  clip  ASI  | P(AIS3+)      P(conc.)\n");
    s.push_str("                        disp m decel g| deg    deg   | rad/s^2   rad/s  |              g         | HIC    BrIC   rot.\n");
    for r in results {
        let v = |n: &str| num(r, n);
        s.push_str(&format!(
            "{:<5} {:<17} {:>6.3} {:>6.1} | {:>5.1} {:>5.1} | {:>8.0} {:>6.1} | {:>5.0} {:>5.2} {:>5.1} {:>4.2} | {:.4} {:.4} {:.4}\n",
            r.case_id,
            r.name,
            v("max_pelvis_disp_m"),
            v("peak_pelvis_decel_g"),
            v("max_chest_angle_deg"),
            v("max_head_angle_deg"),
            v("peak_head_acc_radps2"),
            v("peak_head_omega_radps"),
            v("hic15"),
            v("bric"),
            v("chest_clip3ms_g"),
            v("asi"),
            r.outputs.risk[0],
            r.outputs.risk[1],
            r.outputs.risk[2],
        ));
    }
    let by_case = |id: u32, n: &str| results.iter().find(|r| r.case_id == id).map(|r| num(r, n));
    let reduction = |n: &str, abs_case: u32, upc_case: u32| match (
        by_case(abs_case, n),
        by_case(upc_case, n),
    ) {
        (Some(a), Some(u)) => format!("{:.1} deg", a - u),
        _ => "-".into(),
    };
    let mean = |ids: [u32; 3]| {
        let v: Vec<f64> = ids
            .iter()
            .filter_map(|&i| by_case(i, "max_pelvis_disp_m"))
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    s.push_str(&format!(
        "pelvis displacement, mean of cases 1-3 vs 4-6: {:.3} m vs {:.3} m (paper: much smaller with EB, VDCS effect negligible)\n",
        mean([1, 2, 3]),
        mean([4, 5, 6])
    ));
    s.push_str(&format!(
        "chest rotation, ABS minus ABS + UPC: {} without EB (paper ~13), {} with EB (paper ~15)\n",
        reduction("max_chest_angle_deg", 2, 3),
        reduction("max_chest_angle_deg", 5, 6)
    ));
    s.push_str(&format!(
        "head rotation, ABS minus ABS + UPC: {} without EB (paper ~20), {} with EB (paper ~15)\n",
        reduction("max_head_angle_deg", 2, 3),
        reduction("max_head_angle_deg", 5, 6)
    ));
    s
}
