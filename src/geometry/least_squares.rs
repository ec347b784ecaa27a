//! A small Levenberg–Marquardt solver for problems made of residual blocks (in the manner of
//! Ceres): each block reads a few parameters and writes a few residuals, its Jacobian is taken
//! by central differences (or given by the block, when it knows it), and the normal equations
//! `(JᵀJ + λ·D) δ = −Jᵀr` are accumulated block by block (Marquardt 1963, with Nielsen's
//! damping update). Used by the camera calibration and the body fit.

use nalgebra::{DMatrix, DVector};

use crate::parallel::map_on_cores;

// `Sync` so that the grouped solver can linearize the groups on several threads.
type Evaluate<'a> = Box<dyn Fn(&[f64], &mut [f64]) + Sync + 'a>;
type EvaluateWithJacobian<'a> = Box<dyn Fn(&[f64], &mut [f64], &mut [f64]) + Sync + 'a>;

/// One group of residuals and the parameters it depends on.
struct ResidualBlock<'a> {
    parameters: Vec<usize>,
    residual_count: usize,
    evaluate: Evaluate<'a>,
    /// Residuals and the Jacobian (row-major) together, when the block gives them.
    analytic: Option<EvaluateWithJacobian<'a>>,
    /// A one-sided penalty, zero over an open region: where all its residuals are zero its
    /// Jacobian is taken as zero without differencing ([`LeastSquaresProblem::add_hinge_block`]).
    hinge: bool,
}

/// A sum of squared residual blocks over a parameter vector.
pub struct LeastSquaresProblem<'a> {
    parameter_count: usize,
    blocks: Vec<ResidualBlock<'a>>,
}

impl std::fmt::Debug for LeastSquaresProblem<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LeastSquaresProblem")
            .field("parameter_count", &self.parameter_count)
            .field("blocks", &self.blocks.len())
            .finish()
    }
}

/// Stopping rules.
#[derive(Debug, Clone, Copy)]
pub struct SolverOptions {
    pub max_iterations: usize,
    /// Stop when the relative decrease of the cost falls below this.
    pub cost_tolerance: f64,
    /// Stop when the step is this small relative to the parameters.
    pub step_tolerance: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            cost_tolerance: 1e-12,
            step_tolerance: 1e-12,
        }
    }
}

/// What the solver did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverReport {
    pub iterations: usize,
    /// Sum of squared residuals before and after.
    pub initial_cost: f64,
    pub final_cost: f64,
}

impl<'a> LeastSquaresProblem<'a> {
    pub fn new(parameter_count: usize) -> Self {
        Self {
            parameter_count,
            blocks: Vec::new(),
        }
    }

    /// Adds `residual_count` residuals computed by `evaluate(local_parameters, residuals)`,
    /// where `local_parameters[i]` is the global parameter `parameters[i]`.
    pub fn add_block(
        &mut self,
        parameters: Vec<usize>,
        residual_count: usize,
        evaluate: impl Fn(&[f64], &mut [f64]) + Sync + 'a,
    ) {
        debug_assert!(parameters.iter().all(|&p| p < self.parameter_count));
        self.blocks.push(ResidualBlock {
            parameters,
            residual_count,
            evaluate: Box::new(evaluate),
            analytic: None,
            hinge: false,
        });
    }

    /// [`Self::add_block`] for residuals that are exactly zero wherever the penalty is
    /// inactive (joint limits, hinges): at a point where all of them are zero the Jacobian
    /// is zero and is not differenced. (Central differences give the same there, except
    /// within the step of the region's edge, where the derivative jumps anyway.)
    pub fn add_hinge_block(
        &mut self,
        parameters: Vec<usize>,
        residual_count: usize,
        evaluate: impl Fn(&[f64], &mut [f64]) + Sync + 'a,
    ) {
        self.add_block(parameters, residual_count, evaluate);
        if let Some(block) = self.blocks.last_mut() {
            block.hinge = true;
        }
    }

