//! Microsoft Kinect (structured light) depth: the realistic model of an
//! `rgbd` camera (thesis Sec. 6.1.2).
//!
//! The Kinect triangulates between its IR camera (the depth image's camera)
//! and its IR projector, offset by the baseline b along the camera's x axis
//! (Khoshelham & Elberink 2012: b ≈ 7.5 cm, f ≈ 580 px at 640×480). On top
//! of the existing axial noise `σ_z = k·z²` and the missing depth at
//! discontinuities and out of range ([`crate::sensor::measure_depth`]):
//!
//! * **projector shadow** — a surface the IR camera sees but the projector
//!   cannot illuminate (something nearer lies on the ray from the projector)
//!   has no depth. Tested in disparity space along each image row: the
//!   projector sees the point of pixel u at projector column `u − f·b/z`; a
//!   pixel is shadowed if a pixel on the projector's side of it maps to the
//!   same or a farther projector column (it is nearer, so it blocks the
//!   ray). The shadow lies on the side of a near object away from the
//!   projector — on the left of objects for the Kinect, whose projector is to
//!   the right of its IR camera as seen from the camera.
//! * **low IR return** — dark surfaces, and surfaces seen at grazing
//!   incidence, return too little of the projected pattern: no depth where
//!   `albedo · cos θ < ir_min_return`, albedo the luminance of the rendered
//!   surface's albedo ([`ir_albedo`]) and θ the angle between the surface
//!   normal (from the depth image) and the direction to the projector.
//! * **disparity quantisation** — the Kinect reports disparity in 1/8-pixel
//!   steps, so depth takes the values `f·b/(q·n)`, n integer, q =
//!   `disparity_step_px`; f is the focal length at the camera's native
//!   resolution (the scene's `width`), also when the camera is rendered at
//!   another resolution.
//!
//! Noise is drawn per row from ChaCha8 seeded by `(seed, frame, row)`, one
//! normal deviate per pixel as in the ideal model; bands of rows run in parallel and
//! the result does not depend on thread count.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Deserialize;

use rapier3d::prelude::{Pose, Vector};

use crate::camera::Camera;
use crate::error::{Result, SimError};
use crate::physics::instance_id;
use crate::render::{surface_uv, texture, wood, Material, RenderBuffers, RenderScene};
use crate::scene::SensorModel;
use crate::sensor::{row_seed, DepthImage};

/// Kinect-specific parameters (a `[cameras.kinect]` table).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KinectModel {
    /// Position of the IR projector along the IR camera's x axis (m; positive
    /// = to the right in the image). Its magnitude is the triangulation
    /// baseline.
    pub projector_offset: f32,
    /// Disparity quantisation step (pixels at the native resolution).
    pub disparity_step_px: f32,
    /// Least IR return `albedo · cos θ` that gives depth (0 disables).
    pub ir_min_return: f32,
    /// Focal length (pixels) at the camera's native resolution; set from the
    /// scene's `width` and `hfov_deg`, not read from the file.
    #[serde(skip)]
    pub reference_fx: f32,
}

impl KinectModel {
    /// Checks the ranges; errors name `<prefix>.<field>`.
    pub fn validate(&self, path: &Path, prefix: &str) -> Result<()> {
        let f = |k: &str| format!("{prefix}.{k}");
        let b = self.projector_offset;
        if !(b.is_finite() && b != 0.0 && b.abs() <= 1.0) {
            return Err(SimError::field(
                path,
                f("projector_offset"),
                format!("must be non-zero and within ±1 m, got {b}"),
            ));
        }
        for (k, v, max) in [
            ("disparity_step_px", self.disparity_step_px, 10.0),
            ("ir_min_return", self.ir_min_return, 1.0),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(SimError::field(path, f(k), format!("must be in [0, {max}], got {v}")));
            }
        }
        Ok(())
    }
}

/// Luminance (linear, 0–1) of the albedo of the surface seen at every pixel
/// of `buffers` (a render of `scene` from `camera`); 0 where nothing is hit.
/// Stands in for the surface's IR reflectance.
pub fn ir_albedo(scene: &RenderScene, camera: &Camera, buffers: &RenderBuffers) -> Vec<f32> {
    let lookup = AlbedoLookup::new(scene, camera);
    let w = buffers.width as usize;
    let mut out = vec![0.0f32; w * buffers.height as usize];
    out.par_chunks_mut(w.max(1)).enumerate().for_each(|(v, row)| {
        for (u, o) in row.iter_mut().enumerate() {
            *o = lookup.at(buffers, u, v);
        }
    });
    out
}

