//! Criterion bench of one full learning experiment with the paper's configuration: 400
//! learning trials of 60 samples, the paired PD on the same references and the greedy
//! evaluations every 20 trials at the six evaluation references.

use criterion::{Criterion, criterion_group, criterion_main};
use experiment_runner::{ExperimentConfig, NoObserver, Setup, run_experiment};

fn full_experiment(c: &mut Criterion) {
    let setup = match Setup::new(ExperimentConfig::paper()) {
        Ok(setup) => setup,
        Err(error) => panic!("the paper preset must be valid: {error}"),
    };
    let settings = &setup.config().experiment;
    let name = format!(
        "experiment/paper_{}trials_x{}samples_greedy_every{}_at{}refs",
        settings.trials,
        setup.trial_samples(),
        settings.eval_interval,
        settings.greedy_references.len()
    );
    let mut group = c.benchmark_group("experiment");
    group.sample_size(10);
    group.bench_function(name.trim_start_matches("experiment/"), |bencher| {
        bencher.iter(|| {
            run_experiment(&setup, 0, &NoObserver).map(|outcome| outcome.record.mlac_rewards.len())
        })
    });
    group.finish();
}

criterion_group!(benches, full_experiment);
criterion_main!(benches);
