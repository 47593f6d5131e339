//! Writers for captures: PNG colour/intensity, 16-bit millimetre depth PNG
//! (ROS `16UC1`), binary PLY point clouds, camera JSON, video PNG sequences,
//! ground-truth CSV/JSON. The folder layout is documented in the crate's
//! README ("Trial folder layout"); sensor files live under `sensors/`,
//! ground truth under `truth/`.

use std::io::Write;
use std::path::{Path, PathBuf};

use image::{ImageBuffer, Luma, Rgb, RgbImage};
use serde::Serialize;

use crate::camera::{CameraInfo, Intrinsics};
use crate::capture::{InstanceMask, PrePush, Trial};
use crate::error::{Result, SimError};
use crate::scene::PushSpec;
use crate::sensor::{DepthImage, Frames};
use crate::trial::GroundTruth;

fn mkdir(p: &Path) -> Result<()> {
    std::fs::create_dir_all(p).map_err(|e| SimError::io(p, e))
}

fn img_err(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Image {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| SimError::io(path, std::io::Error::other(e)))?;
    std::fs::write(path, text + "\n").map_err(|e| SimError::io(path, e))
}

/// Writes a depth image as a 16-bit greyscale PNG in millimetres (0 = missing).
pub fn write_depth_png(path: &Path, depth: &DepthImage) -> Result<()> {
    let buf: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_raw(depth.width, depth.height, depth.to_millimetres())
            .ok_or_else(|| img_err(path, "depth buffer size does not match its dimensions"))?;
    buf.save(path).map_err(|e| img_err(path, e))
}

/// A depth image coloured for people to look at: near warm (red), far cool
/// (blue), missing pixels black. The colour range is the 2nd to the 98th
/// percentile of the valid depths, so one far pixel does not wash out the
/// scene. `data` holds `width × height` depths in any unit.
///
/// ```
/// let img = afford_sim::output::depth_preview(2, 1, &[0.5, 1.5]);
/// assert!(img.get_pixel(0, 0)[0] > img.get_pixel(1, 0)[0]); // the near pixel is redder
/// assert_eq!(afford_sim::output::depth_preview(1, 1, &[f32::NAN]).get_pixel(0, 0).0, [0, 0, 0]);
/// ```
pub fn depth_preview(width: u32, height: u32, data: &[f32]) -> RgbImage {
    let mut v: Vec<f32> = data.iter().copied().filter(|x| x.is_finite() && *x > 0.0).collect();
    v.sort_by(f32::total_cmp);
    let (lo, hi) = match v.len() {
        0 => (0.0, 1.0),
        n => (v[n / 50], v[(n * 49 / 50).min(n - 1)].max(v[n / 50] + 1e-3)),
    };
    RgbImage::from_fn(width, height, |x, y| {
        let z = data.get((y * width + x) as usize).copied().unwrap_or(f32::NAN);
        if !(z.is_finite() && z > 0.0) {
            return Rgb([0, 0, 0]);
        }
        let t = ((z - lo) / (hi - lo)).clamp(0.0, 1.0);
        let r = (255.0 * (1.0 - t)) as u8;
        let g = (255.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8;
        let b = (255.0 * t) as u8;
        Rgb([r, g, b])
    })
}

/// The colour of each instance id in [`mask_preview`]: nothing black, table
/// grey, rail blue, arm orange, object green; other ids a fixed hue each.
pub fn instance_colour(id: u8) -> [u8; 3] {
    match id {
        0 => [0, 0, 0],
        1 => [150, 150, 150],
        2 => [40, 90, 220],
        3 => [240, 140, 20],
        4 => [30, 200, 60],
        other => {
            let h = other.wrapping_mul(97);
            [h, h.wrapping_mul(31), 255 - h]
        }
    }
}

/// An instance mask in false colour ([`instance_colour`]).
pub fn mask_preview(mask: &InstanceMask) -> RgbImage {
    RgbImage::from_fn(mask.width, mask.height, |x, y| {
        Rgb(instance_colour(
            mask.data.get((y * mask.width + x) as usize).copied().unwrap_or(0),
        ))
    })
}

/// `dir/name.png` → `dir/name_preview.png`.
fn preview_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    path.with_file_name(format!("{stem}_preview.png"))
}

