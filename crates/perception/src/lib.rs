//! # afford-perception
//!
//! Perception of B. Ridge's push rigs (thesis Sec. 6.2, "Visual Feature
//! Extraction") from sensor data only: colour and depth images with the
//! cameras' intrinsics and extrinsics, exactly what a real camera driver
//! gives. The simulator's ground truth never enters this crate; it is used in
//! the tests to measure how good the perception is.
//!
//! Modules so far:
//! * [`cloud`] — point clouds from depth + pinhole intrinsics, into the table
//!   frame with the extrinsics; PLY in and out.
//! * [`plane`] — seeded RANSAC table-plane fit with least-squares refinement
//!   and inlier removal (Alg. 6, Sec. 6.2.1.1).
//! * [`cluster`] — mean-shift clustering keeping the largest cluster (Sec. 6.2.1.1).
//! * [`shape2d`] — the nine 2-D shape features O^a (Sec. 6.2.1.2) with
//!   scikit-image `regionprops` definitions.
//! * [`quadric`] — the quadric fit of Eq. 6.1 and its principal curvatures.
//! * [`features`] — named feature vectors (`O3b`, `E12b`, …).
//! * [`trajectory`] — a tracked object's trajectory.

pub mod cloud;
pub mod cluster;
pub mod error;
pub mod features;
pub mod plane;
pub mod quadric;
pub mod shape2d;
pub mod trajectory;

pub use error::{PerceptionError, Result};
