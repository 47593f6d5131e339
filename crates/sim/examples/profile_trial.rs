//! Runs a KUKA push trial's physics repeatedly (for profiling physics + IK).
//!
//! `cargo run --release --example profile_trial -- [N]`
use afford_sim::scene::Scene;
use afford_sim::trial::{simulate_trial, TrialRequest};
fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let s = Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/kuka.toml")).expect("scene");
    let req = TrialRequest {
        object: "coffee_box".into(),
        pose: Some("flat_perpendicular".into()),
        push: Some("centre".into()),
        seed: 1,
    };
    let t0 = std::time::Instant::now();
    let mut steps = 0;
    for _ in 0..n {
        steps += simulate_trial(&s, &req).expect("trial").steps.len();
    }
    let el = t0.elapsed().as_secs_f64();
    println!(
        "{:.0} steps/s ({} steps per trial, {:.1} ms per trial)",
        steps as f64 / el,
        steps / n,
        el * 1e3 / n as f64
    );
}
