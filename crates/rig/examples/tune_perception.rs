//! The sweep that chose perception's foreground and contact defaults, on the
//! **tuning set** only (issue #14: thresholds are fixed on one seed range
//! and scored on another with `afford score-perception`, whose default
//! seeds 100..110 are the test set).
//!
//! Every trial is simulated once and perceived under each setting of the
//! grid below; per setting and rig it prints the failures, the median
//! segmentation IoU and the share of trials at IoU ≥ 0.8, the object
//! cloud's purity (median and 5th percentile), the median final-position
//! error and the share of contacts within ±3 frames, and
//! writes every row to `<out>/sweep.csv`.
//!
//! ```text
//! cargo run --release -p afford-rig --example tune_perception -- \
//!     [--scene scenes/katana.toml]... [--seeds 0..5] [--video-size 320x240] \
//!     [--sensors realistic] [--grid coarse|fine|segmentation|background|graphcut|after|depth-contact|link|motion-onset|hull|components|sigma|background-term|min-region] [--out out/tune] [--threads 2]
//! ```

use std::io::Write;

use afford_perception::perceive::PerceiveParams;
use afford_perception::segment::{ClusterOutliers, ExpectedScope, SegmentParams};
use afford_perception::tracking::foreground::{ForegroundParams, ShadowParams};
use afford_rig::perception_score::{csv_row, plan, score_trial_under, summarise, ScoreTrial, TrialScore, CSV_HEADER};
use afford_sim::scene::{Scene, Sensors};
use rayon::prelude::*;

