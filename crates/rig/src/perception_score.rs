//! Perception scored against the simulator's ground truth, trial by trial:
//! what `afford score-perception` measures and `crates/perception/README.md`
//! reports.
//!
//! Each trial is simulated, its sensor data handed to perception exactly as
//! a campaign does ([`crate::observe::recording`]), and only then is the
//! ground truth read, to score what perception produced:
//!
//! * **IoU** of the pre-push object mask (Alg. 6) with the simulator's
//!   instance mask of the object in the segmented camera's `before` frame;
//! * **cloud purity**: the share of the pre-push object cloud's points (the
//!   range data the 3-D features are computed from) whose pixels are the
//!   object's in that instance mask — the mask's IoU does not see arm
//!   points that the cluster took in over the object's own pixels;
//! * **centroid RMSE** of the tracked trajectory against the true object
//!   position at each tracked frame's time, and the **final-position
//!   error** at the last tracked frame;
//! * the **contact-frame error**: the detected contact frame minus the
//!   first video frame at or after the true start of arm–object contact;
//! * **failures**: trials perception could not perceive (no object, object
//!   lost, no contact) and why.
//!
//! Trials are scored in parallel and consumed in order, so the same
//! settings give the same rows on any thread count.

use afford_perception::perceive::{perceive_recording, PerceiveParams, TrialPerception};
use afford_sim::capture::{run_trial, CaptureOptions, Trial};
use afford_sim::scene::Scene;
use afford_sim::trial::{GroundTruth, TrialRequest};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Result, RigError};
use crate::observe::recording;
use crate::plan::{CampaignSpec, Overrides};

/// Instance id of the object in the simulator's masks.
const OBJECT_ID: u8 = 4;

/// One trial to score.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScoreTrial {
    /// Catalogue object.
    pub object: String,
    /// Pose name.
    pub pose: String,
    /// Push name.
    pub push: String,
    /// Seed of the jitter and the sensor noise.
    pub seed: u64,
}

/// Every object of the scene's campaign in each of its campaign poses, one
/// trial per seed (pushes cycled over the seeds, as a campaign cycles them).
pub fn plan(scene: &Scene, seeds: &[u64]) -> Result<Vec<ScoreTrial>> {
    let spec = CampaignSpec::from_scene(scene, &Overrides::default())?;
    let mut out = Vec::new();
    for o in &spec.objects {
        for pose in &o.poses {
            for (i, &seed) in seeds.iter().enumerate() {
                out.push(ScoreTrial {
                    object: o.name.clone(),
                    pose: pose.clone(),
                    push: spec.pushes[i % spec.pushes.len()].clone(),
                    seed,
                });
            }
        }
    }
    Ok(out)
}

/// What one trial scored. Distances in metres; `None` where the measure
/// does not apply (perception failed, or the arm never touched the object).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialScore {
    /// Scene name.
    pub scene: String,
    /// Object.
    pub object: String,
    /// Pose.
    pub pose: String,
    /// Push.
    pub push: String,
    /// Seed.
    pub seed: u64,
    /// Video width × height.
    pub video: String,
    /// `realistic` or `ideal`.
    pub sensors: String,
    /// The simulator's outcome (`completed`, `left_table`, …).
    pub outcome: String,
    /// Pre-push mask IoU.
    pub iou: Option<f64>,
    /// After-push mask IoU (the rigs that segment the `after` frame: KUKA).
    pub after_iou: Option<f64>,
    /// Share of the pre-push object cloud's points on the object's true pixels.
    pub cloud_purity: Option<f64>,
    /// Centroid RMSE over the tracked frames (m).
    pub centroid_rmse: Option<f64>,
    /// Position error at the last tracked frame (m).
    pub final_error: Option<f64>,
    /// Detected contact frame.
    pub contact_frame: Option<usize>,
    /// First video frame at or after the true contact start.
    pub true_contact_frame: Option<usize>,
    /// `contact_frame − true_contact_frame`.
    pub contact_error: Option<i64>,
    /// Why perception failed, if it did.
    pub failure: Option<String>,
    /// Seconds of simulation and rendering.
    pub simulate_s: f64,
    /// Seconds of perception.
    pub perceive_s: f64,
    /// Convex area of the pre-push mask over that of the true mask (O2a
    /// of the two, Sec. 6.2.1.2; 1 is right): how far specks the IoU
    /// hardly sees spread the mask's hull.
    pub convex_area_ratio: Option<f64>,
}

