//! Ray-cast rendering of the rig: depth, instance ids and shaded colour.
//!
//! Every pixel's ray is cast (parry3d) against the colliders of the table,
//! rails, arm and object; the nearest hit gives the depth along the optical
//! axis, the instance id, and — for colour — the surface colour from a
//! procedural texture evaluated in the hit shape's *own* frame (so stripes,
//! labels and checkers move with a rolling object, thesis Sec. 6.2.2.5), shaded
//! with a Lambertian term and ambient light. The arm is rendered like any other
//! body and occludes what is behind it.
//!
//! With realistic lighting ([`crate::scene::Lighting`]) a point another
//! surface hides from the light (a shadow ray towards the light hits
//! something) gets ambient light only, and lit points add a white
//! Blinn–Phong highlight `k_s·(n·h)^s` with the material class's strength
//! and shininess. A camera with lens distortion casts, for each pixel, the
//! ray its distorted pixel sees (the distortion inverted).
//!
//! Rows are rendered in parallel with rayon; each pixel depends only on the
//! scene, so the result does not depend on the number of threads. Per-shape
//! screen rectangles (the projected bounding box) cull the candidates of each
//! pixel.

use parry3d::query::Ray;
use parry3d::shape::TypedShape;
use rapier3d::prelude::*;
use rayon::prelude::*;

use crate::camera::Camera;
use crate::catalogue::{Pattern, Texture};
use crate::physics::{instance_id, Rig, Role};
use crate::scene::{Gloss, Lighting, Specular};

/// How a surface is coloured.
#[derive(Clone, Debug)]
pub enum Material {
    /// Wood-grain table laminate (`dark` = rails).
    Wood {
        /// Use the darker edge-wood tone.
        dark: bool,
    },
    /// One colour (linear 0–1).
    Solid([f32; 3]),
    /// A catalogue texture fixed to the shape.
    Textured(Texture),
}

/// One shape to render.
#[derive(Clone)]
pub struct RenderItem {
    /// The shape (rapier collider shape).
    pub shape: SharedShape,
    /// Its world pose.
    pub pose: Pose,
    /// What it is.
    pub role: Role,
    /// How it is coloured.
    pub material: Material,
    /// Linear velocity of its body's centre of mass (world, m/s).
    pub linvel: Vector,
    /// Angular velocity of its body (world, rad/s).
    pub angvel: Vector,
    /// Its body's centre of mass (world).
    pub com: Vector,
}

impl RenderItem {
    /// Its pose `dt` seconds later, moved rigidly with its body's current
    /// velocities (negative `dt`: earlier). The motion blur's sub-frames.
    pub fn pose_after(&self, dt: f32) -> Pose {
        let rot = Rotation::from_scaled_axis(self.angvel * dt);
        let x = self.pose.translation;
        let t = self.com + self.linvel * dt + rot * (x - self.com);
        Pose::from_parts(t, (rot * self.pose.rotation).normalize())
    }

    /// The corners of its oriented bounding box: its own frame's box,
    /// posed. It holds the item more tightly than the world box of a
    /// turned item, so the renderer culls by it.
    fn oriented_corners(&self) -> [Vector; 8] {
        let local = self.shape.compute_local_aabb();
        box_corners(local.mins.to_array(), local.maxs.to_array()).map(|q| self.pose * q)
    }
}

/// A snapshot of everything visible.
#[derive(Clone)]
pub struct RenderScene {
    /// Items.
    pub items: Vec<RenderItem>,
    /// Unit direction towards the light.
    pub light: Vector,
    /// Ambient fraction.
    pub ambient: f32,
    /// Relative intensity of the directed light.
    pub intensity: f32,
    /// Cast shadow rays towards the light.
    pub shadows: bool,
    /// Specular terms per material class.
    pub gloss: Gloss,
    /// Items that are not rendered but cast shadows (the static layer's
    /// items when only the moving ones are rendered over it).
    pub occluders: Vec<RenderItem>,
}

/// Raw render output (noise-free, ground truth).
#[derive(Clone, Debug)]
pub struct RenderBuffers {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Depth along the optical axis (m); `f32::INFINITY` where nothing is hit.
    pub depth: Vec<f32>,
    /// Instance id per pixel (0 = nothing; see [`instance_id`]).
    pub instance: Vec<u8>,
    /// sRGB colour, 3 bytes per pixel, if requested.
    pub rgb: Option<Vec<u8>>,
    /// The colour each pixel would have in shadow (ambient light only), when
    /// colour and shadows are rendered: what [`RenderScene::render_over`]
    /// uses where a moving item shadows the static layer.
    pub shadow_rgb: Option<Vec<u8>>,
}

/// Background colour where no surface is hit (the floor far below, dark).
const BACKGROUND: [u8; 3] = [58, 60, 66];

impl RenderScene {
    /// Snapshot of a rig's current state.
    pub fn from_rig(rig: &Rig, lighting: &Lighting) -> RenderScene {
        let mut items = Vec::new();
        for (h, role) in rig.colliders_with_roles() {
            let Some(c) = rig.world.colliders.get(h) else { continue };
            let material = match role {
                Role::Table => Material::Wood { dark: false },
                Role::Rail => Material::Wood { dark: true },
                Role::Arm(i) => Material::Solid(rig.arm.colliders[i].colour),
                Role::Object(_) => match &rig.object {
                    Some(o) => Material::Textured(o.spec.texture.clone()),
                    None => Material::Solid([0.5; 3]),
                },
            };
            let (linvel, angvel, com) = c
                .parent()
                .and_then(|b| rig.world.bodies.get(b))
                .map_or((Vector::ZERO, Vector::ZERO, c.position().translation), |b| {
                    (b.linvel(), b.angvel(), b.center_of_mass())
                });
            items.push(RenderItem {
                shape: c.shared_shape().clone(),
                pose: *c.position(),
                role,
                material,
                linvel,
                angvel,
                com,
            });
        }
        RenderScene {
            items,
            light: Vector::from(lighting.direction).normalize(),
            ambient: lighting.ambient,
            intensity: lighting.intensity,
            shadows: lighting.shadows,
            gloss: lighting.gloss,
            occluders: Vec::new(),
        }
    }

    /// The same scene with every item moved by [`RenderItem::pose_after`].
    pub fn moved(&self, dt: f32) -> RenderScene {
        let mut s = self.clone();
        for it in s.items.iter_mut() {
            it.pose = it.pose_after(dt);
        }
        s
    }

    /// Whether the ideal Lambert + ambient shading applies (no shadows, no
    /// highlights, unit light): the renderer then takes exactly the
    /// arithmetic of the ideal sensors.
    fn ideal_shading(&self) -> bool {
        !self.shadows
            && self.intensity == 1.0
            && [self.gloss.table, self.gloss.object, self.gloss.arm]
                .iter()
                .all(|g| g.strength == 0.0)
    }

    fn specular_of(&self, role: Role) -> Specular {
        match role {
            Role::Table | Role::Rail => self.gloss.table,
            Role::Arm(_) => self.gloss.arm,
            Role::Object(_) => self.gloss.object,
        }
    }