/// Writes a depth PNG and its colourised preview beside it
/// (`<name>_preview.png`); returns both paths.
pub fn write_depth_png_with_preview(path: &Path, depth: &DepthImage) -> Result<[PathBuf; 2]> {
    write_depth_png(path, depth)?;
    let p = preview_path(path);
    depth_preview(depth.width, depth.height, &depth.data)
        .save(&p)
        .map_err(|e| img_err(&p, e))?;
    Ok([path.to_path_buf(), p])
}

/// Writes an instance mask PNG and its false-colour preview beside it
/// (`<name>_preview.png`); returns both paths.
pub fn write_mask_png_with_preview(path: &Path, mask: &InstanceMask) -> Result<[PathBuf; 2]> {
    write_mask_png(path, mask)?;
    let p = preview_path(path);
    mask_preview(mask).save(&p).map_err(|e| img_err(&p, e))?;
    Ok([path.to_path_buf(), p])
}

/// Writes an instance mask as an 8-bit PNG of ids (0 nothing, 1 table, 2 rail, 3 arm, 4 object).
pub fn write_mask_png(path: &Path, mask: &InstanceMask) -> Result<()> {
    let buf: ImageBuffer<Luma<u8>, Vec<u8>> = ImageBuffer::from_raw(mask.width, mask.height, mask.data.clone())
        .ok_or_else(|| img_err(path, "mask size does not match its dimensions"))?;
    buf.save(path).map_err(|e| img_err(path, e))
}

/// Writes the valid depth pixels as a binary little-endian PLY point cloud in
/// the camera's optical frame (x right, y down, z forward; metres), with the
/// registered colour or intensity as `red green blue` when given.
pub fn write_ply(
    path: &Path,
    depth: &DepthImage,
    k: &Intrinsics,
    colour: Option<&[u8]>,
    channels: usize,
) -> Result<()> {
    let mut body = Vec::new();
    let mut n = 0usize;
    for v in 0..depth.height {
        for u in 0..depth.width {
            let z = depth.get(u, v);
            if !(z.is_finite() && z > 0.0) {
                continue;
            }
            let p = [(u as f32 - k.cx) * z / k.fx, (v as f32 - k.cy) * z / k.fy, z];
            for c in p {
                body.extend_from_slice(&c.to_le_bytes());
            }
            let i = (v * depth.width + u) as usize;
            let rgb = match colour {
                Some(c) if channels == 3 => [c[3 * i], c[3 * i + 1], c[3 * i + 2]],
                Some(c) => [c[i]; 3],
                None => [200; 3],
            };
            body.extend_from_slice(&rgb);
            n += 1;
        }
    }
    let header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment afford-sim point cloud in the camera optical frame (x right, y down, z forward), metres\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
    );
    let mut f = std::fs::File::create(path).map_err(|e| SimError::io(path, e))?;
    f.write_all(header.as_bytes())
        .and_then(|_| f.write_all(&body))
        .map_err(|e| SimError::io(path, e))
}

/// Writes a camera's intrinsics and extrinsics as JSON.
pub fn write_camera_json(path: &Path, info: &CameraInfo) -> Result<()> {
    write_json(path, info)
}

