//! Parts-based 3-D shape features of a segmented object cloud (thesis
//! Sec. 6.2.1.3): O^b (36 features, Katana/camera rig) and O^c (49 features,
//! KUKA-LWR/Kinect rig).
//!
//! For the object cloud and for parts of it, the thesis fits a plane and the
//! quadric of Eq. 6.1 and takes
//! * the **plane normal**'s x and y components (the z component is dropped,
//!   "since the point clouds were normalized with respect to the workspace
//!   coordinate frame"), and
//! * the two **curvatures**: the eigenvalues of `[[a, b], [b, c]]` of the
//!   quadric `Z = aX² + bXY + cY² + dX + eY + f`;
//! * for O^c also the part's **centroid** x, y, z.
//!
//! ## Conventions (fixed here so that features compare across objects)
//!
//! * **Frame.** Points are in the table frame (world: z up, the table top
//!   z = 0, metres), which is also the frame of the part splits and of the
//!   curvature axes. The parts are *not* taken in the cloud's principal axes:
//!   the thesis reads its curvature features against fixed workspace axes
//!   (Sec. 7.3: "O_3^b, or the object curvature along the x-dimension (along
//!   the rolling direction)"; Sec. 7.4: "O_28^c (y-axis split front side part
//!   y-curvature)").
//! * **Even splits.** Each axis is divided at the *midpoint of the cloud's
//!   extent* along it — geometric halves, not the median (equal point
//!   counts): the thesis notes that the x-split side nearer the stereo camera
//!   "produced more 3-D points" (Sec. 7.3, discussion of O_9^b), which a
//!   median split would rule out. The extent is taken between the
//!   [`Features3dParams::extent_trim`] and `1 − extent_trim` quantiles (2 % by
//!   default) so that a few stray depth points cannot move the split; 0 gives
//!   the bounding-box midpoint. The x-y split uses the same two planes
//!   (quadrants), as Fig. 6.8 shows the partitioning planes per dimension.
//! * **Part names.** The half with the *smaller* coordinate is `left` (x),
//!   `front` (y), `bottom` (z); the other is `right`, `back`, `top`. A point
//!   exactly on a split plane goes to the upper half. (On the simulated
//!   Katana rig the stereo camera is at larger x than the object, so "right"
//!   is the camera side, as in the thesis.)
//! * **Normal sign.** The plane normal is a unit vector oriented up (+z,
//!   `normal.z ≥ 0`; notes.md "Robot rig and vision", [`crate::plane::fit_plane_lsq`]).
//!   A part whose plane is vertical (`normal.z ≈ 0`) has an arbitrary sign.
//! * **Curvature order and sign.** The two eigenvalues are assigned to axes:
//!   the first curvature feature is the eigenvalue whose eigenvector is
//!   nearer the x axis (`|v_x| ≥ |v_y|`), the second the one nearer the y
//!   axis — "x-curvature" and "y-curvature" as the thesis names them. (At an
//!   exactly diagonal eigenvector the larger eigenvalue comes first.) The
//!   values are the raw eigenvalues of Eq. 6.1 in 1/m (half the geometric
//!   principal curvature, see [`crate::quadric`]); a surface bulging up
//!   towards the camera, such as the top of a lying can, is *negative*
//!   (≈ −1/(2R) across the can's axis), a flat face ≈ 0.
//!
//! ## Unavailable parts: NaN (documented), whole-object failures: errors
//!
//! A part with fewer than [`Features3dParams::min_part_points`] points (e.g.
//! the z-split bottom of a cloud that is a single noise-free flat face seen from
//! above, which has no points below the face), or whose fit is degenerate,
//! has no features: they are **NaN, meaning "genuinely unavailable"**, which the
//! learner treats as missing (notes.md, "Missing values"). Per feature:
//! centroid NaN only if the part has too few points; normal NaN also if the
//! part's points are collinear; curvatures NaN also if the part is
//! near-vertical — its plane normal's z below [`Features3dParams::min_normal_z`]
//! (0.25, steeper than ≈ 75.5°) — or degenerate in X–Y. Eq. 6.1 describes
//! height over the table, which a wall is not: a vertical wall seen edge-on
//! projects to a line, and one with ±0.3 mm of depth noise gave eigenvalues
//! of −15 000 1/m (a can gives −20), values that would swamp the learner's
//! scaling. (On the KUKA rig this is typically the z-split bottom part of a
//! box, i.e. its side walls.) The *global* cloud follows the same rule for
//! its curvatures — a box standing upright or on its side before the Kinect
//! shows it mostly a wall, and its global curvatures are NaN — unless
//! [`Features3dParams::require_global_curvature`] makes that an error (as
//! it was before: 40 of the 126 KUKA campaign pushes failed on it). The
//! global cloud must give its centroid and normal: otherwise the whole call
//! fails with a typed error ([`PerceptionError::TooFewPoints`] or
//! [`PerceptionError::FitFailed`]), as does a non-finite point
//! ([`PerceptionError::InvalidInput`]).
//!
//! ## Feature order
//!
//! O^b, 4 per part — normal x, normal y, curvature x, curvature y — over the
//! parts [`Part::KATANA`]: global (O1b–O4b), x-split left (O5b–O8b), right
//! (O9b–O12b), y-split front (O13b–O16b), back (O17b–O20b), x-y split
//! front-left (O21b–O24b), front-right (O25b–O28b), back-left (O29b–O32b),
//! back-right (O33b–O36b).
//!
//! O^c, 7 per part — centroid x, y, z, normal x, y, curvature x, y — over
//! [`Part::KUKA`]: global (O1c–O7c), left (O8c–O14c), right (O15c–O21c),
//! front (O22c–O28c), back (O29c–O35c), z-split top (O36c–O42c), bottom
//! (O43c–O49c).