    /// Whether the ray from `p` towards the light hits any of the
    /// `casters` whose box it crosses. `own`, the item `p` lies on, is
    /// passed over when its shape is convex: a ray leaving a convex shape's
    /// surface on its lit side (the point offset along the outward normal,
    /// towards a light with `n·light > 0`) runs outside the shape's
    /// supporting plane there and cannot meet it again.
    fn in_shadow<'b>(&self, p: Vector, casters: impl IntoIterator<Item = &'b Caster>, own: Option<usize>) -> bool {
        for c in casters {
            if own == Some(c.k) || !ray_hits_box(p, self.light, c.mn, c.mx) {
                continue;
            }
            let it = if c.k < self.items.len() {
                &self.items[c.k]
            } else {
                &self.occluders[c.k - self.items.len()]
            };
            // The ray in the caster's frame (`Ray::transform_by`), its
            // direction rotated once per render.
            let local = Ray::new(c.inv * p, c.light_local);
            let hit = match it.shape.as_typed_shape() {
                TypedShape::Cylinder(cyl) => ray_cylinder(&local, cyl.half_height, cyl.radius, f32::MAX).is_some(),
                _ => it.shape.intersects_local_ray(&local, f32::MAX),
            };
            if hit {
                return true;
            }
        }
        false
    }

    /// Keeps only the items whose role passes `keep`.
    pub fn retain(&mut self, keep: impl Fn(Role) -> bool) {
        self.items.retain(|i| keep(i.role));
    }

    /// Renders depth and instance ids, and colour if `colour` is set.
    pub fn render(&self, camera: &Camera, colour: bool) -> RenderBuffers {
        self.render_impl(camera, colour, None, true)
    }

    /// Renders this scene's items over `base`, a render of other items that
    /// do not move (the table and rails) from the same camera: a pixel takes
    /// the nearer of its own hit and `base`'s. With `self` holding only the
    /// moving items (arm and object), the result is the render of all of
    /// them, at the cost of casting rays only where the moving items
    /// project — what a video of a push needs for every frame.
    pub fn render_over(&self, camera: &Camera, colour: bool, base: &RenderBuffers) -> RenderBuffers {
        self.render_over_impl(camera, colour, base, true)
    }

    /// [`Self::render_over`] for a frame that is not itself a base of
    /// other renders: the same depth, instance ids and colour, without the
    /// in-shadow colour ([`RenderBuffers::shadow_rgb`] is `None`), which only
    /// a base needs.
    pub fn render_frame_over(&self, camera: &Camera, colour: bool, base: &RenderBuffers) -> RenderBuffers {
        self.render_over_impl(camera, colour, base, false)
    }

    fn render_over_impl(
        &self,
        camera: &Camera,
        colour: bool,
        base: &RenderBuffers,
        shadow_layer: bool,
    ) -> RenderBuffers {
        let k = &camera.intrinsics;
        assert!(
            base.width == k.width && base.height == k.height && (!colour || base.rgb.is_some()),
            "render_over: the base render must be from the same camera, with colour if colour is asked for"
        );
        self.render_impl(camera, colour, Some(base), shadow_layer)
    }

    /// The render; `shadow_layer`: with [`RenderBuffers::shadow_rgb`] (if
    /// colour and shadows are rendered).
    fn render_impl(
        &self,
        camera: &Camera,
        colour: bool,
        base: Option<&RenderBuffers>,
        shadow_layer: bool,
    ) -> RenderBuffers {
        let w = camera.intrinsics.width as usize;
        let h = camera.intrinsics.height as usize;
        let c2w = camera.camera_to_world;
        let eye = camera.eye();
        // Culling data per item: the convex hull of its projected oriented
        // bounding box ([`RenderItem::oriented_corners`]; None if a corner
        // is behind the camera: then it may cover any pixel), its row range,
        // and its world bounding box's distance from the eye.
        struct Cull {
            hull: Option<Vec<(f32, f32)>>,
            rows: (i32, i32),
            dmin: f32,
        }
        let o = eye.to_array();
        let culls: Vec<Cull> = self
            .items
            .iter()
            .map(|it| {
                let aabb = it.shape.compute_aabb(&it.pose);
                let (mn, mx) = (aabb.mins.to_array(), aabb.maxs.to_array());
                let dmin = (0..3)
                    .map(|a| (mn[a] - o[a]).max(0.0).max(o[a] - mx[a]).powi(2))
                    .sum::<f32>()
                    .sqrt();
                if tests::no_hull_culling() {
                    return Cull {
                        hull: None,
                        rows: (i32::MIN, i32::MAX),
                        dmin,
                    };
                }
                let mut pts = Vec::with_capacity(8);
                for p in it.oriented_corners() {
                    match camera.project_ideal(p) {
                        Some((u, v, _)) => pts.push((u, v)),
                        None => {
                            return Cull {
                                hull: None,
                                rows: (i32::MIN, i32::MAX),
                                dmin,
                            }
                        }
                    }
                }
                let v0 = pts.iter().map(|p| p.1).fold(f32::MAX, f32::min);
                let v1 = pts.iter().map(|p| p.1).fold(f32::MIN, f32::max);
                Cull {
                    hull: Some(convex_hull(pts)),
                    rows: (v0.floor() as i32 - 1, v1.ceil() as i32 + 1),
                    dmin,
                }
            })
            .collect();
        let mut order: Vec<usize> = (0..self.items.len()).collect();
        order.sort_by(|&a, &b| culls[a].dmin.total_cmp(&culls[b].dmin));
        let inv: Vec<Pose> = self.items.iter().map(|it| it.pose.inverse()).collect();
        // The eye in each item's frame: the origin of every camera ray
        // there (`Ray::transform_by`), made once.
        let eye_local: Vec<Vector> = inv.iter().map(|m| m * eye).collect();
        // Zeroed (untouched pages from the allocator), each row set to
        // infinity by the thread that renders it: no serial fill of the image.
        let mut depth = vec![0.0f32; w * h];
        let mut instance = vec![0u8; w * h];
        let mut rgb = if colour { Some(vec![0u8; w * h * 3]) } else { None };
        let fwd = c2w.rotation * Vector::Z;
        let k = &camera.intrinsics;
        let col_x = c2w.rotation * Vector::X;
        let col_y = c2w.rotation * Vector::Y;
        let want_colour = colour;
        // Ideal pinhole coordinates of every pixel's ray (lens distortion).
        let ideal_map = camera.ideal_pixel_map();
        let ideal_shading = self.ideal_shading();
        // Boxes of the shadow casters (items, then occluders), for the
        // shadow rays' cheap rejection.
        let shadow_boxes: Vec<Caster> = if self.shadows && colour {
            self.items
                .iter()
                .chain(&self.occluders)
                .enumerate()
                .map(|(k, it)| {
                    let a = it.shape.compute_aabb(&it.pose);
                    let inv = it.pose.inverse();
                    Caster {
                        k,
                        mn: a.mins.to_array(),
                        mx: a.maxs.to_array(),
                        inv,
                        light_local: inv.rotation * self.light,
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        // The items whose own shadow rays may pass them over (`in_shadow`).
        let convex: Vec<bool> = self.items.iter().map(|it| it.shape.is_convex()).collect();
        // Only the items of this scene shadow the static layer under it.
        let over_boxes: Vec<Caster> = shadow_boxes
            .iter()
            .filter(|b| b.k < self.items.len())
            .cloned()
            .collect();
        // Their union, grown by a millimetre: a shadow ray that misses it
        // misses every one of them (the margin dwarfs the slab test's
        // rounding), so most static pixels are settled by one slab test.
        let over_union = over_boxes.iter().fold(None, |u: Option<([f32; 3], [f32; 3])>, b| {
            let (mut mn, mut mx) = u.unwrap_or((b.mn, b.mx));
            for a in 0..3 {
                mn[a] = mn[a].min(b.mn[a]);
                mx[a] = mx[a].max(b.mx[a]);
            }
            Some((mn, mx))
        });
        let over_union = over_union.map(|(mn, mx)| (mn.map(|c| c - 1e-3), mx.map(|c| c + 1e-3)));
        // Where in the image each of them can shadow the static layer: the
        // hull of its box swept away from the light as far as the layer's
        // points reach along it ([`shadow_reach`]), one pixel of margin as
        // for the camera rays. A static pixel outside every hull is lit; the
        // others are tested against the items whose hull they are in.
        let shadow_culls: Vec<Cull> = match (base, over_boxes.is_empty()) {
            (Some(b), false) => {
                let low = shadow_reach(b, camera, ideal_map.as_deref(), self.light);
                over_boxes
                    .iter()
                    .map(|b| {
                        // The item's oriented box, as for the camera rays.
                        let corners = self.items[b.k].oriented_corners();
                        let everywhere = Cull {
                            hull: None,
                            rows: (i32::MIN, i32::MAX),
                            dmin: 0.0,
                        };
                        let Some(low) = low.filter(|_| !tests::no_shadow_culling()) else {
                            return everywhere;
                        };
                        let top = corners.iter().map(|q| q.dot(self.light)).fold(f32::MIN, f32::max);
                        let t_max = top - low + 1e-2 + 1e-3 * (top.abs() + low.abs());
                        if t_max <= 0.0 {
                            // Every static point lies beyond the box, seen from the light.
                            return Cull {
                                hull: Some(Vec::new()),
                                rows: (1, 0),
                                dmin: 0.0,
                            };
                        }
                        let mut pts = Vec::with_capacity(16);
                        for q in corners.iter().flat_map(|&q| [q, q - self.light * t_max]) {
                            match camera.project_ideal(q) {
                                Some((u, v, _)) => pts.push((u, v)),
                                None => return everywhere,
                            }
                        }
                        let v0 = pts.iter().map(|p| p.1).fold(f32::MAX, f32::min);
                        let v1 = pts.iter().map(|p| p.1).fold(f32::MIN, f32::max);
                        Cull {
                            hull: Some(convex_hull(pts)),
                            rows: (v0.floor() as i32 - 1, v1.ceil() as i32 + 1),
                            dmin: 0.0,
                        }
                    })
                    .collect()
            }
            _ => Vec::new(),
        };
        let render_row = |v: usize,
                          drow: &mut [f32],
                          irow: &mut [u8],
                          mut crow: Option<&mut [u8]>,
                          mut srow: Option<&mut [u8]>| {
            drow.fill(f32::INFINITY);
            // Candidates of this row with their pixel interval, nearest first.
            let vf = v as f32;
            let row_map = ideal_map.as_ref().map(|m| &m[v * w..(v + 1) * w]);
            // The band of ideal rows this image row's rays cross.
            let (vlo, vhi) = match row_map {
                None => (vf, vf),
                Some(r) => r
                    .iter()
                    .fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p.1), b.max(p.1))),
            };
            // The pixel interval of a cull's hull on this row (a pixel of
            // margin), `None` if the row misses it.
            let interval = |c: &Cull| -> Option<(f32, f32)> {
                if row_map.is_none() {
                    if (v as i32) < c.rows.0 || (v as i32) > c.rows.1 {
                        return None;
                    }
                } else if vhi.ceil() < c.rows.0 as f32 || vlo.floor() > c.rows.1 as f32 {
                    return None;
                }
                let (u0, u1) = match &c.hull {
                    None => (f32::MIN, f32::MAX),
                    Some(hull) if hull.is_empty() => return None,
                    Some(hull) if row_map.is_none() => hull_row_interval(hull, vf)?,
                    Some(hull) => hull_band_interval(hull, vlo, vhi)?,
                };
                Some((u0 - 1.0, u1 + 1.0))
            };
            let cands: Vec<(usize, f32, f32, f32)> = order
                .iter()
                .filter_map(|&i| interval(&culls[i]).map(|(u0, u1)| (i, u0, u1, culls[i].dmin)))
                .collect();
            // The moving items that may shadow this row's static pixels,
            // with their pixel interval.
            let shadow_cands: Vec<(usize, f32, f32)> = shadow_culls
                .iter()
                .enumerate()
                .filter_map(|(j, c)| interval(c).map(|(u0, u1)| (j, u0, u1)))
                .collect();
            // All those intervals as disjoint spans, left to right: a
            // pixel lies in one of them if and only if it lies in one of
            // the intervals.
            let spans = IntervalUnion::of(
                cands
                    .iter()
                    .map(|c| (c.1, c.2))
                    .chain(shadow_cands.iter().map(|c| (c.1, c.2))),
            );
            let mut next_span = 0;
            // World ray direction of pixel (u, v) is base + u·step (unnormalised).
            let ray_base = fwd + col_y * ((vf - k.cy) / k.fy) - col_x * (k.cx / k.fx);
            let step = col_x / k.fx;
            for u in 0..w {
                // A pixel that no item's interval covers, nor any
                // shadow's, shows the static layer (or nothing) as it is:
                // what the ray cast below would give, without casting.
                let covered = match row_map {
                    // u rises along the row: the spans are passed in turn.
                    None => spans.covers_rising(u as f32, &mut next_span),
                    Some(r) => spans.covers(r[u].0),
                };
                if !covered {
                    let i = v * w + u;
                    match base.filter(|b| b.depth[i].is_finite()) {
                        Some(b) => {
                            drow[u] = b.depth[i];
                            irow[u] = b.instance[i];
                            if let (Some(c), Some(bc)) = (crow.as_deref_mut(), b.rgb.as_ref()) {
                                c[3 * u..3 * u + 3].copy_from_slice(&bc[3 * i..3 * i + 3]);
                                if let (Some(sr), Some(sh)) = (srow.as_deref_mut(), b.shadow_rgb.as_ref()) {
                                    sr[3 * u..3 * u + 3].copy_from_slice(&sh[3 * i..3 * i + 3]);
                                }
                            }
                        }
                        None => {
                            if let Some(c) = crow.as_deref_mut() {
                                c[3 * u..3 * u + 3].copy_from_slice(&BACKGROUND);
                                if let Some(sr) = srow.as_deref_mut() {
                                    sr[3 * u..3 * u + 3].copy_from_slice(&BACKGROUND);
                                }
                            }
                        }
                    }
                    continue;
                }
                let (uf, dir) = match row_map {
                    None => {
                        let uf = u as f32;
                        (uf, (ray_base + step * uf).normalize())
                    }
                    Some(r) => {
                        let (ui, vi) = r[u];
                        let d = fwd + col_x * ((ui - k.cx) / k.fx) + col_y * ((vi - k.cy) / k.fy);
                        (ui, d.normalize())
                    }
                };
                let mut best_t = f32::MAX;
                let mut best: Option<(usize, Vector)> = None;
                // The static layer's hit at this pixel bounds the search.
                let under = base.filter(|b| b.depth[v * w + u].is_finite()).map(|_| v * w + u);
                if let (Some(b), Some(i)) = (base, under) {
                    best_t = b.depth[i] / dir.dot(fwd);
                }
                for &(i, u0, u1, dmin) in &cands {
                    if dmin >= best_t {
                        break;
                    }
                    if uf < u0 || uf > u1 {
                        continue;
                    }
                    let local = Ray::new(eye_local[i], inv[i].rotation * dir);
                    let shape = &self.items[i].shape;
                    let typed = shape.as_typed_shape();
                    if let TypedShape::Cylinder(c) = typed {
                        // parry's cylinder cast is GJK-based; the analytic
                        // intersection of the same cylinder is several times faster.
                        if let Some((toi, n)) = ray_cylinder(&local, c.half_height, c.radius, best_t) {
                            best_t = toi;
                            best = Some((i, n));
                        }
                    } else if want_colour {
                        if let Some(hit) = shape.cast_local_ray_and_get_normal(&local, best_t, true) {
                            if hit.time_of_impact < best_t {
                                best_t = hit.time_of_impact;
                                best = Some((i, hit.normal));
                            }
                        }
                    } else if let Some(toi) = match typed {
                        TypedShape::Cuboid(c) => ray_cuboid_solid(&local, c.half_extents, best_t),
                        _ => shape.cast_local_ray(&local, best_t, true),
                    } {
                        if toi < best_t {
                            best_t = toi;
                            best = Some((i, Vector::ZERO));
                        }
                    }
                }
                if let Some((i, n_local)) = best {
                    drow[u] = best_t * dir.dot(fwd);
                    irow[u] = instance_id(self.items[i].role);
                    if let Some(c) = crow.as_deref_mut() {
                        let p_world = eye + dir * best_t;
                        let p_local = inv[i].transform_point(p_world);
                        let n_world = self.items[i].pose.rotation * n_local;
                        let albedo = self.albedo(i, p_local, p_world);
                        let lambert = n_world.dot(self.light).max(0.0);
                        if ideal_shading {
                            let shade = self.ambient + (1.0 - self.ambient) * lambert;
                            for ch in 0..3 {
                                // `as u8` truncates and saturates (NaN to 0):
                                // what clamping to [0, 255] first gives.
                                c[3 * u + ch] = (albedo[ch] * shade * 255.0 + 0.5) as u8;
                            }
                        } else {
                            let lit = lambert > 0.0
                                && !(self.shadows
                                    && self.in_shadow(p_world + n_world * 1e-4, &shadow_boxes, convex[i].then_some(i)));
                            let (diffuse, spec) = if lit {
                                let g = self.specular_of(self.items[i].role);
                                let h = (self.light - dir).normalize();
                                let s = if g.strength > 0.0 {
                                    g.strength * n_world.dot(h).max(0.0).powf(g.shininess)
                                } else {
                                    0.0
                                };
                                ((1.0 - self.ambient) * lambert * self.intensity, s * self.intensity)
                            } else {
                                (0.0, 0.0)
                            };
                            for ch in 0..3 {
                                let v = albedo[ch] * (self.ambient + diffuse) + spec;
                                c[3 * u + ch] = (v * 255.0 + 0.5) as u8;
                            }
                            if let Some(sr) = srow.as_deref_mut() {
                                for ch in 0..3 {
                                    sr[3 * u + ch] = (albedo[ch] * self.ambient * 255.0 + 0.5) as u8;
                                }
                            }
                        }
                    }
                } else if let (Some(b), Some(i)) = (base, under) {
                    drow[u] = b.depth[i];
                    irow[u] = b.instance[i];
                    if let (Some(c), Some(bc)) = (crow.as_deref_mut(), b.rgb.as_ref()) {
                        // A moving item between this static point and the light shadows it.
                        let shadowed = match b.shadow_rgb.as_ref() {
                            Some(sh) if shadow_cands.iter().any(|c| uf >= c.1 && uf <= c.2) => {
                                let p = eye + dir * (b.depth[i] / dir.dot(fwd)) + self.light * 1e-4;
                                let near = over_union.is_some_and(|(mn, mx)| ray_hits_box(p, self.light, mn, mx));
                                let boxes = shadow_cands
                                    .iter()
                                    .filter(|c| uf >= c.1 && uf <= c.2)
                                    .map(|c| &over_boxes[c.0]);
                                (near && self.in_shadow(p, boxes, None)).then_some(sh)
                            }
                            _ => None,
                        };
                        let src = shadowed.unwrap_or(bc);
                        c[3 * u..3 * u + 3].copy_from_slice(&src[3 * i..3 * i + 3]);
                        if let (Some(sr), Some(sh)) = (srow.as_deref_mut(), b.shadow_rgb.as_ref()) {
                            sr[3 * u..3 * u + 3].copy_from_slice(&sh[3 * i..3 * i + 3]);
                        }
                    }
                } else if let Some(c) = crow.as_deref_mut() {
                    c[3 * u..3 * u + 3].copy_from_slice(&BACKGROUND);
                    if let Some(sr) = srow.as_deref_mut() {
                        sr[3 * u..3 * u + 3].copy_from_slice(&BACKGROUND);
                    }
                }
            }
        };
        let mut shadow_rgb = (colour && self.shadows && shadow_layer).then(|| vec![0u8; w * h * 3]);
        match (rgb.as_mut(), shadow_rgb.as_mut()) {
            (Some(rgb), Some(sh)) => depth
                .par_chunks_mut(w)
                .zip(instance.par_chunks_mut(w))
                .zip(rgb.par_chunks_mut(3 * w))
                .zip(sh.par_chunks_mut(3 * w))
                .enumerate()
                .for_each(|(v, (((d, i), c), s))| render_row(v, d, i, Some(c), Some(s))),
            (Some(rgb), None) => depth
                .par_chunks_mut(w)
                .zip(instance.par_chunks_mut(w))
                .zip(rgb.par_chunks_mut(3 * w))
                .enumerate()
                .for_each(|(v, ((d, i), c))| render_row(v, d, i, Some(c), None)),
            (None, _) => depth
                .par_chunks_mut(w)
                .zip(instance.par_chunks_mut(w))
                .enumerate()
                .for_each(|(v, (d, i))| render_row(v, d, i, None, None)),
        }
        RenderBuffers {
            width: w as u32,
            height: h as u32,
            depth,
            instance,
            rgb,
            shadow_rgb,
        }
    }

    fn albedo(&self, k: usize, p_local: Vector, p_world: Vector) -> [f32; 3] {
        let it = &self.items[k];
        match &it.material {
            Material::Wood { dark } => wood(p_world, *dark),
            Material::Solid(c) => *c,
            Material::Textured(t) => {
                let (u, v) = surface_uv(it.shape.as_typed_shape(), p_local);
                texture(t, u, v)
            }
        }
    }
}