/// [`ir_albedo`] of a render over a static layer
/// ([`RenderScene::render_over`]): a pixel that shows the layer unchanged —
/// the same instance id and depth bits as `base`, an id whose items are all
/// static ([`Role::is_static`](crate::physics::Role::is_static)) — takes its albedo from `base_albedo`
/// (the layer's own [`ir_albedo`], computed once per camera), since every
/// input of its value is the same; the others are computed. The result is
/// bit for bit that of `ir_albedo(scene, camera, buffers)`.
pub fn ir_albedo_over(
    scene: &RenderScene,
    camera: &Camera,
    buffers: &RenderBuffers,
    base: &RenderBuffers,
    base_albedo: &[f32],
) -> Vec<f32> {
    let lookup = AlbedoLookup::new(scene, camera);
    let w = buffers.width as usize;
    let n = w * buffers.height as usize;
    if (base.width, base.height) != (buffers.width, buffers.height) || base_albedo.len() != n {
        return ir_albedo(scene, camera, buffers);
    }
    let mut out = vec![0.0f32; n];
    out.par_chunks_mut(w.max(1)).enumerate().for_each(|(v, row)| {
        for (u, o) in row.iter_mut().enumerate() {
            let i = v * w + u;
            let id = buffers.instance[i];
            *o = if lookup.static_only[id as usize]
                && id == base.instance[i]
                && buffers.depth[i].to_bits() == base.depth[i].to_bits()
            {
                base_albedo[i]
            } else {
                lookup.at(buffers, u, v)
            };
        }
    });
    out
}

/// What [`ir_albedo`] needs per scene and camera, prepared once.
struct AlbedoLookup<'a> {
    scene: &'a RenderScene,
    /// The items of every instance id.
    by_id: Vec<Vec<usize>>,
    /// Ids whose items all look alike (the rails; an arm of one colour): any
    /// of them gives the same albedo, so none needs the nearest-item search.
    uniform: Vec<bool>,
    /// Ids whose items are all static (and at least one).
    static_only: Vec<bool>,
    /// Every item's bounding sphere (centre, radius), for the search.
    spheres: Vec<(Vector, f32)>,
    inv: Vec<Pose>,
    c2w: Pose,
    dirs: Option<std::sync::Arc<Vec<(f32, f32)>>>,
    k: crate::camera::Intrinsics,
}

impl<'a> AlbedoLookup<'a> {
    fn new(scene: &'a RenderScene, camera: &Camera) -> Self {
        let mut by_id: Vec<Vec<usize>> = vec![Vec::new(); 256];
        for (i, it) in scene.items.iter().enumerate() {
            by_id[instance_id(it.role) as usize].push(i);
        }
        let alike = |a: &Material, b: &Material| match (a, b) {
            (Material::Wood { dark: x }, Material::Wood { dark: y }) => x == y,
            (Material::Solid(x), Material::Solid(y)) => x.map(f32::to_bits) == y.map(f32::to_bits),
            _ => false,
        };
        let uniform = by_id
            .iter()
            .map(|c| {
                c.iter()
                    .all(|&k| alike(&scene.items[k].material, &scene.items[c[0]].material))
            })
            .collect();
        let static_only = by_id
            .iter()
            .map(|c| !c.is_empty() && c.iter().all(|&k| scene.items[k].role.is_static()))
            .collect();
        let spheres = scene
            .items
            .iter()
            .map(|it| {
                let b = it.shape.compute_bounding_sphere(&it.pose);
                (b.center, b.radius)
            })
            .collect();
        AlbedoLookup {
            scene,
            by_id,
            uniform,
            static_only,
            spheres,
            inv: scene.items.iter().map(|it| it.pose.inverse()).collect(),
            c2w: camera.camera_to_world,
            dirs: camera.pixel_dir_map(),
            k: camera.intrinsics,
        }
    }

    /// The albedo luminance at pixel (u, v) of `buffers`.
    #[inline]
    fn at(&self, buffers: &RenderBuffers, u: usize, v: usize) -> f32 {
        let w = buffers.width as usize;
        let z = buffers.depth[v * w + u];
        if !z.is_finite() {
            return 0.0;
        }
        let k = &self.k;
        // The surface point, for the materials and the search that need it,
        // computed at most once.
        let mut surface_point = None;
        let mut point = || {
            *surface_point.get_or_insert_with(|| {
                // `camera.pixel_dir_camera(u, v)`, looked up.
                let (x, y) = match &self.dirs {
                    Some(m) => m[v * w + u],
                    None => ((u as f32 - k.cx) / k.fx, (v as f32 - k.cy) / k.fy),
                };
                self.c2w.transform_point(Vector::new(x, y, 1.0) * z)
            })
        };
        let id = buffers.instance[v * w + u] as usize;
        let cands = &self.by_id[id];
        let item = match cands.len() {
            0 => return 0.0,
            1 => cands[0],
            _ if self.uniform[id] => cands[0],
            _ => self.nearest(cands, point()),
        };
        let it = &self.scene.items[item];
        let c = match &it.material {
            Material::Wood { dark } => wood(point(), *dark),
            Material::Solid(c) => *c,
            Material::Textured(t) => {
                let (su, sv) = surface_uv(it.shape.as_typed_shape(), self.inv[item].transform_point(point()));
                texture(t, su, sv)
            }
        };
        0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
    }