use crate::error::{PerceptionError, Result};
use crate::features::FeatureVector;
use crate::plane::fit_plane_lsq;
use crate::quadric::{fit_quadric_with, QuadricFit, QuadricFitting};

/// Number of O^b features (Sec. 6.2.1.3, Katana rig).
pub const N_OB: usize = 36;
/// Number of O^c features (Sec. 6.2.1.3, KUKA rig).
pub const N_OC: usize = 49;

/// A part of the object cloud (Sec. 6.2.1.3, Fig. 6.8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Part {
    /// The whole object cloud.
    Global,
    /// x-split, smaller x.
    Left,
    /// x-split, larger x.
    Right,
    /// y-split, smaller y.
    Front,
    /// y-split, larger y.
    Back,
    /// x-y split, smaller x and smaller y.
    FrontLeft,
    /// x-y split, larger x and smaller y.
    FrontRight,
    /// x-y split, smaller x and larger y.
    BackLeft,
    /// x-y split, larger x and larger y.
    BackRight,
    /// z-split, larger z.
    Top,
    /// z-split, smaller z.
    Bottom,
}

impl Part {
    /// The nine parts of O^b in the thesis's order (O_{1…4}^b … O_{33…36}^b).
    pub const KATANA: [Part; 9] = [
        Part::Global,
        Part::Left,
        Part::Right,
        Part::Front,
        Part::Back,
        Part::FrontLeft,
        Part::FrontRight,
        Part::BackLeft,
        Part::BackRight,
    ];

    /// The seven parts of O^c in the thesis's order (O_{1…7}^c … O_{43…49}^c).
    pub const KUKA: [Part; 7] = [
        Part::Global,
        Part::Left,
        Part::Right,
        Part::Front,
        Part::Back,
        Part::Top,
        Part::Bottom,
    ];

