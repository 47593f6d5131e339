//! The RGB-D tracker of the KUKA-LWR/Kinect rig (Sec. 6.2.2.1, Fig. 6.10):
//! the object's pre-push point cloud (the model, segmented from the table
//! with the dominant-surface method of Sec. 6.2.1.1) registered to every
//! frame's cloud.
//!
//! The thesis used PCL's particle-filter tracker (libpcl_tracking) over 3-D
//! object poses; here the registration is a 6-DoF ICP (rotation and
//! translation), started from a constant-velocity prediction of both. In
//! each frame the table is removed (points less than
//! [`CloudTrackParams::min_height`] above the table plane), the points
//! within a gate around the predicted model are kept, and the pose is
//! iterated (Gauss–Newton on the linearised rotation vector about the
//! current centroid and the translation) to the least-squares fit of the
//! frame points to the tangent planes of their nearest model points
//! (point-to-plane ICP with a Huber kernel, [`CloudTrackParams::huber`], a
//! small point-to-point term, [`CloudTrackParams::point_weight`], for the
//! directions no visible face constrains, and a small damping of the
//! rotation, [`CloudTrackParams::rotation_damping`], which a ball or a
//! cylinder's axis leaves free), ignoring pairs further apart than
//! [`CloudTrackParams::inlier_distance`] (the arm pushing the object, the
//! table's rails) and points above the registered model's top (the arm
//! showing above the object it pushes, [`CloudTrackParams::top_margin`]).
//! Point-to-plane converges in a few iterations where point-to-point ICP
//! creeps along flat faces and stops short.
//!
//! A toppling box turns faster (up to 15° a frame at 30 fps as it lands)
//! than ICP follows from one start, and it turns faces into view the
//! pre-push model never saw. So the model is completed by point symmetry
//! about the estimated centroid ([`CloudTrackParams::complete_by_symmetry`]:
//! a box's back and bottom, a ball's far side — the assumption the centroid
//! estimate below rests on), and every fit is rated by a *quality*: its
//! score per gated point (Σ 1 − d²/inlier_distance² over the pairs, about
//! 0.9 for a good fit) less a visibility term — the fraction of the
//! registered model's points through which the camera sees something
//! further away, i.e. model in free space
//! ([`CloudTrackParams::visibility_weight`]) — and less a support term for
//! a model whose lowest point is off the table by more than
//! [`CloudTrackParams::support_tolerance`] (the pushed object rests or
//! pivots on the table). Depth alone scores a fit floating on the arm, a
//! face matched one thickness too high or a box turned the wrong way
//! almost as well as the right one; in free space and off the table they
//! are not.
//!
//! Three searches per frame, each kept only if its quality is higher:
//!
//! 1. ICP from the constant-velocity prediction.
//! 2. When that fit scores poorly ([`CloudTrackParams::hypothesis_below`]),
//!    ICP from the prediction tilted by ±15° and ±30° about the table's x
//!    and y axes ([`CloudTrackParams::hypothesis_angles`]), each tilt about
//!    the edge the box tips over (of the model's lowest points, the one
//!    furthest in the direction its top moves), not about its centroid: a
//!    toppling box pivots on its front bottom edge.
//! 3. When the best fit is doubtful ([`CloudTrackParams::doubtful_below`];
//!    at most every [`CloudTrackParams::global_every`] frames, every frame
//!    while the quality is negative or the fit lost), a global
//!    re-registration: within a wider gate
//!    ([`CloudTrackParams::global_gate`], centred no higher than the
//!    model's radius above the table, where a resting object's centroid
//!    is), ICP from the prediction turned by each of
//!    [`CloudTrackParams::global_tilts`] about eight horizontal axes 45°
//!    apart, the turned model resting on the table under the points it can
//!    reach; coarse ICP (2.5 inlier distances) from every start, the
//!    [`CloudTrackParams::global_refine`] best distinct coarse fits refined.
//!    A box looks the same turned 180°, so among the refined fits within
//!    [`CloudTrackParams::global_margin`] of the best the one nearest in
//!    angle to the last confident orientation (the last frame whose
//!    quality was not doubtful) wins: continuity with the tracked motion
//!    decides what depth cannot. After a jump the motion before it no
//!    longer predicts.
//!
//! The searches use sensor data only (the frames, the pre-push model, the
//! table plane). The tracker is deterministic (no random numbers,
//! sequential, stable orderings). Measured on the toppling KUKA trials
//! (crate README): the settings were chosen on seeds 0–9 and are scored
//! on seeds 100–109.
//!
//! A one-sided support term inside ICP ([`CloudTrackParams::support_weight`])
//! is available but off: on the toppling trial tried it lost the rotation
//! during the fall; the support term of the quality replaces it.
//!
//! The reported position is the object's *centroid*, not the centroid of
//! the visible points (a camera sees only the near side of an object, whose
//! points lie centimetres in front of its centre — 4 cm for a ball of 8 cm
//! radius). For an object symmetric about its centre (a box, a cylinder, a
//! ball) the centre of its silhouette in an orthographic view lies on the
//! viewing ray through its centroid. The model's points are one per pixel of
//! the depth image they came from, so weighting each by its depth squared
//! weights it by the area its pixel covers across the viewing direction: the
//! weighted mean of the points lies on the camera ray through the centroid,
//! free of the perspective bias of the silhouette's centre in the image
//! (5 mm for a 24 cm book on the Kinect rig). In the first frame the
//! position is that ray met with the horizontal plane at the centroid
//! height (half the model's top, [`super::centroid_height`]); the model is
//! rotated about that point, so later frames report it plus the registered
//! translation, and [`CloudTracking::poses`] adds the rotation since the
//! pre-push model.
//!
//! The constant-velocity prediction extrapolates only along the directions
//! the visible faces constrain (the eigenvectors of the point-to-plane
//! information matrix with at least [`CloudTrackParams::constrained`] of its
//! trace): a box seen from the front and above does not pin its sideways
//! position, and extrapolating that coordinate's noise would make it drift.

use nalgebra::{Matrix3, Matrix6, Quaternion, UnitQuaternion, Vector3, Vector6};

use super::{centroid_height, pixel_to_table, table_to_pixel, TABLE_PLANE};
use crate::cloud::{DepthImage, Intrinsics, PointCloud, Rigid};
use crate::error::{PerceptionError, Result};
use crate::plane::Plane;
use crate::trajectory::{ImageWindow, TrackPoint, Trajectory};

/// One depth video frame.
#[derive(Clone, Copy, Debug)]
pub struct DepthFrame<'a> {
    /// Time of the frame (s since the trial started).
    pub t: f64,
    /// Depth (m along the optical axis, NaN/0 = missing), the size of the intrinsics.
    pub depth: &'a DepthImage,
}

