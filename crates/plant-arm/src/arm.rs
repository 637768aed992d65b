//! The 1-DOF robot arm under gravity, eq. (11) of the paper.

use serde::{Deserialize, Serialize};

use crate::Plant;
use crate::error::{PlantError, finite, non_negative_finite, positive_finite};

/// Physical parameters of the arm and its DC motor, SI units.
///
/// Unchecked: [`ArmParams::validate`] (called by [`Arm::new`]) turns it into a
/// checked [`Arm`] or a [`PlantError`] naming the bad field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmParams {
    /// Arm inertia J about the joint, kg m^2. Positive.
    pub inertia: f64,
    /// Arm mass M, kg. Non-negative (zero removes gravity).
    pub mass: f64,
    /// Distance l from the joint to the centre of mass, m. Positive.
    pub length: f64,
    /// Gravitational acceleration g, m/s^2. Finite, any sign.
    pub gravity: f64,
    /// Viscous damping b of the joint, N m s. Non-negative.
    pub damping: f64,
    /// Motor torque constant K, N m / A (equal to the back-EMF constant,
    /// V s / rad, in SI). Positive.
    pub torque_constant: f64,
    /// Rotor resistance R, ohm. Positive.
    pub resistance: f64,
    /// Actuator limit: the applied voltage is clipped to
    /// `[-voltage_limit, voltage_limit]`, V. Positive.
    pub voltage_limit: f64,
}

impl ArmParams {
    /// Table 1 of the paper, with the +-10 V voltage limit of Section 4.
    #[must_use]
    pub fn paper() -> Self {
        Self {
            inertia: 1.91e-4,
            mass: 5.50e-2,
            length: 4.20e-2,
            gravity: 9.81,
            damping: 3e-6,
            torque_constant: 5.36e-2,
            resistance: 9.50,
            voltage_limit: 10.0,
        }
    }

    /// Checks every field; the first bad one is reported.
    ///
    /// # Errors
    /// [`PlantError::NotPositiveFinite`] for `inertia`, `length`,
    /// `torque_constant`, `resistance` or `voltage_limit`;
    /// [`PlantError::NotNonNegativeFinite`] for `mass` or `damping`;
    /// [`PlantError::NotFinite`] for `gravity`; [`PlantError::DerivedOutOfRange`] if the
    /// fields are valid one by one but a coefficient of eq. (11) (`M g l`, `K/R`,
    /// `b + K^2/R`, each divided by `J`) overflows, or `K/R` has no finite reciprocal.
    pub fn validate(&self) -> Result<(), PlantError> {
        positive_finite("inertia", self.inertia)?;
        non_negative_finite("mass", self.mass)?;
        positive_finite("length", self.length)?;
        finite("gravity", self.gravity)?;
        non_negative_finite("damping", self.damping)?;
        positive_finite("torque_constant", self.torque_constant)?;
        positive_finite("resistance", self.resistance)?;
        positive_finite("voltage_limit", self.voltage_limit)?;
        let Coefficients {
            gravity_amplitude,
            friction,
            motor_gain,
        } = self.coefficients();
        for (quantity, value) in [
            ("mass * gravity * length", gravity_amplitude),
            ("torque_constant / resistance", motor_gain),
            ("damping + torque_constant^2 / resistance", friction),
            (
                "mass * gravity * length / inertia",
                gravity_amplitude / self.inertia,
            ),
            (
                "(torque_constant / resistance) / inertia",
                motor_gain / self.inertia,
            ),
            (
                "(damping + torque_constant^2 / resistance) / inertia",
                friction / self.inertia,
            ),
        ] {
            if !value.is_finite() {
                return Err(PlantError::DerivedOutOfRange {
                    quantity,
                    value,
                    problem: "not finite",
                });
            }
        }
        if !(motor_gain > 0.0 && (1.0 / motor_gain).is_finite()) {
            return Err(PlantError::DerivedOutOfRange {
                quantity: "torque_constant / resistance",
                value: motor_gain,
                problem: "too small for a finite reciprocal",
            });
        }
        Ok(())
    }
}

