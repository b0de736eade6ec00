//! Evaluation harness: metrics, reports and plots for every method on every dataset.