    /// A short name (`"global"`, `"front-left"`, …) for reports.
    pub fn name(self) -> &'static str {
        match self {
            Part::Global => "global",
            Part::Left => "left",
            Part::Right => "right",
            Part::Front => "front",
            Part::Back => "back",
            Part::FrontLeft => "front-left",
            Part::FrontRight => "front-right",
            Part::BackLeft => "back-left",
            Part::BackRight => "back-right",
            Part::Top => "top",
            Part::Bottom => "bottom",
        }
    }

    /// Whether table-frame point `p` belongs to this part, given the split planes.
    pub fn contains(self, p: [f32; 3], s: &Splits) -> bool {
        let (x, y, z) = (p[0] as f64 >= s.x, p[1] as f64 >= s.y, p[2] as f64 >= s.z);
        match self {
            Part::Global => true,
            Part::Left => !x,
            Part::Right => x,
            Part::Front => !y,
            Part::Back => y,
            Part::FrontLeft => !x && !y,
            Part::FrontRight => x && !y,
            Part::BackLeft => !x && y,
            Part::BackRight => x && y,
            Part::Top => z,
            Part::Bottom => !z,
        }
    }
}

/// Settings of the parts-based features (Sec. 6.2.1.3; the thesis gives no values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Features3dParams {
    /// A part with fewer points has NaN features (the global cloud: an error).
    /// Default 20: the quadric has six unknowns, and fewer than ~20 points of
    /// stereo or Kinect depth give curvatures dominated by noise.
    pub min_part_points: usize,
    /// Quantile (0 ≤ q < 0.5) trimmed from each end of every axis before
    /// taking the midpoint of the extent as the split. Default 0.02.
    pub extent_trim: f64,
    /// The curvatures of a part whose fitted plane has a normal z component
    /// below this (a surface steeper than ≈ 75.5° for the default 0.25) are
    /// unavailable (NaN). Default 0.25.
    pub min_normal_z: f64,
    /// Whether the *global* cloud's curvatures are required: `false` (the
    /// default) makes them NaN, like any part's, when the object shows the
    /// camera mostly a wall (a box standing upright or on its side in front
    /// of the Kinect); `true` makes that whole trial a
    /// [`PerceptionError::FitFailed`], as before — 40 of the 126 pushes of
    /// the KUKA campaign (`docs/results/kuka.md`).
    pub require_global_curvature: bool,
    /// How Eq. 6.1 is fitted to each part: least squares as the thesis
    /// does (the default) or Tukey's biweight, which gives no weight to
    /// depth smeared across an occlusion edge ([`QuadricFitting`]).
    pub quadric_fitting: QuadricFitting,
}

impl Default for Features3dParams {
    fn default() -> Self {
        Features3dParams {
            min_part_points: 20,
            extent_trim: 0.02,
            min_normal_z: 0.25,
            require_global_curvature: false,
            quadric_fitting: QuadricFitting::LeastSquares,
        }
    }
}

/// The split planes `x = x`, `y = y`, `z = z` of the even part division
/// (Sec. 6.2.1.3, Fig. 6.8), table frame (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Splits {
    /// The x-split plane.
    pub x: f64,
    /// The y-split plane.
    pub y: f64,
    /// The z-split plane.
    pub z: f64,
}

/// The surface fits of one part (Sec. 6.2.1.3); `None` = genuinely unavailable
/// (too few points or a degenerate fit, see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct PartSurface {
    /// Which part.
    pub part: Part,
    /// Number of points in the part.
    pub points: usize,
    /// Centroid (table frame, m): the O^c centroid features.
    pub centroid: Option<[f64; 3]>,
    /// Unit plane normal, `z ≥ 0`: its x and y are the normal features.
    pub normal: Option<[f64; 3]>,
    /// The quadric of Eq. 6.1.
    pub quadric: Option<QuadricFit>,
    /// `[x-curvature, y-curvature]`: the quadric's eigenvalues assigned to
    /// the axes by [`axis_curvatures`] (1/m).
    pub curvatures: Option<[f64; 2]>,
}

