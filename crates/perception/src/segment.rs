//! Object segmentation from a registered image + depth frame (thesis Sec.
//! 6.2.1.1): the multi-modal segmentation of Alg. 6 for the Katana/Bumblebee
//! rig, and the dominant-plane segmentation of the KUKA/Kinect rig ("the
//! *DominantPlaneSegmentation* module from the PCL library").
//!
//! [`segment`] with [`Mode::GraphCut`] runs Alg. 6:
//!
//! 1. the depth image is back-projected into the table frame and the table
//!    plane P fitted by seeded RANSAC (`Y_BR`, the plane inliers);
//! 2. the points more than [`SegmentParams::min_height`] above P (and below
//!    [`SegmentParams::max_height`], inside the optional workspace) are kept:
//!    `X_F1R = X_R \ Y_BR`; when the recording has a background depth frame
//!    of the same camera (the empty table, the arm at the push start), the
//!    points it also saw are dropped as the static scene and become
//!    background seeds ([`SegmentParams::background_depth`], not in Alg. 6);
//! 3. mean-shift with a large bandwidth θ; the largest cluster is the object,
//!    `X_F2R`. Before clustering, the points are split into regions connected
//!    on the pixel grid (neighbours closer than
//!    [`SegmentParams::link_distance`] in 3-D); regions reaching the image
//!    border are dropped (see "The arm" below) and so are specks smaller than
//!    [`SegmentParams::min_region_points`] (KUKA; the Katana rig keeps
//!    them);
//! 4. the cluster points are projected into the image through the camera
//!    (intrinsics and `world_to_camera`) as foreground seeds `S_FI`, the
//!    table points within [`SegmentParams::background_seed_height`] of P and
//!    the dropped regions as background seeds `S_BI`, and the image is cut by
//!    [`graph_cut`](crate::graphcut::graph_cut) (`Y_FI`, `Y_BI`). Pixels without depth (stereo occlusion
//!    shadows, the Kinect's depth edges), the points between the two seed
//!    heights and a band of [`SegmentParams::background_seed_gap`] pixels
//!    around the foreground seeds are unseeded: the image decides them (the
//!    bottom of an object's sides lies within the plane threshold). On the
//!    Katana rig the cut's foreground components smaller than a share of
//!    the largest are then cleared ([`SegmentParams::component_share`], not
//!    in Alg. 6: specks seeded by stereo mismatches);
//! 5. `Y_FI` is eroded by α ([`SegmentParams::erosion`]): `M_FI`; the object
//!    cloud `Y_FR` is the cluster points whose pixel is in `M_FI`;
//! 6. the correspondences `Y_FC`, `Y_BC` are the clouds' `pixels`.
//!
//! [`Mode::DominantPlane`] stops after step 3, as PCL's module does: the
//! object cloud is the cluster and the mask its pixels, closed by α.
//!
//! **The arm.** In the rendered Katana frames the arm is in view at the push
//! start, beside the object, and its points above the table outnumber the
//! object's. Only sensor data is used to reject it: the arm enters the view
//! from outside, so the regions of points above the table that reach the
//! image border ([`SegmentParams::border_margin`]) are not object hypotheses
//! (the object is placed fully in view). An optional workspace box
//! ([`Workspace`], e.g. the table top inside its rails) restricts the points
//! further. Ground truth is never used.
//!
//! The graph cut runs in a window around the foreground seeds
//! ([`SegmentParams::roi_margin`]); the window's border pixels are background.
//!
//! Measured on rendered pre-push frames of the 18 catalogue objects
//! (`tests/it/segmentation.rs`): IoU of `Y_FI` against the instance mask
//! 0.986–1.000 (Katana grey and KUKA RGB), of `M_FI` 0.92–0.98; the
//! dominant-plane mask 0.89–0.97; table normal within 0.02°; 20–30 ms per
//! 640×480 frame (`benches/segmentation.rs`).

use image::{GrayImage, RgbImage};
use imageproc::distance_transform::Norm;

use crate::cloud::{depth_to_table_cloud, DepthImage, Intrinsics, PointCloud, Rigid};
use crate::cluster::{euclidean_components, mean_shift, near_points, MeanShiftParams};
use crate::error::{PerceptionError, Result};
use crate::graphcut::{graph_cut_with_background, GraphCutParams, ImageRef, Seed, SeedMap};
use crate::plane::{ransac_plane, Plane, RansacParams};
use crate::shape2d::BinaryMask;

/// One registered sensor frame: the input `X_I`, `X_R`, `X_C` of Alg. 6.
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// Depth (m along the optical axis), the range data `X_R`.
    pub depth: &'a DepthImage,
    /// Pinhole intrinsics of the depth camera.
    pub intrinsics: &'a Intrinsics,
    /// Extrinsics: optical frame → table (world) frame.
    pub camera_to_table: &'a Rigid,
    /// The image `X_I` registered to the depth (same size): the Bumblebee's
    /// greyscale intensity or the Kinect's RGB. Needed by [`Mode::GraphCut`].
    pub image: Option<ImageRef<'a>>,
    /// The pixels the sensor saw, when the frames were remapped from a
    /// distorted lens ([`crate::undistort::field_of_view`]): a region next to
    /// a pixel outside it reaches the border of the *recorded* image, which
    /// [`SegmentParams::border_margin`] is about. `None`: every pixel (the
    /// image's own border is the sensor's).
    pub field_of_view: Option<&'a BinaryMask>,
    /// The same camera's depth of the empty scene (the trial folder's
    /// `background/`: the table without the object, the arm at the push
    /// start), registered to `depth`; used by
    /// [`SegmentParams::background_depth`]. `None`: no background frame.
    pub background: Option<&'a DepthImage>,
    /// The same camera's image of the empty scene (the trial folder's
    /// `background/`), registered to `image` and of its kind; used by the
    /// graph cut's background-difference term
    /// ([`GraphCutParams::background_weight`](crate::graphcut::GraphCutParams::background_weight)).
    /// `None`: no background image.
    pub background_image: Option<ImageRef<'a>>,
}

/// Outlier removal in the object cluster (see [`SegmentParams::outliers`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterOutliers {
    /// Points closer than this (m) are in one Euclidean component.
    pub radius: f64,
    /// Components with fewer points than this share of the largest one's
    /// are dropped (0 keeps all, 1 only the largest and its equals).
    pub min_share: f64,
}

/// Static-scene removal against a background depth frame (a step added to
/// Alg. 6's point selection, step 2; see [`SegmentParams::background_depth`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BackgroundDepth {
    /// A point above the table is static when the background frame has a
    /// depth within this distance of its own (m) at a pixel within
    /// `radius`.
    pub tolerance: f64,
    /// Half-side of the square pixel window searched in the background (L∞,
    /// pixels): stereo and Kinect depth are sparse and noisy in both frames.
    pub radius: u32,
}

/// Where [`segment_expecting`] looks for the expected object's points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExpectedScope {
    /// Every candidate: only the points near the expected object are kept,
    /// in any region; the rest (the hand beside the object, whose region
    /// the sensor's holes part from the arm's, so that it stops short of
    /// the border) is dropped as the arm.
    Everywhere,
    /// Only the regions reaching the border: of those, the points near the
    /// expected object are kept (the object the hand touches, one region
    /// with the arm); other regions are treated as in [`segment`].
    BorderRegions,
}

/// Which pipeline [`segment`] runs (Sec. 6.2.1.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Alg. 6: plane, clustering, graph cut seeded from 3-D, erosion (Katana rig).
    GraphCut,
    /// Dominant plane removal + clustering, as PCL's `DominantPlaneSegmentation`
    /// (KUKA rig, Sec. 6.2.1.1 last paragraph): no graph cut.
    DominantPlane,
}

/// An axis-aligned region of the table frame in which objects are looked for
/// (Alg. 6, step 2): e.g. the table top inside its rails.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Workspace {
    /// Minimum x, y (m).
    pub min: [f32; 2],
    /// Maximum x, y (m).
    pub max: [f32; 2],
}

impl Workspace {
    fn contains(&self, p: [f32; 3]) -> bool {
        p[0] >= self.min[0] && p[0] <= self.max[0] && p[1] >= self.min[1] && p[1] <= self.max[1]
    }
}

