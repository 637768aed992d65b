//! TD(λ) with eligibility traces for one linear-in-parameters critic, eqs. (4)–(6).

use fuzzy_sets::{Firing, RuleBase};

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