/// Writes one camera's still frames into `dir` as `<camera>_colour.png` or
/// `<camera>_intensity.png`, `<camera>_depth.png` (16-bit mm) and
/// `<camera>_depth.ply`; returns the written paths.
pub fn write_frames(dir: &Path, frames: &Frames) -> Result<Vec<PathBuf>> {
    mkdir(dir)?;
    let name = &frames.camera.name;
    let mut out = Vec::new();
    if let Some(c) = &frames.colour {
        let p = dir.join(format!("{name}_colour.png"));
        c.save(&p).map_err(|e| img_err(&p, e))?;
        out.push(p);
    }
    if let Some(g) = &frames.intensity {
        let p = dir.join(format!("{name}_intensity.png"));
        g.save(&p).map_err(|e| img_err(&p, e))?;
        out.push(p);
    }
    if let Some(d) = &frames.depth {
        out.extend(write_depth_png_with_preview(&dir.join(format!("{name}_depth.png")), d)?);
        let p = dir.join(format!("{name}_depth.ply"));
        let (col, ch) = match (&frames.colour, &frames.intensity) {
            (Some(c), _) => (Some(c.as_raw().as_slice()), 3),
            (None, Some(g)) => (Some(g.as_raw().as_slice()), 1),
            _ => (None, 0),
        };
        write_ply(&p, d, &frames.camera.intrinsics, col, ch)?;
        out.push(p);
    }
    Ok(out)
}

#[derive(Serialize)]
struct ActionFile<'a> {
    push: &'a str,
    start: [f32; 2],
    direction_deg: f32,
    length: f32,
    speed: f32,
    tool_height: f32,
}

fn action(p: &PushSpec) -> ActionFile<'_> {
    ActionFile {
        push: &p.name,
        start: p.start,
        direction_deg: p.direction.to_degrees(),
        length: p.length,
        speed: p.speed,
        tool_height: p.tool_height,
    }
}

#[derive(Serialize)]
struct TrialFile<'a> {
    scene: &'a str,
    object: &'a str,
    pose: &'a str,
    pose_spec: crate::scene::PoseSpec,
    push: &'a str,
    seed: u64,
    outcome: crate::trial::Outcome,
    dt: f32,
    push_start: f32,
    push_end: f32,
    end: f32,
    contact_interval: Option<(f32, f32)>,
    jitter: crate::physics::Jittered,
    steps: usize,
}

/// Writes the true trajectory: one CSV row per physics step.
pub fn write_trajectory_csv(path: &Path, g: &GroundTruth) -> Result<()> {
    let mut s = String::from(
        "t,phase,x,y,z,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz,tool_x,tool_y,tool_z,cmd_x,cmd_y,cmd_z,tool_tilt_rad,contact\n",
    );
    for r in &g.steps {
        use std::fmt::Write as _;
        let _ = write!(s, "{:.6},{}", r.t, r.phase.as_str());
        for v in r
            .position
            .iter()
            .chain(&r.orientation)
            .chain(&r.linvel)
            .chain(&r.angvel)
            .chain(&r.tool)
            .chain(&r.tool_command)
        {
            let _ = write!(s, ",{v:.7}");
        }
        let _ = writeln!(s, ",{:.6},{}", r.tool_tilt, u8::from(r.contact));
    }
    std::fs::write(path, s).map_err(|e| SimError::io(path, e))
}

/// Writes a pre-push capture: `sensors/` (cameras JSON, images, depth PNG, PLY)
/// and `truth/` (object pose, masks).
pub fn write_pre_push(dir: &Path, pre: &PrePush) -> Result<Vec<PathBuf>> {
    let sensors = dir.join("sensors");
    let cams = sensors.join("cameras");
    let masks = dir.join("truth").join("masks");
    mkdir(&cams)?;
    mkdir(&masks)?;
    let mut out = Vec::new();
    for f in &pre.frames {
        let p = cams.join(format!("{}.json", f.camera.name));
        write_camera_json(&p, &f.camera)?;
        out.push(p);
        out.extend(write_frames(&sensors, f)?);
    }
    for m in &pre.truth.masks {
        out.extend(write_mask_png_with_preview(
            &masks.join(format!("{}.png", m.camera)),
            m,
        )?);
    }
    #[derive(Serialize)]
    struct ObjectFile<'a> {
        object: &'a str,
        pose: &'a str,
        position: [f32; 3],
        orientation_xyzw: [f32; 4],
        jitter: crate::physics::Jittered,
    }
    let p = dir.join("truth").join("object.json");
    write_json(
        &p,
        &ObjectFile {
            object: &pre.truth.object,
            pose: &pre.truth.pose,
            position: pre.truth.position,
            orientation_xyzw: pre.truth.orientation,
            jitter: pre.truth.jitter,
        },
    )?;
    out.push(p);
    Ok(out)
}