/// Settings of [`segment`] (Alg. 6). [`Default`] is the Katana/Bumblebee
/// rig ([`SegmentParams::katana`]); [`SegmentParams::kuka`] the Kinect rig.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentParams {
    /// Pipeline. Default [`Mode::GraphCut`].
    pub mode: Mode,
    /// Step 1: RANSAC of the table plane; its `seed` makes the segmentation
    /// deterministic. Default: threshold 5 mm (the Bumblebee's depth noise is
    /// ≈ 0.5 mm at 0.6 m; a 1 cm CD case must stay above it), 200
    /// iterations, seed 0, 2 refinement rounds.
    pub ransac: RansacParams,
    /// Step 1: RANSAC scores its hypotheses and refines the plane on every
    /// `ransac_stride`-th point (≥ 1); the inliers are then selected among
    /// all points. Default 16.
    pub ransac_stride: usize,
    /// Step 2: minimum height above the plane of object points (m). Default 6 mm.
    pub min_height: f64,
    /// Step 2: maximum height above the plane (m), the top of the workspace. Default 0.4 m.
    pub max_height: f64,
    /// Step 2: optional x–y region of the table frame. Default `None`.
    pub workspace: Option<Workspace>,
    /// Step 2 (not in Alg. 6): points above the table that the background
    /// depth frame ([`Frame::background`]) also saw, within the tolerance,
    /// are the static scene — the arm at its push-start pose, whose
    /// points reach the image border only where the sensor gave depth there
    /// — and become background seeds like the regions at the border. Only
    /// used when the frame has a background. Katana default: tolerance 6 mm
    /// (= `min_height`, so that an object's top is never within it of the
    /// table behind it), radius 2 px; KUKA: `None` (on the Kinect's dense
    /// depth the border rule suffices; see `crates/perception/README.md`).
    pub background_depth: Option<BackgroundDepth>,
    /// Step 3: pixel-grid neighbours closer than this in 3-D (m) are in one
    /// region. Default 2 cm.
    pub link_distance: f32,
    /// Step 3: the pixel-grid neighbourhood of that linking, as the largest
    /// offset in either image axis (L∞, ≥ 1): 1 links the 8 neighbours, 2
    /// also links across a one-pixel gap (a pixel without depth, or one
    /// whose noisy depth is off by more than the link distance). Katana
    /// default 1; KUKA 2, chosen on the tuning seeds 2–9 (320 trials,
    /// realistic sensors; 1, 2, 3 px: IoU ≥ 0.80 in 82.8, 100, 100 % of
    /// trials, 35, 10, 10 failures): on three of those seeds the Kinect's
    /// noise parts the arm's region at a pixel or two, and its part that
    /// does not reach the border joins the object (crate README). On the
    /// Katana tuning seeds 0–1 the three gave the same failures and IoU
    /// ≥ 0.80, so the 8-neighbours stay.
    pub link_neighbourhood: u32,
    /// Step 3: regions with a pixel within this many pixels of the image
    /// border are dropped (the arm enters the view from outside); `None`
    /// keeps them. Default `Some(2)`.
    pub border_margin: Option<u32>,
    /// Step 3, with an expected object ([`segment_expecting`]): points
    /// within this distance (m) of the expected object's points are object
    /// candidates (see [`SegmentParams::expected_scope`] for which). Default
    /// 6 mm, chosen on the KUKA tuning seeds 0–1 from 6, 10 and 15 mm (the
    /// after-push IoU median 0.969, 0.947, 0.925: the larger radii take in
    /// the hand beside the object; crate README).
    pub expected_radius: f64,
    /// Step 3, with an expected object: which candidates must lie near it.
    /// Default [`ExpectedScope::Everywhere`].
    pub expected_scope: ExpectedScope,
    /// Step 3: regions with fewer points are dropped as noise (1 keeps
    /// every region). KUKA default 30. Katana default 1,
    /// chosen on the tuning seeds 0–9 (80 trials, realistic sensors) from
    /// 30, 10, 5 and 1: IoU ≥ 0.80 in 92.5, 93.8, 95.0 and 100 % of trials
    /// (final error median 1.05, 0.89, 0.85, 0.81 cm). Block-matched
    /// stereo finds only specks of depth on a textureless face (the
    /// book's plain cover panels); dropped as noise they left the panel
    /// without a foreground seed and the cut gave it to the table (IoU
    /// 0.68–0.72), while the mean shift and the cluster-outlier step
    /// ([`SegmentParams::outliers`]) drop the specks that are not on the
    /// object (crate README).
    pub min_region_points: usize,
    /// Step 3: mean shift; the bandwidth θ is "relatively large" so that an
    /// object is one cluster. Default flat kernel, θ = 0.15 m.
    pub mean_shift: MeanShiftParams,
    /// Step 3 (not in Alg. 6): the object cluster's Euclidean components
    /// ([`crate::cluster::euclidean_components`], PCL's
    /// `EuclideanClusterExtraction`) smaller than a share of the largest are
    /// dropped: a block matcher's mismatches (a repeated label pattern
    /// matched one period off) and the arm's links over the object at the
    /// push start (block-matched where the object's print lies behind
    /// them) float centimetres off the surface, inside the mean-shift
    /// bandwidth. Default: radius 3 cm, share 0.75, chosen on the Katana
    /// tuning seeds 0–9 (80 trials, realistic sensors) from shares 0.10,
    /// 0.25, 0.50, 0.75 and 1: the object cloud's purity (share of its
    /// points on the object's true pixels) 5th percentile 0.756, 0.771,
    /// 0.900, 0.907, 0.907 — the arm's component is 27–51 % of the drink
    /// carton's own — and below 1 so that an object whose sparse stereo
    /// surface falls into components of similar size keeps them (crate
    /// README). On the KUKA tuning seeds 0–1 every setting scored the same.
    /// `None` keeps the whole cluster, as Alg. 6.
    pub outliers: Option<ClusterOutliers>,
    /// Step 3: fewest points the object cluster may have. Default 50.
    pub min_object_points: usize,
    /// Step 4: plane points at most this far from P (m) are background seeds;
    /// those between it and `min_height` are unseeded. Default 3 mm.
    pub background_seed_height: f64,
    /// Step 4: background seeds within this many pixels (L∞) of a foreground
    /// seed are unseeded, so that the image decides the object's outline
    /// there (e.g. the bottom of its sides, within `background_seed_height`
    /// of the table). Default 3.
    pub background_seed_gap: u8,
    /// Step 4 (not in Alg. 6): the pixels without depth inside the convex
    /// hull of the foreground seeds become foreground seeds. A textureless
    /// face (the Katana book's plain cover) gives block-matched stereo no
    /// depth and so no seed, and the cut then decides it by its outline
    /// alone, which a uniform patch's strong edges make cheap to cut along;
    /// the objects of the thesis are convex, so the hull of their seeds lies
    /// on them. Pixels that have depth keep their seed (a table point seen
    /// through a concave object stays background). Default `false`.
    pub hull_fill: bool,
    /// Step 4: the graph cut runs in the bounding box of the foreground seeds
    /// grown by this many pixels. Default 40.
    pub roi_margin: u32,
    /// Step 4 (not in Alg. 6): the 8-connected components of the cut's
    /// foreground `Y_FI` smaller than this share of the largest are
    /// cleared. On block-matched stereo the cut also gives the object
    /// specks around it, seeded by stereo mismatches above the table that
    /// the mean shift and the cluster-outlier step keep with the object;
    /// they leave the mask's IoU near its value without them but spread its
    /// convex hull, bounding box and perimeter, and so the 2-D features
    /// O2a, O5a and O9a of "the object region" (Sec. 6.2.1.2). `None` keeps
    /// the cut's foreground as it is, as Alg. 6. Katana default 0.2, chosen
    /// on the tuning seeds 0–9 (80 trials, realistic sensors) from none,
    /// 0.01, 0.05, 0.2 and 1: the mask's convex area over the true mask's,
    /// median (95th percentile), 1.886 (4.095), 1.091 (1.296), and 1.090
    /// (1.201) for each of 0.05, 0.2 and 1, which kept the same pixels;
    /// 0.2, between them, leaves an object whose mask the cut splits into
    /// two large parts both (crate README, "Specks of the cut"). KUKA
    /// `None` (not tried on its dense Kinect depth).
    pub component_share: Option<f32>,
    /// Step 4: graph-cut energy. Default: 8-connected, λ = 1, no data term
    /// and no background-difference term
    /// ([`GraphCutParams::background_weight`] 0: on the Katana tuning seeds
    /// it recovers the book's plain cover but gives the other objects their
    /// cast shadows, which stereo leaves without depth; crate README).
    /// The background-difference term uses [`Frame::background_image`].
    pub graph_cut: GraphCutParams,
    /// Step 5: erosion α of the foreground image (pixels, L∞ ball). In
    /// [`Mode::DominantPlane`] the radius of the closing of the cluster's
    /// pixels instead. Default 1.
    pub erosion: u8,
}

impl Default for SegmentParams {
    fn default() -> Self {
        Self::katana()
    }
}

impl SegmentParams {
    /// Katana/Bumblebee rig (Sec. 6.1.1): Alg. 6 with the graph cut on the
    /// greyscale intensity image.
    pub fn katana() -> Self {
        SegmentParams {
            mode: Mode::GraphCut,
            ransac: RansacParams {
                threshold: 0.005,
                iterations: 200,
                seed: 0,
                refine_rounds: 2,
            },
            ransac_stride: 16,
            min_height: 0.006,
            max_height: 0.4,
            workspace: None,
            background_depth: Some(BackgroundDepth {
                tolerance: 0.006,
                radius: 2,
            }),
            link_distance: 0.02,
            link_neighbourhood: 1,
            border_margin: Some(2),
            expected_radius: 0.006,
            expected_scope: ExpectedScope::Everywhere,
            min_region_points: 1,
            mean_shift: MeanShiftParams {
                bandwidth: 0.15,
                ..Default::default()
            },
            outliers: Some(ClusterOutliers {
                radius: 0.03,
                min_share: 0.75,
            }),
            min_object_points: 50,
            background_seed_height: 0.003,
            background_seed_gap: 3,
            hull_fill: false,
            roi_margin: 40,
            component_share: Some(0.2),
            graph_cut: GraphCutParams::default(),
            erosion: 1,
        }
    }

