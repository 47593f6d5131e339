//! Pinhole cameras: intrinsics and extrinsics as real drivers report them.
//!
//! Conventions (those of ROS `sensor_msgs/CameraInfo` and OpenCV): the optical
//! frame has x right, y down, z forward along the optical axis; pixel `(u, v)`
//! (column, row) has its centre at integer coordinates, so a point at depth z
//! (metres along the optical axis) in pixel (u, v) is
//! `X = (u − cx)·z/fx, Y = (v − cy)·z/fy, Z = z` in the camera frame —
//! for an ideal pinhole. A camera with lens distortion ([`Distortion`],
//! Brown–Conrady with OpenCV's coefficients) maps the normalised point
//! `(X/Z, Y/Z)` through the distortion before the intrinsics, as OpenCV's
//! `projectPoints` does; [`Camera::pixel_dir_camera`] inverts it.

use rapier3d::prelude::*;
use serde::Serialize;

use crate::scene::{CameraSpec, ImageNoise, MotionBlur, SensorModel, Sensors};

/// Brown–Conrady lens distortion with OpenCV's five coefficients
/// `[k1, k2, p1, p2, k3]`: a normalised point `(x, y)`, `r² = x² + y²`, is
/// imaged at
/// `x' = x(1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2x²)`,
/// `y' = y(1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2y²) + 2 p2 x y`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Distortion(pub [f32; 5]);

impl Distortion {
    /// Whether all coefficients are zero (an ideal pinhole).
    pub fn is_zero(&self) -> bool {
        self.0.iter().all(|c| *c == 0.0)
    }

    /// Distorts a normalised image point.
    pub fn distort(&self, x: f32, y: f32) -> (f32, f32) {
        let [k1, k2, p1, p2, k3] = self.0;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        (
            x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        )
    }

    /// Inverts [`Self::distort`] by Newton's method on the 2×2 Jacobian
    /// (in f64), starting from the distorted point; converges to far below
    /// 1e-3 px for the coefficients of real lenses within the image.
    pub fn undistort(&self, xd: f32, yd: f32) -> (f32, f32) {
        if self.is_zero() {
            return (xd, yd);
        }
        let [k1, k2, p1, p2, k3] = self.0.map(f64::from);
        let (xd, yd) = (f64::from(xd), f64::from(yd));
        let (mut x, mut y) = (xd, yd);
        for _ in 0..20 {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
            let fx = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) - xd;
            let fy = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y - yd;
            // d radial / d r2
            let dr = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
            let a = radial + 2.0 * x * x * dr + 2.0 * p1 * y + 6.0 * p2 * x;
            let b = 2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y;
            let c = 2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y;
            let d = radial + 2.0 * y * y * dr + 6.0 * p1 * y + 2.0 * p2 * x;
            let det = a * d - b * c;
            if det.abs() < 1e-12 {
                break;
            }
            let dx = (d * fx - b * fy) / det;
            let dy = (a * fy - c * fx) / det;
            x -= dx;
            y -= dy;
            if dx.abs() + dy.abs() < 1e-12 {
                break;
            }
        }
        (x as f32, y as f32)
    }
}

/// Pinhole intrinsics (pixels).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Intrinsics {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Focal length along x.
    pub fx: f32,
    /// Focal length along y.
    pub fy: f32,
    /// Principal point x.
    pub cx: f32,
    /// Principal point y.
    pub cy: f32,
}

impl Intrinsics {
    /// From image size and fields of view (rad): `fx = (w/2)/tan(hfov/2)`.
    pub fn from_fov(width: u32, height: u32, hfov: f32, vfov: f32) -> Self {
        Intrinsics {
            width,
            height,
            fx: width as f32 / 2.0 / (hfov / 2.0).tan(),
            fy: height as f32 / 2.0 / (vfov / 2.0).tan(),
            cx: (width as f32 - 1.0) / 2.0,
            cy: (height as f32 - 1.0) / 2.0,
        }
    }

    /// Row-major 3×3 camera matrix K.
    pub fn k(&self) -> [[f32; 3]; 3] {
        [[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]]
    }
}

/// A camera in the world.
#[derive(Clone, Debug)]
pub struct Camera {
    /// Name from the scene.
    pub name: String,
    /// Intrinsics.
    pub intrinsics: Intrinsics,
    /// Optical frame → world.
    pub camera_to_world: Pose,
    /// Sensor model.
    pub sensor: SensorModel,
    /// Lens distortion (zero = ideal pinhole).
    pub distortion: Distortion,
    /// Image noise (`None` = noise-free images).
    pub noise: Option<ImageNoise>,
    /// Video motion blur (`None` = instantaneous exposure).
    pub motion_blur: Option<MotionBlur>,
}

