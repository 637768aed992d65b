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
    /// One update on the transition `x_k → x_{k+1}` with reward `r_{k+1}`, given the critic
    /// fired at both states. Returns the TD error `δ_k = r_{k+1} + γ W(x_{k+1}) - W(x_k)`
    /// (eq. (4)), computed with the parameters before the update. `trace` has the critic's
    /// feature length.
    pub fn update(
        &self,
        critic: &mut RuleBase,
        trace: &mut [f64],
        now: &Firing,
        next: &Firing,
        reward: f64,
    ) -> f64 {
        let mut value = [0.0];
        critic.output(now, &mut value);
        let value_now = value[0];
        critic.output(next, &mut value);
        let delta = reward + self.discount * value[0] - value_now;
        let decay = self.trace_decay * self.discount;
        let step = self.learning_rate * delta;
        match self.order {
            TraceOrder::Accumulating => {
                trace.iter_mut().for_each(|z| *z *= decay);
                critic.add_features(now, 1.0, trace);
                add_scaled(critic.params_mut(), step, trace);
            }
            TraceOrder::Literal => {
                add_scaled(critic.params_mut(), step, trace);
                trace.iter_mut().for_each(|z| *z *= decay);
                critic.add_features(now, 1.0, trace);
            }
        }
        delta
    }
}

fn add_scaled(target: &mut [f64], scale: f64, source: &[f64]) {
    for (t, s) in target.iter_mut().zip(source) {
        *t += scale * s;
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
            td.update(&mut critic, &mut trace, &now, &next, reward);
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
