// Mirror of src/model/risk.rs: risk curves and limits as data.

const RISK_LOGNORMAL: u32 = 0u;
const RISK_LOGISTIC: u32 = 1u;
const RISK_WEIBULL: u32 = 2u;
const RISK_THRESHOLD: u32 = 3u;

const CRITERION_HIC15: u32 = 0u;
const CRITERION_BRIC: u32 = 1u;
const CRITERION_HEAD_ANG_ACC: u32 = 2u;
const CRITERION_CHEST_CLIP: u32 = 3u;
const CRITERION_ASI: u32 = 4u;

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
        case 0u: { return o.hic15; }
        case 1u: { return o.bric; }
        case 2u: { return o.peak_head_acc_radps2; }
        case 3u: { return o.chest_clip3ms_g; }
        default: { return o.asi; }
    }
}

// Unrolled over the four slots (no loop against lavapipe's budget).
fn evaluate_risk_slot(o: ptr<function, Outputs>, i: u32) {
    let x = criterion_value(*o, p.risk_criterion[i]);
    let r = risk_curve(p.risk_kind[i], p.risk_a[i], p.risk_b[i], x);
    (*o).risk[i] = select(0.0, r, i < p.risk_count);
    let over = i < p.limit_count && criterion_value(*o, p.limit_criterion[i]) > p.limit_value[i];
    (*o).exceeds[i] = select(0u, 1u, over);
}

fn evaluate_risks(o: ptr<function, Outputs>) {
    evaluate_risk_slot(o, 0u);
    evaluate_risk_slot(o, 1u);
    evaluate_risk_slot(o, 2u);
    evaluate_risk_slot(o, 3u);
}
