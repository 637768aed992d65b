//! Runs learning steps of the paper learner on the stand-in transition of the `learner` bench,
//! for instruction profiles (`valgrind --tool=callgrind`), which do not depend on the load of
//! the machine as timings do:
//!
//! ```sh
//! cargo build --release -p mlac-core --example steps
//! valgrind --tool=callgrind target/release/examples/steps 5000 1e-10   # steps, pruning tolerance
//! ```
//!
//! Prints the wall time per step (meaningless under valgrind) and the last compensation. Built
//! with the `section-timing` feature, it also prints where the time of a learning step goes:
//!
//! ```sh
//! cargo run --release -p mlac-core --features section-timing --example steps 300000 1e-10
//! ```

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use mlac_core::{Learner, LearnerConfig};

/// The `learner` bench's deterministic transition, which keeps the state in the arm's range.
fn next_state(state: &[f64; 2], compensation: f64, k: usize) -> [f64; 2] {
    let velocity =
        0.9 * state[1] - 2.0 * (state[0] - 1.2) + 0.05 * compensation + 0.1 * (k as f64).sin();
    [state[0] + 0.03 * velocity, velocity]
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let steps = args.next().map_or(Ok(10_000), |a| a.parse::<usize>());
    let tolerance = args.next().map_or(Ok(1e-10), |a| a.parse::<f64>());
    let (Ok(steps), Ok(tolerance)) = (steps, tolerance) else {
        eprintln!("usage: steps [STEPS] [PRUNING_TOLERANCE]");
        return ExitCode::from(2);
    };
    let config = LearnerConfig {
        pruning_tolerance: tolerance,
        ..LearnerConfig::paper()
    };
    let mut learner = match Learner::new(config, 42) {
        Ok(learner) => learner,
        Err(error) => {
            eprintln!("steps: {error}");
            return ExitCode::from(2);
        }
    };
    let reference = [1.2, 0.0];
    #[cfg(feature = "section-timing")]
    let _ = mlac_core::section_ticks();
    let start = Instant::now();
    let mut state = [std::f64::consts::PI, 0.0];
    let mut compensation = 0.0;
    for k in 0..steps {
        let result = if k % 60 == 0 {
            state = [std::f64::consts::PI, 0.0];
            learner.begin_trial(&state, &reference)
        } else {
            state = next_state(&state, compensation, k);
            learner.step(
                black_box(&state),
                &reference,
                compensation.clamp(-10.0, 10.0),
            )
        };
        match result {
            Ok(next) => compensation = next,
            Err(error) => {
                eprintln!("steps: step {k}: {error}");
                return ExitCode::FAILURE;
            }
        }
    }
    let per_step = start.elapsed().as_secs_f64() * 1e6 / steps.max(1) as f64;
    println!("{per_step:.3} us per step; last compensation {compensation:.6} V");
    #[cfg(feature = "section-timing")]
    {
        let ticks = mlac_core::section_ticks();
        let total: u64 = ticks.iter().sum();
        println!(
            "{:>8} {:>6}  part of a learning step (ticks per step, share)",
            "ticks", "share"
        );
        for (name, t) in mlac_core::SECTION_NAMES.iter().zip(ticks) {
            let per_step = t as f64 / steps.max(1) as f64;
            println!(
                "{per_step:>8.0} {:>5.1}%  {name}",
                100.0 * t as f64 / total.max(1) as f64
            );
        }
        println!(
            "{:>8.0} {:>5.1}%  total",
            total as f64 / steps.max(1) as f64,
            100.0
        );
    }
    ExitCode::SUCCESS
}
