//! One sample of the arm: zero-order hold plus RK4 with the default
//! substeps, and with a few other substep counts for ratios measured in the
//! same run.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use plant_arm::{Arm, DEFAULT_SUBSTEPS, PAPER_SAMPLE_PERIOD, Rk4};

fn arm_rk4_step(c: &mut Criterion) {
    let arm = Arm::paper();
    // Mid-swing state and an unsaturated voltage: a typical sample.
    let state = [2.0, -8.0];
    let voltage = -3.5;
    let mut group = c.benchmark_group("arm_rk4_step");
    for substeps in [
        1,
        DEFAULT_SUBSTEPS / 2,
        DEFAULT_SUBSTEPS,
        4 * DEFAULT_SUBSTEPS,
    ] {
        let rk4 = Rk4::new(PAPER_SAMPLE_PERIOD, substeps).expect("valid integrator");
        group.bench_function(format!("substeps={substeps}"), |bencher| {
            bencher.iter(|| rk4.step(black_box(&arm), black_box(&state), black_box(voltage)));
        });
    }
    group.finish();
}

criterion_group!(benches, arm_rk4_step);
criterion_main!(benches);
