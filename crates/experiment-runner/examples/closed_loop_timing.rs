//! Times the closed loop of learning trials (PD, compensation with exploration, saturation, one
//! plant sample and the learner's update per sample) for comparing two builds on a shared host,
//! whose speed changes from one minute to the next: each run takes a fraction of a second, so
//! runs of two binaries interleaved one by one see the same host.
//!
//! ```sh
//! cargo build --release -p experiment-runner --example closed_loop_timing
//! target/release/examples/closed_loop_timing 3      # repetitions of 200 trials
//! ```
//!
//! Prints the median over the repetitions of µs per sample. Unlike `mlac bench`, it does not
//! add up the trials' rewards, and it averages each repetition's 200 trials instead of taking
//! the median over trials.

use std::process::ExitCode;
use std::time::Instant;

use experiment_runner::{ExperimentConfig, Setup};
use nominal_control::{Controller, compose};
use plant_arm::Plant;

/// Learning trials per repetition.
const TRIALS: usize = 200;

fn main() -> ExitCode {
    let repetitions = match std::env::args().nth(1).map(|s| s.parse::<usize>()) {
        None => 3,
        Some(Ok(n)) if n > 0 => n,
        _ => {
            eprintln!("usage: closed_loop_timing [repetitions ≥ 1]");
            return ExitCode::from(2);
        }
    };
    match run(repetitions) {
        Ok(us) => {
            println!("{us:.4}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("closed_loop_timing: {error}");
            ExitCode::FAILURE
        }
    }
}

/// The median over `repetitions` of µs per sample of [`TRIALS`] learning trials of the paper's
/// configuration (a diverged trial ends early; its samples are not counted).
fn run(repetitions: usize) -> Result<f64, Box<dyn std::error::Error>> {
    let setup = Setup::new(ExperimentConfig::paper())?;
    let (arm, integrator) = (setup.arm(), setup.integrator());
    let limits = arm.input_limits();
    let range = setup.config().experiment.reference_range;
    let mut timings = Vec::with_capacity(repetitions);
    for _ in 0..repetitions {
        let mut learner = setup.learner(setup.config().experiment.seed)?;
        let mut pd = setup.pd();
        let mut samples = 0usize;
        let start = Instant::now();
        for idx in 0..TRIALS {
            let reference = range.min + (range.max - range.min) * ((idx as f64 * 0.618_034) % 1.0);
            let reference_state = [reference, 0.0];
            pd.reset();
            let mut state = setup.config().experiment.initial_state;
            let mut compensation = learner.begin_trial(&state, &reference_state)?;
            for _ in 0..setup.trial_samples() {
                let input = compose(pd.control(&state, &reference_state), compensation, limits);
                let next = integrator.step(arm, &state, input.applied);
                match learner.step(&next, &reference_state, input.applied_compensation) {
                    Ok(next_compensation) => compensation = next_compensation,
                    Err(_) => break,
                }
                state = next;
                samples += 1;
            }
        }
        timings.push(start.elapsed().as_secs_f64() * 1e6 / samples.max(1) as f64);
    }
    timings.sort_by(f64::total_cmp);
    Ok(timings[timings.len() / 2])
}
