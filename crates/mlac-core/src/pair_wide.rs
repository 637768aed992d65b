//! An AVX2 build of the critics' value and exact Jacobian, [`RuleBase::pair_output_and_jacobian`],
//! that gives its bits.
//!
//! `fuzzy-sets` sums, per kept row `a`, `S_a[k] = Σ_b ν_b β_ab[k]` and `T_a[k] = Σ_b ν'_b β_ab[k]`
//! one rule `b` at a time, each of the `P ≤ 4` entries `k` in its own sum. Here the `P` sums
//! run as the lanes of one 256-bit register: each rule's parameters are read as a window of 4
//! (the lanes past `P` take the next rule's parameters and are never read), so every lane adds
//! the same products in the same order as the portable loop. A rule whose window would pass the
//! end of the parameters is added lane by lane. The rest (the row sums with `μ_a`, `μ'_a` and the
//! regressor, the scatter into the Jacobian) is the portable code's, in its order.
//!
//! [`Features`] keeps a critic's features `∂W/∂θ = μ_a (ν_b r_k)` factored, formed from a firing
//! buffer without features, and multiplies them out as they are read with the products
//! `fuzzy-sets` takes (so the same numbers); [`Features::dot`] sums `⟨θ, ∂W/∂θ⟩` in
//! `RuleBase::pair_output`'s order over the blocks its rows touch.
//!
//! "The same bits" holds for results that are not NaN: with an infinite input the two paths
//! can give NaNs of different sign bits (Rust does not fix the bits of a NaN).

use std::ops::Range;

use fuzzy_sets::{Consequent, PairFiring, RuleBase};

use crate::td::Wide;

/// The regressor lengths the wide kernel takes (a window of 4 holds one rule's parameters).
const LANES: usize = 4;

/// `y` and `∂y/∂x` into `jac`, as [`RuleBase::pair_output_and_jacobian`] (bit for bit for a
/// result that is not NaN), with 256-bit vectors when `wide` is `Some`.
#[inline(always)]
#[allow(unsafe_code)]
pub(crate) fn output_and_jacobian(
    critic: &RuleBase,
    firing: &PairFiring,
    jac: &mut [f64],
    wide: Option<Wide>,
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if wide.is_some() && fits(critic, firing, jac) {
        // SAFETY: a `Wide` exists only where `wide_vectors` detected AVX2 on this CPU.
        let sums = unsafe {
            match critic.regressor_len() {
                1 => Some(sums_avx2::<1>(critic, firing)),
                2 => Some(sums_avx2::<2>(critic, firing)),
                3 => Some(sums_avx2::<3>(critic, firing)),
                4 => Some(sums_avx2::<4>(critic, firing)),
                _ => None,
            }
        };
        if let Some((value, d_antecedent, d_regressor)) = sums {
            scatter(critic, d_antecedent, &d_regressor, jac);
            return value;
        }
    }
    let _ = wide;
    critic.pair_output_and_jacobian(firing, jac)
}

/// What [`sums_avx2`] returns: `y`, `Σ_a μ'_a S_aᵀ r` and `Σ_a μ_a T_aᵀ r`, and `Σ_a μ_a S_a`
/// (first `P` entries).
type Sums = (f64, [f64; 2], [f64; LANES]);

/// Whether `firing` and `jac` belong to `critic` (the checks `fuzzy-sets` makes, which panic
/// there: the portable call is left to make them).
fn fits(critic: &RuleBase, firing: &PairFiring, jac: &[f64]) -> bool {
    let antecedents = critic.antecedents();
    antecedents.len() == 2
        && critic.n_outputs() == 1
        && jac.len() == critic.n_inputs()
        && (0..2).all(|e| firing.degrees(e).len() == antecedents[e].partition.n_terms())
        && firing.regressor().len() == critic.regressor_len()
}