/// The coefficients of eq. (11) the arm derives from its parameters.
struct Coefficients {
    /// M g l, N m.
    gravity_amplitude: f64,
    /// b + K^2/R, N m s.
    friction: f64,
    /// K/R, N m / V.
    motor_gain: f64,
}

impl ArmParams {
    fn coefficients(&self) -> Coefficients {
        let motor_gain = self.torque_constant / self.resistance;
        Coefficients {
            gravity_amplitude: self.mass * self.gravity * self.length,
            friction: self.damping + self.torque_constant * motor_gain,
            motor_gain,
        }
    }
}

/// The 1-DOF robot arm of Section 4, eq. (11):
///
/// `J phi_ddot = M g l sin(phi) - (b + K^2/R) phi_dot + (K/R) v`.
///
/// State `[phi, phi_dot]`: `phi` in rad, measured clockwise from upright
/// (`0` upright, `pi` hanging down), `phi_dot` in rad/s. Input: motor voltage
/// `v` in V, limited to `[-voltage_limit, voltage_limit]` by
/// [`Plant::saturate`]. The plant never wraps `phi`: it is a continuous
/// angle, use [`crate::wrap_angle`] to display it.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    params: ArmParams,
    /// M g l, N m.
    gravity_amplitude: f64,
    /// b + K^2/R: viscous plus back-EMF friction, N m s.
    friction: f64,
    /// K/R, N m / V.
    motor_gain: f64,
    /// The coefficients over J, from which the acceleration is computed.
    per_inertia: PerInertia,
}

/// The coefficients of eq. (11) divided by the inertia J.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PerInertia {
    /// M g l / J, 1/s^2.
    gravity: f64,
    /// (b + K^2/R) / J, 1/s.
    friction: f64,
    /// (K/R) / J, rad/(V s^2).
    motor_gain: f64,
}

impl Arm {
    /// A checked arm.
    ///
    /// # Errors
    /// Whatever [`ArmParams::validate`] reports.
    pub fn new(params: ArmParams) -> Result<Self, PlantError> {
        params.validate()?;
        Ok(Self::from_checked(params))
    }

    /// The arm of Table 1 ([`ArmParams::paper`]).
    #[must_use]
    pub fn paper() -> Self {
        Self::from_checked(ArmParams::paper())
    }

    fn from_checked(params: ArmParams) -> Self {
        debug_assert!(params.validate().is_ok());
        let Coefficients {
            gravity_amplitude,
            friction,
            motor_gain,
        } = params.coefficients();
        let inertia = params.inertia;
        Self {
            params,
            gravity_amplitude,
            friction,
            motor_gain,
            per_inertia: PerInertia {
                gravity: gravity_amplitude / inertia,
                friction: friction / inertia,
                motor_gain: motor_gain / inertia,
            },
        }
    }

    /// The validated parameters.
    #[must_use]
    pub fn params(&self) -> &ArmParams {
        &self.params
    }

    /// Gravity torque `M g l sin(phi)` at angle `phi` (rad), N m. Positive
    /// torque accelerates `phi` upwards, i.e. away from upright for
    /// `phi` in `(0, pi)`.
    #[must_use]
    pub fn gravity_torque(&self, phi: f64) -> f64 {
        self.gravity_amplitude * phi.sin()
    }

    /// The exact gravity feed-forward `-(R/K) M g l sin(phi)`, V: the voltage
    /// that holds the arm at rest at `phi` (rad). About `-4.0 sin(phi)` V for
    /// Table 1. Unsaturated.
    #[must_use]
    pub fn gravity_compensation_voltage(&self, phi: f64) -> f64 {
        -self.gravity_torque(phi) / self.motor_gain
    }

    /// Motor gain `K/R`: torque per volt at standstill, N m / V.
    #[must_use]
    pub fn motor_gain(&self) -> f64 {
        self.motor_gain
    }

