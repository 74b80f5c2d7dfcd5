//! The CPU reference path: scenarios integrated one per rayon task, in f32 or f64.

pub mod features;
pub mod recorder;

use crate::catalogue::history::History;
use crate::model::integrate::simulate;
use crate::model::{NoRecord, Outputs, Params};
use rayon::prelude::*;
use recorder::SiRecorder;
use std::sync::atomic::AtomicBool;

pub use crate::model::real::Precision;

/// One scenario, summary only.
pub fn run_scenario(p: &Params, precision: Precision) -> Outputs {
    match precision {
        Precision::F32 => simulate::<f32, _>(p, &mut NoRecord),
        Precision::F64 => simulate::<f64, _>(p, &mut NoRecord),
    }
}

/// One scenario with its time histories.
pub fn run_with_history(p: &Params, precision: Precision) -> (Outputs, History) {
    let mut rec = SiRecorder::default();
    let out = match precision {
        Precision::F32 => simulate::<f32, _>(p, &mut rec),
        Precision::F64 => simulate::<f64, _>(p, &mut rec),
    };
    (
        out,
        History::from_si_rows(rec.rows, out.precrash_travel_m as f64, precision),
    )
}

/// Many scenarios in parallel; results in input order.
pub fn run_batch(params: &[Params], precision: Precision) -> Vec<Outputs> {
    params
        .par_iter()
        .map(|p| run_scenario(p, precision))
        .collect()
}

/// `run_batch`, calling `progress(done)` from this thread every `period` (and at the end) while
/// the rayon workers integrate: scenarios take milliseconds to seconds each, so a batch of
/// thousands would otherwise show nothing for minutes. Once `stop` is set (by `progress`, or
/// another thread) no further scenario starts and the batch gives `None`.
pub fn run_batch_observed(
    params: &[Params],
    precision: Precision,
    period: std::time::Duration,
    progress: &mut dyn FnMut(usize),
    stop: Option<&AtomicBool>,
) -> Option<Vec<Outputs>> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let stopped = || stop.is_some_and(|s| s.load(Ordering::Relaxed));
    let done = AtomicUsize::new(0);
    // The worker wakes this thread when it is done: waiting out the period instead cost up to
    // 200 ms a batch (a third of a 100-scenario sweep's time).
    let observer = std::thread::current();
    let outputs = std::thread::scope(|s| {
        let worker = s.spawn(|| {
            let outputs = params
                .par_iter()
                .map(|p| {
                    if stopped() {
                        return bytemuck::Zeroable::zeroed();
                    }
                    let o = run_scenario(p, precision);
                    done.fetch_add(1, Ordering::Relaxed);
                    o
                })
                .collect::<Vec<_>>();
            observer.unpark();
            outputs
        });
        while !worker.is_finished() {
            std::thread::park_timeout(period);
            progress(done.load(Ordering::Relaxed));
        }
        worker.join().expect("CPU worker panicked")
    });
    if stopped() {
        return None;
    }
    progress(params.len());
    Some(outputs)
}