    /// The first of `cands` (in their order) nearest to `p` (solid
    /// distance), as `Iterator::min_by` with `total_cmp` picks it. An item
    /// whose bounding sphere lies farther from `p` than an item already
    /// measured cannot be nearest and is skipped: the item with the nearest
    /// sphere is measured first, to bound the others.
    fn nearest(&self, cands: &[usize], p: Vector) -> usize {
        let items = &self.scene.items;
        let dist = |k: usize| items[k].shape.distance_to_point(&items[k].pose, p, true);
        // A lower bound of the distance, rounded down by 0.1 mm for safety.
        let bound = |k: usize| {
            let (c, r) = self.spheres[k];
            (p - c).length() - r - 1e-4
        };
        let first = *cands
            .iter()
            .min_by(|&&a, &&b| bound(a).total_cmp(&bound(b)))
            .expect("two or more candidates");
        let first_d = dist(first);
        let mut limit = first_d;
        let mut best: Option<(usize, f32)> = None;
        for &k in cands {
            let d = if k == first {
                first_d
            } else if bound(k) > limit {
                continue;
            } else {
                dist(k)
            };
            if best.is_none_or(|(_, b)| d.total_cmp(&b) == std::cmp::Ordering::Less) {
                best = Some((k, d));
            }
            if d < limit {
                limit = d;
            }
        }
        best.map_or(cands[0], |(k, _)| k)
    }
}

/// Rows per parallel task of [`kinect_depth`].
const BAND_ROWS: usize = 16;

/// Applies the realistic Kinect model to true depths (`INFINITY` = no
/// surface) with the per-pixel IR albedo (`None`: every surface returns
/// fully, only the incidence angle counts). `None` for non-RGB-D cameras.
pub fn kinect_depth(
    camera: &Camera,
    truth: &[f32],
    albedo: Option<&[f32]>,
    seed: u64,
    frame: u64,
) -> Option<DepthImage> {
    let SensorModel::Rgbd {
        axial_sigma_coeff,
        min_range,
        max_range,
        edge_jump,
        kinect,
    } = &camera.sensor
    else {
        return None;
    };
    let k = camera.intrinsics;
    let (w, h) = (k.width as usize, k.height as usize);
    let b = kinect.projector_offset;
    // Projector shift in the current image's pixels (geometry) and the
    // native-resolution f·b of the quantisation.
    let fbp = k.fx * b;
    let fb_ref = kinect.reference_fx * b.abs();
    let q = kinect.disparity_step_px;
    // Every pixel is written below (zeroed pages, no serial fill).
    let mut out = vec![0.0f32; w * h];
    if w == 0 || h == 0 {
        return Some(DepthImage {
            width: w as u32,
            height: h as u32,
            data: out,
        });
    }
    let normals = kinect.ir_min_return > 0.0;
    let pixels = PixelModel {
        min_range: *min_range,
        max_range: *max_range,
        edge_jump: *edge_jump,
        axial_sigma_coeff: *axial_sigma_coeff,
        quantise: q > 0.0 && fb_ref > 0.0,
        fb_ref,
        q,
    };
    // Bands of rows in parallel. Each band back-projects the pixels of its
    // rows and of the rows next to it once (each pixel's back-projection is
    // used by its four neighbours' surface normals), into buffers of the
    // band's size, and works a row at a time in passes over whole rows.
    out.par_chunks_mut(w * BAND_ROWS)
        .enumerate()
        .for_each(|(band_index, band)| {
            let v0 = band_index * BAND_ROWS;
            let p0 = v0.saturating_sub(1);
            let p1 = (v0 + band.len() / w).min(h - 1);
            // x and y of the back-projection of the pixels of rows p0..=p1
            // (z is the true depth).
            let (mut xs, mut ys) = (Vec::new(), Vec::new());
            if normals {
                xs.reserve_exact((p1 + 1 - p0) * w);
                ys.reserve_exact((p1 + 1 - p0) * w);
                for v in p0..=p1 {
                    let tr = &truth[v * w..(v + 1) * w];
                    xs.extend(tr.iter().enumerate().map(|(u, &z)| (u as f32 - k.cx) * z / k.fx));
                    ys.extend(tr.iter().map(|&z| (v as f32 - k.cy) * z / k.fy));
                }
            }
            let mut shadow = vec![false; w];
            let mut e = vec![0.0f32; w];
            let mut returns = vec![true; w];
            // The albedo of every surface where none is given: it returns fully.
            let full = if normals && albedo.is_none() {
                vec![1.0f32; w]
            } else {
                Vec::new()
            };
            for (r, row) in band.chunks_mut(w).enumerate() {
                let v = v0 + r;
                let tr = &truth[v * w..(v + 1) * w];
                projector_shadow(tr, fbp, b > 0.0, &mut shadow);
                // One deviate per pixel, in pixel order, whatever the pixel.
                let rng = ChaCha8Rng::seed_from_u64(row_seed(seed, frame, v as u64));
                crate::normals::fill_standard_normal(rng, &mut e);
                if normals {
                    let (vu, vd) = (v.saturating_sub(1), (v + 1).min(h - 1));
                    let at = |vv: usize| {
                        let (i, j) = ((vv - p0) * w, vv * w);
                        Neighbours {
                            x: &xs[i..i + w],
                            y: &ys[i..i + w],
                            z: &truth[j..j + w],
                        }
                    };
                    let albedo_row = albedo.map_or(&full[..], |a| &a[v * w..(v + 1) * w]);
                    ir_returns(
                        [at(vu), at(v), at(vd)],
                        vu != vd,
                        b,
                        albedo_row,
                        kinect.ir_min_return,
                        &mut returns,
                    );
                }
                let above = (v > 0).then(|| &truth[(v - 1) * w..v * w]);
                let below = (v + 1 < h).then(|| &truth[(v + 1) * w..(v + 2) * w]);
                pixels.row(tr, above, below, &e, &shadow, &returns, row);
            }
        });
    Some(DepthImage {
        width: w as u32,
        height: h as u32,
        data: out,
    })
}

