//! Single WGSL functions against their Rust twins on the device (lavapipe in CI): a
//! Dormand–Prince and a Bogacki–Shampine step on y′ = λy (scenario.wgsl replaced, so the
//! tableau is all that is tested), the occupant's contact penetrations, the UPC's fuzzy
//! centroid and the risk curves. A slip shows at the function that slipped.

use crate::common::paper_config;
use crashsweep::gpu::harness::{call, struct_members};
use crashsweep::gpu::GpuContext;
use crashsweep::model::bs3::bs3_step;
use crashsweep::model::dopri::{dp5_step, TrialStep};
use crashsweep::model::fuzzy::fuzzy_output;
use crashsweep::model::occupant::{contact_penetrations, CONTACTS};
use crashsweep::model::risk::{risk_curve, RISK_LOGISTIC, RISK_LOGNORMAL, RISK_WEIBULL};
use crashsweep::model::state::{State, NS};
use crashsweep::model::Params;
use nalgebra::Vector3;

/// The device, or SKIP (a failure under CRASHSWEEP_REQUIRE_GPU=1).
fn context(test: &str) -> Option<GpuContext> {
    match GpuContext::open(std::env::var("CRASHSWEEP_ADAPTER").ok().as_deref()) {
        Ok(c) => Some(c),
        Err(e) => {
            if std::env::var("CRASHSWEEP_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("{test}: CRASHSWEEP_REQUIRE_GPU=1 but no GPU adapter: {e}");
            }
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "SKIP {test}: no GPU adapter ({e})");
            None
        }
    }
}

fn params() -> Params {
    paper_config(&[]).resolve(6).unwrap()
}

/// Within a few f32 ulps (lavapipe may fuse a multiply and an add where Rust does not), or
/// within `floor`: a value that is a difference of larger terms (a penetration of lengths
/// about 0.5 m, the sines of WGSL's and Rust's own sincos) keeps their absolute rounding.
fn close_within(a: f32, b: f32, floor: f32) -> bool {
    (a - b).abs() <= 4e-7 * a.abs().max(b.abs()) + floor
}

fn close(a: f32, b: f32) -> bool {
    close_within(a, b, 1e-30)
}

fn assert_close(what: &str, gpu: &[f32], cpu: &[f32], floor: f32) {
    assert_eq!(gpu.len(), cpu.len());
    for (k, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        assert!(
            close_within(*g, *c, floor),
            "{what}[{k}]: WGSL {g:e}, Rust {c:e}"
        );
    }
}

/// scenario.wgsl replaced by y′ = λy (λ from the harness input).
const LINEAR: &str = "
var<private> harness_lambda: f32;
fn scenario_rhs(d: Discrete, y: State) -> Deriv {
    var r: Deriv;
    r.dy = state_axpy(State(), y, harness_lambda);
    return r;
}
";

/// WGSL writing the members of the State `var` to harness_out[at..at + NS].
fn write_state(var: &str, at: usize) -> String {
    struct_members("State")
        .iter()
        .enumerate()
        .map(|(k, m)| format!("    harness_out[{}] = {var}.{m};\n", at + k))
        .collect()
}

fn read_state(at: usize) -> String {
    let args: Vec<String> = (0..NS).map(|k| format!("harness_in[{}]", at + k)).collect();
    format!("State({})", args.join(", "))
}

/// A pair's Rust step: (params, y0, k1, h, λ).
type RustStep = fn(&Params, &State<f32>, &State<f32>, f32, f32) -> TrialStep<f32, ()>;

/// A pair's step on y′ = λy from an irregular y0: y1, the error norm, k7 and the dense output
/// at θ = 0.3, from WGSL (`step` names the WGSL function) and from Rust.
fn linear_step(
    ctx: &GpuContext,
    step: &str,
    tableaux: Option<&str>,
    rust: RustStep,
) -> (Vec<f32>, Vec<f32>) {
    let p = params();
    let (lambda, h) = (-3.7f32, 0.013f32);
    let y0 = State::<f32>::from_fn(|i, _| ((i as f32 + 1.0) * 0.77).sin() * 2.0 + 0.1);
    let k1 = y0 * lambda;
    let mut input = vec![lambda, h];
    input.extend(y0.iter());
    let body = format!(
        "    harness_lambda = harness_in[0];\n    let h = harness_in[1];\n    let y0 = {};\n    \
         let k1 = state_axpy(State(), y0, harness_lambda);\n    let s = {step}(Discrete(), y0, k1, h, true);\n{}    \
         harness_out[{NS}] = s.err;\n{}    let mid = dense_at(s.dense, 0.3);\n{}",
        read_state(2),
        write_state("s.y1", 0),
        write_state("s.k7", NS + 1),
        write_state("mid", 2 * NS + 1),
    );
    let mut replace = vec![("scenario.wgsl", LINEAR)];
    if let Some(t) = tableaux {
        replace.push(("tableaux.wgsl", t));
    }
    let gpu = call(ctx, &replace, &body, &p, &input, 3 * NS + 1).expect("harness call");
    let s = rust(&p, &y0, &k1, h, lambda);
    let mut cpu: Vec<f32> = s.y1.iter().copied().collect();
    cpu.push(s.err);
    cpu.extend(s.k7.iter());
    cpu.extend(s.dense.at(0.3).iter());
    (gpu, cpu)
}

fn dp5_rust(p: &Params, y0: &State<f32>, k1: &State<f32>, h: f32, l: f32) -> TrialStep<f32, ()> {
    dp5_step(p, y0, k1, h, true, |y| (y * l, ()))
}

