//! TD(λ) with eligibility traces for one linear-in-parameters critic, eqs. (4)–(6).

use fuzzy_sets::{Firing, PairFiring, RuleBase};

use crate::TraceOrder;

/// The TD(λ) rule of eqs. (4)–(6) for a critic whose value is linear in its parameters, so that
/// `∇θW(x)` is the rule base's feature vector at `x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TdLambda {
    /// Step size `α_c`.
    pub learning_rate: f64,
    /// Discount `γ`.
    pub discount: f64,
    /// Trace decay `λ`.
    pub trace_decay: f64,
    /// When the current gradient enters the trace.
    pub order: TraceOrder,
}

impl TdLambda {
    /// One update on the transition `x_k → x_{k+1}` with reward `r_{k+1}`: `now` is the critic
    /// fired at `x_k`, `value_next` is `W(x_{k+1})` with the current parameters. Returns the TD
    /// error `δ_k = r_{k+1} + γ W(x_{k+1}) - W(x_k)` (eq. (4)), computed with the parameters
    /// before the update. The critic has one output, so its features are `∇θW` and `trace` has
    /// its parameters' length.
    pub fn update(
        &self,
        critic: &mut RuleBase,
        trace: &mut [f64],
        now: &Firing,
        value_next: f64,
        reward: f64,
    ) -> f64 {
        debug_assert_eq!(critic.n_outputs(), 1);
        debug_assert_eq!(trace.len(), critic.n_params());
        let mut value_now = [0.0];
        critic.output(now, &mut value_now);
        let delta = reward + self.discount * value_next - value_now[0];
        let decay = self.trace_decay * self.discount;
        let step = self.learning_rate * delta;
        match self.order {
            TraceOrder::Accumulating => {
                // ζ_k = λγ ζ_{k-1} + ∇θW(x_k) and θ += α δ ζ_k, as one dense pass over
                // λγ ζ_{k-1} and one sparse pass over the rules active at x_k.
                for (theta, z) in critic.params_mut().iter_mut().zip(trace.iter_mut()) {
                    *z *= decay;
                    *theta += step * *z;
                }
                critic.add_gradient_to_trace_and_params(now, trace, step);
            }
            TraceOrder::Literal => {
                for (theta, z) in critic.params_mut().iter_mut().zip(trace.iter_mut()) {
                    *theta += step * *z;
                    *z *= decay;
                }
                critic.add_features(now, 1.0, trace);
            }
        }
        delta
    }
}

/// One transition `x_k → x_{k+1}` of a two-antecedent critic, for [`TdLambda::update_pair`].
#[derive(Debug, Clone, Copy)]
pub struct PairTransition<'a> {
    /// The critic fired at `x_k`.
    pub now: &'a PairFiring,
    /// `W(x_k)` with the current parameters (the last update's [`PairUpdate::value_next`], or
    /// `critic.pair_output(now)`).
    pub value_now: f64,
    /// The critic fired at `x_{k+1}`.
    pub next: &'a PairFiring,
    /// `W(x_{k+1})` with the current parameters.
    pub value_next: f64,
    /// `r_{k+1}`.
    pub reward: f64,
}

/// What [`TdLambda::update_pair`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairUpdate {
    /// The TD error `δ_k`, from the parameters before the update.
    pub delta: f64,
    /// `W(x_{k+1})` with the updated parameters: the next transition's `value_now`.
    pub value_next: f64,
}

impl TdLambda {
    /// [`TdLambda::update`] for a critic of two antecedents fired by [`RuleBase::fire_pair`],
    /// in one pass over the parameter rows: each row's trace and parameters are updated with
    /// the features `μ_a ν_b r_k` of `x_k` (zero outside the kept terms), and, while the row is
    /// at hand, its contribution to `W(x_{k+1})` under the new parameters is added up. A row
    /// with `μ_a = 0` at both states whose trace is all zero (every row, after the traces are
    /// cleared, until a kept term first reaches it) is skipped: the update would leave it as
    /// it is.
    pub fn update_pair(
        &self,
        critic: &mut RuleBase,
        trace: &mut [f64],
        transition: PairTransition<'_>,
    ) -> PairUpdate {
        assert_eq!(trace.len(), critic.n_params(), "trace length");
        let PairTransition {
            now,
            value_now,
            next,
            value_next,
            reward,
        } = transition;
        let delta = reward + self.discount * value_next - value_now;
        let pass = RowPass {
            order: self.order,
            decay: self.trace_decay * self.discount,
            step: self.learning_rate * delta,
            now,
            next,
        };
        let value_next = pass.run_dispatched(critic.params_mut(), trace, wide_vectors());
        PairUpdate { delta, value_next }
    }
}

