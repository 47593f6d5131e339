//! Ground-truth affordance labels from the simulator's true motion — for
//! scoring only. The labels of the thesis were given by hand after watching
//! each push (Secs. 7.3.1, 7.4.1); here a documented rule over the object's
//! true pose at every physics step gives them instead:
//!
//! * **toppling** — the face the object rests on changed between the start
//!   of the push and the end of the trial ([`rest_face`]);
//! * **rolling** — otherwise, the object has a round part of radius `r`,
//!   travelled at least [`MIN_TRAVEL`] along the table, and its rotation
//!   about horizontal axes `θ = ∫ |ω_xy| dt` accounts for at least
//!   [`MIN_ROLLED_SHARE`] of that travel `s = ∫ |v_xy| dt` as rolling without
//!   slipping would (`θ·r / s ≥ ½`; pure rolling gives 1, pure sliding 0);
//! * **translating** — everything else (sliding, or hardly moving).
//!
//! The Katana campaign of Sec. 7.3 has two labels, rolling and non-rolling
//! (translating or toppling); the KUKA campaign of Sec. 7.4 all three.
//!
//! The two thresholds are fixed by the physics (the midpoint between sliding
//! and rolling without slipping; 2 cm, well above the tracker's noise), not
//! chosen by looking at any campaign's results. The labels go to the
//! campaign log for evaluation and never to the learner (a test trains with
//! them replaced by garbage and gets the same model).

use afford_sim::catalogue::{ObjectSpec, Primitive};
use afford_sim::trial::{GroundTruth, Outcome};
use serde::{Deserialize, Serialize};

use crate::error::{Result, RigError};

/// Least travel along the table (m) for a push to count as rolling.
pub const MIN_TRAVEL: f64 = 0.02;
/// Least share of the travel that rotation about horizontal axes must
/// account for (`θ·r / s`) for a push to count as rolling.
pub const MIN_ROLLED_SHARE: f64 = 0.5;

/// The affordance classes a campaign is scored against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LabelScheme {
    /// Rolling vs non-rolling (the Katana experiment, Sec. 7.3.1).
    RollingNonRolling,
    /// Rolling, translating, toppling (the KUKA experiment, Sec. 7.4.1).
    RollingTranslatingToppling,
}

impl LabelScheme {
    /// Parses `rolling-non-rolling` or `rolling-translating-toppling`.
    pub fn parse(s: &str) -> Result<LabelScheme> {
        match s.trim() {
            "rolling-non-rolling" => Ok(LabelScheme::RollingNonRolling),
            "rolling-translating-toppling" => Ok(LabelScheme::RollingTranslatingToppling),
            other => Err(RigError::Usage(format!(
                "labels `{other}`: unknown; valid: rolling-non-rolling, rolling-translating-toppling"
            ))),
        }
    }

    /// The class names, in class-index order.
    pub fn names(self) -> &'static [&'static str] {
        match self {
            LabelScheme::RollingNonRolling => &["rolling", "non-rolling"],
            LabelScheme::RollingTranslatingToppling => &["rolling", "translating", "toppling"],
        }
    }

    /// The class of a motion under this scheme.
    pub fn class_of(self, m: &Motion) -> usize {
        match (self, m.kind()) {
            (_, MotionKind::Rolling) => 0,
            (LabelScheme::RollingNonRolling, _) => 1,
            (LabelScheme::RollingTranslatingToppling, MotionKind::Translating) => 1,
            (LabelScheme::RollingTranslatingToppling, MotionKind::Toppling) => 2,
        }
    }
}

/// The three kinds of motion the rule tells apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionKind {
    /// Rolled without (much) slipping.
    Rolling,
    /// Slid, or hardly moved.
    Translating,
    /// Came to rest on another face.
    Toppling,
}

/// What the rule measured of one trial's true motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    /// Path length of the object's centre on the table from the push start (m).
    pub travel: f64,
    /// Rotation about horizontal axes from the push start, `∫ |ω_xy| dt` (rad).
    pub rolled: f64,
    /// Radius of the object's largest round part (m), if it has one.
    pub roll_radius: Option<f64>,
    /// The face it rested on at the push start.
    pub face_before: String,
    /// The face it rests on at the end.
    pub face_after: String,
    /// Final centre position on the table, world x, y (m).
    pub end_xy: [f64; 2],
    /// The centre's path on the table, world x, y (m), every tenth of a second.
    pub path: Vec<[f64; 2]>,
}

