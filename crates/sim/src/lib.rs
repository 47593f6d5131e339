//! # afford-sim — the simulated push rig
//!
//! A rapier3d model of the two experimental rigs of B. Ridge's thesis
//! (Sec. 6.1): a table with household objects ([`catalogue`], [`physics`]),
//! an arm loaded from URDF as a multibody that pushes them along straight
//! lines with its tool orthogonal to the table ([`arm`], [`trial`]), and
//! cameras producing what the real sensors produced ([`camera`], [`render`],
//! [`sensor`]): Flea colour video and Bumblebee 2 stereo depth for the Katana
//! setup (Sec. 6.1.1), Kinect RGB-D for the KUKA setup (Sec. 6.1.2).
//!
//! Entry points for a command-line tool are in [`capture`]
//! ([`capture::render_pre_push`], [`capture::run_trial`]) and [`output`]
//! ([`output::write_pre_push`], [`output::write_trial`]). Sensor output
//! ([`sensor::Frames`], [`capture::TrialSensors`]) and ground truth
//! ([`trial::GroundTruth`], [`capture::TrialTruth`]) are separate types so a
//! perception module can be handed sensor data only.
//!
//! ```no_run
//! use afford_sim::capture::{run_trial, CaptureOptions};
//! use afford_sim::scene::Scene;
//! use afford_sim::trial::TrialRequest;
//!
//! let scene = Scene::load("scenes/kuka.toml")?;
//! let req = TrialRequest { object: "handball".into(), pose: None, push: Some("centre".into()), seed: 7 };
//! let trial = run_trial(&scene, &req, &CaptureOptions::default())?;
//! afford_sim::output::write_trial(std::path::Path::new("out/trial-7"), &trial)?;
//! println!("{:?}", trial.truth.ground.outcome);
//! # Ok::<(), afford_sim::SimError>(())
//! ```

#![warn(missing_docs)]

pub mod arm;
pub mod camera;
pub mod capture;
pub mod catalogue;
pub mod error;
pub mod imaging;
pub mod kinect;
mod normals;
pub mod output;
pub mod physics;
pub mod render;
pub mod scene;
pub mod sensor;
pub mod stereo;
pub mod trial;

pub use error::{Result, SimError};

/// The crate README's Rust examples, compiled as doctests so that they keep
/// matching the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