/// One setting of the grid: a name and the perception parameters.
/// `coarse`: Alg. 7 as printed, the value-weighted saturation alone, and
/// shadow suppression at two ratios and two hue tolerances, each at two
/// contact jumps; `fine`: the shadow ratio between and around the coarse
/// grid's best per rig, at the better hue tolerance and the smaller jump.
fn grid(which: &str) -> Vec<(String, PerceiveParams)> {
    let with = |fg: ForegroundParams, relative_jump: f64| {
        let mut p = PerceiveParams::default();
        p.colour_tracking.foreground = fg;
        p.contact.foreground = fg;
        p.contact.relative_jump = relative_jump;
        p
    };
    let shadow = |min_ratio: f32, hue: f32| ForegroundParams {
        shadows: Some(ShadowParams {
            min_ratio,
            hue,
            ..Default::default()
        }),
        ..Default::default()
    };
    let no_shadows = ForegroundParams {
        shadows: None,
        ..Default::default()
    };
    if which == "segmentation" {
        // Both rigs' segmentation: the object cluster's outlier removal off,
        // and at three radii and three shares.
        let seg = |outliers: Option<ClusterOutliers>| {
            let mut p = PerceiveParams::default();
            p.katana_segmentation.outliers = outliers;
            p.kuka_segmentation.outliers = outliers;
            p
        };
        let mut out = vec![("outliers kept".to_string(), seg(None))];
        for (radius, min_share) in [
            (0.02, 0.25),
            (0.03, 0.25),
            (0.03, 0.10),
            (0.03, 0.50),
            (0.03, 0.75),
            (0.03, 1.0),
            (0.05, 0.25),
        ] {
            out.push((
                format!("outliers r {radius:.2} share {min_share:.2}"),
                seg(Some(ClusterOutliers { radius, min_share })),
            ));
        }
        return out;
    }
    if which == "min-region" {
        // Both rigs' smallest candidate region (step 3a): Alg. 6's speck
        // removal at 30 points (default) and below, which keeps the sparse
        // depth a block matcher finds on a textureless face.
        let mut out = Vec::new();
        for n in [30usize, 10, 5, 1] {
            let mut p = PerceiveParams::default();
            p.katana_segmentation.min_region_points = n;
            p.kuka_segmentation.min_region_points = n;
            out.push((format!("regions of ≥ {n} points"), p));
        }
        return out;
    }
    if which == "graphcut" {
        // The Katana graph cut's histogram data term (μ), whose seeds from
        // block-matched stereo cover less of the object than ideal depth's.
        let mut out = Vec::new();
        for mu in [0.0, 0.1, 0.3, 1.0] {
            let mut p = PerceiveParams::default();
            p.katana_segmentation.graph_cut.data_weight = mu;
            out.push((format!("graph cut data weight {mu:.1}"), p));
        }
        return out;
    }
    if which == "after" {
        // KUKA's after-push segmentation: as the before frame, and expecting
        // the tracked model in the border regions only or everywhere, at
        // three radii.
        let off = PerceiveParams {
            after_from_tracker: false,
            ..Default::default()
        };
        let mut out = vec![("after as before".to_string(), off)];
        for (scope, name) in [
            (ExpectedScope::BorderRegions, "border regions"),
            (ExpectedScope::Everywhere, "everywhere"),
        ] {
            for radius in [0.006, 0.01, 0.015] {
                let mut p = PerceiveParams::default();
                p.kuka_segmentation.expected_scope = scope;
                p.kuka_segmentation.expected_radius = radius;
                out.push((format!("expecting, {name}, {:.0} mm", radius * 1000.0), p));
            }
        }
        return out;
    }
    if which == "link" {
        // Both rigs' pixel-grid linking (step 3a): the 8-neighbours, and
        // across gaps of one and two pixels; contact by the explosion test
        // alone, as when the neighbourhood was chosen (before the
        // motion-onset fallback, crate README).
        return [1, 2, 3]
            .into_iter()
            .map(|radius| {
                let mut p = PerceiveParams::default();
                p.contact.motion_onset = None;
                p.katana_segmentation.link_neighbourhood = radius;
                p.kuka_segmentation.link_neighbourhood = radius;
                (format!("link neighbourhood {radius} px"), p)
            })
            .collect();
    }
    if which == "background-term" {
        // The Katana graph cut's background-difference data term (μ_B): the
        // Bumblebee's image of the empty scene decides the pixels stereo
        // left without depth (the book's plain cover).
        let mut out = Vec::new();
        for mu in [0.0, 0.1, 0.3, 1.0, 3.0] {
            let mut p = PerceiveParams::default();
            p.katana_segmentation.graph_cut.background_weight = mu;
            out.push((format!("graph cut background weight {mu:.1}"), p));
        }
        return out;
    }
    if which == "sigma" {
        // The Katana graph cut's n-link σ: from each window's own image (the
        // default), and fixed at three values (intensity units).
        let mut out = vec![("graph cut σ from the window".to_string(), PerceiveParams::default())];
        for sigma in [15.0, 30.0, 60.0] {
            let mut p = PerceiveParams::default();
            p.katana_segmentation.graph_cut.sigma = Some(sigma);
            out.push((format!("graph cut σ {sigma:.0}"), p));
        }
        return out;
    }
    if which == "components" {
        // The Katana graph cut's foreground: as it is (Alg. 6), and without
        // its components smaller than a share of the largest.
        let mut out = vec![("the cut's whole foreground".to_string(), PerceiveParams::default())];
        for share in [0.01f32, 0.05, 0.2, 1.0] {
            let mut p = PerceiveParams::default();
            p.katana_segmentation.component_share = Some(share);
            out.push((format!("components ≥ {share:.2} of the largest"), p));
        }
        return out;
    }
    if which == "hull" {
        // Both rigs' graph-cut seeds: the pixels without depth inside the
        // hull of the foreground seeds left to the cut, and made seeds.
        return [false, true]
            .into_iter()
            .map(|hull_fill| {
                let mut p = PerceiveParams::default();
                p.katana_segmentation.hull_fill = hull_fill;
                p.kuka_segmentation.hull_fill = hull_fill;
                (format!("hull fill {}", if hull_fill { "on" } else { "off" }), p)
            })
            .collect();
    }
    if which == "motion-onset" {
        // Contact when the explosion test finds none: no fallback, and the
        // tracked object's motion onset at three distances.
        return [None, Some(0.005), Some(0.01), Some(0.02)]
            .into_iter()
            .map(|motion_onset| {
                let mut p = PerceiveParams::default();
                p.contact.motion_onset = motion_onset;
                let name = match motion_onset {
                    None => "no motion-onset fallback".to_string(),
                    Some(d) => format!("motion onset > {:.0} mm", d * 1000.0),
                };
                (name, p)
            })
            .collect();
    }
    if which == "depth-contact" {
        // KUKA's contact test on the RGB-D video: colour only, and with the
        // depth change at three thresholds.
        return [None, Some(0.005), Some(0.01), Some(0.02)]
            .into_iter()
            .map(|depth_change| {
                let mut p = PerceiveParams::default();
                p.contact.depth_change = depth_change;
                let name = match depth_change {
                    None => "contact on colour only".to_string(),
                    Some(d) => format!("contact on colour + depth change > {:.0} mm", d * 1000.0),
                };
                (name, p)
            })
            .collect();
    }
    if which == "background" {
        // Both rigs' static-scene removal against the background depth: the
        // defaults, off, and the pixel itself only (the tolerance each rig's).
        let bg = |f: &dyn Fn(&mut SegmentParams)| {
            let mut p = PerceiveParams::default();
            f(&mut p.katana_segmentation);
            f(&mut p.kuka_segmentation);
            p
        };
        return vec![
            ("background radius 2 (default)".into(), PerceiveParams::default()),
            ("background off".into(), bg(&|s| s.background_depth = None)),
            (
                "background radius 0".into(),
                bg(&|s| {
                    if let Some(b) = s.background_depth.as_mut() {
                        b.radius = 0;
                    }
                }),
            ),
        ];
    }
    if which == "fine" {
        let mut out = vec![("no shadows, jump 1.0".into(), with(no_shadows, 1.0))];
        for min_ratio in [0.30, 0.35, 0.45] {
            out.push((
                format!("shadow a {min_ratio:.2} h 0.04, jump 1.0"),
                with(shadow(min_ratio, 0.04), 1.0),
            ));
        }
        out.push(("shadow a 0.30 h 0.04, jump 0.8".into(), with(shadow(0.30, 0.04), 0.8)));
        return out;
    }
    vec![
        ("as printed, jump 1.5".into(), with(ForegroundParams::as_printed(), 1.5)),
        ("no shadows, jump 1.5".into(), with(no_shadows, 1.5)),
        ("shadow a 0.30 h 0.08, jump 1.5".into(), with(shadow(0.30, 0.08), 1.5)),
        ("shadow a 0.30 h 0.04, jump 1.5".into(), with(shadow(0.30, 0.04), 1.5)),
        ("shadow a 0.45 h 0.08, jump 1.5".into(), with(shadow(0.45, 0.08), 1.5)),
        ("shadow a 0.45 h 0.04, jump 1.5".into(), with(shadow(0.45, 0.04), 1.5)),
        ("shadow a 0.30 h 0.08, jump 1.0".into(), with(shadow(0.30, 0.08), 1.0)),
        ("shadow a 0.45 h 0.04, jump 1.0".into(), with(shadow(0.45, 0.04), 1.0)),
    ]
}

