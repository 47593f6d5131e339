//! The class count on a recorded push campaign (the learner-fidelity
//! study's regression test, `docs/kstar.md`): `afford learn` on the 160
//! pushes of a Katana campaign of our own seed (`tests/fixtures/README.md`
//! says how it was recorded), with the study's protocol, learner seeds 0–4.
//!
//! The floors are the figures measured when the fixture was recorded
//! (k* 6, 9, 6, 8, 4; held-out discovery 84.4 % and prediction 63.1 % on
//! average) less a margin, so a change to the learner or the
//! meta-clustering that loses classes the campaign's effects hold fails
//! here. They are not the study's aim (k* = 2, prediction ≥ 90 %), which
//! this campaign's effects do not support (`docs/kstar.md`).

use std::path::Path;

use crate::common::{afford, scratch, stdout};

/// `k*`, discovery and prediction (as fractions) of one `learn` run.
fn learn(dir: &Path, seed: u64, extra: &[&str]) -> (usize, f64, f64) {
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/katana-campaign-seed7.csv");
    let seed = seed.to_string();
    let mut args = vec![
        "learn",
        "--data",
        data,
        "--input",
        "O1a..O36b",
        "--output",
        "E1a..E3d",
        "--test-fraction",
        "0.2",
        "--label",
        "label",
        "--seed",
        &seed,
        "--save",
        "model.json",
    ];
    args.extend_from_slice(extra);
    let o = afford(dir, &args);
    let out = stdout(&o);
    assert!(o.status.success(), "{out}{}", crate::common::stderr(&o));
    let k = out
        .split("k* = ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no k* in {out}"));
    let percent = |label: &str| -> f64 {
        out.split(label)
            .nth(1)
            .and_then(|s| s.split('%').next())
            .and_then(|s| s.trim().parse::<f64>().ok())
            .unwrap_or_else(|| panic!("no {label} in {out}"))
            / 100.0
    };
    (k, percent("class discovery"), percent("class prediction"))
}

#[test]
fn the_recorded_campaign_keeps_its_classes() {
    let dir = scratch("class-count");
    let runs: Vec<(usize, f64, f64)> = (0..5).map(|s| learn(&dir, s, &[])).collect();
    let ks: Vec<usize> = runs.iter().map(|r| r.0).collect();
    let discovery = runs.iter().map(|r| r.1).sum::<f64>() / 5.0;
    let prediction = runs.iter().map(|r| r.2).sum::<f64>() / 5.0;
    println!("k* {ks:?} discovery {discovery:.3} prediction {prediction:.3}");
    assert!(ks.iter().all(|&k| (2..=9).contains(&k)), "{ks:?}");
    assert!(discovery >= 0.78, "discovery {discovery:.3} (0.844 when recorded)");
    assert!(prediction >= 0.55, "prediction {prediction:.3} (0.631 when recorded)");
    // The same seed gives the same model, whatever else ran.
    assert_eq!(learn(&dir, 2, &[]), runs[2]);
}

#[test]
fn the_remedies_run_on_the_recorded_campaign() {
    // docs/kstar.md, "The remaining remedies": both are options, neither the
    // default.
    let dir = scratch("class-count-remedies");
    let (k, discovery, _) = learn(&dir, 4, &["--cluster-weights", "wins"]);
    assert!((2..=9).contains(&k) && discovery > 0.0, "k* {k}, discovery {discovery}");
    // Under stability, k* is the most stable k of the printed list.
    let out = stdout(&afford(
        &dir,
        &[
            "learn",
            "--data",
            concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/katana-campaign-seed7.csv"),
            "--input",
            "O1a..O36b",
            "--output",
            "E1a..E3d",
            "--label",
            "label",
            "--test-fraction",
            "0.2",
            "--seed",
            "4",
            "--save",
            "model.json",
            "--k-selection",
            "stability:4",
        ],
    ));
    let line = out
        .lines()
        .find(|l| l.contains("chosen by stability"))
        .unwrap_or_else(|| panic!("{out}"));
    let pairs: Vec<(usize, f64)> = line
        .split("index): ")
        .nth(1)
        .unwrap()
        .split(", ")
        .map(|p| {
            let (k, s) = p.split_once(' ').unwrap();
            (k.parse().unwrap(), s.parse().unwrap())
        })
        .collect();
    assert_eq!(pairs.len(), 9, "{line}");
    // The printed values are rounded to 3 decimals: k*'s is the largest.
    let best = pairs.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let k: usize = out
        .split("k* = ")
        .nth(1)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let chosen = pairs
        .iter()
        .find(|p| p.0 == k)
        .unwrap_or_else(|| panic!("k* {k} not in {line}"));
    assert_eq!(chosen.1, best, "{line}");
    let o = afford(&dir, &["learn", "--k-selection", "stability:1"]);
    assert!(!o.status.success());
    let err = crate::common::stderr(&o);
    assert!(err.contains("stability:N") && err.contains("2..=100"), "{err}");
}