impl PartSurface {
    /// `[normal x, normal y, curvature x, curvature y]`, NaN where unavailable (O^b per part).
    pub fn features_b(&self) -> [f64; 4] {
        let n = self.normal.map_or([f64::NAN; 2], |n| [n[0], n[1]]);
        let k = self.curvatures.unwrap_or([f64::NAN; 2]);
        [n[0], n[1], k[0], k[1]]
    }

    /// `[centroid x, y, z, normal x, y, curvature x, y]`, NaN where unavailable (O^c per part).
    pub fn features_c(&self) -> [f64; 7] {
        let c = self.centroid.unwrap_or([f64::NAN; 3]);
        let b = self.features_b();
        [c[0], c[1], c[2], b[0], b[1], b[2], b[3]]
    }
}

/// The two curvature features of a quadric fit, ordered by axis
/// (Sec. 6.2.1.3; Sec. 7.3 names O_3^b "the object curvature along the
/// x-dimension"): `[λ_x, λ_y]`, λ_x the eigenvalue of `[[a, b], [b, c]]`
/// whose eigenvector is nearer the x axis. At a diagonal eigenvector the
/// larger eigenvalue is first.
///
/// ```
/// use afford_perception::features3d::axis_curvatures;
/// use afford_perception::quadric::fit_quadric;
/// // Z = −5 Y² (a ridge along x): flat along x, curved along y.
/// let mut pts = Vec::new();
/// for i in 0..20 {
///     for j in 0..20 {
///         let (x, y) = (i as f32 * 0.005, j as f32 * 0.005 - 0.05);
///         pts.push([x, y, -5.0 * y * y]);
///     }
/// }
/// let k = axis_curvatures(&fit_quadric(&pts).unwrap());
/// assert!(k[0].abs() < 1e-3 && (k[1] + 5.0).abs() < 1e-3);
/// ```
pub fn axis_curvatures(q: &QuadricFit) -> [f64; 2] {
    let v = q.directions[0];
    if v[0].abs() >= v[1].abs() {
        q.eigenvalues
    } else {
        [q.eigenvalues[1], q.eigenvalues[0]]
    }
}

fn check_points(points: &[[f32; 3]], params: &Features3dParams) -> Result<()> {
    if !(params.min_normal_z.is_finite() && (0.0..=1.0).contains(&params.min_normal_z)) {
        return Err(PerceptionError::InvalidInput(format!(
            "min_normal_z must be in [0, 1], got {}",
            params.min_normal_z
        )));
    }
    if !(params.extent_trim.is_finite() && (0.0..0.5).contains(&params.extent_trim)) {
        return Err(PerceptionError::InvalidInput(format!(
            "extent_trim must be in [0, 0.5), got {}",
            params.extent_trim
        )));
    }
    if let Some(i) = points.iter().position(|p| p.iter().any(|x| !x.is_finite())) {
        return Err(PerceptionError::InvalidInput(format!(
            "object cloud point {i} is not finite: {:?}",
            points[i]
        )));
    }
    let needed = params.min_part_points.max(6);
    if points.len() < needed {
        return Err(PerceptionError::TooFewPoints {
            what: "object cloud",
            needed,
            got: points.len(),
        });
    }
    Ok(())
}