/// Analytic first intersection of a ray (in the cylinder's frame) with a
/// solid cylinder of axis y, `|y| ≤ half_height`, `x² + z² ≤ radius²`, before
/// `max_t`: time of impact (in units of the ray direction) and outward normal.
pub fn ray_cylinder(ray: &Ray, half_height: f32, radius: f32, max_t: f32) -> Option<(f32, Vector)> {
    let (o, d) = (ray.origin, ray.dir);
    let r2 = radius * radius;
    if o.x * o.x + o.z * o.z <= r2 && o.y.abs() <= half_height {
        return Some((0.0, Vector::ZERO));
    }
    let mut best: Option<(f32, Vector)> = None;
    let mut consider = |t: f32, n: Vector| {
        if t >= 0.0 && t < max_t && best.is_none_or(|b| t < b.0) {
            best = Some((t, n));
        }
    };
    // Side: (ox + t dx)² + (oz + t dz)² = r².
    let a = d.x * d.x + d.z * d.z;
    if a > 1e-12 {
        let b = o.x * d.x + o.z * d.z;
        let c = o.x * o.x + o.z * o.z - r2;
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let t = (-b - disc.sqrt()) / a;
            let y = o.y + t * d.y;
            if y.abs() <= half_height {
                let p = o + d * t;
                consider(t, Vector::new(p.x, 0.0, p.z) / radius);
            }
        }
    }
    // Caps.
    if d.y.abs() > 1e-12 {
        for s in [-1.0f32, 1.0] {
            let t = (s * half_height - o.y) / d.y;
            let p = o + d * t;
            if p.x * p.x + p.z * p.z <= r2 {
                consider(t, Vector::new(0.0, s, 0.0));
            }
        }
    }
    best
}

