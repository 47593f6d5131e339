//! Alg. 6 (Sec. 6.2.1.1) on rendered pre-push frames of every catalogue
//! object of both rigs, scored against the simulator's instance masks. The
//! ground truth (masks, table plane z = 0) is used here only to score.

use std::sync::OnceLock;

use afford_perception::cloud::{DepthImage, Intrinsics, Rigid};
use afford_perception::graphcut::ImageRef;
use afford_perception::segment::{segment, Frame, Mode, SegmentParams, Segmentation};
use afford_perception::shape2d::BinaryMask;
use afford_sim::capture::{render_pre_push, PrePush};
use afford_sim::trial::TrialRequest;

/// Instance id of the object in the simulator's masks.
const OBJECT_ID: u8 = 4;
/// Seed of the rendered frames (jitter and sensor noise).
const RENDER_SEED: u64 = 5;

struct Rendered {
    scene: &'static str,
    object: String,
    pre: PrePush,
}

/// Pre-push frames of every object listed in the scene file, rendered once.
fn rendered(scene: &'static str) -> &'static [Rendered] {
    static KATANA: OnceLock<Vec<Rendered>> = OnceLock::new();
    static KUKA: OnceLock<Vec<Rendered>> = OnceLock::new();
    let cell = if scene == "katana" { &KATANA } else { &KUKA };
    cell.get_or_init(|| {
        let s = crate::common::ideal_scene(scene);
        s.objects
            .iter()
            .map(|object| {
                let req = TrialRequest {
                    object: object.clone(),
                    pose: None,
                    push: None,
                    seed: RENDER_SEED,
                };
                Rendered {
                    scene,
                    object: object.clone(),
                    pre: render_pre_push(&s, &req).expect("render"),
                }
            })
            .collect()
    })
}

struct Inputs {
    depth: DepthImage,
    k: Intrinsics,
    cam: Rigid,
}

fn inputs(f: &afford_sim::sensor::Frames) -> Inputs {
    let (depth, k, cam) = crate::common::sensor_inputs(f);
    Inputs { depth, k, cam }
}

fn run(r: &Rendered, params: &SegmentParams) -> (afford_perception::Result<Segmentation>, BinaryMask) {
    let f = r.pre.frames.iter().find(|f| f.depth.is_some()).expect("depth camera");
    let inp = inputs(f);
    let image = match (&f.intensity, &f.colour) {
        (Some(g), _) => ImageRef::Gray(g),
        (None, Some(c)) => ImageRef::Rgb(c),
        _ => panic!("no image"),
    };
    let frame = Frame {
        depth: &inp.depth,
        intrinsics: &inp.k,
        camera_to_table: &inp.cam,
        image: Some(image),
        field_of_view: None,
        background: None,
        background_image: None,
    };
    let m = r
        .pre
        .truth
        .masks
        .iter()
        .find(|m| m.camera == f.camera.name)
        .expect("mask");
    let truth = BinaryMask::new(m.width, m.height, m.data.iter().map(|&v| v == OBJECT_ID).collect()).unwrap();
    (segment(&frame, params), truth)
}

fn iou(a: &BinaryMask, b: &BinaryMask) -> f64 {
    let inter = a.data.iter().zip(&b.data).filter(|(x, y)| **x && **y).count();
    let union = a.data.iter().zip(&b.data).filter(|(x, y)| **x || **y).count();
    inter as f64 / union.max(1) as f64
}

/// Fraction of the object cloud's points whose pixel is on the object.
fn cloud_precision(seg: &Segmentation, truth: &BinaryMask) -> f64 {
    let on = seg
        .object
        .pixels
        .iter()
        .filter(|[u, v]| truth.data[(v * truth.width + u) as usize])
        .count();
    on as f64 / seg.object.len().max(1) as f64
}

struct Row {
    scene: &'static str,
    object: String,
    mode: Mode,
    iou: f64,
    iou_eroded: f64,
    precision: f64,
    normal_deg: f64,
    object_points: usize,
    rejected: usize,
    ms: f64,
}

fn score(scene: &'static str, params: &SegmentParams) -> Vec<Row> {
    rendered(scene)
        .iter()
        .map(|r| {
            let t = std::time::Instant::now();
            let (seg, truth) = run(r, params);
            let ms = t.elapsed().as_secs_f64() * 1e3;
            let s = seg.unwrap_or_else(|e| panic!("{scene} {}: {e}", r.object));
            if let Some(dir) = std::env::var_os("AFFORD_SEG_DUMP") {
                dump(std::path::Path::new(&dir), r, params.mode, &s.mask, &truth);
            }
            Row {
                scene: r.scene,
                object: r.object.clone(),
                mode: params.mode,
                iou: iou(&s.mask, &truth),
                iou_eroded: iou(&s.eroded_mask, &truth),
                precision: cloud_precision(&s, &truth),
                normal_deg: s.plane.angle_to([0.0, 0.0, 1.0]).to_degrees(),
                object_points: s.object.len(),
                rejected: s.rejected_regions,
                ms,
            }
        })
        .collect()
}

/// Debug aid: with `AFFORD_SEG_DUMP=DIR`, writes the image with true
/// positives green, false positives red and false negatives blue.
fn dump(dir: &std::path::Path, r: &Rendered, mode: Mode, mask: &BinaryMask, truth: &BinaryMask) {
    let f = r.pre.frames.iter().find(|f| f.depth.is_some()).unwrap();
    let mut img = match (&f.intensity, &f.colour) {
        (Some(g), _) => image::DynamicImage::ImageLuma8(g.clone()).to_rgb8(),
        (None, Some(c)) => c.clone(),
        _ => return,
    };
    for (i, (m, t)) in mask.data.iter().zip(&truth.data).enumerate() {
        let (x, y) = (i as u32 % mask.width, i as u32 / mask.width);
        let c = match (m, t) {
            (true, true) => [0, 200, 0],
            (true, false) => [255, 0, 0],
            (false, true) => [0, 0, 255],
            _ => continue,
        };
        let p = img.get_pixel_mut(x, y);
        for (x, c) in p.0.iter_mut().zip(c) {
            *x = ((*x as u16 + c as u16) / 2) as u8;
        }
    }
    std::fs::create_dir_all(dir).unwrap();
    let name = format!("{}_{}_{mode:?}.png", r.scene, r.object.replace('/', "_"));
    img.save(dir.join(name)).unwrap();
}

fn print(rows: &[Row]) {
    eprintln!(
        "{:<7} {:<20} {:<13} {:>9} {:>9} {:>9} {:>9} {:>7} {:>8} {:>6}",
        "scene", "object", "mode", "IoU Y_FI", "IoU M_FI", "cloud p", "normal°", "points", "rejected", "ms"
    );
    for r in rows {
        eprintln!(
            "{:<7} {:<20} {:<13} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>7} {:>8} {:>6.1}",
            r.scene,
            r.object,
            format!("{:?}", r.mode),
            r.iou,
            r.iou_eroded,
            r.precision,
            r.normal_deg,
            r.object_points,
            r.rejected,
            r.ms
        );
    }
}

/// Alg. 6 on every catalogue object of both rigs: the Katana Bumblebee's
/// greyscale intensity + stereo depth, the KUKA Kinect's RGB + depth. Both
/// the graph cut's foreground `Y_FI` and its erosion `M_FI` reach IoU 0.9
/// against the instance mask; the object cloud lies on the object; the table
/// normal is within 1°.
#[test]
fn alg6_segments_every_catalogue_object_on_both_rigs() {
    let mut rows = score("katana", &SegmentParams::katana());
    rows.extend(score("kuka", &SegmentParams::kuka()));
    print(&rows);
    for r in &rows {
        let id = format!("{} {}", r.scene, r.object);
        assert!(r.iou >= 0.9, "{id}: IoU of Y_FI {}", r.iou);
        assert!(r.iou_eroded >= 0.9, "{id}: IoU of M_FI {}", r.iou_eroded);
        assert!(r.precision >= 0.99, "{id}: object cloud precision {}", r.precision);
        assert!(r.normal_deg < 1.0, "{id}: table normal {}°", r.normal_deg);
        // The arm is in view on both rigs and is rejected at the image border.
        assert!(r.rejected >= 1, "{id}: no region rejected at the border");
    }
}

/// The KUKA path of the thesis (PCL's dominant-plane segmentation, no graph
/// cut). Its mask is the cluster's pixels: it misses the object's outline,
/// where the Kinect has no depth (both sides of a depth edge), and the bottom
/// centimetre of the sides (table-plane points), so its IoU is lower than
/// Alg. 6's: 0.89–0.97 on the catalogue. Asserted: IoU ≥ 0.85, and an object
/// cloud on the object.
#[test]
fn kuka_dominant_plane_path_segments_every_kuka_object() {
    let rows = score(
        "kuka",
        &SegmentParams {
            mode: Mode::DominantPlane,
            ..SegmentParams::kuka()
        },
    );
    print(&rows);
    for r in &rows {
        let id = format!("{} {}", r.scene, r.object);
        assert!(r.iou >= 0.85, "{id}: IoU {}", r.iou);
        assert!(r.precision >= 0.99, "{id}: object cloud precision {}", r.precision);
        assert!(r.normal_deg < 1.0, "{id}: table normal {}°", r.normal_deg);
    }
}

/// Without the border rule the largest cluster above the table in the
/// Katana frames is the arm, not the object: the rule is what handles it.
#[test]
fn katana_arm_is_rejected_by_the_border_rule() {
    let r = rendered("katana").iter().find(|r| r.object == "pepsi_can").unwrap();
    let no_rule = SegmentParams {
        border_margin: None,
        ..SegmentParams::katana()
    };
    let (seg, truth) = run(r, &no_rule);
    let bad = seg.map_or(0.0, |s| iou(&s.mask, &truth));
    let (seg, truth) = run(r, &SegmentParams::katana());
    let good = iou(&seg.unwrap().mask, &truth);
    eprintln!("katana pepsi_can: IoU {good:.4} with the border rule, {bad:.4} without");
    assert!(bad < 0.5 && good > 0.9, "with {good}, without {bad}");
}

/// Deterministic given the RANSAC seed; another seed gives the same mask here.
#[test]
fn segmentation_is_deterministic() {
    let r = rendered("kuka").iter().find(|r| r.object == "handball").unwrap();
    let p = SegmentParams {
        mode: Mode::GraphCut,
        ..SegmentParams::kuka()
    };
    let a = run(r, &p).0.unwrap();
    let b = run(r, &p).0.unwrap();
    assert_eq!(a, b);
    let mut p2 = p;
    p2.ransac.seed = 99;
    let c = run(r, &p2).0.unwrap();
    assert!(c.plane.angle_to(a.plane.normal).to_degrees() < 0.05);
    assert_eq!(c.mask, a.mask);
}

/// Every pose of every object, two render seeds (216 frames, ~30 s):
/// `cargo test -p afford-perception --release --test it segmentation:: -- --ignored`.
/// Measured: Y_FI IoU ≥ 0.958 everywhere (M_FI ≥ 0.875: eroding thin
/// objects seen edge-on by the Kinect costs more).
#[test]
#[ignore]
fn alg6_segments_every_pose() {
    let mut worst: (f64, String) = (1.0, String::new());
    for scene in ["katana", "kuka"] {
        let s = crate::common::ideal_scene(scene);
        let params = SegmentParams {
            mode: Mode::GraphCut,
            ..if scene == "katana" {
                SegmentParams::katana()
            } else {
                SegmentParams::kuka()
            }
        };
        for object in &s.objects {
            for pose in s.poses.keys() {
                for seed in [1u64, 2] {
                    let req = TrialRequest {
                        object: object.clone(),
                        pose: Some(pose.clone()),
                        push: None,
                        seed,
                    };
                    let r = Rendered {
                        scene,
                        object: format!("{object}/{pose}/{seed}"),
                        pre: render_pre_push(&s, &req).expect("render"),
                    };
                    let (seg, truth) = run(&r, &params);
                    let seg = seg.unwrap_or_else(|e| panic!("{scene} {}: {e}", r.object));
                    let (i, ie) = (iou(&seg.mask, &truth), iou(&seg.eroded_mask, &truth));
                    eprintln!("{scene} {:<45} IoU Y_FI {i:.4} M_FI {ie:.4}", r.object);
                    if i < worst.0 {
                        worst = (i, format!("{scene} {}", r.object));
                    }
                    assert!(seg.plane.angle_to([0.0, 0.0, 1.0]).to_degrees() < 1.0);
                }
            }
        }
    }
    eprintln!("worst IoU of Y_FI: {:.4} ({})", worst.0, worst.1);
    assert!(worst.0 >= 0.9, "worst IoU {} ({})", worst.0, worst.1);
}
