//! What the CLI calls: render the scene before a push, or run a whole trial
//! with its video, each returning sensor output and ground truth as separate
//! values (perception takes only [`TrialSensors`] / [`PrePush::frames`]).

use crate::camera::Camera;
use crate::error::Result;
use crate::physics::Rig;
use crate::render::{RenderBuffers, RenderScene};
use crate::scene::{Lighting, Scene, SensorModel, Sensors};
use crate::sensor::{sensor_frames, DepthInputs, Frames};
use crate::trial::{build_rig, prepare, simulate, GroundTruth, TrialRequest};

/// Per-pixel instance ids of one rendered image (ground truth): 0 nothing,
/// 1 table, 2 rail, 3 arm, 4 object.
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceMask {
    /// Camera name.
    pub camera: String,
    /// Time (s).
    pub t: f32,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Row-major ids.
    pub data: Vec<u8>,
}

impl InstanceMask {
    fn from_buffers(camera: &Camera, t: f32, b: &RenderBuffers) -> Self {
        InstanceMask {
            camera: camera.name.clone(),
            t,
            width: b.width,
            height: b.height,
            data: b.instance.clone(),
        }
    }

    /// Number of pixels showing the object.
    pub fn object_pixels(&self) -> usize {
        self.data
            .iter()
            .filter(|&&i| i == crate::physics::instance_id(crate::physics::Role::Object(0)))
            .count()
    }
}

/// Pre-push capture: sensor frames of the depth camera (and of the video
/// camera if it is another one), plus ground truth.
#[derive(Clone, Debug)]
pub struct PrePush {
    /// Sensor output, depth camera first.
    pub frames: Vec<Frames>,
    /// Ground truth (never for perception).
    pub truth: PrePushTruth,
}

/// Ground truth of a pre-push capture.
#[derive(Clone, Debug)]
pub struct PrePushTruth {
    /// Object name.
    pub object: String,
    /// Pose name.
    pub pose: String,
    /// Object position after settling (world, m).
    pub position: [f32; 3],
    /// Object orientation `[x, y, z, w]` after settling.
    pub orientation: [f32; 4],
    /// The seeded perturbation.
    pub jitter: crate::physics::Jittered,
    /// Instance masks, one per frame, same order.
    pub masks: Vec<InstanceMask>,
}

/// Options of a trial capture.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureOptions {
    /// Record video frames (at the scene's `timing.video_fps`) with the video camera.
    pub video: bool,
    /// Video resolution; `None` = the camera's own.
    pub video_size: Option<(u32, u32)>,
    /// Render the depth camera before and after the push.
    pub depth_before_after: bool,
    /// Render the empty scene (arm at the push start, no object) with the
    /// still cameras: the pre-learned background image of the thesis's
    /// tracker (Sec. 6.2.2.1 uses background subtraction).
    pub background: bool,
}

impl Default for CaptureOptions {
    fn default() -> Self {
        CaptureOptions {
            video: true,
            video_size: None,
            depth_before_after: true,
            background: true,
        }
    }
}

/// Sensor output of a trial — what perception may use.
#[derive(Clone, Debug, Default)]
pub struct TrialSensors {
    /// The empty scene (no object, arm at the push start) from the still
    /// cameras, if requested.
    pub background: Vec<Frames>,
    /// Depth camera (and video camera if different) before the push.
    pub before: Vec<Frames>,
    /// The same after the object came to rest (or the trial stopped).
    pub after: Vec<Frames>,
    /// Video frames from the push start to the end of the trial; RGB, plus depth
    /// when the video camera measures depth (Kinect).
    pub video: Vec<Frames>,
}

/// Ground truth of a trial with its instance masks.
#[derive(Clone, Debug)]
pub struct TrialTruth {
    /// Per-step object pose, contact interval, outcome.
    pub ground: GroundTruth,
    /// Masks of the `before` frames.
    pub before_masks: Vec<InstanceMask>,
    /// Masks of the `after` frames.
    pub after_masks: Vec<InstanceMask>,
    /// Masks of the video frames.
    pub video_masks: Vec<InstanceMask>,
}

/// A captured trial: sensors and ground truth kept apart.
#[derive(Clone, Debug)]
pub struct Trial {
    /// Sensor output.
    pub sensors: TrialSensors,
    /// Ground truth.
    pub truth: TrialTruth,
}

fn still_cameras(scene: &Scene) -> Vec<Camera> {
    let cam = |i: usize| Camera::from_spec(&scene.cameras[i]).for_sensors(scene.sensors);
    let mut v = vec![cam(scene.depth_camera)];
    if scene.video_camera != scene.depth_camera {
        v.push(cam(scene.video_camera));
    }
    v
}

/// The lighting the scene's frames are rendered with (its sensors applied).
fn trial_lighting(scene: &Scene) -> Lighting {
    scene.lighting.for_sensors(scene.sensors)
}

/// Frame-number space of the noise streams (before, after, video).
const BEFORE: u64 = 1 << 40;
const AFTER: u64 = 2 << 40;
const BACKGROUND: u64 = 3 << 40;

/// Renders the still cameras on the empty table with the arm at the push
/// start (no object): the background image a real rig records once.
///
/// With realistic sensors the background is lit by `[lighting.background]`
/// (it was recorded earlier than the trial, under another light).
pub fn render_background(scene: &Scene, req: &TrialRequest) -> Result<Vec<Frames>> {
    background_with(scene, req, LayerCache::shared())
}