    /// KUKA/Kinect rig (Sec. 6.1.2): the Kinect's noise (σ = 1.425e-3·z² m,
    /// ≈ 2.4 mm at 1.3 m) needs a 1 cm RANSAC threshold and minimum height;
    /// the workspace is the table top of `scenes/kuka.toml` (1.0 × 1.2 m
    /// centred at (0.62, 0)) 4 cm inside its edge, which leaves out the 2 cm
    /// edge rails. Mode [`Mode::GraphCut`] on the Kinect's RGB image: the
    /// thesis used PCL's dominant-plane segmentation here
    /// ([`Mode::DominantPlane`], available by setting `mode`), but the Kinect
    /// has no depth on either side of a depth edge, so a mask made of cluster
    /// pixels misses the object's outline (IoU 0.89–0.97 against the instance
    /// masks of the catalogue, against ≥ 0.986 for Alg. 6; measured in
    /// `tests/it/segmentation.rs`).
    pub fn kuka() -> Self {
        SegmentParams {
            mode: Mode::GraphCut,
            ransac: RansacParams {
                threshold: 0.01,
                ..Self::katana().ransac
            },
            min_height: 0.01,
            // Chosen on the tuning seeds 0–1 (`tune_perception --grid
            // background`): on the dense Kinect depth the test removed no
            // failure and cost IoU (median 0.978 at radius 2, 0.997 off).
            background_depth: None,
            background_seed_height: 0.005,
            component_share: None,
            link_neighbourhood: 2,
            min_region_points: 30,
            workspace: Some(Workspace {
                min: [0.16, -0.56],
                max: [1.08, 0.56],
            }),
            ..Self::katana()
        }
    }

    fn validate(&self) -> Result<()> {
        let bad = |name: &str, v: String| Err(PerceptionError::InvalidInput(format!("segmentation: `{name}` {v}")));
        if self.ransac_stride == 0 {
            return bad("ransac_stride", "must be ≥ 1".into());
        }
        if let Some(share) = self.component_share {
            if !(0.0..=1.0).contains(&share) {
                return bad("component_share", format!("must be in [0, 1], got {share}"));
            }
        }
        if !(self.min_height.is_finite() && self.min_height >= 0.0) {
            return bad("min_height", format!("must be finite and ≥ 0, got {}", self.min_height));
        }
        if !(self.max_height.is_finite() && self.max_height > self.min_height) {
            return bad(
                "max_height",
                format!("must be finite and > min_height, got {}", self.max_height),
            );
        }
        if !(self.expected_radius.is_finite() && self.expected_radius > 0.0) {
            return bad(
                "expected_radius",
                format!("must be finite and > 0, got {}", self.expected_radius),
            );
        }
        if !(self.link_distance.is_finite() && self.link_distance > 0.0) {
            return bad("link_distance", format!("must be > 0, got {}", self.link_distance));
        }
        if !(1..=MAX_LINK_NEIGHBOURHOOD).contains(&self.link_neighbourhood) {
            return bad(
                "link_neighbourhood",
                format!(
                    "must be 1 to {MAX_LINK_NEIGHBOURHOOD} pixels, got {}",
                    self.link_neighbourhood
                ),
            );
        }
        if !(self.background_seed_height.is_finite() && self.background_seed_height >= 0.0) {
            return bad(
                "background_seed_height",
                format!("must be finite and ≥ 0, got {}", self.background_seed_height),
            );
        }
        if let Some(b) = self.background_depth {
            if !(b.tolerance.is_finite() && b.tolerance >= 0.0) {
                return bad(
                    "background_depth.tolerance",
                    format!("must be finite and ≥ 0, got {}", b.tolerance),
                );
            }
            if b.radius > 16 {
                return bad("background_depth.radius", format!("must be ≤ 16, got {}", b.radius));
            }
        }
        if let Some(o) = self.outliers {
            if !(o.radius.is_finite() && o.radius > 0.0) {
                return bad("outliers.radius", format!("must be > 0, got {}", o.radius));
            }
            if !(0.0..=1.0).contains(&o.min_share) {
                return bad("outliers.min_share", format!("must be in [0, 1], got {}", o.min_share));
            }
        }
        if let Some(w) = self.workspace {
            if !(w.min.iter().chain(&w.max).all(|x| x.is_finite()) && w.min[0] < w.max[0] && w.min[1] < w.max[1]) {
                return bad("workspace", format!("must have finite min < max, got {w:?}"));
            }
        }
        Ok(())
    }
}

/// Whether the background depth has, within `b.radius` pixels of `pixel`,
/// a depth within `b.tolerance` of the frame's own depth there.
fn seen_in_background(depth: &DepthImage, bg: &DepthImage, pixel: [u32; 2], b: BackgroundDepth) -> bool {
    let (w, h) = (depth.width, depth.height);
    let [u, v] = pixel;
    let z = depth.data[(v * w + u) as usize];
    if !z.is_finite() {
        return false;
    }
    let (u0, u1) = (u.saturating_sub(b.radius), (u + b.radius).min(w - 1));
    let (v0, v1) = (v.saturating_sub(b.radius), (v + b.radius).min(h - 1));
    (v0..=v1).any(|y| {
        bg.data[(y * w + u0) as usize..=(y * w + u1) as usize]
            .iter()
            .any(|&zb| zb.is_finite() && zb > 0.0 && f64::from((zb - z).abs()) <= b.tolerance)
    })
}

/// Output of [`segment`] (Alg. 6 output).
#[derive(Clone, Debug, PartialEq)]
pub struct Segmentation {
    /// Foreground image `Y_FI` (the graph cut's source side; in
    /// [`Mode::DominantPlane`] the cluster's pixels closed by α).
    pub mask: BinaryMask,
    /// `M_FI`: `mask` eroded by α (step 5).
    pub eroded_mask: BinaryMask,
    /// Object range data `Y_FR` (table frame, with pixels = `Y_FC`).
    pub object: PointCloud,
    /// The largest cluster `X_F2R` before the erosion (table frame).
    pub cluster: PointCloud,
    /// Background range data `Y_BR`: the table-plane inliers (table frame).
    pub background: PointCloud,
    /// Table plane P (normal up).
    pub plane: Plane,
    /// RMS distance of the plane inliers (m).
    pub plane_rms: f64,
    /// Regions above the table dropped for reaching the image border (step 3).
    pub rejected_regions: usize,
    /// Foreground and background seed counts (step 4; 0 in [`Mode::DominantPlane`]).
    pub seeds: (usize, usize),
}

/// Pixel of a table-frame point through the camera (`world_to_camera` then
/// the intrinsics), rounded; `None` behind the camera or outside the image.
/// How Alg. 6, step 4 maps 3-D points to image seeds.
pub fn project_to_pixel(p: [f32; 3], k: &Intrinsics, table_to_camera: &Rigid) -> Option<(u32, u32)> {
    let (u, v) = k.project(table_to_camera.apply(p))?;
    let (u, v) = (u.round(), v.round());
    (u >= 0.0 && v >= 0.0 && u < k.width as f32 && v < k.height as f32).then_some((u as u32, v as u32))
}

/// Alg. 6, step 1: RANSAC (hypotheses scored and refined on every
/// `stride`-th point); the caller selects the inliers among all points.
fn fit_table(points: &[[f32; 3]], params: &SegmentParams) -> Result<Plane> {
    let sub: Vec<[f32; 3]> = points.iter().step_by(params.ransac_stride).copied().collect();
    Ok(ransac_plane(&sub, &params.ransac)?.plane)
}

/// Regions of the candidate points connected on the pixel grid (8-neighbours
/// closer than `link` in 3-D). Returns a region id per candidate.
/// The pixels within `margin` (L∞) of a pixel outside `fov`.
fn outside_field_of_view(fov: &BinaryMask, margin: u32, width: u32, height: u32) -> Result<Vec<bool>> {
    let (w, h) = (width as usize, height as usize);
    if (fov.width, fov.height) != (width, height) || fov.data.len() != w * h {
        return Err(PerceptionError::InvalidInput(format!(
            "segmentation: `field_of_view` is {}×{} with {} values, the depth camera {w}×{h}",
            fov.width,
            fov.height,
            fov.data.len()
        )));
    }
    let m = margin as usize;
    // Separable L∞ dilation of the outside: rows, then columns.
    let mut rows = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            if !fov.data[y * w + x] {
                for xx in x.saturating_sub(m)..(x + m + 1).min(w) {
                    rows[y * w + xx] = true;
                }
            }
        }
    }
    let mut out = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            if rows[y * w + x] {
                for yy in y.saturating_sub(m)..(y + m + 1).min(h) {
                    out[yy * w + x] = true;
                }
            }
        }
    }
    Ok(out)
}

