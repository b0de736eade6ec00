//! Synthetic human bodies with exact ground truth.