fn background_with(scene: &Scene, req: &TrialRequest, cache: &LayerCache) -> Result<Vec<Frames>> {
    // The empty table with the arm at the push start looks the same in every
    // trial of a push: its renders are kept whole, only the noise is new.
    let mut layers = StaticLayers::new(trial_lighting(scene).for_background(), cache).keeping_whole_renders();
    let layers = &mut layers;
    let p = prepare(scene, req)?;
    let (mut rig, _) = build_rig(scene, &p, false)?;
    // The same settle as `render_pre_push`, so the arm is in the state it is
    // in when the object's pre-push images are taken.
    let steps = (scene.timing.settle / scene.physics.dt).round() as usize;
    for _ in 0..steps {
        rig.step();
    }
    let t = steps as f32 * scene.physics.dt;
    Ok(capture_stills(&rig, scene, &still_cameras(scene), t, req.seed, BACKGROUND, layers).0)
}

/// Renders of the scene's static items (table and rails) per camera and
/// lighting, and their IR albedo, kept for reuse by every image of every
/// trial that sees the same static layer: each image then casts rays only
/// where the arm and the object project ([`RenderScene::render_over`]).
///
/// A layer is found by everything its render reads — the camera (name,
/// intrinsics, pose, sensor, distortion, noise and blur settings), the
/// lighting, whether it has colour, and each static item's role, pose,
/// material and shape — so a layer is only ever reused where rendering it
/// again would give the same bytes, and the trials' images do not depend
/// on what the cache holds. [`run_trial`] and the other captures use
/// [`LayerCache::shared`], one per process; the oldest layers are dropped
/// past its capacity.
///
/// ```
/// use afford_sim::capture::LayerCache;
///
/// // A cache of one's own, for `run_trial_with`, keeping at most 8 layers.
/// let cache = LayerCache::new(8);
/// assert!(cache.is_empty());
/// assert_eq!(format!("{cache:?}"), "LayerCache { capacity: 8, layers: 0, whole_renders: 0 }");
/// ```
pub struct LayerCache {
    capacity: usize,
    layers: std::sync::Mutex<Fifo<RenderBuffers>>,
    albedo: std::sync::Mutex<Fifo<Vec<f32>>>,
    /// Whole renders (every item) of scenes that repeat from trial to trial:
    /// the background.
    whole: std::sync::Mutex<Fifo<RenderBuffers>>,
}

impl std::fmt::Debug for LayerCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LayerCache")
            .field("capacity", &self.capacity)
            .field("layers", &self.len())
            .field("whole_renders", &lock(&self.whole).map.len())
            .finish()
    }
}

/// Entries in insertion order, the oldest dropped past a capacity.
struct Fifo<T> {
    map: std::collections::HashMap<String, std::sync::Arc<T>>,
    order: std::collections::VecDeque<String>,
}

impl<T> Fifo<T> {
    fn new() -> Self {
        Fifo {
            map: Default::default(),
            order: Default::default(),
        }
    }

    fn insert(&mut self, key: String, value: std::sync::Arc<T>, capacity: usize) -> std::sync::Arc<T> {
        // Two trials that made the same layer at once made the same bytes:
        // the first one stored is kept.
        if let Some(v) = self.map.get(&key) {
            return v.clone();
        }
        self.order.push_back(key.clone());
        self.map.insert(key, value.clone());
        while self.order.len() > capacity.max(1) {
            if let Some(old) = self.order.pop_front() {
                self.map.remove(&old);
            }
        }
        value
    }
}

impl LayerCache {
    /// Layers kept by [`LayerCache::shared`]: a campaign's cameras under the
    /// trial and the background lighting with room to spare (a 640×480
    /// colour layer takes about 3.4 MB).
    pub const SHARED_CAPACITY: usize = 32;

    /// An empty cache that keeps at most `capacity` layers (and as many IR
    /// albedo images, and as many whole background renders).
    pub fn new(capacity: usize) -> Self {
        LayerCache {
            capacity,
            layers: std::sync::Mutex::new(Fifo::new()),
            albedo: std::sync::Mutex::new(Fifo::new()),
            whole: std::sync::Mutex::new(Fifo::new()),
        }
    }

    /// The process's cache, used by [`run_trial`], [`render_pre_push`] and
    /// [`render_background`].
    pub fn shared() -> &'static LayerCache {
        static SHARED: std::sync::OnceLock<LayerCache> = std::sync::OnceLock::new();
        SHARED.get_or_init(|| LayerCache::new(LayerCache::SHARED_CAPACITY))
    }

    /// The number of layers held.
    pub fn len(&self) -> usize {
        lock(&self.layers).map.len()
    }

    /// Whether no layer is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn get_or_make<T>(
        fifo: &std::sync::Mutex<Fifo<T>>,
        capacity: usize,
        key: String,
        make: impl FnOnce() -> T,
    ) -> std::sync::Arc<T> {
        if let Some(v) = lock(fifo).map.get(&key) {
            return v.clone();
        }
        // Made outside the lock, so that trials running side by side do not
        // wait for each other's layers.
        let v = std::sync::Arc::new(make());
        lock(fifo).insert(key, v, capacity)
    }
}

