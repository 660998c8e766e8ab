//! Umbrella package holding the workspace integration tests and benchmarks.
