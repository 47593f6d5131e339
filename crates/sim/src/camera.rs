//! Pinhole cameras: intrinsics and extrinsics as real drivers report them.
//!
//! Conventions (those of ROS `sensor_msgs/CameraInfo` and OpenCV): the optical
//! frame has x right, y down, z forward along the optical axis; pixel `(u, v)`
//! (column, row) has its centre at integer coordinates, so a point at depth z
//! (metres along the optical axis) in pixel (u, v) is
//! `X = (u − cx)·z/fx, Y = (v − cy)·z/fy, Z = z` in the camera frame.

use rapier3d::prelude::*;
use serde::Serialize;

use crate::scene::{CameraSpec, SensorModel};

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
        }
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

    /// Unnormalised ray direction of pixel (u, v) in the optical frame (z = 1).
    pub fn pixel_dir_camera(&self, u: f32, v: f32) -> Vector {
        let i = &self.intrinsics;
        Vector::new((u - i.cx) / i.fx, (v - i.cy) / i.fy, 1.0)
    }

    /// World point → (u, v, depth) if in front of the camera.
    pub fn project(&self, p: Vector) -> Option<(f32, f32, f32)> {
        let c = self.camera_to_world.inverse_transform_point(p);
        if c.z <= 1e-6 {
            return None;
        }
        let i = &self.intrinsics;
        Some((i.fx * c.x / c.z + i.cx, i.fy * c.y / c.z + i.cy, c.z))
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
}