/// The lock's data, also after a panic elsewhere (entries are only ever
/// inserted whole).
fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Everything the render of the static items of `rs` reads about them:
/// role, pose, material and shape. `None` if a static item has a shape
/// whose parameters are not listed here (its layer is then made per
/// [`StaticLayers`], not shared).
fn static_fingerprint(rs: &RenderScene) -> Option<String> {
    fingerprint(rs.items.iter().filter(|i| i.role.is_static()))
}

/// [`static_fingerprint`] of the moving items (the arm and the object),
/// with their velocities and centres of mass too (what motion blur reads).
fn moving_fingerprint(rs: &RenderScene) -> Option<String> {
    use std::fmt::Write;
    let mut s = fingerprint(rs.items.iter().filter(|i| !i.role.is_static()))?;
    for it in rs.items.iter().filter(|i| !i.role.is_static()) {
        let _ = write!(s, "{:?} {:?} {:?};", it.linvel, it.angvel, it.com);
    }
    Some(s)
}

fn fingerprint<'a>(items: impl Iterator<Item = &'a crate::render::RenderItem>) -> Option<String> {
    use rapier3d::prelude::TypedShape;
    use std::fmt::Write;
    let mut s = String::new();
    for it in items {
        let shape = match it.shape.as_typed_shape() {
            TypedShape::Cuboid(c) => format!("cuboid {:?}", c.half_extents),
            TypedShape::Cylinder(c) => format!("cylinder {:?} {:?}", c.half_height, c.radius),
            TypedShape::Ball(b) => format!("ball {:?}", b.radius),
            _ => return None,
        };
        let _ = write!(s, "{:?} {:?} {:?} {shape};", it.role, it.pose, it.material);
    }
    Some(s)
}

/// The entry `key` of the shared cache (with its capacity) if there is one,
/// else of the capture's own map; made by `make` on first use.
fn fetch<T>(
    shared: Option<(&std::sync::Mutex<Fifo<T>>, usize)>,
    own: &mut std::collections::HashMap<String, std::sync::Arc<T>>,
    key: String,
    make: impl FnOnce() -> T,
) -> std::sync::Arc<T> {
    match shared {
        Some((fifo, capacity)) => LayerCache::get_or_make(fifo, capacity, key, make),
        None => own.entry(key).or_insert_with(|| std::sync::Arc::new(make())).clone(),
    }
}

/// The static layers of one capture: its lighting, and where its layers
/// are kept (a [`LayerCache`], or its own map where a layer cannot be
/// shared).
pub(crate) struct StaticLayers<'c> {
    lighting: Lighting,
    cache: &'c LayerCache,
    own: std::collections::HashMap<String, std::sync::Arc<RenderBuffers>>,
    own_albedo: std::collections::HashMap<String, std::sync::Arc<Vec<f32>>>,
    /// Whether whole renders are kept in the cache too (for scenes that
    /// repeat from trial to trial).
    whole: bool,
}

impl<'c> StaticLayers<'c> {
    /// Every render is lit by `lighting`; layers are kept in `cache`.
    pub(crate) fn new(lighting: Lighting, cache: &'c LayerCache) -> Self {
        StaticLayers {
            lighting,
            cache,
            own: Default::default(),
            own_albedo: Default::default(),
            whole: false,
        }
    }

    /// Also keeps whole renders ([`Self::render`]) in the cache, under the
    /// key of the layer and of every moving item's pose, velocity, centre
    /// of mass, material and shape: a scene that comes back exactly, as the
    /// background does in every trial of a push, is rendered once.
    pub(crate) fn keeping_whole_renders(mut self) -> Self {
        self.whole = true;
        self
    }

    /// The key of the whole render of `cam` (from [`Self::key`] and the
    /// moving items), if whole renders are kept and it can be shared.
    fn whole_key(&self, rig: &Rig, cam: &Camera, colour: bool) -> Option<String> {
        if !self.whole {
            return None;
        }
        let (key, shared) = self.key(rig, cam, colour);
        let moving = moving_fingerprint(&RenderScene::from_rig(rig, &self.lighting))?;
        shared.then(|| format!("{key}|whole {moving}"))
    }

    /// The render of `cam` over the static layer of the scene.
    pub(crate) fn render(&mut self, rig: &Rig, cam: &Camera, colour: bool) -> RenderBuffers {
        match self.whole_key(rig, cam, colour) {
            Some(key) => {
                let cache = self.cache;
                let make = || {
                    let rs = self.moving(rig);
                    self.render_scene(rig, &rs, cam, colour)
                };
                let b = LayerCache::get_or_make(&cache.whole, cache.capacity, key, make);
                (*b).clone()
            }
            None => {
                let rs = self.moving(rig);
                self.render_scene(rig, &rs, cam, colour)
            }
        }
    }

    /// The moving items (arm and object) of the rig, with the static ones
    /// as shadow casters.
    fn moving(&self, rig: &Rig) -> RenderScene {
        let mut rs = RenderScene::from_rig(rig, &self.lighting);
        if rs.shadows {
            rs.occluders = rs.items.iter().filter(|i| i.role.is_static()).cloned().collect();
        }
        rs.retain(|r| !r.is_static());
        rs
    }

    /// The key of `cam`'s layer (with colour if `colour`) and whether it
    /// may be shared.
    fn key(&self, rig: &Rig, cam: &Camera, colour: bool) -> (String, bool) {
        let rs = RenderScene::from_rig(rig, &self.lighting);
        let items = static_fingerprint(&rs);
        let shared = items.is_some();
        let key = format!("{cam:?}|{:?}|{colour}|{}", self.lighting, items.unwrap_or_default());
        (key, shared)
    }

