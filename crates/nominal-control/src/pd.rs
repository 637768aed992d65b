//! The paper's PD controller, and the PD with exact gravity feed-forward.

use plant_arm::Arm;
use serde::{Deserialize, Serialize};

use crate::Controller;
use crate::error::{ControlError, non_negative_finite, positive_finite};

/// Gains of the PD controller. Unchecked: [`PdConfig::validate`] (called by
/// [`Pd::from_config`]) reports the first bad field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdConfig {
    /// Proportional gain Kp, V/rad. Positive.
    pub kp: f64,
    /// Derivative gain Kd, V s/rad. Non-negative.
    pub kd: f64,
}

impl PdConfig {
    /// Table 2 of the paper ("Linear Controller"): Kp = 5 V/rad,
    /// Kd = 0.5 V s/rad.
    #[must_use]
    pub fn paper() -> Self {
        Self { kp: 5.0, kd: 0.5 }
    }

    /// # Errors
    /// [`ControlError::NotPositiveFinite`] naming `kp`, or
    /// [`ControlError::NotNonNegativeFinite`] naming `kd`.
    pub fn validate(&self) -> Result<(), ControlError> {
        positive_finite("kp", self.kp)?;
        non_negative_finite("kd", self.kd)?;
        Ok(())
    }
}

/// The paper's nominal controller (Section 4):
/// `u = Kp (phi_r - phi) - Kd phi_dot`, V, unsaturated.
///
/// State and reference are `[phi, phi_dot]` and `[phi_r, 0]` (rad, rad/s);
/// the reference velocity is not used, as in the paper.
///
/// The angle error `phi_r - phi` is deliberately not wrapped into
/// `[-pi, pi)`. The arm's `phi` is a continuous angle (the plant never wraps
/// it), trials start hanging down at `phi = pi` and references lie in
/// `[0, pi]`, so the plain difference always takes the arm the same way
/// round. A wrapped error would make the PD jump by `2 pi Kp` (about 31 V)
/// whenever the error crosses `+-pi` (for reference 0, right at the start
/// position `pi`): a discontinuous controller that could reverse the swing
/// on round-off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pd {
    config: PdConfig,
}

impl Pd {
    /// A PD with gains `kp` (V/rad) and `kd` (V s/rad).
    ///
    /// # Errors
    /// See [`PdConfig::validate`].
    pub fn new(kp: f64, kd: f64) -> Result<Self, ControlError> {
        Self::from_config(PdConfig { kp, kd })
    }

    /// A PD from a (deserialised) configuration.
    ///
    /// # Errors
    /// See [`PdConfig::validate`].
    pub fn from_config(config: PdConfig) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self { config })
    }

    /// The PD of Table 2 ([`PdConfig::paper`]).
    #[must_use]
    pub fn paper() -> Self {
        Self {
            config: PdConfig::paper(),
        }
    }

    /// The validated gains.
    #[must_use]
    pub fn config(&self) -> &PdConfig {
        &self.config
    }

    /// The control law itself, for callers that hold no `&mut` (the PD has
    /// no internal state).
    #[must_use]
    pub fn voltage(&self, state: &[f64; 2], reference: &[f64; 2]) -> f64 {
        self.config.kp * (reference[0] - state[0]) - self.config.kd * state[1]
    }
}

impl Controller<2> for Pd {
    fn control(&mut self, state: &[f64; 2], reference: &[f64; 2]) -> f64 {
        self.voltage(state, reference)
    }
}

/// The PD plus the exact gravity feed-forward of the true arm:
/// `u = Kp (phi_r - phi) - Kd phi_dot + Arm::gravity_compensation_voltage(phi)`,
/// V, unsaturated.
///
/// A baseline that KNOWS the true plant (Table 1): the feed-forward cancels
/// the gravity torque `M g l sin(phi)` exactly, so the closed loop is linear,
/// `J phi_ddot + (b + K^2/R + (K/R) Kd) phi_dot + (K/R) Kp (phi - phi_r) = 0`,
/// and settles with no steady-state error wherever the actuator is not
/// saturated. It is therefore the best steady state that any compensator
/// which sees only `phi` (such as the paper's learned actor) can reach.
#[derive(Debug, Clone, PartialEq)]
pub struct PdGravityFeedForward {
    pd: Pd,
    arm: Arm,
}

impl PdGravityFeedForward {
    /// The feed-forward of `arm` added to `pd`.
    #[must_use]
    pub fn new(pd: Pd, arm: Arm) -> Self {
        Self { pd, arm }
    }

    /// Table 2's PD with the feed-forward of Table 1's arm.
    #[must_use]
    pub fn paper() -> Self {
        Self::new(Pd::paper(), Arm::paper())
    }

    /// The PD part.
    #[must_use]
    pub fn pd(&self) -> &Pd {
        &self.pd
    }

