//! The learner on the paper's arm with the paper's PD: after a modest number of seeded
//! learning trials the greedy compensated loop beats the PD alone by a clear margin.

use std::f64::consts::{FRAC_PI_2, PI};

use mlac_core::{Learner, LearnerConfig, paper_reward};
use nominal_control::{Controller, Pd, compose};
use plant_arm::{Arm, Plant, Rk4, wrap_angle};

/// Samples per trial: 1.8 s at T_s = 0.03 s.
const SAMPLES: usize = 60;

/// Cumulative reward of one greedy trial from [π, 0]; `learner = None` is the PD alone.
fn greedy_trial(arm: &Arm, rk4: &Rk4, mut learner: Option<&mut Learner>, reference: f64) -> f64 {
    let (mut pd, r) = (Pd::paper(), [reference, 0.0]);
    let mut x = [PI, 0.0];
    let mut total = 0.0;
    for _ in 0..SAMPLES {
        let compensation = learner.as_deref_mut().map_or(0.0, |l| l.greedy(&x));
        let input = compose(pd.control(&x, &r), compensation, arm.input_limits());
        x = rk4.step(arm, &x, input.applied);
        total += paper_reward(wrap_angle(x[0] - reference));
    }
    total
}

/// One learning trial (Algorithm 1 in the loop) at `reference`.
fn learning_trial(arm: &Arm, rk4: &Rk4, learner: &mut Learner, reference: f64) {
    let (mut pd, r) = (Pd::paper(), [reference, 0.0]);
    let mut x = [PI, 0.0];
    let mut compensation = learner.begin_trial(&x, &r).expect("finite start");
    for _ in 0..SAMPLES {
        let input = compose(pd.control(&x, &r), compensation, arm.input_limits());
        x = rk4.step(arm, &x, input.applied);
        compensation = learner
            .step(&x, &r, input.applied_compensation)
            .expect("learning stays finite");
    }
}

#[test]
fn greedy_reward_at_half_pi_beats_the_pd_after_learning() {
    let (arm, rk4) = (Arm::paper(), Rk4::paper());
    let mut learner = Learner::new(LearnerConfig::paper(), 2026).expect("paper preset is valid");
    let pd_alone = greedy_trial(&arm, &rk4, None, FRAC_PI_2);
    let before = greedy_trial(&arm, &rk4, Some(&mut learner), FRAC_PI_2);
    // The actor starts at zero: before learning the compensated loop is the PD.
    assert_eq!(before.to_bits(), pd_alone.to_bits());
    // References cycle over [0, π] deterministically (the seeded learner supplies the noise).
    for trial in 0..150 {
        let reference = PI * ((trial as f64 * 0.618_034) % 1.0);
        learning_trial(&arm, &rk4, &mut learner, reference);
    }
    let after = greedy_trial(&arm, &rk4, Some(&mut learner), FRAC_PI_2);
    eprintln!("greedy reward at pi/2 after 150 trials: MLAC {after:.2}, PD alone {pd_alone:.2}");
    // Out of a maximum of 60: the PD alone scores about 8 here, its steady-state error being
    // about 0.64 rad. "A clear margin" is asked for as at least 20 points more.
    assert!(
        after > pd_alone + 20.0,
        "greedy MLAC {after:.2} vs PD {pd_alone:.2}"
    );
}