/// Convex hull (counter-clockwise in image coordinates) of points, by
/// Andrew's monotone chain.
fn convex_hull(mut pts: Vec<(f32, f32)>) -> Vec<(f32, f32)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (f32, f32), a: (f32, f32), b: (f32, f32)| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    // Andrew's monotone chain: the lower chain, then the upper one, which
    // never pops a point of the lower chain.
    let mut lower = 0;
    let mut hull: Vec<(f32, f32)> = Vec::with_capacity(2 * pts.len());
    for (pass, &p) in pts
        .iter()
        .map(|p| (0, p))
        .chain(pts.iter().rev().skip(1).map(|p| (1, p)))
    {
        let floor = if pass == 0 { 2 } else { lower + 1 };
        while hull.len() >= floor && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(p);
        if pass == 0 {
            lower = hull.len();
        }
    }
    hull.pop();
    hull
}

/// The least `p·light` over the points `p` of a layer `base` seen by
/// `camera` (`None` if it shows nothing): each is `eye + z·R·(x, y, 1)`,
/// z its depth and (x, y) its ideal ray's slopes, so `p·light` is bilinear
/// in z and (x, y) and its least over their ranges is at a corner of them.
fn shadow_reach(
    base: &RenderBuffers,
    camera: &Camera,
    ideal_map: Option<&Vec<(f32, f32)>>,
    light: Vector,
) -> Option<f32> {
    let (zmin, zmax) = base
        .depth
        .iter()
        .filter(|z| z.is_finite())
        .fold((f32::MAX, f32::MIN), |(a, b), &z| (a.min(z), b.max(z)));
    if zmin > zmax {
        return None;
    }
    let k = &camera.intrinsics;
    let (w, h) = (k.width as f32, k.height as f32);
    let ((u0, u1), (v0, v1)) = match ideal_map {
        None => ((0.0, w - 1.0), (0.0, h - 1.0)),
        Some(m) => m.iter().fold(
            ((f32::MAX, f32::MIN), (f32::MAX, f32::MIN)),
            |((a, b), (c, d)), &(u, v)| ((a.min(u), b.max(u)), (c.min(v), d.max(v))),
        ),
    };
    let lc = camera.camera_to_world.rotation.inverse() * light;
    let mut m = f32::MAX;
    for z in [zmin, zmax] {
        for u in [u0, u1] {
            for v in [v0, v1] {
                let (x, y) = ((u - k.cx) / k.fx, (v - k.cy) / k.fy);
                m = m.min(z * (lc.x * x + lc.y * y + lc.z));
            }
        }
    }
    Some(camera.eye().dot(light) + m)
}

/// The union of closed intervals `[a, b]` as disjoint closed spans in
/// increasing order (intervals with a NaN end, which cover nothing, left
/// out): a point lies in the union exactly when it lies in one of the
/// intervals, tested against a row's few spans instead of its every item.
#[derive(Debug, PartialEq)]
struct IntervalUnion(Vec<(f32, f32)>);

impl IntervalUnion {
    fn of(intervals: impl IntoIterator<Item = (f32, f32)>) -> IntervalUnion {
        let mut v: Vec<(f32, f32)> = intervals.into_iter().filter(|(a, b)| a <= b).collect();
        v.sort_by(|p, q| p.0.total_cmp(&q.0));
        let mut spans: Vec<(f32, f32)> = Vec::with_capacity(v.len());
        for (a, b) in v {
            match spans.last_mut() {
                Some(last) if a <= last.1 => last.1 = last.1.max(b),
                _ => spans.push((a, b)),
            }
        }
        IntervalUnion(spans)
    }

    /// Whether `x` lies in the union.
    #[inline]
    fn covers(&self, x: f32) -> bool {
        self.0.iter().any(|&(a, b)| x >= a && x <= b)
    }

    /// [`Self::covers`] for points that never decrease from call to call
    /// (`next`, starting at 0, keeps the first span that may still cover one).
    #[inline]
    fn covers_rising(&self, x: f32, next: &mut usize) -> bool {
        while let Some(&(_, b)) = self.0.get(*next) {
            if x <= b {
                return x >= self.0[*next].0;
            }
            *next += 1;
        }
        false
    }
}

/// A shadow caster of one render: its index (the items, then the
/// occluders), its world box `[mn, mx]` for the slab test, and its inverse
/// pose, made once per render rather than per shadow ray.
#[derive(Clone)]
struct Caster {
    k: usize,
    mn: [f32; 3],
    mx: [f32; 3],
    inv: Pose,
    /// The light's direction in the caster's frame.
    light_local: Vector,
}

/// The eight corners of the box `[mn, mx]`.
fn box_corners(mn: [f32; 3], mx: [f32; 3]) -> [Vector; 8] {
    std::array::from_fn(|k| {
        Vector::new(
            if k & 1 == 0 { mn[0] } else { mx[0] },
            if k & 2 == 0 { mn[1] } else { mx[1] },
            if k & 4 == 0 { mn[2] } else { mx[2] },
        )
    })
}

/// Time of impact of `ray` with the solid box `[−half, half]`, at most
/// `max_t`: parry's `Cuboid::cast_local_ray(ray, max_t, true)` (the slab
/// test of its `Aabb`), operation for operation, so the same bits — but
/// inlined here, where parry's is a call through the shape and then one
/// more into the box's test (40 % of a depth-only Kinect render by `perf`).
/// [`ray_hits_box`] is the same slab test with its own arithmetic (it
/// divides, and treats |d| < 10⁻¹² as zero): the two keep their callers'
/// bits, so they are not one function.
#[inline]
fn ray_cuboid_solid(ray: &Ray, half: Vector, max_t: f32) -> Option<f32> {
    let (o, d) = (ray.origin.to_array(), ray.dir.to_array());
    let (mn, mx) = ((-half).to_array(), half.to_array());
    let (mut tmin, mut tmax) = (0.0f32, max_t);
    for a in 0..3 {
        if d[a] == 0.0 {
            if o[a] < mn[a] || o[a] > mx[a] {
                return None;
            }
        } else {
            let denom = 1.0 / d[a];
            let mut near = (mn[a] - o[a]) * denom;
            let mut far = (mx[a] - o[a]) * denom;
            if near > far {
                std::mem::swap(&mut near, &mut far);
            }
            tmin = tmin.max(near);
            tmax = tmax.min(far);
            if tmin > tmax {
                return None;
            }
        }
    }
    Some(tmin)
}