/// Settings of [`track_cloud`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudTrackParams {
    /// The table plane in the table frame (e.g. the RANSAC plane of the
    /// pre-push segmentation).
    pub table: Plane,
    /// Table removal: points less than this far above the table are dropped (m).
    pub min_height: f64,
    /// Points higher above the table than the model's top plus this are
    /// dropped (m): the arm behind a pushed object shows above it, close to
    /// the model's far top edge.
    pub top_margin: f64,
    /// Frame points further than the model's radius plus this from the
    /// predicted model centroid are ignored (m).
    pub gate: f64,
    /// Trimmed ICP: point pairs further apart than this are ignored (m).
    pub inlier_distance: f64,
    /// ICP iterations per frame, at most.
    pub iterations: usize,
    /// ICP stops when an iteration moves the model by less than this (m).
    pub tolerance: f64,
    /// Weight of the point-to-point term beside the point-to-plane one.
    pub point_weight: f64,
    /// Huber scale of the point-to-plane residual (m): pairs further from
    /// the model's tangent plane weigh `huber / |r|`.
    pub huber: f64,
    /// Tikhonov damping of the rotation update per inlier (m², a lever arm
    /// squared): rotations no visible surface constrains (a ball, a
    /// cylinder about its axis) stay where they are.
    pub rotation_damping: f64,
    /// Completes the model with its points mirrored through the estimated
    /// centroid (a box's unseen back and bottom faces, a ball's far side),
    /// so that the faces a toppling object turns into view are modelled.
    pub complete_by_symmetry: bool,
    /// Besides the prediction, ICP also starts from the prediction tilted by
    /// each of these angles (degrees) either way about the table's x and y
    /// axes, about the edge the model tips over, and keeps the fit of the
    /// highest quality (see [`Self::hypothesis_margin`]).
    pub hypothesis_angles: [f64; 2],
    /// The turned starts are tried only when the prediction's fit scores
    /// less than this per gated point (a good fit scores about 0.9).
    pub hypothesis_below: f64,
    /// Weight per inlier of the support term: the registered model's lowest
    /// point on the table plane (the pushed object stays on the table).
    pub support_weight: f64,
    /// The support term acts only while the model's lowest point is more
    /// than this above the table (m).
    pub support_slack: f64,
    /// A tilted start replaces the prediction's fit only if its quality
    /// (see [`CloudTracking::quality`]) is higher by this much.
    pub hypothesis_margin: f64,
    /// The rotation prediction adds this fraction of the last frame's
    /// rotation (1 = constant angular velocity, 0 = the last orientation).
    pub angular_gain: f64,
    /// The prediction adds this fraction of the last frame's displacement
    /// along the constrained directions (1 = constant velocity).
    pub velocity_gain: f64,
    /// A direction counts as constrained by the visible faces if the
    /// point-to-plane information along it is at least this fraction of the
    /// information matrix's trace.
    pub constrained: f64,
    /// At most this many of the gated frame points (evenly spread) enter
    /// the ICP.
    pub max_points: usize,
    /// Model points are thinned to one per cube of this side (m).
    pub model_voxel: f64,
    /// Radius of the neighbourhood of a model point whose principal axes
    /// give its normal (m).
    pub normal_radius: f64,
    /// The object is lost in a frame with fewer ICP inliers than this.
    pub min_inliers: usize,
    /// Weight of the visibility term of a fit's quality: the fraction of
    /// the registered model's points through which the camera sees
    /// something further away (a model point in free space) is subtracted,
    /// times this, from the fit's score per gated point.
    pub visibility_weight: f64,
    /// A model point is in free space when the depth observed at its pixel
    /// lies more than this behind it (m).
    pub visibility_tolerance: f64,
    /// A frame whose fit's quality (score per gated point less the
    /// visibility term) is below this is doubtful: the pose is searched
    /// again globally (see [`Self::global_tilts`]).
    pub doubtful_below: f64,
    /// The global search starts ICP from the current pose turned by each of
    /// these angles (degrees, 0 = the current pose) about eight horizontal
    /// axes 45° apart, the model resting on the table beside the observed
    /// points; an angle ≥ 180 is tried about four axes only.
    pub global_tilts: [f64; 5],
    /// Among the global search's fits whose quality is within this of the
    /// best (a box looks the same turned 180°), the one nearest in angle to
    /// the predicted orientation wins.
    pub global_margin: f64,
    /// The global search gates frame points within the model's radius plus
    /// this of the predicted centroid (m).
    pub global_gate: f64,
    /// A fit whose lowest model point lies more than this above or below
    /// the table (m; a pushed object stays on the table, or pivots on it
    /// as it topples) loses quality in proportion: 1 per this distance in
    /// excess.
    pub support_tolerance: f64,
    /// The global search refines at most this many of its distinct coarse
    /// fits, the best first.
    pub global_refine: usize,
    /// At most one global search per this many frames while the fit stays
    /// doubtful (a lost fit is always searched).
    pub global_every: usize,
}

impl Default for CloudTrackParams {
    fn default() -> Self {
        CloudTrackParams {
            table: TABLE_PLANE,
            min_height: 0.01,
            top_margin: 0.01,
            gate: 0.05,
            inlier_distance: 0.015,
            iterations: 15,
            tolerance: 1e-4,
            point_weight: 0.1,
            huber: 0.005,
            rotation_damping: 1e-5,
            angular_gain: 0.5,
            complete_by_symmetry: true,
            hypothesis_angles: [15.0, 30.0],
            hypothesis_margin: 0.05,
            hypothesis_below: 0.85,
            support_weight: 0.0,
            support_slack: 0.01,
            velocity_gain: 1.0,
            constrained: 0.05,
            max_points: 250,
            model_voxel: 0.005,
            normal_radius: 0.015,
            min_inliers: 30,
            visibility_weight: 1.0,
            visibility_tolerance: 0.015,
            doubtful_below: 0.7,
            global_tilts: [0.0, 45.0, 90.0, 135.0, 180.0],
            global_margin: 0.05,
            global_gate: 0.08,
            global_every: 5,
            support_tolerance: 0.02,
            global_refine: 8,
        }
    }
}

impl CloudTrackParams {
    /// Checks the settings; errors name the field.
    pub fn validate(&self) -> Result<()> {
        for (f, v) in [
            ("min_height", self.min_height),
            ("top_margin", self.top_margin),
            ("gate", self.gate),
            ("inlier_distance", self.inlier_distance),
            ("tolerance", self.tolerance),
            ("point_weight", self.point_weight),
            ("huber", self.huber),
            ("rotation_damping", self.rotation_damping),
            ("velocity_gain", self.velocity_gain),
            ("constrained", self.constrained),
            ("model_voxel", self.model_voxel),
            ("normal_radius", self.normal_radius),
            ("visibility_tolerance", self.visibility_tolerance),
            ("global_gate", self.global_gate),
            ("support_tolerance", self.support_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PerceptionError::InvalidInput(format!(
                    "CloudTrackParams::{f} must be finite and > 0, got {v}"
                )));
            }
        }
        let non_negative = [
            self.hypothesis_margin,
            self.hypothesis_below,
            self.support_weight,
            self.support_slack,
            self.visibility_weight,
            self.doubtful_below,
            self.global_margin,
        ]
        .iter()
        .all(|v| v.is_finite() && *v >= 0.0);
        let angles_ok = self
            .hypothesis_angles
            .iter()
            .all(|a| a.is_finite() && (0.0..=90.0).contains(a))
            && self
                .global_tilts
                .iter()
                .all(|a| a.is_finite() && (0.0..=180.0).contains(a));
        if !(non_negative && angles_ok) {
            return Err(PerceptionError::InvalidInput(format!(
                "CloudTrackParams: hypothesis_margin, hypothesis_below, support_weight, support_slack, visibility_weight, doubtful_below and global_margin must be finite and ≥ 0, hypothesis_angles in [0, 90]° and global_tilts in [0, 180]°, got {}, {}, {}, {}, {}, {}, {}, {:?} and {:?}",
                self.hypothesis_margin, self.hypothesis_below, self.support_weight, self.support_slack, self.visibility_weight, self.doubtful_below, self.global_margin, self.hypothesis_angles, self.global_tilts
            )));
        }
        if !(self.angular_gain.is_finite() && (0.0..=1.0).contains(&self.angular_gain)) {
            return Err(PerceptionError::InvalidInput(format!(
                "CloudTrackParams::angular_gain must be in [0, 1], got {}",
                self.angular_gain
            )));
        }
        if self.iterations == 0 || self.min_inliers == 0 || self.max_points < self.min_inliers || self.global_every == 0
        {
            return Err(PerceptionError::InvalidInput(format!(
                "CloudTrackParams: iterations, min_inliers, global_every and global_refine must be ≥ 1 and max_points ≥ min_inliers, got {}, {}, {}, {}, {}",
                self.iterations, self.min_inliers, self.global_every, self.global_refine, self.max_points
            )));
        }
        let n = self.table.normal;
        let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if !((norm - 1.0).abs() < 1e-6 && self.table.offset.is_finite()) {
            return Err(PerceptionError::InvalidInput(format!(
                "CloudTrackParams::table must have a unit normal and a finite offset, got {:?}",
                self.table
            )));
        }
        Ok(())
    }
}

