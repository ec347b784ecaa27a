//! A small Levenberg–Marquardt solver for problems made of residual blocks (in the manner of
//! Ceres): each block reads a few parameters and writes a few residuals, its Jacobian is taken
//! by central differences, and the normal equations `(JᵀJ + λ·D) δ = −Jᵀr` are accumulated
//! block by block (Marquardt 1963, with Nielsen's damping update). Used by the camera
//! calibration and, later, the body fit.

use nalgebra::{DMatrix, DVector};

type Evaluate<'a> = Box<dyn Fn(&[f64], &mut [f64]) + 'a>;

/// One group of residuals and the parameters it depends on.
struct ResidualBlock<'a> {
    parameters: Vec<usize>,
    residual_count: usize,
    evaluate: Evaluate<'a>,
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
        evaluate: impl Fn(&[f64], &mut [f64]) + 'a,
    ) {
        debug_assert!(parameters.iter().all(|&p| p < self.parameter_count));
        self.blocks.push(ResidualBlock {
            parameters,
            residual_count,
            evaluate: Box::new(evaluate),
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

    /// Minimizes the cost from `x`, in place.
    pub fn solve(&self, x: &mut [f64], options: &SolverOptions) -> SolverReport {
        let n = self.parameter_count;
        let initial_cost = self.cost(x);
        let mut cost = initial_cost;
        let mut lambda = 1e-3;
        let mut nu = 2.0;
        let mut iterations = 0;
        if !cost.is_finite() || n == 0 {
            return SolverReport {
                iterations,
                initial_cost,
                final_cost: cost,
            };
        }
        let mut jtj = DMatrix::<f64>::zeros(n, n);
        let mut jtr = DVector::<f64>::zeros(n);
        let mut candidate = x.to_vec();
        while iterations < options.max_iterations {
            iterations += 1;
            self.normal_equations(x, &mut jtj, &mut jtr);
            if jtr.amax() < 1e-300 {
                break;
            }
            let mut improved = false;
            for _attempt in 0..30 {
                let mut damped = jtj.clone();
                for i in 0..n {
                    let d = jtj[(i, i)].max(1e-12);
                    damped[(i, i)] += lambda * d;
                }
                let Some(cholesky) = damped.cholesky() else {
                    lambda *= nu;
                    nu *= 2.0;
                    continue;
                };
                let step = cholesky.solve(&(-&jtr));
                for i in 0..n {
                    candidate[i] = x[i] + step[i];
                }
                let new_cost = self.cost(&candidate);
                // Predicted decrease of the linear model, for the gain ratio.
                let predicted = step.dot(&(-&jtr)) * 2.0 - step.dot(&(&jtj * &step));
                let gain = if predicted > 0.0 {
                    (cost - new_cost) / predicted
                } else {
                    -1.0
                };
                if new_cost < cost && gain > 0.0 {
                    let step_norm = step.norm();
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
                        return SolverReport {
                            iterations,
                            initial_cost,
                            final_cost: cost,
                        };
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
        SolverReport {
            iterations,
            initial_cost,
            final_cost: cost,
        }
    }

    /// JᵀJ and Jᵀr at `x`, by central differences block by block.
    fn normal_equations(&self, x: &[f64], jtj: &mut DMatrix<f64>, jtr: &mut DVector<f64>) {
        jtj.fill(0.0);
        jtr.fill(0.0);
        let mut local = Vec::new();
        let mut residuals = Vec::new();
        let mut plus = Vec::new();
        let mut minus = Vec::new();
        let mut jacobian = Vec::new();
        for block in &self.blocks {
            let m = block.residual_count;
            let k = block.parameters.len();
            local.clear();
            local.extend(block.parameters.iter().map(|&p| x[p]));
            residuals.clear();
            residuals.resize(m, 0.0);
            (block.evaluate)(&local, &mut residuals);
            jacobian.clear();
            jacobian.resize(m * k, 0.0);
            plus.resize(m, 0.0);
            minus.resize(m, 0.0);
            for j in 0..k {
                let original = local[j];
                let h = 1e-6 * original.abs().max(1.0);
                local[j] = original + h;
                (block.evaluate)(&local, &mut plus);
                local[j] = original - h;
                (block.evaluate)(&local, &mut minus);
                local[j] = original;
                for i in 0..m {
                    jacobian[i * k + j] = (plus[i] - minus[i]) / (2.0 * h);
                }
            }
            for a in 0..k {
                let pa = block.parameters[a];
                let mut g = 0.0;
                for i in 0..m {
                    g += jacobian[i * k + a] * residuals[i];
                }
                jtr[pa] += g;
                for b in 0..k {
                    let pb = block.parameters[b];
                    let mut s = 0.0;
                    for i in 0..m {
                        s += jacobian[i * k + a] * jacobian[i * k + b];
                    }
                    jtj[(pa, pb)] += s;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