/// The per-pixel part of [`kinect_depth`] after the projector shadow and
/// the IR return: range, depth jumps, axial noise and quantisation.
struct PixelModel {
    min_range: f32,
    max_range: f32,
    edge_jump: f32,
    axial_sigma_coeff: f32,
    quantise: bool,
    fb_ref: f32,
    q: f32,
}

impl PixelModel {
    /// Whether the step from depth `z` to a 4-neighbour's `zn` is a depth
    /// jump (no depth at `z`).
    #[inline(always)]
    fn jump(&self, z: f32, zn: f32) -> bool {
        !zn.is_finite() | ((zn - z).abs() > self.edge_jump)
    }

    /// The measured depth of a pixel of true depth `z` and normal deviate
    /// `e` (NaN for none); `keep` false for a pixel already without depth
    /// (shadowed, too little IR return, at a depth jump).
    #[inline(always)]
    fn depth(&self, z: f32, e: f32, keep: bool) -> f32 {
        let mut ok = keep & z.is_finite() & (z >= self.min_range) & (z <= self.max_range);
        let mut zm = z + self.axial_sigma_coeff * z * z * e;
        if self.quantise {
            // Disparity in steps, rounded as `imaging::round_from_half`, its
            // test a select here; below half a step (or NaN) the rounded
            // disparity is ≤ 0 (or NaN): no depth either way.
            let t = self.fb_ref / zm / self.q;
            let n = crate::imaging::round_positive(t);
            let d = n * self.q;
            ok &= (t >= 0.5) & (d > 0.0);
            zm = self.fb_ref / d;
        }
        if ok & zm.is_finite() & (zm > 0.0) {
            zm
        } else {
            f32::NAN
        }
    }

    /// One image row: true depths `tr`, the rows above and below (`None`
    /// at the image's border), one deviate per pixel, the shadow and IR
    /// return flags; the measured depths into `out`. A pass over the row
    /// for the compiler to vectorise.
    #[allow(clippy::too_many_arguments)]
    fn row(
        &self,
        tr: &[f32],
        above: Option<&[f32]>,
        below: Option<&[f32]>,
        e: &[f32],
        shadow: &[bool],
        returns: &[bool],
        out: &mut [f32],
    ) {
        let w = out.len();
        let (tr, e, shadow, returns) = (&tr[..w], &e[..w], &shadow[..w], &returns[..w]);
        // Missing rows stand in as the row itself, their jumps not counted.
        let (has_above, has_below) = (above.is_some(), below.is_some());
        let above = &above.unwrap_or(tr)[..w];
        let below = &below.unwrap_or(tr)[..w];
        let vertical = |u: usize| (has_above & self.jump(tr[u], above[u])) | (has_below & self.jump(tr[u], below[u]));
        let border = |u: usize| {
            let edge =
                (u > 0 && self.jump(tr[u], tr[u - 1])) | (u + 1 < w && self.jump(tr[u], tr[u + 1])) | vertical(u);
            self.depth(tr[u], e[u], !shadow[u] & returns[u] & !edge)
        };
        out[0] = border(0);
        if w < 2 {
            return;
        }
        out[w - 1] = border(w - 1);
        for u in 1..w - 1 {
            let z = tr[u];
            let edge = self.jump(z, tr[u - 1])
                | self.jump(z, tr[u + 1])
                | (has_above & self.jump(z, above[u]))
                | (has_below & self.jump(z, below[u]));
            out[u] = self.depth(z, e[u], !shadow[u] & returns[u] & !edge);
        }
    }
}