/// The even split planes of a cloud (see the module docs): per axis the
/// midpoint of the extent between the `extent_trim` and `1 − extent_trim`
/// quantiles. Errors on fewer than 6 points, non-finite points or bad settings.
///
/// ```
/// use afford_perception::features3d::{split_planes, Features3dParams};
/// let pts: Vec<[f32; 3]> = (0..100).map(|i| [i as f32 * 0.01, 0.0, 0.5]).collect();
/// let s = split_planes(&pts, &Features3dParams { extent_trim: 0.0, ..Default::default() }).unwrap();
/// assert!((s.x - 0.495).abs() < 1e-6 && s.y == 0.0 && (s.z - 0.5).abs() < 1e-6);
/// ```
pub fn split_planes(points: &[[f32; 3]], params: &Features3dParams) -> Result<Splits> {
    check_points(
        points,
        &Features3dParams {
            min_part_points: 1,
            ..*params
        },
    )?;
    let n = points.len();
    let lo = ((params.extent_trim * (n - 1) as f64).round() as usize).min(n - 1);
    let hi = (n - 1 - lo).max(lo);
    let mut coord = vec![0.0f32; n];
    let mut mid = [0.0f64; 3];
    for (axis, m) in mid.iter_mut().enumerate() {
        for (c, p) in coord.iter_mut().zip(points) {
            *c = p[axis];
        }
        let a = *coord.select_nth_unstable_by(lo, f32::total_cmp).1 as f64;
        let b = *coord.select_nth_unstable_by(hi, f32::total_cmp).1 as f64;
        *m = 0.5 * (a + b);
    }
    Ok(Splits {
        x: mid[0],
        y: mid[1],
        z: mid[2],
    })
}

/// Fits one part. With `required` (the global cloud) a failed fit is an
/// error; otherwise it leaves the feature `None`.
fn surface_of(part: Part, pts: &[[f32; 3]], params: &Features3dParams, required: bool) -> Result<PartSurface> {
    let mut s = PartSurface {
        part,
        points: pts.len(),
        centroid: None,
        normal: None,
        quadric: None,
        curvatures: None,
    };
    if pts.len() < params.min_part_points.max(1) {
        return Ok(s);
    }
    let mut c = [0.0f64; 3];
    for p in pts {
        for (acc, x) in c.iter_mut().zip(p) {
            *acc += *x as f64;
        }
    }
    c.iter_mut().for_each(|x| *x /= pts.len() as f64);
    s.centroid = Some(c);
    match fit_plane_lsq(pts) {
        Ok(p) => s.normal = Some(p.normal),
        Err(e) if required => return Err(e),
        Err(_) => return Ok(s),
    }
    let nz = s.normal.map_or(0.0, |n| n[2]);
    if nz < params.min_normal_z {
        if required && params.require_global_curvature {
            return Err(PerceptionError::FitFailed {
                what: "quadric",
                reason: format!(
                    "the object surface is near-vertical (plane normal z {nz:.3} < {}): Eq. 6.1 needs a height field",
                    params.min_normal_z
                ),
            });
        }
        return Ok(s);
    }
    match fit_quadric_with(pts, params.quadric_fitting) {
        Ok(q) => {
            s.curvatures = Some(axis_curvatures(&q));
            s.quadric = Some(q);
        }
        Err(e) if required && params.require_global_curvature => return Err(e),
        Err(_) => {}
    }
    Ok(s)
}

/// Surface fits of the given parts of an object cloud (table frame), in
/// the order of `parts` (Sec. 6.2.1.3). Parts without enough points or with
/// a degenerate fit carry `None`; the global cloud (if asked for) must fit,
/// else a typed error. Non-finite points are an error.
pub fn part_surfaces(points: &[[f32; 3]], parts: &[Part], params: &Features3dParams) -> Result<Vec<PartSurface>> {
    check_points(points, params)?;
    let splits = split_planes(points, params)?;
    let mut out = Vec::with_capacity(parts.len());
    let mut buf = Vec::with_capacity(points.len());
    for &part in parts {
        buf.clear();
        buf.extend(points.iter().copied().filter(|p| part.contains(*p, &splits)));
        // The whole object must give every feature: a failure says why it does not.
        out.push(surface_of(part, &buf, params, part == Part::Global)?);
    }
    Ok(out)
}