/// The largest [`SegmentParams::link_neighbourhood`]: a wider grid
/// neighbourhood would link across gaps that are objects' outlines.
pub const MAX_LINK_NEIGHBOURHOOD: u32 = 8;

/// Regions of the candidates `cand` on the pixel grid: candidates within
/// `radius` pixels (L∞) whose points are closer than `link` are in one
/// region. Returns each candidate's region and the number of regions.
fn grid_regions(cloud: &PointCloud, cand: &[usize], w: u32, h: u32, link: f32, radius: u32) -> (Vec<u32>, usize) {
    let (wu, hu) = (w as usize, h as usize);
    let mut at = vec![u32::MAX; wu * hu];
    for (c, &i) in cand.iter().enumerate() {
        let [u, v] = cloud.pixels[i];
        at[v as usize * wu + u as usize] = c as u32;
    }
    let link2 = link * link;
    let r = radius as i64;
    let mut region = vec![u32::MAX; cand.len()];
    let mut n = 0u32;
    let mut stack = Vec::new();
    for start in 0..cand.len() {
        if region[start] != u32::MAX {
            continue;
        }
        region[start] = n;
        stack.push(start);
        while let Some(c) = stack.pop() {
            let i = cand[c];
            let [u, v] = cloud.pixels[i];
            let p = cloud.points[i];
            for dv in -r..=r {
                for du in -r..=r {
                    let (uu, vv) = (u as i64 + du, v as i64 + dv);
                    if (du == 0 && dv == 0) || uu < 0 || vv < 0 || uu >= wu as i64 || vv >= hu as i64 {
                        continue;
                    }
                    let c2 = at[vv as usize * wu + uu as usize];
                    if c2 == u32::MAX || region[c2 as usize] != u32::MAX {
                        continue;
                    }
                    let q = cloud.points[cand[c2 as usize]];
                    let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                    if d2 <= link2 {
                        region[c2 as usize] = n;
                        stack.push(c2 as usize);
                    }
                }
            }
        }
        n += 1;
    }
    (region, n as usize)
}

fn to_gray(mask: &BinaryMask) -> GrayImage {
    GrayImage::from_raw(
        mask.width,
        mask.height,
        mask.data.iter().map(|&b| if b { 255 } else { 0 }).collect(),
    )
    .expect("mask size")
}

/// Segments the object on the table (Sec. 6.2.1.1): Alg. 6 with
/// [`Mode::GraphCut`], PCL-style dominant-plane segmentation with
/// [`Mode::DominantPlane`]. Deterministic given `params.ransac.seed`.
///
/// Errors: inconsistent sizes or parameters (`InvalidInput`, naming the
/// parameter), no table plane (`TooFewPoints`/`FitFailed`), nothing above
/// the table outside the border regions (`NoObject`), an object cluster or
/// eroded object smaller than `min_object_points` (`TooFewPoints`).
///
/// ```
/// use afford_perception::cloud::{DepthImage, Intrinsics, Rigid};
/// use afford_perception::graphcut::ImageRef;
/// use afford_perception::segment::{segment, Frame, SegmentParams};
/// use image::{GrayImage, Luma};
///
/// // A camera 0.6 m above the table looking straight down at a 10 × 8 × 5 cm box.
/// let (w, h) = (160u32, 120u32);
/// let k = Intrinsics { width: w, height: h, fx: 150.0, fy: 150.0, cx: 79.5, cy: 59.5 };
/// let cam = Rigid([[1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.6], [0.0, 0.0, 0.0, 1.0]]);
/// let mut depth = vec![0.6f32; (w * h) as usize];
/// let mut grey = GrayImage::from_pixel(w, h, Luma([110]));
/// let mut box_px = 0;
/// for v in 0..h {
///     for u in 0..w {
///         let (x, y) = ((u as f32 - k.cx) / k.fx * 0.55, (v as f32 - k.cy) / k.fy * 0.55);
///         if x.abs() < 0.05 && y.abs() < 0.04 {
///             depth[(v * w + u) as usize] = 0.55;
///             grey.put_pixel(u, v, Luma([200]));
///             box_px += 1;
///         }
///     }
/// }
/// let depth = DepthImage::new(w, h, depth)?;
/// let frame = Frame { depth: &depth, intrinsics: &k, camera_to_table: &cam, image: Some(ImageRef::Gray(&grey)), field_of_view: None, background: None, background_image: None };
/// let seg = segment(&frame, &SegmentParams::katana())?;
/// assert_eq!(seg.mask.data.iter().filter(|&&m| m).count(), box_px);
/// assert!(seg.plane.normal[2] > 0.9999);
/// assert!(seg.object.len() > 0 && seg.object.len() < box_px);
/// # Ok::<(), afford_perception::PerceptionError>(())
/// ```
pub fn segment(frame: &Frame<'_>, params: &SegmentParams) -> Result<Segmentation> {
    segment_expecting(frame, params, &[])
}

