//! TD(λ) with eligibility traces for one linear-in-parameters critic, eqs. (4)–(6).

use std::ops::Range;

use fuzzy_sets::{Firing, PairFiring, RuleBase};

use crate::pair_wide::Features;

use crate::{LearnerConfig, LearnerError, TraceOrder};

/// The TD(λ) rule of eqs. (4)–(6) for a critic whose value is linear in its parameters, so that
/// `∇θW(x)` is the rule base's feature vector at `x`. Made by [`TdLambda::new`], which checks
/// the ranges (as [`LearnerConfig::validate`] does for the learner's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TdLambda {
    learning_rate: f64,
    discount: f64,
    trace_decay: f64,
    order: TraceOrder,
}

impl TdLambda {
    /// Step size `α_c` (positive, finite), discount `γ` in [0, 1), trace decay `λ` in [0, 1];
    /// [`LearnerError::InvalidConfig`] names the value out of its range.
    pub fn new(
        learning_rate: f64,
        discount: f64,
        trace_decay: f64,
        order: TraceOrder,
    ) -> Result<Self, LearnerError> {
        crate::config::positive("learning_rate", learning_rate)?;
        crate::config::in_range("discount", discount, 0.0, 1.0, false)?;
        crate::config::in_range("trace_decay", trace_decay, 0.0, 1.0, true)?;
        Ok(Self {
            learning_rate,
            discount,
            trace_decay,
            order,
        })
    }

    /// The learner's critic rule, from its validated configuration.
    pub(crate) fn of_critics(config: &LearnerConfig) -> Self {
        Self {
            learning_rate: config.critic.learning_rate,
            discount: config.discount,
            trace_decay: config.trace_decay,
            order: config.trace_order,
        }
    }

    /// Step size `α_c`.
    pub fn learning_rate(&self) -> f64 {
        self.learning_rate
    }

    /// Discount `γ`.
    pub fn discount(&self) -> f64 {
        self.discount
    }

    /// Trace decay `λ`.
    pub fn trace_decay(&self) -> f64 {
        self.trace_decay
    }

    /// When the current gradient enters the trace.
    pub fn order(&self) -> TraceOrder {
        self.order
    }
}

impl TdLambda {
    /// One update on the transition `x_k → x_{k+1}` with reward `r_{k+1}`: `now` is the critic
    /// fired at `x_k`, `value_next` is `W(x_{k+1})` with the current parameters. Returns the TD
    /// error `δ_k = r_{k+1} + γ W(x_{k+1}) - W(x_k)` (eq. (4)), computed with the parameters
    /// before the update. The critic has one output, so its features are `∇θW` and `trace` has
    /// its parameters' length.
    ///
    /// **Panics** if the critic has more than one output or `trace` is not of its parameters'
    /// length (programming errors, as for the buffers of `fuzzy-sets`).
    pub fn update(
        &self,
        critic: &mut RuleBase,
        trace: &mut [f64],
        now: &Firing,
        value_next: f64,
        reward: f64,
    ) -> f64 {
        assert_eq!(critic.n_outputs(), 1, "a critic has one output");
        assert_eq!(
            trace.len(),
            critic.n_params(),
            "trace of another critic (length {}, the critic has {} parameters)",
            trace.len(),
            critic.n_params()
        );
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
    /// as one dense pass over the parameters: the trace and the parameters are updated with
    /// the features of `x_k` ([`PairFiring::features`], zero outside the kept terms), and,
    /// while each parameter is at hand, `W(x_{k+1})` under the new parameters is summed from
    /// the features of `x_{k+1}`.
    pub fn update_pair(
        &self,
        critic: &mut RuleBase,
        trace: &mut [f64],
        transition: PairTransition<'_>,
    ) -> PairUpdate {
        let PairTransition {
            now,
            value_now,
            next,
            value_next,
            reward,
        } = transition;
        let n = critic.n_params();
        assert_eq!(trace.len(), n, "trace length");
        assert!(
            now.features().len() == n && next.features().len() == n,
            "features of another critic, or a pair firing buffer without features"
        );
        let delta = reward + self.discount * value_next - value_now;
        let pass = DensePass {
            literal: self.order == TraceOrder::Literal,
            decay: self.trace_decay * self.discount,
            step: self.learning_rate * delta,
            features: now.features(),
            features_next: next.features(),
        };
        let value_next = pass.run_dispatched(critic.params_mut(), trace, wide_vectors());
        PairUpdate { delta, value_next }
    }
}

/// One transition of a critic whose features are held in factored form ([`Features`]), for
/// [`TdLambda::update_factored`].
#[derive(Debug, Clone)]
pub(crate) struct FactoredTransition<'a> {
    pub(crate) now: &'a Features,
    pub(crate) value_now: f64,
    pub(crate) next: &'a Features,
    pub(crate) value_next: f64,
    pub(crate) reward: f64,
    /// The rows outside which the trace is `+0.0` and `now`'s features are zero (for a trace
    /// cleared at a trial's start: the hull of the rows of every state since).
    pub(crate) live_rows: Range<usize>,
}

