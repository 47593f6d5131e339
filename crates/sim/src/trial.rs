//! One push trial: settle, push, wait for rest (thesis Sec. 6.1.1.2: "the
//! camera system started recording images and continued recording until
//! movement in the scene has ceased").
//!
//! The arm's tool follows the push line at the commanded speed, orthogonal to
//! the table: at every physics step the IK is solved for the next point of the
//! line (warm-started from the previous solution) and the joint motors are
//! given the solution and its velocity. The trial records the object's true
//! pose at every step and the contact interval — ground truth, kept apart from
//! sensor output (see [`crate::output`]).

use rapier3d::prelude::*;

use crate::arm::{ToolTarget, IK_ANGLE_TOLERANCE};
use crate::error::{Result, SimError};
use crate::physics::{Jittered, Rig};
use crate::scene::{PoseSpec, PushSpec, Scene};

/// What is asked of a trial. `None` fields take the scene's defaults.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct TrialRequest {
    /// Catalogue object name (must be in the scene's object set).
    pub object: String,
    /// Pose name, or the scene's `default_pose`.
    pub pose: Option<String>,
    /// Push name, or the scene's `default_push`.
    pub push: Option<String>,
    /// Seed of the jitter and of sensor noise.
    pub seed: u64,
}

/// Phase of the trial a step belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The object settles; the arm holds the push start.
    Settle,
    /// The tool moves along the push line.
    Push,
    /// The tool holds the end point; waiting for the object to come to rest.
    Wait,
}

impl Phase {
    /// Name used in CSV files.
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Settle => "settle",
            Phase::Push => "push",
            Phase::Wait => "wait",
        }
    }
}

/// Ground-truth state after one physics step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// Time since the trial started (s).
    pub t: f32,
    /// Phase.
    pub phase: Phase,
    /// Object position (world, m).
    pub position: [f32; 3],
    /// Object orientation quaternion `[x, y, z, w]`.
    pub orientation: [f32; 4],
    /// Object linear velocity (m/s).
    pub linvel: [f32; 3],
    /// Object angular velocity (rad/s).
    pub angvel: [f32; 3],
    /// Actual tool point (world, m).
    pub tool: [f32; 3],
    /// Commanded tool point (world, m).
    pub tool_command: [f32; 3],
    /// Angle between tool axis and the table normal (rad).
    pub tool_tilt: f32,
    /// Whether the arm touches the object.
    pub contact: bool,
}

/// How a trial ended. Only [`Outcome::Completed`] trials are normal samples;
/// the others are reported, never silently returned as data.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outcome {
    /// The object was touched and came to rest on the table.
    Completed,
    /// The object left the table at time `t` (s); the trial was stopped.
    LeftTable {
        /// Time (s).
        t: f32,
    },
    /// The arm never touched the object.
    NeverTouched,
    /// The tool already touched the object while it settled, before the push
    /// (the push start lies inside the object's footprint in this pose).
    StartedInContact,
    /// The object was still moving when the wait or the time limit ran out.
    NotAtRest,
}

/// Simulator ground truth of one trial: never given to perception.
#[derive(Clone, Debug)]
pub struct GroundTruth {
    /// Scene name.
    pub scene: String,
    /// Object name.
    pub object: String,
    /// Pose name and its meaning.
    pub pose: (String, PoseSpec),
    /// The push.
    pub push: PushSpec,
    /// Seed.
    pub seed: u64,
    /// The drawn perturbation (mass, friction, start offset).
    pub jitter: Jittered,
    /// State after every physics step.
    pub steps: Vec<StepRecord>,
    /// Physics time step (s).
    pub dt: f32,
    /// Time the push started (s).
    pub push_start: f32,
    /// Time the tool reached the end of the line (s).
    pub push_end: f32,
    /// First and last time the arm touched the object (s).
    pub contact_interval: Option<(f32, f32)>,
    /// How the trial ended.
    pub outcome: Outcome,
}

impl GroundTruth {
    /// State at the last recorded step.
    pub fn last(&self) -> Option<&StepRecord> {
        self.steps.last()
    }

    /// The state at the first step at or after time `t`.
    pub fn at(&self, t: f32) -> Option<&StepRecord> {
        self.steps.iter().find(|s| s.t >= t - 1e-6).or(self.steps.last())
    }
}

/// A resolved trial: scene objects looked up, jitter drawn.
pub(crate) struct Prepared<'a> {
    pub spec: &'a crate::catalogue::ObjectSpec,
    pub pose_name: String,
    pub pose: PoseSpec,
    pub push: &'a PushSpec,
    pub jitter: Jittered,
}