/// [`segment`] where the object is expected near `expected` (table-frame
/// points): e.g. the after-push frame, with the depth tracker's model at its
/// last pose ([`crate::tracking::CloudTracking::model_at`]). A region
/// reaching the image border is the arm — unless the arm still touches the
/// object, when arm and object are one region — and the hand resting on the
/// object may be a region of its own, parted from the arm's by the sensor's
/// holes. So only the points within [`SegmentParams::expected_radius`] of
/// `expected` are kept as object candidates ([`ExpectedScope::Everywhere`];
/// [`ExpectedScope::BorderRegions`]: only in the regions reaching the
/// border, other regions as in [`segment`]); the rest is dropped (and, in
/// [`Mode::GraphCut`], seeds the background). With `expected` empty this
/// is [`segment`].
pub fn segment_expecting(frame: &Frame<'_>, params: &SegmentParams, expected: &[[f32; 3]]) -> Result<Segmentation> {
    params.validate()?;
    let k = frame.intrinsics;
    let (w, h) = (k.width, k.height);
    if params.mode == Mode::GraphCut {
        match frame.image {
            None => {
                return Err(PerceptionError::InvalidInput(
                    "segmentation: `image` is needed by Mode::GraphCut".into(),
                ))
            }
            Some(im) if im.dimensions() != (w, h) => {
                return Err(PerceptionError::InvalidInput(format!(
                    "segmentation: `image` is {:?} but the depth camera is {w}×{h}",
                    im.dimensions()
                )))
            }
            Some(im) => {
                if let Some(b) = frame.background_image {
                    let same_kind = matches!(
                        (im, b),
                        (ImageRef::Gray(_), ImageRef::Gray(_)) | (ImageRef::Rgb(_), ImageRef::Rgb(_))
                    );
                    if b.dimensions() != (w, h) || !same_kind {
                        return Err(PerceptionError::InvalidInput(format!(
                            "segmentation: `background_image` is {:?} ({}) but `image` is {w}×{h} ({})",
                            b.dimensions(),
                            if matches!(b, ImageRef::Gray(_)) { "grey" } else { "RGB" },
                            if matches!(im, ImageRef::Gray(_)) { "grey" } else { "RGB" },
                        )));
                    }
                }
            }
        }
    }
    // Step 1: table cloud and plane; the inliers are Y_BR.
    let cloud = depth_to_table_cloud(frame.depth, k, frame.camera_to_table, None)?;
    let plane = fit_table(&cloud.points, params)?;
    let heights: Vec<f64> = cloud.points.iter().map(|&p| plane.distance(p)).collect();
    let thr = params.ransac.threshold;
    let inliers: Vec<usize> = (0..cloud.len()).filter(|&i| heights[i].abs() <= thr).collect();
    if inliers.len() < 3 {
        return Err(PerceptionError::TooFewPoints {
            what: "table plane",
            needed: 3,
            got: inliers.len(),
        });
    }
    let plane_rms = (inliers.iter().map(|&i| heights[i] * heights[i]).sum::<f64>() / inliers.len() as f64).sqrt();
    // Step 2: points above the table, in the workspace, that the background
    // frame did not see (the static scene: the arm at the push start).
    let background = match (params.background_depth, frame.background) {
        (Some(b), Some(bg)) => {
            if (bg.width, bg.height) != (w, h) || bg.data.len() != frame.depth.data.len() {
                return Err(PerceptionError::InvalidInput(format!(
                    "segmentation: the background depth is {}×{} but the depth camera is {w}×{h}",
                    bg.width, bg.height
                )));
            }
            Some((b, bg))
        }
        _ => None,
    };
    let mut static_points = Vec::new();
    let mut cand = Vec::new();
    for (i, &height) in heights.iter().enumerate() {
        if !(height > params.min_height
            && height <= params.max_height
            && params.workspace.is_none_or(|ws| ws.contains(cloud.points[i])))
        {
            continue;
        }
        match background {
            Some((b, bg)) if seen_in_background(frame.depth, bg, cloud.pixels[i], b) => static_points.push(i),
            _ => cand.push(i),
        }
    }
    // Step 3a: regions on the pixel grid; drop the ones at the image border and specks.
    let (region, n_regions) = grid_regions(&cloud, &cand, w, h, params.link_distance, params.link_neighbourhood);
    let mut size = vec![0usize; n_regions];
    let mut at_border = vec![false; n_regions];
    let outside = params
        .border_margin
        .zip(frame.field_of_view)
        .map(|(m, fov)| outside_field_of_view(fov, m, w, h))
        .transpose()?;
    for (c, &i) in cand.iter().enumerate() {
        let r = region[c] as usize;
        size[r] += 1;
        if let Some(m) = params.border_margin {
            let [u, v] = cloud.pixels[i];
            if u < m || v < m || u + m >= w || v + m >= h {
                at_border[r] = true;
            }
            if let Some(out) = &outside {
                if out[(v * w + u) as usize] {
                    at_border[r] = true;
                }
            }
        }
    }
    let rejected_regions = at_border.iter().filter(|&&b| b).count();
    // With an expected object: which candidates lie near it, and whether
    // only those are kept everywhere or only in the border regions.
    let everywhere = !expected.is_empty() && params.expected_scope == ExpectedScope::Everywhere;
    let near_expected = if expected.is_empty() || (rejected_regions == 0 && !everywhere) {
        vec![false; cand.len()]
    } else {
        let pts: Vec<[f32; 3]> = cand.iter().map(|&i| cloud.points[i]).collect();
        near_points(&pts, expected, params.expected_radius)
    };
    let dropped = |c: usize| (at_border[region[c] as usize] || everywhere) && !near_expected[c];
    let kept: Vec<usize> = (0..cand.len())
        .filter(|&c| {
            let r = region[c] as usize;
            if at_border[r] || everywhere {
                near_expected[c]
            } else {
                size[r] >= params.min_region_points
            }
        })
        .map(|c| cand[c])
        .collect();
    if kept.is_empty() {
        return Err(PerceptionError::NoObject {
            reason: format!(
                "no points {:.3}–{:.3} m above the table outside the {rejected_regions} region(s) reaching the image border",
                params.min_height, params.max_height
            ),
        });
    }
    // Step 3b: mean shift, largest cluster: X_F2R.
    let pts: Vec<[f32; 3]> = kept.iter().map(|&i| cloud.points[i]).collect();
    let clustering = mean_shift(&pts, &params.mean_shift)?;
    let mut cluster_idx: Vec<usize> = (0..kept.len())
        .filter(|&j| clustering.labels[j] == 0)
        .map(|j| kept[j])
        .collect();
    // Step 3c (not in Alg. 6): within the cluster, the surface's Euclidean
    // components; those much smaller than the largest are depth outliers
    // (a stereo matcher's mismatches float centimetres off the surface).
    if let Some(o) = params.outliers {
        let pts: Vec<[f32; 3]> = cluster_idx.iter().map(|&i| cloud.points[i]).collect();
        let (labels, sizes) = euclidean_components(&pts, o.radius);
        let keep = |l: usize| sizes[l] as f64 >= o.min_share * sizes[0] as f64;
        cluster_idx = cluster_idx
            .iter()
            .zip(&labels)
            .filter(|&(_, &l)| keep(l))
            .map(|(&i, _)| i)
            .collect();
    }
    if cluster_idx.len() < params.min_object_points {
        return Err(PerceptionError::TooFewPoints {
            what: "object cluster",
            needed: params.min_object_points,
            got: cluster_idx.len(),
        });
    }
    let cluster = cloud.select(&cluster_idx);
    let to_cam = frame.camera_to_table.inverse();
    let px = |p: [f32; 3]| project_to_pixel(p, k, &to_cam);
    // The cluster's pixels through the camera, and a window around them in
    // which the rest of the work is done.
    let fg_px: Vec<Option<(u32, u32)>> = cluster.points.iter().map(|&p| px(p)).collect();
    let (mut u0, mut v0, mut u1, mut v1) = (u32::MAX, u32::MAX, 0u32, 0u32);
    for &(u, v) in fg_px.iter().flatten() {
        u0 = u0.min(u);
        v0 = v0.min(v);
        u1 = u1.max(u);
        v1 = v1.max(v);
    }
    if u0 == u32::MAX {
        return Err(PerceptionError::NoObject {
            reason: "the object cluster projects outside the image".into(),
        });
    }
    let margin = params.roi_margin.max(params.erosion as u32 + 2);
    let roi = Roi {
        u0: u0.saturating_sub(margin),
        v0: v0.saturating_sub(margin),
        u1: (u1 + margin).min(w - 1),
        v1: (v1 + margin).min(h - 1),
    };
    let (rw, rh) = (roi.u1 - roi.u0 + 1, roi.v1 - roi.v0 + 1);
    let local = |(u, v): (u32, u32)| -> Option<usize> {
        (u >= roi.u0 && u <= roi.u1 && v >= roi.v0 && v <= roi.v1).then(|| ((v - roi.v0) * rw + (u - roi.u0)) as usize)
    };

    let (roi_mask, seeds) = match params.mode {
        Mode::DominantPlane => {
            let mut m = GrayImage::new(rw, rh);
            for &q in fg_px.iter().flatten() {
                if let Some(j) = local(q) {
                    m.as_mut()[j] = 255;
                }
            }
            if params.erosion > 0 {
                imageproc::morphology::close_mut(&mut m, Norm::LInf, params.erosion);
            }
            (m, (0, 0))
        }
        Mode::GraphCut => {
            // Step 4: seeds in the window. Background: the table points near
            // the plane and the regions dropped at the border.
            let mut seeds = vec![Seed::Unknown; (rw * rh) as usize];
            let in_roi = |i: usize| {
                let [u, v] = cloud.pixels[i];
                u >= roi.u0 && u <= roi.u1 && v >= roi.v0 && v <= roi.v1
            };
            let bg = (0..cloud.len())
                .filter(|&i| heights[i].abs() <= params.background_seed_height && in_roi(i))
                .chain(
                    (0..cand.len())
                        .filter(|&c| dropped(c))
                        .map(|c| cand[c])
                        .filter(|&i| in_roi(i)),
                )
                .chain(static_points.iter().copied().filter(|&i| in_roi(i)));
            for i in bg {
                if let Some(j) = px(cloud.points[i]).and_then(local) {
                    seeds[j] = Seed::Background;
                }
            }
            let mut fg = GrayImage::new(rw, rh);
            for &q in fg_px.iter().flatten() {
                if let Some(j) = local(q) {
                    seeds[j] = Seed::Foreground;
                    fg.as_mut()[j] = 255;
                }
            }
            let n_fg = fg.as_raw().iter().filter(|&&x| x > 0).count();
            if params.background_seed_gap > 0 {
                let near = imageproc::morphology::dilate(&fg, Norm::LInf, params.background_seed_gap);
                for (s, n) in seeds.iter_mut().zip(near.as_raw()) {
                    if *s == Seed::Background && *n > 0 {
                        *s = Seed::Unknown;
                    }
                }
            }
            if params.hull_fill {
                fill_hull_without_depth(&mut seeds, &fg, &cloud, roi);
            }
            // The window's border (unless it is the image's) is background.
            for y in 0..rh {
                for x in 0..rw {
                    let on_edge = (x == 0 && roi.u0 > 0)
                        || (y == 0 && roi.v0 > 0)
                        || (x == rw - 1 && roi.u1 < w - 1)
                        || (y == rh - 1 && roi.v1 < h - 1);
                    let s = &mut seeds[(y * rw + x) as usize];
                    if on_edge && *s == Seed::Unknown {
                        *s = Seed::Background;
                    }
                }
            }
            let seeds = SeedMap {
                width: rw,
                height: rh,
                data: seeds,
            };
            let n_bg = seeds.count(Seed::Background);
            let crop = |im: ImageRef<'_>| roi.crop(im, rw, rh);
            let sub = crop(frame.image.expect("checked above"));
            let bg = frame.background_image.map(crop);
            let cut = graph_cut_with_background(sub.view(), bg.as_ref().map(Cropped::view), &seeds, &params.graph_cut)?;
            let mut m = to_gray(&cut.mask);
            if let Some(share) = params.component_share {
                keep_large_components(&mut m, share);
            }
            (m, (n_fg, n_bg))
        }
    };
    // Step 5: erosion by α and the final object cloud Y_FR.
    let roi_eroded = if params.erosion > 0 {
        imageproc::morphology::erode(&roi_mask, Norm::LInf, params.erosion)
    } else {
        roi_mask.clone()
    };
    let mask = roi.paste(&roi_mask, w, h);
    let eroded_mask = roi.paste(&roi_eroded, w, h);
    let object_idx: Vec<usize> = (0..cluster.len())
        .filter(|&j| fg_px[j].and_then(local).is_some_and(|l| roi_eroded.as_raw()[l] > 0))
        .collect();
    if object_idx.len() < params.min_object_points {
        return Err(PerceptionError::TooFewPoints {
            what: "eroded object",
            needed: params.min_object_points,
            got: object_idx.len(),
        });
    }
    let object = cluster.select(&object_idx);
    let background = cloud.select(&inliers);
    Ok(Segmentation {
        mask,
        eroded_mask,
        object,
        cluster,
        background,
        plane,
        plane_rms,
        rejected_regions,
        seeds,
    })
}