impl Motion {
    /// The share of the travel that rolling without slipping would give, `θ·r / s`.
    pub fn rolled_share(&self) -> Option<f64> {
        let r = self.roll_radius?;
        (self.travel > 0.0).then(|| self.rolled * r / self.travel)
    }

    /// Toppling, rolling or translating, by the rule of this module.
    pub fn kind(&self) -> MotionKind {
        if self.face_before != self.face_after {
            MotionKind::Toppling
        } else if self.travel >= MIN_TRAVEL && self.rolled_share().is_some_and(|s| s >= MIN_ROLLED_SHARE) {
            MotionKind::Rolling
        } else {
            MotionKind::Translating
        }
    }
}

/// Rotates `v` by the inverse of the unit quaternion `q = [x, y, z, w]`:
/// a world direction in the body frame.
fn to_body(q: [f32; 4], v: [f64; 3]) -> [f64; 3] {
    let [x, y, z, w] = q.map(f64::from);
    // R(q)ᵀ v = R(q*) v, q* = (−x, −y, −z, w).
    let (qx, qy, qz) = (-x, -y, -z);
    let t = [
        2.0 * (qy * v[2] - qz * v[1]),
        2.0 * (qz * v[0] - qx * v[2]),
        2.0 * (qx * v[1] - qy * v[0]),
    ];
    [
        v[0] + w * t[0] + (qy * t[2] - qz * t[1]),
        v[1] + w * t[1] + (qz * t[0] - qx * t[2]),
        v[2] + w * t[2] + (qx * t[1] - qy * t[0]),
    ]
}

/// The object's largest part by volume (its shape for the rule).
fn main_part(spec: &ObjectSpec) -> Option<&Primitive> {
    spec.parts
        .iter()
        .map(|p| &p.primitive)
        .max_by(|a, b| a.volume().total_cmp(&b.volume()))
}

/// The face an object in orientation `q` rests on, named in its body frame:
/// for a box the body axis that points down (`+x` … `-z`); for a cylinder
/// or capsule (axis along body z) a cap (`+z`, `-z`, when the axis is within
/// 45° of vertical) or its `side`; a sphere always rests on `any` face.
pub fn rest_face(spec: &ObjectSpec, q: [f32; 4]) -> String {
    let d = to_body(q, [0.0, 0.0, -1.0]);
    let signed = |k: usize| format!("{}{}", if d[k] >= 0.0 { "+" } else { "-" }, ["x", "y", "z"][k]);
    match main_part(spec) {
        Some(Primitive::Sphere { .. }) => "any".into(),
        Some(Primitive::Cylinder { .. } | Primitive::Capsule { .. }) => {
            if d[2].abs() > std::f64::consts::FRAC_1_SQRT_2 {
                signed(2)
            } else {
                "side".into()
            }
        }
        _ => {
            let k = (0..3).max_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs())).unwrap_or(2);
            signed(k)
        }
    }
}

/// Measures the motion of a simulated trial from the push start on.
pub fn motion(truth: &GroundTruth, spec: &ObjectSpec) -> Result<Motion> {
    let steps = &truth.steps;
    let start = steps
        .iter()
        .position(|s| s.t >= truth.push_start - 1e-6)
        .ok_or_else(|| RigError::Usage(format!("trial of `{}`: no step after the push start", truth.object)))?;
    let dt = f64::from(truth.dt);
    let (mut travel, mut rolled) = (0.0, 0.0);
    let mut path = Vec::new();
    let mut next_t = f64::NEG_INFINITY;
    for s in &steps[start..] {
        let v = s.linvel.map(f64::from);
        let w = s.angvel.map(f64::from);
        travel += v[0].hypot(v[1]) * dt;
        rolled += w[0].hypot(w[1]) * dt;
        if f64::from(s.t) >= next_t {
            path.push([f64::from(s.position[0]), f64::from(s.position[1])]);
            next_t = f64::from(s.t) + 0.1;
        }
    }
    let last = steps.last().expect("steps after the start exist");
    let end_xy = [f64::from(last.position[0]), f64::from(last.position[1])];
    if path.last() != Some(&end_xy) {
        path.push(end_xy);
    }
    let roll_radius = spec
        .parts
        .iter()
        .filter_map(|p| match p.primitive {
            Primitive::Cylinder { radius, .. } | Primitive::Capsule { radius, .. } | Primitive::Sphere { radius } => {
                Some((p.primitive.volume(), f64::from(radius)))
            }
            Primitive::Box { .. } => None,
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, r)| r);
    Ok(Motion {
        travel,
        rolled,
        roll_radius,
        face_before: rest_face(spec, steps[start].orientation),
        face_after: rest_face(spec, last.orientation),
        end_xy,
        path,
    })
}

