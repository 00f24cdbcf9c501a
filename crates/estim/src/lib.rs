//! # hydrac-estim
//!
//! Estimation of linear plant models from input-output data. This crate owns:
//!
//! - the ARX regressor model (4-4)/(4-16)/(5-11): orders, delay, any number of inputs,
//!   an optional forcing term h, and a label per parameter;
//! - recursive least squares with a forgetting factor (3-19);
//! - Bierman's U-D factorized RLS (3-21) with the per-element cap (3-22), the chapter-6
//!   bounds on the sums of D and U, gating, and a windup guard from the literature;
//! - batch (off-line) least squares with forgetting weights, the reference for the
//!   recursive estimators;
//! - seeded excitation signals (PRBS, multi-sine).
//!
//! **Architecture invariant:** this crate knows nothing about plants, controllers or files.
//! It does no I/O, and an estimator's update allocates nothing.