    /// Adds a block that gives its Jacobian: `evaluate(local_parameters, residuals, jacobian)`
    /// writes the residuals and, when `jacobian` is not empty, their derivatives (row-major,
    /// `residual_count × parameters.len()`, every entry written).
    pub fn add_block_with_jacobian(
        &mut self,
        parameters: Vec<usize>,
        residual_count: usize,
        evaluate: impl Fn(&[f64], &mut [f64], &mut [f64]) + Clone + Sync + 'a,
    ) {
        debug_assert!(parameters.iter().all(|&p| p < self.parameter_count));
        let residuals_only = evaluate.clone();
        self.blocks.push(ResidualBlock {
            parameters,
            residual_count,
            evaluate: Box::new(move |p, r| residuals_only(p, r, &mut [])),
            analytic: Some(Box::new(evaluate)),
            hinge: false,
        });
    }

    /// Total sum of squared residuals at `x` (non-finite residuals count as infinite).
    pub fn cost(&self, x: &[f64]) -> f64 {
        let mut local = Vec::new();
        let mut residuals = Vec::new();
        let mut total = 0.0;
        for block in &self.blocks {
            local.clear();
            local.extend(block.parameters.iter().map(|&p| x[p]));
            residuals.clear();
            residuals.resize(block.residual_count, 0.0);
            (block.evaluate)(&local, &mut residuals);
            for r in &residuals {
                total += r * r;
            }
        }
        if total.is_finite() {
            total
        } else {
            f64::INFINITY
        }
    }

    /// Every block's residuals at `x`, in the order the blocks were added (to split the cost
    /// by what the blocks stand for).
    pub fn block_residuals(&self, x: &[f64]) -> Vec<Vec<f64>> {
        self.blocks
            .iter()
            .map(|block| {
                let local: Vec<f64> = block.parameters.iter().map(|&p| x[p]).collect();
                let mut residuals = vec![0.0; block.residual_count];
                (block.evaluate)(&local, &mut residuals);
                residuals
            })
            .collect()
    }

    /// Minimizes the cost from `x`, in place.
    pub fn solve(&self, x: &mut [f64], options: &SolverOptions) -> SolverReport {
        let n = self.parameter_count;
        self.levenberg_marquardt(x, options, |x| {
            let mut system = DenseSystem {
                jtj: DMatrix::zeros(n, n),
                jtr: DVector::zeros(n),
            };
            self.normal_equations(x, &mut system.jtj, &mut system.jtr);
            system
        })
    }

    /// The Levenberg–Marquardt iteration shared by the dense and the grouped solvers:
    /// `linearize` gives the normal equations at a point, which know how to take a damped
    /// step and predict its decrease.
    fn levenberg_marquardt<S: NormalSystem>(
        &self,
        x: &mut [f64],
        options: &SolverOptions,
        linearize: impl Fn(&[f64]) -> S,
    ) -> SolverReport {
        let initial_cost = self.cost(x);
        let mut cost = initial_cost;
        let mut lambda = 1e-3;
        let mut nu = 2.0;
        let mut iterations = 0;
        let report = |iterations, cost| SolverReport {
            iterations,
            initial_cost,
            final_cost: cost,
        };
        if !cost.is_finite() || self.parameter_count == 0 {
            return report(iterations, cost);
        }
        let mut candidate = x.to_vec();
        while iterations < options.max_iterations {
            iterations += 1;
            let system = linearize(x);
            if system.gradient_max() < 1e-300 {
                break;
            }
            let mut improved = false;
            for _attempt in 0..30 {
                let Some(step) = system.damped_step(lambda) else {
                    lambda *= nu;
                    nu *= 2.0;
                    continue;
                };
                for i in 0..x.len() {
                    candidate[i] = x[i] + step[i];
                }
                let new_cost = self.cost(&candidate);
                // The gain ratio of the actual to the predicted decrease (Nielsen's update).
                let predicted = system.predicted_decrease(&step);
                let gain = if predicted > 0.0 {
                    (cost - new_cost) / predicted
                } else {
                    -1.0
                };
                if new_cost < cost && gain > 0.0 {
                    let step_norm = step.iter().map(|v| v * v).sum::<f64>().sqrt();
                    let x_norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
                    x.copy_from_slice(&candidate);
                    let relative_decrease = (cost - new_cost) / cost.max(1e-300);
                    cost = new_cost;
                    lambda *= (1.0_f64 / 3.0).max(1.0 - (2.0 * gain - 1.0).powi(3));
                    nu = 2.0;
                    improved = true;
                    if relative_decrease < options.cost_tolerance
                        || step_norm < options.step_tolerance * (x_norm + options.step_tolerance)
                    {
                        return report(iterations, cost);
                    }
                    break;
                }
                lambda *= nu;
                nu *= 2.0;
            }
            if !improved {
                break;
            }
        }
        report(iterations, cost)
    }