impl TdLambda {
    /// [`TdLambda::update_pair`] from factored features: the same TD error, parameters, trace
    /// and `W(x_{k+1})`, bit for bit (a test checks it), from a pass over the live rows of the
    /// trace only, with the features multiplied out as they are read. Two differences remain,
    /// both outside what a learner from [`crate::Learner::new`] meets: a parameter stored as
    /// `-0.0` outside the live rows keeps its sign where the dense pass may add `+0.0` to it,
    /// and an infinite parameter outside the next state's rows does not make `W(x_{k+1})` NaN
    /// (the learner reports it when a state reaches its row).
    #[inline(always)]
    pub(crate) fn update_factored(
        &self,
        critic: &mut RuleBase,
        trace: &mut [f64],
        transition: FactoredTransition<'_>,
        wide: Option<Wide>,
    ) -> PairUpdate {
        let n = critic.n_params();
        let width = transition.now.width();
        let (live, rows) = (&transition.live_rows, transition.now.rows());
        debug_assert!(
            rows.is_empty() || (live.start <= rows.start && rows.end <= live.end),
            "the live rows must hold the rows of the features of x_k"
        );
        assert!(
            trace.len() == n
                && transition
                    .live_rows
                    .end
                    .checked_mul(width)
                    .is_some_and(|end| end <= n)
                && transition.next.width() == width,
            "trace or features of another critic"
        );
        let delta =
            transition.reward + self.discount * transition.value_next - transition.value_now;
        let pass = RowPass {
            literal: self.order == TraceOrder::Literal,
            decay: self.trace_decay * self.discount,
            step: self.learning_rate * delta,
        };
        pass.run_dispatched(
            critic.params_mut(),
            trace,
            transition.now,
            transition.live_rows,
            wide,
        );
        let value_next = transition.next.dot(critic.params(), wide);
        PairUpdate { delta, value_next }
    }
}

/// The element update of [`DensePass`] row by row, with the row's features `μ_a f_c` formed as
/// they are read (`f` the row features), or `+0.0` where the row has none.
struct RowPass {
    literal: bool,
    decay: f64,
    step: f64,
}

impl RowPass {
    /// The rows `live_rows` of `theta` and `z`, with `now`'s features, with 256-bit vectors
    /// when `wide` is `Some`.
    #[inline(always)]
    #[allow(unsafe_code)]
    fn run_dispatched(
        &self,
        theta: &mut [f64],
        z: &mut [f64],
        now: &Features,
        live_rows: Range<usize>,
        wide: Option<Wide>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if wide.is_some() {
            // SAFETY: a `Wide` exists only where `wide_vectors` detected AVX2 on this CPU.
            unsafe {
                if self.literal {
                    self.run_avx2::<true>(theta, z, now, live_rows);
                } else {
                    self.run_avx2::<false>(theta, z, now, live_rows);
                }
            }
            return;
        }
        let _ = wide;
        let width = now.width();
        for a in live_rows {
            let row = a * width..(a + 1) * width;
            let (theta, z) = (&mut theta[row.clone()], &mut z[row]);
            match (self.literal, now.row_factor(a)) {
                (true, Some(mu)) => self.row::<true, true>(theta, z, mu, now.row_features()),
                (true, None) => self.row::<true, false>(theta, z, 0.0, &[]),
                (false, Some(mu)) => self.row::<false, true>(theta, z, mu, now.row_features()),
                (false, None) => self.row::<false, false>(theta, z, 0.0, &[]),
            }
        }
    }

