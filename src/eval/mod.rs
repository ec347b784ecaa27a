//! Evaluation experiments: synthetic cameras and (as the fit lands) real motion capture
//! filmed by a synthetic camera. Shared by the `eval` command and the accuracy tests.

pub mod body;
pub mod calibration;
pub mod diagnose;
pub mod inbetween;