/// A tracked 6-DoF pose in the table frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The object's centroid (m).
    pub position: [f64; 3],
    /// The rotation since the pre-push model was recorded, a unit quaternion
    /// `[x, y, z, w]` (Hamilton convention, as `truth/trajectory.csv`'s
    /// `qx,qy,qz,qw`): the object's orientation now is this times its
    /// orientation before the push.
    pub orientation: [f64; 4],
}

/// What [`track_cloud`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct CloudTracking {
    /// Object centroid per frame (table frame), with the window of the
    /// registered model's bounding box in the image.
    pub trajectory: Trajectory,
    /// The object's pose per frame (table frame): its centroid, as in
    /// [`Self::trajectory`], and its orientation relative to the pre-push
    /// model's.
    pub poses: Vec<Pose>,
    /// The model's translation per frame (m).
    pub translations: Vec<[f64; 3]>,
    /// ICP inliers per frame.
    pub inliers: Vec<usize>,
    /// Mean inlier distance per frame (m).
    pub residuals: Vec<f64>,
    /// ICP iterations per frame (of the fit kept).
    pub iterations: Vec<usize>,
    /// The kept fit's quality per frame: the ICP score per gated point
    /// (Σ 1 − d²/inlier_distance² over the pairs, about 0.9 for a good
    /// fit) less the visibility and support terms
    /// ([`CloudTrackParams::visibility_weight`],
    /// [`CloudTrackParams::support_tolerance`]).
    pub quality: Vec<f64>,
    /// The frames in which the pose was searched globally
    /// ([`CloudTrackParams::global_tilts`]).
    pub global_searches: Vec<usize>,
    /// The model as registered (table frame, at the pre-push pose): the
    /// pre-push cloud thinned to [`CloudTrackParams::model_voxel`] and, with
    /// [`CloudTrackParams::complete_by_symmetry`], completed.
    pub model: Vec<[f64; 3]>,
    /// The centre `s` the rotations turn the model about (m): a model point
    /// `m` is at `R·(m − s) + p` in a frame of rotation `R` and position
    /// `p` ([`Pose`]).
    pub centre: [f64; 3],
}

impl CloudTracking {
    /// The model's points placed at the pose of `frame` (table frame), e.g.
    /// the last frame's for segmenting the after-push frame
    /// ([`crate::segment::segment_expecting`]). Empty when `frame` is out
    /// of range.
    pub fn model_at(&self, frame: usize) -> Vec<[f32; 3]> {
        let Some(pose) = self.poses.get(frame) else {
            return Vec::new();
        };
        let [x, y, z, w] = pose.orientation;
        let r = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
        let s = Vector3::from(self.centre);
        let at = Vector3::from(pose.position);
        self.model
            .iter()
            .map(|m| {
                let p = r * (Vector3::from(*m) - s) + at;
                [p[0] as f32, p[1] as f32, p[2] as f32]
            })
            .collect()
    }
}

/// Subtrees of at most this many points are scanned whole by
/// [`KdTree::nearest`] rather than searched node by node.
const LEAF: usize = 16;

/// The squared distance of two points, as every search of [`KdTree`]
/// computes it.
#[inline(always)]
fn dist2(p: &[f64; 3], q: &[f64; 3]) -> f64 {
    (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)
}

/// A static 3-d tree over points for nearest-neighbour queries.
struct KdTree {
    points: Vec<[f64; 3]>,
    /// Split axis per node of the implicit tree (`points` is in tree order).
    axis: Vec<u8>,
}

impl KdTree {
    /// The tree of `points` (at most `u32::MAX` of them, which
    /// [`Self::nearest`]'s indices hold).
    fn new(mut points: Vec<[f64; 3]>) -> KdTree {
        let n = points.len();
        assert!(u32::try_from(n).is_ok(), "KdTree: {n} points, more than u32::MAX");
        let mut axis = vec![0u8; n];
        fn build(p: &mut [[f64; 3]], ax: &mut [u8], depth: usize) {
            if p.len() <= 1 {
                return;
            }
            // Split on the widest axis.
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for q in p.iter() {
                for k in 0..3 {
                    lo[k] = lo[k].min(q[k]);
                    hi[k] = hi[k].max(q[k]);
                }
            }
            let a = (0..3)
                .max_by(|&i, &j| (hi[i] - lo[i]).total_cmp(&(hi[j] - lo[j])))
                .unwrap_or(depth % 3);
            let mid = p.len() / 2;
            p.select_nth_unstable_by(mid, |x, y| x[a].total_cmp(&y[a]));
            ax[mid] = a as u8;
            let (l, r) = p.split_at_mut(mid);
            let (la, ra) = ax.split_at_mut(mid);
            build(l, la, depth + 1);
            build(&mut r[1..], &mut ra[1..], depth + 1);
        }
        build(&mut points, &mut axis, 0);
        KdTree { points, axis }
    }

    /// Squared distance to the nearest point within `sqrt(best)`, or `best`.
    ///
    /// A depth-first search with a stack of its own instead of recursion,
    /// in the recursion's order: a node, then its near side whole, then its
    /// far side if the splitting plane is nearer than the best found by then
    /// (so the same point wins a tie). A subtree of at most [`LEAF`] points
    /// is scanned whole, in index order, instead of node by node: the same
    /// squared distance is found, and the same point unless two are at
    /// exactly that distance.
    fn nearest(&self, q: [f64; 3], mut best: f64) -> (f64, Option<usize>) {
        let mut arg = None;
        // The far sides [lo, hi) still to search, each with the squared
        // distance to its splitting plane, which must be below the best
        // when it is reached. One is pending per level of the path down, and
        // a tree of at most u32::MAX points ([`KdTree::new`]) is at most 33
        // levels deep.
        let mut stack = [(0u32, 0u32, 0.0f64); 40];
        let mut top = 0;
        let (mut lo, mut hi) = (0, self.points.len());
        loop {
            // Down the near sides, leaving each far side on the stack.
            while lo < hi {
                if hi - lo <= LEAF {
                    // A small subtree is scanned whole, in index order.
                    for (j, p) in self.points[lo..hi].iter().enumerate() {
                        let d2 = dist2(p, &q);
                        if d2 < best {
                            best = d2;
                            arg = Some(lo + j);
                        }
                    }
                    break;
                }
                let mid = lo + (hi - lo) / 2;
                let p = &self.points[mid];
                let d2 = dist2(p, &q);
                if d2 < best {
                    best = d2;
                    arg = Some(mid);
                }
                if hi - lo == 1 {
                    break;
                }
                let a = self.axis[mid] as usize;
                let diff = q[a] - p[a];
                let (near, far) = if diff < 0.0 {
                    ((lo, mid), (mid + 1, hi))
                } else {
                    ((mid + 1, hi), (lo, mid))
                };
                stack[top] = (far.0 as u32, far.1 as u32, diff * diff);
                top += 1;
                (lo, hi) = near;
            }
            // The latest far side whose plane is nearer than the best.
            loop {
                if top == 0 {
                    return (best, arg);
                }
                top -= 1;
                let (l, h, gate) = stack[top];
                if gate < best {
                    (lo, hi) = (l as usize, h as usize);
                    break;
                }
            }
        }
    }