    /// The entries of one row, one by one; without features (`FEATURES` false) each feature
    /// is `+0.0`, still added, as the dense pass adds it.
    #[inline(always)]
    fn row<const LITERAL: bool, const FEATURES: bool>(
        &self,
        theta: &mut [f64],
        z: &mut [f64],
        mu: f64,
        f: &[f64],
    ) {
        for c in 0..theta.len() {
            let feature = if FEATURES { mu * f[c] } else { 0.0 };
            entry::<LITERAL>(self.decay, self.step, &mut theta[c], &mut z[c], feature);
        }
    }

    /// [`RowPass::run_dispatched`] four entries at a time in 256-bit registers (element-wise,
    /// so the same bits), the last `width mod 4` of each row one by one.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(unsafe_code)]
    fn run_avx2<const LITERAL: bool>(
        &self,
        theta: &mut [f64],
        z: &mut [f64],
        now: &Features,
        live_rows: Range<usize>,
    ) {
        let width = now.width();
        let features = now.row_features();
        assert!(
            theta.len() == z.len()
                && live_rows
                    .end
                    .checked_mul(width)
                    .is_some_and(|end| end <= theta.len())
                && features.len() == width,
            "trace or features of another critic"
        );
        let (tp, zp) = (theta.as_mut_ptr(), z.as_mut_ptr());
        for a in live_rows {
            // SAFETY: `(a + 1) width ≤ live_rows.end · width ≤ theta.len() = z.len()`
            // (asserted, the product without overflow): the row's `width` entries lie inside
            // `theta` and `z`, which are distinct, and the row features hold `width` entries.
            unsafe {
                let (t, zz) = (tp.add(a * width), zp.add(a * width));
                match now.row_factor(a) {
                    Some(mu) => self.row_avx2::<LITERAL, true>(t, zz, width, mu, features.as_ptr()),
                    None => self.row_avx2::<LITERAL, false>(t, zz, width, 0.0, features.as_ptr()),
                }
            }
        }
    }

    /// One row of [`RowPass::run_avx2`]: `n` entries from `theta` and `z`, features `μ f_c`
    /// (`FEATURES`) or `+0.0`.
    ///
    /// # Safety
    /// `theta` and `z` point at `n` entries each, distinct, and `f` at `n` readable entries.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    #[allow(unsafe_code)]
    unsafe fn row_avx2<const LITERAL: bool, const FEATURES: bool>(
        &self,
        theta: *mut f64,
        z: *mut f64,
        n: usize,
        mu: f64,
        f: *const f64,
    ) {
        use std::arch::x86_64::{
            _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd,
            _mm256_storeu_pd,
        };
        let (decay, step, m) = (
            _mm256_set1_pd(self.decay),
            _mm256_set1_pd(self.step),
            _mm256_set1_pd(mu),
        );
        let full = n - n % 4;
        for i in (0..full).step_by(4) {
            // SAFETY: `i + 4 ≤ n`, inside the `n` entries the caller vouches for.
            unsafe {
                let feature = if FEATURES {
                    _mm256_mul_pd(m, _mm256_loadu_pd(f.add(i)))
                } else {
                    _mm256_setzero_pd()
                };
                let (t, zz) = (theta.add(i), z.add(i));
                let (t4, z4) = (_mm256_loadu_pd(t), _mm256_loadu_pd(zz));
                let (t4, z4) = if LITERAL {
                    let t4 = _mm256_add_pd(t4, _mm256_mul_pd(step, z4));
                    (t4, _mm256_add_pd(_mm256_mul_pd(decay, z4), feature))
                } else {
                    let z4 = _mm256_add_pd(_mm256_mul_pd(decay, z4), feature);
                    (_mm256_add_pd(t4, _mm256_mul_pd(step, z4)), z4)
                };
                _mm256_storeu_pd(t, t4);
                _mm256_storeu_pd(zz, z4);
            }
        }
        for c in full..n {
            // SAFETY: `c < n`, as above.
            unsafe {
                let feature = if FEATURES { mu * *f.add(c) } else { 0.0 };
                entry::<LITERAL>(
                    self.decay,
                    self.step,
                    &mut *theta.add(c),
                    &mut *z.add(c),
                    feature,
                );
            }
        }
    }
}

/// Proof that this CPU runs the 256-bit code paths (AVX2): only [`wide_vectors`] makes one,
/// after detecting the feature, so a function handed `Some(Wide)` may call code compiled for
/// AVX2. The element-wise arithmetic and the order of every sum are fixed by the source, and
/// no multiply-add is fused, so the wide and the baseline paths give the same bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Wide(());

