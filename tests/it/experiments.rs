//! End-to-end tests of `afford reproduce` and `afford cv` through the
//! binary: shortened runs that write CSV and JSON, and the errors a user
//! sees for bad input.

use crate::common::{afford, scratch, text};

#[test]
fn shortened_table_7_2_writes_csv_json_and_figure() {
    let dir = scratch("t72");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "reproduce",
            "table-7.2",
            "--trials",
            "1",
            "--epochs",
            "1",
            "--datasets",
            "iris",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        afford(&dir, &args)
    };
    let o = run(&[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("IRIS") && out.contains("FC2GLVQ") && out.contains("(95±5)"),
        "{out}"
    );
    let base = dir.join("out/table-7.2");
    let csv = std::fs::read_to_string(base.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4 * 8, "{csv}");
    assert!(csv.starts_with("regime,dataset,learner,mean,sd,thesis_mean"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(base.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["cells"].as_array().unwrap().len(), 32);
    assert_eq!(json["complete"], true);
    assert!(base.join("figures/figure-7.1-iris.png").exists());
    // the same seed gives the same numbers
    let again = run(&["--out", "b", "--threads", "1"]);
    assert!(again.status.success(), "{}", text(&again.stderr));
    assert_eq!(csv, std::fs::read_to_string(dir.join("b/results.csv")).unwrap());
    assert_eq!(json["protocol"]["glvq_gradient"], "relevance-weighted");
    assert_eq!(json["protocol"]["glvq_sigmoid"], "authors-code");

    // the printed GLVQ step changes only the GLVQ learners with an adapting metric
    let weighted = run(&["--out", "w", "--glvq-gradient", "as-printed"]);
    assert!(weighted.status.success(), "{}", text(&weighted.stderr));
    let w_csv = std::fs::read_to_string(dir.join("w/results.csv")).unwrap();
    let w_json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("w/results.json")).unwrap()).unwrap();
    assert_eq!(w_json["protocol"]["glvq_gradient"], "as-printed");
    let mut differ = 0;
    for (a, b) in csv.lines().zip(w_csv.lines()).skip(1) {
        let learner = a.split(',').nth(2).unwrap();
        if ["GRLVQ", "FC1GLVQ", "FC2GLVQ"].contains(&learner) {
            differ += usize::from(a != b);
        } else {
            assert_eq!(a, b, "{learner} must not depend on the GLVQ step");
        }
    }
    assert!(differ > 0, "the two readings gave the same relevance-GLVQ cells");
}

