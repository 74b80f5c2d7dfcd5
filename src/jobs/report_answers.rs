//! What each report says first (`ReportText::answers`): the answer to the question the run was
//! made for, in sentences with their numbers, before any table. A sweep: what fails and how
//! often each limit is exceeded; a study: what drives the head risks; the paper cases: the
//! worst and best case of each criterion; a calibration: how far the fit got, which targets it
//! misses and what the targets pin.

use crate::io::tables::Table;
use crate::plot::calibration::CalibrationData;
use crate::plot::cases::CasesData;
use crate::plot::report::number;
use crate::plot::sweep::SweepData;
use std::path::Path;

/// A count from the manifest, with thousands separators ("10,000").
fn count(m: &serde_json::Value, key: &str) -> Option<String> {
    Some(thousands(&m.get(key)?.as_u64()?.to_string()))
}

/// A whole number's digits with thousands separators ("10,000"); anything else as it is.
fn thousands(digits: &str) -> String {
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return digits.to_string();
    }
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// A percentage for a sentence.
fn percent(p: f64) -> String {
    format!("{} %", number(100.0 * p))
}

/// The sweep's answer: what fails, then each limit over all scenarios (k of n, its interval),
/// then each expected risk.
pub fn sweep_answers(data: &SweepData, m: &serde_json::Value, dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    if let (Some(n), Some(failed)) = (
        count(m, "scenarios"),
        m.get("failed").and_then(|v| v.as_u64()),
    ) {
        let where_ = if failed > 0 && dir.join("failures.csv").exists() {
            ", listed in failures.csv and left out of every statistic"
        } else {
            ""
        };
        out.push(format!("{n} scenarios, {failed} failed{where_}."));
    }
    let t = &data.exceedance;
    if let (Some(g), Some(name), Some(k), Some(n), Some(lo), Some(hi)) = (
        t.column("group"),
        t.column("name"),
        t.column("k"),
        t.column("n"),
        t.column("ci_low"),
        t.column("ci_high"),
    ) {
        for r in (0..t.rows.len()).filter(|&r| t.text(r, g) == "all") {
            let (lo, hi) = (t.num(r, lo).unwrap_or(0.0), t.num(r, hi).unwrap_or(0.0));
            out.push(format!(
                "{}: {} of {} scenarios (95 % interval {} to {}).",
                t.text(r, name),
                thousands(t.text(r, k)),
                thousands(t.text(r, n)),
                percent(lo),
                percent(hi)
            ));
        }
    }
    let t = &data.risk;
    if let (Some(g), Some(name), Some(mean), Some(se)) = (
        t.column("group"),
        t.column("name"),
        t.column("mean_risk"),
        t.column("risk_se"),
    ) {
        for r in (0..t.rows.len()).filter(|&r| t.text(r, g) == "all") {
            out.push(format!(
                "{}: expected risk {} ± {} (1.96 standard errors).",
                t.text(r, name),
                percent(t.num(r, mean).unwrap_or(f64::NAN)),
                percent(1.96 * t.num(r, se).unwrap_or(f64::NAN))
            ));
        }
    }
    out
}

/// The study's answer: what drives the head risks (or HIC15 and BrIC), by the indices that can
/// be read (flag `ok`), then what failed.
pub fn study_answers(main: &Table, method: &str, m: &serde_json::Value, dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let (Some(o), Some(p), Some(g)) = (
        main.column("output"),
        main.column("parameter"),
        main.column("group"),
    ) else {
        return out;
    };
    let (key, half) = if method == "morris" {
        ("mu_star", "mu_star_conf")
    } else {
        ("ST", "ST_conf")
    };
    let (Some(v), Some(c)) = (main.column(key), main.column(half)) else {
        return out;
    };
    let flag = main.column("flag");
    let group = main.distinct(g).into_iter().next().unwrap_or_default();
    for output in ["p_head_ais3_hic", "p_head_ais3_bric", "hic15", "bric"] {
        let rows: Vec<usize> = (0..main.rows.len())
            .filter(|&r| main.text(r, o) == output && main.text(r, g) == group)
            .collect();
        if rows.is_empty() {
            continue;
        }
        let flag_of = |r: usize| flag.map_or("ok", |f| main.text(r, f));
        if rows.iter().all(|&r| flag_of(r) == "rare_output") {
            out.push(format!(
                "{output}: no index can be read: it varies in too few runs for this N \
                 (rare_output)."
            ));
            continue;
        }
        let mut ranked = rows.clone();
        ranked.sort_by(|&a, &b| {
            main.num(b, v)
                .unwrap_or(f64::NEG_INFINITY)
                .total_cmp(&main.num(a, v).unwrap_or(f64::NEG_INFINITY))
        });
        let drivers: Vec<String> = ranked
            .iter()
            .take(2)
            .map(|&r| {
                let caveat = if flag_of(r) == "ok" {
                    String::new()
                } else {
                    format!(", {}: more runs needed", flag_of(r))
                };
                format!(
                    "{} ({key} {} ± {}{caveat})",
                    main.text(r, p),
                    number(main.num(r, v).unwrap_or(f64::NAN)),
                    number(main.num(r, c).unwrap_or(f64::NAN))
                )
            })
            .collect();
        out.push(format!(
            "{output} ({group}): driven most by {}.",
            drivers.join(", then ")
        ));
    }
    if let Some(runs) = count(m, "runs") {
        let dropped: u64 = m
            .get("groups")
            .and_then(|g| g.as_object())
            .map(|g| g.values().filter_map(|v| v.get("dropped")?.as_u64()).sum())
            .unwrap_or(0);
        let listed = if dir.join("failures.csv").exists() {
            " (the failed runs are in failures.csv)"
        } else {
            ""
        };
        out.push(format!(
            "{runs} runs; {dropped} design units dropped for a failed run{listed}."
        ));
    }
    out
}