    /// The arm whose gravity is compensated.
    #[must_use]
    pub fn arm(&self) -> &Arm {
        &self.arm
    }
}

impl Controller<2> for PdGravityFeedForward {
    fn control(&mut self, state: &[f64; 2], reference: &[f64; 2]) -> f64 {
        self.pd.voltage(state, reference) + self.arm.gravity_compensation_voltage(state[0])
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use plant_arm::ArmParams;
    use proptest::prelude::*;
    use serde::de::value::{Error, MapDeserializer};

    use super::*;
    use crate::testutil::{simulate, static_pd_equilibrium};

    #[test]
    fn bad_gains_give_named_errors() {
        assert_eq!(
            Pd::new(0.0, 0.5),
            Err(ControlError::NotPositiveFinite {
                field: "kp",
                value: 0.0
            })
        );
        assert_eq!(
            Pd::new(5.0, -0.1),
            Err(ControlError::NotNonNegativeFinite {
                field: "kd",
                value: -0.1
            })
        );
        assert!(matches!(
            Pd::new(f64::INFINITY, 0.5),
            Err(ControlError::NotPositiveFinite { field: "kp", .. })
        ));
        assert_eq!(Pd::new(5.0, 0.5), Ok(Pd::paper()));
        assert_eq!(Pd::new(5.0, 0.0).map(|pd| pd.config().kd), Ok(0.0));
    }

    #[test]
    fn config_deserialises_and_rejects_unknown_fields() {
        let config = PdConfig::deserialize(MapDeserializer::<_, Error>::new(
            [("kp", 5.0), ("kd", 0.5)].into_iter(),
        ))
        .unwrap();
        assert_eq!(Pd::from_config(config), Ok(Pd::paper()));
        let error = PdConfig::deserialize(MapDeserializer::<_, Error>::new(
            [("kp", 5.0), ("kd", 0.5), ("ki", 1.0)].into_iter(),
        ))
        .unwrap_err();
        assert!(error.to_string().contains("ki"), "{error}");
    }

    #[test]
    fn pd_is_the_papers_law_without_wrapping() {
        let mut pd = Pd::paper();
        assert_eq!(pd.control(&[PI, 0.0], &[0.5, 0.0]), 5.0 * (0.5 - PI));
        assert_eq!(pd.control(&[1.0, 2.0], &[1.0, 7.0]), -1.0);
        // An arm one turn further round is a different state for the PD.
        assert_eq!(pd.control(&[2.0 * PI, 0.0], &[0.0, 0.0]), -10.0 * PI);
    }

    /// The PD settles where its stiffness balances gravity: the root of
    /// `Kp (phi_r - phi) K/R = -M g l sin(phi)`, found by bisection.
    #[test]
    fn pd_steady_state_is_the_static_equilibrium() {
        let arm = Arm::paper();
        for reference in [0.5, 1.0, PI / 2.0, 2.0, 2.5, 3.0] {
            let expected = static_pd_equilibrium(&arm, 5.0, reference);
            let response = simulate(&mut Pd::paper(), reference, 10.0);
            let (_, final_state) = response.last().copied().unwrap();
            assert!(
                (final_state[0] - expected).abs() < 1e-6,
                "reference {reference}: {} vs {expected}",
                final_state[0]
            );
            assert!(final_state[1].abs() < 1e-6);
            // PAPER-NOTES.md: tenths of a radian for mid-range references.
            if (1.0..=2.0).contains(&reference) {
                assert!(expected - reference > 0.2, "{reference}: {expected}");
            }
        }
    }

    #[test]
    fn feed_forward_removes_the_steady_state_error() {
        for reference in [0.0, 0.5, 1.0, PI / 2.0, 2.0, 2.5, 3.0] {
            let response = simulate(&mut PdGravityFeedForward::paper(), reference, 4.0);
            for (time, state) in response.iter().filter(|(time, _)| *time >= 3.0) {
                assert!(
                    (state[0] - reference).abs() < 1e-6,
                    "reference {reference} at {time} s: {}",
                    state[0]
                );
            }
        }
    }

    proptest! {
        #[test]
        fn feed_forward_is_pd_plus_gravity_compensation(
            phi in -7.0..7.0f64,
            phi_dot in -25.0..25.0f64,
            reference in 0.0..PI,
        ) {
            let arm = Arm::new(ArmParams { mass: 0.08, ..ArmParams::paper() }).unwrap();
            let pd = Pd::new(3.0, 0.2).unwrap();
            let mut controller = PdGravityFeedForward::new(pd, arm.clone());
            let state = [phi, phi_dot];
            let expected = pd.voltage(&state, &[reference, 0.0]) - (arm.params().resistance
                / arm.params().torque_constant) * arm.gravity_torque(phi);
            let voltage = controller.control(&state, &[reference, 0.0]);
            prop_assert!((voltage - expected).abs() <= 1e-12 * (1.0 + expected.abs()));
        }
    }
}