/// The sums of `fuzzy-sets`' `pair_sums::<P>` for the full Jacobian, `S_a` and `T_a` in 256-bit
/// lanes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
fn sums_avx2<const P: usize>(critic: &RuleBase, firing: &PairFiring) -> Sums {
    use std::arch::x86_64::{
        _mm_cvtsd_f64, _mm_unpackhi_pd, _mm256_add_pd, _mm256_castpd256_pd128,
        _mm256_extractf128_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd,
    };
    const { assert!(P <= LANES) };
    let params = critic.params();
    let regressor: &[f64; P] = fixed(&firing.regressor()[..P]);
    let n_second = firing.degrees(1).len();
    let (first, second) = (firing.span(0), firing.span(1));
    let (mu, d_mu) = (firing.degrees(0), firing.derivatives(0));
    let (nu, d_nu) = (
        &firing.degrees(1)[second.clone()],
        &firing.derivatives(1)[second.clone()],
    );
    let m = second.len();
    let mut value = 0.0;
    let mut d_antecedent = [0.0; 2];
    let mut d_regressor = [0.0; LANES];
    for a in first {
        let start = (a * n_second + second.start) * P;
        let row = &params[start..start + m * P];
        // The rules whose window of 4 stays inside the parameters: all but at most the last
        // few of the last row.
        let windows = if start + m * P + (LANES - P) <= params.len() {
            m
        } else {
            (params.len() - start).saturating_sub(LANES - P) / P
        };
        // The last windows of a row read past `row` into the rest of `params`, so their
        // pointer is derived from `params`.
        let base = params[start..].as_ptr();
        let (mut s4, mut t4) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        for (i, (&n, &dn)) in nu[..windows].iter().zip(&d_nu[..windows]).enumerate() {
            // SAFETY: `i < windows`, so `start + i P + 4 ≤ params.len()` (`windows` counts the
            // `i` with `(i + 1) P + (4 - P) ≤ params.len() - start`): the window of 4 from
            // `base + i P` lies inside `params`.
            let beta = unsafe { _mm256_loadu_pd(base.add(i * P)) };
            s4 = _mm256_add_pd(s4, _mm256_mul_pd(_mm256_set1_pd(n), beta));
            t4 = _mm256_add_pd(t4, _mm256_mul_pd(_mm256_set1_pd(dn), beta));
        }
        let [mut s, mut t] = [s4, t4].map(|v| {
            let (low, high) = (_mm256_castpd256_pd128(v), _mm256_extractf128_pd::<1>(v));
            [
                _mm_cvtsd_f64(low),
                _mm_cvtsd_f64(_mm_unpackhi_pd(low, low)),
                _mm_cvtsd_f64(high),
                _mm_cvtsd_f64(_mm_unpackhi_pd(high, high)),
            ]
        });
        for i in windows..m {
            let (beta, n, dn) = (&row[i * P..i * P + P], nu[i], d_nu[i]);
            for k in 0..P {
                s[k] += n * beta[k];
                t[k] += dn * beta[k];
            }
        }
        let (s, t): (&[f64; P], &[f64; P]) = (fixed(&s[..P]), fixed(&t[..P]));
        let local: f64 = s.iter().zip(regressor).map(|(s, r)| s * r).sum();
        value += mu[a] * local;
        let local_d: f64 = t.iter().zip(regressor).map(|(t, r)| t * r).sum();
        d_antecedent[0] += d_mu[a] * local;
        d_antecedent[1] += mu[a] * local_d;
        for (acc, s) in d_regressor.iter_mut().zip(s) {
            *acc += mu[a] * s;
        }
    }
    (value, d_antecedent, d_regressor)
}

/// `jac = 0`, then `+= ∂y/∂z` at the antecedent inputs and `∂y/∂r_k · scale_k` at the regressor
/// inputs, in `fuzzy-sets`' order.
fn scatter(critic: &RuleBase, d_antecedent: [f64; 2], d_regressor: &[f64], jac: &mut [f64]) {
    jac.fill(0.0);
    for (antecedent, d) in critic.antecedents().iter().zip(d_antecedent) {
        jac[antecedent.input] += d;
    }
    if let Consequent::TakagiSugeno { regressors } = critic.consequent() {
        for (regressor, d) in regressors.iter().zip(d_regressor) {
            jac[regressor.input] += d * regressor.scale;
        }
    }
}

