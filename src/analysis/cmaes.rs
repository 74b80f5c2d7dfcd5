//! CMA-ES, the covariance matrix adaptation evolution strategy (Hansen's tutorial, with
//! pycma's default constants), as an ask/tell loop so that a whole generation is evaluated in
//! one batch (calibration runs a generation's candidates × cases as one backend call), and the
//! IPOP restart strategy (the population doubled at each restart) over it. Deterministic by
//! seed: the normal samples come from the counter-based generator the sweeps use.
//!
//! Held to pycma (tests/cmaes.rs): evaluations to 1e-8 on the 10-D sphere and Rosenbrock
//! within 2× of pycma's median over 10 seeds, and on the 10-D Rastrigin with IPOP restarts and
//! 2·10⁵ evaluations the global optimum in at least as many of 10 seeds.

use crate::sweep::rng::uniform01;
use nalgebra::{DMatrix, DVector};

/// Why a run of CMA-ES stopped (pycma's names).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The range of the best values of the last generations and this one is below tolfun.
    TolFun,
    /// Every coordinate's step is below tolx.
    TolX,
    /// The covariance's condition number passed 1e14.
    ConditionCov,
    /// A step of a tenth of a standard deviation along an axis leaves the mean unchanged.
    NoEffectAxis,
}

/// One run of CMA-ES on `n` coordinates.
pub struct CmaEs {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mueff: f64,
    cs: f64,
    ds: f64,
    cc: f64,
    c1: f64,
    cmu: f64,
    chi_n: f64,
    mean: DVector<f64>,
    sigma: f64,
    cov: DMatrix<f64>,
    basis: DMatrix<f64>,
    scales: DVector<f64>,
    pc: DVector<f64>,
    ps: DVector<f64>,
    generation: u64,
    seed: u64,
    /// The normal draws of the generation asked for, by candidate.
    z: Vec<DVector<f64>>,
    /// The best value of each generation, for tolfun.
    best_history: Vec<f64>,
    last_values: Vec<f64>,
    tol_fun: f64,
    tol_x: f64,
}

/// tolfun and tolx as pycma sets them.
const TOL_FUN: f64 = 1e-11;
const TOL_X: f64 = 1e-11;