    /// Residuals and Jacobian (row-major, residuals × parameters) of one block at `x`, by
    /// central differences.
    fn block_jacobian(block: &ResidualBlock<'_>, x: &[f64], scratch: &mut Scratch) {
        let m = block.residual_count;
        let k = block.parameters.len();
        scratch.local.clear();
        scratch.local.extend(block.parameters.iter().map(|&p| x[p]));
        scratch.residuals.clear();
        scratch.residuals.resize(m, 0.0);
        scratch.jacobian.clear();
        scratch.jacobian.resize(m * k, 0.0);
        if let Some(analytic) = &block.analytic {
            analytic(
                &scratch.local,
                &mut scratch.residuals,
                &mut scratch.jacobian,
            );
            return;
        }
        (block.evaluate)(&scratch.local, &mut scratch.residuals);
        if block.hinge && scratch.residuals.iter().all(|r| *r == 0.0) {
            return;
        }
        scratch.plus.resize(m, 0.0);
        scratch.minus.resize(m, 0.0);
        for j in 0..k {
            let original = scratch.local[j];
            let h = 1e-6 * original.abs().max(1.0);
            scratch.local[j] = original + h;
            (block.evaluate)(&scratch.local, &mut scratch.plus);
            scratch.local[j] = original - h;
            (block.evaluate)(&scratch.local, &mut scratch.minus);
            scratch.local[j] = original;
            for i in 0..m {
                scratch.jacobian[i * k + j] = (scratch.plus[i] - scratch.minus[i]) / (2.0 * h);
            }
        }
    }

    /// The largest absolute difference, over the blocks that give their Jacobian, between it
    /// and central differences of their residuals at `x` (for the tests of analytic
    /// Jacobians).
    pub fn analytic_jacobian_error(&self, x: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        let mut scratch = Scratch::default();
        for block in self.blocks.iter().filter(|b| b.analytic.is_some()) {
            Self::block_jacobian(block, x, &mut scratch);
            let analytic = scratch.jacobian.clone();
            let numeric = ResidualBlock {
                parameters: block.parameters.clone(),
                residual_count: block.residual_count,
                evaluate: Box::new(|p: &[f64], r: &mut [f64]| (block.evaluate)(p, r)),
                analytic: None,
                hinge: false,
            };
            Self::block_jacobian(&numeric, x, &mut scratch);
            for (a, n) in analytic.iter().zip(&scratch.jacobian) {
                worst = worst.max((a - n).abs());
            }
        }
        worst
    }

    /// JᵀJ and Jᵀr at `x`, by central differences block by block.
    fn normal_equations(&self, x: &[f64], jtj: &mut DMatrix<f64>, jtr: &mut DVector<f64>) {
        jtj.fill(0.0);
        jtr.fill(0.0);
        let mut scratch = Scratch::default();
        for block in &self.blocks {
            Self::block_jacobian(block, x, &mut scratch);
            let (block_jtj, block_jtr) = scratch.products(block);
            let k = block.parameters.len();
            for a in 0..k {
                let pa = block.parameters[a];
                jtr[pa] += block_jtr[a];
                for b in 0..k {
                    jtj[(pa, block.parameters[b])] += block_jtj[(a, b)];
                }
            }
        }
    }