/// Slab test: whether the ray `o + t·d`, t ≥ 0, meets the box `[mn, mx]`.
fn ray_hits_box(o: Vector, d: Vector, mn: [f32; 3], mx: [f32; 3]) -> bool {
    let (o, d) = (o.to_array(), d.to_array());
    let (mut t0, mut t1) = (0.0f32, f32::MAX);
    for a in 0..3 {
        if d[a].abs() < 1e-12 {
            if o[a] < mn[a] || o[a] > mx[a] {
                return false;
            }
            continue;
        }
        let (mut ta, mut tb) = ((mn[a] - o[a]) / d[a], (mx[a] - o[a]) / d[a]);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// Horizontal extent of a convex polygon over the band of rows `[y0, y1]`:
/// the union of [`hull_row_interval`] over the band, whose extremes lie at
/// the band's ends or at the polygon's vertices inside it.
fn hull_band_interval(hull: &[(f32, f32)], y0: f32, y1: f32) -> Option<(f32, f32)> {
    let (mut lo, mut hi) = (f32::MAX, f32::MIN);
    let ys = [y0, y1]
        .into_iter()
        .chain(hull.iter().map(|p| p.1).filter(|&y| y >= y0 && y <= y1));
    for y in ys {
        if let Some((a, b)) = hull_row_interval(hull, y) {
            lo = lo.min(a);
            hi = hi.max(b);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Horizontal extent `[u0, u1]` of a convex polygon on the image row `y`,
/// or `None` if the row misses it.
fn hull_row_interval(hull: &[(f32, f32)], y: f32) -> Option<(f32, f32)> {
    let (mut lo, mut hi) = (f32::MAX, f32::MIN);
    let n = hull.len();
    for i in 0..n {
        let (a, b) = (hull[i], hull[(i + 1) % n]);
        let (ymin, ymax) = (a.1.min(b.1), a.1.max(b.1));
        // Half a pixel of margin so rays through pixel centres are never culled wrongly.
        if y < ymin - 0.5 || y > ymax + 0.5 {
            continue;
        }
        let x = if (b.1 - a.1).abs() < 1e-6 {
            lo = lo.min(a.0.min(b.0));
            hi = hi.max(a.0.max(b.0));
            continue;
        } else {
            let t = ((y - a.1) / (b.1 - a.1)).clamp(0.0, 1.0);
            a.0 + t * (b.0 - a.0)
        };
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if n == 1 && (y - hull[0].1).abs() <= 0.5 {
        return Some((hull[0].0, hull[0].0));
    }
    (lo <= hi).then_some((lo, hi))
}

/// Surface coordinates (u, v) ∈ [0, 1)² of a point on a shape, in the shape's
/// own frame: around-axis angle and height for cylinders (rapier: axis y) and
/// capsules (axis z), longitude/latitude for balls, per-face coordinates for
/// cuboids.
pub fn surface_uv(shape: TypedShape<'_>, p: Vector) -> (f32, f32) {
    use std::f32::consts::{PI, TAU};
    match shape {
        TypedShape::Cuboid(c) => {
            let h = c.half_extents;
            let r = [p.x / h.x, p.y / h.y, p.z / h.z];
            let k = (0..3).max_by(|&a, &b| r[a].abs().total_cmp(&r[b].abs())).unwrap_or(0);
            let (a, b) = match k {
                0 => (1, 2),
                1 => (0, 2),
                _ => (0, 1),
            };
            let u = (r[a] + 1.0) / 2.0;
            let v = (r[b] + 1.0) / 2.0;
            // Offset opposite faces so the object does not look the same upside down.
            (if r[k] < 0.0 { 1.0 - u } else { u }, v)
        }
        TypedShape::Cylinder(c) => {
            let u = (p.z.atan2(p.x) / TAU + 0.5).fract();
            if p.y.abs() >= c.half_height * 0.999 {
                let rr = (p.x * p.x + p.z * p.z).sqrt() / c.radius;
                (u, 0.5 * rr)
            } else {
                (u, (p.y / c.half_height + 1.0) / 2.0)
            }
        }
        TypedShape::Ball(b) => {
            let u = (p.z.atan2(p.x) / TAU + 0.5).fract();
            let v = (p.y / b.radius).clamp(-1.0, 1.0).acos() / PI;
            (u, v)
        }
        TypedShape::Capsule(c) => {
            let u = (p.y.atan2(p.x) / TAU + 0.5).fract();
            let half = c.half_height() + c.radius;
            (u, (p.z / half + 1.0) / 2.0)
        }
        _ => (0.5, 0.5),
    }
}

fn srgb(c: [u8; 3]) -> [f32; 3] {
    [c[0] as f32 / 255.0, c[1] as f32 / 255.0, c[2] as f32 / 255.0]
}

/// Evaluates a catalogue texture at surface coordinates (u, v).
pub fn texture(t: &Texture, u: f32, v: f32) -> [f32; 3] {
    let n = t.count as f32;
    let p = srgb(t.primary);
    let s = srgb(t.secondary);
    match t.pattern {
        Pattern::Plain => p,
        Pattern::Stripes => {
            if ((u * n).floor() as i64) % 2 == 0 {
                p
            } else {
                s
            }
        }
        Pattern::Checker => {
            if ((u * n).floor() as i64 + (v * n).floor() as i64) % 2 == 0 {
                p
            } else {
                s
            }
        }
        Pattern::Label => {
            if (0.3..0.7).contains(&v) {
                let block = (u * n * 4.0).floor() as i64;
                let text_line = (v - 0.5).abs() < 0.07;
                if text_line && block % 3 != 2 {
                    [p[0] * 0.45, p[1] * 0.45, p[2] * 0.45]
                } else {
                    s
                }
            } else if u < 1.0 / (2.0 * n) {
                // A seam mark so a rotation of the label is always visible.
                s
            } else {
                p
            }
        }
    }
}

fn hash2(x: i32, y: i32) -> f32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343) ^ (y as u32).wrapping_mul(0xd816_3841);
    h ^= h >> 13;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 16;
    (h & 0xffff) as f32 / 65535.0
}

fn value_noise(x: f32, y: f32) -> f32 {
    let (xi, yi) = (x.floor() as i32, y.floor() as i32);
    let (fx, fy) = (x - x.floor(), y - y.floor());
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (s(fx), s(fy));
    let a = hash2(xi, yi) + (hash2(xi + 1, yi) - hash2(xi, yi)) * sx;
    let b = hash2(xi, yi + 1) + (hash2(xi + 1, yi + 1) - hash2(xi, yi + 1)) * sx;
    a + (b - a) * sy
}

/// Texels per metre of the cached wood texture (4 mm texels, bilinear).
const WOOD_RES: usize = 250;
/// The cached tile covers this many metres square and repeats beyond.
const WOOD_TILE_M: f32 = 1.5;

/// `x.floor()`, bit for bit, without a library call: the x86-64 baseline
/// has no rounding instruction, so `f32::floor` is a call to `floorf`, which
/// keeps [`wood`]'s arithmetic in memory around it. Exact: below 2²³ in
/// magnitude the truncation `x as i32` is exact, and one less is the floor
/// where it rounded up; from 2²³ on (and for ±∞, NaN) every f32 is its own
/// floor.
#[inline]
fn floor(x: f32) -> f32 {
    if x.abs() < 8_388_608.0 {
        // The truncation, with the sign of x so that −0.0 stays −0.0.
        let t = (x as i32 as f32).copysign(x);
        if t > x {
            t - 1.0
        } else {
            t
        }
    } else {
        x
    }
}

/// Texels along each side of the cached wood tile.
const WOOD_N: usize = (WOOD_RES as f32 * WOOD_TILE_M) as usize;

/// The cached wood tile, [`WOOD_N`] texels square of [`wood_procedural`]
/// (8-bit), stored with its first column repeated after its last and its
/// first row after its last — (N + 1)² texels — so a bilinear fetch reads
/// two adjacent texels of two adjacent rows without wrapping an index.
fn wood_tile() -> &'static [[u8; 3]] {
    static TILE: std::sync::OnceLock<Vec<[u8; 3]>> = std::sync::OnceLock::new();
    TILE.get_or_init(|| {
        let n = WOOD_N;
        let base: Vec<[u8; 3]> = (0..n * n)
            .into_par_iter()
            .map(|i| {
                let (x, y) = ((i % n) as f32 / WOOD_RES as f32, (i / n) as f32 / WOOD_RES as f32);
                wood_procedural(Vector::new(x, y, 0.0), false).map(|c| (c * 255.0).round().clamp(0.0, 255.0) as u8)
            })
            .collect();
        (0..(n + 1) * (n + 1))
            .map(|i| base[(i / (n + 1)) % n * n + (i % (n + 1)) % n])
            .collect()
    })
}

/// Wood-grain laminate, sampled from a cached periodic tile of
/// [`wood_procedural`] (4 mm texels, 8-bit, 424 kB so it stays in cache),
/// bilinearly interpolated.
pub fn wood(p: Vector, dark: bool) -> [f32; 3] {
    let tile = wood_tile();
    let n = WOOD_N;
    // Offset so both scenes' tables (x in [-0.2, 1.2], y in [-0.7, 0.7] m) fit
    // in one tile without a seam.
    let wrap = |v: f32| {
        let t = v / WOOD_TILE_M;
        (t - floor(t)) * n as f32
    };
    let (fx, fy) = (wrap(p.x + 0.2), wrap(p.y + 0.72));
    // fx, fy ∈ [0, n] (NaN for a NaN point, whose texel is 0 and whose
    // colour is NaN, as before): the truncation is the floor, and the texel
    // indices modulo n need no division.
    let (ix, iy) = (fx as u32, fy as u32);
    let (tx, ty) = (fx - ix as f32, fy - iy as f32);
    let wrap_index = |i: u32| if i as usize >= n { i as usize - n } else { i as usize };
    let i00 = wrap_index(iy) * (n + 1) + wrap_index(ix);
    let (top, bottom) = (&tile[i00..i00 + 2], &tile[i00 + n + 1..i00 + n + 3]);
    let (a, b, c00, d) = (top[0], top[1], bottom[0], bottom[1]);
    let mut c = [0.0f32; 3];
    for k in 0..3 {
        let top = a[k] as f32 + (b[k] as f32 - a[k] as f32) * tx;
        let bottom = c00[k] as f32 + (d[k] as f32 - c00[k] as f32) * tx;
        c[k] = (top + (bottom - top) * ty) / 255.0;
    }
    if dark {
        [c[0] * 0.55, c[1] * 0.5, c[2] * 0.45]
    } else {
        c
    }
}

/// Wood-grain laminate: bands along world x whose phase wanders with value
/// noise, plus fine fibre noise (thesis Sec. 6.1.1.3: "a flat table with a
/// wooden laminate surface").
pub fn wood_procedural(p: Vector, dark: bool) -> [f32; 3] {
    let warp = 0.6 * value_noise(p.x * 4.0, p.y * 9.0) + 0.25 * value_noise(p.x * 11.0, p.y * 23.0);
    let g = ((p.y * 26.0 + warp * 3.0) * std::f32::consts::TAU).sin() * 0.5 + 0.5;
    let fibre = value_noise(p.x * 180.0, p.y * 900.0);
    let t = (0.7 * g * g + 0.3 * fibre).clamp(0.0, 1.0);
    let (light, darkc) = if dark {
        ([0.42, 0.27, 0.15], [0.30, 0.18, 0.10])
    } else {
        ([0.74, 0.56, 0.36], [0.58, 0.41, 0.24])
    };
    [
        light[0] + (darkc[0] - light[0]) * t,
        light[1] + (darkc[1] - light[1]) * t,
        light[2] + (darkc[2] - light[2]) * t,
    ]
}

/// Test switches: render without the static layer's shadow culling, and
/// without the culling of camera rays by the items' projected boxes.
#[cfg(not(test))]
mod tests {
    pub(super) fn no_shadow_culling() -> bool {
        false
    }

    pub(super) fn no_hull_culling() -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    thread_local! {
        static NO_SHADOW_CULLING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }

    pub(super) fn no_shadow_culling() -> bool {
        NO_SHADOW_CULLING.with(|c| c.get())
    }

    thread_local! {
        static NO_HULL_CULLING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }

    pub(super) fn no_hull_culling() -> bool {
        NO_HULL_CULLING.with(|c| c.get())
    }

    /// A point lies in an [`IntervalUnion`] exactly when it lies in one of
    /// its intervals, whether asked at random or left to right.
    #[test]
    fn an_interval_union_covers_what_its_intervals_cover() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for case in 0..500 {
            let n = rng.random_range(0..7);
            let mut iv: Vec<(f32, f32)> = (0..n)
                .map(|_| {
                    let a = rng.random_range(-5.0f32..45.0).round() / 2.0;
                    (a, a + rng.random_range(-2.0f32..12.0).round() / 2.0)
                })
                .collect();
            if case % 50 == 0 {
                iv.push((f32::NAN, 3.0));
                iv.push((f32::MIN, f32::MAX));
            }
            let union = IntervalUnion::of(iv.iter().copied());
            assert!(union.0.windows(2).all(|p| p[0].1 < p[1].0), "{iv:?} gave {union:?}");
            let mut next = 0;
            for k in -20..100 {
                let x = k as f32 / 4.0;
                let want = iv.iter().any(|&(a, b)| x >= a && x <= b);
                assert_eq!(union.covers(x), want, "{x} in {iv:?}");
                assert_eq!(union.covers_rising(x, &mut next), want, "{x} in {iv:?}, left to right");
            }
        }
    }

    /// The static layer's pixels that a moving item shadows are the same
    /// with and without culling the shadow rays by the items' swept hulls.
    #[test]
    fn shadow_culling_drops_no_shadow() {
        use crate::scene::Sensors;
        let cases = [
            ("katana", "pepsi_can", 0.0),
            ("kuka", "coffee_box", 0.0),
            ("katana", "book", 0.0),
            // The arm and the object turned: oriented boxes askew in the world.
            ("katana", "green_tea_box", 0.45f32),
            ("kuka", "biscuit_box", -0.35),
        ];
        for (scene, object, turn) in cases {
            let s = Scene::load(scene_path(scene)).unwrap();
            let l = s.lighting.for_sensors(Sensors::Realistic);
            let mut rig = Rig::new(&s).unwrap();
            let o = s.object(object).unwrap();
            let pose = s.pose(&s.default_pose).unwrap();
            rig.place_object(&s, o, pose, 2.0 * turn, crate::physics::Jittered::draw(&s, o, 0));
            if turn != 0.0 {
                turn_arm(&mut rig, turn, &l);
            }
            let mut fixed = RenderScene::from_rig(&rig, &l);
            fixed.retain(|r| r.is_static());
            let mut moving = RenderScene::from_rig(&rig, &l);
            moving.occluders = fixed.items.clone();
            moving.retain(|r| !r.is_static());
            let mut shadowed = 0;
            for spec in &s.cameras {
                let cam = Camera::from_spec(spec).for_sensors(Sensors::Realistic).scaled(320, 240);
                let base = fixed.render(&cam, true);
                let culled = moving.render_over(&cam, true, &base);
                NO_SHADOW_CULLING.with(|c| c.set(true));
                let all = moving.render_over(&cam, true, &base);
                NO_SHADOW_CULLING.with(|c| c.set(false));
                let (a, b) = (culled.rgb.as_ref().unwrap(), all.rgb.as_ref().unwrap());
                let differ = a.iter().zip(b).filter(|(x, y)| x != y).count();
                assert_eq!(
                    (a.len(), differ),
                    (b.len(), 0),
                    "{scene} {object} {turn}, {}: bytes differ",
                    cam.name
                );
                // Pixels of the static layer that a moving item shadows.
                shadowed += all
                    .rgb
                    .as_ref()
                    .unwrap()
                    .iter()
                    .zip(base.rgb.as_ref().unwrap())
                    .zip(&all.instance)
                    .filter(|((a, b), &i)| a != b && (i == 1 || i == 2))
                    .count();
            }
            assert!(shadowed > 0, "{scene}: no shadow on the table to lose");
        }
    }
    use crate::scene::tests::scene_path;
    use crate::scene::Scene;

    #[test]
    fn the_convex_hull_holds_every_point_and_turns_one_way() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let cross = |o: (f32, f32), a: (f32, f32), b: (f32, f32)| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
        for n in [3, 4, 8, 16] {
            for _ in 0..500 {
                let pts: Vec<(f32, f32)> = (0..n)
                    .map(|_| (rng.random_range(0.0..100.0f32), rng.random_range(0.0..100.0f32)))
                    .collect();
                let hull = convex_hull(pts.clone());
                assert!(hull.len() >= 3 && hull.iter().all(|h| pts.contains(h)), "{pts:?}");
                for i in 0..hull.len() {
                    let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
                    for &q in &pts {
                        assert!(cross(a, b, q) >= -1e-3, "{q:?} outside the hull {hull:?} of {pts:?}");
                    }
                }
            }
        }
    }

    /// Every pixel of a render shows what a ray cast against every item,
    /// without the culling by projected hulls, finds first.
    #[test]
    fn culling_by_projected_hulls_drops_no_hit() {
        use crate::scene::Sensors;
        for sensors in [Sensors::Ideal, Sensors::Realistic] {
            for (scene, object) in [("katana", "pepsi_can"), ("kuka", "coffee_box")] {
                let s = Scene::load(scene_path(scene)).unwrap();
                let mut rig = Rig::new(&s).unwrap();
                let o = s.object(object).unwrap();
                let pose = s.pose(&s.default_pose).unwrap();
                rig.place_object(&s, o, pose, 0.0, crate::physics::Jittered::draw(&s, o, 0));
                let rs = RenderScene::from_rig(&rig, &s.lighting.for_sensors(sensors));
                for spec in &s.cameras {
                    let cam = Camera::from_spec(spec).for_sensors(sensors).scaled(160, 120);
                    let got = rs.render(&cam, false);
                    let k = cam.intrinsics;
                    let r = cam.camera_to_world.rotation;
                    let map = cam.ideal_pixel_map();
                    let mut missed = 0;
                    for v in 0..k.height as usize {
                        for u in 0..k.width as usize {
                            let (ui, vi) = map
                                .as_ref()
                                .map_or((u as f32, v as f32), |m| m[v * k.width as usize + u]);
                            let dir = (r * Vector::new((ui - k.cx) / k.fx, (vi - k.cy) / k.fy, 1.0)).normalize();
                            let ray = Ray::new(cam.eye(), dir);
                            let mut best = (f32::MAX, 0u8);
                            for it in &rs.items {
                                let local = ray.transform_by(&it.pose.inverse());
                                let t = match it.shape.as_typed_shape() {
                                    TypedShape::Cylinder(c) => {
                                        ray_cylinder(&local, c.half_height, c.radius, best.0).map(|h| h.0)
                                    }
                                    _ => it.shape.cast_local_ray(&local, best.0, true),
                                };
                                if let Some(t) = t.filter(|&t| t < best.0) {
                                    best = (t, instance_id(it.role));
                                }
                            }
                            missed += usize::from(got.instance[v * k.width as usize + u] != best.1);
                        }
                    }
                    assert_eq!(missed, 0, "{scene} {}, {sensors:?}: {missed} pixels", cam.name);
                }
            }
        }
    }

    /// Turns the arm's joints by ±`turn` (alternately) from where they are,
    /// and checks that at least two links turned.
    fn turn_arm(rig: &mut Rig, turn: f32, lighting: &crate::scene::Lighting) {
        let rest = RenderScene::from_rig(rig, lighting);
        let q: Vec<f32> = rig
            .arm
            .configuration(&rig.world)
            .iter()
            .enumerate()
            .map(|(j, q)| q + if j % 2 == 0 { turn } else { -turn })
            .collect();
        rig.arm.set_configuration(&mut rig.world, &q);
        // The colliders follow their bodies at a step.
        rig.step();
        let turned = RenderScene::from_rig(rig, lighting);
        let links =
            rest.items.iter().zip(&turned.items).filter(|(a, b)| {
                matches!(a.role, Role::Arm(_)) && a.pose.rotation.angle_between(b.pose.rotation) > 0.1
            });
        assert!(links.count() >= 2, "the arm did not turn");
    }

    /// The culling by each item's projected box changes no byte of a
    /// render: with the arm turned (links whose own boxes lie askew in the
    /// world) and the object turned, depth, ids and colour are those of a
    /// render that casts every pixel against every item.
    #[test]
    fn culling_by_projected_boxes_changes_no_byte() {
        use crate::scene::Sensors;
        let cases = [
            ("katana", "green_tea_box", 0.45f32),
            ("katana", "pepsi_can", -0.3),
            ("kuka", "biscuit_box", -0.35),
            ("kuka", "handball", 0.3),
        ];
        for sensors in [Sensors::Ideal, Sensors::Realistic] {
            for (scene, object, turn) in cases {
                let s = Scene::load(scene_path(scene)).unwrap();
                let mut rig = Rig::new(&s).unwrap();
                let o = s.object(object).unwrap();
                let pose = s.pose(s.poses.keys().last().unwrap()).unwrap();
                rig.place_object(&s, o, pose, 2.0 * turn, crate::physics::Jittered::draw(&s, o, 0));
                let lighting = s.lighting.for_sensors(sensors);
                turn_arm(&mut rig, turn, &lighting);
                let rs = RenderScene::from_rig(&rig, &lighting);
                for spec in &s.cameras {
                    let cam = Camera::from_spec(spec).for_sensors(sensors).scaled(160, 120);
                    for colour in [false, true] {
                        let culled = rs.render(&cam, colour);
                        NO_HULL_CULLING.with(|c| c.set(true));
                        let every = rs.render(&cam, colour);
                        NO_HULL_CULLING.with(|c| c.set(false));
                        let what = format!("{scene} {object} {}, {sensors:?}, colour {colour}", cam.name);
                        let differ = |a: &[u32], b: &[u32]| a.iter().zip(b).filter(|(x, y)| x != y).count();
                        let depth = |b: &RenderBuffers| b.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
                        let ids = |b: &RenderBuffers| b.instance.iter().map(|&i| u32::from(i)).collect::<Vec<_>>();
                        let rgb = |b: &RenderBuffers| b.rgb.iter().flatten().map(|&c| u32::from(c)).collect::<Vec<_>>();
                        assert_eq!(differ(&depth(&culled), &depth(&every)), 0, "{what}: depths differ");
                        assert_eq!(differ(&ids(&culled), &ids(&every)), 0, "{what}: ids differ");
                        assert_eq!(rgb(&culled).len(), rgb(&every).len(), "{what}");
                        assert_eq!(differ(&rgb(&culled), &rgb(&every)), 0, "{what}: colours differ");
                        assert!(
                            culled.instance.iter().any(|&i| i == instance_id(Role::Arm(0))),
                            "{what}: no arm"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn rendering_over_a_static_layer_equals_rendering_everything() {
        use crate::scene::Sensors;
        for sensors in [Sensors::Ideal, Sensors::Realistic] {
            for (scene, object) in [("katana", "pepsi_can"), ("kuka", "coffee_box")] {
                let s = Scene::load(scene_path(scene)).unwrap();
                let l = s.lighting.for_sensors(sensors);
                let mut rig = Rig::new(&s).unwrap();
                let o = s.object(object).unwrap();
                let pose = s.pose(&s.default_pose).unwrap();
                rig.place_object(&s, o, pose, 0.0, crate::physics::Jittered::draw(&s, o, 0));
                let cam = Camera::from_spec(&s.cameras[s.video_camera])
                    .for_sensors(sensors)
                    .scaled(160, 120);
                let full = RenderScene::from_rig(&rig, &l).render(&cam, true);
                let mut fixed = RenderScene::from_rig(&rig, &l);
                fixed.retain(|r| matches!(r, Role::Table | Role::Rail));
                let base = fixed.render(&cam, true);
                let mut moving = RenderScene::from_rig(&rig, &l);
                moving.occluders = fixed.items.clone();
                moving.retain(|r| !matches!(r, Role::Table | Role::Rail));
                let over = moving.render_over(&cam, true, &base);
                assert_eq!(full.instance, over.instance, "{scene}");
                let bits = |d: &[f32]| d.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&full.depth), bits(&over.depth), "{scene}");
                let (a, b) = (full.rgb.unwrap(), over.rgb.unwrap());
                let differ = a.chunks(3).zip(b.chunks(3)).filter(|(x, y)| x != y).count();
                match sensors {
                    // Ideal: exactly the same bytes.
                    Sensors::Ideal => assert_eq!(differ, 0, "{scene}"),
                    // Realistic: a shadow ray from a point recomputed from the
                    // static layer's depth may flip at a shadow's very edge.
                    Sensors::Realistic => assert!(differ <= a.len() / 3 / 500, "{scene}: {differ} pixels differ"),
                }
                assert!(
                    over.instance.iter().any(|&i| i == instance_id(Role::Object(0))),
                    "{scene}: the object shows"
                );
                // A frame that is no base: the same images, no in-shadow colour.
                let frame = moving.render_frame_over(&cam, true, &base);
                assert_eq!(
                    (&frame.instance, bits(&frame.depth)),
                    (&over.instance, bits(&over.depth))
                );
                assert_eq!(frame.rgb.as_ref(), Some(&b), "{scene}");
                assert_eq!(frame.shadow_rgb, None);
                assert_eq!(over.shadow_rgb.is_some(), sensors == Sensors::Realistic, "{scene}");
            }
        }
    }

    fn placed(scene: &str, object: &str, pose: &str) -> (Scene, Rig) {
        let s = Scene::load(scene_path(scene)).unwrap();
        let mut rig = Rig::new(&s).unwrap();
        let o = s.object(object).unwrap();
        rig.place_object(
            &s,
            o,
            s.pose(pose).unwrap(),
            0.0,
            crate::physics::Jittered::draw(&s, o, 0),
        );
        (s, rig)
    }

    #[test]
    fn shadows_darken_a_point_hidden_from_the_light() {
        // The table point behind an upright box as seen from the light is in
        // its shadow: with shadow rays it gets the ambient light only, while a
        // lit table point far from the box keeps its colour.
        let (s, rig) = placed("kuka", "coffee_box", "upright_parallel");
        let cam = Camera::from_spec(&s.cameras[0])
            .for_sensors(crate::scene::Sensors::Ideal)
            .scaled(320, 240);
        let mut lit = s.lighting.clone();
        lit.gloss = crate::scene::Gloss::NONE;
        lit.shadows = false;
        let shadowed = crate::scene::Lighting {
            shadows: true,
            ..lit.clone()
        };
        let a = RenderScene::from_rig(&rig, &lit).render(&cam, true);
        let b = RenderScene::from_rig(&rig, &shadowed).render(&cam, true);
        let light = Vector::from(s.lighting.direction).normalize();
        let c = rig.object_pose().unwrap().translation;
        // The shadow of the box's vertical axis runs from its foot to where
        // the top centre (twice the centre's height) casts; a table point 90 %
        // of the way sees the light through the box, at 90 % of its height.
        let foot = Vector::new(c.x, c.y, 0.0);
        let top = Vector::new(c.x, c.y, 2.0 * c.z);
        let tip = top - light * (top.z / light.z);
        let p = foot + (tip - foot) * 0.9;
        let (u, v, _) = cam.project(p).unwrap();
        let i = v.round() as usize * 320 + u.round() as usize;
        assert_eq!(b.instance[i], 1, "the shadow point is on the table");
        let (ca, cb) = (a.rgb.as_ref().unwrap(), b.rgb.as_ref().unwrap());
        // Ambient only: the lit value scaled by ambient / (ambient + (1 − ambient)·n·l).
        let ratio = s.lighting.ambient / (s.lighting.ambient + (1.0 - s.lighting.ambient) * light.z);
        for ch in 0..3 {
            let (lit_v, dark_v) = (ca[3 * i + ch] as f32, cb[3 * i + ch] as f32);
            assert!(dark_v < 0.75 * lit_v, "channel {ch}: {dark_v} in shadow vs {lit_v} lit");
            assert!((dark_v - lit_v * ratio).abs() <= 2.0, "{dark_v} vs {}", lit_v * ratio);
        }
        // A table point well away from the box is lit alike in both.
        let far = Vector::new(c.x - 0.25, c.y - 0.25, 0.0);
        let (u, v, _) = cam.project(far).unwrap();
        let j = v.round() as usize * 320 + u.round() as usize;
        assert_eq!(a.instance[j], 1);
        assert_eq!(ca[3 * j..3 * j + 3], cb[3 * j..3 * j + 3]);
        // Shadowed pixels are never brighter.
        assert!(ca.iter().zip(cb).all(|(x, y)| y <= x));
    }

    #[test]
    fn highlights_only_brighten() {
        let (s, rig) = placed("katana", "pepsi_can", "upright_parallel");
        let cam = Camera::from_spec(&s.cameras[s.video_camera])
            .for_sensors(crate::scene::Sensors::Ideal)
            .scaled(320, 240);
        let mut matte = s.lighting.clone();
        matte.gloss = crate::scene::Gloss::NONE;
        matte.shadows = false;
        let glossy = crate::scene::Lighting {
            gloss: s.lighting.gloss,
            ..matte.clone()
        };
        let a = RenderScene::from_rig(&rig, &matte).render(&cam, true).rgb.unwrap();
        let b = RenderScene::from_rig(&rig, &glossy).render(&cam, true).rgb.unwrap();
        assert!(a.iter().zip(&b).all(|(x, y)| y >= x));
        let brighter = a.chunks(3).zip(b.chunks(3)).filter(|(x, y)| x != y).count();
        assert!(brighter > 100, "{brighter} pixels have a highlight");
    }

    #[test]
    fn a_distorted_camera_sees_what_its_ideal_rays_see() {
        // Pixel (u, v) of the distorted render shows what the pinhole render
        // shows at the ideal pixel of the same ray.
        let (s, rig) = placed("kuka", "handball", "flat_perpendicular");
        let real = Camera::from_spec(&s.cameras[0]).scaled(320, 240);
        let ideal = real.clone().for_sensors(crate::scene::Sensors::Ideal);
        let rs = RenderScene::from_rig(&rig, &s.lighting.for_sensors(crate::scene::Sensors::Ideal));
        let d = rs.render(&real, false);
        let p = rs.render(&ideal, false);
        let (mut same, mut n) = (0, 0);
        for v in 0..240 {
            for u in 0..320 {
                let (ui, vi) = real.ideal_pixel(u as f32, v as f32);
                let (ui, vi) = (ui.round(), vi.round());
                if ui < 0.0 || vi < 0.0 || ui > 319.0 || vi > 239.0 {
                    continue;
                }
                n += 1;
                same += usize::from(d.instance[v * 320 + u] == p.instance[vi as usize * 320 + ui as usize]);
            }
        }
        assert!(n > 320 * 200, "{n}");
        assert!(same as f64 > 0.99 * n as f64, "{same} of {n} pixels agree");
        // The distortion is not negligible: the images differ.
        assert!(d.instance != p.instance);
    }

    #[test]
    fn bare_table_depth_is_the_analytic_plane_depth() {
        for scene in ["katana", "kuka"] {
            let s = Scene::load(scene_path(scene)).unwrap();
            let rig = Rig::new(&s).unwrap();
            let mut rs = RenderScene::from_rig(&rig, &s.lighting);
            rs.retain(|r| r == Role::Table);
            let cam = Camera::from_spec(&s.cameras[s.depth_camera]);
            let out = rs.render(&cam, false);
            let (w, h) = (out.width as usize, out.height as usize);
            let eye = cam.eye();
            let rot = cam.camera_to_world.rotation;
            let mut checked = 0;
            let mut max_err = 0.0f64;
            for v in 0..h {
                for u in 0..w {
                    // Analytic: ray o + t d meets z = 0 at t = -o_z/d_z; depth = t·(d·f), in f64.
                    let dc = cam.pixel_dir_camera(u as f32, v as f32);
                    let d = rot * dc;
                    let (dx, dy, dz) = (d.x as f64, d.y as f64, d.z as f64);
                    let n = (dx * dx + dy * dy + dz * dz).sqrt();
                    let t = -(eye.z as f64) / (dz / n);
                    let hx = eye.x as f64 + t * dx / n;
                    let hy = eye.y as f64 + t * dy / n;
                    let on_table = (hx - s.table.centre[0] as f64).abs() < s.table.size[0] as f64 / 2.0 - 1e-3
                        && (hy - s.table.centre[1] as f64).abs() < s.table.size[1] as f64 / 2.0 - 1e-3;
                    let got = out.depth[v * w + u];
                    if dz < 0.0 && on_table {
                        let z = t / n; // depth along the optical axis: dc has z = 1
                        max_err = max_err.max((got as f64 - z).abs());
                        checked += 1;
                        assert_eq!(out.instance[v * w + u], 1);
                    }
                }
            }
            assert!(checked > w * h / 2, "{scene}: only {checked} table pixels");
            assert!(max_err <= 1e-6, "{scene}: max depth error {max_err} m");
        }
    }

    #[test]
    fn object_and_arm_appear_and_occlude() {
        let s = Scene::load(scene_path("kuka")).unwrap();
        let mut rig = Rig::new(&s).unwrap();
        let o = s.object("handball").unwrap();
        rig.place_object(
            &s,
            o,
            s.pose("flat_perpendicular").unwrap(),
            0.0,
            crate::physics::Jittered::draw(&s, o, 0),
        );
        let cam = Camera::from_spec(&s.cameras[0]).scaled(160, 120);
        let out = RenderScene::from_rig(&rig, &s.lighting).render(&cam, true);
        let count = |id: u8| out.instance.iter().filter(|&&i| i == id).count();
        assert!(count(4) > 50, "ball pixels {}", count(4));
        assert!(count(3) > 50, "arm pixels {}", count(3));
        assert!(count(2) > 10, "rail pixels {}", count(2));
        // The ball's centre pixel is nearer than the table would be there.
        let (u, v, z) = cam
            .project(Vector::new(s.object_start[0], s.object_start[1], 0.08))
            .unwrap();
        let i = v.round() as usize * 160 + u.round() as usize;
        assert_eq!(out.instance[i], 4);
        assert!(out.depth[i] < z);
    }

    #[test]
    fn arm_occludes_the_table() {
        // Seen from the stereo camera above the start position, every arm pixel
        // over the table is nearer than the table plane along its ray.
        let s = Scene::load(scene_path("katana")).unwrap();
        let rig = Rig::new(&s).unwrap();
        let cam = Camera::from_spec(&s.cameras[s.depth_camera]).scaled(160, 120);
        let out = RenderScene::from_rig(&rig, &s.lighting).render(&cam, false);
        let rot = cam.camera_to_world.rotation;
        let eye = cam.eye();
        let mut occluding = 0;
        for (i, &id) in out.instance.iter().enumerate() {
            if id != 3 {
                continue;
            }
            let d = rot * cam.pixel_dir_camera((i % 160) as f32, (i / 160) as f32);
            if d.z < 0.0 {
                let plane_depth = -eye.z / d.z; // d has optical-axis component 1
                let hit = eye + d * plane_depth;
                if s.table.contains_xy(hit.x, hit.y) {
                    assert!(out.depth[i] < plane_depth, "arm pixel {i} behind the table");
                    occluding += 1;
                }
            }
        }
        assert!(occluding > 100, "{occluding} arm pixels in front of the table");
    }

    #[test]
    fn rendering_does_not_depend_on_thread_count() {
        let s = Scene::load(scene_path("katana")).unwrap();
        let mut rig = Rig::new(&s).unwrap();
        let o = s.object("sprite_can").unwrap();
        rig.place_object(
            &s,
            o,
            s.pose("upright_parallel").unwrap(),
            0.0,
            crate::physics::Jittered::draw(&s, o, 4),
        );
        let rs = RenderScene::from_rig(&rig, &s.lighting);
        let cam = Camera::from_spec(&s.cameras[s.video_camera]).scaled(120, 90);
        let a = rs.render(&cam, true);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let b = pool.install(|| rs.render(&cam, true));
        assert_eq!(a.rgb, b.rgb);
        assert_eq!(a.instance, b.instance);
        assert_eq!(
            a.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
            b.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
        );
    }

    #[test]
    fn analytic_cylinder_matches_a_ray_march() {
        use rand::{Rng, SeedableRng};
        let (hh, r) = (0.07f32, 0.03f32);
        let inside = |p: Vector| p.x * p.x + p.z * p.z <= r * r && p.y.abs() <= hh;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (mut hits, mut grazing) = (0, 0);
        for _ in 0..500 {
            let o = Vector::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
            );
            if inside(o) {
                continue;
            }
            let target = Vector::new(
                rng.random_range(-0.04..0.04),
                rng.random_range(-0.08..0.08),
                rng.random_range(-0.04..0.04),
            );
            let ray = Ray::new(o, (target - o).normalize());
            // Oracle: march in 20 µm steps; count inside samples.
            let step = 2e-5f32;
            let (mut first, mut count) = (None, 0);
            for k in 0..40_000 {
                if inside(o + ray.dir * (k as f32 * step)) {
                    first.get_or_insert(k as f32 * step);
                    count += 1;
                }
            }
            match (ray_cylinder(&ray, hh, r, f32::MAX), first) {
                (Some((t, n)), Some(f)) => {
                    hits += 1;
                    assert!((t - f).abs() < 5e-5, "{t} vs march {f}");
                    assert!((n.length() - 1.0).abs() < 1e-4);
                }
                (None, None) => {}
                // A tangent ray touches for a few samples at most.
                _ if count <= 5 => grazing += 1,
                (a, f) => panic!("analytic {a:?} vs march {f:?} ({count} inside samples) for {ray:?}"),
            }
        }
        assert!(hits > 100 && grazing < 10, "{hits} hits, {grazing} grazing");
    }

    #[test]
    fn a_rolled_can_looks_different() {
        // Same place, rotated 40 degrees about its own axis: the object's pixels
        // keep their mask but many change colour (the texture is on the surface).
        let s = Scene::load(scene_path("katana")).unwrap();
        let cam = Camera::from_spec(&s.cameras[s.depth_camera]).scaled(320, 240);
        let o = s.object("pepsi_can").unwrap();
        let render = |angle: f32| {
            let mut rig = Rig::new(&s).unwrap();
            rig.place_object(
                &s,
                o,
                s.pose("flat_perpendicular").unwrap(),
                std::f32::consts::FRAC_PI_2,
                crate::physics::Jittered::draw(&s, o, 0),
            );
            let h = rig.object.as_ref().unwrap().body;
            let rb = rig.world.bodies.get_mut(h).unwrap();
            let p = *rb.position();
            let axis = p.rotation * Vector::Z;
            rb.set_position(
                Pose::from_parts(p.translation, Rotation::from_axis_angle(axis, angle) * p.rotation),
                false,
            );
            rig.world
                .bodies
                .propagate_modified_body_positions_to_colliders(&mut rig.world.colliders);
            RenderScene::from_rig(&rig, &s.lighting).render(&cam, true)
        };
        let (a, b) = (render(0.0), render(40f32.to_radians()));
        let (ca, cb) = (a.rgb.as_ref().unwrap(), b.rgb.as_ref().unwrap());
        let (mut both, mut changed) = (0, 0);
        for i in 0..a.instance.len() {
            if a.instance[i] == 4 && b.instance[i] == 4 {
                both += 1;
                let d: i32 = (0..3)
                    .map(|c| (ca[3 * i + c] as i32 - cb[3 * i + c] as i32).abs())
                    .sum();
                if d > 60 {
                    changed += 1;
                }
            }
        }
        assert!(both > 300, "{both}");
        assert!(changed * 5 > both, "only {changed} of {both} object pixels changed");
    }

    #[test]
    fn the_inline_cuboid_cast_is_parrys_bit_for_bit() {
        use parry3d::query::RayCast;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut next = move || rng.random_range(-1.0f32..1.0);
        let mut hits = 0;
        for k in 0..200_000 {
            let half = Vector::new(0.05 + next().abs(), 0.05 + next().abs(), 0.05 + next().abs());
            let origin = Vector::new(next(), next(), next()) * 3.0;
            // Rays at the box, past it, along axes (zero components) and
            // grazing its faces; from inside too.
            let mut dir = match k % 4 {
                0 => Vector::new(next(), next(), next()),
                1 => Vector::new(next(), 0.0, next()),
                2 => Vector::new(0.0, 0.0, next()),
                _ => Vector::new(half.x * next().signum(), half.y, half.z * next().signum()) - origin,
            };
            if dir == Vector::ZERO {
                dir = Vector::X;
            }
            let ray = Ray::new(origin, dir);
            let max_t = if k % 3 == 0 { f32::MAX } else { 2.0 * next().abs() };
            let theirs = parry3d::shape::Cuboid::new(half).cast_local_ray(&ray, max_t, true);
            let ours = ray_cuboid_solid(&ray, half, max_t);
            assert_eq!(
                ours.map(f32::to_bits),
                theirs.map(f32::to_bits),
                "ray {ray:?} box {half:?} max {max_t}"
            );
            hits += usize::from(ours.is_some());
        }
        assert!(hits > 20_000, "{hits} hits");
    }

    #[test]
    fn the_inline_floor_is_floor_bit_for_bit() {
        let mut xs = vec![
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            0.999_999_94,
            -0.999_999_94,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            -8_388_609.0,
            3.0e9,
            -3.0e9,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        // Every exponent, with a spread of mantissas, both signs.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for _ in 0..200_000 {
            let x = f32::from_bits(rng.random::<u32>());
            if x.is_finite() {
                xs.push(x);
            }
        }
        for x in xs {
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "floor({x:e})");
        }
        assert!(floor(f32::NAN).is_nan());
    }

    #[test]
    fn textures_follow_the_surface() {
        let t = Texture {
            pattern: Pattern::Stripes,
            primary: [255, 0, 0],
            secondary: [0, 0, 255],
            count: 4,
        };
        assert_eq!(texture(&t, 0.1, 0.5), [1.0, 0.0, 0.0]);
        assert_eq!(texture(&t, 0.3, 0.5), [0.0, 0.0, 1.0]);
        let ball = parry3d::shape::Ball::new(0.1);
        let (u1, _) = surface_uv(TypedShape::Ball(&ball), Vector::new(0.1, 0.0, 0.0));
        let (u2, _) = surface_uv(TypedShape::Ball(&ball), Vector::new(0.0, 0.0, 0.1));
        assert!((u1 - u2).abs() > 0.2);
    }
}
