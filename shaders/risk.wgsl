// Mirror of src/model/risk.rs: risk curves and limits as data.

// RISK_* (curve kinds) and CRITERION_* (indices): constants.wgsl (generated).

// Standard normal CDF via Numerical Recipes' erfcc (WGSL has no erf).
fn normal_cdf(z: f32) -> f32 {
    let x = -z * 0.70710677;
    let t = 1.0 / (1.0 + 0.5 * abs(x));
    let poly = -1.2655122 + t * (1.0000237 + t * (0.37409196 + t * (0.09678418 + t * (-0.18628806
        + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    let erfc_abs = t * exp(-x * x + poly);
    return 0.5 * select(2.0 - erfc_abs, erfc_abs, x >= 0.0);
}

fn risk_curve(kind: u32, a: f32, b: f32, x: f32) -> f32 {
    let positive = x > 0.0;
    let xs = max(x, 1e-30);
    if (kind == RISK_LOGNORMAL) {
        return select(0.0, normal_cdf((log(xs) - a) / b), positive);
    } else if (kind == RISK_LOGISTIC) {
        return 1.0 / (1.0 + exp(a - b * x));
    } else if (kind == RISK_WEIBULL) {
        return select(0.0, 1.0 - exp(-pow(xs / a, b)), positive);
    }
    return select(0.0, 1.0, x > a);
}

fn criterion_value(o: Outputs, index: u32) -> f32 {
    switch index {
        case CRITERION_HIC15: { return o.hic15; }
        case CRITERION_BRIC: { return o.bric; }
        case CRITERION_HEAD_ANG_ACC: { return o.peak_head_acc_radps2; }
        case CRITERION_CHEST_CLIP: { return o.chest_clip3ms_g; }
        default: { return o.asi; }
    }
}

// Each slot written with a literal index: a computed index into a local array would send the
// whole scenario state to scratch memory on lavapipe.
fn risk_slot(o: Outputs, slot: u32, kind: u32, crit: u32, a: f32, b: f32) -> f32 {
    return select(0.0, risk_curve(kind, a, b, criterion_value(o, crit)), slot < p.risk_count);
}

fn limit_slot(o: Outputs, slot: u32, crit: u32, value: f32) -> u32 {
    return select(0u, 1u, slot < p.limit_count && criterion_value(o, crit) > value);
}

fn evaluate_risks(o: ptr<function, Outputs>) {
    let v = *o;
    (*o).risk[0] = risk_slot(v, 0u, p.risk_kind[0], p.risk_criterion[0], p.risk_a[0], p.risk_b[0]);
    (*o).risk[1] = risk_slot(v, 1u, p.risk_kind[1], p.risk_criterion[1], p.risk_a[1], p.risk_b[1]);
    (*o).risk[2] = risk_slot(v, 2u, p.risk_kind[2], p.risk_criterion[2], p.risk_a[2], p.risk_b[2]);
    (*o).risk[3] = risk_slot(v, 3u, p.risk_kind[3], p.risk_criterion[3], p.risk_a[3], p.risk_b[3]);
    (*o).exceeds[0] = limit_slot(v, 0u, p.limit_criterion[0], p.limit_value[0]);
    (*o).exceeds[1] = limit_slot(v, 1u, p.limit_criterion[1], p.limit_value[1]);
    (*o).exceeds[2] = limit_slot(v, 2u, p.limit_criterion[2], p.limit_value[2]);
    (*o).exceeds[3] = limit_slot(v, 3u, p.limit_criterion[3], p.limit_value[3]);
}