    /// Indices of the points within `sqrt(r2)` of `q`.
    fn within(&self, q: [f64; 3], r2: f64, out: &mut Vec<usize>) {
        self.collect(0, self.points.len(), q, r2, out);
    }

    fn collect(&self, lo: usize, hi: usize, q: [f64; 3], r2: f64, out: &mut Vec<usize>) {
        if lo >= hi {
            return;
        }
        let mid = lo + (hi - lo) / 2;
        let p = &self.points[mid];
        if dist2(p, &q) <= r2 {
            out.push(mid);
        }
        if hi - lo == 1 {
            return;
        }
        let a = self.axis[mid] as usize;
        let diff = q[a] - p[a];
        if diff < 0.0 || diff * diff <= r2 {
            self.collect(lo, mid, q, r2, out);
        }
        if diff >= 0.0 || diff * diff <= r2 {
            self.collect(mid + 1, hi, q, r2, out);
        }
    }
}

/// One ICP run's result.
struct Fit {
    rot: UnitQuaternion<f64>,
    t: [f64; 3],
    count: usize,
    resid: f64,
    used: usize,
    plane: Matrix3<f64>,
    /// Σ over the final pairs of 1 − d²/inlier_distance².
    score: f64,
    /// The score per gated point less the visibility term.
    quality: f64,
}

/// Thins points to one (the mean) per voxel of side `voxel`.
fn voxel_thin(points: &[[f32; 3]], voxel: f64) -> Vec<[f64; 3]> {
    // Looked up only (the output follows `order`): a fast fixed hasher.
    let mut cells: std::collections::HashMap<[i64; 3], ([f64; 3], usize), foldhash::fast::FixedState> =
        std::collections::HashMap::default();
    let mut order = Vec::new();
    for p in points {
        if !p.iter().all(|x| x.is_finite()) {
            continue;
        }
        let key = [0, 1, 2].map(|k| (p[k] as f64 / voxel).floor() as i64);
        let e = cells.entry(key).or_insert_with(|| {
            order.push(key);
            ([0.0; 3], 0)
        });
        for (acc, x) in e.0.iter_mut().zip(p) {
            *acc += *x as f64;
        }
        e.1 += 1;
    }
    order
        .iter()
        .map(|key| {
            let (s, n) = cells[key];
            s.map(|x| x / n as f64)
        })
        .collect()
}

