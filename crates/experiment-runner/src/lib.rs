//! experiment-runner
