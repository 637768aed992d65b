//! Partitions: the fuzzy terms of one antecedent variable, and their normalised degrees.

use serde::{Deserialize, Serialize};

use crate::{FuzzyError, Membership};

/// The terms of one antecedent variable.
///
/// The rule bases of this crate only ever use *normalised* degrees
/// `ω_a(z) = μ_a(z) / Σ_b μ_b(z)`. For a full grid of rules with product conjunction the
/// normalised degree of fulfilment of a rule factorises into the product of these per-variable
/// normalised degrees, which is how [`crate::RuleBase`] computes it.
///
/// **Far outside the terms.** Every raw Gaussian underflows to 0 a few dozen widths away from
/// its centre, and `0 / 0` would follow. A partition of Gaussians therefore normalises in the
/// log domain (a softmax of `-(z - c_a)² / (2 s2_a)`), which is exact where the plain formula is
/// representable and, far outside, gives the term with the nearest centre degree 1: the rule
/// base extends its edge rules as constants in the antecedent. A partition with piecewise-linear
/// terms, where every degree is exactly 0 outside the supports, gives degree 1 to the term whose
/// core is nearest and derivative 0. Either way output and gradients stay finite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<Membership>", into = "Vec<Membership>")]
pub struct Partition {
    terms: Vec<Membership>,
    all_gaussian: bool,
}

impl Partition {
    /// A partition of the given terms, each checked.
    pub fn new(terms: Vec<Membership>) -> Result<Self, FuzzyError> {
        if terms.is_empty() {
            return Err(FuzzyError::NoTerms);
        }
        for term in &terms {
            term.validate()?;
        }
        let all_gaussian = terms
            .iter()
            .all(|t| matches!(t, Membership::Gaussian { .. }));
        Ok(Self {
            terms,
            all_gaussian,
        })
    }

    /// `n_terms` Gaussians of width `s2 = width` with equidistant centres, the first on `min`
    /// and the last on `max`, as the paper places them. A single term sits at the midpoint.
    pub fn gaussian_equidistant(
        min: f64,
        max: f64,
        n_terms: usize,
        width: f64,
    ) -> Result<Self, FuzzyError> {
        let centers = equidistant(min, max, n_terms)?;
        Self::new(
            centers
                .map(|center| Membership::Gaussian { center, width })
                .collect(),
        )
    }

    /// `n_terms` triangles with equidistant peaks from `min` to `max`, each reaching 0 at its
    /// neighbours' peaks (a Ruspini partition: raw degrees already sum to 1 inside `[min, max]`).
    /// The outer terms are shoulders that stay at 1 beyond the interval. A single term is a
    /// trapezoid with core `[min, max]`.
    pub fn triangular_equidistant(min: f64, max: f64, n_terms: usize) -> Result<Self, FuzzyError> {
        let centers: Vec<f64> = equidistant(min, max, n_terms)?.collect();
        if n_terms == 1 {
            return Self::new(vec![Membership::Trapezoidal {
                left: min - 1.0,
                left_top: min,
                right_top: max,
                right: max + 1.0,
            }]);
        }
        let step = centers[1] - centers[0];
        let terms = centers
            .iter()
            .enumerate()
            .map(|(a, &peak)| {
                let left_top = if a == 0 { f64::MIN } else { peak };
                let right_top = if a + 1 == n_terms { f64::MAX } else { peak };
                let left = if a == 0 { f64::MIN } else { peak - step };
                let right = if a + 1 == n_terms {
                    f64::MAX
                } else {
                    peak + step
                };
                Membership::Trapezoidal {
                    left,
                    left_top,
                    right_top,
                    right,
                }
            })
            .collect();
        Self::new(terms)
    }

    /// The terms.
    pub fn terms(&self) -> &[Membership] {
        &self.terms
    }

    /// Number of terms.
    pub fn n_terms(&self) -> usize {
        self.terms.len()
    }

    /// Raw degrees `μ_a(z)` into `degrees` (length [`Partition::n_terms`]).
    pub fn degrees(&self, z: f64, degrees: &mut [f64]) {
        debug_assert_eq!(degrees.len(), self.terms.len());
        for (out, term) in degrees.iter_mut().zip(&self.terms) {
            *out = term.value(z);
        }
    }

    /// Normalised degrees `ω_a(z)` and their derivatives `dω_a/dz` (each of length
    /// [`Partition::n_terms`]); see the type's documentation for the behaviour far outside.
    /// A NaN input gives NaN degrees.
    pub fn normalized_degrees(&self, z: f64, degrees: &mut [f64], derivatives: &mut [f64]) {
        self.normalized_degrees_pruned(z, 0.0, degrees, derivatives);
    }