    /// The static layer of `cam`, made on first use.
    fn layer(&mut self, rig: &Rig, cam: &Camera, colour: bool) -> std::sync::Arc<RenderBuffers> {
        let (key, shared) = self.key(rig, cam, colour);
        self.layer_at(rig, cam, colour, key, shared)
    }

    /// [`Self::layer`] under its key (from [`Self::key`]).
    fn layer_at(
        &mut self,
        rig: &Rig,
        cam: &Camera,
        colour: bool,
        key: String,
        shared: bool,
    ) -> std::sync::Arc<RenderBuffers> {
        let lighting = &self.lighting;
        let make = || {
            let mut rs = RenderScene::from_rig(rig, lighting);
            rs.retain(|r| r.is_static());
            rs.render(cam, colour)
        };
        let shared = shared.then_some((&self.cache.layers, self.cache.capacity));
        fetch(shared, &mut self.own, key, make)
    }

    /// The IR albedo ([`crate::kinect::ir_albedo`]) of `b`, a colour render
    /// of `cam` over its static layer: the layer's pixels that show through
    /// take the layer's albedo, made once
    /// ([`crate::kinect::ir_albedo_over`]; the same values).
    pub(crate) fn ir_albedo(&mut self, rig: &Rig, lighting: &Lighting, cam: &Camera, b: &RenderBuffers) -> Vec<f32> {
        let full = RenderScene::from_rig(rig, lighting);
        let (key, shared) = self.key(rig, cam, true);
        let base = self.layer_at(rig, cam, true, key.clone(), shared);
        let key = format!("{key}|albedo {lighting:?}");
        let make = || {
            let mut rs = RenderScene::from_rig(rig, lighting);
            rs.retain(|r| r.is_static());
            crate::kinect::ir_albedo(&rs, cam, &base)
        };
        let shared = shared.then_some((&self.cache.albedo, self.cache.capacity));
        let base_albedo = fetch(shared, &mut self.own_albedo, key, make);
        crate::kinect::ir_albedo_over(&full, cam, b, &base, &base_albedo)
    }

    fn render_scene(&mut self, rig: &Rig, moving: &RenderScene, cam: &Camera, colour: bool) -> RenderBuffers {
        let base = self.layer(rig, cam, colour);
        moving.render_frame_over(cam, colour, &base)
    }

    /// A video frame: [`Self::render`], averaged over the camera's motion
    /// blur exposure when it has one (depth and instance ids stay those of
    /// the frame instant).
    pub(crate) fn render_video(&mut self, rig: &Rig, cam: &Camera) -> RenderBuffers {
        let moving = self.moving(rig);
        let mut out = self.render_scene(rig, &moving, cam, true);
        let Some(mb) = cam.motion_blur.filter(|m| m.samples > 1 && m.exposure_s > 0.0) else {
            return out;
        };
        let Some(rgb) = out.rgb.as_mut() else {
            return out;
        };
        let mut acc: Vec<u32> = rgb.iter().map(|&c| u32::from(c)).collect();
        for k in 1..mb.samples {
            let dt = -mb.exposure_s * k as f32 / (mb.samples - 1) as f32;
            let sub = self.render_scene(rig, &moving.moved(dt), cam, true);
            if let Some(c) = sub.rgb.as_ref() {
                for (a, &c) in acc.iter_mut().zip(c) {
                    *a += u32::from(c);
                }
            }
        }
        let n = mb.samples;
        for (o, a) in rgb.iter_mut().zip(acc) {
            *o = ((a + n / 2) / n) as u8;
        }
        out
    }
}

fn capture_stills(
    rig: &Rig,
    scene: &Scene,
    cams: &[Camera],
    t: f32,
    seed: u64,
    base: u64,
    layers: &mut StaticLayers<'_>,
) -> (Vec<Frames>, Vec<InstanceMask>) {
    let mut frames = Vec::new();
    let mut masks = Vec::new();
    for (i, cam) in cams.iter().enumerate() {
        let b = layers.render(rig, cam, true);
        // Block matching needs the partner's image; the ideal model only its depth.
        let partner = cam
            .stereo_partner()
            .map(|p| layers.render(rig, &p, scene.sensors == Sensors::Realistic));
        let albedo = ir_albedo_for(rig, scene, cam, &b, layers);
        let inputs = DepthInputs {
            sensors: scene.sensors,
            partner: partner.as_ref(),
            ir_albedo: albedo.as_deref(),
        };
        frames.push(sensor_frames(cam, &b, &inputs, t, seed, base + i as u64));
        masks.push(InstanceMask::from_buffers(cam, t, &b));
    }
    (frames, masks)
}

/// The IR albedo of what `cam` sees in `b` (a colour render over the
/// static layer of `layers`), for a realistic Kinect; `None` otherwise.
fn ir_albedo_for(
    rig: &Rig,
    scene: &Scene,
    cam: &Camera,
    b: &RenderBuffers,
    layers: &mut StaticLayers<'_>,
) -> Option<Vec<f32>> {
    (scene.sensors == Sensors::Realistic && matches!(cam.sensor, SensorModel::Rgbd { .. }))
        .then(|| layers.ir_albedo(rig, &scene.lighting, cam, b))
}