/// The projector shadow along an image row of true depths (disparity-space
/// occlusion test, the module's docs); `fbp` the projector offset times the
/// focal length in this image's pixels, `right` for a projector on the
/// right. Pixels without a surface are not shadowed.
fn projector_shadow(tr: &[f32], fbp: f32, right: bool, shadow: &mut [bool]) {
    shadow.fill(false);
    if right {
        // Occluders lie to the right: scan right to left, keeping the
        // smallest projector column seen.
        let mut edge = f32::INFINITY;
        for u in (0..tr.len()).rev() {
            let z = tr[u];
            if z.is_finite() && z > 0.0 {
                let up = u as f32 - fbp / z;
                shadow[u] = up >= edge;
                edge = edge.min(up);
            }
        }
    } else {
        let mut edge = f32::NEG_INFINITY;
        for (u, (&z, s)) in tr.iter().zip(shadow.iter_mut()).enumerate() {
            if z.is_finite() && z > 0.0 {
                let up = u as f32 - fbp / z;
                *s = up <= edge;
                edge = edge.max(up);
            }
        }
    }
}

/// One image row's back-projections (x, y, z), of the same length.
#[derive(Clone, Copy)]
struct Neighbours<'a> {
    x: &'a [f32],
    y: &'a [f32],
    z: &'a [f32],
}

/// Whether the IR pattern returns at each pixel of a row: `albedo · cos θ`
/// at least `min_return`, θ between the surface normal (from the
/// back-projections of the pixel's four neighbours, one-sided at the
/// border; none — cos θ = 1 — in an image one pixel wide or high) and the
/// direction to the projector at `(b, 0, 0)`. `rows` are the rows above,
/// of and below the pixel (the row itself at the image's border), `albedo`
/// the row's (1 where the caller gave none: `1 · cos θ` is `cos θ`). Written
/// as a pass over the row for the compiler to vectorise; every value is
/// computed by the same operations in the same order as for one pixel,
/// and a NaN return (never below the threshold) counts as returned, as it
/// did a pixel at a time.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn ir_returns(rows: [Neighbours; 3], vertical: bool, b: f32, albedo: &[f32], min_return: f32, returns: &mut [bool]) {
    let [up, c, down] = rows;
    let w = returns.len();
    let (cx, cy, cz) = (&c.x[..w], &c.y[..w], &c.z[..w]);
    let (ux, uy, uz) = (&up.x[..w], &up.y[..w], &up.z[..w]);
    let (dx, dy, dz) = (&down.x[..w], &down.y[..w], &down.z[..w]);
    let a = &albedo[..w];
    if w < 2 || !vertical {
        for (o, &a) in returns.iter_mut().zip(a) {
            *o = !(a < min_return);
        }
        return;
    }
    // Pixel u with its left and right neighbours ul and ur.
    let at = |u: usize, ul: usize, ur: usize| {
        let ex = [cx[ur] - cx[ul], cy[ur] - cy[ul], cz[ur] - cz[ul]];
        let ey = [dx[u] - ux[u], dy[u] - uy[u], dz[u] - uz[u]];
        !(a[u] * cos_to_projector(ex, ey, [cx[u], cy[u], cz[u]], b) < min_return)
    };
    returns[0] = at(0, 0, 1);
    returns[w - 1] = at(w - 1, w - 2, w - 1);
    // The same for the pixels between, without a call per pixel.
    for u in 1..w - 1 {
        let ex = [cx[u + 1] - cx[u - 1], cy[u + 1] - cy[u - 1], cz[u + 1] - cz[u - 1]];
        let ey = [dx[u] - ux[u], dy[u] - uy[u], dz[u] - uz[u]];
        returns[u] = !(a[u] * cos_to_projector(ex, ey, [cx[u], cy[u], cz[u]], b) < min_return);
    }
}