/// How trials are run.
#[derive(Debug, Clone)]
pub struct ScoreOptions {
    /// Video resolution (`None`: the camera's own).
    pub video_size: Option<(u32, u32)>,
    /// Perception settings.
    pub perception: PerceiveParams,
}

/// True position of the object at time `t`, linearly interpolated between
/// physics steps.
pub fn truth_at(g: &GroundTruth, t: f64) -> Option<[f64; 3]> {
    let s = &g.steps;
    let p = |r: &afford_sim::trial::StepRecord| r.position.map(|x| x as f64);
    let first = s.first()?;
    let i = s.partition_point(|r| (r.t as f64) < t);
    if i == 0 {
        return Some(p(first));
    }
    if i >= s.len() {
        return s.last().map(p);
    }
    let (a, b) = (&s[i - 1], &s[i]);
    let w = (t - a.t as f64) / ((b.t - a.t) as f64).max(1e-12);
    let (pa, pb) = (p(a), p(b));
    Some([0, 1, 2].map(|k| pa[k] * (1.0 - w) + pb[k] * w))
}

fn iou(p: &TrialPerception, trial: &Trial) -> Option<f64> {
    mask_iou(&p.before.mask, &trial.truth.before_masks, &p.camera)
}

fn convex_area_ratio(p: &TrialPerception, trial: &Trial) -> Option<f64> {
    use afford_perception::shape2d::{shape2d, BinaryMask};
    let truth = trial.truth.before_masks.iter().find(|m| m.camera == p.camera)?;
    let t = BinaryMask::new(
        truth.width,
        truth.height,
        truth.data.iter().map(|&id| id == OBJECT_ID).collect(),
    )
    .ok()?;
    let (a, b) = (shape2d(&p.before.mask).ok()?, shape2d(&t).ok()?);
    (b.convex_area > 0.0).then(|| a.convex_area / b.convex_area)
}

fn cloud_purity(p: &TrialPerception, trial: &Trial) -> Option<f64> {
    let truth = trial.truth.before_masks.iter().find(|m| m.camera == p.camera)?;
    let pixels = &p.before.object.pixels;
    if pixels.is_empty() {
        return None;
    }
    let on = pixels
        .iter()
        .filter(|&&[u, v]| {
            u < truth.width && v < truth.height && truth.data[(v * truth.width + u) as usize] == OBJECT_ID
        })
        .count();
    Some(on as f64 / pixels.len() as f64)
}

fn after_iou(p: &TrialPerception, trial: &Trial) -> Option<f64> {
    mask_iou(&p.after.as_ref()?.mask, &trial.truth.after_masks, &p.camera)
}

fn mask_iou(
    mask: &afford_perception::shape2d::BinaryMask,
    masks: &[afford_sim::capture::InstanceMask],
    camera: &str,
) -> Option<f64> {
    let truth = masks.iter().find(|m| m.camera == camera)?;
    if mask.width != truth.width || mask.height != truth.height {
        return None;
    }
    let (mut inter, mut union) = (0usize, 0usize);
    for (&a, &id) in mask.data.iter().zip(&truth.data) {
        let b = id == OBJECT_ID;
        inter += (a && b) as usize;
        union += (a || b) as usize;
    }
    (union > 0).then(|| inter as f64 / union as f64)
}

