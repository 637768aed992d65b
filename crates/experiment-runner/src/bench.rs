//! A quick, self-contained timing of the closed loop (`mlac bench`): medians of per-step
//! costs and the wall time of a full reproduction.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::ablation::AblationSet;
use crate::closed_loop::{ControllerKind, trial_reward};
use crate::experiment::learning_trial;
use crate::run::{RunOptions, reproduce};
use crate::stats::mean;
use crate::{NoObserver, RunnerError, Setup};

/// Trials timed for the per-step medians.
const TIMED_TRIALS: usize = 200;
/// Plant steps per timed batch.
const PLANT_BATCH: usize = 1_000;

/// What `mlac bench --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchReport {
    /// Median µs per learning step: PD, compensation with exploration, saturation, one plant
    /// sample and the learner's whole update (actor, model, all critics, traces).
    pub us_per_learning_step: f64,
    /// Median µs per greedy step: PD, learned compensation, saturation and one plant sample.
    pub us_per_greedy_step: f64,
    /// Median µs per plant sample (RK4 with the configured substeps).
    pub us_per_plant_step: f64,
    /// Wall time in s of the full reproduction (experiments, baselines, greedy evaluations,
    /// step responses, tables, figures).
    pub reproduce_wall_seconds: f64,
    /// The same without drawing the figures.
    pub reproduce_wall_seconds_without_figures: f64,
    /// Worker threads of the reproduction.
    pub jobs: usize,
    /// Experiments x trials of the reproduction.
    pub experiments: usize,
    /// Trials per experiment of the reproduction.
    pub trials: usize,
}

/// Median of a non-empty set of timings (NaN if empty).
fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    match values.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => values[n / 2],
        n => mean(&values[n / 2 - 1..=n / 2]),
    }
}

/// Times the loop with `setup` and runs its full reproduction into `scratch` (which it
/// overwrites) with `jobs` threads.
pub fn run_bench(setup: &Setup, scratch: &Path, jobs: usize) -> Result<BenchReport, RunnerError> {
    let samples = setup.trial_samples() as f64;
    let settings = &setup.config().experiment;
    let range = settings.reference_range;
    let reference_of =
        |idx: usize| range.min + (range.max - range.min) * ((idx as f64 * 0.618_034) % 1.0);

    let mut learner = setup.learner(settings.seed)?;
    let mut nominal = setup.pd();
    let mut learning = Vec::with_capacity(TIMED_TRIALS);
    for idx in 0..TIMED_TRIALS {
        let start = Instant::now();
        let reward = learning_trial(setup, &mut learner, &mut nominal, reference_of(idx));
        learning.push(start.elapsed().as_secs_f64() * 1e6 / samples);
        // A diverged learner still costs the same per step; the timing stays meaningful.
        black_box(reward.ok());
    }

    let compensator = learner.compensator();
    let mut greedy = Vec::with_capacity(TIMED_TRIALS);
    for idx in 0..TIMED_TRIALS {
        let start = Instant::now();
        black_box(trial_reward(
            setup,
            ControllerKind::Mlac,
            Some(&compensator),
            reference_of(idx),
        )?);
        greedy.push(start.elapsed().as_secs_f64() * 1e6 / samples);
    }

    let arm = setup.arm();
    let integrator = setup.integrator();
    let mut plant = Vec::with_capacity(TIMED_TRIALS);
    for _ in 0..TIMED_TRIALS {
        let mut state = settings.initial_state;
        let start = Instant::now();
        for _ in 0..PLANT_BATCH {
            state = integrator.step(arm, black_box(&state), black_box(1.0));
        }
        plant.push(start.elapsed().as_secs_f64() * 1e6 / PLANT_BATCH as f64);
        black_box(state);
    }

    let outcome = reproduce(
        setup,
        &RunOptions {
            out: scratch.to_path_buf(),
            jobs,
            resume: false,
        },
        AblationSet::None,
        &NoObserver,
    )?;
    Ok(BenchReport {
        us_per_learning_step: median(learning),
        us_per_greedy_step: median(greedy),
        us_per_plant_step: median(plant),
        reproduce_wall_seconds: outcome.summary.wall_seconds,
        reproduce_wall_seconds_without_figures: outcome.summary.wall_seconds
            - outcome.figure_seconds,
        jobs,
        experiments: settings.experiments,
        trials: settings.trials,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_sets() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(Vec::new()).is_nan());
    }
}
