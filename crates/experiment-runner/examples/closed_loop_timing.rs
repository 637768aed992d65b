//! Times the closed loop of learning trials (PD, compensation with exploration, saturation, one
//! plant sample, the learner's update and the reward per sample; the loop `mlac bench` times)
//! for comparing two builds on a shared host, whose speed changes from one minute to the next:
//! each run takes a fraction of a second, so runs of two binaries interleaved one by one see
//! the same host.
//!
//! ```sh
//! cargo build --release -p experiment-runner --example closed_loop_timing
//! target/release/examples/closed_loop_timing 3      # repetitions of 200 trials
//! ```
//!
//! Prints the median over the repetitions of µs per sample (each repetition's wall time over
//! its completed samples; `mlac bench` reports the median over trials instead), and on stderr
//! the trials in which the learner diverged, if any.

use std::process::ExitCode;

use experiment_runner::{ExperimentConfig, Setup, time_learning_trials};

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

/// The median over `repetitions` of µs per completed sample of [`TRIALS`] learning trials of
/// the paper's configuration.
fn run(repetitions: usize) -> Result<f64, Box<dyn std::error::Error>> {
    let setup = Setup::new(ExperimentConfig::paper())?;
    let mut us_per_sample = Vec::with_capacity(repetitions);
    for _ in 0..repetitions {
        let timings = time_learning_trials(&setup, TRIALS)?;
        if timings.diverged > 0 {
            eprintln!("the learner diverged in {} trials", timings.diverged);
        }
        us_per_sample.push(timings.seconds * 1e6 / timings.samples.max(1) as f64);
    }
    us_per_sample.sort_by(f64::total_cmp);
    Ok(us_per_sample[us_per_sample.len() / 2])
}