impl CmaEs {
    /// A run from `x0` with step size `sigma0`, `lambda` candidates a generation (None: pycma's
    /// 4 + ⌊3 ln n⌋), drawing from `seed`.
    pub fn new(x0: &[f64], sigma0: f64, lambda: Option<usize>, seed: u64) -> Self {
        let n = x0.len();
        let nf = n as f64;
        let lambda = lambda
            .unwrap_or(4 + (3.0 * nf.ln()).floor() as usize)
            .max(2);
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let total: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / total).collect();
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let ds = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        Self {
            n,
            lambda,
            weights,
            mueff,
            cs,
            ds,
            cc,
            c1,
            cmu,
            chi_n: nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf)),
            mean: DVector::from_column_slice(x0),
            sigma: sigma0,
            cov: DMatrix::identity(n, n),
            basis: DMatrix::identity(n, n),
            scales: DVector::from_element(n, 1.0),
            pc: DVector::zeros(n),
            ps: DVector::zeros(n),
            generation: 0,
            seed,
            z: Vec::new(),
            best_history: Vec::new(),
            last_values: Vec::new(),
            tol_fun: TOL_FUN,
            tol_x: TOL_X,
        }
    }

    /// The same run with other stop tolerances (pycma's tolfun and tolx).
    pub fn with_tolerances(mut self, tol_fun: f64, tol_x: f64) -> Self {
        (self.tol_fun, self.tol_x) = (tol_fun, tol_x);
        self
    }

    /// The correlations of the search distribution's covariance (σ² C): which coordinates
    /// the objective lets trade against each other (near ±1) and which it pins apart (near 0).
    pub fn correlations(&self) -> Vec<Vec<f64>> {
        let c = &self.cov;
        (0..self.n)
            .map(|i| {
                (0..self.n)
                    .map(|j| c[(i, j)] / (c[(i, i)] * c[(j, j)]).sqrt())
                    .collect()
            })
            .collect()
    }

    /// Each coordinate's standard deviation of the search distribution, σ √C_ii.
    pub fn std_devs(&self) -> Vec<f64> {
        (0..self.n)
            .map(|i| self.sigma * self.cov[(i, i)].sqrt())
            .collect()
    }

    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// A standard normal number: Box–Muller over two counter-based uniforms.
    fn normal(&self, k: usize, i: usize) -> f64 {
        let stream = (self.generation << 20) ^ ((k as u64) << 8);
        let key = i as u64;
        let u1 = uniform01(self.seed, key, stream).max(f64::MIN_POSITIVE);
        let u2 = uniform01(self.seed, key, stream ^ 0xff);
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// This generation's candidates.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        self.z = (0..self.lambda)
            .map(|k| DVector::from_fn(self.n, |i, _| self.normal(k, i)))
            .collect();
        self.z
            .iter()
            .map(|z| {
                let y = &self.basis * z.component_mul(&self.scales);
                (&self.mean + y * self.sigma).as_slice().to_vec()
            })
            .collect()
    }

    /// The values of the candidates `ask` gave, in its order: the update.
    pub fn tell(&mut self, values: &[f64]) {
        assert_eq!(values.len(), self.lambda, "one value per candidate");
        let mut order: Vec<usize> = (0..self.lambda).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let ys: Vec<DVector<f64>> = order
            .iter()
            .take(self.weights.len())
            .map(|&k| &self.basis * self.z[k].component_mul(&self.scales))
            .collect();
        let yw = ys
            .iter()
            .zip(&self.weights)
            .fold(DVector::zeros(self.n), |acc, (y, w)| acc + y * *w);
        self.mean += &yw * self.sigma;
        // C^(-1/2) yw = B D^-1 Bᵀ yw.
        let inv_sqrt = &self.basis * (self.basis.transpose() * &yw).component_div(&self.scales);
        self.ps =
            &self.ps * (1.0 - self.cs) + inv_sqrt * (self.cs * (2.0 - self.cs) * self.mueff).sqrt();
        let g = (self.generation + 1) as f64;
        let norm_ps = self.ps.norm();
        let hsig = norm_ps / (1.0 - (1.0 - self.cs).powf(2.0 * g)).sqrt() / self.chi_n
            < 1.4 + 2.0 / (self.n as f64 + 1.0);
        let h = if hsig { 1.0 } else { 0.0 };
        self.pc = &self.pc * (1.0 - self.cc)
            + &yw * (h * (self.cc * (2.0 - self.cc) * self.mueff).sqrt());
        let rank_mu = ys
            .iter()
            .zip(&self.weights)
            .fold(DMatrix::zeros(self.n, self.n), |acc, (y, w)| {
                acc + y * y.transpose() * *w
            });
        let keep = 1.0 - self.c1 - self.cmu + (1.0 - h) * self.c1 * self.cc * (2.0 - self.cc);
        self.cov = &self.cov * keep + &self.pc * self.pc.transpose() * self.c1 + rank_mu * self.cmu;
        self.sigma *= ((self.cs / self.ds) * (norm_ps / self.chi_n - 1.0)).exp();
        // The eigenbasis, every generation (n is small here).
        let sym = (&self.cov + self.cov.transpose()) * 0.5;
        let eig = sym.clone().symmetric_eigen();
        self.basis = eig.eigenvectors;
        self.scales = eig.eigenvalues.map(|v| v.max(1e-300).sqrt());
        self.cov = sym;
        self.best_history.push(values[order[0]]);
        self.last_values = values.to_vec();
        self.generation += 1;
    }

    /// Why this run should stop, if it should.
    pub fn stop(&self) -> Option<Stop> {
        let span = 10 + (30.0 * self.n as f64 / self.lambda as f64).ceil() as usize;
        if self.best_history.len() >= span {
            let recent = &self.best_history[self.best_history.len() - span..];
            let all = recent.iter().chain(&self.last_values);
            let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(*v), hi.max(*v))
            });
            if hi - lo < self.tol_fun {
                return Some(Stop::TolFun);
            }
        }
        let small = (0..self.n).all(|i| {
            self.sigma * self.cov[(i, i)].sqrt() < self.tol_x
                && self.sigma * self.pc[i].abs() < self.tol_x
        });
        if small {
            return Some(Stop::TolX);
        }
        let (dmax, dmin) = (self.scales.max(), self.scales.min());
        if (dmax / dmin).powi(2) > 1e14 {
            return Some(Stop::ConditionCov);
        }
        let axis = (self.generation as usize) % self.n;
        let step = self.basis.column(axis) * (0.1 * self.sigma * self.scales[axis]);
        if (&self.mean + step) == self.mean {
            return Some(Stop::NoEffectAxis);
        }
        None
    }
}

/// How an IPOP search runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ipop {
    pub sigma0: f64,
    /// Evaluations in all, over every restart.
    pub max_evals: u64,
    /// Stop once a value at or below this is found.
    pub target: f64,
    /// Restarts after the first run, each with twice the population of the one before.
    pub restarts: u32,
    pub seed: u64,
    /// The first run's population; `None`: pycma's default, 4 + ⌊3 ln n⌋.
    pub population: Option<usize>,
    /// A run stops when its recent best values span less than this (pycma's tolfun).
    pub tol_fun: f64,
    /// A run stops when every coordinate's step is below this (pycma's tolx).
    pub tol_x: f64,
}