/// |cos θ| between the surface normal `ex × ey` at the back-projection `p`
/// and the direction from `p` to the projector at `(b, 0, 0)`; 1 where
/// either vector is zero.
#[inline(always)]
fn cos_to_projector(ex: [f32; 3], ey: [f32; 3], p: [f32; 3], b: f32) -> f32 {
    let n = [
        ex[1] * ey[2] - ex[2] * ey[1],
        ex[2] * ey[0] - ex[0] * ey[2],
        ex[0] * ey[1] - ex[1] * ey[0],
    ];
    let l = [b - p[0], -p[1], -p[2]];
    let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let ll = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
    let cos = ((n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) / (nn * ll)).abs();
    if (nn > 0.0) & (ll > 0.0) {
        cos
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::scene_path;
    use crate::scene::Scene;
    use rand::Rng;
    use rand_distr::{Distribution, StandardNormal};

    fn kinect() -> Camera {
        let s = Scene::load(scene_path("kuka")).unwrap();
        Camera::from_spec(&s.cameras[0])
    }

    /// The Kinect model a pixel at a time, as it was written before the
    /// row passes: the reference the passes must give bit for bit.
    fn kinect_depth_per_pixel(
        camera: &Camera,
        truth: &[f32],
        albedo: Option<&[f32]>,
        seed: u64,
        frame: u64,
    ) -> Vec<f32> {
        let SensorModel::Rgbd {
            axial_sigma_coeff,
            min_range,
            max_range,
            edge_jump,
            kinect,
        } = &camera.sensor
        else {
            panic!("not a Kinect")
        };
        let k = camera.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let b = kinect.projector_offset;
        let (fbp, fb_ref, q) = (k.fx * b, kinect.reference_fx * b.abs(), kinect.disparity_step_px);
        let point = |u: usize, v: usize| {
            let z = truth[v * w + u];
            [(u as f32 - k.cx) * z / k.fx, (v as f32 - k.cy) * z / k.fy, z]
        };
        let mut out = vec![f32::NAN; w * h];
        for v in 0..h {
            let tr = &truth[v * w..(v + 1) * w];
            let mut shadow = vec![false; w];
            let mut edge = if b > 0.0 { f32::INFINITY } else { f32::NEG_INFINITY };
            let us: Vec<usize> = if b > 0.0 {
                (0..w).rev().collect()
            } else {
                (0..w).collect()
            };
            for u in us {
                let z = tr[u];
                if z.is_finite() && z > 0.0 {
                    let up = u as f32 - fbp / z;
                    shadow[u] = if b > 0.0 { up >= edge } else { up <= edge };
                    edge = if b > 0.0 { edge.min(up) } else { edge.max(up) };
                }
            }
            let mut rng = ChaCha8Rng::seed_from_u64(row_seed(seed, frame, v as u64));
            for u in 0..w {
                let z = tr[u];
                let e: f32 = StandardNormal.sample(&mut rng);
                if !z.is_finite() || z < *min_range || z > *max_range || shadow[u] {
                    continue;
                }
                let jump = |zn: f32| !zn.is_finite() || (zn - z).abs() > *edge_jump;
                if (u > 0 && jump(tr[u - 1]))
                    || (u + 1 < w && jump(tr[u + 1]))
                    || (v > 0 && jump(truth[(v - 1) * w + u]))
                    || (v + 1 < h && jump(truth[(v + 1) * w + u]))
                {
                    continue;
                }
                if kinect.ir_min_return > 0.0 {
                    let a = albedo.map_or(1.0, |a| a[v * w + u]);
                    let (ul, ur) = (u.saturating_sub(1), (u + 1).min(w - 1));
                    let (vu, vd) = (v.saturating_sub(1), (v + 1).min(h - 1));
                    let mut cos = 1.0;
                    if ul != ur && vu != vd {
                        let (pl, pr, pu, pd, p) = (point(ul, v), point(ur, v), point(u, vu), point(u, vd), point(u, v));
                        let ex = [pr[0] - pl[0], pr[1] - pl[1], pr[2] - pl[2]];
                        let ey = [pd[0] - pu[0], pd[1] - pu[1], pd[2] - pu[2]];
                        let n = [
                            ex[1] * ey[2] - ex[2] * ey[1],
                            ex[2] * ey[0] - ex[0] * ey[2],
                            ex[0] * ey[1] - ex[1] * ey[0],
                        ];
                        let l = [b - p[0], -p[1], -p[2]];
                        let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                        let ll = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
                        if nn > 0.0 && ll > 0.0 {
                            cos = ((n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) / (nn * ll)).abs();
                        }
                    }
                    if a * cos < kinect.ir_min_return {
                        continue;
                    }
                }
                let mut zm = z + axial_sigma_coeff * z * z * e;
                if q > 0.0 && fb_ref > 0.0 {
                    let n = (fb_ref / zm / q).round();
                    if n.is_nan() || n < 1.0 {
                        continue;
                    }
                    zm = fb_ref / (n * q);
                }
                if zm.is_finite() && zm > 0.0 {
                    out[v * w + u] = zm;
                }
            }
        }
        out
    }

    #[test]
    fn the_row_passes_give_the_per_pixel_model_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        // Image sizes with bands cut short, one-pixel rows and columns.
        for (case, &(w, h)) in [(64u32, 37u32), (33, 16), (1, 20), (20, 1), (2, 2), (1, 1), (17, 33)]
            .iter()
            .enumerate()
        {
            for flip in [false, true] {
                let mut cam = kinect().scaled(w, h);
                if let SensorModel::Rgbd { kinect, edge_jump, .. } = &mut cam.sensor {
                    if flip {
                        kinect.projector_offset = -kinect.projector_offset;
                    }
                    // A jump threshold that steps between 1.0 and 1.25 meet exactly.
                    *edge_jump = 0.25;
                }
                // Slanted planes with steps, holes, out-of-range patches and
                // exact ties, and albedo around the IR threshold.
                let truth: Vec<f32> = (0..w * h)
                    .map(|i| {
                        let (u, v) = ((i % w) as f32, (i / w) as f32);
                        match rng.random_range(0..20) {
                            0 => f32::INFINITY,
                            1 => f32::NAN,
                            2 => 0.1,
                            3 => 9.0,
                            4 => 1.0,
                            5 => 1.25,
                            _ => 0.8 + 0.01 * u + 0.02 * v + if (u as u32) % 7 < 3 { 0.3 } else { 0.0 },
                        }
                    })
                    .collect();
                let albedo: Vec<f32> = (0..w * h).map(|_| rng.random_range(0.0..0.3)).collect();
                for a in [None, Some(&albedo[..])] {
                    let want = kinect_depth_per_pixel(&cam, &truth, a, case as u64, 3);
                    let got = kinect_depth(&cam, &truth, a, case as u64, 3).unwrap().data;
                    let bits = |d: &[f32]| d.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&got), bits(&want), "{w}x{h} flipped {flip} albedo {}", a.is_some());
                    assert!(
                        got.iter().any(|z| z.is_finite()) || w * h < 100,
                        "{w}x{h}: no depth at all"
                    );
                }
            }
        }
    }

    #[test]
    fn projector_shadow_is_on_the_far_side_from_the_projector() {
        let cam = kinect().scaled(200, 3);
        let SensorModel::Rgbd { kinect: km, .. } = &cam.sensor else {
            panic!()
        };
        assert!(km.projector_offset > 0.0, "the Kinect's projector is to the right");
        let fbp = cam.intrinsics.fx * km.projector_offset;
        // A box at 1 m covering columns 100..140 in front of a wall at 2 m.
        let (z_near, z_far) = (1.0f32, 2.0f32);
        let truth: Vec<f32> = (0..3 * 200)
            .map(|i| if (100..140).contains(&(i % 200)) { z_near } else { z_far })
            .collect();
        let m = kinect_depth(&cam, &truth, None, 0, 0).unwrap();
        let row = &m.data[200..400];
        let width = fbp / z_near - fbp / z_far; // shadow width in pixels
        assert!(width > 5.0, "{width}");
        let missing_left = (60..100).filter(|&u| row[u].is_nan()).count();
        let missing_right = (141..190).filter(|&u| row[u].is_nan()).count();
        // Left of the box: the shadow (plus the one edge pixel).
        assert!(
            (missing_left as f32 - width).abs() <= 3.0,
            "{missing_left} missing left, shadow {width}"
        );
        // Right of the box: only the edge pixel at 140 (excluded) — nothing.
        assert_eq!(missing_right, 0);
        assert!(row[101..139].iter().all(|z| z.is_finite()));
        // Mirrored projector: mirrored shadow.
        let mut cam2 = cam.clone();
        if let SensorModel::Rgbd { kinect, .. } = &mut cam2.sensor {
            kinect.projector_offset = -kinect.projector_offset;
        }
        let m2 = kinect_depth(&cam2, &truth, None, 0, 0).unwrap();
        let row2 = &m2.data[200..400];
        assert_eq!((60..99).filter(|&u| row2[u].is_nan()).count(), 0);
        assert!(((141..190).filter(|&u| row2[u].is_nan()).count() as f32 - width).abs() <= 3.0);
    }

    #[test]
    fn depth_is_quantised_in_eighth_pixel_disparity_steps() {
        let cam = kinect().scaled(320, 240);
        let SensorModel::Rgbd { kinect: km, .. } = &cam.sensor else {
            panic!()
        };
        assert_eq!(km.disparity_step_px, 0.125);
        let fb = km.reference_fx * km.projector_offset.abs();
        // Native focal length: 640 px wide, 57 degrees.
        approx::assert_relative_eq!(km.reference_fx, 320.0 / 28.5f32.to_radians().tan(), max_relative = 1e-5);
        let truth: Vec<f32> = (0..320 * 240).map(|i| 0.8 + 1.5 * (i / 320) as f32 / 240.0).collect();
        let m = kinect_depth(&cam, &truth, None, 3, 0).unwrap();
        let mut levels = std::collections::BTreeSet::new();
        for z in m.data.iter().filter(|z| z.is_finite()) {
            let n = fb / z / 0.125;
            assert!(
                (n - n.round()).abs() < 2e-3,
                "disparity {} px is not a multiple of 1/8",
                fb / z
            );
            levels.insert(n.round() as i64);
        }
        // Many distinct levels over 0.8–2.3 m (disparity 55–19 px: ~290 steps).
        assert!(levels.len() > 200, "{}", levels.len());
    }

    #[test]
    fn dark_and_grazing_surfaces_have_no_depth() {
        let cam = kinect().scaled(40, 30);
        let truth = vec![1.2f32; 40 * 30];
        let mut albedo = vec![0.5f32; 40 * 30];
        for a in albedo.iter_mut().take(40 * 15) {
            *a = 0.01; // black upper half
        }
        let m = kinect_depth(&cam, &truth, Some(&albedo), 0, 0).unwrap();
        let (top, bottom) = m.data.split_at(40 * 15);
        assert!(top.iter().all(|z| z.is_nan()));
        assert!(bottom.iter().filter(|z| z.is_finite()).count() > 40 * 13);
        // A plane seen almost edge-on (rotated 87 degrees about the image's
        // vertical axis) returns little where the incidence is grazing.
        let mut cam = kinect().scaled(80, 20);
        if let SensorModel::Rgbd { kinect, edge_jump, .. } = &mut cam.sensor {
            kinect.ir_min_return = 0.1;
            *edge_jump = 100.0;
        }
        let k = cam.intrinsics;
        let (sa, ca) = (87f32.to_radians().sin(), 87f32.to_radians().cos());
        let xn = |u: usize| (u as f32 - k.cx) / k.fx;
        let grazing: Vec<f32> = (0..80 * 20)
            .map(|i| {
                let den = sa * xn(i % 80) + ca;
                if den > 0.01 {
                    0.1 / den
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        let g = kinect_depth(&cam, &grazing, None, 0, 0).unwrap();
        let (mut checked, mut dropped) = (0, 0);
        for v in 2..18 {
            for u in 2..78 {
                let z = grazing[v * 80 + u];
                if !(0.55..=3.5).contains(&z) {
                    continue;
                }
                // Angle to the projector ray, analytically.
                let p = [xn(u) * z, (v as f32 - k.cy) / k.fy * z, z];
                let l = [0.075 - p[0], -p[1], -p[2]];
                let ll = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
                let cos = (sa * l[0] + ca * l[2]).abs() / ll;
                if (cos - 0.1).abs() < 0.02 {
                    continue;
                }
                checked += 1;
                let gone = g.data[v * 80 + u].is_nan();
                dropped += usize::from(gone);
                assert_eq!(gone, cos < 0.1, "({u},{v}) cos {cos} z {z}");
            }
        }
        assert!(checked > 100 && dropped > 20, "{checked} checked, {dropped} dropped");
    }

    #[test]
    fn the_pruned_search_and_the_static_layer_give_the_full_albedo() {
        let s = Scene::load(scene_path("kuka")).unwrap();
        let rig = crate::physics::Rig::new(&s).unwrap();
        let cam = Camera::from_spec(&s.cameras[0]).scaled(160, 120);
        let rs = RenderScene::from_rig(&rig, &s.lighting);
        let b = rs.render(&cam, true);
        // The nearest-item search against all candidates, as `min_by` does it.
        let lookup = AlbedoLookup::new(&rs, &cam);
        let arm = instance_id(crate::physics::Role::Arm(0)) as usize;
        assert!(
            lookup.by_id[arm].len() > 2 && !lookup.uniform[arm],
            "the arm's links differ"
        );
        let mut arm_pixels = 0;
        for v in 0..120 {
            for u in 0..160 {
                let i = v * 160 + u;
                if b.instance[i] as usize != arm || !b.depth[i].is_finite() {
                    continue;
                }
                arm_pixels += 1;
                let p = cam
                    .camera_to_world
                    .transform_point(cam.pixel_dir_camera(u as f32, v as f32) * b.depth[i]);
                let cands = &lookup.by_id[arm];
                let full = *cands
                    .iter()
                    .min_by(|&&a, &&c| {
                        let da = rs.items[a].shape.distance_to_point(&rs.items[a].pose, p, true);
                        let dc = rs.items[c].shape.distance_to_point(&rs.items[c].pose, p, true);
                        da.total_cmp(&dc)
                    })
                    .unwrap();
                assert_eq!(lookup.nearest(cands, p), full, "pixel ({u}, {v})");
            }
        }
        assert!(arm_pixels > 200, "{arm_pixels} arm pixels");
        // Over a static layer: the same bits as the albedo of the whole render.
        let mut stat = RenderScene::from_rig(&rig, &s.lighting);
        stat.retain(|r| r.is_static());
        let base = stat.render(&cam, true);
        let mut moving = RenderScene::from_rig(&rig, &s.lighting);
        moving.retain(|r| !r.is_static());
        let over = moving.render_over(&cam, true, &base);
        let bits = |a: &[f32]| a.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let reused = ir_albedo_over(&rs, &cam, &over, &base, &ir_albedo(&stat, &cam, &base));
        assert_eq!(bits(&reused), bits(&ir_albedo(&rs, &cam, &over)));
        assert!(
            over.instance.iter().filter(|&&i| i == 1).count() > 160 * 120 / 4,
            "the table shows"
        );
    }

    #[test]
    fn kinect_depth_is_seeded_and_thread_count_independent() {
        let s = Scene::load(scene_path("kuka")).unwrap();
        let rig = crate::physics::Rig::new(&s).unwrap();
        let cam = Camera::from_spec(&s.cameras[0]).scaled(80, 60);
        let rs = RenderScene::from_rig(&rig, &s.lighting);
        let b = rs.render(&cam, false);
        let a = ir_albedo(&rs, &cam, &b);
        let x = kinect_depth(&cam, &b.depth, Some(&a), 1, 0).unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let y = pool.install(|| kinect_depth(&cam, &b.depth, Some(&ir_albedo(&rs, &cam, &b)), 1, 0).unwrap());
        let bits = |d: &DepthImage| d.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&x), bits(&y));
        assert_ne!(bits(&x), bits(&kinect_depth(&cam, &b.depth, Some(&a), 2, 0).unwrap()));
        assert!(x.data.iter().filter(|z| z.is_finite()).count() > 80 * 60 / 2);
    }
}
