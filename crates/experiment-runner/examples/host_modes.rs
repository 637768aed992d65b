//! Shows which speed the host gives a timing, round by round: a latency-bound probe (a chain of
//! dependent `sin`), the throughput-bound probe of `mlac bench`
//! ([`experiment_runner::throughput_probe_ms`]: a TD(λ)-like update over 2 400 entries, 1 000
//! times) and the closed loop of 200 learning trials (`closed_loop_timing`'s loop).
//!
//! ```sh
//! cargo build --release -p experiment-runner --example host_modes
//! target/release/examples/host_modes 30        # rounds
//! ```
//!
//! Prints one line per round: ms of the latency probe, ms of the throughput probe, µs per
//! closed-loop sample. On the shared host of `docs/performance.md` the throughput probe and the
//! closed loop slowed down together in some rounds while the latency probe did not (the
//! signature of a core shared with another tenant's work; the cause is not observable from
//! inside the machine).

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use experiment_runner::{ExperimentConfig, Setup, throughput_probe_ms, time_learning_trials};

/// Learning trials per round.
const TRIALS: usize = 200;

fn main() -> ExitCode {
    let rounds = match std::env::args().nth(1).map(|s| s.parse::<usize>()) {
        None => 20,
        Some(Ok(n)) if n > 0 => n,
        _ => {
            eprintln!("usage: host_modes [rounds ≥ 1]");
            return ExitCode::from(2);
        }
    };
    match run(rounds) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("host_modes: {error}");
            ExitCode::FAILURE
        }
    }
}

fn run(rounds: usize) -> Result<(), Box<dyn std::error::Error>> {
    let setup = Setup::new(ExperimentConfig::paper())?;
    println!("latency_ms throughput_ms closed_loop_us_per_sample");
    for _ in 0..rounds {
        let start = Instant::now();
        let mut x = 0.3_f64;
        for _ in 0..400_000 {
            x = (x + 0.5).sin();
        }
        black_box(x);
        let latency = start.elapsed().as_secs_f64() * 1e3;

        let throughput = throughput_probe_ms();

        let timings = time_learning_trials(&setup, TRIALS)?;
        let closed_loop = timings.seconds * 1e6 / timings.samples.max(1) as f64;
        println!("{latency:.2} {throughput:.2} {closed_loop:.3}");
    }
    Ok(())
}