/// Whether the row passes may use 256-bit vectors (AVX2, detected at run time and cached by
/// std). The element-wise arithmetic and the order of every sum are fixed by the source, and
/// no multiply-add is fused, so both paths give the same bits.
fn wide_vectors() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The row loop of [`TdLambda::update_pair`].
struct RowPass<'a> {
    order: TraceOrder,
    decay: f64,
    step: f64,
    now: &'a PairFiring,
    next: &'a PairFiring,
}

impl RowPass<'_> {
    /// [`RowPass::run`], compiled for AVX2 when `wide` (which the caller has detected). The
    /// workspace's one use of `unsafe`: calling a function compiled for a CPU feature.
    #[allow(unsafe_code)]
    fn run_dispatched(&self, params: &mut [f64], trace: &mut [f64], wide: bool) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if wide {
            // SAFETY: `wide` comes from `wide_vectors`, which detected AVX2 on this CPU.
            return unsafe { self.run_avx2(params, trace) };
        }
        let _ = wide;
        self.run(params, trace)
    }

    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(unsafe_code)]
    unsafe fn run_avx2(&self, params: &mut [f64], trace: &mut [f64]) -> f64 {
        self.run(params, trace)
    }

    /// Updates every row and returns `W(x_{k+1})` under the new parameters.
    #[inline(always)]
    fn run(&self, params: &mut [f64], trace: &mut [f64]) -> f64 {
        let (now, next) = (self.now, self.next);
        let features = now.row_features();
        let row_len = features.len();
        let rows = params
            .chunks_exact_mut(row_len)
            .zip(trace.chunks_exact_mut(row_len));
        let mut updated_next = 0.0;
        for (((theta, z), &mu), &mu_next) in rows.zip(now.degrees(0)).zip(next.degrees(0)) {
            if mu == 0.0 && mu_next == 0.0 && all_zero(z) {
                continue;
            }
            match self.order {
                TraceOrder::Accumulating => {
                    accumulate_row(theta, z, features, mu, self.decay, self.step)
                }
                TraceOrder::Literal => literal_row(theta, z, features, mu, self.decay, self.step),
            }
            if mu_next != 0.0 {
                updated_next += mu_next * next.row_value(theta);
            }
        }
        updated_next
    }
}

/// Whether every entry is `±0` (an OR of the bits without the sign, which vectorises).
#[inline(always)]
fn all_zero(values: &[f64]) -> bool {
    values.iter().fold(0u64, |acc, v| acc | (v.to_bits() << 1)) == 0
}

/// `ζ ← decay ζ + μ f, θ ← θ + step ζ` over one row (contiguous, so the loop vectorises).
#[inline(always)]
fn accumulate_row(
    theta: &mut [f64],
    z: &mut [f64],
    features: &[f64],
    mu: f64,
    decay: f64,
    step: f64,
) {
    let n = theta.len();
    let (z, features) = (&mut z[..n], &features[..n]);
    for i in 0..n {
        z[i] = decay * z[i] + mu * features[i];
        theta[i] += step * z[i];
    }
}

/// `θ ← θ + step ζ, ζ ← decay ζ + μ f` over one row.
#[inline(always)]
fn literal_row(theta: &mut [f64], z: &mut [f64], features: &[f64], mu: f64, decay: f64, step: f64) {
    let n = theta.len();
    let (z, features) = (&mut z[..n], &features[..n]);
    for i in 0..n {
        theta[i] += step * z[i];
        z[i] = decay * z[i] + mu * features[i];
    }
}

#[cfg(test)]
mod tests {
    use fuzzy_sets::{Antecedent, Consequent, Partition};

    use super::*;