/// Unit normals of points from the principal axes of their neighbourhoods
/// (the axis of least spread); `[0, 0, 0]` where a neighbourhood has fewer
/// than three points (such a point then only takes part through the
/// point-to-point term).
fn normals(tree: &KdTree, radius: f64) -> Vec<[f64; 3]> {
    let mut near = Vec::new();
    tree.points
        .iter()
        .map(|&p| {
            near.clear();
            tree.within(p, radius * radius, &mut near);
            if near.len() < 3 {
                return [0.0; 3];
            }
            let n = near.len() as f64;
            let c = [0, 1, 2].map(|a| near.iter().map(|&j| tree.points[j][a]).sum::<f64>() / n);
            let mut cov = Matrix3::<f64>::zeros();
            for &j in &near {
                let d = Vector3::new(
                    tree.points[j][0] - c[0],
                    tree.points[j][1] - c[1],
                    tree.points[j][2] - c[2],
                );
                cov += d * d.transpose();
            }
            let e = cov.symmetric_eigen();
            let k = (0..3)
                .min_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]))
                .unwrap_or(2);
            let v = e.eigenvectors.column(k);
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// Tracks the object through a depth video (Sec. 6.2.2.1, the
/// KUKA-LWR/Kinect rig) by registering the pre-push object cloud `model`
/// (table frame, segmented from the table before the push) to every frame.
///
/// `k` and `camera_to_table` are the depth camera's intrinsics and
/// extrinsics at the video's resolution; the model may come from the same
/// camera at another resolution (its points must be one per pixel of the
/// depth image they came from, not thinned). The first frame must show the
/// object where the model has it. Fails with [`PerceptionError::NoObject`]
/// naming the frame when the object is lost (too few ICP inliers), and with
/// [`PerceptionError::InvalidInput`] naming the argument for bad input.
pub fn track_cloud(
    frames: &[DepthFrame<'_>],
    k: &Intrinsics,
    camera_to_table: &Rigid,
    model: &PointCloud,
    params: &CloudTrackParams,
) -> Result<CloudTracking> {
    params.validate()?;
    k.validate()?;
    if frames.is_empty() {
        return Err(PerceptionError::InvalidInput("frames: the video has no frames".into()));
    }
    for (i, f) in frames.iter().enumerate() {
        if f.depth.width != k.width || f.depth.height != k.height || f.depth.data.len() != (k.width * k.height) as usize
        {
            return Err(PerceptionError::InvalidInput(format!(
                "frames[{i}] depth is {}×{} but the intrinsics are for {}×{}",
                f.depth.width, f.depth.height, k.width, k.height
            )));
        }
        if !f.t.is_finite() || (i > 0 && f.t < frames[i - 1].t) {
            return Err(PerceptionError::InvalidInput(format!(
                "frames[{i}].t = {} is not finite and non-decreasing",
                f.t
            )));
        }
    }
    let pts = voxel_thin(&model.points, params.model_voxel);
    if pts.len() < params.min_inliers {
        return Err(PerceptionError::TooFewPoints {
            what: "object model of the cloud tracker",
            needed: params.min_inliers,
            got: pts.len(),
        });
    }
    // The model's centroid, radius and bounding box.
    let n = pts.len() as f64;
    let mc = [0, 1, 2].map(|a| pts.iter().map(|p| p[a]).sum::<f64>() / n);
    let radius = pts
        .iter()
        .map(|p| ((p[0] - mc[0]).powi(2) + (p[1] - mc[1]).powi(2) + (p[2] - mc[2]).powi(2)).sqrt())
        .fold(0.0, f64::max);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &pts {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    // The object's centroid in the first frame (see the module notes).
    let h = centroid_height(&model.points, &params.table)?;
    let eye = [0, 1, 2].map(|r| camera_to_table.0[r][3] as f64);
    let axis = [0, 1, 2].map(|r| camera_to_table.0[r][2] as f64);
    let (mut sw, mut sm) = (0.0f64, [0.0f64; 3]);
    for p in model.points.iter().filter(|p| p.iter().all(|x| x.is_finite())) {
        let z: f64 = (0..3).map(|a| (p[a] as f64 - eye[a]) * axis[a]).sum();
        if z > 0.0 {
            sw += z * z;
            for a in 0..3 {
                sm[a] += z * z * p[a] as f64;
            }
        }
    }
    if sw <= 0.0 {
        return Err(PerceptionError::InvalidInput(
            "model: no point of the model is in front of the camera".into(),
        ));
    }
    let mw = sm.map(|x| x / sw);
    let start = table_to_pixel(mw, k, camera_to_table)
        .and_then(|px| pixel_to_table(px, k, camera_to_table, &params.table, h))
        .ok_or_else(|| {
            PerceptionError::InvalidInput("model: the camera ray through the model's centre misses the table".into())
        })?;
    // Completion of the model by point symmetry about the estimated
    // centroid (the assumption the centroid estimate rests on): the faces
    // the camera did not see before the push — a box's back and bottom, a
    // ball's far side — which a toppling object turns into view.
    let mut pts = pts;
    let (mut mc, mut radius, mut lo, mut hi) = (mc, radius, lo, hi);
    if params.complete_by_symmetry {
        let mirrored: Vec<[f64; 3]> = pts.iter().map(|p| [0, 1, 2].map(|a| 2.0 * start[a] - p[a])).collect();
        pts.extend(mirrored);
        let n = pts.len() as f64;
        mc = [0, 1, 2].map(|a| pts.iter().map(|p| p[a]).sum::<f64>() / n);
        radius = pts
            .iter()
            .map(|p| ((p[0] - mc[0]).powi(2) + (p[1] - mc[1]).powi(2) + (p[2] - mc[2]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        for p in &pts {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
    }
    let tree = KdTree::new(pts);
    let normal = normals(&tree, params.normal_radius);
    let cam = camera_to_table.0.map(|r| r.map(|x| x as f64));
    let tn = params.table.normal;
    let reach = radius + params.gate;
    let max_d2 = params.inlier_distance.powi(2);
    // The pose maps a model point m to R·(m − s) + s + t: a rotation about
    // the object's estimated centroid s (the first frame's position), then
    // the translation; the position reported is s + t.
    let s = Vector3::from(start);
    let mcv = Vector3::from(mc);
    let height_of = |p: &Vector3<f64>| tn[0] * p[0] + tn[1] * p[1] + tn[2] * p[2] - params.table.offset;
    let mut translations: Vec<[f64; 3]> = Vec::with_capacity(frames.len());
    let mut rotations: Vec<UnitQuaternion<f64>> = Vec::with_capacity(frames.len());
    let mut inliers = Vec::with_capacity(frames.len());
    let mut residuals = Vec::with_capacity(frames.len());
    let mut iterations = Vec::with_capacity(frames.len());
    let mut points = Vec::with_capacity(frames.len());
    let mut gated: Vec<[f64; 3]> = Vec::new();
    let mut wide: Vec<[f64; 3]> = Vec::new();
    // Point-to-plane information Σ n·nᵀ of the last frame's final pairs.
    let mut info = Matrix3::<f64>::identity();
    let (fx, fy, cx, cy) = (k.fx as f64, k.fy as f64, k.cx as f64, k.cy as f64);
    let [r0, r1, r2, _] = cam;
    let eye_v = Vector3::from(eye);
    // Rows of the table-to-camera rotation (the camera axes in the table frame).
    let cam_axes = [0, 1, 2].map(|c| Vector3::new(cam[0][c], cam[1][c], cam[2][c]));
    // The frame points above the table, below `top` (height, m) and within
    // `reach` of `c`, read over the pixels whose rays can reach that ball.
    let gate_points = |depth: &DepthImage, c: [f64; 3], reach: f64, top: f64, out: &mut Vec<[f64; 3]>| {
        out.clear();
        let zc: f64 = (0..3).map(|a| (c[a] - eye[a]) * axis[a]).sum();
        let (ur, vr) = match table_to_pixel(c, k, camera_to_table) {
            Some([pu, pv]) if zc > reach => {
                // The sphere's image lies within f·R/√(z² − R²) of the
                // projected centre, times the off-axis stretch.
                let stretch = 1.0 + ((pu - cx) / fx).powi(2) + ((pv - cy) / fy).powi(2);
                let r = reach / (zc * zc - reach * reach).sqrt() * stretch;
                let (ru, rv) = (fx * r + 1.0, fy * r + 1.0);
                let clip = |x: f64, n: u32| x.clamp(0.0, n as f64) as u32;
                (
                    clip((pu - ru).floor(), k.width)..clip((pu + ru).ceil() + 1.0, k.width),
                    clip((pv - rv).floor(), k.height)..clip((pv + rv).ceil() + 1.0, k.height),
                )
            }
            _ => (0..k.width, 0..k.height),
        };
        // Depth range of the gate along the optical axis.
        let (zmin, zmax) = (zc - reach, zc + reach);
        for v in vr {
            let row = (v * k.width) as usize;
            let y = (v as f64 - cy) / fy;
            for u in ur.clone() {
                let z = depth.data[row + u as usize] as f64;
                // NaN fails both comparisons.
                if !(z >= zmin && z <= zmax && z > 0.0) {
                    continue;
                }
                let x = (u as f64 - cx) / fx * z;
                let yz = y * z;
                let p = [
                    r0[0] * x + r0[1] * yz + r0[2] * z + r0[3],
                    r1[0] * x + r1[1] * yz + r1[2] * z + r1[3],
                    r2[0] * x + r2[1] * yz + r2[2] * z + r2[3],
                ];
                let height = tn[0] * p[0] + tn[1] * p[1] + tn[2] * p[2] - params.table.offset;
                let d2 = (p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1]) + (p[2] - c[2]) * (p[2] - c[2]);
                if height >= params.min_height && height <= top && d2 <= reach * reach {
                    out.push(p);
                }
            }
        }
        if out.len() > params.max_points {
            let (n, m) = (out.len(), params.max_points);
            for j in 0..m {
                out[j] = out[j * n / m];
            }
            out.truncate(m);
        }
    };
    // The fraction of the model's points, registered at (rot, t), through
    // which the camera sees something more than `visibility_tolerance`
    // further away: model in free space (a fit floating above the object,
    // turned the wrong way, or on the arm). Pixels without depth tell
    // nothing.
    let free_space = |depth: &DepthImage, rot: &UnitQuaternion<f64>, t: &[f64; 3]| -> f64 {
        let centre = s + Vector3::from(*t);
        let (mut seen, mut through) = (0usize, 0usize);
        for m in &tree.points {
            let d = rot * (Vector3::from(*m) - s) + centre - eye_v;
            let z = cam_axes[2].dot(&d);
            if z <= 0.0 {
                continue;
            }
            let u = (fx * cam_axes[0].dot(&d) / z + cx).round();
            let v = (fy * cam_axes[1].dot(&d) / z + cy).round();
            if !(u >= 0.0 && v >= 0.0 && u < k.width as f64 && v < k.height as f64) {
                continue;
            }
            let obs = depth.data[v as usize * k.width as usize + u as usize] as f64;
            if obs.is_nan() || obs <= 0.0 {
                continue;
            }
            seen += 1;
            if obs > z + params.visibility_tolerance {
                through += 1;
            }
        }
        if seen == 0 {
            0.0
        } else {
            through as f64 / seen as f64
        }
    };
    // Trimmed, Huber-weighted point-to-plane ICP over the 6-DoF pose of the
    // frame points `pts`, linearised about the current estimate (rotation
    // vector ω about the current centroid s + t, translation δ), pairs
    // within √max_d2.
    let icp = |pts: &[[f64; 3]], mut rot: UnitQuaternion<f64>, mut t: [f64; 3], max_d2: f64, iterations: usize| {
        let (mut count, mut resid, mut score) = (0usize, 0.0f64, 0.0f64);
        let mut plane = Matrix3::<f64>::zeros();
        let w = params.point_weight;
        let mut used = 0;
        for _ in 0..iterations {
            used += 1;
            let tv = Vector3::from(t);
            let centre = s + tv;
            let rinv = rot.inverse();
            let mut a = Matrix6::<f64>::zeros();
            let mut plane_info = Matrix3::<f64>::zeros();
            let mut b = Vector6::<f64>::zeros();
            count = 0;
            resid = 0.0;
            score = 0.0;
            for q in pts {
                let qv = Vector3::from(*q);
                let local = rinv * (qv - centre) + s;
                let (d2, j) = tree.nearest([local[0], local[1], local[2]], max_d2);
                let Some(j) = j else { continue };
                let mp = Vector3::from(tree.points[j]);
                let pw = rot * (mp - s) + centre;
                let nw = rot * Vector3::from(normal[j]);
                let e = qv - pw;
                let lever = pw - centre;
                let r = nw.dot(&e);
                // Huber weight of the point-to-plane residual.
                let hw = if r.abs() <= params.huber {
                    1.0
                } else {
                    params.huber / r.abs()
                };
                let lc = lever.cross(&nw);
                let jp = Vector6::new(lc[0], lc[1], lc[2], nw[0], nw[1], nw[2]);
                a += jp * jp.transpose() * hw;
                b += jp * (r * hw);
                for ax in 0..3 {
                    let mut unit = Vector3::zeros();
                    unit[ax] = 1.0;
                    let lc = lever.cross(&unit);
                    let jq = Vector6::new(lc[0], lc[1], lc[2], unit[0], unit[1], unit[2]);
                    a += jq * jq.transpose() * w;
                    b += jq * (e[ax] * w);
                }
                plane_info += nw * nw.transpose();
                count += 1;
                resid += d2.sqrt();
                score += 1.0 - d2 / max_d2;
            }
            if count < params.min_inliers {
                break;
            }
            resid /= count as f64;
            plane = plane_info;
            // Support: the model's lowest point rests on the table (the
            // pushed object stays on it), weighted per inlier.
            if params.support_weight > 0.0 {
                let low = tree
                    .points
                    .iter()
                    .map(|m| rot * (Vector3::from(*m) - s) + centre)
                    .min_by(|x, y| height_of(x).total_cmp(&height_of(y)));
                // One-sided beyond a slack: it pulls a model that floats
                // above the table (a toppled box registered a face too
                // high) down, and leaves a pivoting one alone.
                if let Some(low) = low.filter(|l| height_of(l) > params.support_slack) {
                    let nt = Vector3::from(tn);
                    let lever = low - centre;
                    let lc = lever.cross(&nt);
                    let js = Vector6::new(lc[0], lc[1], lc[2], nt[0], nt[1], nt[2]);
                    let ws = params.support_weight * count as f64;
                    a += js * js.transpose() * ws;
                    b += js * ((params.support_slack - height_of(&low)) * ws);
                }
            }
            // Damping of the rotation: it stays put where no visible
            // surface turns it (a ball; a cylinder about its axis).
            for ax in 0..3 {
                a[(ax, ax)] += params.rotation_damping * count as f64;
            }
            let Some(step) = a.cholesky().map(|ch| ch.solve(&b)) else {
                break;
            };
            let omega = Vector3::new(step[0], step[1], step[2]);
            let delta = Vector3::new(step[3], step[4], step[5]);
            rot = UnitQuaternion::from_scaled_axis(omega) * rot;
            for ax in 0..3 {
                t[ax] += delta[ax];
            }
            if delta.norm() < params.tolerance && omega.norm() * radius < params.tolerance {
                break;
            }
        }
        Fit {
            rot,
            t,
            count,
            resid,
            used,
            plane,
            score,
            quality: f64::NEG_INFINITY,
        }
    };
    // The pose (rot, t) turned by `turn` (about the horizontal axis `ax`)
    // about the edge it tips over: of the model points within 5 mm of its
    // lowest, the furthest along the direction the top moves.
    let pivot = |turn: UnitQuaternion<f64>, ax: Vector3<f64>, rot: UnitQuaternion<f64>, t: [f64; 3]| {
        let nt = Vector3::from(tn);
        let toward = ax.cross(&nt);
        let centre = s + Vector3::from(t);
        let placed: Vec<Vector3<f64>> = tree
            .points
            .iter()
            .map(|m| rot * (Vector3::from(*m) - s) + centre)
            .collect();
        let low = placed.iter().map(&height_of).fold(f64::INFINITY, f64::min);
        let edge = placed
            .iter()
            .filter(|p| height_of(p) <= low + 0.005)
            .max_by(|a, b| toward.dot(a).total_cmp(&toward.dot(b)))
            .copied()
            .unwrap_or(centre);
        let moved = edge + turn * (centre - edge) - s;
        (turn * rot, [moved[0], moved[1], moved[2]])
    };
    // A fit's quality: its score per gated point less the visibility term;
    // −∞ for a fit with too few inliers.
    let rate = |mut fit: Fit, depth: &DepthImage, n: usize| {
        fit.quality = if fit.count >= params.min_inliers {
            let centre = s + Vector3::from(fit.t);
            let low = tree
                .points
                .iter()
                .map(|m| height_of(&(fit.rot * (Vector3::from(*m) - s) + centre)))
                .fold(f64::INFINITY, f64::min);
            let unsupported = (low.abs() - params.support_tolerance).max(0.0) / params.support_tolerance;
            fit.score / n.max(1) as f64 - params.visibility_weight * free_space(depth, &fit.rot, &fit.t) - unsupported
        } else {
            f64::NEG_INFINITY
        };
        fit
    };
    // The frame of the last global search, and the first frame whose
    // prediction may use the motion since the previous frame.
    let mut last_global: Option<usize> = None;
    // The orientation of the last frame whose fit was not doubtful.
    let mut confident: Option<UnitQuaternion<f64>> = None;
    let mut global_searches = Vec::new();
    let mut quality = Vec::with_capacity(frames.len());
    let mut motion_from = 0usize;
    for (i, f) in frames.iter().enumerate() {
        // Constant-velocity prediction along the constrained directions.
        let mut t = match translations.len() {
            0 => [0.0; 3],
            l if l < motion_from + 2 => translations[l - 1],
            l => {
                let v = Vector3::from([0, 1, 2].map(|a| translations[l - 1][a] - translations[l - 2][a]));
                let e = info.symmetric_eigen();
                let trace = e.eigenvalues.sum().max(1e-12);
                let mut pv = Vector3::zeros();
                for j in 0..3 {
                    if e.eigenvalues[j] >= params.constrained * trace {
                        let dir = e.eigenvectors.column(j);
                        pv += dir * dir.dot(&v);
                    }
                }
                [0, 1, 2].map(|a| translations[l - 1][a] + params.velocity_gain * pv[a])
            }
        };
        // Constant angular velocity, scaled by `angular_gain`.
        let mut rot = match rotations.len() {
            0 => UnitQuaternion::identity(),
            l if l < motion_from + 2 => rotations[l - 1],
            l => {
                let step = rotations[l - 1] * rotations[l - 2].inverse();
                UnitQuaternion::from_scaled_axis(step.scaled_axis() * params.angular_gain) * rotations[l - 1]
            }
        };
        let (rot_pred, t_pred) = (rot, t);
        let tv = Vector3::from(t);
        let cv = rot * (mcv - s) + s + tv;
        let c = [cv[0], cv[1], cv[2]];
        // The registered model's top above the table (the arm cut-off).
        let top_now = tree
            .points
            .iter()
            .map(|m| height_of(&(rot * (Vector3::from(*m) - s) + s + tv)))
            .fold(f64::NEG_INFINITY, f64::max);
        // Table removal and the gate, in the table frame.
        gate_points(f.depth, c, reach, top_now + params.top_margin, &mut gated);
        let n_gated = gated.len();
        // From the prediction, and — a toppling box turns faster than ICP
        // follows from one frame's start — from the prediction turned by
        // each of `hypothesis_angles` either way about the table's two
        // horizontal axes; the fit of the highest quality wins (the
        // prediction unless another beats it by `hypothesis_margin`).
        let mut best = rate(icp(&gated, rot, t, max_d2, params.iterations), f.depth, n_gated);
        let base = best.quality;
        let poor = best.score < params.hypothesis_below * n_gated as f64;
        for &deg in params.hypothesis_angles.iter().filter(|_| poor) {
            if deg <= 0.0 {
                continue;
            }
            for axis_k in 0..2 {
                for sign in [1.0, -1.0] {
                    let mut ax = Vector3::zeros();
                    ax[axis_k] = sign;
                    let turn = UnitQuaternion::from_scaled_axis(ax * deg.to_radians());
                    // Tilted about the edge it tips over: the lowest model
                    // points' furthest one in the direction the top moves.
                    let (r_h, t_h) = pivot(turn, ax, rot, t);
                    let fit = rate(icp(&gated, r_h, t_h, max_d2, params.iterations), f.depth, n_gated);
                    if fit.quality > best.quality.max(base + params.hypothesis_margin) {
                        best = fit;
                    }
                }
            }
        }
        // A doubtful or lost fit: a global search over orientations about
        // the observed object, within a wider gate.
        let lost = best.count < params.min_inliers;
        // A fit of negative quality (more of it in free space or off the
        // table than matched) is searched in every frame.
        let due = last_global.is_none_or(|g| i >= g + params.global_every) || best.quality < 0.0;
        if lost || (best.quality < params.doubtful_below && due) {
            last_global = Some(i);
            global_searches.push(i);
            // Around the predicted centroid lowered to at most the model's
            // radius above the table (an object on the table has its
            // centroid no higher; a fit lost to the arm above it is),
            // points up to the height the model can reach in any pose.
            let nt = Vector3::from(tn);
            let lift = height_of(&cv);
            let gc = cv - nt * (lift - lift.clamp(0.0, radius));
            gate_points(
                f.depth,
                [gc[0], gc[1], gc[2]],
                radius + params.global_gate,
                2.0 * radius + params.top_margin,
                &mut wide,
            );
            let n_wide = wide.len();
            let mut starts = vec![(best.rot, best.t), (rot_pred, t_pred)];
            // Two horizontal unit vectors of the table.
            let e0 = if nt[0].abs() < 0.9 { Vector3::x() } else { Vector3::y() };
            let h0 = (e0 - nt * nt.dot(&e0)).normalize();
            let h1 = nt.cross(&h0);
            for &deg in &params.global_tilts {
                let dirs = if deg <= 0.0 {
                    1
                } else if deg >= 180.0 {
                    4
                } else {
                    8
                };
                for d in 0..dirs {
                    let phi = d as f64 * std::f64::consts::FRAC_PI_4;
                    let ax = h0 * phi.cos() + h1 * phi.sin();
                    let r = UnitQuaternion::from_scaled_axis(ax * deg.to_radians()) * rot_pred;
                    // Rest the turned model on the table, its centroid over
                    // the mean of the points it can reach.
                    let rel: Vec<Vector3<f64>> = tree.points.iter().map(|m| r * (Vector3::from(*m) - s)).collect();
                    let low = rel.iter().map(|p| nt.dot(p)).fold(f64::INFINITY, f64::min);
                    let high = rel.iter().map(|p| nt.dot(p)).fold(f64::NEG_INFINITY, f64::max);
                    let under: Vec<&[f64; 3]> = wide
                        .iter()
                        .filter(|p| height_of(&Vector3::from(**p)) <= high - low + params.top_margin)
                        .collect();
                    if under.is_empty() {
                        continue;
                    }
                    let m = under.iter().fold(Vector3::zeros(), |acc, p| acc + Vector3::from(**p)) / under.len() as f64;
                    // The centroid: over the points' mean, at the height
                    // that puts the lowest model point on the table.
                    let centre = m - nt * height_of(&m) + nt * (-low);
                    let tc = centre - s;
                    starts.push((r, [tc[0], tc[1], tc[2]]));
                }
            }
            // Coarse ICP (pairs within 2.5 inlier distances) from every
            // start; the best distinct coarse fits are refined.
            let coarse = (2.5 * params.inlier_distance).powi(2);
            let mut rough: Vec<Fit> = starts
                .into_iter()
                .map(|(r, tt)| rate(icp(&wide, r, tt, coarse, params.iterations / 2 + 1), f.depth, n_wide))
                .filter(|f| f.quality.is_finite())
                .collect();
            // Stable: equal qualities keep the starts' order.
            rough.sort_by(|a, b| b.quality.total_cmp(&a.quality));
            let mut kept: Vec<Fit> = Vec::new();
            for r in rough {
                if kept.len() >= params.global_refine {
                    break;
                }
                let same = kept.iter().any(|k| {
                    let moved = (0..3).map(|a| (k.t[a] - r.t[a]).powi(2)).sum::<f64>().sqrt();
                    k.rot.angle_to(&r.rot) < 0.1 && moved < params.inlier_distance
                });
                if !same {
                    kept.push(r);
                }
            }
            let fits: Vec<Fit> = kept
                .into_iter()
                .map(|r| rate(icp(&wide, r.rot, r.t, max_d2, params.iterations), f.depth, n_wide))
                .collect();
            let top = fits.iter().map(|f| f.quality).fold(f64::NEG_INFINITY, f64::max);
            if top.is_finite() {
                // Near-equal fits (a box turned 180° looks the same): the
                // one continuous with the tracked motion.
                // The reference is the last confident orientation (a
                // doubtful fit may have turned the wrong way), or the
                // prediction.
                let reference = confident.unwrap_or(rot_pred);
                let chosen = fits
                    .into_iter()
                    .filter(|f| f.quality >= top - params.global_margin)
                    .min_by(|a, b| reference.angle_to(&a.rot).total_cmp(&reference.angle_to(&b.rot)));
                if let Some(g) = chosen {
                    if lost || g.quality > best.quality {
                        // A jump: the motion before it predicts nothing.
                        let moved = (0..3).map(|a| (g.t[a] - best.t[a]).powi(2)).sum::<f64>().sqrt();
                        if lost || g.rot.angle_to(&best.rot) > 0.1 || moved > params.inlier_distance {
                            motion_from = i + 1;
                        }
                        best = g;
                    }
                }
            }
        }
        let Fit {
            rot: r_fit,
            t: t_fit,
            count,
            resid,
            used,
            plane,
            quality: q_fit,
            ..
        } = best;
        rot = r_fit;
        t = t_fit;
        if q_fit >= params.doubtful_below {
            confident = Some(rot);
        }
        if count >= params.min_inliers {
            info = plane;
        }
        if count < params.min_inliers {
            return Err(PerceptionError::NoObject {
                reason: format!(
                    "cloud tracker lost the object at frame {i}: {count} ICP inliers < min_inliers {} ({} points in the gate, {} in the global search's)",
                    params.min_inliers,
                    n_gated,
                    wide.len()
                ),
            });
        }
        // The registered model's bounding box in the image.
        let tv = Vector3::from(t);
        let (mut u0, mut v0, mut u1, mut v1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for corner in 0..8 {
            let m = Vector3::from([0, 1, 2].map(|a| if corner >> a & 1 == 0 { lo[a] } else { hi[a] }));
            let p = rot * (m - s) + s + tv;
            if let Some([u, v]) = table_to_pixel([p[0], p[1], p[2]], k, camera_to_table) {
                u0 = u0.min(u);
                v0 = v0.min(v);
                u1 = u1.max(u);
                v1 = v1.max(v);
            }
        }
        let window = (u0.is_finite() && u1.is_finite()).then(|| ImageWindow {
            centre: [(u0 + u1) / 2.0, (v0 + v1) / 2.0],
            half_size: [(u1 - u0) / 2.0, (v1 - v0) / 2.0],
        });
        points.push(TrackPoint {
            frame: i,
            t: f.t,
            position: [start[0] + t[0], start[1] + t[1], start[2] + t[2]],
            window,
        });
        translations.push(t);
        rotations.push(rot);
        inliers.push(count);
        residuals.push(resid);
        iterations.push(used);
        quality.push(q_fit);
    }
    let poses = points
        .iter()
        .zip(&rotations)
        .map(|(p, r)| Pose {
            position: p.position,
            orientation: [r.i, r.j, r.k, r.w],
        })
        .collect();
    Ok(CloudTracking {
        trajectory: Trajectory { points },
        poses,
        translations,
        inliers,
        residuals,
        iterations,
        quality,
        global_searches,
        model: tree.points,
        centre: start,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The search in recursion, as [`KdTree::nearest`] was written first,
    /// with subtrees of at most `leaf` points scanned whole (`leaf` 1: node
    /// by node throughout, as it was first written).
    fn nearest_by_recursion(t: &KdTree, q: [f64; 3], mut best: f64, leaf: usize) -> (f64, Option<usize>) {
        fn search(t: &KdTree, lo: usize, hi: usize, q: [f64; 3], best: &mut f64, arg: &mut Option<usize>, leaf: usize) {
            if lo >= hi {
                return;
            }
            if hi - lo <= leaf {
                for j in lo..hi {
                    let p = t.points[j];
                    let d2 = dist2(&p, &q);
                    if d2 < *best {
                        *best = d2;
                        *arg = Some(j);
                    }
                }
                return;
            }
            let mid = lo + (hi - lo) / 2;
            let p = t.points[mid];
            let d2 = dist2(&p, &q);
            if d2 < *best {
                *best = d2;
                *arg = Some(mid);
            }
            if hi - lo == 1 {
                return;
            }
            let a = t.axis[mid] as usize;
            let diff = q[a] - p[a];
            let (near, far) = if diff < 0.0 {
                ((lo, mid), (mid + 1, hi))
            } else {
                ((mid + 1, hi), (lo, mid))
            };
            search(t, near.0, near.1, q, best, arg, leaf);
            if diff * diff < *best {
                search(t, far.0, far.1, q, best, arg, leaf);
            }
        }
        let mut arg = None;
        search(t, 0, t.points.len(), q, &mut best, &mut arg, leaf);
        (best, arg)
    }

    /// The search with a stack of its own finds what the recursion finds,
    /// the same point of a tie included (points on a coarse grid, each twice,
    /// queries on and between them), within any bound.
    #[test]
    fn kd_tree_search_without_recursion_finds_what_recursion_finds() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for n in [0usize, 1, 2, 3, 7, 64, 1000] {
            // Each point twice (a tie for every query), on a coarse grid.
            let pts: Vec<[f64; 3]> = (0..n.div_ceil(2))
                .map(|_| [(); 3].map(|_| f64::from(rng.random_range(0..6u8)) / 4.0))
                .flat_map(|p| [p, p])
                .take(n)
                .collect();
            let tree = KdTree::new(pts);
            for _ in 0..300 {
                let q = [(); 3].map(|_| f64::from(rng.random_range(-2..14i8)) / 8.0);
                for bound in [f64::INFINITY, 0.05, 0.0, f64::NAN] {
                    let (a, b) = (tree.nearest(q, bound), nearest_by_recursion(&tree, q, bound, LEAF));
                    assert_eq!(
                        (a.0.to_bits(), a.1),
                        (b.0.to_bits(), b.1),
                        "{n} points, {q:?} within {bound}"
                    );
                }
            }
        }
    }

    /// Scanning the small subtrees whole finds what the search node by node
    /// finds: the same squared distance always (ties on a coarse grid
    /// included), and the same point where no two points are equally near
    /// (points at random; where two are, the scan may find the other).
    #[test]
    fn scanning_small_subtrees_finds_what_the_node_by_node_search_finds() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        for (n, grid) in [
            (0usize, false),
            (1, false),
            (5, true),
            (17, false),
            (300, true),
            (300, false),
            (3000, false),
        ] {
            let pts: Vec<[f64; 3]> = (0..n)
                .map(|_| {
                    [(); 3].map(|_| {
                        if grid {
                            f64::from(rng.random_range(0..6u8)) / 4.0
                        } else {
                            rng.random::<f64>()
                        }
                    })
                })
                .collect();
            let tree = KdTree::new(pts);
            for _ in 0..300 {
                let q = [(); 3].map(|_| rng.random_range(-0.2..1.4));
                for bound in [f64::INFINITY, 0.01, 0.0, f64::NAN] {
                    let (a, b) = (tree.nearest(q, bound), nearest_by_recursion(&tree, q, bound, 1));
                    assert_eq!(a.0.to_bits(), b.0.to_bits(), "{n} points, {q:?} within {bound}");
                    if grid {
                        assert_eq!(a.1.is_some(), b.1.is_some(), "{n} points, {q:?} within {bound}");
                    } else {
                        assert_eq!(a.1, b.1, "{n} points, {q:?} within {bound}");
                    }
                }
            }
        }
    }

    #[test]
    fn kd_tree_finds_the_nearest_point() {
        let mut pts = Vec::new();
        for i in 0..500 {
            let x = i as f64 * 0.618_034 % 1.0;
            let y = i as f64 * 0.414_213 % 1.0;
            let z = i as f64 * 0.732_050 % 1.0;
            pts.push([x, y, z]);
        }
        let tree = KdTree::new(pts.clone());
        for q in [[0.5, 0.5, 0.5], [0.1, 0.9, 0.3], [1.2, -0.1, 0.5]] {
            let brute = pts
                .iter()
                .map(|p| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
                .fold(f64::INFINITY, f64::min);
            let (d2, j) = tree.nearest(q, f64::INFINITY);
            assert!((d2 - brute).abs() < 1e-15 && j.is_some());
        }
        assert_eq!(tree.nearest([5.0, 5.0, 5.0], 0.01).1, None);
        let mut near = Vec::new();
        tree.within([0.5, 0.5, 0.5], 0.04, &mut near);
        let brute = pts
            .iter()
            .filter(|p| (p[0] - 0.5f64).powi(2) + (p[1] - 0.5f64).powi(2) + (p[2] - 0.5f64).powi(2) <= 0.04)
            .count();
        assert_eq!(near.len(), brute);
        assert!(brute > 5);
    }

    #[test]
    fn normals_of_a_plane_are_its_normal() {
        let pts: Vec<[f64; 3]> = (0..400)
            .map(|i| [(i % 20) as f64 * 0.004, (i / 20) as f64 * 0.004, 0.1])
            .collect();
        let tree = KdTree::new(pts);
        for n in normals(&tree, 0.012) {
            assert!((n[2].abs() - 1.0).abs() < 1e-9, "{n:?}");
        }
    }

    #[test]
    fn voxel_thinning_averages_cells() {
        let p = voxel_thin(
            &[[0.001, 0.001, 0.001], [0.003, 0.003, 0.003], [0.011, 0.0, 0.0]],
            0.005,
        );
        assert_eq!(p.len(), 2);
        assert!((p[0][0] - 0.002).abs() < 1e-9);
    }
}