fn parse_range(s: &str) -> Vec<u64> {
    match s.split_once("..") {
        Some((a, b)) => (a.parse().expect("seed")..b.parse().expect("seed")).collect(),
        None => s.split(',').map(|x| x.parse().expect("seed")).collect(),
    }
}

fn main() {
    let mut scenes = Vec::new();
    let mut seeds = parse_range("0..5");
    let mut size = (320, 240);
    let mut sensors = Sensors::Realistic;
    let mut out = std::path::PathBuf::from("out/tune");
    let mut threads = 0;
    let mut objects: Option<Vec<String>> = None;
    let mut which = String::from("coarse");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut v = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--scene" => scenes.push(v()),
            "--seeds" => seeds = parse_range(&v()),
            "--video-size" => {
                let s = v();
                let (w, h) = s.split_once('x').expect("WIDTHxHEIGHT");
                size = (w.parse().expect("width"), h.parse().expect("height"));
            }
            "--sensors" => sensors = Sensors::parse(&v()).expect("realistic or ideal"),
            "--out" => out = v().into(),
            "--threads" => threads = v().parse().expect("threads"),
            "--grid" => which = v(),
            "--objects" => objects = Some(v().split(',').map(String::from).collect()),
            other => panic!("unknown argument {other}"),
        }
    }
    if scenes.is_empty() {
        scenes = vec!["scenes/katana.toml".into(), "scenes/kuka.toml".into()];
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .expect("thread pool");
    std::fs::create_dir_all(&out).expect("output folder");
    let grid = grid(&which);
    let settings: Vec<PerceiveParams> = grid.iter().map(|(_, p)| *p).collect();
    let mut csv = std::fs::File::create(out.join("sweep.csv")).expect("sweep.csv");
    writeln!(csv, "setting,{CSV_HEADER}").unwrap();
    for path in &scenes {
        let mut scene = Scene::load(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        scene.sensors = sensors;
        let mut trials: Vec<ScoreTrial> = plan(&scene, &seeds).expect("plan");
        if let Some(o) = &objects {
            trials.retain(|t| o.contains(&t.object));
        }
        eprintln!("{}: {} trials × {} settings", scene.name, trials.len(), grid.len());
        let rows: Vec<Vec<TrialScore>> = trials
            .par_iter()
            .map(|t| score_trial_under(&scene, t, Some(size), &settings).expect("trial"))
            .collect();
        for (k, (name, _)) in grid.iter().enumerate() {
            let col: Vec<TrialScore> = rows.iter().map(|r| r[k].clone()).collect();
            for r in &col {
                writeln!(csv, "\"{name}\",{}", csv_row(r)).unwrap();
            }
            let s = summarise(&col);
            println!(
                "{:<8} {:<40} failures {:>3}/{:<3} IoU median {:.3}  IoU ≥ 0.8 {:>5.1} %  after-push IoU median {:.3}  cloud purity median {:.3} p5 {:.3}  final error median {:>5.2} cm  contact ±3 {:>5.1} %",
                scene.name,
                name,
                s.failures,
                s.trials,
                s.iou_median.unwrap_or(f64::NAN),
                100.0 * s.iou_at_least_080.unwrap_or(f64::NAN),
                s.after_iou_median.unwrap_or(f64::NAN),
                s.purity_median.unwrap_or(f64::NAN),
                s.purity_p5.unwrap_or(f64::NAN),
                100.0 * s.final_median.unwrap_or(f64::NAN),
                100.0 * s.contact_within_3.unwrap_or(f64::NAN),
            );
        }
    }
}
