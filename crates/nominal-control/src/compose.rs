//! Nominal voltage plus additive compensation, then the actuator.

use plant_arm::clamp_input;
use serde::Serialize;

/// What happened to one sample's input on its way to the actuator.
///
/// Invariants: `requested = nominal + compensation`; `applied` is `requested`
/// clamped to the limits (a NaN request is applied as 0 V, clamped, as
/// [`plant_arm::Plant::saturate`] does); `applied_compensation = applied -
/// nominal`. All in V.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AppliedInput {
    /// The nominal controller's unsaturated voltage, V.
    pub nominal: f64,
    /// The compensation added to it (for instance actor output plus
    /// exploration), V.
    pub compensation: f64,
    /// `nominal + compensation`, V.
    pub requested: f64,
    /// What the actuator delivers: `requested` clamped to the limits, V.
    pub applied: f64,
    /// The compensation that actually reached the plant, `applied - nominal`,
    /// V: what a process model of the plant must be fed, since it is what
    /// the plant saw.
    pub applied_compensation: f64,
    /// True when `applied` differs from `requested` (the actuator clipped,
    /// or the request was NaN).
    pub clipped: bool,
}

/// Adds `compensation` to `nominal` and saturates the sum to
/// `limits = (min, max)` (V) with [`plant_arm::clamp_input`], the same rule
/// as the plant's actuator, so passing `applied` to `Rk4::step` changes
/// nothing further. Never panics.
#[must_use]
pub fn compose(nominal: f64, compensation: f64, limits: (f64, f64)) -> AppliedInput {
    let requested = nominal + compensation;
    let applied = clamp_input(requested, limits);
    AppliedInput {
        nominal,
        compensation,
        requested,
        applied,
        applied_compensation: applied - nominal,
        clipped: applied != requested,
    }
}

#[cfg(test)]
mod tests {
    use plant_arm::{Arm, Plant};
    use proptest::prelude::*;

    use super::*;

    #[test]
    fn inside_the_limits_nothing_is_clipped() {
        let input = compose(3.0, -1.5, (-10.0, 10.0));
        assert_eq!(
            input,
            AppliedInput {
                nominal: 3.0,
                compensation: -1.5,
                requested: 1.5,
                applied: 1.5,
                applied_compensation: -1.5,
                clipped: false,
            }
        );
    }

    #[test]
    fn clipping_reduces_the_applied_compensation() {
        let input = compose(8.0, 4.0, (-10.0, 10.0));
        assert_eq!((input.requested, input.applied), (12.0, 10.0));
        assert_eq!(input.applied_compensation, 2.0);
        assert!(input.clipped);
        // The nominal alone saturates: the compensation is entirely lost.
        let input = compose(-13.0, -2.0, (-10.0, 10.0));
        assert_eq!((input.applied, input.applied_compensation), (-10.0, 3.0));
    }

    #[test]
    fn nan_request_is_applied_as_zero_and_flagged() {
        let input = compose(f64::NAN, 1.0, (-10.0, 10.0));
        assert_eq!(input.applied, 0.0);
        assert!(input.clipped);
    }

    proptest! {
        #[test]
        fn applied_matches_the_plant_actuator(
            nominal in -30.0..30.0f64,
            compensation in -30.0..30.0f64,
        ) {
            let arm = Arm::paper();
            let input = compose(nominal, compensation, arm.input_limits());
            prop_assert_eq!(input.applied, arm.saturate(nominal + compensation));
            prop_assert!((-10.0..=10.0).contains(&input.applied));
            prop_assert_eq!(input.clipped, (nominal + compensation).abs() > 10.0);
            prop_assert!((input.nominal + input.applied_compensation - input.applied).abs() < 1e-12);
        }
    }
}