impl Default for Ipop {
    /// pycma's defaults, with nine restarts: σ0 = 0.3, no target, 10⁶ evaluations.
    fn default() -> Self {
        Ipop {
            sigma0: 0.3,
            max_evals: 1_000_000,
            target: f64::NEG_INFINITY,
            restarts: 9,
            seed: 1,
            population: None,
            tol_fun: TOL_FUN,
            tol_x: TOL_X,
        }
    }
}

/// What an IPOP search found.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    pub best_x: Vec<f64>,
    pub best_value: f64,
    pub evaluations: u64,
    /// Runs made (1 + restarts taken).
    pub runs: u32,
    /// The covariance's correlations at the end of the run that found `best_x`.
    pub correlations: Vec<Vec<f64>>,
    /// The search distribution's standard deviations at the end of that run.
    pub std_devs: Vec<f64>,
}

/// Where a generation stands in an IPOP search (for a caller that records it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Generation {
    /// The run: 0 the first, k the k-th restart.
    pub run: u32,
    /// The generation within the run, from 0.
    pub generation: u64,
}

/// A generation's objective: its candidates and where it stands in, their values out.
pub type Objective<'a> = dyn FnMut(&[Vec<f64>], Generation) -> Vec<f64> + 'a;

/// `minimize` within box bounds, as pycma handles them by default (`bounds::Bound`): the
/// search is unbounded and `f` sees every candidate mapped into the box; `x0` (inside the box,
/// where the map is the identity but for the margins) is where the search starts, and the
/// best point found is reported mapped.
pub fn minimize_bounded(
    x0: &[f64],
    bounds: &[super::bounds::Bound],
    options: Ipop,
    f: &mut dyn FnMut(&[Vec<f64>]) -> Vec<f64>,
) -> Found {
    search(x0, Some(bounds), options, &mut |xs, _| f(xs))
}

/// Minimise `f` (a generation's candidates in, their values out) from `x0` with IPOP-CMA-ES.
pub fn minimize(x0: &[f64], options: Ipop, f: &mut dyn FnMut(&[Vec<f64>]) -> Vec<f64>) -> Found {
    search(x0, None, options, &mut |xs, _| f(xs))
}

/// IPOP-CMA-ES from `x0`, within `bounds` if given (as `minimize_bounded`), `f` told where
/// each generation stands.
pub fn search(
    x0: &[f64],
    bounds: Option<&[super::bounds::Bound]>,
    options: Ipop,
    f: &mut Objective,
) -> Found {
    let map = |x: &[f64]| match bounds {
        Some(b) => super::bounds::transform(b, x),
        None => x.to_vec(),
    };
    let mut found = Found {
        best_x: x0.to_vec(),
        best_value: f64::INFINITY,
        evaluations: 0,
        runs: 0,
        correlations: Vec::new(),
        std_devs: Vec::new(),
    };
    let base = options
        .population
        .unwrap_or_else(|| CmaEs::new(x0, options.sigma0, None, options.seed).lambda());
    for run in 0..=options.restarts {
        found.runs = run + 1;
        let seed = options.seed ^ (run as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let mut es = CmaEs::new(x0, options.sigma0, Some(base << run), seed)
            .with_tolerances(options.tol_fun, options.tol_x);
        let mut best_here = false;
        let mut generation = 0;
        loop {
            let mut xs: Vec<Vec<f64>> = es.ask();
            // The budget is a limit: the last generation is cut to what is left of it (it is
            // not told, so its missing candidates cost nothing).
            let left = options.max_evals.saturating_sub(found.evaluations) as usize;
            xs.truncate(left.max(1));
            let mapped: Vec<Vec<f64>> = xs.iter().map(|x| map(x)).collect();
            let values = f(&mapped, Generation { run, generation });
            generation += 1;
            found.evaluations += xs.len() as u64;
            for (x, v) in mapped.iter().zip(&values) {
                if *v < found.best_value {
                    (found.best_value, found.best_x) = (*v, x.clone());
                    best_here = true;
                }
            }
            let done = found.best_value <= options.target || found.evaluations >= options.max_evals;
            if !done {
                es.tell(&values);
            }
            if best_here {
                (found.correlations, found.std_devs) = (es.correlations(), es.std_devs());
            }
            if done {
                return found;
            }
            if es.stop().is_some() {
                break;
            }
        }
    }
    found
}
