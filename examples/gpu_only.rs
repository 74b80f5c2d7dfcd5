use crashsweep::gpu::*;
use crashsweep::io::config::load_config;
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1024);
    let case: u32 = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(2);
    let spd: u32 = std::env::args()
        .nth(3)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1000);
    let cfg = load_config(std::path::Path::new("configs/paper.toml"), &[]).unwrap();
    let p = cfg.resolve(case).unwrap();
    let ps: Vec<_> = std::iter::repeat(p).take(n).collect();
    let mut eng = GpuEngine::new(GpuContext::open(None).unwrap()).unwrap();
    let _ = eng
        .run(&ps[..64], &RunOptions::default(), &mut |_| {})
        .unwrap();
    let t = std::time::Instant::now();
    let r = eng
        .run(
            &ps,
            &RunOptions {
                steps_per_dispatch: spd,
                ..Default::default()
            },
            &mut |_| {},
        )
        .unwrap();
    let s = t.elapsed().as_secs_f64();
    println!(
        "n {n} case {case} spd {spd}: {s:.2} s, {:.1} scen/s, dispatches {}",
        n as f64 / s,
        r.dispatches
    );
}