/// [`SegmentParams::component_share`]: clears the 8-connected components
/// of `mask` (non-zero where set) with fewer pixels than `share` times the
/// largest component's.
fn keep_large_components(mask: &mut GrayImage, share: f32) {
    use imageproc::region_labelling::{connected_components, Connectivity};
    let labels = connected_components(&*mask, Connectivity::Eight, image::Luma([0u8]));
    let mut size = vec![0usize; labels.as_raw().iter().copied().max().unwrap_or(0) as usize + 1];
    for &l in labels.as_raw() {
        size[l as usize] += 1;
    }
    // Label 0 is the background.
    let largest = size.iter().skip(1).copied().max().unwrap_or(0);
    for (m, &l) in mask.as_mut().iter_mut().zip(labels.as_raw()) {
        if l > 0 && (size[l as usize] as f32) < share * largest as f32 {
            *m = 0;
        }
    }
}

/// [`SegmentParams::hull_fill`]: the unseeded pixels of the window that
/// have no point in `cloud` and lie inside the convex hull of the
/// foreground seeds `fg` (the window's size) become foreground seeds.
fn fill_hull_without_depth(seeds: &mut [Seed], fg: &GrayImage, cloud: &PointCloud, roi: Roi) {
    use imageproc::point::Point;
    let (rw, rh) = fg.dimensions();
    let points: Vec<Point<i32>> = fg
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[0] > 0)
        .map(|(x, y, _)| Point::new(x as i32, y as i32))
        .collect();
    let hull = imageproc::geometry::convex_hull(points);
    if hull.len() < 3 {
        return;
    }
    let mut inside = GrayImage::new(rw, rh);
    imageproc::drawing::draw_polygon_mut(&mut inside, &hull, image::Luma([255]));
    let mut has_depth = vec![false; (rw * rh) as usize];
    for &[u, v] in &cloud.pixels {
        if u >= roi.u0 && u <= roi.u1 && v >= roi.v0 && v <= roi.v1 {
            has_depth[((v - roi.v0) * rw + (u - roi.u0)) as usize] = true;
        }
    }
    for ((s, &inside), &depth) in seeds.iter_mut().zip(inside.as_raw()).zip(&has_depth) {
        if *s == Seed::Unknown && inside > 0 && !depth {
            *s = Seed::Foreground;
        }
    }
}

/// Inclusive pixel window.
#[derive(Clone, Copy, Debug)]
struct Roi {
    u0: u32,
    v0: u32,
    u1: u32,
    v1: u32,
}

/// A window cut out of an [`ImageRef`], owned.
enum Cropped {
    Gray(GrayImage),
    Rgb(RgbImage),
}

impl Cropped {
    fn view(&self) -> ImageRef<'_> {
        match self {
            Cropped::Gray(g) => ImageRef::Gray(g),
            Cropped::Rgb(c) => ImageRef::Rgb(c),
        }
    }
}

impl Roi {
    /// The `rw` × `rh` window of `im` at the window's corner.
    fn crop(&self, im: ImageRef<'_>, rw: u32, rh: u32) -> Cropped {
        match im {
            ImageRef::Gray(g) => Cropped::Gray(image::imageops::crop_imm(g, self.u0, self.v0, rw, rh).to_image()),
            ImageRef::Rgb(c) => Cropped::Rgb(image::imageops::crop_imm(c, self.u0, self.v0, rw, rh).to_image()),
        }
    }