fn true_contact_frame(trial: &Trial) -> Option<usize> {
    let (c0, _) = trial.truth.ground.contact_interval?;
    trial.sensors.video.iter().position(|f| f.t >= c0 - 1e-4)
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Simulates, perceives and scores one trial.
pub fn score_trial(scene: &Scene, t: &ScoreTrial, opts: &ScoreOptions) -> Result<TrialScore> {
    let mut scores = score_trial_under(scene, t, opts.video_size, std::slice::from_ref(&opts.perception))?;
    Ok(scores.remove(0))
}

/// Simulates one trial once and perceives and scores it under each of
/// `settings` (one row per setting, in order): what a sweep over
/// perception's thresholds needs, at the cost of one simulation per trial.
pub fn score_trial_under(
    scene: &Scene,
    t: &ScoreTrial,
    video_size: Option<(u32, u32)>,
    settings: &[PerceiveParams],
) -> Result<Vec<TrialScore>> {
    let start = std::time::Instant::now();
    let req = TrialRequest {
        object: t.object.clone(),
        pose: Some(t.pose.clone()),
        push: Some(t.push.clone()),
        seed: t.seed,
    };
    let capture = CaptureOptions {
        video_size,
        ..CaptureOptions::default()
    };
    let trial = run_trial(scene, &req, &capture)?;
    let simulate_s = start.elapsed().as_secs_f64();
    let name = format!("{} {} seed {}", t.object, t.pose, t.seed);
    let rec = recording(&name, &trial.sensors)?;
    let mut out = Vec::with_capacity(settings.len());
    for params in settings {
        let start = std::time::Instant::now();
        let perceived = perceive_recording(&rec, params);
        let perceive_s = start.elapsed().as_secs_f64();
        out.push(score_perceived(scene, t, &trial, perceived, simulate_s, perceive_s));
    }
    Ok(out)
}

/// Scores one perception result against the trial's ground truth.
fn score_perceived(
    scene: &Scene,
    t: &ScoreTrial,
    trial: &Trial,
    perceived: afford_perception::Result<TrialPerception>,
    simulate_s: f64,
    perceive_s: f64,
) -> TrialScore {
    // Ground truth from here on: scoring only.
    let g = &trial.truth.ground;
    let video = trial
        .sensors
        .video
        .first()
        .map(|f| format!("{}x{}", f.camera.intrinsics.width, f.camera.intrinsics.height))
        .unwrap_or_else(|| "none".into());
    let true_contact = true_contact_frame(trial);
    let mut s = TrialScore {
        scene: scene.name.clone(),
        object: t.object.clone(),
        pose: t.pose.clone(),
        push: t.push.clone(),
        seed: t.seed,
        video,
        sensors: scene.sensors.name().into(),
        outcome: serde_json::to_value(g.outcome)
            .ok()
            .and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(str::to_string))
            .unwrap_or_else(|| format!("{:?}", g.outcome)),
        iou: None,
        after_iou: None,
        cloud_purity: None,
        centroid_rmse: None,
        final_error: None,
        contact_frame: None,
        true_contact_frame: true_contact,
        contact_error: None,
        failure: None,
        simulate_s,
        perceive_s,
        convex_area_ratio: None,
    };
    match perceived {
        Err(e) => s.failure = Some(e.to_string()),
        Ok(p) => {
            s.iou = iou(&p, trial);
            s.after_iou = after_iou(&p, trial);
            s.cloud_purity = cloud_purity(&p, trial);
            s.convex_area_ratio = convex_area_ratio(&p, trial);
            let errors: Vec<f64> = p
                .trajectory
                .points
                .iter()
                .filter_map(|q| truth_at(g, q.t).map(|x| distance(q.position, x)))
                .collect();
            if !errors.is_empty() {
                s.centroid_rmse = Some((errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt());
                s.final_error = errors.last().copied();
            }
            s.contact_frame = Some(p.contact_frame);
            s.contact_error = true_contact.map(|c| p.contact_frame as i64 - c as i64);
        }
    }
    s
}

/// Scores `trials` on `threads` workers (0: one per core), calling
/// `on_trial` with each row as soon as it and every row before it are done
/// (the command line appends it to its CSV there).
pub fn score_all(
    scene: &Scene,
    trials: &[ScoreTrial],
    opts: &ScoreOptions,
    threads: usize,
    on_trial: &mut dyn FnMut(&TrialScore),
) -> Result<Vec<TrialScore>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| RigError::Usage(format!("cannot start {threads} worker threads: {e}")))?;
    let chunk = pool.current_num_threads().max(1) * 2;
    let mut out = Vec::with_capacity(trials.len());
    for batch in trials.chunks(chunk) {
        let scored: Vec<Result<TrialScore>> =
            pool.install(|| batch.par_iter().map(|t| score_trial(scene, t, opts)).collect());
        for s in scored {
            let s = s?;
            on_trial(&s);
            out.push(s);
        }
    }
    Ok(out)
}