    /// Minimizes the cost from `x` for a problem whose parameters are a few global ones
    /// (`0..layout.global`) and groups that no residual block shares (each block reads the
    /// globals and at most one group): the "arrowhead" of bundle adjustment. Each step
    /// eliminates the groups by the Schur complement, so its cost grows linearly with the
    /// number of groups instead of cubically with the number of parameters.
    pub fn solve_grouped(
        &self,
        x: &mut [f64],
        layout: &GroupLayout,
        options: &SolverOptions,
    ) -> SolverReport {
        let Some(block_groups) = self.block_groups(layout) else {
            // A block that spans two groups: fall back to the dense solver.
            return self.solve(x, options);
        };
        let mut blocks_of_group = vec![Vec::new(); layout.groups.len()];
        let mut global_blocks = Vec::new();
        for (b, group) in block_groups.iter().enumerate() {
            match group {
                Some(i) => blocks_of_group[*i].push(b),
                None => global_blocks.push(b),
            }
        }
        self.levenberg_marquardt(x, options, |x| {
            self.grouped_normal_equations(x, layout, &blocks_of_group, &global_blocks)
        })
    }

    /// The group each block reads (None: globals only), or None if a block reads two groups.
    fn block_groups(&self, layout: &GroupLayout) -> Option<Vec<Option<usize>>> {
        let group_of = |p: usize| -> Option<usize> {
            if p < layout.global {
                return None;
            }
            layout.groups.iter().position(|r| r.contains(&p))
        };
        let mut out = Vec::with_capacity(self.blocks.len());
        for block in &self.blocks {
            let mut group = None;
            for &p in &block.parameters {
                if p >= layout.global {
                    let this = group_of(p)?;
                    match group {
                        None => group = Some(this),
                        Some(g) if g == this => {}
                        Some(_) => return None,
                    }
                }
            }
            out.push(group);
        }
        Some(out)
    }

    /// The grouped normal equations at `x`; the groups are linearized on the available
    /// cores, each group's blocks by one thread (U and the global gradient summed after).
    fn grouped_normal_equations(
        &self,
        x: &[f64],
        layout: &GroupLayout,
        blocks_of_group: &[Vec<usize>],
        global_blocks: &[usize],
    ) -> GroupedSystem {
        let g = layout.global;
        // One group: its V, W and gradient; U and the global gradient added into `u`, `bg`.
        let linearize_group = |i: usize,
                               u: &mut DMatrix<f64>,
                               bg: &mut DVector<f64>,
                               scratch: &mut Scratch|
         -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
            let range = &layout.groups[i];
            let mut v = DMatrix::zeros(range.len(), range.len());
            let mut w = DMatrix::zeros(g, range.len());
            let mut b = DVector::zeros(range.len());
            for &index in &blocks_of_group[i] {
                let block = &self.blocks[index];
                Self::accumulate_grouped(
                    block,
                    x,
                    g,
                    range.start,
                    scratch,
                    u,
                    bg,
                    &mut w,
                    &mut v,
                    &mut b,
                );
            }
            (v, w, b)
        };
        // Each group's terms of U and of the global gradient are kept apart and summed in
        // group order, so that the result does not depend on how many cores shared the work.
        let parts = map_on_cores(layout.groups.len(), |i| {
            let mut u = DMatrix::zeros(g, g);
            let mut bg = DVector::zeros(g);
            let (v, w, b) = linearize_group(i, &mut u, &mut bg, &mut Scratch::default());
            (v, w, b, u, bg)
        });
        let mut system = GroupedSystem {
            global: g,
            ranges: layout.groups.clone(),
            u: DMatrix::zeros(g, g),
            v: Vec::with_capacity(layout.groups.len()),
            w: Vec::with_capacity(layout.groups.len()),
            b_global: DVector::zeros(g),
            b_groups: Vec::with_capacity(layout.groups.len()),
        };
        for (v, w, b, u, bg) in parts {
            system.u += u;
            system.b_global += bg;
            system.v.push(v);
            system.w.push(w);
            system.b_groups.push(b);
        }
        // The blocks that read only globals add to U and the global gradient alone.
        let mut scratch = Scratch::default();
        let (mut no_w, mut no_v, mut no_b) = (
            DMatrix::zeros(g, 0),
            DMatrix::zeros(0, 0),
            DVector::zeros(0),
        );
        for &index in global_blocks {
            Self::accumulate_grouped(
                &self.blocks[index],
                x,
                g,
                0,
                &mut scratch,
                &mut system.u,
                &mut system.b_global,
                &mut no_w,
                &mut no_v,
                &mut no_b,
            );
        }
        system
    }

    /// Adds one block's JᵀJ and Jᵀr to the grouped normal equations: its global rows and
    /// columns into `u` and `b_global`, the rest into its group's `w`, `v` and `b_group`
    /// (whose parameters start at `offset`).
    #[allow(clippy::too_many_arguments)]
    fn accumulate_grouped(
        block: &ResidualBlock<'_>,
        x: &[f64],
        g: usize,
        offset: usize,
        scratch: &mut Scratch,
        u: &mut DMatrix<f64>,
        b_global: &mut DVector<f64>,
        w: &mut DMatrix<f64>,
        v: &mut DMatrix<f64>,
        b_group: &mut DVector<f64>,
    ) {
        Self::block_jacobian(block, x, scratch);
        let (block_jtj, block_jtr) = scratch.products(block);
        let k = block.parameters.len();
        for a in 0..k {
            let pa = block.parameters[a];
            let a_global = pa < g;
            if a_global {
                b_global[pa] += block_jtr[a];
            } else {
                b_group[pa - offset] += block_jtr[a];
            }
            for b in 0..k {
                let pb = block.parameters[b];
                let s = block_jtj[(a, b)];
                match (a_global, pb < g) {
                    (true, true) => u[(pa, pb)] += s,
                    (true, false) => w[(pa, pb - offset)] += s,
                    (false, false) => v[(pa - offset, pb - offset)] += s,
                    (false, true) => {}
                }
            }
        }
    }
}