/// `Some` where this CPU has AVX2 (detected at run time and cached by std).
pub(crate) fn wide_vectors() -> Option<Wide> {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2").then_some(Wide(()))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        None
    }
}

/// The pass of [`TdLambda::update_pair`] over every parameter `i`, with `f` the features of
/// `x_k` and `g` those of `x_{k+1}`: accumulating `ζ_i ← decay ζ_i + f_i, θ_i ← θ_i + step ζ_i`,
/// or literal `θ_i ← θ_i + step ζ_i, ζ_i ← decay ζ_i + f_i`; then `Σ_i θ_i g_i` in the order
/// [`RuleBase::pair_output`] documents (so the two agree to the bit): four partial sums over
/// blocks of 4, `(s_0 + s_1) + (s_2 + s_3)`, plus the remainder in order from 0.
struct DensePass<'a> {
    literal: bool,
    decay: f64,
    step: f64,
    features: &'a [f64],
    features_next: &'a [f64],
}

impl DensePass<'_> {
    /// The pass, with 256-bit vectors when `wide` is `Some`. `unsafe`: calling a function
    /// compiled for a CPU feature, and its unaligned vector stores.
    #[allow(unsafe_code)]
    fn run_dispatched(&self, params: &mut [f64], trace: &mut [f64], wide: Option<Wide>) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if wide.is_some() {
            // SAFETY: a `Wide` exists only where `wide_vectors` detected AVX2 on this CPU.
            return unsafe {
                if self.literal {
                    self.run_avx2::<true>(params, trace)
                } else {
                    self.run_avx2::<false>(params, trace)
                }
            };
        }
        let _ = wide;
        if self.literal {
            self.run::<true>(params, trace)
        } else {
            self.run::<false>(params, trace)
        }
    }

    fn run<const LITERAL: bool>(&self, theta: &mut [f64], z: &mut [f64]) -> f64 {
        let n = theta.len();
        let (z, f, g) = (&mut z[..n], &self.features[..n], &self.features_next[..n]);
        let done = n - n % 4;
        let mut partial = [0.0; 4];
        for block in (0..done).step_by(4) {
            for (k, sum) in partial.iter_mut().enumerate() {
                let i = block + k;
                self.element::<LITERAL>(&mut theta[i], &mut z[i], f[i]);
                *sum += theta[i] * g[i];
            }
        }
        let tail = self.tail::<LITERAL>(&mut theta[done..], &mut z[done..], &f[done..], &g[done..]);
        (partial[0] + partial[1]) + (partial[2] + partial[3]) + tail
    }

    /// [`DensePass::run`] four parameters at a time in 256-bit registers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(unsafe_code)]
    fn run_avx2<const LITERAL: bool>(&self, theta: &mut [f64], z: &mut [f64]) -> f64 {
        use std::arch::x86_64::{
            _mm_cvtsd_f64, _mm_unpackhi_pd, _mm256_add_pd, _mm256_castpd256_pd128,
            _mm256_extractf128_pd, _mm256_mul_pd, _mm256_set_pd, _mm256_set1_pd, _mm256_setzero_pd,
            _mm256_storeu_pd,
        };
        let n = theta.len();
        let (z, f, g) = (&mut z[..n], &self.features[..n], &self.features_next[..n]);
        let done = n - n % 4;
        let (decay, step) = (_mm256_set1_pd(self.decay), _mm256_set1_pd(self.step));
        let mut partial = _mm256_setzero_pd();
        let blocks = theta[..done]
            .chunks_exact_mut(4)
            .zip(z[..done].chunks_exact_mut(4))
            .zip(f[..done].chunks_exact(4).zip(g[..done].chunks_exact(4)));
        for ((t, zz), (f, g)) in blocks {
            let t4 = _mm256_set_pd(t[3], t[2], t[1], t[0]);
            let z4 = _mm256_set_pd(zz[3], zz[2], zz[1], zz[0]);
            let f4 = _mm256_set_pd(f[3], f[2], f[1], f[0]);
            let g4 = _mm256_set_pd(g[3], g[2], g[1], g[0]);
            let (t4, z4) = if LITERAL {
                let t4 = _mm256_add_pd(t4, _mm256_mul_pd(step, z4));
                (t4, _mm256_add_pd(_mm256_mul_pd(decay, z4), f4))
            } else {
                let z4 = _mm256_add_pd(_mm256_mul_pd(decay, z4), f4);
                (_mm256_add_pd(t4, _mm256_mul_pd(step, z4)), z4)
            };
            partial = _mm256_add_pd(partial, _mm256_mul_pd(t4, g4));
            // SAFETY: `t` and `zz` are chunks of exactly 4 elements.
            unsafe {
                _mm256_storeu_pd(t.as_mut_ptr(), t4);
                _mm256_storeu_pd(zz.as_mut_ptr(), z4);
            }
        }
        let (low, high) = (
            _mm256_castpd256_pd128(partial),
            _mm256_extractf128_pd::<1>(partial),
        );
        let (s0, s1) = (_mm_cvtsd_f64(low), _mm_cvtsd_f64(_mm_unpackhi_pd(low, low)));
        let (s2, s3) = (
            _mm_cvtsd_f64(high),
            _mm_cvtsd_f64(_mm_unpackhi_pd(high, high)),
        );
        let tail = self.tail::<LITERAL>(&mut theta[done..], &mut z[done..], &f[done..], &g[done..]);
        (s0 + s1) + (s2 + s3) + tail
    }

    #[inline(always)]
    fn element<const LITERAL: bool>(&self, theta: &mut f64, z: &mut f64, f: f64) {
        entry::<LITERAL>(self.decay, self.step, theta, z, f);
    }

    /// The last `n mod 4` parameters, one by one; returns their `Σ θ_i g_i` in order.
    #[inline(always)]
    fn tail<const LITERAL: bool>(
        &self,
        theta: &mut [f64],
        z: &mut [f64],
        f: &[f64],
        g: &[f64],
    ) -> f64 {
        let mut sum = 0.0;
        for (((theta, z), &f), &g) in theta.iter_mut().zip(z).zip(f).zip(g) {
            self.element::<LITERAL>(theta, z, f);
            sum += *theta * g;
        }
        sum
    }
}