/// Zero entries on each side of the row features in [`Features`], so that a window of 4 that
/// starts up to 3 entries before a row or ends up to 3 after it reads zeros there.
const PAD: usize = LANES;

/// The features `∂W/∂θ` of one critic at one state, `μ_a · (ν_b r_k)` at `(a N_2 + b) P + k`,
/// kept in factored form: the first variable's degrees `μ_a` and kept span (the rows), and the
/// row features `ν_b r_k` (one row's worth, `N_2 P` entries). They are formed with the
/// products `fuzzy-sets` takes for [`PairFiring::features`], and every reader multiplies
/// `μ_a` by the row feature itself, so each feature is the same number as the full vector's
/// (a test checks it); nothing of length `N_1 N_2 P` is written.
#[derive(Debug, Clone)]
pub(crate) struct Features {
    /// The rows that may hold non-zero features (the first variable's kept span when formed;
    /// none before).
    rows: Range<usize>,
    /// `μ_a`, one per row (read inside `rows` only).
    mu: Vec<f64>,
    /// `PAD` zeros, `ν_b r_k` at `PAD + b P + k`, `PAD` zeros.
    padded: Vec<f64>,
}

impl Features {
    /// Zero features for `critic` (two antecedents, one output).
    pub(crate) fn new(critic: &RuleBase) -> Self {
        let n_rows = critic.antecedents()[0].partition.n_terms();
        Self {
            rows: 0..0,
            mu: vec![0.0; n_rows],
            padded: vec![0.0; critic.n_features() / n_rows + 2 * PAD],
        }
    }

    /// The number of features in a row, `N_2 P`.
    #[inline(always)]
    pub(crate) fn width(&self) -> usize {
        self.padded.len() - 2 * PAD
    }

    /// The rows outside which every feature is zero.
    #[inline(always)]
    pub(crate) fn rows(&self) -> Range<usize> {
        self.rows.clone()
    }

    /// The number of rows (terms of the first variable).
    #[cfg(test)]
    pub(crate) fn n_rows(&self) -> usize {
        self.mu.len()
    }

    /// The factor `μ_a` of row `a` if its features may be non-zero (a kept row with `μ_a ≠ 0`).
    #[inline(always)]
    pub(crate) fn row_factor(&self, a: usize) -> Option<f64> {
        if !self.rows.contains(&a) {
            return None;
        }
        let mu = self.mu[a];
        (mu != 0.0).then_some(mu)
    }

    /// The row features `ν_b r_k`, `width()` entries.
    #[inline(always)]
    pub(crate) fn row_features(&self) -> &[f64] {
        &self.padded[PAD..self.padded.len() - PAD]
    }

    /// Feature `i`, `μ_a · row_features[c]` at `i = a · width + c` (0 outside the rows that
    /// may be non-zero), as [`PairFiring::features`] holds it.
    #[cfg(test)]
    pub(crate) fn value(&self, i: usize) -> f64 {
        let width = self.width();
        let (a, c) = (i / width, i % width);
        self.row_factor(a)
            .map_or(0.0, |mu| mu * self.row_features()[c])
    }

    /// Forms the features of `firing` (of the critic these were made for), with 256-bit
    /// vectors when `wide` is `Some`.
    #[inline(always)]
    #[allow(unsafe_code)]
    pub(crate) fn form(&mut self, firing: &PairFiring, wide: Option<Wide>) {
        let (mu, nu, regressor) = (firing.degrees(0), firing.degrees(1), firing.regressor());
        let width = nu.len() * regressor.len();
        assert!(
            self.mu.len() == mu.len() && self.width() == width,
            "features of another critic"
        );
        self.rows = firing.span(0);
        self.mu.copy_from_slice(mu);
        #[cfg(target_arch = "x86_64")]
        if wide.is_some() && regressor.len() <= LANES {
            // SAFETY: a `Wide` exists only where `wide_vectors` detected AVX2 on this CPU.
            unsafe { self.form_avx2(nu, regressor) };
            return;
        }
        let _ = wide;
        let p = regressor.len();
        let row_features = &mut self.padded[PAD..PAD + width];
        for (block, &n) in row_features.chunks_exact_mut(p).zip(nu) {
            for (f, &r) in block.iter_mut().zip(regressor) {
                *f = n * r;
            }
        }
    }