/// Which parameters are global and which form groups, for [`LeastSquaresProblem::solve_grouped`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GroupLayout {
    /// Parameters `0..global` are shared by all groups.
    pub global: usize,
    /// Disjoint ranges of parameters, each read only by its own blocks (and the globals).
    pub groups: Vec<std::ops::Range<usize>>,
}

#[derive(Default)]
struct Scratch {
    local: Vec<f64>,
    residuals: Vec<f64>,
    plus: Vec<f64>,
    minus: Vec<f64>,
    jacobian: Vec<f64>,
}

impl Scratch {
    /// JᵀJ and Jᵀr of the block whose Jacobian and residuals were just computed, row by row
    /// over each row's non-zero entries: a body's joint depends on the parameters of its
    /// own chain only, so most of a row is zero (measured: the dense product was most of
    /// the bundle adjustment's linearization). Rows that are all zero (an inactive penalty,
    /// an unmarked joint's reprojection) add nothing.
    fn products(&self, block: &ResidualBlock<'_>) -> (DMatrix<f64>, DVector<f64>) {
        let m = block.residual_count;
        let k = block.parameters.len();
        let mut jtj = DMatrix::zeros(k, k);
        let mut jtr = DVector::zeros(k);
        let mut entries: Vec<(usize, f64)> = Vec::with_capacity(k);
        for i in 0..m {
            entries.clear();
            entries.extend(
                self.jacobian[i * k..(i + 1) * k]
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| **v != 0.0)
                    .map(|(a, v)| (a, *v)),
            );
            let r = self.residuals[i];
            // Column a of the column-major JᵀJ, rows b ≥ a (the entries are in index order).
            let columns = jtj.as_mut_slice();
            for (n, &(a, va)) in entries.iter().enumerate() {
                jtr[a] += va * r;
                let column = &mut columns[a * k..(a + 1) * k];
                for &(b, vb) in &entries[n..] {
                    column[b] += va * vb;
                }
            }
        }
        // The lower triangle was filled; JᵀJ is symmetric.
        for a in 0..k {
            for b in a + 1..k {
                jtj[(a, b)] = jtj[(b, a)];
            }
        }
        (jtj, jtr)
    }
}

/// Normal equations at a point: what one Levenberg–Marquardt step needs.
trait NormalSystem {
    /// The largest |Jᵀr|.
    fn gradient_max(&self) -> f64;
    /// The step for damping `lambda` (Marquardt's diagonal scaling), if the system solves.
    fn damped_step(&self, lambda: f64) -> Option<Vec<f64>>;
    /// 2·δᵀ(−Jᵀr) − δᵀ·JᵀJ·δ: the decrease of the cost that the linear model predicts.
    fn predicted_decrease(&self, step: &[f64]) -> f64;
}

