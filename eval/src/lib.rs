//! The accuracy experiments of mocap-annotator, apart from the product: synthetic cameras
//! (the calibration experiment) and real motion capture filmed by a synthetic camera (the
//! body fit, the in-betweens, the diagnostics). The `mocap-eval` command prints their
//! tables; the accuracy tests of this package use them.

pub mod body;
pub mod calibration;
pub mod diagnose;
pub mod external;
pub mod inbetween;
pub mod prior;
