//! Shared by the tests and benchmarks that run perception on frames
//! rendered by afford-sim: the sensor part of a simulator frame in this
//! crate's types (intrinsics, extrinsics, depth). Ground truth stays out.

#![allow(dead_code)] // each test or bench uses its own subset

use afford_perception::cloud::{DepthImage, Intrinsics, Rigid};
use afford_sim::sensor::Frames;

/// The workspace root (scenes/ and assets/ are there).
pub fn workspace() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The camera's pinhole intrinsics.
pub fn intrinsics(f: &Frames) -> Intrinsics {
    let i = f.camera.intrinsics;
    Intrinsics {
        width: i.width,
        height: i.height,
        fx: i.fx,
        fy: i.fy,
        cx: i.cx,
        cy: i.cy,
    }
}

/// The frame's depth image (panics if the camera has none: test input).
pub fn depth(f: &Frames) -> DepthImage {
    let d = f.depth.as_ref().expect("depth");
    DepthImage::new(d.width, d.height, d.data.clone()).expect("depth")
}

/// Depth, intrinsics and the camera-to-table extrinsics of a frame.
pub fn sensor_inputs(f: &Frames) -> (DepthImage, Intrinsics, Rigid) {
    (depth(f), intrinsics(f), Rigid(f.camera.camera_to_world))
}
