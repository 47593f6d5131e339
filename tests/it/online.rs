//! End-to-end tests of the online evaluation (Sec. 7.2): `afford evaluate`
//! on a user's two-view CSV and a short `afford reproduce synthetic`.

use crate::common::{afford, scratch, stderr, stdout, write_three_class_csv};

#[test]
fn evaluate_writes_curves_runs_and_figures_for_a_users_csv() {
    let dir = scratch("evaluate");
    write_three_class_csv(&dir.join("pushes.csv"), 5);
    let o = afford(
        &dir,
        &[
            "evaluate",
            "--data",
            "pushes.csv",
            "--input",
            "x1..x13",
            "--output",
            "y1..y13",
            "--label",
            "kind",
            "--learners",
            "SSSOM,(SOM -> GLVQ) <=> SOM,LVQ1",
            "--epochs",
            "20",
            "--folds",
            "3",
            "--quiet",
            "--out",
            "ev",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("(SOM → GLVQ) ⇔ SOM PC+FRC"), "{out}");
    let runs = std::fs::read_to_string(dir.join("ev/runs-pushes.jsonl")).unwrap();
    assert_eq!(runs.lines().count(), 9, "3 learners × 3 folds");
    let csv = std::fs::read_to_string(dir.join("ev/curves-pushes.csv")).unwrap();
    assert!(csv.starts_with("learner,variant,step,discovery_mean"));
    assert!(dir.join("ev/fig7.6-glvq-pushes.png").exists());
    // After 20 epochs the SOM-based learner finds the three classes in most folds.
    let line = csv
        .lines()
        .rfind(|l| l.starts_with("\"(SOM → SOM) ⇔ SOM\",plain"))
        .unwrap()
        .to_string();
    let discovery: f64 = line.split(',').nth(3).unwrap().parse().unwrap();
    assert!(discovery > 0.6, "{line}");
}

#[test]
fn evaluate_errors_name_the_problem() {
    let dir = scratch("evaluate-errors");
    write_three_class_csv(&dir.join("pushes.csv"), 5);
    let base = [
        "evaluate",
        "--data",
        "pushes.csv",
        "--input",
        "x1..x13",
        "--output",
        "y1..y13",
        "--label",
    ];
    let o = afford(&dir, &[&base[..], &["kind", "--learners", "SSXYZ"]].concat());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("unknown learner `SSXYZ`"), "{}", stderr(&o));
    let o = afford(&dir, &[&base[..], &["nope"]].concat());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("nope"), "{}", stderr(&o));
    let o = afford(&dir, &[&base[..], &["kind", "--folds", "50"]].concat());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("50-fold"), "{}", stderr(&o));
    // each bad value is named by its flag
    for (flag, value, says) in [
        ("--switch", "1.5", "must be in (0, 1)"),
        ("--every", "0", "must be at least 1"),
        ("--trials", "0", "must be at least 1"),
        ("--alpha", "0", "must be in (0, 1]"),
    ] {
        let o = afford(&dir, &[&base[..], &["kind", flag, value]].concat());
        assert!(!o.status.success(), "{flag} {value}");
        assert!(
            stderr(&o).contains(&format!("{flag} {value}: {says}")),
            "{}",
            stderr(&o)
        );
    }
}

#[test]
fn reproduce_synthetic_writes_findings() {
    let dir = scratch("reproduce-synthetic");
    let o = afford(
        &dir,
        &[
            "reproduce",
            "synthetic",
            "--epochs",
            "2",
            "--trials",
            "1",
            "--learners",
            "SOM<=>SOM,SSSOM,SSLVQ,LVQ1",
            "--quiet",
            "--out",
            "syn",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let findings = std::fs::read_to_string(dir.join("syn/findings.json")).unwrap();
    assert!(findings.contains("fig7.4") && findings.contains("fig7.6"), "{findings}");
    assert!(dir.join("syn/summary.md").exists());
    assert!(dir.join("syn/fig7.4-discovery-3class-2ep.png").exists());
}
