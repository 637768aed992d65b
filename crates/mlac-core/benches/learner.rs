//! Criterion benches of the learner (filled in below).

fn main() {}