/// Places the object, lets it settle with the arm at the push start, and
/// renders the depth camera (and the video camera): thesis Sec. 6.2, "when
/// objects were placed in the scene, images were taken ... prior to interaction".
pub fn render_pre_push(scene: &Scene, req: &TrialRequest) -> Result<PrePush> {
    let p = prepare(scene, req)?;
    let (mut rig, _) = build_rig(scene, &p, true)?;
    let steps = (scene.timing.settle / scene.physics.dt).round() as usize;
    for _ in 0..steps {
        rig.step();
    }
    let t = steps as f32 * scene.physics.dt;
    let (frames, masks) = capture_stills(
        &rig,
        scene,
        &still_cameras(scene),
        t,
        req.seed,
        BEFORE,
        &mut StaticLayers::new(trial_lighting(scene), LayerCache::shared()),
    );
    let pose = rig.object_pose().unwrap_or(rapier3d::prelude::Pose::IDENTITY);
    let q = pose.rotation;
    Ok(PrePush {
        frames,
        truth: PrePushTruth {
            object: req.object.clone(),
            pose: p.pose_name,
            position: pose.translation.to_array(),
            orientation: [q.x, q.y, q.z, q.w],
            jitter: p.jitter,
            masks,
        },
    })
}

/// Runs one push trial: settle, depth before, push with video, wait for rest,
/// depth after. The trial's [`crate::trial::Outcome`] says whether the object
/// was touched and stayed on the table.
pub fn run_trial(scene: &Scene, req: &TrialRequest, opts: &CaptureOptions) -> Result<Trial> {
    run_trial_with(scene, req, opts, LayerCache::shared())
}