pub(crate) fn prepare<'a>(scene: &'a Scene, req: &TrialRequest) -> Result<Prepared<'a>> {
    let spec = scene.object(&req.object)?;
    let pose_name = req.pose.clone().unwrap_or_else(|| scene.default_pose.clone());
    let pose = scene.pose(&pose_name)?;
    let push = scene.push(req.push.as_deref().unwrap_or(&scene.default_push))?;
    let jitter = Jittered::draw(scene, spec, req.seed);
    Ok(Prepared {
        spec,
        pose_name,
        pose,
        push,
        jitter,
    })
}

fn target_at(push: &PushSpec, t: f32) -> ToolTarget {
    let d = push.dir();
    ToolTarget {
        position: Vector::from(push.tool_point_at(t)),
        heading: Vector::new(d[0], d[1], 0.0),
    }
}

/// Builds the rig with the object placed and the arm at the push start.
pub(crate) fn build_rig(scene: &Scene, p: &Prepared<'_>, with_object: bool) -> Result<(Rig, Vec<f32>)> {
    let mut rig = Rig::new(scene)?;
    let what = format!("push `{}`", p.push.name);
    let q_start = rig
        .arm
        .solve(&rig.world, &target_at(p.push, 0.0), None, &format!("{what} start"))?;
    rig.arm.solve(
        &rig.world,
        &target_at(p.push, p.push.duration()),
        Some(&q_start),
        &format!("{what} end"),
    )?;
    rig.arm.set_configuration(&mut rig.world, &q_start);
    rig.arm.command(&mut rig.world, &q_start, None);
    if with_object {
        rig.place_object(scene, p.spec, p.pose, p.push.direction, p.jitter);
    }
    Ok((rig, q_start))
}

fn record(rig: &Rig, t: f32, phase: Phase, command: Vector, contact: bool) -> StepRecord {
    let (tool, axis) = rig.arm.tool_state(&rig.world);
    let tilt = axis.dot(-Vector::Z).clamp(-1.0, 1.0).acos();
    let (position, orientation, linvel, angvel) = match &rig.object {
        Some(o) => {
            let rb = &rig.world.bodies[o.body];
            let p = rb.position();
            let q = p.rotation;
            (
                p.translation.to_array(),
                [q.x, q.y, q.z, q.w],
                rb.linvel().to_array(),
                rb.angvel().to_array(),
            )
        }
        None => ([f32::NAN; 3], [0.0, 0.0, 0.0, 1.0], [0.0; 3], [0.0; 3]),
    };
    StepRecord {
        t,
        phase,
        position,
        orientation,
        linvel,
        angvel,
        tool: tool.to_array(),
        tool_command: command.to_array(),
        tool_tilt: tilt,
        contact,
    }
}