/// Dense JᵀJ and Jᵀr.
struct DenseSystem {
    jtj: DMatrix<f64>,
    jtr: DVector<f64>,
}

impl NormalSystem for DenseSystem {
    fn gradient_max(&self) -> f64 {
        self.jtr.amax()
    }

    fn damped_step(&self, lambda: f64) -> Option<Vec<f64>> {
        let mut damped = self.jtj.clone();
        for i in 0..damped.nrows() {
            damped[(i, i)] += lambda * self.jtj[(i, i)].max(1e-12);
        }
        let step = damped.cholesky()?.solve(&(-&self.jtr));
        Some(step.iter().copied().collect())
    }

    fn predicted_decrease(&self, step: &[f64]) -> f64 {
        let step = DVector::from_column_slice(step);
        2.0 * step.dot(&(-&self.jtr)) - step.dot(&(&self.jtj * &step))
    }
}

/// The normal equations [U W; Wᵀ V] of a grouped problem and the gradient b = Jᵀr.
struct GroupedSystem {
    global: usize,
    ranges: Vec<std::ops::Range<usize>>,
    u: DMatrix<f64>,
    v: Vec<DMatrix<f64>>,
    w: Vec<DMatrix<f64>>,
    b_global: DVector<f64>,
    b_groups: Vec<DVector<f64>>,
}

impl NormalSystem for GroupedSystem {
    fn gradient_max(&self) -> f64 {
        self.b_groups
            .iter()
            .map(|b| b.amax())
            .fold(self.b_global.amax(), f64::max)
    }

    /// The Levenberg–Marquardt step for damping `lambda`, by the Schur complement.
    fn damped_step(&self, lambda: f64) -> Option<Vec<f64>> {
        let g = self.global;
        let damp = |m: &DMatrix<f64>| {
            let mut d = m.clone();
            for i in 0..d.nrows() {
                d[(i, i)] += lambda * m[(i, i)].max(1e-12);
            }
            d
        };
        // Each group eliminated on its own (the groups shared among the cores): its
        // Cholesky factor, and its terms of the Schur complement and of its right side,
        // summed after in group order (the same result on any number of cores).
        let parts = map_on_cores(self.v.len(), |i| {
            let (v, w, b) = (&self.v[i], &self.w[i], &self.b_groups[i]);
            let cholesky = damp(v).cholesky()?;
            // Y = W·V⁻¹ (g × n): solve V·Yᵀ = Wᵀ.
            let y_t = cholesky.solve(&w.transpose());
            let schur_term = y_t.transpose() * w.transpose();
            let rhs_term = y_t.transpose() * b;
            Some((cholesky, schur_term, rhs_term))
        });
        let mut schur = damp(&self.u);
        let mut rhs = -&self.b_global;
        let mut inverses = Vec::with_capacity(self.v.len());
        for part in parts {
            let (factor, schur_term, rhs_term) = part?;
            schur -= schur_term;
            rhs += rhs_term;
            inverses.push(factor);
        }
        let delta_global = if g > 0 {
            schur.cholesky()?.solve(&rhs)
        } else {
            DVector::zeros(0)
        };
        let mut step = vec![0.0; g + self.ranges.iter().map(|r| r.len()).sum::<usize>()];
        let total = self.ranges.iter().map(|r| r.end).max().unwrap_or(g).max(g);
        step.resize(total, 0.0);
        step[..g].copy_from_slice(delta_global.as_slice());
        for (i, range) in self.ranges.iter().enumerate() {
            let local_rhs = -&self.b_groups[i] - self.w[i].transpose() * &delta_global;
            let delta = inverses[i].solve(&local_rhs);
            step[range.clone()].copy_from_slice(delta.as_slice());
        }
        step.iter().all(|v| v.is_finite()).then_some(step)
    }