    /// A deterministic cycle of `n` states, reward 1 on entering state 0; one-hot features from a
    /// Ruspini triangular partition evaluated at the integer states. The value is known in closed
    /// form: from state `s` the first reward comes after `d = (n - s) mod n` (or `n`) steps, then
    /// every `n` steps: `V(s) = γ^{d-1} / (1 - γ^n)`.
    fn run_cycle(order: TraceOrder) -> Vec<(f64, f64)> {
        let n = 5;
        let partition = Partition::triangular_equidistant(0.0, (n - 1) as f64, n).unwrap();
        let mut critic = RuleBase::new(
            1,
            vec![Antecedent {
                input: 0,
                partition,
            }],
            Consequent::Singleton,
            1,
        )
        .unwrap();
        let td = TdLambda {
            learning_rate: 0.1,
            discount: 0.9,
            trace_decay: 0.7,
            order,
        };
        let mut trace = vec![0.0; critic.n_features()];
        let (mut now, mut next) = (critic.new_firing(), critic.new_firing());
        let mut s = 0usize;
        critic.fire(&[s as f64], &mut now);
        for _ in 0..20_000 {
            let s_next = (s + 1) % n;
            critic.fire(&[s_next as f64], &mut next);
            let reward = if s_next == 0 { 1.0 } else { 0.0 };
            let mut value_next = [0.0];
            critic.output(&next, &mut value_next);
            td.update(&mut critic, &mut trace, &now, value_next[0], reward);
            std::mem::swap(&mut now, &mut next);
            s = s_next;
        }
        (0..n)
            .map(|s| {
                let d = if s == 0 { n } else { n - s };
                let exact = td.discount.powi(d as i32 - 1) / (1.0 - td.discount.powi(n as i32));
                (critic.params()[s], exact)
            })
            .collect()
    }

    /// The pair pass against the grid update on a 9 × 11 critic with a TS regressor: the same
    /// TD errors, parameters and traces up to summation order, over a run of transitions,
    /// pruned and exact, in both trace orders.
    #[test]
    fn pair_update_matches_the_grid_update() {
        use fuzzy_sets::Regressor;
        let pi = std::f64::consts::PI;
        let antecedents = vec![
            Antecedent {
                input: 0,
                partition: Partition::gaussian_equidistant(-pi, pi, 9, 0.1).unwrap(),
            },
            Antecedent {
                input: 1,
                partition: Partition::gaussian_equidistant(-8.0 * pi, 8.0 * pi, 11, 10.0).unwrap(),
            },
        ];
        let consequent = Consequent::TakagiSugeno {
            regressors: vec![
                Regressor {
                    input: 0,
                    scale: 1.0 / pi,
                },
                Regressor {
                    input: 1,
                    scale: 1.0 / (8.0 * pi),
                },
            ],
        };
        for order in [TraceOrder::Accumulating, TraceOrder::Literal] {
            for tolerance in [0.0, 1e-10] {
                let mut grid =
                    RuleBase::new(2, antecedents.clone(), consequent.clone(), 1).unwrap();
                for (k, p) in grid.params_mut().iter_mut().enumerate() {
                    *p = (0.37 * k as f64).sin();
                }
                let mut pair = grid.clone();
                let td = TdLambda {
                    learning_rate: 0.08,
                    discount: 0.97,
                    trace_decay: 0.65,
                    order,
                };
                let (mut trace_grid, mut trace_pair) =
                    (vec![0.0; grid.n_params()], vec![0.0; grid.n_params()]);
                let (mut now_grid, mut next_grid) = (grid.new_firing(), grid.new_firing());
                let (mut now_pair, mut next_pair) = (
                    pair.new_pair_firing().unwrap(),
                    pair.new_pair_firing().unwrap(),
                );
                let state =
                    |k: usize| [2.5 * (0.11 * k as f64).cos(), 9.0 * (0.07 * k as f64).sin()];
                grid.fire_pruned(&state(0), tolerance, &mut now_grid);
                pair.fire_pair(&state(0), tolerance, &mut now_pair);
                for k in 1..200 {
                    let x = state(k);
                    let reward = -x[0].abs();
                    grid.fire_pruned(&x, tolerance, &mut next_grid);
                    let mut value_grid = [0.0];
                    grid.output(&next_grid, &mut value_grid);
                    pair.fire_pair(&x, tolerance, &mut next_pair);
                    let value_pair = pair.pair_output(&next_pair);
                    let d_grid =
                        td.update(&mut grid, &mut trace_grid, &now_grid, value_grid[0], reward);
                    let transition = PairTransition {
                        now: &now_pair,
                        value_now: pair.pair_output(&now_pair),
                        next: &next_pair,
                        value_next: value_pair,
                        reward,
                    };
                    let update = td.update_pair(&mut pair, &mut trace_pair, transition);
                    let d_pair = update.delta;
                    assert!(
                        (d_grid - d_pair).abs() < 1e-10,
                        "step {k}: {d_grid} vs {d_pair}"
                    );
                    let updated = pair.pair_output(&next_pair);
                    assert!(
                        (update.value_next - updated).abs() <= 1e-12 * (1.0 + updated.abs()),
                        "step {k}: fused {} vs {updated}",
                        update.value_next
                    );
                    std::mem::swap(&mut now_grid, &mut next_grid);
                    std::mem::swap(&mut now_pair, &mut next_pair);
                }
                let worst = |a: &[f64], b: &[f64]| {
                    a.iter()
                        .zip(b)
                        .map(|(x, y)| (x - y).abs())
                        .fold(0.0, f64::max)
                };
                assert!(
                    worst(grid.params(), pair.params()) < 1e-10,
                    "{order:?} {tolerance}"
                );
                assert!(
                    worst(&trace_grid, &trace_pair) < 1e-12,
                    "{order:?} {tolerance}"
                );
            }
        }
    }