/// [`run_trial`], keeping its static layers in `cache` (the images are the
/// same whatever the cache holds).
pub fn run_trial_with(scene: &Scene, req: &TrialRequest, opts: &CaptureOptions, cache: &LayerCache) -> Result<Trial> {
    let stills = still_cameras(scene);
    let mut video_cam = Camera::from_spec(&scene.cameras[scene.video_camera]).for_sensors(scene.sensors);
    if let Some((w, h)) = opts.video_size {
        video_cam = video_cam.scaled(w.max(1), h.max(1));
    }
    let video_has_depth = !matches!(video_cam.sensor, SensorModel::Colour | SensorModel::Stereo { .. });
    let mut layers = StaticLayers::new(trial_lighting(scene), cache);
    let background = if opts.background {
        background_with(scene, req, cache)?
    } else {
        Vec::new()
    };
    let mut before = (Vec::new(), Vec::new());
    let mut video = Vec::new();
    let mut video_masks = Vec::new();
    let mut video_layers = StaticLayers::new(trial_lighting(scene), cache);
    let (ground, rig) = simulate(
        scene,
        req,
        true,
        |rig, t| {
            if opts.depth_before_after {
                before = capture_stills(rig, scene, &stills, t, req.seed, BEFORE, &mut layers);
            }
        },
        |rig, t, index| {
            if !opts.video {
                return;
            }
            // The table and rails do not move: rendered once, and every frame
            // only the arm and the object over them.
            let b = video_layers.render_video(rig, &video_cam);
            let albedo = if video_has_depth {
                ir_albedo_for(rig, scene, &video_cam, &b, &mut video_layers)
            } else {
                None
            };
            let inputs = DepthInputs {
                sensors: scene.sensors,
                partner: None,
                ir_albedo: albedo.as_deref(),
            };
            let mut f = sensor_frames(&video_cam, &b, &inputs, t, req.seed, index as u64);
            if !video_has_depth {
                f.depth = None;
            }
            video.push(f);
            video_masks.push(InstanceMask::from_buffers(&video_cam, t, &b));
        },
    )?;
    let after = if opts.depth_before_after {
        let t = ground.last().map_or(0.0, |s| s.t);
        capture_stills(&rig, scene, &stills, t, req.seed, AFTER, &mut layers)
    } else {
        (Vec::new(), Vec::new())
    };
    Ok(Trial {
        sensors: TrialSensors {
            background,
            before: before.0,
            after: after.0,
            video,
        },
        truth: TrialTruth {
            ground,
            before_masks: before.1,
            after_masks: after.1,
            video_masks,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::scene_path;
    use crate::trial::Outcome;

    #[test]
    fn background_shows_the_arm_where_the_pre_push_frames_do() {
        for (scene, object) in [("katana", "pepsi_can"), ("kuka", "handball")] {
            let s = Scene::load(scene_path(scene)).unwrap();
            let req = TrialRequest {
                object: object.into(),
                pose: None,
                push: None,
                seed: 3,
            };
            let pre = render_pre_push(&s, &req).unwrap();
            let bg = render_background(&s, &req).unwrap();
            let (mask, a, b) = (&pre.truth.masks[0], &pre.frames[0], &bg[0]);
            let (da, db) = (a.depth.as_ref().unwrap(), b.depth.as_ref().unwrap());
            // Arm pixels (id 3) of the pre-push depth frame: the background
            // sees the arm at the same depth.
            let mut diffs: Vec<f32> = mask
                .data
                .iter()
                .enumerate()
                .filter(|(i, &id)| id == 3 && da.data[*i] > 0.0 && db.data[*i] > 0.0)
                .map(|(i, _)| (da.data[i] - db.data[i]).abs())
                .collect();
            assert!(diffs.len() > 50, "{scene}: the arm is visible ({} pixels)", diffs.len());
            diffs.sort_by(f32::total_cmp);
            let median = diffs[diffs.len() / 2];
            assert!(median < 0.01, "{scene}: median arm depth difference {median} m");
        }
    }

    #[test]
    fn pre_push_frames_show_the_object() {
        let s = Scene::load(scene_path("katana")).unwrap();
        let req = TrialRequest {
            object: "pepsi_can".into(),
            pose: None,
            push: None,
            seed: 5,
        };
        let pre = render_pre_push(&s, &req).unwrap();
        assert_eq!(pre.frames.len(), 2);
        let bb = &pre.frames[0];
        assert_eq!(bb.camera.name, "bumblebee");
        assert!(bb.intensity.is_some() && bb.colour.is_none() && bb.depth.is_some());
        let flea = &pre.frames[1];
        assert!(flea.colour.is_some() && flea.depth.is_none());
        for m in &pre.truth.masks {
            assert!(m.object_pixels() > 200, "{}: {}", m.camera, m.object_pixels());
        }
    }

    #[test]
    fn trial_video_has_a_frame_per_thirtieth_and_masks() {
        // Ideal sensors: the background is the pre-push image minus the object.
        let mut s = Scene::load(scene_path("katana")).unwrap();
        s.sensors = crate::scene::Sensors::Ideal;
        let req = TrialRequest {
            object: "pepsi_can".into(),
            pose: Some("flat_perpendicular".into()),
            push: Some("centre".into()),
            seed: 1,
        };
        let opts = CaptureOptions {
            video: true,
            video_size: Some((160, 120)),
            depth_before_after: true,
            background: true,
        };
        let t = run_trial(&s, &req, &opts).unwrap();
        assert_eq!(t.truth.ground.outcome, Outcome::Completed);
        let n = t.sensors.video.len();
        let dur = t.truth.ground.last().unwrap().t - t.truth.ground.push_start;
        assert!((n as f32 - dur * 30.0).abs() <= 2.0, "{n} frames for {dur} s");
        assert_eq!(t.truth.video_masks.len(), n);
        assert_eq!(t.sensors.before.len(), 2);
        // The background differs from the pre-push image where the object is;
        // the table elsewhere is unchanged (the arm may have settled slightly).
        let (bg, pre) = (
            t.sensors.background[1].colour.as_ref().unwrap(),
            t.sensors.before[1].colour.as_ref().unwrap(),
        );
        let mask = &t.truth.before_masks[1];
        let (mut differ_elsewhere, mut differ_on_object, mut table) = (0, 0, 0);
        for (i, (a, b)) in bg.pixels().zip(pre.pixels()).enumerate() {
            table += usize::from(mask.data[i] == 1);
            if a != b {
                match mask.data[i] {
                    4 => differ_on_object += 1,
                    1 => differ_elsewhere += 1,
                    _ => {}
                }
            }
        }
        assert!(differ_on_object > 1000, "{differ_on_object}");
        assert!(
            differ_elsewhere < table / 50,
            "{differ_elsewhere} of {table} table pixels differ"
        );
        assert_eq!(t.sensors.after.len(), 2);
        // The object is visible in every video frame's mask, and moves in the image.
        assert!(t.truth.video_masks.iter().all(|m| m.object_pixels() > 20));
        let centroid = |m: &InstanceMask| {
            let (mut sx, mut n) = (0usize, 0usize);
            for (i, &id) in m.data.iter().enumerate() {
                if id == 4 {
                    sx += i % m.width as usize;
                    n += 1;
                }
            }
            sx as f32 / n.max(1) as f32
        };
        let moved = (centroid(&t.truth.video_masks[0]) - centroid(&t.truth.video_masks[n - 1])).abs();
        assert!(moved > 5.0, "object moved {moved} px in the video");
    }

    #[test]
    fn realistic_background_is_lit_differently_and_frames_are_noisy() {
        // Under realistic sensors the background (recorded earlier, another
        // light) differs from the pre-push image on most table pixels, and
        // two renders of the same still differ only by their noise.
        let mut s = Scene::load(scene_path("katana")).unwrap();
        s.sensors = crate::scene::Sensors::Realistic;
        let req = TrialRequest {
            object: "pepsi_can".into(),
            pose: None,
            push: None,
            seed: 5,
        };
        let pre = render_pre_push(&s, &req).unwrap();
        let bg = render_background(&s, &req).unwrap();
        let mask = &pre.truth.masks[1];
        let (a, b) = (pre.frames[1].colour.as_ref().unwrap(), bg[1].colour.as_ref().unwrap());
        let (mut table, mut differ, mut sum_a, mut sum_b) = (0usize, 0usize, 0f64, 0f64);
        for (i, (pa, pb)) in a.pixels().zip(b.pixels()).enumerate() {
            if mask.data[i] == 1 {
                table += 1;
                differ += usize::from(pa != pb);
                sum_a += pa.0.iter().map(|&c| c as f64).sum::<f64>();
                sum_b += pb.0.iter().map(|&c| c as f64).sum::<f64>();
            }
        }
        assert!(differ * 10 > table * 9, "{differ} of {table} table pixels differ");
        // The background light is dimmer (intensity 0.94): the table is darker on average.
        assert!(sum_b < sum_a * 0.99, "background {sum_b} vs pre-push {sum_a}");
    }

    #[test]
    fn motion_blur_smears_only_the_colour_of_moving_frames() {
        // Noise off so the two runs differ only by the blur.
        let mut s = Scene::load(scene_path("katana")).unwrap();
        s.sensors = crate::scene::Sensors::Realistic;
        let v = s.video_camera;
        s.cameras[v].noise = None;
        let req = TrialRequest {
            object: "pepsi_can".into(),
            pose: Some("flat_perpendicular".into()),
            push: Some("centre".into()),
            seed: 1,
        };
        let opts = CaptureOptions {
            video: true,
            video_size: Some((80, 60)),
            depth_before_after: false,
            background: false,
        };
        let sharp = run_trial(&s, &req, &opts).unwrap();
        s.cameras[v].motion_blur = Some(crate::scene::MotionBlur {
            exposure_s: 0.03,
            samples: 4,
        });
        let blurred = run_trial(&s, &req, &opts).unwrap();
        assert_eq!(sharp.truth.video_masks, blurred.truth.video_masks);
        let changed = sharp
            .sensors
            .video
            .iter()
            .zip(&blurred.sensors.video)
            .filter(|(a, b)| a.colour != b.colour)
            .count();
        assert!(changed > 5, "{changed} frames blurred");
        // Where neither the arm nor the object is near, nothing changes: the
        // static table of the last frame (everything at rest) is sharp.
        let (a, b) = (
            sharp.sensors.video.last().unwrap().colour.as_ref().unwrap(),
            blurred.sensors.video.last().unwrap().colour.as_ref().unwrap(),
        );
        let m = blurred.truth.video_masks.last().unwrap();
        let table_diff = a
            .pixels()
            .zip(b.pixels())
            .enumerate()
            .filter(|(i, (x, y))| m.data[*i] == 1 && x != y)
            .count();
        assert!(
            table_diff * 20 < m.data.len(),
            "{table_diff} table pixels changed at rest"
        );
    }

    #[test]
    fn ideal_sensors_are_bit_identical_to_the_reference_renders() {
        // FNV-1a hashes of every image and depth byte of an ideal-sensor trial
        // (background, before, after and an 80×60 video). The sensor work
        // checked them against the renderer before the realistic models were
        // added (commit a9bf2a0); the cited-physics merge (e82eb17) moved the
        // objects, so they were made again there, and they now pin the ideal
        // sensors against any later drift. Made again when the renderer's
        // convex hull stopped dropping points (2026-12-24: rail and arm
        // pixels had gone missing where an item's projected box lost a
        // corner).
        let got: Vec<(&str, &str, u64)> = IDEAL_REFERENCE
            .iter()
            .map(|&(scene, object, _)| (scene, object, super::ideal_reference::ideal_trial_hash(scene, object)))
            .collect();
        let want: Vec<(&str, &str, u64)> = IDEAL_REFERENCE.to_vec();
        assert_eq!(
            got,
            want,
            "hashes as 0x{:x?}",
            got.iter().map(|g| g.2).collect::<Vec<_>>()
        );
    }
}

#[cfg(test)]
mod realistic_reference {
    use super::ideal_reference::sensors_hash;
    use super::*;
    use crate::scene::tests::scene_path;

    /// Hashes of a realistic-sensor trial: the stills (background, before,
    /// after: full-resolution stereo or Kinect depth, noisy images) and the
    /// 160×120 video.
    pub(crate) fn realistic_trial_hashes(scene: &str, object: &str) -> [u64; 2] {
        trial_hashes_with(scene, object, 2, LayerCache::shared())
    }

    /// [`realistic_trial_hashes`] of seed `seed`, the layers kept in `cache`.
    fn trial_hashes_with(scene: &str, object: &str, seed: u64, cache: &LayerCache) -> [u64; 2] {
        let mut s = Scene::load(scene_path(scene)).unwrap();
        s.sensors = crate::scene::Sensors::Realistic;
        let req = TrialRequest {
            object: object.into(),
            pose: None,
            push: None,
            seed,
        };
        let opts = CaptureOptions {
            video: true,
            video_size: Some((160, 120)),
            depth_before_after: true,
            background: true,
        };
        let t = run_trial_with(&s, &req, &opts, cache).unwrap();
        let stills: Vec<&Frames> = t
            .sensors
            .background
            .iter()
            .chain(&t.sensors.before)
            .chain(&t.sensors.after)
            .collect();
        let video: Vec<&Frames> = t.sensors.video.iter().collect();
        [sensors_hash(&stills), sensors_hash(&video)]
    }

    /// The realistic sensor models (block matching, the Kinect model, shadow
    /// rays and highlights, lens distortion, image noise) give the same bytes
    /// as the implementation the hashes were taken from (before the models'
    /// speed-ups): any change of their output must be deliberate. The Katana
    /// stills were re-taken when the block matcher got its x-Sobel prefilter
    /// and uniqueness 0.10 (2026-12-23), and all of them when the renderer's
    /// convex hull stopped dropping points (2026-12-24).
    #[test]
    fn realistic_sensors_are_bit_identical_to_the_reference_renders() {
        let got: Vec<(&str, &str, [u64; 2])> = REALISTIC_REFERENCE
            .iter()
            .map(|&(scene, object, _)| (scene, object, realistic_trial_hashes(scene, object)))
            .collect();
        assert_eq!(got, REALISTIC_REFERENCE.to_vec(), "hashes as {got:x?}");
    }

    /// Static layers and whole background renders made by another trial
    /// (another object and seed, the same push) are reused, and the trial's
    /// bytes are those of the reference.
    #[test]
    fn layers_kept_from_another_trial_give_the_same_bytes() {
        for (i, &(scene, object, want)) in REALISTIC_REFERENCE.iter().enumerate() {
            let cache = LayerCache::new(LayerCache::SHARED_CAPACITY);
            let first = if scene == "katana" {
                "tennis_ball_tube"
            } else {
                "biscuit_box"
            };
            trial_hashes_with(scene, first, 7, &cache);
            let made = cache.len();
            let whole = lock(&cache.whole).map.len();
            // Katana: the colour camera, both Bumblebee images, the video,
            // under the trial's and the background's lighting; KUKA: the
            // Kinect's stills and video.
            assert!(made >= 2, "{scene}: {made} layers");
            // The background of every still camera (and the Bumblebee's partner).
            assert!(whole >= 1, "{scene}: {whole} whole renders");
            assert_eq!(trial_hashes_with(scene, object, 2, &cache), want, "reference {i}");
            assert_eq!(cache.len(), made, "{scene}: the second trial made no layer of its own");
            assert_eq!(lock(&cache.whole).map.len(), whole, "{scene}: nor a background render");
        }
    }

    /// A background render is kept only for the arm's exact state: another
    /// push (another arm pose at the push start) renders its own.
    #[test]
    fn whole_renders_are_kept_per_arm_state() {
        let mut s = Scene::load(scene_path("katana")).unwrap();
        s.sensors = crate::scene::Sensors::Realistic;
        let cache = LayerCache::new(LayerCache::SHARED_CAPACITY);
        let req = |push: &str| TrialRequest {
            object: "pepsi_can".into(),
            pose: None,
            push: Some(push.into()),
            seed: 1,
        };
        let a = background_with(&s, &req("centre"), &cache).unwrap();
        let n = lock(&cache.whole).map.len();
        let b = background_with(&s, &req("off_centre_far"), &cache).unwrap();
        assert_eq!(
            lock(&cache.whole).map.len(),
            2 * n,
            "a second arm state, its own renders"
        );
        let fresh = background_with(&s, &req("off_centre_far"), &LayerCache::new(4)).unwrap();
        let bytes = |f: &[Frames]| sensors_hash(&f.iter().collect::<Vec<_>>());
        assert_eq!(bytes(&b), bytes(&fresh));
        assert_ne!(bytes(&a), bytes(&b));
    }
}

#[cfg(test)]
const REALISTIC_REFERENCE: [(&str, &str, [u64; 2]); 2] = [
    ("katana", "pepsi_can", [0x0f15_1c5c_d6a8_a65f, 0x6a63_eb18_bb40_6f67]),
    ("kuka", "coffee_box", [0x47b4_5295_dba6_4195, 0x72e1_fdd4_f7a2_fb66]),
];

#[cfg(test)]
mod layer_cache {
    use super::*;

    #[test]
    fn the_oldest_entries_go_past_the_capacity_and_the_first_stored_stays() {
        let mut f = Fifo::new();
        let a = std::sync::Arc::new(1);
        assert_eq!(*f.insert("a".into(), a, 2), 1);
        // The same key again keeps what was stored first.
        assert_eq!(*f.insert("a".into(), std::sync::Arc::new(9), 2), 1);
        f.insert("b".into(), std::sync::Arc::new(2), 2);
        f.insert("c".into(), std::sync::Arc::new(3), 2);
        assert_eq!(f.map.len(), 2);
        assert!(!f.map.contains_key("a") && f.map.contains_key("b") && f.map.contains_key("c"));
    }
}

#[cfg(test)]
mod ideal_reference {
    use super::*;
    use crate::scene::tests::scene_path;

    /// FNV-1a over every byte a trial's sensors produced (images, depth bits).
    pub(crate) fn sensors_hash(frames: &[&Frames]) -> u64 {
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        let mut eat = |b: &[u8]| {
            for &x in b {
                h ^= u64::from(x);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        for f in frames {
            if let Some(c) = &f.colour {
                eat(c.as_raw());
            }
            if let Some(g) = &f.intensity {
                eat(g.as_raw());
            }
            if let Some(d) = &f.depth {
                for z in &d.data {
                    eat(&z.to_bits().to_le_bytes());
                }
            }
        }
        h
    }

    pub(crate) fn ideal_trial_hash(scene: &str, object: &str) -> u64 {
        let mut s = Scene::load(scene_path(scene)).unwrap();
        s.sensors = crate::scene::Sensors::Ideal;
        let req = TrialRequest {
            object: object.into(),
            pose: None,
            push: None,
            seed: 2,
        };
        let opts = CaptureOptions {
            video: true,
            video_size: Some((80, 60)),
            depth_before_after: true,
            background: true,
        };
        let t = run_trial(&s, &req, &opts).unwrap();
        let all: Vec<&Frames> = t
            .sensors
            .background
            .iter()
            .chain(&t.sensors.before)
            .chain(&t.sensors.after)
            .chain(&t.sensors.video)
            .collect();
        sensors_hash(&all)
    }
}

#[cfg(test)]
const IDEAL_REFERENCE: [(&str, &str, u64); 2] = [
    ("katana", "pepsi_can", 0x39c0_a35a_7e29_78eb),
    ("kuka", "coffee_box", 0x13df_75cc_bb0b_dcc9),
];