/// Writes a trial: `action.json`, `sensors/` (cameras, before/after stills,
/// video PNG sequence with `frames.csv`) and `truth/` (trial.json,
/// trajectory.csv, masks).
pub fn write_trial(dir: &Path, trial: &Trial) -> Result<Vec<PathBuf>> {
    let g = &trial.truth.ground;
    let sensors = dir.join("sensors");
    let truth = dir.join("truth");
    let cams = sensors.join("cameras");
    let masks = truth.join("masks");
    mkdir(&cams)?;
    mkdir(&masks)?;
    let mut out = Vec::new();
    let p = dir.join("action.json");
    write_json(&p, &action(&g.push))?;
    out.push(p);
    for f in &trial.sensors.background {
        let p = cams.join(format!("{}.json", f.camera.name));
        write_camera_json(&p, &f.camera)?;
        out.extend(write_frames(&sensors.join("background"), f)?);
    }
    for (sub, frames, ms) in [
        ("before", &trial.sensors.before, &trial.truth.before_masks),
        ("after", &trial.sensors.after, &trial.truth.after_masks),
    ] {
        for f in frames {
            let p = cams.join(format!("{}.json", f.camera.name));
            write_camera_json(&p, &f.camera)?;
            out.extend(write_frames(&sensors.join(sub), f)?);
        }
        for m in ms {
            out.extend(write_mask_png_with_preview(
                &masks.join(format!("{sub}_{}.png", m.camera)),
                m,
            )?);
        }
    }
    if let Some(first) = trial.sensors.video.first() {
        let vdir = sensors.join("video");
        let mdir = masks.join("video");
        mkdir(&vdir)?;
        mkdir(&mdir)?;
        let p = cams.join(format!("video_{}.json", first.camera.name));
        write_camera_json(&p, &first.camera)?;
        out.push(p);
        let mut index = String::from("index,t,colour,depth\n");
        for (i, f) in trial.sensors.video.iter().enumerate() {
            let cp = format!("colour_{i:05}.png");
            if let Some(c) = &f.colour {
                let p = vdir.join(&cp);
                c.save(&p).map_err(|e| img_err(&p, e))?;
            }
            let dp = if let Some(d) = &f.depth {
                let name = format!("depth_{i:05}.png");
                write_depth_png_with_preview(&vdir.join(&name), d)?;
                name
            } else {
                String::new()
            };
            index.push_str(&format!("{i},{:.6},{cp},{dp}\n", f.t));
        }
        let p = vdir.join("frames.csv");
        std::fs::write(&p, index).map_err(|e| SimError::io(&p, e))?;
        out.push(p);
        for (i, m) in trial.truth.video_masks.iter().enumerate() {
            write_mask_png_with_preview(&mdir.join(format!("{i:05}.png")), m)?;
        }
    }
    let p = truth.join("trajectory.csv");
    write_trajectory_csv(&p, g)?;
    out.push(p);
    let p = truth.join("trial.json");
    write_json(
        &p,
        &TrialFile {
            scene: &g.scene,
            object: &g.object,
            pose: &g.pose.0,
            pose_spec: g.pose.1,
            push: &g.push.name,
            seed: g.seed,
            outcome: g.outcome,
            dt: g.dt,
            push_start: g.push_start,
            push_end: g.push_end,
            end: g.last().map_or(0.0, |s| s.t),
            contact_interval: g.contact_interval,
            jitter: g.jitter,
            steps: g.steps.len(),
        },
    )?;
    out.push(p);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::{render_pre_push, run_trial, CaptureOptions};
    use crate::scene::tests::scene_path;
    use crate::scene::Scene;
    use crate::trial::TrialRequest;

    #[test]
    fn depth_png_round_trips_millimetres() {
        let dir = tempfile::tempdir().unwrap();
        let d = DepthImage {
            width: 3,
            height: 1,
            data: vec![0.5, f32::NAN, 1.2345],
        };
        let p = dir.path().join("d.png");
        write_depth_png(&p, &d).unwrap();
        let img = image::open(&p).unwrap().into_luma16();
        assert_eq!(img.as_raw(), &vec![500u16, 0, 1235]);
    }

    #[test]
    fn pre_push_and_trial_folders_are_written() {
        let s = Scene::load(scene_path("kuka")).unwrap();
        let req = TrialRequest {
            object: "coffee_box".into(),
            pose: None,
            push: None,
            seed: 3,
        };
        let dir = tempfile::tempdir().unwrap();
        let pre = render_pre_push(&s, &req).unwrap();
        write_pre_push(dir.path(), &pre).unwrap();
        for f in [
            "sensors/cameras/kinect.json",
            "sensors/kinect_colour.png",
            "sensors/kinect_depth.png",
            "sensors/kinect_depth_preview.png",
            "sensors/kinect_depth.ply",
            "truth/masks/kinect.png",
            "truth/masks/kinect_preview.png",
            "truth/object.json",
        ] {
            assert!(dir.path().join(f).is_file(), "{f}");
        }
        // The preview is a colour image of the depth's size.
        let preview = image::open(dir.path().join("sensors/kinect_depth_preview.png"))
            .unwrap()
            .to_rgb8();
        let depth = image::open(dir.path().join("sensors/kinect_depth.png")).unwrap();
        assert_eq!(preview.dimensions(), (depth.width(), depth.height()));
        assert!(preview.pixels().any(|p| p.0 != [0, 0, 0]));
        let ply = std::fs::read(dir.path().join("sensors/kinect_depth.ply")).unwrap();
        let head = String::from_utf8_lossy(&ply[..300]);
        assert!(head.contains("element vertex") && head.contains("binary_little_endian"));
        let cam: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join("sensors/cameras/kinect.json")).unwrap()).unwrap();
        assert!(cam["intrinsics"]["fx"].as_f64().unwrap() > 500.0);

        let opts = CaptureOptions {
            video: true,
            video_size: Some((80, 60)),
            depth_before_after: true,
            background: true,
        };
        let t = run_trial(&s, &req, &opts).unwrap();
        let tdir = dir.path().join("trial");
        write_trial(&tdir, &t).unwrap();
        for f in [
            "action.json",
            "sensors/before/kinect_depth.png",
            "sensors/background/kinect_colour.png",
            "sensors/after/kinect_colour.png",
            "sensors/video/frames.csv",
            "sensors/video/colour_00000.png",
            "sensors/video/depth_00000.png",
            "sensors/video/depth_00000_preview.png",
            "truth/trajectory.csv",
            "truth/trial.json",
            "truth/masks/video/00000.png",
            "truth/masks/video/00000_preview.png",
        ] {
            assert!(tdir.join(f).is_file(), "{f}");
        }
        let csv = std::fs::read_to_string(tdir.join("truth/trajectory.csv")).unwrap();
        assert_eq!(csv.lines().count(), t.truth.ground.steps.len() + 1);
        let trial: serde_json::Value =
            serde_json::from_slice(&std::fs::read(tdir.join("truth/trial.json")).unwrap()).unwrap();
        assert_eq!(trial["outcome"]["kind"], "completed");
    }
}