/// Camera description as handed to perception (intrinsics and extrinsics only).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CameraInfo {
    /// Camera name.
    pub name: String,
    /// `colour`, `stereo` or `rgbd`.
    pub model: String,
    /// Intrinsics.
    pub intrinsics: Intrinsics,
    /// Row-major 4×4 homogeneous transform from the optical frame to the world.
    pub camera_to_world: [[f32; 4]; 4],
    /// Row-major 4×4 homogeneous transform from the world to the optical frame.
    pub world_to_camera: [[f32; 4]; 4],
    /// Stereo baseline (m), for stereo cameras.
    pub baseline: Option<f32>,
    /// Lens distortion `[k1, k2, p1, p2, k3]` (OpenCV); omitted when zero.
    #[serde(skip_serializing_if = "Distortion::is_zero")]
    pub distortion: Distortion,
}

fn mat4(p: &Pose) -> [[f32; 4]; 4] {
    let m = rapier3d::glamx::Mat3::from_quat(p.rotation);
    let t = p.translation;
    [
        [m.x_axis.x, m.y_axis.x, m.z_axis.x, t.x],
        [m.x_axis.y, m.y_axis.y, m.z_axis.y, t.y],
        [m.x_axis.z, m.y_axis.z, m.z_axis.z, t.z],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

impl Camera {
    /// Builds a camera from its scene description.
    pub fn from_spec(spec: &CameraSpec) -> Camera {
        let eye = Vector::from(spec.eye);
        let fwd = (Vector::from(spec.target) - eye).normalize();
        let right = fwd.cross(Vector::from(spec.up)).normalize();
        let down = fwd.cross(right);
        let m = rapier3d::glamx::Mat3::from_cols(right, down, fwd);
        Camera {
            name: spec.name.clone(),
            intrinsics: Intrinsics::from_fov(spec.width, spec.height, spec.hfov, spec.vfov),
            camera_to_world: Pose::from_parts(eye, Rotation::from_mat3(&m).normalize()),
            sensor: spec.sensor.clone(),
            distortion: Distortion(spec.distortion),
            noise: spec.noise,
            motion_blur: spec.motion_blur,
        }
    }

    /// This camera as `sensors` renders it: unchanged for
    /// [`Sensors::Realistic`]; without distortion, noise and motion blur for
    /// [`Sensors::Ideal`].
    pub fn for_sensors(mut self, sensors: Sensors) -> Camera {
        if sensors == Sensors::Ideal {
            self.distortion = Distortion::default();
            self.noise = None;
            self.motion_blur = None;
        }
        self
    }

    /// The same camera at another resolution (same fields of view).
    pub fn scaled(&self, width: u32, height: u32) -> Camera {
        let i = &self.intrinsics;
        let sx = width as f32 / i.width as f32;
        let sy = height as f32 / i.height as f32;
        let mut c = self.clone();
        c.intrinsics = Intrinsics {
            width,
            height,
            fx: i.fx * sx,
            fy: i.fy * sy,
            cx: (width as f32 - 1.0) / 2.0,
            cy: (height as f32 - 1.0) / 2.0,
        };
        c
    }

    /// The second camera of a stereo pair: the same camera displaced by the
    /// baseline along its own x axis (to the right). `None` for other models.
    pub fn stereo_partner(&self) -> Option<Camera> {
        let SensorModel::Stereo { baseline, .. } = self.sensor else {
            return None;
        };
        let mut c = self.clone();
        c.name = format!("{}_right", self.name);
        c.camera_to_world.translation += self.camera_to_world.rotation * (Vector::X * baseline);
        Some(c)
    }

    /// Optical centre in the world.
    pub fn eye(&self) -> Vector {
        self.camera_to_world.translation
    }

    /// Unnormalised ray direction of pixel (u, v) in the optical frame (z = 1),
    /// through the lens distortion if any.
    pub fn pixel_dir_camera(&self, u: f32, v: f32) -> Vector {
        let i = &self.intrinsics;
        let (x, y) = ((u - i.cx) / i.fx, (v - i.cy) / i.fy);
        let (x, y) = self.distortion.undistort(x, y);
        Vector::new(x, y, 1.0)
    }

    /// The ideal (pinhole) pixel coordinates of the ray that the real pixel
    /// (u, v) sees: `(u, v)` itself without distortion.
    pub fn ideal_pixel(&self, u: f32, v: f32) -> (f32, f32) {
        if self.distortion.is_zero() {
            return (u, v);
        }
        let i = &self.intrinsics;
        let (x, y) = self.distortion.undistort((u - i.cx) / i.fx, (v - i.cy) / i.fy);
        (x * i.fx + i.cx, y * i.fy + i.cy)
    }

    /// World point → (u, v, depth) if in front of the camera, through the
    /// lens distortion if any.
    pub fn project(&self, p: Vector) -> Option<(f32, f32, f32)> {
        let (u, v, z) = self.project_ideal(p)?;
        if self.distortion.is_zero() {
            return Some((u, v, z));
        }
        let i = &self.intrinsics;
        let (x, y) = self.distortion.distort((u - i.cx) / i.fx, (v - i.cy) / i.fy);
        Some((x * i.fx + i.cx, y * i.fy + i.cy, z))
    }

    /// World point → ideal pinhole (u, v, depth), ignoring lens distortion.
    pub fn project_ideal(&self, p: Vector) -> Option<(f32, f32, f32)> {
        let c = self.camera_to_world.inverse_transform_point(p);
        if c.z <= 1e-6 {
            return None;
        }
        let i = &self.intrinsics;
        Some((i.fx * c.x / c.z + i.cx, i.fy * c.y / c.z + i.cy, c.z))
    }

    /// Ideal pinhole coordinates ([`Self::ideal_pixel`]) of every pixel, row
    /// major; `None` without distortion. Cached per intrinsics and
    /// coefficients, since the inversion costs more than a frame's noise.
    pub fn ideal_pixel_map(&self) -> Option<std::sync::Arc<Vec<(f32, f32)>>> {
        use std::collections::HashMap;
        use std::sync::{Arc, Mutex, OnceLock};
        type Key = (u32, u32, [u32; 4], [u32; 5]);
        type Map = Arc<Vec<(f32, f32)>>;
        static CACHE: OnceLock<Mutex<HashMap<Key, Map>>> = OnceLock::new();
        if self.distortion.is_zero() {
            return None;
        }
        let i = &self.intrinsics;
        let key = (
            i.width,
            i.height,
            [i.fx, i.fy, i.cx, i.cy].map(f32::to_bits),
            self.distortion.0.map(f32::to_bits),
        );
        let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
        if let Some(m) = cache.lock().ok().and_then(|c| c.get(&key).cloned()) {
            return Some(m);
        }
        use rayon::prelude::*;
        let w = i.width as usize;
        let map: Vec<(f32, f32)> = (0..w * i.height as usize)
            .into_par_iter()
            .map(|k| self.ideal_pixel((k % w) as f32, (k / w) as f32))
            .collect();
        let map = Arc::new(map);
        if let Ok(mut c) = cache.lock() {
            if c.len() > 64 {
                c.clear();
            }
            c.insert(key, map.clone());
        }
        Some(map)
    }

    /// The normalised ray coordinates `(x, y)` of every pixel (row major),
    /// those of [`Self::pixel_dir_camera`] (`x, y` of its z = 1 direction),
    /// bit for bit. Cached per intrinsics and coefficients like
    /// [`Self::ideal_pixel_map`]; `None` without distortion, where
    /// `((u − cx)/fx, (v − cy)/fy)` is as cheap as a look-up.
    pub fn pixel_dir_map(&self) -> Option<std::sync::Arc<Vec<(f32, f32)>>> {
        use std::collections::HashMap;
        use std::sync::{Arc, Mutex, OnceLock};
        type Key = (u32, u32, [u32; 4], [u32; 5]);
        type Map = Arc<Vec<(f32, f32)>>;
        static CACHE: OnceLock<Mutex<HashMap<Key, Map>>> = OnceLock::new();
        if self.distortion.is_zero() {
            return None;
        }
        let i = &self.intrinsics;
        let key = (
            i.width,
            i.height,
            [i.fx, i.fy, i.cx, i.cy].map(f32::to_bits),
            self.distortion.0.map(f32::to_bits),
        );
        let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
        if let Some(m) = cache.lock().ok().and_then(|c| c.get(&key).cloned()) {
            return Some(m);
        }
        use rayon::prelude::*;
        let w = i.width as usize;
        let map: Vec<(f32, f32)> = (0..w * i.height as usize)
            .into_par_iter()
            .map(|k| {
                let d = self.pixel_dir_camera((k % w) as f32, (k / w) as f32);
                (d.x, d.y)
            })
            .collect();
        let map = Arc::new(map);
        if let Ok(mut c) = cache.lock() {
            if c.len() > 64 {
                c.clear();
            }
            c.insert(key, map.clone());
        }
        Some(map)
    }

    /// Description for perception.
    pub fn info(&self) -> CameraInfo {
        let (model, baseline) = match &self.sensor {
            SensorModel::Colour => ("colour", None),
            SensorModel::Stereo { baseline, .. } => ("stereo", Some(*baseline)),
            SensorModel::Rgbd { .. } => ("rgbd", None),
        };
        CameraInfo {
            name: self.name.clone(),
            model: model.to_string(),
            intrinsics: self.intrinsics,
            camera_to_world: mat4(&self.camera_to_world),
            world_to_camera: mat4(&self.camera_to_world.inverse()),
            baseline,
            distortion: self.distortion,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn projection_inverts_pixel_rays() {
        let s = Scene::load(crate::scene::tests::scene_path("kuka")).unwrap();
        let cam = Camera::from_spec(&s.cameras[0]);
        let (u, v, z) = cam.project(Vector::new(0.63, 0.0, 0.0)).unwrap();
        // The target is on the optical axis.
        assert!((u - cam.intrinsics.cx).abs() < 1e-2 && (v - cam.intrinsics.cy).abs() < 1e-2);
        let d = cam.pixel_dir_camera(100.0, 50.0) * 1.3;
        let w = cam.camera_to_world.transform_point(d);
        let (u2, v2, z2) = cam.project(w).unwrap();
        assert!((u2 - 100.0).abs() < 1e-2 && (v2 - 50.0).abs() < 1e-2 && (z2 - 1.3).abs() < 1e-5);
        assert!(z > 0.5);
        // Kinect: 57 x 43 degrees at 640 x 480.
        approx::assert_relative_eq!(
            cam.intrinsics.fx,
            320.0 / 28.5f32.to_radians().tan(),
            max_relative = 1e-6
        );
        approx::assert_relative_eq!(
            cam.intrinsics.fy,
            240.0 / 21.5f32.to_radians().tan(),
            max_relative = 1e-6
        );
        // Image "up" is world +z for a camera looking down the table: row 0 is higher.
        let top = cam.camera_to_world.transform_vector(cam.pixel_dir_camera(320.0, 0.0));
        let bottom = cam.camera_to_world.transform_vector(cam.pixel_dir_camera(320.0, 479.0));
        assert!(top.normalize().z > bottom.normalize().z);
    }

    #[test]
    fn distortion_round_trips_over_the_image() {
        // distort ∘ undistort = identity to 1e-3 px over every pixel of both
        // distorted scene cameras and a lens with every coefficient set.
        let mut lenses = Vec::new();
        for scene in ["katana", "kuka"] {
            let s = Scene::load(crate::scene::tests::scene_path(scene)).unwrap();
            let cam = Camera::from_spec(&s.cameras[s.video_camera]);
            assert!(!cam.distortion.is_zero(), "{scene}: the video camera has distortion");
            lenses.push(cam);
        }
        let mut strong = lenses[1].clone();
        strong.distortion = Distortion([0.2, -0.5, 0.002, -0.0015, 0.3]);
        lenses.push(strong);
        for cam in &lenses {
            let k = cam.intrinsics;
            let mut worst = 0.0f32;
            for v in 0..k.height {
                for u in 0..k.width {
                    let (x, y) = ((u as f32 - k.cx) / k.fx, (v as f32 - k.cy) / k.fy);
                    let (xu, yu) = cam.distortion.undistort(x, y);
                    let (xd, yd) = cam.distortion.distort(xu, yu);
                    worst = worst.max(((xd - x) * k.fx).hypot((yd - y) * k.fy));
                }
            }
            assert!(worst < 1e-3, "{:?}: round trip error {worst} px", cam.distortion);
            // Rays and projection agree through the world transform too.
            for (u, v) in [(0.0f32, 0.0f32), (639.0, 0.0), (320.0, 240.0), (10.0, 470.0)] {
                let p = cam.camera_to_world.transform_point(cam.pixel_dir_camera(u, v) * 1.1);
                let (u2, v2, _) = cam.project(p).unwrap();
                assert!(
                    (u2 - u).abs() < 5e-3 && (v2 - v).abs() < 5e-3,
                    "({u}, {v}) -> ({u2}, {v2})"
                );
            }
        }
    }

    #[test]
    fn ideal_cameras_have_no_distortion_noise_or_blur_and_json_says_so() {
        let s = Scene::load(crate::scene::tests::scene_path("kuka")).unwrap();
        let real = Camera::from_spec(&s.cameras[0]);
        let ideal = real.clone().for_sensors(Sensors::Ideal);
        assert!(real.noise.is_some() && real.motion_blur.is_some());
        assert!(ideal.distortion.is_zero() && ideal.noise.is_none() && ideal.motion_blur.is_none());
        let json = |c: &Camera| serde_json::to_string(&c.info()).unwrap();
        assert!(
            json(&real).contains("\"distortion\":[0.12,-0.25,0.0,0.0,0.0]"),
            "{}",
            json(&real)
        );
        assert!(!json(&ideal).contains("distortion"));
        assert!(ideal.ideal_pixel_map().is_none());
        let map = real.scaled(64, 48).ideal_pixel_map().unwrap();
        assert_eq!(map.len(), 64 * 48);
    }
}