/// One parameter and its trace: accumulating `ζ ← decay ζ + f, θ ← θ + step ζ`, or literal
/// `θ ← θ + step ζ, ζ ← decay ζ + f`.
#[inline(always)]
fn entry<const LITERAL: bool>(decay: f64, step: f64, theta: &mut f64, z: &mut f64, f: f64) {
    if LITERAL {
        *theta += step * *z;
        *z = decay * *z + f;
    } else {
        *z = decay * *z + f;
        *theta += step * *z;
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
                    // The same products summed in the same order.
                    assert!(
                        update.value_next.to_bits() == updated.to_bits(),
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

    /// The AVX2 and the baseline dense passes give the same bits (on a CPU without AVX2 both
    /// runs take the baseline path and the test compares it with itself).
    #[test]
    fn wide_and_baseline_dense_passes_agree_bit_for_bit() {
        for n in [297, 33, 5, 3, 0] {
            for literal in [false, true] {
                let mut results = Vec::new();
                for wide in [None, wide_vectors()] {
                    let mut params: Vec<f64> = (0..n).map(|k| (0.61 * k as f64).cos()).collect();
                    let mut trace: Vec<f64> = (0..n).map(|k| (k % 7) as f64 * 0.1).collect();
                    let mut values = Vec::new();
                    for step in 0..50 {
                        let features: Vec<f64> = (0..n)
                            .map(|k| (0.3 * (k + step) as f64).sin().max(0.0))
                            .collect();
                        let features_next: Vec<f64> = (0..n)
                            .map(|k| (0.2 * (k + 2 * step) as f64).cos().max(0.0))
                            .collect();
                        let pass = DensePass {
                            literal,
                            decay: 0.63,
                            step: 0.01 * (step as f64 - 20.0),
                            features: &features,
                            features_next: &features_next,
                        };
                        values.push(pass.run_dispatched(&mut params, &mut trace, wide).to_bits());
                    }
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    results.push((values, bits(&params), bits(&trace)));
                }
                assert_eq!(results[0], results[1], "n = {n}, literal {literal}");
            }
        }
    }

    proptest::proptest! {
        /// The learner's pass over factored features and the live rows of the trace gives
        /// [`TdLambda::update_pair`]'s TD errors, values, parameters and traces bit for bit,
        /// over a walk from a cleared trace whose kept spans move, shrink and grow, on grids
        /// with rows shorter and longer than a window of 4, with and without 256-bit vectors.
        #[test]
        fn the_factored_pass_gives_the_dense_bits(
            n_1 in 1usize..10,
            n_2 in 1usize..12,
            slopes in 0usize..4,
            tolerance in proptest::sample::select(vec![0.0, 1e-10, 1e-3]),
            literal: bool,
            phase in 0.0f64..6.3,
        ) {
            let critic = crate::pair_wide::tests::critic(n_1, n_2, slopes);
            let td = TdLambda {
                learning_rate: 0.08,
                discount: 0.97,
                trace_decay: 0.65,
                order: if literal { TraceOrder::Literal } else { TraceOrder::Accumulating },
            };
            let walk = |k: usize| {
                let t = k as f64 + phase;
                [3.4 * (0.37 * t).sin(), 27.0 * (0.23 * t).cos()]
            };
            for wide in [None, wide_vectors()] {
                let (mut dense, mut factored) = (critic.clone(), critic.clone());
                let (mut trace_d, mut trace_f) =
                    (vec![0.0; critic.n_params()], vec![0.0; critic.n_params()]);
                let full = || critic.new_pair_firing().expect("pair");
                let (mut now_d, mut next_d) = (full(), full());
                let mut lean = critic.new_pair_firing_without_features().expect("pair");
                let (mut now_f, mut next_f) = (Features::new(&critic), Features::new(&critic));
                critic.fire_pair(&walk(0), tolerance, &mut now_d);
                critic.fire_pair(&walk(0), tolerance, &mut lean);
                now_f.form(&lean, wide);
                let mut value_d = dense.pair_output(&now_d);
                let mut value_f = now_f.dot(factored.params(), wide);
                proptest::prop_assert_eq!(value_d.to_bits(), value_f.to_bits());
                let mut live = 0..0;
                for k in 1..30 {
                    let x = walk(k);
                    let reward = -x[0].abs();
                    dense.fire_pair(&x, tolerance, &mut next_d);
                    factored.fire_pair(&x, tolerance, &mut lean);
                    next_f.form(&lean, wide);
                    let (next_value_d, next_value_f) =
                        (dense.pair_output(&next_d), next_f.dot(factored.params(), wide));
                    proptest::prop_assert_eq!(next_value_d.to_bits(), next_value_f.to_bits());
                    let d = td.update_pair(&mut dense, &mut trace_d, PairTransition {
                        now: &now_d,
                        value_now: value_d,
                        next: &next_d,
                        value_next: next_value_d,
                        reward,
                    });
                    live = crate::learner::hull(live, now_f.rows());
                    let f = td.update_factored(&mut factored, &mut trace_f, FactoredTransition {
                        now: &now_f,
                        value_now: value_f,
                        next: &next_f,
                        value_next: next_value_f,
                        reward,
                        live_rows: live.clone(),
                    }, wide);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    proptest::prop_assert_eq!(d.delta.to_bits(), f.delta.to_bits(), "step {}", k);
                    proptest::prop_assert_eq!(d.value_next.to_bits(), f.value_next.to_bits());
                    proptest::prop_assert_eq!(bits(dense.params()), bits(factored.params()));
                    proptest::prop_assert_eq!(bits(&trace_d), bits(&trace_f));
                    (value_d, value_f) = (d.value_next, f.value_next);
                    std::mem::swap(&mut now_d, &mut next_d);
                    std::mem::swap(&mut now_f, &mut next_f);
                }
            }
        }
    }

    #[test]
    fn the_rule_checks_its_ranges() {
        let order = TraceOrder::Accumulating;
        let named = |result: Result<TdLambda, LearnerError>| result.unwrap_err().to_string();
        assert!(named(TdLambda::new(0.0, 0.9, 0.7, order)).starts_with("learning_rate:"));
        assert!(named(TdLambda::new(0.1, 1.0, 0.7, order)).starts_with("discount:"));
        assert!(named(TdLambda::new(0.1, f64::NAN, 0.7, order)).starts_with("discount:"));
        assert!(named(TdLambda::new(0.1, 0.9, 1.5, order)).starts_with("trace_decay:"));
        let td = TdLambda::new(0.1, 0.9, 1.0, TraceOrder::Literal).unwrap();
        assert_eq!(
            (
                td.learning_rate(),
                td.discount(),
                td.trace_decay(),
                td.order()
            ),
            (0.1, 0.9, 1.0, TraceOrder::Literal)
        );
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
