use crashsweep::cpu::*;
use crashsweep::gpu::*;
use crashsweep::io::config::load_config;
fn main() {
    let cfg = load_config(std::path::Path::new("configs/paper.toml"), &[]).unwrap();
    let ps: Vec<_> = (1..=6).map(|c| cfg.resolve(c).unwrap()).collect();
    let ctx = GpuContext::open(None).unwrap();
    println!("adapter {}", ctx.summary.name);
    let mut eng = GpuEngine::new(ctx).unwrap();
    let t = std::time::Instant::now();
    let r = eng.run(&ps, &RunOptions::default(), &mut |_| {}).unwrap();
    println!("gpu {:?} dispatches {}", t.elapsed(), r.dispatches);
    let big: Vec<_> = ps.iter().cycle().take(256).copied().collect();
    let t = std::time::Instant::now();
    let r2 = eng.run(&big, &RunOptions::default(), &mut |_| {}).unwrap();
    println!("gpu 256: {:?} dispatches {}", t.elapsed(), r2.dispatches);
    let t = std::time::Instant::now();
    let _ = run_batch(&big, Precision::F64);
    println!("cpu f64 256: {:?}", t.elapsed());
    for case in [1usize, 2, 3] {
        let one: Vec<_> = std::iter::repeat(ps[case - 1]).take(256).collect();
        let t = std::time::Instant::now();
        let _ = eng.run(&one, &RunOptions::default(), &mut |_| {}).unwrap();
        let g = t.elapsed();
        let t = std::time::Instant::now();
        let _ = run_batch(&one, Precision::F64);
        println!("case {case} x256: gpu {:?} cpu f64 {:?}", g, t.elapsed());
    }
    let c = run_batch(&ps, Precision::F32);
    for (g, c) in r.outputs.iter().zip(&c) {
        println!(
            "steps {} {} | peak {} {} | pitch {} {} | hic {} {} | chest {} {} | st {} {}",
            g.steps,
            c.steps,
            g.peak_decel_mps2,
            c.peak_decel_mps2,
            g.max_pitch_rad,
            c.max_pitch_rad,
            g.hic15,
            c.hic15,
            g.max_chest_angle_rad,
            c.max_chest_angle_rad,
            g.status,
            c.status
        );
    }
}