/// Runs the physics of a trial. `on_frame(rig, t, index)` is called at the
/// push start and then every `1/fps` seconds until the trial ends (for video);
/// `before(rig, t)` right before the push starts and the returned rig is in its
/// final state.
pub(crate) fn simulate(
    scene: &Scene,
    req: &TrialRequest,
    with_object: bool,
    mut before: impl FnMut(&Rig, f32),
    mut on_frame: impl FnMut(&Rig, f32, usize),
) -> Result<(GroundTruth, Rig)> {
    let p = prepare(scene, req)?;
    let (mut rig, q_start) = build_rig(scene, &p, with_object)?;
    let dt = scene.physics.dt;
    let tm = &scene.timing;
    let mut steps = Vec::new();
    let mut t = 0.0f32;
    let mut n = 0usize;
    let mut contact_interval: Option<(f32, f32)> = None;
    let mut left: Option<f32> = None;
    let start_cmd = Vector::from(p.push.tool_point_at(0.0));
    let settle_steps = (tm.settle / dt).round() as usize;
    let note = |rec: &StepRecord, ci: &mut Option<(f32, f32)>| {
        if rec.contact {
            *ci = Some(match *ci {
                None => (rec.t, rec.t),
                Some((a, _)) => (a, rec.t),
            });
        }
    };
    for _ in 0..settle_steps {
        rig.step();
        n += 1;
        t = n as f32 * dt;
        let rec = record(&rig, t, Phase::Settle, start_cmd, rig.arm_touches_object());
        note(&rec, &mut contact_interval);
        steps.push(rec);
    }
    before(&rig, t);
    let push_start = t;
    let frame_dt = 1.0 / tm.video_fps;
    let mut next_frame = 0usize;
    let mut frame_due = |rig: &Rig, t: f32, next: &mut usize| {
        while push_start + *next as f32 * frame_dt <= t + 1e-6 {
            on_frame(rig, push_start + *next as f32 * frame_dt, *next);
            *next += 1;
        }
    };
    frame_due(&rig, t, &mut next_frame);

    let push_steps = (p.push.duration() / dt).ceil() as usize;
    let mut q = q_start;
    let n_dof = q.len();
    for k in 0..push_steps {
        let tp = ((k + 1) as f32 * dt).min(p.push.duration());
        let target = target_at(p.push, tp);
        let (qn, res) = rig.arm.ik(&rig.world, &target, &q, 4);
        if res.position > 2.0e-3 || res.angle > 2.0 * IK_ANGLE_TOLERANCE {
            return Err(SimError::Unreachable {
                what: format!("push `{}` at {:.3} m along the line", p.push.name, p.push.speed * tp),
                target: target.position.to_array(),
                position_error: res.position,
                angle_error: res.angle,
            });
        }
        let qd: Vec<f32> = (0..n_dof).map(|i| (qn[i] - q[i]) / dt).collect();
        rig.arm.command(&mut rig.world, &qn, Some(&qd));
        q = qn;
        rig.step();
        n += 1;
        t = n as f32 * dt;
        let rec = record(&rig, t, Phase::Push, target.position, rig.arm_touches_object());
        note(&rec, &mut contact_interval);
        steps.push(rec);
        frame_due(&rig, t, &mut next_frame);
        if rig.object_left_table() {
            left = Some(t);
            break;
        }
    }
    let push_end = t;
    rig.arm.command(&mut rig.world, &q, None);
    let end_cmd = Vector::from(p.push.end());
    let mut rest_since: Option<f32> = None;
    let mut at_rest = !with_object;
    if left.is_none() && with_object {
        while t < push_end + tm.max_wait && t < tm.time_limit {
            rig.step();
            n += 1;
            t = n as f32 * dt;
            let rec = record(&rig, t, Phase::Wait, end_cmd, rig.arm_touches_object());
            note(&rec, &mut contact_interval);
            let v = Vector::from(rec.linvel).length();
            let w = Vector::from(rec.angvel).length();
            steps.push(rec);
            frame_due(&rig, t, &mut next_frame);
            if rig.object_left_table() {
                left = Some(t);
                break;
            }
            if v < tm.rest_linear_speed && w < tm.rest_angular_speed {
                let since = *rest_since.get_or_insert(t);
                if t - since >= tm.rest_duration {
                    at_rest = true;
                    break;
                }
            } else {
                rest_since = None;
            }
        }
    }
    let settle_contact = steps.iter().any(|s| s.phase == Phase::Settle && s.contact);
    let outcome = if settle_contact {
        Outcome::StartedInContact
    } else if let Some(t) = left {
        Outcome::LeftTable { t }
    } else if with_object && contact_interval.is_none() {
        Outcome::NeverTouched
    } else if !at_rest {
        Outcome::NotAtRest
    } else {
        Outcome::Completed
    };
    let truth = GroundTruth {
        scene: scene.name.clone(),
        object: req.object.clone(),
        pose: (p.pose_name.clone(), p.pose),
        push: p.push.clone(),
        seed: req.seed,
        jitter: p.jitter,
        steps,
        dt,
        push_start,
        push_end,
        contact_interval,
        outcome,
    };
    Ok((truth, rig))
}

/// Checks that the scene's arm can reach the start and the end of every push
/// with its tool orthogonal to the table (IK on the loaded URDF); the first
/// unreachable one is [`SimError::Unreachable`] naming the push.
pub fn check_pushes(scene: &Scene) -> Result<()> {
    let rig = Rig::new(scene)?;
    for push in scene.pushes.values() {
        let what = format!("push `{}`", push.name);
        let q = rig
            .arm
            .solve(&rig.world, &target_at(push, 0.0), None, &format!("{what} start"))?;
        rig.arm.solve(
            &rig.world,
            &target_at(push, push.duration()),
            Some(&q),
            &format!("{what} end"),
        )?;
    }
    Ok(())
}

/// Runs a trial's physics only (no rendering): ground truth of every step.
pub fn simulate_trial(scene: &Scene, req: &TrialRequest) -> Result<GroundTruth> {
    simulate(scene, req, true, |_, _| {}, |_, _, _| {}).map(|(g, _)| g)
}