/// The ground truth of one trial as the campaign log keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthRecord {
    /// The class name under the campaign's [`LabelScheme`].
    pub label: String,
    /// The class index under the scheme.
    pub class: usize,
    /// The measured motion.
    pub motion: Motion,
    /// How the simulated trial ended.
    pub outcome: Outcome,
}

/// Labels one simulated trial.
pub fn label(truth: &GroundTruth, spec: &ObjectSpec, scheme: LabelScheme) -> Result<TruthRecord> {
    let m = motion(truth, spec)?;
    let class = scheme.class_of(&m);
    Ok(TruthRecord {
        label: scheme.names()[class].to_string(),
        class,
        motion: m,
        outcome: truth.outcome,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion_with(travel: f64, rolled: f64, r: Option<f64>, before: &str, after: &str) -> Motion {
        Motion {
            travel,
            rolled,
            roll_radius: r,
            face_before: before.into(),
            face_after: after.into(),
            end_xy: [0.0; 2],
            path: vec![],
        }
    }

    #[test]
    fn the_rule_tells_rolling_sliding_and_toppling_apart() {
        // a can rolling 15 cm without slipping: θ = s / r
        let rolling = motion_with(0.15, 0.15 / 0.033, Some(0.033), "side", "side");
        assert_eq!(rolling.kind(), MotionKind::Rolling);
        // the same can sliding on its side with a little spin
        let sliding = motion_with(0.15, 0.5, Some(0.033), "side", "side");
        assert_eq!(sliding.kind(), MotionKind::Translating);
        // a box cannot roll, whatever it rotates
        assert_eq!(motion_with(0.15, 9.0, None, "-z", "-z").kind(), MotionKind::Translating);
        // a box on another face toppled
        assert_eq!(motion_with(0.05, 1.6, None, "-z", "+x").kind(), MotionKind::Toppling);
        // barely moved
        assert_eq!(
            motion_with(0.01, 0.3, Some(0.033), "side", "side").kind(),
            MotionKind::Translating
        );
        assert_eq!(LabelScheme::RollingNonRolling.class_of(&sliding), 1);
        assert_eq!(
            LabelScheme::RollingTranslatingToppling.class_of(&motion_with(0.05, 1.6, None, "-z", "+x")),
            2
        );
    }

    #[test]
    fn rest_faces_follow_the_orientation() {
        let cat = afford_sim::catalogue::Catalogue::parse(
            r#"
[objects.b]
description = "box"
mass = 0.1
friction = 0.4
parts = [{ kind = "box", size = [0.1, 0.2, 0.3] }]
texture = { pattern = "plain", primary = [1, 2, 3] }
[objects.c]
description = "can"
mass = 0.1
friction = 0.4
parts = [{ kind = "cylinder", radius = 0.03, height = 0.1 }]
texture = { pattern = "plain", primary = [1, 2, 3] }
"#,
            "test.toml",
        )
        .unwrap();
        let (b, c) = (cat.get("b").unwrap(), cat.get("c").unwrap());
        let id = [0.0, 0.0, 0.0, 1.0];
        assert_eq!(rest_face(b, id), "-z");
        // a quarter turn about world x maps body (x, y, z) to world (x, −z, y):
        // body −y points down
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let qx = [s, 0.0, 0.0, s];
        assert_eq!(rest_face(b, qx), "-y");
        assert_eq!(rest_face(c, id), "-z");
        assert_eq!(rest_face(c, qx), "side");
        // a half turn about world y turns the box upside down
        assert_eq!(rest_face(b, [0.0, 1.0, 0.0, 0.0]), "+z");
    }

    #[test]
    fn an_unknown_scheme_lists_the_valid_ones() {
        let e = LabelScheme::parse("sliding").unwrap_err().to_string();
        assert!(
            e.contains("rolling-non-rolling") && e.contains("rolling-translating-toppling"),
            "{e}"
        );
    }
}