    /// The row features of [`Features::form`] with 256-bit vectors: each `ν_b [r; 1]` as one
    /// window of 4 (the next window overwrites the lanes past `P`; the last one's are cleared
    /// again, since they lie in the padding).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(unsafe_code)]
    fn form_avx2(&mut self, nu: &[f64], regressor: &[f64]) {
        use std::arch::x86_64::{_mm256_mul_pd, _mm256_set_pd, _mm256_set1_pd, _mm256_storeu_pd};
        let p = regressor.len();
        let width = nu.len() * p;
        assert!(
            p <= LANES && self.padded.len() == width + 2 * PAD,
            "row features"
        );
        // `[r; 1]` padded with zeros to 4 lanes.
        let entry = |k: usize| regressor.get(k).copied().unwrap_or(0.0);
        let r = _mm256_set_pd(entry(3), entry(2), entry(1), entry(0));
        let out = self.padded[PAD..].as_mut_ptr();
        for (b, &n) in nu.iter().enumerate() {
            // SAFETY: `b P + 4 ≤ width + PAD`, inside `padded[PAD..]` (asserted).
            unsafe { _mm256_storeu_pd(out.add(b * p), _mm256_mul_pd(_mm256_set1_pd(n), r)) };
        }
        self.padded[PAD + width..].fill(0.0);
    }

    /// `W = Σ_i θ_i f_i` in the order of [`RuleBase::pair_output_from_features`] (so its bits):
    /// four partial sums, lane `i mod 4` of the blocks of 4 from the start, combined as
    /// `(s_0 + s_1) + (s_2 + s_3)`, plus the entries past the last whole block in order. Only
    /// the blocks that touch a row with non-zero features are read; each such row adds its own
    /// features (the window's entries outside the row read the padding's zeros), so every
    /// lane adds its non-zero products in the order of `i`, and adding a zero to a partial sum
    /// that started at `+0.0` leaves it as it is. With 256-bit vectors when `wide` is `Some`.
    #[inline(always)]
    #[allow(unsafe_code)]
    pub(crate) fn dot(&self, theta: &[f64], wide: Option<Wide>) -> f64 {
        let width = self.width();
        assert_eq!(
            theta.len(),
            self.mu.len() * width,
            "parameters of another critic"
        );
        let done = theta.len() - theta.len() % LANES;
        #[cfg(target_arch = "x86_64")]
        if wide.is_some() {
            // SAFETY: a `Wide` exists only where `wide_vectors` detected AVX2 on this CPU.
            let lanes = unsafe { self.partial_sums_avx2(theta, done) };
            return (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + self.tail_dot(theta, done);
        }
        let _ = wide;
        let mut partial = [0.0; LANES];
        for a in self.rows() {
            let Some(mu) = self.row_factor(a) else {
                continue;
            };
            let (start, blocks) = self.row_blocks(a, done);
            for i in blocks.map(|b| LANES * b) {
                let window = &self.padded[PAD + i - start..][..LANES];
                for (k, s) in partial.iter_mut().enumerate() {
                    *s += theta[i + k] * (mu * window[k]);
                }
            }
        }
        (partial[0] + partial[1]) + (partial[2] + partial[3]) + self.tail_dot(theta, done)
    }

    /// The partial sums of [`Features::dot`] in one 256-bit register.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(unsafe_code)]
    fn partial_sums_avx2(&self, theta: &[f64], done: usize) -> [f64; LANES] {
        use std::arch::x86_64::{
            _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd,
            _mm256_storeu_pd,
        };
        assert!(done <= theta.len(), "parameters of another critic");
        let mut partial = _mm256_setzero_pd();
        for a in self.rows() {
            let Some(mu) = self.row_factor(a) else {
                continue;
            };
            let mu = _mm256_set1_pd(mu);
            let (start, blocks) = self.row_blocks(a, done);
            let padded = self.padded.as_ptr();
            for i in blocks.map(|b| LANES * b) {
                // SAFETY: `i + 4 ≤ done ≤ theta.len()`, and the window of 4 from
                // `PAD + i - start` (at least 1, as `i > start - 4`) lies inside `padded`
                // (`row_blocks`).
                unsafe {
                    let window = padded.add(PAD + i - start);
                    let g = _mm256_mul_pd(mu, _mm256_loadu_pd(window));
                    let t = _mm256_loadu_pd(theta.as_ptr().add(i));
                    partial = _mm256_add_pd(partial, _mm256_mul_pd(t, g));
                }
            }
        }
        let mut lanes = [0.0; LANES];
        // SAFETY: `lanes` holds 4 entries.
        unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), partial) };
        lanes
    }

    /// The first feature of row `a`, and the blocks of 4 (by index, block `b` holds features
    /// `4 b .. 4 b + 4`) within `0..done` that touch the row. The window of row features
    /// under block `b`, from `PAD + 4 b - start` in `padded`, lies inside `padded`: it starts
    /// at 1 or later (`4 b > start - 4`) and ends at `PAD + width + 3` at the latest
    /// (`4 b < start + width`).
    #[inline(always)]
    fn row_blocks(&self, a: usize, done: usize) -> (usize, Range<usize>) {
        let width = self.width();
        let (start, end) = (a * width, (a + 1) * width);
        let last = end.next_multiple_of(LANES).min(done) / LANES;
        (start, start / LANES..last.max(start / LANES))
    }

    /// `Σ θ_i f_i` over the entries past the last whole block of 4, in order.
    #[inline(always)]
    fn tail_dot(&self, theta: &[f64], done: usize) -> f64 {
        let width = self.width();
        let mut sum = 0.0;
        for (i, theta) in theta.iter().enumerate().skip(done) {
            let a = i / width;
            if let Some(mu) = self.row_factor(a) {
                sum += theta * (mu * self.row_features()[i - a * width]);
            }
        }
        sum
    }
}

