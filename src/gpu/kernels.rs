//! The kernels a batch dispatches: the shader specialised by its pipeline constants (entry
//! point, the method's descriptor, the part of the schedule, recording), each built the first
//! time a run needs it, those a run needs side by side on their own threads.

use super::batch::GpuEngine;
use super::buffers::scoped;
use super::context::{GpuContext, GpuError};
use crate::model::method::Method;
use crate::model::schedule::solve_iterations;
use crate::model::Params;

/// kernel.wgsl's `override PASS` values (generated into shaders/constants.wgsl).
pub const PASS_ALL: u32 = 0;
pub const PASS_SOLVE: u32 = 1;
pub const PASS_PRECRASH: u32 = 2;
pub const PASS_CONTACT: u32 = 3;

/// One kernel of the shader as its pipeline constants specialise it (kernel.wgsl): the entry
/// point, the integrator (its descriptor's constants), the part of the schedule (`PASS`), and
/// whether it records histories.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct Kernel {
    init: bool,
    method: Method,
    pass: u32,
    record: bool,
}

impl Kernel {
    /// `init` (sim_new reads the method from Params: one kernel serves every integrator).
    pub(super) const INIT: Kernel = Kernel {
        init: true,
        method: Method::Rk4,
        pass: PASS_ALL,
        record: false,
    };

    /// `advance` for a batch of `params` (one method, one pair) in `pass`.
    pub(super) fn advance(params: &[Params], pass: u32, record: bool) -> Kernel {
        Kernel {
            init: false,
            method: params.first().map_or(Method::Rk4, Method::of),
            pass,
            record,
        }
    }

    /// The kernels a batch of `params` dispatches (see `run_batch`).
    pub(super) fn for_batch(params: &[Params], passes: bool, record: bool) -> Vec<Kernel> {
        let mut v = vec![Kernel::INIT];
        if !passes {
            v.push(Kernel::advance(params, PASS_ALL, record));
            return v;
        }
        if params.iter().any(|p| solve_iterations(p) > 1) {
            v.push(Kernel::advance(params, PASS_SOLVE, false));
        }
        v.push(Kernel::advance(params, PASS_PRECRASH, record));
        v.push(Kernel::advance(params, PASS_CONTACT, record));
        v
    }
}

/// Invocations per workgroup for an adapter (see kernel.wgsl's WORKGROUP_SIZE).
pub(super) fn workgroup_for(device_type: wgpu::DeviceType) -> u32 {
    if device_type == wgpu::DeviceType::Cpu {
        16
    } else {
        64
    }
}

/// The pipeline of one kernel.
fn build_kernel(
    ctx: &GpuContext,
    shader: &wgpu::ShaderModule,
    pl: &wgpu::PipelineLayout,
    workgroup: u32,
    k: Kernel,
) -> wgpu::ComputePipeline {
    let flag = |on: bool| if on { 1.0 } else { 0.0 };
    let [(adaptive, a), (bs3, b)] = k.method.pipeline_constants();
    let constants = [
        ("RECORD_HISTORY", flag(k.record)),
        ("PASS", k.pass as f64),
        ("WORKGROUP_SIZE", workgroup as f64),
        (adaptive, flag(a)),
        (bs3, flag(b)),
    ];
    let entry = if k.init { "init" } else { "advance" };
    ctx.device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(pl),
            module: shader,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            },
            cache: None,
        })
}

impl GpuEngine {
    /// Build the kernels of `needed` not built yet, each on its own thread (lavapipe compiles
    /// a pipeline on the calling thread), each thread in its own error scope.
    pub(super) fn build_kernels(&mut self, needed: &[Kernel]) -> Result<(), GpuError> {
        let mut missing: Vec<Kernel> = Vec::new();
        for k in needed {
            if !self.kernels.contains_key(k) && !missing.contains(k) {
                missing.push(*k);
            }
        }
        let (ctx, shader, pl, wg) = (
            &self.ctx,
            &self.shader,
            &self.pipeline_layout,
            self.workgroup,
        );
        let built: Vec<(Kernel, wgpu::ComputePipeline, Option<wgpu::Error>)> =
            std::thread::scope(|s| {
                let handles: Vec<_> = missing
                    .iter()
                    .map(|&k| {
                        s.spawn(move || {
                            let (p, err) = scoped(ctx, wgpu::ErrorFilter::Validation, || {
                                build_kernel(ctx, shader, pl, wg, k)
                            });
                            (k, p, err)
                        })
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("pipeline thread"))
                    .collect()
            });
        for (k, p, err) in built {
            if let Some(e) = err {
                return Err(GpuError::Shader(e.to_string()));
            }
            self.kernels.insert(k, p);
        }
        Ok(())
    }

    /// A kernel `build_kernels` has built.
    pub(super) fn kernel(&self, k: Kernel) -> &wgpu::ComputePipeline {
        self.kernels.get(&k).expect("kernel built before the batch")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::method::Pair;
    use crate::model::params::{METHOD_DP5, METHOD_RK4, PRECRASH_PAIR_BS3, PRECRASH_PAIR_DP5};

    fn params(method: u32, pair: u32, abs: u32) -> Params {
        let mut p: Params = bytemuck::Zeroable::zeroed();
        p.method = method;
        p.precrash_pair = pair;
        p.abs_on = abs;
        p.v0_iterations = 4;
        p
    }

    #[test]
    fn a_batch_needs_only_the_kernels_it_dispatches() {
        let braking = [params(METHOD_DP5, PRECRASH_PAIR_BS3, 1)];
        let k = Kernel::for_batch(&braking, true, false);
        assert_eq!(k.len(), 4, "init, solve, pre-crash, contact: {k:?}");
        assert_eq!(k[0], Kernel::INIT);
        let bs3 = Method::Adaptive {
            precrash: Pair::Bs3,
        };
        assert!(k[1..].iter().all(|k| k.method == bs3 && !k.record));
        let passes: Vec<u32> = k[1..].iter().map(|k| k.pass).collect();
        assert_eq!(passes, [PASS_SOLVE, PASS_PRECRASH, PASS_CONTACT]);
        // A rolling car has no speed solve; a recording batch records in the passes that
        // observe (the solve observes nothing).
        let rolling = [params(METHOD_DP5, PRECRASH_PAIR_DP5, 0)];
        let k = Kernel::for_batch(&rolling, true, true);
        assert_eq!(k.len(), 3);
        let dp5 = Method::Adaptive {
            precrash: Pair::Dp5,
        };
        assert!(k[1..].iter().all(|k| k.record && k.method == dp5));
        // RK4 has no pre-crash pair; one kernel for the whole schedule without passes.
        let rk4 = [params(METHOD_RK4, PRECRASH_PAIR_BS3, 1)];
        let k = Kernel::for_batch(&rk4, false, false);
        assert_eq!(k.len(), 2);
        assert!(k[1].method == Method::Rk4 && k[1].pass == PASS_ALL);
    }
}