/// Header of the per-trial CSV.
pub const CSV_HEADER: &str =
    "scene,object,pose,push,seed,video,sensors,outcome,iou,after_iou,cloud_purity,centroid_rmse_m,final_error_m,\
contact_frame,true_contact_frame,contact_error_frames,failure,simulate_s,perceive_s,convex_area_ratio\n";

fn opt<T: std::fmt::Display>(v: &Option<T>) -> String {
    v.as_ref().map(|x| x.to_string()).unwrap_or_default()
}

fn quoted(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

/// One CSV row (ends with a newline).
pub fn csv_row(s: &TrialScore) -> String {
    let f = |v: &Option<f64>| v.map(|x| format!("{x:.6}")).unwrap_or_default();
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3},{:.3},{}\n",
        s.scene,
        s.object,
        s.pose,
        s.push,
        s.seed,
        s.video,
        s.sensors,
        s.outcome,
        f(&s.iou),
        f(&s.after_iou),
        f(&s.cloud_purity),
        f(&s.centroid_rmse),
        f(&s.final_error),
        opt(&s.contact_frame),
        opt(&s.true_contact_frame),
        opt(&s.contact_error),
        quoted(s.failure.as_deref().unwrap_or("")),
        s.simulate_s,
        s.perceive_s,
        f(&s.convex_area_ratio)
    )
}

/// The acceptance figures over a set of scored trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Trials scored.
    pub trials: usize,
    /// Perception failures.
    pub failures: usize,
    /// Median IoU over perceived trials.
    pub iou_median: Option<f64>,
    /// Fraction of perceived trials with IoU ≥ 0.80.
    pub iou_at_least_080: Option<f64>,
    /// 5th percentile of the IoU (the value 95 % of trials reach).
    pub iou_p5: Option<f64>,
    /// Median after-push IoU over the trials that have one (KUKA).
    pub after_iou_median: Option<f64>,
    /// Median cloud purity over perceived trials.
    pub purity_median: Option<f64>,
    /// 5th percentile of the cloud purity (the value 95 % of trials reach).
    pub purity_p5: Option<f64>,
    /// Median centroid RMSE (m).
    pub rmse_median: Option<f64>,
    /// Median final-position error (m).
    pub final_median: Option<f64>,
    /// Fraction of trials with a true contact whose detected contact is
    /// within ±3 frames (failures count as misses).
    pub contact_within_3: Option<f64>,
    /// Failure rate.
    pub failure_rate: f64,
}