/// A slice of length `N` as an array reference (the callers slice exactly `N` entries).
#[inline(always)]
fn fixed<const N: usize>(slice: &[f64]) -> &[f64; N] {
    slice
        .try_into()
        .unwrap_or_else(|_| unreachable!("sliced to length N"))
}

#[cfg(test)]
pub(crate) mod tests {
    use fuzzy_sets::{Antecedent, Partition, Regressor};

    use super::*;
    use crate::td::wide_vectors;

    /// A critic over `(z_1, z_2)` with `n_1 × n_2` rules, `P = 1 + slopes` and parameters that
    /// differ everywhere.
    pub(crate) fn critic(n_1: usize, n_2: usize, slopes: usize) -> RuleBase {
        let partition = |n, half: f64, width| {
            Partition::gaussian_equidistant(-half, half, n, width).expect("valid partition")
        };
        let consequent = match slopes {
            0 => Consequent::Singleton,
            _ => Consequent::TakagiSugeno {
                regressors: (0..slopes)
                    .map(|k| Regressor {
                        input: k % 2,
                        scale: 0.5 + k as f64,
                    })
                    .collect(),
            },
        };
        let mut critic = RuleBase::new(
            2,
            vec![
                Antecedent {
                    input: 0,
                    partition: partition(n_1, 3.0, 0.1),
                },
                Antecedent {
                    input: 1,
                    partition: partition(n_2, 25.0, 10.0),
                },
            ],
            consequent,
            1,
        )
        .expect("valid critic");
        for (k, theta) in critic.params_mut().iter_mut().enumerate() {
            *theta = (0.37 * k as f64).sin() * (1.0 + k as f64 / 50.0);
        }
        critic
    }