    /// 2·δᵀ(−b) − δᵀ·JᵀJ·δ: the decrease of the cost that the linear model predicts.
    fn predicted_decrease(&self, step: &[f64]) -> f64 {
        let g = self.global;
        let dg = DVector::from_column_slice(&step[..g]);
        let mut quadratic = dg.dot(&(&self.u * &dg));
        let mut linear = -dg.dot(&self.b_global);
        for (i, range) in self.ranges.iter().enumerate() {
            let dl = DVector::from_column_slice(&step[range.clone()]);
            quadratic += 2.0 * dg.dot(&(&self.w[i] * &dl)) + dl.dot(&(&self.v[i] * &dl));
            linear -= dl.dot(&self.b_groups[i]);
        }
        2.0 * linear - quadratic
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hinge_block_is_skipped_while_inactive_and_weighs_once_active() {
        // (x − 3)² + max(0, x − 1)²: the minimum is x = 2, past the hinge's edge.
        let mut problem = LeastSquaresProblem::new(1);
        problem.add_block(vec![0], 1, |p, r| r[0] = p[0] - 3.0);
        problem.add_hinge_block(vec![0], 1, |p, r| r[0] = (p[0] - 1.0).max(0.0));
        let mut x = [0.0];
        problem.solve(&mut x, &SolverOptions::default());
        assert!((x[0] - 2.0).abs() < 1e-9, "{}", x[0]);
        // Inactive at the start: no derivative from the hinge.
        let mut jtj = DMatrix::zeros(1, 1);
        let mut jtr = DVector::zeros(1);
        problem.normal_equations(&[0.5], &mut jtj, &mut jtr);
        assert!((jtj[(0, 0)] - 1.0).abs() < 1e-9);
    }

    #[test]
    fn fits_the_rosenbrock_valley() {
        let mut problem = LeastSquaresProblem::new(2);
        problem.add_block(vec![0, 1], 2, |p, r| {
            r[0] = 10.0 * (p[1] - p[0] * p[0]);
            r[1] = 1.0 - p[0];
        });
        let mut x = [-1.2, 1.0];
        let report = problem.solve(&mut x, &SolverOptions::default());
        assert!(
            (x[0] - 1.0).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6,
            "{x:?} {report:?}"
        );
        assert!(report.final_cost < 1e-12);
    }

    #[test]
    fn grouped_solve_matches_the_dense_one() {
        // Two lines y = a + b_i·t sharing the intercept a (global) with own slopes (groups).
        let data = [
            [(0.0, 1.0), (1.0, 3.1), (2.0, 4.9)],
            [(0.0, 0.8), (1.0, -0.1), (2.0, -1.2)],
        ];
        let mut problem = LeastSquaresProblem::new(3);
        for (i, line) in data.iter().enumerate() {
            for &(t, y) in line {
                problem.add_block(vec![0, 1 + i], 1, move |p, r| r[0] = p[0] + p[1] * t - y);
            }
        }
        problem.add_block(vec![1], 1, |p, r| r[0] = 0.1 * (p[0] - 2.0));
        let mut dense = [0.0; 3];
        problem.solve(&mut dense, &SolverOptions::default());
        let mut grouped = [0.0; 3];
        let layout = GroupLayout {
            global: 1,
            groups: vec![1..2, 2..3],
        };
        problem.solve_grouped(&mut grouped, &layout, &SolverOptions::default());
        for (a, b) in dense.iter().zip(&grouped) {
            assert!((a - b).abs() < 1e-8, "{dense:?} vs {grouped:?}");
        }
    }

    #[test]
    fn shared_parameters_across_blocks_fit_a_line() {
        let data = [(0.0, 1.0), (1.0, 3.1), (2.0, 4.9), (3.0, 7.0)];
        let mut problem = LeastSquaresProblem::new(2);
        for (t, y) in data {
            problem.add_block(vec![0, 1], 1, move |p, r| r[0] = p[0] + p[1] * t - y);
        }
        let mut x = [0.0, 0.0];
        problem.solve(&mut x, &SolverOptions::default());
        assert!(
            (x[1] - 1.98).abs() < 1e-9 && (x[0] - 1.03).abs() < 1e-9,
            "{x:?}"
        );
    }
}