/// O^b (Sec. 6.2.1.3, Katana rig), 36 named features `O1b`…`O36b`, with the
/// default [`Features3dParams`]: per part of [`Part::KATANA`] the plane
/// normal x, y and the x- and y-curvature of Eq. 6.1. NaN marks a part
/// feature that is genuinely unavailable (module docs).
///
/// ```
/// use afford_perception::features3d::object_features_b;
/// // A 10 × 6 cm flat top 3 cm above the table, tilted slightly about y.
/// let mut pts = Vec::new();
/// for i in 0..40 {
///     for j in 0..24 {
///         let (x, y) = (0.2 + i as f32 * 0.0025, j as f32 * 0.0025);
///         pts.push([x, y, 0.03 + 0.1 * (x - 0.2)]);
///     }
/// }
/// let ob = object_features_b(&pts).unwrap();
/// assert_eq!(ob.len(), 36);
/// assert!((ob.get("O1b").unwrap() + 0.1 / 1.01f64.sqrt()).abs() < 1e-3); // normal x
/// assert!(ob.get("O3b").unwrap().abs() < 1e-2 && ob.get("O4b").unwrap().abs() < 1e-2);
/// ```
pub fn object_features_b(points: &[[f32; 3]]) -> Result<FeatureVector> {
    object_features_b_with(points, &Features3dParams::default())
}

/// [`object_features_b`] with explicit settings.
pub fn object_features_b_with(points: &[[f32; 3]], params: &Features3dParams) -> Result<FeatureVector> {
    let parts = part_surfaces(points, &Part::KATANA, params)?;
    let values = parts.iter().flat_map(|p| p.features_b()).collect();
    Ok(FeatureVector::thesis("O", "b", values))
}

/// O^c (Sec. 6.2.1.3, KUKA rig; notes.md: the list's repeated `O_1^a` is a
/// typo), 49 named features `O1c`…`O49c`, with the default
/// [`Features3dParams`]: per part of [`Part::KUKA`] the centroid x, y, z, the
/// plane normal x, y and the x- and y-curvature. NaN marks a part feature
/// that is genuinely unavailable (module docs).
///
/// ```
/// use afford_perception::features3d::object_features_c;
/// // Two faces of a box seen from above and from +x: top z = 0.05, side x = 0.25.
/// let mut pts = Vec::new();
/// for i in 0..30 {
///     for j in 0..30 {
///         let (a, b) = (i as f32 / 29.0, j as f32 / 29.0);
///         pts.push([0.15 + 0.1 * a, -0.05 + 0.1 * b, 0.05]);
///         pts.push([0.25, -0.05 + 0.1 * b, 0.05 * a]);
///     }
/// }
/// let oc = object_features_c(&pts).unwrap();
/// assert_eq!(oc.len(), 49);
/// // z-split: the top part holds the top face and the upper side, the bottom
/// // part the lower side only — a vertical wall, whose normal is horizontal
/// // and whose Eq. 6.1 curvatures are unavailable (NaN).
/// assert!(oc.get("O38c").unwrap() > 0.04 && oc.get("O45c").unwrap() < 0.015); // centroid z
/// assert!(oc.get("O46c").unwrap().abs() > 0.99); // bottom normal x
/// assert!(oc.get("O48c").unwrap().is_nan() && oc.get("O49c").unwrap().is_nan());
/// ```
pub fn object_features_c(points: &[[f32; 3]]) -> Result<FeatureVector> {
    object_features_c_with(points, &Features3dParams::default())
}