    #[test]
    fn wide_kernel_gives_the_portable_bits() {
        // Inputs at the corners put the kept spans against the end of the parameters, where
        // the last windows of 4 would pass it.
        let inputs = [
            [0.0, 0.0],
            [3.0, 25.0],
            [2.9, 24.0],
            [-3.0, -25.0],
            [3.5, 30.0],
            [1.3, -7.7],
            [-0.4, 19.0],
        ];
        let mut checked = 0;
        for slopes in 0..4 {
            for (n_1, n_2) in [(9, 11), (1, 1), (2, 3), (4, 1)] {
                let critic = critic(n_1, n_2, slopes);
                for tolerance in [0.0, 1e-10, 1e-3] {
                    for x in inputs {
                        let mut firing = critic.new_pair_firing().expect("two antecedents");
                        critic.fire_pair(&x, tolerance, &mut firing);
                        let mut portable = [0.0; 2];
                        let value = critic.pair_output_and_jacobian(&firing, &mut portable);
                        for wide in [None, wide_vectors()] {
                            let mut jac = [f64::NAN; 2];
                            let kernel = output_and_jacobian(&critic, &firing, &mut jac, wide);
                            let case =
                                format!("P {}, {n_1}x{n_2}, tol {tolerance}, x {x:?}", slopes + 1);
                            assert_eq!(kernel.to_bits(), value.to_bits(), "value, {case}");
                            assert_eq!(jac.map(f64::to_bits), portable.map(f64::to_bits), "{case}");
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(checked, 4 * 4 * 3 * inputs.len() * 2);
    }

    #[test]
    fn formed_features_are_the_firings_features_over_moving_spans() {
        // A walk whose kept spans move, shrink and grow, at every regressor length, pruned and
        // exact, on grids whose rows are shorter and longer than a window of 4.
        let walk: Vec<[f64; 2]> = (0..40)
            .map(|k| {
                let t = k as f64;
                [3.4 * (0.37 * t).sin(), 27.0 * (0.23 * t).cos()]
            })
            .collect();
        for slopes in 0..4 {
            for (n_1, n_2) in [(9, 11), (7, 1), (5, 2), (1, 3)] {
                let critic = critic(n_1, n_2, slopes);
                for tolerance in [0.0, 1e-10, 1e-3] {
                    let mut lean = critic.new_pair_firing_without_features().expect("pair");
                    let mut full = critic.new_pair_firing().expect("pair");
                    let mut formed =
                        [None, wide_vectors()].map(|wide| (wide, Features::new(&critic)));
                    for x in &walk {
                        critic.fire_pair(x, tolerance, &mut lean);
                        critic.fire_pair(x, tolerance, &mut full);
                        assert!(lean.features().is_empty() && lean.row_features().is_empty());
                        for (wide, features) in &mut formed {
                            features.form(&lean, *wide);
                            let case = format!(
                                "P {}, {n_1}x{n_2}, tol {tolerance}, x {x:?}, wide {wide:?}",
                                slopes + 1
                            );
                            let values: Vec<u64> = (0..critic.n_features())
                                .map(|i| features.value(i).to_bits())
                                .collect();
                            let expected: Vec<u64> =
                                full.features().iter().map(|f| f.to_bits()).collect();
                            assert_eq!(values, expected, "{case}");
                            let rows = features.rows();
                            let width = features.width();
                            assert!(
                                full.features()
                                    .iter()
                                    .enumerate()
                                    .all(|(i, f)| *f == 0.0 || rows.contains(&(i / width))),
                                "a non-zero feature outside the rows, {case}"
                            );
                            assert_eq!(
                                features.dot(critic.params(), *wide).to_bits(),
                                critic.pair_output(&full).to_bits(),
                                "{case}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_pair_output_of_a_firing_without_features_panics() {
        let critic = critic(3, 4, 2);
        let mut lean = critic.new_pair_firing_without_features().expect("pair");
        critic.fire_pair(&[0.1, 0.2], 0.0, &mut lean);
        let panic = std::panic::catch_unwind(|| critic.pair_output(&lean))
            .expect_err("a firing without features has no pair output");
        let message = panic
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| panic.downcast_ref::<&str>().copied());
        assert_eq!(message, Some("pair firing buffer without features"));
    }
}