#[test]
fn shortened_table_7_3_runs_the_svm() {
    let dir = scratch("t73");
    let o = afford(
        &dir,
        &[
            "reproduce",
            "table-7.3",
            "--trials",
            "1",
            "--epochs",
            "2",
            "--datasets",
            "iris",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("SVM") && out.contains("(96±6)"), "{out}");
    let protocol = "means-300 (1 trial(s) × 10-fold, 10 prototypes, 2 epoch(s), α = 0.1, relevance-weighted GLVQ step, authors-code sigmoid)";
    assert!(out.contains(protocol), "the printed table names its protocol: {out}");
    for f in ["table.txt", "table.md"] {
        let t = std::fs::read_to_string(dir.join("out/table-7.3").join(f)).unwrap();
        assert!(t.lines().next().unwrap().contains(protocol), "{f}: {t}");
    }
    let csv = std::fs::read_to_string(dir.join("out/table-7.3/results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
}

#[test]
fn cv_on_a_users_csv() {
    let dir = scratch("cv");
    let mut s = String::from("f1,f2,kind\n");
    for i in 0..40 {
        let c = i % 2;
        s.push_str(&format!(
            "{},{},{}\n",
            c as f64 + (i as f64) * 0.001,
            0.5 - i as f64 * 0.002,
            ["a", "b"][c]
        ));
    }
    std::fs::write(dir.join("d.csv"), s).unwrap();
    let o = afford(
        &dir,
        &[
            "cv",
            "--data",
            "d.csv",
            "--label",
            "kind",
            "--learners",
            "LVQ1,FC2GLVQ",
            "--trials",
            "2",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("FC2GLVQ"));
    assert!(dir.join("out/cv/results.json").exists());

    // a small class: 6 samples of `b`, 3 in each 2-fold training fold
    let mut s = String::from("f1,kind\n");
    for i in 0..26 {
        let c = usize::from(i >= 20);
        s.push_str(&format!("{},{}\n", c as f64 + i as f64 * 0.01, ["a", "b"][c]));
    }
    std::fs::write(dir.join("small.csv"), s).unwrap();
    let cv = |extra: &[&str]| {
        let mut args = vec!["cv", "--data", "small.csv", "--label", "kind", "--learners", "LVQ1"];
        args.extend_from_slice(&["--folds", "2", "--trials", "1", "--epochs", "1", "--quiet"]);
        args.extend_from_slice(extra);
        afford(&dir, &args)
    };
    // 10 prototypes are 5 per class: too many for class-cluster means of 3 samples
    let o = cv(&["--regimes", "means-1"]);
    let e = text(&o.stderr);
    assert!(
        !o.status.success() && e.contains("class `b` has 3 sample(s)") && e.contains("5 prototype(s)"),
        "{e}"
    );
    let o = cv(&["--regimes", "means-1", "--prototypes", "4", "--out", "out/small"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("4 prototypes"), "{}", text(&o.stdout));
    let md = std::fs::read_to_string(dir.join("out/small/table.md")).unwrap();
    assert!(md.contains("2-fold, 4 prototypes, 1 epoch(s)"), "{md}");
    for (n, says) in [
        ("1", "has 2 classes"),
        ("0", "must be in 1..="),
        ("70000", "must be in 1..="),
    ] {
        let o = cv(&["--prototypes", n]);
        let e = text(&o.stderr);
        assert!(
            !o.status.success() && e.contains(&format!("--prototypes {n}: ")) && e.contains(says),
            "{e}"
        );
    }
    let o = afford(&dir, &["cv", "--data", "small.csv", "--label", "kind", "--folds", "1"]);
    assert!(
        text(&o.stderr).contains("--folds 1: needs at least 2"),
        "{}",
        text(&o.stderr)
    );
    let o = afford(&dir, &["cv", "--data", "small.csv", "--label", "kind", "--trials", "0"]);
    assert!(
        text(&o.stderr).contains("--trials 0: must be at least 1"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn bad_input_gives_clear_errors() {
    let dir = scratch("bad");
    std::fs::write(dir.join("text.csv"), "a,kind\n1,x\nhello,y\n").unwrap();
    let o = afford(&dir, &["cv", "--data", "text.csv", "--label", "kind", "--quiet"]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(e.contains("text.csv:3") && e.contains("hello"), "{e}");

    let o = afford(&dir, &["cv", "--data", "text.csv", "--label", "species", "--quiet"]);
    let e = text(&o.stderr);
    assert!(!o.status.success() && e.contains("no column `species`"), "{e}");

    let mut s = String::from("a,kind\n");
    for i in 0..12 {
        s.push_str(&format!("{i},x\n"));
    }
    s.push_str("3,lonely\n");
    std::fs::write(dir.join("one.csv"), s).unwrap();
    let o = afford(&dir, &["cv", "--data", "one.csv", "--label", "kind", "--quiet"]);
    let e = text(&o.stderr);
    assert!(!o.status.success() && e.contains("class `lonely` has 1 sample"), "{e}");

    let o = afford(&dir, &["reproduce", "table-7.2", "--datasets", "mnist", "--quiet"]);
    let e = text(&o.stderr);
    assert!(!o.status.success() && e.contains("unknown dataset `mnist`"), "{e}");
    let cv = |extra: &[&str]| {
        let mut args = vec!["cv", "--data", "one.csv", "--label", "kind", "--quiet"];
        args.extend_from_slice(extra);
        afford(&dir, &args)
    };
    let o = cv(&["--learners", "XLVQ"]);
    assert!(text(&o.stderr).contains("unknown learner `XLVQ`"));
    let o = cv(&["--glvq-gradient", "weighted"]);
    let e = text(&o.stderr);
    assert!(
        !o.status.success() && e.contains("--glvq-gradient") && e.contains("relevance-weighted"),
        "{e}"
    );
    assert!(!dir.join("out").exists() || std::fs::read_dir(dir.join("out")).unwrap().next().is_none());
}