/// [`object_features_c`] with explicit settings.
pub fn object_features_c_with(points: &[[f32; 3]], params: &Features3dParams) -> Result<FeatureVector> {
    let parts = part_surfaces(points, &Part::KUKA, params)?;
    let values = parts.iter().flat_map(|p| p.features_c()).collect();
    Ok(FeatureVector::thesis("O", "c", values))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(n: usize) -> Vec<[f32; 3]> {
        let mut pts = Vec::new();
        for i in 0..n {
            for j in 0..n {
                pts.push([i as f32 * 0.003, j as f32 * 0.002, 0.02]);
            }
        }
        pts
    }

    #[test]
    fn names_and_lengths() {
        let b = object_features_b(&flat(30)).unwrap();
        assert_eq!(b.len(), N_OB);
        assert_eq!(b.names()[0], "O1b");
        assert_eq!(b.names()[35], "O36b");
        let c = object_features_c(&flat(30)).unwrap();
        assert_eq!(c.len(), N_OC);
        assert_eq!(c.names()[48], "O49c");
    }

    #[test]
    fn parts_are_halves_and_quadrants() {
        let pts = flat(30);
        let s = split_planes(&pts, &Features3dParams::default()).unwrap();
        let surf = part_surfaces(&pts, &Part::KATANA, &Features3dParams::default()).unwrap();
        let n: Vec<usize> = surf.iter().map(|p| p.points).collect();
        assert_eq!(n[0], 900);
        assert_eq!(n[1] + n[2], 900);
        assert_eq!(n[3] + n[4], 900);
        assert_eq!(n[5] + n[6] + n[7] + n[8], 900);
        assert!(n[1..].iter().all(|&k| k > 0));
        // Left centroid below the split, right above.
        assert!(surf[1].centroid.unwrap()[0] < s.x && surf[2].centroid.unwrap()[0] > s.x);
        assert!(surf[3].centroid.unwrap()[1] < s.y && surf[4].centroid.unwrap()[1] > s.y);
    }

    #[test]
    fn flat_cloud_has_nan_for_the_degenerate_z_split_only() {
        // All points at one height: the z-split puts everything on "top";
        // "bottom" is empty — genuinely unavailable, so NaN.
        let c = object_features_c(&flat(30)).unwrap();
        assert!(c.values()[..42].iter().all(|v| v.is_finite()), "{:?}", c.values());
        assert!(c.values()[42..].iter().all(|v| v.is_nan()));
    }

    #[test]
    fn failures_are_typed() {
        assert!(matches!(
            object_features_b(&[[0.0; 3]; 5]),
            Err(PerceptionError::TooFewPoints { .. })
        ));
        let mut pts = flat(10);
        pts[3][1] = f32::NAN;
        assert!(matches!(object_features_b(&pts), Err(PerceptionError::InvalidInput(_))));
        let line: Vec<[f32; 3]> = (0..50).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect();
        assert!(matches!(
            object_features_c(&line),
            Err(PerceptionError::FitFailed { .. })
        ));
        let bad = Features3dParams {
            extent_trim: 0.5,
            ..Default::default()
        };
        assert!(object_features_b_with(&flat(10), &bad).is_err());
    }

    #[test]
    fn a_wall_has_missing_global_curvatures_unless_they_are_required() {
        // A vertical face 10 × 6 cm seen edge-on, with ±0.5 mm of depth noise.
        let wall: Vec<[f32; 3]> = (0..40)
            .flat_map(|i| {
                (0..24).map(move |j| {
                    [
                        0.3 + 0.0005 * ((i * 7 + j * 3) % 3) as f32 - 0.0005,
                        i as f32 * 0.0025,
                        j as f32 * 0.0025,
                    ]
                })
            })
            .collect();
        let c = object_features_c(&wall).unwrap();
        let v = c.values();
        assert!(
            v[..5].iter().all(|x| x.is_finite()),
            "centroid and normal: {:?}",
            &v[..7]
        );
        assert!(v[5].is_nan() && v[6].is_nan(), "global curvatures: {:?}", &v[..7]);
        let strict = Features3dParams {
            require_global_curvature: true,
            ..Default::default()
        };
        assert!(matches!(
            object_features_c_with(&wall, &strict),
            Err(PerceptionError::FitFailed { .. })
        ));
    }

    #[test]
    fn split_ignores_a_stray_point() {
        let mut pts = flat(30);
        let before = split_planes(&pts, &Features3dParams::default()).unwrap();
        pts.push([5.0, 5.0, 5.0]);
        let after = split_planes(&pts, &Features3dParams::default()).unwrap();
        assert!((before.x - after.x).abs() < 0.005 && (before.z - after.z).abs() < 1e-6);
    }
}
