//! A stand-in closed loop (a damped pendulum under a PD, explicit Euler) that moves the
//! learner's parameters away from their initial values, so the gradient checks see generic
//! parameters. It is deliberately not the paper's arm: `mlac-core` knows no plant.

use mlac_core::{Learner, LearnerConfig};

/// Runs `trials` trials of `steps` samples each and returns the learner.
pub fn trained_learner(config: LearnerConfig, seed: u64, trials: usize, steps: usize) -> Learner {
    let mut learner = Learner::new(config, seed).expect("valid config");
    for trial in 0..trials {
        let reference = [0.4 + 0.9 * trial as f64 % 2.7, 0.0];
        let mut state = [std::f64::consts::PI, 0.0];
        let mut compensation = learner.begin_trial(&state, &reference).expect("finite");
        for _ in 0..steps {
            let (state_next, nominal) = pendulum(&state, reference[0], compensation);
            let applied = (nominal + compensation).clamp(-10.0, 10.0) - nominal;
            state = state_next;
            compensation = learner.step(&state, &reference, applied).expect("finite");
        }
    }
    learner
}

/// One 0.03 s sample of a damped pendulum with a PD.
fn pendulum(state: &[f64; 2], reference: f64, compensation: f64) -> ([f64; 2], f64) {
    let nominal = 5.0 * (reference - state[0]) - 0.5 * state[1];
    let voltage = (nominal + compensation).clamp(-10.0, 10.0);
    let dt = 0.003;
    let mut x = *state;
    for _ in 0..10 {
        let acc = 120.0 * x[0].sin() - 2.0 * x[1] + 30.0 * voltage;
        x = [x[0] + dt * x[1], x[1] + dt * acc];
    }
    (x, nominal)
}