    /// A full-size mask with `m` (the window's size) pasted in.
    fn paste(&self, m: &GrayImage, w: u32, h: u32) -> BinaryMask {
        let mut data = vec![false; w as usize * h as usize];
        let rw = m.width();
        for (j, &x) in m.as_raw().iter().enumerate() {
            if x > 0 {
                let (x, y) = (j as u32 % rw, j as u32 / rw);
                data[((self.v0 + y) * w + self.u0 + x) as usize] = true;
            }
        }
        BinaryMask {
            width: w,
            height: h,
            data,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 160×120 camera 0.6 m above the table, looking straight down.
    fn top_down_camera() -> (Intrinsics, Rigid) {
        let k = Intrinsics {
            width: 160,
            height: 120,
            fx: 150.0,
            fy: 150.0,
            cx: 79.5,
            cy: 59.5,
        };
        let cam = Rigid([
            [1.0, 0.0, 0.0, 0.0],
            [0.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, -1.0, 0.6],
            [0.0, 0.0, 0.0, 1.0],
        ]);
        (k, cam)
    }

    /// A box whose top has a plain patch without depth, the table's grey,
    /// reaching the box's left edge: the cut gives it to the table (its
    /// strong edges are cheap to cut along, its edge with the table is not)
    /// unless the hull of the seeds around it makes it foreground.
    #[test]
    fn hull_fill_seeds_a_textureless_patch() {
        let (k, cam) = top_down_camera();
        let (w, h) = (k.width, k.height);
        let mut depth = vec![0.6f32; (w * h) as usize];
        let mut grey = GrayImage::from_pixel(w, h, image::Luma([110]));
        let (mut box_px, mut patch_px) = (0, 0);
        for v in 0..h {
            for u in 0..w {
                let (x, y) = ((u as f32 - k.cx) / k.fx * 0.55, (v as f32 - k.cy) / k.fy * 0.55);
                if x.abs() < 0.05 && y.abs() < 0.04 {
                    box_px += 1;
                    if x < -0.017 && y.abs() < 0.034 {
                        depth[(v * w + u) as usize] = f32::NAN;
                        patch_px += 1;
                    } else {
                        depth[(v * w + u) as usize] = 0.55;
                        grey.put_pixel(u, v, image::Luma([200]));
                    }
                }
            }
        }
        let depth = DepthImage::new(w, h, depth).unwrap();
        let frame = Frame {
            depth: &depth,
            intrinsics: &k,
            camera_to_table: &cam,
            image: Some(ImageRef::Gray(&grey)),
            field_of_view: None,
            background: None,
            background_image: None,
        };
        let area = |hull_fill| {
            let p = SegmentParams {
                hull_fill,
                ..SegmentParams::katana()
            };
            mask_pixels(&segment(&frame, &p).unwrap(), |_, _| true)
        };
        let (without, with) = (area(false), area(true));
        assert!(
            without <= box_px - patch_px * 9 / 10,
            "{without} of {box_px}, patch {patch_px}"
        );
        assert!(
            with >= box_px - patch_px / 10 && with <= box_px + 20,
            "{with} of {box_px}"
        );
    }

    /// A strip of points along a row with one pixel missing (a depth hole)
    /// and one whose depth is 5 cm off (noise): the 8-neighbourhood splits
    /// it in three, the 2-pixel neighbourhood links across both gaps, and a
    /// strip 3 cm away stays apart under either.
    #[test]
    fn a_two_pixel_neighbourhood_links_across_a_one_pixel_gap() {
        let mut cloud = PointCloud::from_points(Vec::new());
        let (mut strip, mut off, mut far) = (Vec::new(), Vec::new(), Vec::new());
        let mut push = |u: u32, v: u32, z: f32, into: &mut Vec<usize>| {
            into.push(cloud.points.len());
            cloud.points.push([u as f32 * 0.004, v as f32 * 0.004, z]);
            cloud.pixels.push([u, v]);
        };
        for u in 0..30 {
            match u {
                10 => {}                          // no depth
                20 => push(u, 5, 0.55, &mut off), // 5 cm off the strip
                _ => push(u, 5, 0.60, &mut strip),
            }
            push(u, 7, 0.63, &mut far); // 3 cm behind the strip, 2 rows away
        }
        let cand: Vec<usize> = (0..cloud.points.len()).collect();
        let regions = |radius| {
            let (region, n) = grid_regions(&cloud, &cand, 40, 12, 0.02, radius);
            let of = |ids: &[usize]| {
                ids.iter()
                    .map(|&i| region[i])
                    .collect::<std::collections::BTreeSet<u32>>()
            };
            (of(&strip), of(&off), of(&far), n)
        };
        // 8-neighbours: u 0–9, 11–19 and 21–29 apart.
        let (s, o, f, n) = regions(1);
        assert_eq!((s.len(), o.len(), f.len(), n), (3, 1, 1, 5));
        // 2 pixels: the strip is one region; the off point and the far strip stay apart.
        let (s, o, f, n) = regions(2);
        assert_eq!((s.len(), o.len(), f.len(), n), (1, 1, 1, 3));
        assert!(s.is_disjoint(&f) && s.is_disjoint(&o));
    }

    /// A box with, beside it and 10 cm higher, a patch of the arm's points
    /// (the arm's links over the object at the push start) 40 % of the
    /// box's size: the mean shift joins them in one cluster, and the
    /// cluster-outlier step drops the patch at the default share (0.75) but
    /// keeps it at 0.25.
    #[test]
    fn components_of_the_cut_below_the_share_are_cleared() {
        // A 3×3 object, a pixel touching it diagonally (one component of
        // 10), a speck and a two-pixel bit elsewhere.
        let mut mask = GrayImage::new(12, 8);
        for (x, y) in [
            (1, 1),
            (2, 1),
            (3, 1),
            (1, 2),
            (2, 2),
            (3, 2),
            (1, 3),
            (2, 3),
            (3, 3),
            (4, 4),
            (9, 1),
            (8, 6),
            (9, 6),
        ] {
            mask.put_pixel(x, y, image::Luma([255]));
        }
        let on = |m: &GrayImage| m.as_raw().iter().filter(|&&v| v > 0).count();
        let mut a = mask.clone();
        keep_large_components(&mut a, 0.15);
        assert_eq!(on(&a), 12, "the speck (1 < 1.5) goes, the pair (2) stays");
        assert_eq!(a.get_pixel(9, 1)[0], 0);
        let mut b = mask.clone();
        keep_large_components(&mut b, 1.0);
        assert_eq!(on(&b), 10);
        assert!(b.get_pixel(4, 4)[0] > 0, "8-connected to the largest");
        let mut c = mask.clone();
        keep_large_components(&mut c, 0.0);
        assert_eq!(c, mask);
    }

    #[test]
    fn a_floating_component_of_the_cluster_is_dropped_at_the_default_share() {
        let (k, cam) = top_down_camera();
        let (w, h) = (k.width, k.height);
        let mut depth = vec![0.6f32; (w * h) as usize];
        let mut grey = GrayImage::from_pixel(w, h, image::Luma([110]));
        let (mut box_px, mut patch_px) = (0usize, 0usize);
        for v in 0..h {
            for u in 0..w {
                let (x, y) = ((u as f32 - k.cx) / k.fx * 0.55, (v as f32 - k.cy) / k.fy * 0.55);
                if x.abs() < 0.05 && y.abs() < 0.04 {
                    depth[(v * w + u) as usize] = 0.55;
                    grey.put_pixel(u, v, image::Luma([200]));
                    box_px += 1;
                } else if (97..109).contains(&u) && (50..70).contains(&v) {
                    depth[(v * w + u) as usize] = 0.45;
                    grey.put_pixel(u, v, image::Luma([60]));
                    patch_px += 1;
                }
            }
        }
        assert!(
            patch_px * 100 > box_px * 30 && patch_px * 100 < box_px * 50,
            "{patch_px} of {box_px}"
        );
        let depth = DepthImage::new(w, h, depth).unwrap();
        let frame = Frame {
            depth: &depth,
            intrinsics: &k,
            camera_to_table: &cam,
            image: Some(ImageRef::Gray(&grey)),
            field_of_view: None,
            background: None,
            background_image: None,
        };
        let high = |share: f64| {
            let p = SegmentParams {
                outliers: Some(ClusterOutliers {
                    min_share: share,
                    ..SegmentParams::katana().outliers.unwrap()
                }),
                ..SegmentParams::katana()
            };
            let seg = segment(&frame, &p).unwrap();
            seg.cluster.points.iter().filter(|p| p[2] > 0.1).count()
        };
        assert_eq!(SegmentParams::katana().outliers.unwrap().min_share, 0.75);
        assert_eq!(high(0.75), 0);
        let kept = high(0.25);
        assert!(kept >= patch_px * 9 / 10, "{kept} of {patch_px}");
    }

    /// A background depth frame that saw the arm (at its push-start pose)
    /// makes its points the static scene, although its region stops short
    /// of the image border.
    #[test]
    fn points_the_background_frame_saw_are_the_static_scene() {
        let (k, cam) = top_down_camera();
        let (w, h) = (k.width, k.height);
        // A small box (3 cm above the table) and a larger "arm" (10 cm) that
        // does not reach the image border: the sensor gave no depth between
        // it and the edge. The background frame has the arm, not the box,
        // and misses every other pixel of it (sparse, as stereo is).
        let object = |u: u32, v: u32| (100..120).contains(&u) && (50..70).contains(&v);
        let arm = |u: u32, v: u32| (20..60).contains(&u) && (30..90).contains(&v);
        let mut depth = vec![0.6f32; (w * h) as usize];
        let mut bg = vec![0.6f32; (w * h) as usize];
        let mut grey = GrayImage::from_pixel(w, h, image::Luma([110]));
        for v in 0..h {
            for u in 0..w {
                let i = (v * w + u) as usize;
                if u < 20 && (30..90).contains(&v) {
                    depth[i] = f32::NAN;
                    bg[i] = f32::NAN;
                }
                if arm(u, v) {
                    depth[i] = 0.5;
                    bg[i] = if (u + v) % 2 == 0 { 0.501 } else { f32::NAN };
                    grey.put_pixel(u, v, image::Luma([30]));
                }
                if object(u, v) {
                    depth[i] = 0.57;
                    grey.put_pixel(u, v, image::Luma([200]));
                }
            }
        }
        let depth = DepthImage::new(w, h, depth).unwrap();
        let bg = DepthImage::new(w, h, bg).unwrap();
        let frame = |background| Frame {
            depth: &depth,
            intrinsics: &k,
            camera_to_table: &cam,
            image: Some(ImageRef::Gray(&grey)),
            field_of_view: None,
            background,
            background_image: None,
        };
        let p = SegmentParams {
            mean_shift: MeanShiftParams {
                bandwidth: 0.05,
                ..Default::default()
            },
            ..SegmentParams::katana()
        };
        let mask_of = |s: &Segmentation| {
            let (mut on_object, mut on_arm, mut n) = (0usize, 0usize, 0usize);
            for (i, &m) in s.mask.data.iter().enumerate() {
                let (u, v) = (i as u32 % w, i as u32 / w);
                n += m as usize;
                on_object += (m && object(u, v)) as usize;
                on_arm += (m && arm(u, v)) as usize;
            }
            (on_object, on_arm, n)
        };
        // Without the background the arm, the largest region, is taken.
        let (_, on_arm, _) = mask_of(&segment(&frame(None), &p).unwrap());
        assert!(on_arm > 2000, "{on_arm}");
        // With it, the box, all of it and nothing else.
        let (on_object, on_arm, n) = mask_of(&segment(&frame(Some(&bg)), &p).unwrap());
        assert_eq!((on_object, on_arm), (400, 0), "{n} mask pixels");
        assert_eq!(n, 400);
        // Turned off, the background is ignored; of the wrong size, an error.
        let off = SegmentParams {
            background_depth: None,
            ..p
        };
        assert!(mask_of(&segment(&frame(Some(&bg)), &off).unwrap()).1 > 2000);
        let small = DepthImage::new(2, 2, vec![0.6; 4]).unwrap();
        let e = segment(&frame(Some(&small)), &p).unwrap_err().to_string();
        assert!(e.contains("background depth"), "{e}");
    }

    /// After the push the hand may still touch the object: box and arm are
    /// one region reaching the border, dropped as the arm — unless the
    /// object is expected there (the tracked model), when the region's
    /// points near it are the object and only the rest is the arm.
    /// The box of the after-push tests: 3 cm high at pixels 90..110 ×
    /// 50..70 of [`top_down_camera`].
    fn in_box(u: u32, v: u32) -> bool {
        (90..110).contains(&u) && (50..70).contains(&v)
    }

    /// A top-down depth and grey frame of the box of [`in_box`] with an arm
    /// (and hand) whose depth `arm` gives per pixel (`None`: not the arm;
    /// NaN: a hole in the depth), and the tracker's model of the box: its
    /// top's points shifted by `model_offset` (m) along x.
    fn box_with_arm(
        k: &Intrinsics,
        arm: impl Fn(u32, u32) -> Option<f32>,
        model_offset: f32,
    ) -> (DepthImage, GrayImage, Vec<[f32; 3]>) {
        let (w, h) = (k.width, k.height);
        let mut depth = vec![0.6f32; (w * h) as usize];
        let mut grey = GrayImage::from_pixel(w, h, image::Luma([110]));
        let mut model = Vec::new();
        for v in 0..h {
            for u in 0..w {
                let i = (v * w + u) as usize;
                if let Some(d) = arm(u, v) {
                    depth[i] = d;
                    if d.is_finite() {
                        grey.put_pixel(u, v, image::Luma([30]));
                    }
                }
                if in_box(u, v) {
                    let z = 0.57f32;
                    depth[i] = z;
                    grey.put_pixel(u, v, image::Luma([200]));
                    let x = (u as f32 - k.cx) / k.fx * z + model_offset;
                    let y = -(v as f32 - k.cy) / k.fy * z;
                    model.push([x, y, 0.6 - z]);
                }
            }
        }
        (DepthImage::new(w, h, depth).unwrap(), grey, model)
    }

    /// Mask pixels of `seg` for which `inside` holds.
    fn mask_pixels(seg: &Segmentation, inside: impl Fn(u32, u32) -> bool) -> usize {
        let w = seg.mask.width;
        seg.mask
            .data
            .iter()
            .enumerate()
            .filter(|&(i, &m)| m && inside(i as u32 % w, i as u32 / w))
            .count()
    }

    #[test]
    fn an_expected_object_the_arm_touches_is_kept_and_the_arm_dropped() {
        let (k, cam) = top_down_camera();
        // An arm 2 cm high from the left edge up to the box's left side,
        // touching it; the tracker's model 2 mm off.
        let arm = |u: u32, v: u32| u < 90 && (55..65).contains(&v);
        let (depth, grey, expected) = box_with_arm(&k, |u, v| arm(u, v).then_some(0.58), 0.002);
        let frame = Frame {
            depth: &depth,
            intrinsics: &k,
            camera_to_table: &cam,
            image: Some(ImageRef::Gray(&grey)),
            field_of_view: None,
            background: None,
            background_image: None,
        };
        let p = SegmentParams {
            workspace: None,
            ..SegmentParams::kuka()
        };
        // As the before frame: one region at the border, no object.
        let e = segment(&frame, &p).unwrap_err().to_string();
        assert!(e.contains("reaching the image border"), "{e}");
        assert!(segment_expecting(&frame, &p, &[]).is_err());
        // Expecting the box: the box, all of it, and none of the arm but
        // the pixels within the radius of the box's side.
        let seg = segment_expecting(&frame, &p, &expected).unwrap();
        let (on_object, on_arm) = (mask_pixels(&seg, in_box), mask_pixels(&seg, arm));
        assert!(on_object >= 390, "{on_object} of 400 box pixels");
        // 6 mm at 0.58 m is 1.6 pixels: at most two columns of the arm.
        assert!(on_arm <= 20, "{on_arm} arm pixels");
        // An expected object far from the region keeps nothing of it.
        let far: Vec<[f32; 3]> = expected.iter().map(|p| [p[0] + 0.2, p[1], p[2]]).collect();
        assert!(segment_expecting(&frame, &p, &far).is_err());
        // The radius is validated.
        let bad = SegmentParams {
            expected_radius: 0.0,
            ..p
        };
        let e = segment_expecting(&frame, &bad, &expected).unwrap_err().to_string();
        assert!(e.contains("expected_radius"), "{e}");
    }

    /// The hand resting on the box after the push, parted from the arm by
    /// a hole in the depth (so its region stops short of the border): in
    /// the regions reaching the border only, it stays and joins the box's
    /// cluster; expecting the box everywhere, it is dropped.
    #[test]
    fn a_hand_parted_from_the_arm_is_dropped_expecting_the_object_everywhere() {
        let (k, cam) = top_down_camera();
        let hand = |u: u32, v: u32| (70..90).contains(&u) && (52..68).contains(&v);
        let arm_and_hand = |u: u32, v: u32| {
            if (u < 66 && (55..65).contains(&v)) || hand(u, v) {
                Some(0.55)
            } else if (66..70).contains(&u) && (55..65).contains(&v) {
                Some(f32::NAN) // the Kinect's shadow between arm and hand
            } else {
                None
            }
        };
        let (depth, grey, expected) = box_with_arm(&k, arm_and_hand, 0.0);
        let frame = Frame {
            depth: &depth,
            intrinsics: &k,
            camera_to_table: &cam,
            image: Some(ImageRef::Gray(&grey)),
            field_of_view: None,
            background: None,
            background_image: None,
        };
        let p = SegmentParams {
            workspace: None,
            ..SegmentParams::kuka()
        };
        let on = |s: &Segmentation| (mask_pixels(s, in_box), mask_pixels(s, hand));
        let border_only = SegmentParams {
            expected_scope: ExpectedScope::BorderRegions,
            ..p
        };
        let (_, on_hand) = on(&segment_expecting(&frame, &border_only, &expected).unwrap());
        assert!(on_hand > 200, "{on_hand} hand pixels");
        let (on_object, on_hand) = on(&segment_expecting(&frame, &p, &expected).unwrap());
        assert!(on_object >= 390, "{on_object} of 400 box pixels");
        assert!(on_hand <= 40, "{on_hand} hand pixels");
    }

    /// An undistorted frame's blank margin is the recorded image's border:
    /// a region reaching it (the arm entering the view) is not an object
    /// hypothesis, although it stops short of the ideal image's border.
    #[test]
    fn regions_reaching_the_field_of_view_edge_are_rejected() {
        let (k, cam) = top_down_camera();
        let (w, h) = (k.width, k.height);
        // The lens saw all but a 6-pixel blank margin (depth NaN there).
        let seen = |u: u32, v: u32| u >= 6 && v >= 6 && u + 6 < w && v + 6 < h;
        let mut depth = vec![0.6f32; (w * h) as usize];
        let mut grey = GrayImage::from_pixel(w, h, image::Luma([110]));
        for v in 0..h {
            for u in 0..w {
                let i = (v * w + u) as usize;
                // A small box in the middle; a large "arm" from the left edge.
                let object = (70..90).contains(&u) && (50..70).contains(&v);
                let arm = (6..50).contains(&u) && (30..90).contains(&v);
                if object || arm {
                    depth[i] = 0.5;
                    grey.put_pixel(u, v, image::Luma([if object { 200 } else { 30 }]));
                }
                if !seen(u, v) {
                    depth[i] = f32::NAN;
                    grey.put_pixel(u, v, image::Luma([0]));
                }
            }
        }
        let depth = DepthImage::new(w, h, depth).unwrap();
        let fov = BinaryMask {
            width: w,
            height: h,
            data: (0..h).flat_map(|v| (0..w).map(move |u| seen(u, v))).collect(),
        };
        let frame = |field_of_view| Frame {
            depth: &depth,
            intrinsics: &k,
            camera_to_table: &cam,
            image: Some(ImageRef::Gray(&grey)),
            field_of_view,
            background: None,
            background_image: None,
        };
        let p = SegmentParams {
            mean_shift: MeanShiftParams {
                bandwidth: 0.05,
                ..Default::default()
            },
            ..SegmentParams::katana()
        };
        let centre_u = |s: &Segmentation| {
            let (mut n, mut su) = (0usize, 0usize);
            for (i, &m) in s.mask.data.iter().enumerate() {
                if m {
                    n += 1;
                    su += i % w as usize;
                }
            }
            su as f64 / n as f64
        };
        // Without the field of view the arm, the largest region, is taken.
        let without = segment(&frame(None), &p).unwrap();
        assert!(centre_u(&without) < 50.0, "{}", centre_u(&without));
        let with = segment(&frame(Some(&fov)), &p).unwrap();
        assert_eq!(with.rejected_regions, 1);
        let u = centre_u(&with);
        assert!((u - 79.5).abs() < 2.0, "object centre at u = {u}");
        // A field of view of the wrong size is an error naming it.
        let small = BinaryMask {
            width: 2,
            height: 2,
            data: vec![true; 4],
        };
        let e = segment(&frame(Some(&small)), &p).unwrap_err().to_string();
        assert!(e.contains("field_of_view"), "{e}");
    }

    #[test]
    fn typed_errors_name_the_problem() {
        let k = Intrinsics {
            width: 9,
            height: 7,
            fx: 10.0,
            fy: 10.0,
            cx: 4.0,
            cy: 3.0,
        };
        let d = DepthImage::new(9, 7, vec![1.0; 63]).unwrap();
        let frame = Frame {
            depth: &d,
            intrinsics: &k,
            camera_to_table: &Rigid::IDENTITY,
            image: None,
            field_of_view: None,
            background: None,
            background_image: None,
        };
        // Graph cut without an image.
        let e = segment(&frame, &SegmentParams::katana()).unwrap_err();
        assert!(e.to_string().contains("image"), "{e}");
        // A background image of another size or kind than the image.
        let grey = GrayImage::new(9, 7);
        let small = GrayImage::new(8, 7);
        let rgb = RgbImage::new(9, 7);
        for bg in [ImageRef::Gray(&small), ImageRef::Rgb(&rgb)] {
            let f = Frame {
                image: Some(ImageRef::Gray(&grey)),
                background_image: Some(bg),
                ..frame
            };
            let e = segment(&f, &SegmentParams::katana()).unwrap_err();
            assert!(e.to_string().contains("background_image"), "{e}");
        }
        // A bare plane: nothing above it.
        let p = SegmentParams {
            mode: Mode::DominantPlane,
            ..SegmentParams::katana()
        };
        let e = segment(&frame, &p).unwrap_err();
        assert!(matches!(e, PerceptionError::NoObject { .. }), "{e}");
        // Points in one image column only: no plane.
        let p1 = SegmentParams { ransac_stride: 9, ..p };
        assert!(matches!(segment(&frame, &p1), Err(PerceptionError::FitFailed { .. })));
        for bad in [
            SegmentParams { ransac_stride: 0, ..p },
            SegmentParams { max_height: 0.0, ..p },
            SegmentParams {
                link_distance: f32::NAN,
                ..p
            },
            SegmentParams {
                link_neighbourhood: 0,
                ..p
            },
            SegmentParams {
                link_neighbourhood: MAX_LINK_NEIGHBOURHOOD + 1,
                ..p
            },
            SegmentParams {
                workspace: Some(Workspace {
                    min: [1.0, 0.0],
                    max: [0.0, 1.0],
                }),
                ..p
            },
        ] {
            assert!(matches!(segment(&frame, &bad), Err(PerceptionError::InvalidInput(_))));
        }
        // No depth at all.
        let empty = DepthImage::new(9, 7, vec![0.0; 63]).unwrap();
        let f2 = Frame { depth: &empty, ..frame };
        assert!(matches!(segment(&f2, &p), Err(PerceptionError::TooFewPoints { .. })));
    }
}