    /// The AVX2 and the baseline row passes give the same bits (on a CPU without AVX2 both
    /// runs take the baseline path and the test compares it with itself).
    #[test]
    fn wide_and_baseline_row_passes_agree_bit_for_bit() {
        let pi = std::f64::consts::PI;
        let antecedents = vec![
            Antecedent {
                input: 0,
                partition: Partition::gaussian_equidistant(-pi, pi, 9, 0.1).unwrap(),
            },
            Antecedent {
                input: 1,
                partition: Partition::gaussian_equidistant(-8.0 * pi, 8.0 * pi, 11, 10.0).unwrap(),
            },
        ];
        let consequent = Consequent::TakagiSugeno {
            regressors: vec![fuzzy_sets::Regressor::raw(0), fuzzy_sets::Regressor::raw(1)],
        };
        let mut critic = RuleBase::new(2, antecedents, consequent, 1).unwrap();
        for (k, p) in critic.params_mut().iter_mut().enumerate() {
            *p = (0.61 * k as f64).cos();
        }
        let (mut now, mut next) = (
            critic.new_pair_firing().unwrap(),
            critic.new_pair_firing().unwrap(),
        );
        for order in [TraceOrder::Accumulating, TraceOrder::Literal] {
            let mut results = Vec::new();
            for wide in [false, wide_vectors()] {
                let mut params = critic.params().to_vec();
                let mut trace: Vec<f64> = (0..params.len()).map(|k| (k % 7) as f64 * 0.1).collect();
                let mut values = Vec::new();
                for k in 0..50 {
                    let x = |k: usize| [2.0 * (0.3 * k as f64).sin(), 7.0 * (0.2 * k as f64).cos()];
                    critic.fire_pair(&x(k), 1e-10, &mut now);
                    critic.fire_pair(&x(k + 1), 1e-10, &mut next);
                    let pass = RowPass {
                        order,
                        decay: 0.63,
                        step: 0.01 * (k as f64 - 20.0),
                        now: &now,
                        next: &next,
                    };
                    values.push(pass.run_dispatched(&mut params, &mut trace, wide).to_bits());
                }
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                results.push((values, bits(&params), bits(&trace)));
            }
            assert_eq!(results[0], results[1], "{order:?}");
        }
    }

    #[test]
    fn accumulating_trace_converges_to_the_closed_form_value() {
        for (learned, exact) in run_cycle(TraceOrder::Accumulating) {
            assert!(
                (learned - exact).abs() < 1e-6,
                "learned {learned}, exact {exact}"
            );
        }
    }

    #[test]
    fn literal_trace_order_diverges_on_the_cycle() {
        // Measured, not assumed: the literal order of Algorithm 1 credits δ_k only to the states
        // before x_k, and on this cycle (α = 0.1, γ = 0.9, λ = 0.7) the iteration is not a
        // contraction: the parameters blow up, where the accumulating trace converges.
        let worst = run_cycle(TraceOrder::Literal)
            .iter()
            .map(|(learned, exact)| (learned - exact).abs())
            .fold(0.0, f64::max);
        assert!(
            worst.is_nan() || worst >= 1e3,
            "literal order unexpectedly stayed within {worst} of the value"
        );
    }
}