    /// Total viscous friction `b + K^2/R` (joint damping plus back-EMF), N m s.
    #[must_use]
    pub fn friction(&self) -> f64 {
        self.friction
    }

    /// Mechanical energy `J phi_dot^2 / 2 + M g l cos(phi)`, J, relative to the
    /// horizontal. Conserved when friction is zero and no voltage is applied.
    #[must_use]
    pub fn mechanical_energy(&self, state: &[f64; 2]) -> f64 {
        0.5 * self.params.inertia * state[1] * state[1] + self.gravity_amplitude * state[0].cos()
    }

    /// `phi_ddot` of eq. (11), rad/s^2, from `sin(phi)`, `phi_dot` (rad/s) and the voltage
    /// `input` (V), with the coefficients divided by J once.
    #[inline(always)]
    fn acceleration(&self, sin_phi: f64, phi_dot: f64, input: f64) -> f64 {
        let PerInertia {
            gravity,
            friction,
            motor_gain,
        } = self.per_inertia;
        gravity * sin_phi - friction * phi_dot + motor_gain * input
    }
}

impl Plant<2> for Arm {
    fn derivative(&self, state: &[f64; 2], input: f64) -> [f64; 2] {
        let [phi, phi_dot] = *state;
        [phi_dot, self.acceleration(phi.sin(), phi_dot, input)]
    }

    fn input_limits(&self) -> (f64, f64) {
        (-self.params.voltage_limit, self.params.voltage_limit)
    }

    /// The stages of [`crate::rk4_steps`], with the sine at each stage's angle `phi + d` from
    /// `sin(phi)` and `cos(phi)` by angle addition (short series for `|d| <= 0.25` rad,
    /// [`f64::sin_cos`] beyond): one `sin_cos` per sample, and no stage waits on a `sin` call of
    /// its own. The results differ from the provided method's in rounding only (the tests
    /// `rk4_steps_match_the_provided_stages*` and `rotated_is_the_sine_and_cosine_of_the_sum`).
    fn rk4_steps(&self, state: &[f64; 2], input: f64, h: f64, substeps: usize) -> [f64; 2] {
        let acceleration = |sin: f64, velocity: f64| self.acceleration(sin, velocity, input);
        let (half_h, sixth_h) = (0.5 * h, h / 6.0);
        let [mut phi, mut w] = *state;
        let (mut sin, mut cos) = phi.sin_cos();
        for _ in 0..substeps {
            let a1 = acceleration(sin, w);
            let w2 = w + half_h * a1;
            let a2 = acceleration(rotated(phi, sin, cos, half_h * w).0, w2);
            let w3 = w + half_h * a2;
            let a3 = acceleration(rotated(phi, sin, cos, half_h * w2).0, w3);
            let w4 = w + h * a3;
            let a4 = acceleration(rotated(phi, sin, cos, h * w3).0, w4);
            let d = sixth_h * (w + 2.0 * (w2 + w3) + w4);
            (sin, cos) = rotated(phi, sin, cos, d);
            phi += d;
            w += sixth_h * (a1 + 2.0 * (a2 + a3) + a4);
        }
        [phi, w]
    }
}