fn quantile(v: &mut [f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let pos = q * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    Some(v[lo] + (v[hi] - v[lo]) * (pos - lo as f64))
}

/// Summarises scored trials.
pub fn summarise(rows: &[TrialScore]) -> Summary {
    let mut ious: Vec<f64> = rows.iter().filter_map(|r| r.iou).collect();
    let mut after: Vec<f64> = rows.iter().filter_map(|r| r.after_iou).collect();
    let mut purity: Vec<f64> = rows.iter().filter_map(|r| r.cloud_purity).collect();
    let mut rmse: Vec<f64> = rows.iter().filter_map(|r| r.centroid_rmse).collect();
    let mut fin: Vec<f64> = rows.iter().filter_map(|r| r.final_error).collect();
    let touched: Vec<&TrialScore> = rows.iter().filter(|r| r.true_contact_frame.is_some()).collect();
    let within = touched
        .iter()
        .filter(|r| r.contact_error.is_some_and(|e| e.abs() <= 3))
        .count();
    let failures = rows.iter().filter(|r| r.failure.is_some()).count();
    let at_least = (!ious.is_empty()).then(|| ious.iter().filter(|&&x| x >= 0.80).count() as f64 / ious.len() as f64);
    Summary {
        trials: rows.len(),
        failures,
        iou_median: quantile(&mut ious, 0.5),
        iou_at_least_080: at_least,
        iou_p5: quantile(&mut ious, 0.05),
        after_iou_median: quantile(&mut after, 0.5),
        purity_median: quantile(&mut purity, 0.5),
        purity_p5: quantile(&mut purity, 0.05),
        rmse_median: quantile(&mut rmse, 0.5),
        final_median: quantile(&mut fin, 0.5),
        contact_within_3: (!touched.is_empty()).then(|| within as f64 / touched.len() as f64),
        failure_rate: if rows.is_empty() {
            0.0
        } else {
            failures as f64 / rows.len() as f64
        },
    }
}

/// The summary as a Markdown table row: trials, failures, IoU median, IoU ≥
/// 0.8, after-push IoU median, cloud purity median (5th percentile),
/// centroid RMSE median (cm), final error median (cm), contact ±3.
pub fn summary_row(label: &str, s: &Summary) -> String {
    let pct = |v: Option<f64>| v.map(|x| format!("{:.1} %", 100.0 * x)).unwrap_or_else(|| "–".into());
    let num =
        |v: Option<f64>, scale: f64, d: usize| v.map(|x| format!("{:.*}", d, x * scale)).unwrap_or_else(|| "–".into());
    format!(
        "| {label} | {} | {} ({}) | {} | {} | {} | {} ({}) | {} | {} | {} |",
        s.trials,
        s.failures,
        pct(Some(s.failure_rate)),
        num(s.iou_median, 1.0, 3),
        pct(s.iou_at_least_080),
        num(s.after_iou_median, 1.0, 3),
        num(s.purity_median, 1.0, 3),
        num(s.purity_p5, 1.0, 3),
        num(s.rmse_median, 100.0, 2),
        num(s.final_median, 100.0, 2),
        pct(s.contact_within_3),
    )
}

/// Header of [`summary_row`]'s table.
pub const SUMMARY_HEADER: &str = "| set | trials | failures | IoU median | IoU ≥ 0.80 | after-push IoU median | cloud purity median (5th pct) | centroid RMSE median (cm) | final error median (cm) | contact ±3 frames |\n|---|---|---|---|---|---|---|---|---|---|";

#[cfg(test)]
mod tests {
    use super::*;

    fn row(iou: Option<f64>, contact: Option<i64>, truth: Option<usize>, failure: bool) -> TrialScore {
        TrialScore {
            scene: "s".into(),
            object: "o".into(),
            pose: "p".into(),
            push: "c".into(),
            seed: 0,
            video: "320x240".into(),
            sensors: "ideal".into(),
            outcome: "completed".into(),
            iou,
            after_iou: iou.map(|x| x - 0.1),
            cloud_purity: iou.map(|x| x + 0.05),
            centroid_rmse: iou.map(|_| 0.01),
            final_error: iou.map(|_| 0.02),
            contact_frame: contact.map(|_| 5),
            true_contact_frame: truth,
            contact_error: contact,
            failure: failure.then(|| "no contact, frame 3".into()),
            simulate_s: 0.0,
            perceive_s: 0.0,
            convex_area_ratio: iou.map(|_| 1.1),
        }
    }

    #[test]
    fn summary_counts_failures_as_contact_misses() {
        let rows = vec![
            row(Some(0.9), Some(1), Some(5), false),
            row(Some(0.7), Some(-4), Some(5), false),
            row(None, None, Some(5), true),
            row(Some(0.95), None, None, false),
        ];
        let s = summarise(&rows);
        assert_eq!(s.trials, 4);
        assert_eq!(s.failures, 1);
        assert_eq!(s.iou_median, Some(0.9));
        assert!((s.after_iou_median.unwrap() - 0.8).abs() < 1e-12);
        assert!((s.purity_median.unwrap() - 0.95).abs() < 1e-12);
        assert!((s.iou_at_least_080.unwrap() - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.contact_within_3.unwrap() - 1.0 / 3.0).abs() < 1e-12);
        assert!((s.failure_rate - 0.25).abs() < 1e-12);
    }

    #[test]
    fn csv_rows_quote_failures_and_leave_missing_cells_empty() {
        let r = csv_row(&row(None, None, Some(5), true));
        assert_eq!(r.matches(',').count(), CSV_HEADER.matches(',').count() + 1, "{r}");
        assert!(r.contains("\"no contact, frame 3\""), "{r}");
        assert!(r.contains(",completed,,,,,,,5,,"), "{r}");
    }

    #[test]
    fn quantiles_interpolate() {
        assert_eq!(quantile(&mut [3.0, 1.0, 2.0], 0.5), Some(2.0));
        assert_eq!(quantile(&mut [0.0, 10.0], 0.05), Some(0.5));
        assert_eq!(quantile(&mut [], 0.5), None);
    }
}
