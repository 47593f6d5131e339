//! End to end: `afford push` records simulated trials on both rigs and
//! `afford perceive` turns their sensor data into named object and effect
//! features. The simulator's `truth/` is read here only to score.

use std::path::Path;

use crate::common::{afford, scratch, stderr, stdout};

fn workspace() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// The true object (x, y) and time of the last physics step, and the start of contact.
fn truth(dir: &Path) -> ([f64; 2], f64) {
    let csv = std::fs::read_to_string(dir.join("truth/trajectory.csv")).unwrap();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .enumerate()
        .filter(|(i, _)| *i != 1)
        .map(|(_, v)| v.parse().unwrap())
        .collect();
    let trial: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth/trial.json")).unwrap()).unwrap();
    ([last[1], last[2]], trial["contact_interval"][0].as_f64().unwrap())
}

fn push(dir: &Path, scene: &str, object: &str, out: &str) {
    let scene = workspace().join(scene);
    let o = afford(
        dir,
        &[
            "push",
            "--scene",
            scene.to_str().unwrap(),
            "--object",
            object,
            "--video-size",
            "320x240",
            // Perception's thresholds are still those tuned on ideal frames
            // (issue #14): these tests check the CLI, not the sensors.
            "--sensors",
            "ideal",
            "--out",
            out,
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn perceive_reads_pushed_trials_of_both_rigs() {
    let dir = scratch("perceive");
    push(&dir, "scenes/katana.toml", "pepsi_can", "trials/katana-can");
    push(&dir, "scenes/kuka.toml", "biscuit_box", "trials/kuka-box");
    // A stale failures.csv of an earlier run is replaced.
    std::fs::create_dir_all(dir.join("perceived")).unwrap();
    std::fs::write(dir.join("perceived/failures.csv"), "trial,error\nold,stale\n").unwrap();
    let o = afford(&dir, &["perceive", "--frames", "trials", "--out", "perceived"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("2 trial(s) perceived, 0 failed"), "{}", stdout(&o));
    // failures.csv exists with its header even when no trial failed.
    let failures = std::fs::read_to_string(dir.join("perceived/failures.csv")).unwrap();
    assert_eq!(failures, "trial,error\n");

    for (trial, rig, first_object, first_effect, n) in [
        ("katana-can", "katana", "O1a", "E1a", 2 + 9 + 36 + 9 + 3),
        ("kuka-box", "kuka", "O1c", "E1b", 2 + 49 + 17 + 49),
    ] {
        let csv = std::fs::read_to_string(dir.join(format!("perceived/features-{rig}.csv"))).unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), n, "{trial}");
        assert_eq!(header[2], first_object);
        assert!(header.contains(&first_effect));
        let row: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(row[0], trial);
        assert_eq!(row.len(), n);
        assert_eq!(lines.next(), None, "{trial}: one row");
        let out = dir.join("perceived").join(trial);
        for f in ["mask_before.png", "object_before.ply", "trajectory.csv"] {
            assert!(out.join(f).exists(), "{trial}: {f}");
        }
        // Scored against the simulator's ground truth.
        let ([x, y], contact_t) = truth(&dir.join("trials").join(trial));
        let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
        let last: Vec<f64> = traj
            .lines()
            .last()
            .unwrap()
            .split(',')
            .take(4)
            .map(|v| v.parse().unwrap())
            .collect();
        let err = ((last[2] - x).powi(2) + (last[3] - y).powi(2)).sqrt();
        eprintln!("{trial}: final position error {:.1} mm", err * 1000.0);
        assert!(
            err < 0.01,
            "{trial}: final position {:?} vs true ({x}, {y})",
            &last[2..4]
        );
        let frames = std::fs::read_to_string(dir.join("trials").join(trial).join("sensors/video/frames.csv")).unwrap();
        let true_frame = frames
            .lines()
            .skip(1)
            .position(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap() >= contact_t)
            .unwrap();
        let contact: i64 = row[1].parse().unwrap();
        eprintln!("{trial}: contact detected at frame {contact}, true {true_frame}");
        assert!(
            (contact - true_frame as i64).abs() <= 2,
            "{trial}: contact {contact} vs {true_frame}"
        );
    }

    // The same trial folders reached again — the same folder twice (spelt
    // differently) and a trial inside it — are perceived once each, in the
    // order first given, with a note per repeat naming the --frames it came
    // from and the earlier --frames that already included it.
    let o = afford(
        &dir,
        &[
            "perceive",
            "--frames",
            "trials",
            "--frames",
            "./trials/",
            "--frames",
            "trials/katana-can",
            "--out",
            "again",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("2 trial(s) perceived, 0 failed"), "{}", stdout(&o));
    let err = stderr(&o);
    assert!(
        err.contains("note: --frames ./trials/ is the same folder as --frames trials; perceived once"),
        "{err}"
    );
    assert!(
        err.contains(
            "note: trials/katana-can (from --frames trials/katana-can) is already included by \
             --frames trials; perceived once"
        ),
        "{err}"
    );
    assert_eq!(err.matches("note:").count(), 2, "one note per repeat: {err}");
    for rig in ["katana", "kuka"] {
        let again = std::fs::read_to_string(dir.join(format!("again/features-{rig}.csv"))).unwrap();
        let first = std::fs::read_to_string(dir.join(format!("perceived/features-{rig}.csv"))).unwrap();
        assert_eq!(again, first, "{rig}: the same one row");
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("again/failures.csv")).unwrap(),
        "trial,error\n"
    );
}

#[test]
fn perceive_refuses_two_trial_folders_with_one_name() {
    let dir = scratch("perceive-clash");
    for d in ["a/can", "b/can", "b/box"] {
        std::fs::create_dir_all(dir.join(d).join("sensors")).unwrap();
    }
    // An earlier run's results, which a refused run must leave alone.
    std::fs::create_dir_all(dir.join("p")).unwrap();
    std::fs::write(dir.join("p/features-katana.csv"), "trial,contact_frame\nold,1\n").unwrap();
    let o = afford(&dir, &["perceive", "--frames", "a", "--frames", "b", "--out", "p"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    let (a, b) = (Path::new("a").join("can"), Path::new("b").join("can"));
    assert!(err.contains(&format!("can: {}, {}", a.display(), b.display())), "{err}");
    assert!(!err.contains("box"), "only the clash is named: {err}");
    // Refused before any work: nothing perceived, nothing written.
    assert!(stdout(&o).is_empty(), "{}", stdout(&o));
    assert!(!dir.join("p/failures.csv").exists());
    assert!(!dir.join("p/can").exists());
    assert_eq!(
        std::fs::read_to_string(dir.join("p/features-katana.csv")).unwrap(),
        "trial,contact_frame\nold,1\n"
    );
    // The same with trial folders given directly.
    let o = afford(
        &dir,
        &["perceive", "--frames", "a/can", "--frames", "b/can", "--out", "q"],
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("can: a/can, b/can"), "{}", stderr(&o));
    assert!(!dir.join("q").exists());
}

#[test]
fn perceive_reports_failures_per_trial() {
    let dir = scratch("perceive-errors");
    std::fs::create_dir_all(dir.join("broken/sensors/cameras")).unwrap();
    // Given twice, the trial is tried, and fails, once.
    let o = afford(
        &dir,
        &["perceive", "--frames", "broken", "--frames", "broken", "--out", "p"],
    );
    assert!(!o.status.success());
    assert!(stdout(&o).contains("0 trial(s) perceived, 1 failed"), "{}", stdout(&o));
    assert!(
        stderr(&o).contains("note: --frames broken is the same folder as --frames broken"),
        "{}",
        stderr(&o)
    );
    let failures = std::fs::read_to_string(dir.join("p/failures.csv")).unwrap();
    assert!(failures.starts_with("trial,error\nbroken,"), "{failures}");
    assert_eq!(failures.lines().count(), 2, "{failures}");
    assert!(failures.contains("before"), "{failures}");
    // Reached again through its parent, spelt differently: the note names
    // the earlier spelling too.
    let o = afford(
        &dir,
        &["perceive", "--frames", "broken", "--frames", ".", "--out", "p2"],
    );
    assert!(stdout(&o).contains("0 trial(s) perceived, 1 failed"), "{}", stdout(&o));
    let again = Path::new(".").join("broken");
    assert!(
        stderr(&o).contains(&format!(
            "note: {} (from --frames .) is already included by --frames broken (as broken); perceived once",
            again.display()
        )),
        "{}",
        stderr(&o)
    );
    let o = afford(&dir, &["perceive", "--frames", "nowhere"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("nowhere"), "{}", stderr(&o));
}

#[test]
fn perceive_names_the_curvature_fits_it_knows() {
    let dir = scratch("perceive-curvature-fit");
    let o = afford(
        &dir,
        &["perceive", "--frames", "t", "--curvature-fit", "ransac", "--out", "p"],
    );
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("--curvature-fit") && err.contains("`ransac`: expected least-squares or biweight"),
        "{err}"
    );
    assert!(!dir.join("p").exists(), "nothing written on a usage error");
}
