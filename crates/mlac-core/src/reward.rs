//! The reward of the paper's arm experiment.

/// `ρ(ε) = 0.1 exp(-ε²) + 0.9 exp(-ε⁴ / 0.06)` (Sect. 4): 1 at `ε = 0`, decaying to 0; `ε` in rad.
pub fn paper_reward(error: f64) -> f64 {
    let e2 = error * error;
    0.1 * (-e2).exp() + 0.9 * (-(e2 * e2) / 0.06).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maximum_at_zero_and_symmetric() {
        assert_eq!(paper_reward(0.0), 1.0);
        assert_eq!(paper_reward(0.4), paper_reward(-0.4));
        assert!(paper_reward(0.1) < 1.0 && paper_reward(0.5) < paper_reward(0.1));
        assert!(paper_reward(10.0) < 1e-40);
    }
}