fn bs3_rust(p: &Params, y0: &State<f32>, k1: &State<f32>, h: f32, l: f32) -> TrialStep<f32, ()> {
    bs3_step(p, y0, k1, h, true, |y| (y * l, ()))
}

#[test]
fn dp5_and_bs3_steps_on_a_linear_equation_match_their_rust_twins() {
    let Some(ctx) = context("wgsl dp5/bs3 steps") else {
        return;
    };
    let (g, c) = linear_step(&ctx, "dp5_step", None, dp5_rust);
    assert_close("dp5 (y1, err, k7, dense)", &g, &c, 1e-30);
    let (g, c) = linear_step(&ctx, "bs3_step", None, bs3_rust);
    assert_close("bs3 (y1, err, k7, dense)", &g, &c, 1e-30);
    // The check can fail: one coefficient of the generated tableau off in its 3rd digit.
    let tableaux = crashsweep::gpu::shader::SHADER_FILES
        .iter()
        .find(|(n, _)| *n == "tableaux.wgsl")
        .unwrap()
        .1;
    let (line, _) = tableaux
        .lines()
        .map(|l| (l, ()))
        .find(|(l, _)| l.starts_with("const A52:"))
        .unwrap();
    let broken = tableaux.replace(line, "const A52: f32 = -11.6;");
    let (g, c) = linear_step(&ctx, "dp5_step", Some(&broken), dp5_rust);
    assert!(
        g.iter().zip(&c).any(|(g, c)| !close(*g, *c)),
        "a wrong coefficient went unnoticed"
    );
}

#[test]
fn contact_penetrations_fuzzy_centroid_and_risk_curves_match_their_rust_twins() {
    let Some(ctx) = context("wgsl occupant, fuzzy, risk") else {
        return;
    };
    let p = params();
    // Contact penetrations at 24 occupant poses, before and after contact.
    let poses: Vec<[f32; 4]> = (0..24)
        .map(|i| {
            let t = i as f32 / 23.0;
            [
                0.3 * (t - 0.4),
                0.25 * t - 0.05,
                0.9 * t - 0.3,
                0.6 * t - 0.4,
            ]
        })
        .collect();
    let input: Vec<f32> = poses.iter().flatten().copied().collect();
    let body = format!(
        "    for (var i = 0u; i < 24u; i++) {{\n        let q = vec3<f32>(harness_in[4u * i + 1u], \
         harness_in[4u * i + 2u], harness_in[4u * i + 3u]);\n        let a = contact_penetrations(harness_in[4u * i], q, true);\n        \
         let b = contact_penetrations(harness_in[4u * i], q, false);\n        for (var k = 0u; k < {CONTACTS}u; k++) {{\n            \
         harness_out[(2u * i) * {CONTACTS}u + k] = a[k];\n            harness_out[(2u * i + 1u) * {CONTACTS}u + k] = b[k];\n        }}\n    }}"
    );
    let gpu = call(&ctx, &[], &body, &p, &input, 48 * CONTACTS).expect("harness call");
    let mut cpu = Vec::new();
    for [th, xi, th2, th3] in &poses {
        let q = Vector3::new(*xi, *th2, *th3);
        cpu.extend(contact_penetrations(&p, *th, &q, true));
        cpu.extend(contact_penetrations(&p, *th, &q, false));
    }
    // 1 µm (m) or 1 µrad: a slipped term would be millimetres.
    assert_close("contact_penetrations", &gpu, &cpu, 1e-6);

    // The UPC's fuzzy centroid over a 9 x 9 grid of normalised error and rate (and beyond).
    let grid: Vec<[f32; 2]> = (0..81)
        .map(|k| [(k / 9) as f32 * 0.3 - 1.2, (k % 9) as f32 * 0.3 - 1.2])
        .collect();
    let input: Vec<f32> = grid.iter().flatten().copied().collect();
    let body = "    for (var i = 0u; i < 81u; i++) {\n        harness_out[i] = \
                fuzzy_output(harness_in[2u * i], harness_in[2u * i + 1u], p.upc_grid_points);\n    }";
    let gpu = call(&ctx, &[], body, &p, &input, 81).expect("harness call");
    let cpu: Vec<f32> = grid
        .iter()
        .map(|[e, r]| fuzzy_output(*e, *r, p.upc_grid_points))
        .collect();
    assert_close("fuzzy_output", &gpu, &cpu, 1e-6);

    // Each risk curve at 12 points, zero and below included.
    let xs: Vec<f32> = (0..12).map(|k| k as f32 * 150.0 - 100.0).collect();
    let kinds = [
        (RISK_LOGNORMAL, 6.96, 0.84),
        (RISK_LOGISTIC, 4.5, 0.006),
        (RISK_WEIBULL, 900.0, 2.5),
    ];
    let mut body = String::new();
    for (j, (kind, a, b)) in kinds.iter().enumerate() {
        body.push_str(&format!(
            "    for (var i = 0u; i < 12u; i++) {{ harness_out[{}u + i] = risk_curve({kind}u, {a:?}, {b:?}, harness_in[i]); }}\n",
            12 * j
        ));
    }
    let gpu = call(&ctx, &[], &body, &p, &xs, 36).expect("harness call");
    let cpu: Vec<f32> = kinds
        .iter()
        .flat_map(|(kind, a, b)| {
            xs.iter()
                .map(move |x| risk_curve(*kind, *a as f32, *b as f32, *x))
        })
        .collect();
    // 1e-6 in probability: WGSL's pow is exp2(y · log2 x), a few ulps off Rust's powf, and
    // the Weibull curve's 1 − exp(−…) takes it absolutely.
    assert_close("risk_curve", &gpu, &cpu, 1e-6);
}