/// The cases' answer: for the head and chest criteria, the worst and the best case.
pub fn cases_answers(data: &CasesData) -> Vec<String> {
    let s = &data.summary;
    let mut out = Vec::new();
    for metric in ["hic15", "bric", "chest_clip3ms_g", "peak_decel_g"] {
        let Some(c) = s.column(metric) else { continue };
        let vals: Vec<(f64, String)> = data
            .cases
            .iter()
            .filter_map(|k| {
                Some((
                    s.num(k.summary_row, c)?,
                    format!("case {} {}", k.id, k.name),
                ))
            })
            .collect();
        let hi = vals.iter().max_by(|a, b| a.0.total_cmp(&b.0));
        let lo = vals.iter().min_by(|a, b| a.0.total_cmp(&b.0));
        if let (Some(hi), Some(lo)) = (hi, lo) {
            out.push(format!(
                "{metric}: highest in {} ({}), lowest in {} ({}).",
                hi.1,
                number(hi.0),
                lo.1,
                number(lo.0)
            ));
        }
    }
    out
}

/// The calibration's answer: the objective reached from the base's, the targets met at the fit
/// (within one tolerance) and the farthest off, then what the targets pin.
pub fn calibration_answers(data: &CalibrationData, m: &serde_json::Value) -> Vec<String> {
    let mut out = Vec::new();
    let best = m.pointer("/best/objective").and_then(|v| v.as_f64());
    let base = m.get("base_objective").and_then(|v| v.as_f64());
    if let (Some(best), Some(base)) = (best, base) {
        let lower = if base > 0.0 {
            format!(" ({} lower)", percent(1.0 - best / base))
        } else {
            String::new()
        };
        let which = match (
            m.pointer("/best/index").and_then(|v| v.as_u64()),
            m.pointer("/best/stage").and_then(|v| v.as_str()),
        ) {
            (Some(i), Some(stage)) => format!(", candidate {i} ({stage} stage)"),
            _ => String::new(),
        };
        let failed = match (count(m, "failed"), count(m, "candidates")) {
            (Some(f), Some(n)) => format!(" of {n} candidates; {f} failed"),
            _ => String::new(),
        };
        out.push(format!(
            "The fit reaches an objective of {} from the base's {}{lower}{which}{failed}.",
            number(best),
            number(base)
        ));
    }
    // A profile runs one parameter across its range from the fit: a point of it below the fit
    // means the search had not converged (it stopped on its budget, or in a local minimum).
    let c = &data.candidates;
    if let (Some(best), Some(obj), Some(stage), Some(index)) = (
        best,
        c.column("objective"),
        c.column("stage"),
        c.column("index"),
    ) {
        let lowest = (0..c.rows.len())
            .filter_map(|r| Some((c.num(r, obj)?, r)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((v, r)) = lowest.filter(|(v, _)| *v < best) {
            out.push(format!(
                "Not converged: candidate {} ({} stage) reached {}, below the fit; the fit is \
                 the search's best, and a larger budget (or more restarts) would go on from \
                 there.",
                c.text(r, index),
                c.text(r, stage),
                number(v)
            ));
        }
    }
    let fit = &data.fit;
    if let (Some(name), Some(at_fit), Some(at_base)) = (
        fit.column("target"),
        fit.column("calibrated_residual"),
        fit.column("base_residual"),
    ) {
        let met = |c: usize| {
            (0..fit.rows.len())
                .filter(|&r| fit.num(r, c).is_some_and(|x| x.abs() <= 1.0))
                .count()
        };
        let mut off: Vec<(f64, usize)> = (0..fit.rows.len())
            .filter_map(|r| Some((fit.num(r, at_fit)?, r)))
            .filter(|(x, _)| x.abs() > 1.0)
            .collect();
        off.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
        let worst: Vec<String> = off
            .iter()
            .take(3)
            .map(|&(x, r)| format!("{} ({} tolerances)", fit.text(r, name), number(x)))
            .collect();
        let farthest = if worst.is_empty() {
            String::new()
        } else {
            format!("; farthest off: {}", worst.join(", "))
        };
        out.push(format!(
            "Targets within one tolerance: {} of {} at the fit, {} at the base{farthest} \
             (fit.csv).",
            met(at_fit),
            fit.rows.len(),
            met(at_base)
        ));
    }
    let id = &data.identifiability;
    if let (Some(p), Some(v)) = (id.column("parameter"), id.column("verdict")) {
        let mut verdicts: Vec<(String, Vec<String>)> = Vec::new();
        for r in 0..id.rows.len() {
            let verdict = id.text(r, v).to_string();
            let name = id.text(r, p).to_string();
            match verdicts.iter_mut().find(|(k, _)| *k == verdict) {
                Some((_, names)) => names.push(name),
                None => verdicts.push((verdict, vec![name])),
            }
        }
        verdicts.sort_by_key(|(k, _)| match k.as_str() {
            "pinned" => 0,
            "weakly pinned" => 1,
            _ => 2,
        });
        let said: Vec<String> = verdicts
            .iter()
            .map(|(k, names)| format!("{k} ({}): {}", names.len(), names.join(", ")))
            .collect();
        if !said.is_empty() {
            out.push(format!(
                "What the targets pin: {} (identifiability.csv).",
                said.join("; ")
            ));
        }
    }
    out
}