/// `(sin, cos)` of `phi + d` from `sin = sin(phi)` and `cos = cos(phi)`: for `|d| <= 0.25` rad
/// by angle addition, `sin(phi + d) = sin + (cos sin(d) - sin (1 - cos(d)))`, with `sin(d)` and
/// `1 - cos(d)` from their Taylor series to the terms in `d^13` and `d^12` (the first terms
/// left out are below 3e-21 of `|d|` and 5e-20); beyond, or for a non-finite `d`, by
/// [`f64::sin_cos`] of `phi + d`.
#[inline(always)]
fn rotated(phi: f64, sin: f64, cos: f64, d: f64) -> (f64, f64) {
    if d.abs() <= 0.25 {
        let t = d * d;
        let t2 = t * t;
        // (sin d - d) / (d t) and (1 - cos d) / t as polynomials in t = d^2.
        let odd = (-1.0 / 6.0 + t * (1.0 / 120.0))
            + t2 * ((-1.0 / 5_040.0 + t * (1.0 / 362_880.0))
                + t2 * (-1.0 / 39_916_800.0 + t * (1.0 / 6_227_020_800.0)));
        let even = (0.5 + t * (-1.0 / 24.0))
            + t2 * ((1.0 / 720.0 + t * (-1.0 / 40_320.0))
                + t2 * (1.0 / 3_628_800.0 + t * (-1.0 / 479_001_600.0)));
        let sin_d = d + d * t * odd;
        let one_minus_cos_d = t * even;
        (
            sin + (cos * sin_d - sin * one_minus_cos_d),
            cos - (sin * sin_d + cos * one_minus_cos_d),
        )
    } else {
        (phi + d).sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use proptest::prelude::*;

    use super::*;
    use crate::{DEFAULT_SUBSTEPS, PAPER_SAMPLE_PERIOD, Rk4};

    /// The arm's own RK4 stages against the provided ones: within 2e-14 of them, relative to
    /// `1 + |x|` per state entry.
    fn stages_agree(
        state: [f64; 2],
        input: f64,
        h: f64,
        substeps: usize,
    ) -> Result<(), TestCaseError> {
        let arm = Arm::paper();
        let own = arm.rk4_steps(&state, input, h, substeps);
        let provided = crate::rk4_steps(&arm, &state, input, h, substeps);
        let difference = own
            .iter()
            .zip(&provided)
            .map(|(x, y)| (x - y).abs() / (1.0 + x.abs().max(y.abs())))
            .fold(0.0, f64::max);
        prop_assert!(
            difference < 2e-14,
            "{own:?} vs {provided:?}: {difference:e}"
        );
        Ok(())
    }

    proptest! {
        /// The arm's own stages against the provided ones (eq. (11) by `derivative`, a `sin`
        /// per stage), over states, inputs and steps wider than the benchmark's, so that both
        /// branches of `rotated` (angle steps below and above 0.25 rad) run.
        #[test]
        fn rk4_steps_match_the_provided_stages(
            phi in -20.0..20.0f64,
            velocity in -200.0..200.0f64,
            input in -10.0..10.0f64,
            h in 1e-4..0.05f64,
            substeps in 1usize..9,
        ) {
            stages_agree([phi, velocity], input, h, substeps)?;
        }

        /// The same in the benchmark's range (the paper's substep, velocities of its trials),
        /// where every stage takes the series.
        #[test]
        fn rk4_steps_match_the_provided_stages_at_the_paper_step(
            phi in -4.0..4.0f64,
            velocity in -30.0..30.0f64,
            input in -10.0..10.0f64,
        ) {
            let h = PAPER_SAMPLE_PERIOD / DEFAULT_SUBSTEPS as f64;
            stages_agree([phi, velocity], input, h, DEFAULT_SUBSTEPS)?;
        }

        /// The angle addition alone, over its whole series range.
        #[test]
        fn rotated_is_the_sine_and_cosine_of_the_sum(
            phi in -20.0..20.0f64,
            d in -0.25..=0.25f64,
        ) {
            let (sin, cos) = phi.sin_cos();
            let (own_sin, own_cos) = rotated(phi, sin, cos, d);
            let (exact_sin, exact_cos) = (phi + d).sin_cos();
            // `phi + d` itself rounds by up to half an ulp of 20 (1.8e-15).
            prop_assert!((own_sin - exact_sin).abs() < 4e-15, "{own_sin} vs {exact_sin}");
            prop_assert!((own_cos - exact_cos).abs() < 4e-15, "{own_cos} vs {exact_cos}");
        }
    }

    #[test]
    fn rotated_takes_the_series_up_to_a_quarter_radian_and_the_library_beyond() {
        for d in [0.25, -0.25, 0.0, 1e-300] {
            let (sin, cos) = rotated(1.0, 1f64.sin(), 1f64.cos(), d);
            let exact = (1.0 + d).sin_cos();
            assert!(
                (sin - exact.0).abs() < 4e-16 && (cos - exact.1).abs() < 4e-16,
                "{d}"
            );
        }
        // Beyond: exactly the library's value of the sum (the given sine and cosine unused).
        for d in [0.2500001, -3.0, f64::INFINITY] {
            let (sin, cos) = rotated(1.0, f64::NAN, f64::NAN, d);
            let exact = (1.0 + d).sin_cos();
            assert_eq!(
                (sin.to_bits(), cos.to_bits()),
                (exact.0.to_bits(), exact.1.to_bits())
            );
        }
    }

    #[test]
    fn rk4_steps_propagate_a_non_finite_state() {
        let arm = Arm::paper();
        for state in [[f64::NAN, 0.0], [0.0, f64::NAN], [f64::INFINITY, 0.0]] {
            let next = arm.rk4_steps(&state, 1.0, 0.0075, 4);
            assert!(next.iter().any(|x| x.is_nan()), "{state:?} gave {next:?}");
        }
    }

    #[test]
    fn paper_parameters_are_valid_and_match_the_notes() {
        let arm = Arm::new(ArmParams::paper()).expect("Table 1 is valid");
        assert_eq!(arm, Arm::paper());
        // PAPER-NOTES.md: M g l ~ 0.0227 N m, K/R ~ 0.00564 N m / V, and the
        // feed-forward amplitude (R/K) M g l ~ 4.0 V.
        assert!((arm.gravity_torque(PI / 2.0) - 0.022_66).abs() < 1e-5);
        assert!((arm.motor_gain() - 0.005_642).abs() < 1e-6);
        assert!((arm.gravity_compensation_voltage(PI / 2.0) + 4.016).abs() < 1e-3);
        assert_eq!(arm.input_limits(), (-10.0, 10.0));
    }

    #[test]
    fn bad_parameters_give_named_errors() {
        type Corruption = fn(&mut ArmParams);
        let cases: [(Corruption, PlantError); 9] = [
            (
                |p| p.inertia = -1.0,
                PlantError::NotPositiveFinite {
                    field: "inertia",
                    value: -1.0,
                },
            ),
            (
                |p| p.mass = -0.5,
                PlantError::NotNonNegativeFinite {
                    field: "mass",
                    value: -0.5,
                },
            ),
            (
                |p| p.length = 0.0,
                PlantError::NotPositiveFinite {
                    field: "length",
                    value: 0.0,
                },
            ),
            (
                |p| p.gravity = f64::INFINITY,
                PlantError::NotFinite {
                    field: "gravity",
                    value: f64::INFINITY,
                },
            ),
            (
                |p| p.damping = -1e-6,
                PlantError::NotNonNegativeFinite {
                    field: "damping",
                    value: -1e-6,
                },
            ),
            (
                |p| p.torque_constant = 0.0,
                PlantError::NotPositiveFinite {
                    field: "torque_constant",
                    value: 0.0,
                },
            ),
            (
                |p| p.resistance = f64::NEG_INFINITY,
                PlantError::NotPositiveFinite {
                    field: "resistance",
                    value: f64::NEG_INFINITY,
                },
            ),
            (
                |p| p.voltage_limit = -10.0,
                PlantError::NotPositiveFinite {
                    field: "voltage_limit",
                    value: -10.0,
                },
            ),
            (
                |p| p.mass = f64::INFINITY,
                PlantError::NotNonNegativeFinite {
                    field: "mass",
                    value: f64::INFINITY,
                },
            ),
        ];
        for (corrupt, expected) in cases {
            let mut params = ArmParams::paper();
            corrupt(&mut params);
            assert_eq!(Arm::new(params), Err(expected));
        }
        let mut params = ArmParams::paper();
        params.inertia = f64::NAN;
        assert!(matches!(
            Arm::new(params),
            Err(PlantError::NotPositiveFinite {
                field: "inertia",
                value
            }) if value.is_nan()
        ));
        // Valid fields whose combination overflows.
        let mut strong = ArmParams::paper();
        (strong.torque_constant, strong.resistance) = (1e200, 1e-200);
        assert_eq!(
            Arm::new(strong),
            Err(PlantError::DerivedOutOfRange {
                quantity: "torque_constant / resistance",
                value: f64::INFINITY,
                problem: "not finite"
            })
        );
        let mut light = ArmParams::paper();
        light.inertia = 1e-310;
        assert!(matches!(
            Arm::new(light),
            Err(PlantError::DerivedOutOfRange {
                quantity: "mass * gravity * length / inertia",
                ..
            })
        ));
        // A motor gain that underflows: the arm could not be driven, and the feed-forward
        // voltage would divide by zero.
        let mut weak = ArmParams::paper();
        (weak.torque_constant, weak.resistance) = (1e-200, 1e200);
        assert_eq!(
            Arm::new(weak),
            Err(PlantError::DerivedOutOfRange {
                quantity: "torque_constant / resistance",
                value: 0.0,
                problem: "too small for a finite reciprocal"
            })
        );
        let mut massless = ArmParams::paper();
        massless.mass = 0.0;
        assert_eq!(
            Arm::new(massless).map(|arm| arm.gravity_torque(1.0)),
            Ok(0.0)
        );
    }

    #[test]
    fn params_deserialize_and_reject_unknown_fields() {
        use serde::de::value::{Error, MapDeserializer};
        let fields = [
            ("inertia", 1.91e-4),
            ("mass", 5.50e-2),
            ("length", 4.20e-2),
            ("gravity", 9.81),
            ("damping", 3e-6),
            ("torque_constant", 5.36e-2),
            ("resistance", 9.50),
            ("voltage_limit", 10.0),
        ];
        let params =
            ArmParams::deserialize(MapDeserializer::<_, Error>::new(fields.into_iter())).unwrap();
        assert_eq!(params, ArmParams::paper());

        let with_typo = fields.into_iter().chain([("inertiaa", 1.0)]);
        let error =
            ArmParams::deserialize(MapDeserializer::<_, Error>::new(with_typo)).unwrap_err();
        assert!(error.to_string().contains("inertiaa"), "{error}");
    }

    #[test]
    fn gravity_compensation_holds_the_arm_at_rest() {
        let arm = Arm::paper();
        for phi in [0.3, 1.0, PI / 2.0, 2.5, 3.0] {
            let voltage = arm.gravity_compensation_voltage(phi);
            assert!(arm.derivative(&[phi, 0.0], voltage)[1].abs() < 1e-12);
        }
    }

    /// With no damping and no voltage the arm is a frictionless pendulum and
    /// its mechanical energy is an invariant. The back-EMF term K^2/R cannot
    /// be switched off with a valid torque constant, so K = 1e-9 N m/A makes
    /// it 1e-18 N m s: its dissipation (below 1e-16 W) is far below the
    /// tolerance. The swing from phi = 0.3 passes the bottom at ~14 rad/s;
    /// RK4 is not symplectic, so energy drifts as h^4: 2.8e-6 of M g l over
    /// these 6 s with the default substeps.
    #[test]
    fn unforced_undamped_arm_conserves_energy() {
        let arm = Arm::new(ArmParams {
            damping: 0.0,
            torque_constant: 1e-9,
            resistance: 1.0,
            ..ArmParams::paper()
        })
        .unwrap();
        let rk4 = Rk4::paper();
        let mut state = [0.3, 0.0];
        let initial_energy = arm.mechanical_energy(&state);
        let mut max_drift: f64 = 0.0;
        let mut max_speed: f64 = 0.0;
        for _ in 0..200 {
            state = rk4.step(&arm, &state, 0.0);
            max_drift = max_drift.max((arm.mechanical_energy(&state) - initial_energy).abs());
            max_speed = max_speed.max(state[1].abs());
        }
        assert!(max_speed > 10.0, "the test must exercise a fast swing");
        let energy_scale = arm.gravity_torque(PI / 2.0);
        assert!(
            max_drift < 5e-6 * energy_scale,
            "relative energy drift {}",
            max_drift / energy_scale
        );
    }

    /// Closed-loop PD of Table 2 (Kp = 5, Kd = 0.5), saturated at +-10 V.
    fn pd_trial(rk4: &Rk4, reference: f64, n_samples: usize) -> Vec<[f64; 2]> {
        let arm = Arm::paper();
        let mut state = [PI, 0.0];
        let mut trajectory = vec![state];
        for _ in 0..n_samples {
            let voltage = 5.0 * (reference - state[0]) - 0.5 * state[1];
            state = rk4.step(&arm, &state, voltage);
            trajectory.push(state);
        }
        trajectory
    }

    /// Largest `(angle, velocity)` error over 1.8 s closed-loop PD trials from
    /// `[pi, 0]` with `substeps`, against the same loop with 16 times more.
    fn closed_loop_error(substeps: usize) -> (f64, f64) {
        let n_samples = 60; // 1.8 s at 0.03 s
        let coarse = Rk4::new(PAPER_SAMPLE_PERIOD, substeps).unwrap();
        let fine = Rk4::new(PAPER_SAMPLE_PERIOD, 16 * substeps).unwrap();
        let (mut angle_error, mut velocity_error): (f64, f64) = (0.0, 0.0);
        for reference in [0.0, 0.5, 1.0, PI / 2.0, 2.0, 2.5, 3.0, PI] {
            let a = pd_trial(&coarse, reference, n_samples);
            let b = pd_trial(&fine, reference, n_samples);
            for (x, y) in a.iter().zip(&b) {
                angle_error = angle_error.max((x[0] - y[0]).abs());
                velocity_error = velocity_error.max((x[1] - y[1]).abs());
            }
        }
        (angle_error, velocity_error)
    }

    /// The figures quoted in the crate docs for [`DEFAULT_SUBSTEPS`].
    #[test]
    fn default_substeps_meet_1e_6_rad_in_closed_loop() {
        let (angle_error, velocity_error) = closed_loop_error(DEFAULT_SUBSTEPS);
        assert!(angle_error <= 1e-6, "angle error {angle_error:e} rad");
        // Keeps the figures in the crate docs true.
        assert!(
            (6.5e-7..7.0e-7).contains(&angle_error),
            "angle error {angle_error:e} rad: update the crate docs"
        );
        assert!(
            (5.6e-6..6.0e-6).contains(&velocity_error),
            "velocity error {velocity_error:e} rad/s: update the crate docs"
        );
        // One substep fewer would not meet 1e-6 rad.
        let (angle_error_3, _) = closed_loop_error(DEFAULT_SUBSTEPS - 1);
        assert!(angle_error_3 > 1e-6, "3 substeps: {angle_error_3:e} rad");
    }

    proptest! {
        #[test]
        fn derivative_is_equation_11(
            phi in -10.0..10.0f64,
            phi_dot in -30.0..30.0f64,
            voltage in -20.0..20.0f64,
        ) {
            let p = ArmParams::paper();
            let arm = Arm::paper();
            let expected = (p.mass * p.gravity * p.length * phi.sin()
                - (p.damping + p.torque_constant * p.torque_constant / p.resistance) * phi_dot
                + p.torque_constant / p.resistance * voltage)
                / p.inertia;
            let [velocity, acceleration] = arm.derivative(&[phi, phi_dot], voltage);
            prop_assert_eq!(velocity, phi_dot);
            prop_assert!((acceleration - expected).abs() <= 1e-12 * (1.0 + expected.abs()));
        }

        #[test]
        fn saturation_clips_to_the_voltage_limit(voltage in -1e3..1e3f64) {
            let applied = Arm::paper().saturate(voltage);
            prop_assert!((-10.0..=10.0).contains(&applied));
            if voltage.abs() <= 10.0 {
                prop_assert_eq!(applied, voltage);
            }
        }
    }
}