    /// As [`Partition::normalized_degrees`], but terms whose normalised degree is below
    /// `tolerance` are set to exactly 0 (with derivative 0). For a Gaussian partition they are
    /// recognised from their log-degree before any exponential is taken, and the kept terms
    /// are normalised among themselves (they still sum to 1); the dropped terms weigh less than
    /// `n_terms · tolerance` in the exact normalisation. Other partitions drop the terms below
    /// `tolerance` without renormalising. The largest term is always kept. `tolerance = 0` is
    /// exact.
    pub fn normalized_degrees_pruned(
        &self,
        z: f64,
        tolerance: f64,
        degrees: &mut [f64],
        derivatives: &mut [f64],
    ) {
        debug_assert_eq!(degrees.len(), self.terms.len());
        debug_assert_eq!(derivatives.len(), self.terms.len());
        if self.all_gaussian {
            let log_cutoff = if tolerance > 0.0 {
                tolerance.ln()
            } else {
                f64::NEG_INFINITY
            };
            self.normalized_gaussian(z, log_cutoff, degrees, derivatives);
        } else {
            self.normalized_general(z, degrees, derivatives);
            if tolerance > 0.0 {
                let largest = degrees.iter().copied().fold(0.0, f64::max);
                for (w, d) in degrees.iter_mut().zip(derivatives.iter_mut()) {
                    if *w < tolerance && *w < largest {
                        *w = 0.0;
                        *d = 0.0;
                    }
                }
            }
        }
    }

    /// Softmax of the log-degrees `l_a = -(z - c_a)² / (2 s2_a)`;
    /// `dω_a/dz = ω_a (g_a - Σ_b ω_b g_b)` with `g_a = dl_a/dz = -(z - c_a) / s2_a`.
    fn normalized_gaussian(
        &self,
        z: f64,
        log_cutoff: f64,
        degrees: &mut [f64],
        derivatives: &mut [f64],
    ) {
        let mut max_log = f64::NEG_INFINITY;
        for ((log, slope), term) in degrees
            .iter_mut()
            .zip(derivatives.iter_mut())
            .zip(&self.terms)
        {
            let Membership::Gaussian { center, width } = *term else {
                unreachable!("checked at construction")
            };
            let d = z - center;
            *log = -d * d / (2.0 * width);
            *slope = -d / width;
            max_log = max_log.max(*log);
        }
        if max_log.is_nan() || !z.is_finite() {
            degrees.fill(f64::NAN);
            derivatives.fill(f64::NAN);
            return;
        }
        if max_log == f64::NEG_INFINITY {
            // Squared distances overflowed for every term: the nearest centre takes all.
            let nearest = self.nearest_term(z);
            degrees.fill(0.0);
            derivatives.fill(0.0);
            degrees[nearest] = 1.0;
            return;
        }
        let mut sum = 0.0;
        for log in degrees.iter_mut() {
            let shifted = *log - max_log;
            // Terms pruned by the caller's tolerance are left out before any exponential.
            *log = if shifted < log_cutoff {
                0.0
            } else {
                shifted.exp()
            };
            sum += *log;
        }
        let inv = 1.0 / sum;
        let mut mean_slope = 0.0;
        for (w, slope) in degrees.iter_mut().zip(derivatives.iter()) {
            *w *= inv;
            mean_slope += *w * slope;
        }
        for (d, w) in derivatives.iter_mut().zip(degrees.iter()) {
            *d = *w * (*d - mean_slope);
        }
    }

    /// The term whose core is nearest to `z`; ties (which rounding makes common very far
    /// out) go to the term whose core lies furthest in the direction of `z`.
    fn nearest_term(&self, z: f64) -> usize {
        let mut best = 0;
        for (a, term) in self.terms.iter().enumerate().skip(1) {
            let (d_best, d_new) = (
                self.terms[best].distance_to_core(z),
                term.distance_to_core(z),
            );
            let further = if z >= 0.0 {
                term.core_midpoint() > self.terms[best].core_midpoint()
            } else {
                term.core_midpoint() < self.terms[best].core_midpoint()
            };
            if d_new < d_best || (d_new == d_best && further) {
                best = a;
            }
        }
        best
    }

