//! A quick, self-contained timing of the closed loop (`mlac bench`): medians of per-step
//! costs and the wall time of a full reproduction.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use mlac_core::Learner;
use serde::{Deserialize, Serialize};

use crate::ablation::AblationSet;
use crate::closed_loop::{ControllerKind, trial_reward};
use crate::experiment::learning_trial_counted;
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
    /// Timed learning trials in which the learner diverged (its configuration is then not one
    /// to time: each such trial counts only its completed samples, and the next trial starts a
    /// fresh learner).
    pub diverged_learning_trials: usize,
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

/// The reference of timed trial `idx`: spread over the configured range by the golden ratio.
fn timed_reference(setup: &Setup, idx: usize) -> f64 {
    let range = setup.config().experiment.reference_range;
    range.min + (range.max - range.min) * ((idx as f64 * 0.618_034) % 1.0)
}

/// The timing of a run of learning trials ([`time_learning_trials`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LearningTimings {
    /// µs per completed sample of each trial that completed at least one (in trial order).
    pub us_per_sample: Vec<f64>,
    /// Samples completed over all trials.
    pub samples: usize,
    /// Wall time of all trials, s.
    pub seconds: f64,
    /// Trials in which the learner diverged; the trial after each starts a fresh learner.
    pub diverged: usize,
}

/// Times `trials` learning trials of `setup` (the closed loop of Algorithm 1: PD, compensation
/// with exploration, saturation, one plant sample and the learner's update per sample, and
/// the trial's reward) from a learner seeded with the configuration's seed, at references
/// spread over the configured range by the golden ratio.
pub fn time_learning_trials(setup: &Setup, trials: usize) -> Result<LearningTimings, RunnerError> {
    Ok(timed_learning(setup, trials)?.0)
}

/// [`time_learning_trials`], and the learner after the last trial.
fn timed_learning(setup: &Setup, trials: usize) -> Result<(LearningTimings, Learner), RunnerError> {
    let settings = &setup.config().experiment;
    let mut learner = setup.learner(settings.seed)?;
    let mut nominal = setup.pd();
    let mut timings = LearningTimings {
        us_per_sample: Vec::with_capacity(trials),
        samples: 0,
        seconds: 0.0,
        diverged: 0,
    };
    for idx in 0..trials {
        let mut samples = 0;
        let start = Instant::now();
        let outcome = learning_trial_counted(
            setup,
            &mut learner,
            &mut nominal,
            timed_reference(setup, idx),
            &mut samples,
        );
        let seconds = start.elapsed().as_secs_f64();
        black_box(outcome.as_ref().ok());
        if samples > 0 {
            timings.us_per_sample.push(seconds * 1e6 / samples as f64);
        }
        timings.samples += samples;
        timings.seconds += seconds;
        if outcome.is_err() {
            // A diverged learner is to be discarded (`Learner::step`).
            timings.diverged += 1;
            learner = setup.learner(settings.seed)?;
        }
    }
    Ok((timings, learner))
}

/// Times the loop with `setup` and runs its full reproduction into `scratch` (which it
/// overwrites) with `jobs` threads.
pub fn run_bench(setup: &Setup, scratch: &Path, jobs: usize) -> Result<BenchReport, RunnerError> {
    let samples = setup.trial_samples() as f64;
    let settings = &setup.config().experiment;

    let (learning, learner) = timed_learning(setup, TIMED_TRIALS)?;
    let compensator = learner.compensator();
    let mut greedy = Vec::with_capacity(TIMED_TRIALS);
    for idx in 0..TIMED_TRIALS {
        let start = Instant::now();
        black_box(trial_reward(
            setup,
            ControllerKind::Mlac,
            Some(&compensator),
            timed_reference(setup, idx),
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
        us_per_learning_step: median(learning.us_per_sample),
        diverged_learning_trials: learning.diverged,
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

    use crate::ExperimentConfig;

    #[test]
    fn timed_trials_count_their_completed_samples_and_restart_a_diverged_learner() {
        let setup = Setup::new(ExperimentConfig::paper()).expect("paper setup");
        let timings = time_learning_trials(&setup, 2).expect("timed");
        assert_eq!(
            (timings.diverged, timings.samples),
            (0, 2 * setup.trial_samples())
        );
        assert_eq!(timings.us_per_sample.len(), 2);

        let mut config = ExperimentConfig::paper();
        config.learner.model.learning_rate = 1e6;
        config.learner.actor.learning_rate = 1e6;
        let setup = Setup::new(config).expect("valid, if diverging, setup");
        let timings = time_learning_trials(&setup, 3).expect("timed");
        // Each trial starts from a fresh learner, which diverges within the trial: only the
        // samples before it count. A learner kept after diverging would fail at once in the
        // next trials and give them no timing.
        assert_eq!(timings.diverged, 3);
        assert!(timings.samples > 0 && timings.samples < 3 * setup.trial_samples());
        assert_eq!(timings.us_per_sample.len(), 3);
        assert!(
            timings
                .us_per_sample
                .iter()
                .all(|us| us.is_finite() && *us > 0.0)
        );
    }

    #[test]
    fn median_of_odd_and_even_sets() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(Vec::new()).is_nan());
    }
}