/// Moves the arm along a push with no object on the table (for checking the
/// tool path); returns the per-step records of the push phase.
pub fn simulate_unobstructed_push(scene: &Scene, push: &str) -> Result<Vec<StepRecord>> {
    let first = scene.objects.first().cloned().unwrap_or_default();
    let req = TrialRequest {
        object: first,
        pose: None,
        push: Some(push.to_string()),
        seed: 0,
    };
    let (g, _) = simulate(scene, &req, false, |_, _| {}, |_, _, _| {})?;
    Ok(g.steps.into_iter().filter(|s| s.phase == Phase::Push).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::tests::scene_path;

    fn run(scene: &str, object: &str, pose: &str, push: &str, seed: u64) -> GroundTruth {
        let s = Scene::load(scene_path(scene)).unwrap();
        let req = TrialRequest {
            object: object.into(),
            pose: Some(pose.into()),
            push: Some(push.into()),
            seed,
        };
        simulate_trial(&s, &req).unwrap()
    }

    fn along(g: &GroundTruth, r: &StepRecord) -> f32 {
        let d = g.push.dir();
        r.position[0] * d[0] + r.position[1] * d[1]
    }

    fn speed(r: &StepRecord) -> f32 {
        Vector::from(r.linvel).length()
    }

    #[test]
    fn tool_follows_the_line_unobstructed() {
        for (scene, push) in [
            ("katana", "centre"),
            ("katana", "off_centre_far"),
            ("kuka", "centre"),
            ("kuka", "high"),
        ] {
            let s = Scene::load(scene_path(scene)).unwrap();
            let recs = simulate_unobstructed_push(&s, push).unwrap();
            let p = s.push(push).unwrap();
            let d = p.dir();
            let (mut line2, mut point2, mut max_tilt) = (0.0f64, 0.0f64, 0.0f32);
            for r in &recs {
                let rel = [
                    r.tool[0] - p.start[0],
                    r.tool[1] - p.start[1],
                    r.tool[2] - p.tool_height,
                ];
                let a = rel[0] * d[0] + rel[1] * d[1];
                let cross = [rel[0] - a * d[0], rel[1] - a * d[1], rel[2]];
                line2 += (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]) as f64;
                let e: f32 = (0..3).map(|k| (r.tool[k] - r.tool_command[k]).powi(2)).sum();
                point2 += e as f64;
                max_tilt = max_tilt.max(r.tool_tilt);
            }
            let n = recs.len() as f64;
            let line_rms = (line2 / n).sqrt();
            let point_rms = (point2 / n).sqrt();
            assert!(line_rms <= 2e-3, "{scene}/{push}: line RMS {line_rms}");
            assert!(point_rms <= 5e-3, "{scene}/{push}: along-path RMS {point_rms}");
            assert!(max_tilt <= 2f32.to_radians(), "{scene}/{push}: tilt {max_tilt}");
            let last = recs.last().unwrap();
            let end = p.end();
            assert!((last.tool[0] - end[0]).hypot(last.tool[1] - end[1]) < 5e-3);
        }
    }

    #[test]
    fn can_across_the_push_rolls_on_after_the_tool_stops() {
        let g = run("katana", "pepsi_can", "flat_perpendicular", "centre", 1);
        assert_eq!(g.outcome, Outcome::Completed, "{:?}", g.outcome);
        let at_stop = g.at(g.push_end).unwrap();
        let last = g.last().unwrap();
        assert!(speed(at_stop) > 0.03, "speed at tool stop {}", speed(at_stop));
        let beyond = along(&g, last) - along(&g, at_stop);
        assert!(beyond > 0.01, "rolled on {beyond} m after the tool stopped");
        // It rolls (spins about its axis) rather than slides: |ω|·r ≈ |v| while free.
        let mid = g.at(g.push_end + 0.1).unwrap();
        let w = Vector::from(mid.angvel).length();
        assert!(
            (w * 0.033 - speed(mid)).abs() < 0.3 * speed(mid) + 1e-3,
            "w r = {}, v = {}",
            w * 0.033,
            speed(mid)
        );
    }

    #[test]
    fn book_slides_and_stops_near_the_tool_end() {
        let g = run("katana", "book", "flat_perpendicular", "centre", 1);
        assert_eq!(g.outcome, Outcome::Completed, "{:?}", g.outcome);
        let at_stop = g.at(g.push_end).unwrap();
        let last = g.last().unwrap();
        let beyond = along(&g, last) - along(&g, at_stop);
        assert!(beyond.abs() < 0.01, "book moved {beyond} m after the tool stopped");
        // Its near face (0.074 m behind the centre) ends at the tool's end point,
        // within a few centimetres (rod radius 12 mm included).
        let end = g.push.end();
        let gap = along(&g, last) - 0.074 - (end[0] * g.push.dir()[0] + end[1] * g.push.dir()[1]);
        assert!(gap.abs() < 0.03, "near face {gap} m from the tool end");
        let start = &g.steps[0];
        assert!(along(&g, last) - along(&g, start) > 0.08, "book was pushed");
    }

    #[test]
    fn tall_box_pushed_high_topples() {
        let g = run("kuka", "contact_lens_box", "upright_perpendicular", "high", 2);
        assert!(g.contact_interval.is_some());
        let last = g.last().unwrap();
        let q = Rotation::from_xyzw(
            last.orientation[0],
            last.orientation[1],
            last.orientation[2],
            last.orientation[3],
        );
        let up = (q * Vector::Z).z.abs();
        assert!(up < 0.5, "long axis still {up} vertical: it did not topple");
    }

    #[test]
    fn ball_rolls_away() {
        let g = run("kuka", "handball", "flat_perpendicular", "centre", 3);
        assert!(
            !matches!(g.outcome, Outcome::NeverTouched | Outcome::LeftTable { .. }),
            "{:?}",
            g.outcome
        );
        let at_stop = g.at(g.push_end).unwrap();
        assert!(speed(at_stop) > 0.05, "ball speed at tool stop {}", speed(at_stop));
        let mid = g.at(g.push_end + 0.1).unwrap();
        let w = Vector::from(mid.angvel).length();
        assert!(
            (w * 0.08 - speed(mid)).abs() < 0.3 * speed(mid),
            "w r = {}, v = {}",
            w * 0.08,
            speed(mid)
        );
        let travelled = along(&g, g.last().unwrap()) - along(&g, &g.steps[0]);
        assert!(travelled > 0.2, "ball travelled only {travelled} m");
    }

    #[test]
    fn same_seed_same_trajectory() {
        let a = run("katana", "sprite_can", "flat_perpendicular", "off_centre_far", 11);
        let b = run("katana", "sprite_can", "flat_perpendicular", "off_centre_far", 11);
        assert_eq!(a.steps, b.steps);
        assert_eq!(a.outcome, b.outcome);
        let c = run("katana", "sprite_can", "flat_perpendicular", "off_centre_far", 12);
        assert_ne!(a.steps, c.steps);
    }

    #[test]
    fn missed_object_is_reported() {
        // The book lies parallel to the push, far to one side: push `off_centre_far` still
        // touches it, so move the object instead: a CD box upright is thin along x.
        let s = Scene::load(scene_path("katana")).unwrap();
        let mut s2 = s.clone();
        s2.object_start = [0.35, 0.0];
        let req = TrialRequest {
            object: "cd_box".into(),
            pose: Some("flat_parallel".into()),
            push: Some("off_centre_near".into()),
            seed: 0,
        };
        let g = simulate_trial(&s2, &req).unwrap();
        assert_eq!(g.outcome, Outcome::NeverTouched);
    }

    #[test]
    fn tool_starting_inside_the_object_is_reported() {
        let mut s = Scene::load(scene_path("kuka")).unwrap();
        let push = s.pushes.get_mut("centre").unwrap();
        push.start = [0.55, 0.0];
        push.length = 0.1;
        let req = TrialRequest {
            object: "kuka_book".into(),
            pose: Some("flat_parallel".into()),
            push: Some("centre".into()),
            seed: 0,
        };
        let g = simulate_trial(&s, &req).unwrap();
        assert_eq!(g.outcome, Outcome::StartedInContact);
    }

    #[test]
    fn every_scene_push_is_reachable_and_a_far_one_is_not() {
        for scene in ["katana", "kuka"] {
            check_pushes(&Scene::load(scene_path(scene)).unwrap()).unwrap();
        }
        let mut s = Scene::load(scene_path("katana")).unwrap();
        s.pushes.get_mut("centre").unwrap().start = [0.6, -0.3];
        let e = check_pushes(&s).unwrap_err().to_string();
        assert!(e.contains("push `centre` start"), "{e}");
    }

    #[test]
    fn unknown_names_are_errors() {
        let s = Scene::load(scene_path("kuka")).unwrap();
        let req = TrialRequest {
            object: "handball".into(),
            pose: Some("on_its_head".into()),
            push: None,
            seed: 0,
        };
        let e = simulate_trial(&s, &req).unwrap_err().to_string();
        assert!(e.contains("on_its_head") && e.contains("upright_parallel"), "{e}");
        let req = TrialRequest {
            object: "pepsi_can".into(),
            pose: None,
            push: None,
            seed: 0,
        };
        assert!(simulate_trial(&s, &req).is_err());
    }
}