    fn normalized_general(&self, z: f64, degrees: &mut [f64], derivatives: &mut [f64]) {
        if z.is_nan() {
            degrees.fill(f64::NAN);
            derivatives.fill(f64::NAN);
            return;
        }
        let mut sum = 0.0;
        let mut sum_derivative = 0.0;
        for ((mu, dmu), term) in degrees
            .iter_mut()
            .zip(derivatives.iter_mut())
            .zip(&self.terms)
        {
            *mu = term.value(z);
            *dmu = term.derivative(z);
            sum += *mu;
            sum_derivative += *dmu;
        }
        if sum > 0.0 {
            let inv = 1.0 / sum;
            for (mu, dmu) in degrees.iter_mut().zip(derivatives.iter_mut()) {
                *mu *= inv;
                *dmu = (*dmu - *mu * sum_derivative) * inv;
            }
        } else {
            let nearest = self.nearest_term(z);
            degrees.fill(0.0);
            derivatives.fill(0.0);
            degrees[nearest] = 1.0;
        }
    }
}

impl TryFrom<Vec<Membership>> for Partition {
    type Error = FuzzyError;
    fn try_from(terms: Vec<Membership>) -> Result<Self, FuzzyError> {
        Self::new(terms)
    }
}

impl From<Partition> for Vec<Membership> {
    fn from(partition: Partition) -> Self {
        partition.terms
    }
}

/// Equidistant points with the first on `min` and the last on `max` (the midpoint for one).
fn equidistant(min: f64, max: f64, n: usize) -> Result<impl Iterator<Item = f64>, FuzzyError> {
    if n == 0 {
        return Err(FuzzyError::NoTerms);
    }
    if !(min.is_finite() && max.is_finite() && min < max) {
        return Err(FuzzyError::InvalidInterval { min, max });
    }
    let step = if n > 1 {
        (max - min) / (n - 1) as f64
    } else {
        0.0
    };
    Ok((0..n).map(move |a| {
        if n == 1 {
            0.5 * (min + max)
        } else if a + 1 == n {
            max
        } else {
            min + a as f64 * step
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equidistant_centres_sit_on_the_ends() {
        let p =
            Partition::gaussian_equidistant(-std::f64::consts::PI, std::f64::consts::PI, 9, 0.1)
                .unwrap();
        let centers: Vec<f64> = p
            .terms()
            .iter()
            .map(|t| match t {
                Membership::Gaussian { center, .. } => *center,
                _ => unreachable!(),
            })
            .collect();
        assert_eq!(centers[0], -std::f64::consts::PI);
        assert_eq!(centers[8], std::f64::consts::PI);
        assert!((centers[4]).abs() < 1e-15);
    }

    #[test]
    fn construction_errors_name_the_problem() {
        assert_eq!(
            Partition::gaussian_equidistant(0.0, 1.0, 0, 0.1),
            Err(FuzzyError::NoTerms)
        );
        assert_eq!(
            Partition::gaussian_equidistant(1.0, 1.0, 3, 0.1),
            Err(FuzzyError::InvalidInterval { min: 1.0, max: 1.0 })
        );
        assert_eq!(
            Partition::gaussian_equidistant(2.0, 1.0, 3, 0.1),
            Err(FuzzyError::InvalidInterval { min: 2.0, max: 1.0 })
        );
        assert_eq!(
            Partition::gaussian_equidistant(0.0, 1.0, 3, -0.1),
            Err(FuzzyError::InvalidWidth(-0.1))
        );
        assert_eq!(Partition::new(vec![]), Err(FuzzyError::NoTerms));
        let err =
            serde_json::from_str::<Partition>(r#"[{"kind":"gaussian","center":0.0,"width":0.0}]"#)
                .unwrap_err();
        assert!(err.to_string().contains("width"), "{err}");
    }

    #[test]
    fn far_outside_the_nearest_term_takes_all() {
        let p = Partition::gaussian_equidistant(-1.0, 1.0, 5, 0.01).unwrap();
        let (mut w, mut d) = ([0.0; 5], [0.0; 5]);
        for z in [-1e6, 50.0, 1e300] {
            p.normalized_degrees(z, &mut w, &mut d);
            let edge = if z < 0.0 { 0 } else { 4 };
            assert_eq!(w[edge], 1.0, "z = {z}: {w:?}");
            assert!(d.iter().all(|x| x.is_finite() && x.abs() < 1e-12), "{d:?}");
        }
        let t = Partition::triangular_equidistant(-1.0, 1.0, 3).unwrap();
        let (mut w, mut d) = ([0.0; 3], [0.0; 3]);
        t.normalized_degrees(7.0, &mut w, &mut d);
        assert_eq!(w, [0.0, 0.0, 1.0]);
        assert_eq!(d, [0.0; 3]);
    }

    #[test]
    fn ruspini_triangles_need_no_normalisation() {
        let t = Partition::triangular_equidistant(0.0, 4.0, 5).unwrap();
        let mut raw = [0.0; 5];
        t.degrees(1.25, &mut raw);
        assert!((raw.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!((raw[1] - 0.75).abs() < 1e-15 && (raw[2] - 0.25).abs() < 1e-15);
    }
}
