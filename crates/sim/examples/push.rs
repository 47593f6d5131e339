//! Runs one push trial and writes its folder (video PNG sequence, depth before
//! and after, true trajectory CSV) — what `afford push` does.
//!
//! `cargo run --release --example push -- scenes/kuka.toml handball OUT_DIR [POSE] [PUSH] [SEED] [WIDTHxHEIGHT]`

use afford_sim::capture::{run_trial, CaptureOptions};
use afford_sim::output::write_trial;
use afford_sim::scene::Scene;
use afford_sim::trial::TrialRequest;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 3 {
        eprintln!("usage: push SCENE OBJECT OUT_DIR [POSE] [PUSH] [SEED] [WIDTHxHEIGHT]");
        std::process::exit(2);
    }
    let run = || -> afford_sim::Result<()> {
        let scene = Scene::load(&a[0])?;
        let req = TrialRequest {
            object: a[1].clone(),
            pose: a.get(3).cloned(),
            push: a.get(4).cloned(),
            seed: a.get(5).and_then(|s| s.parse().ok()).unwrap_or(0),
        };
        let video_size = a.get(6).and_then(|s| {
            let (w, h) = s.split_once('x')?;
            Some((w.parse().ok()?, h.parse().ok()?))
        });
        let t0 = std::time::Instant::now();
        let trial = run_trial(
            &scene,
            &req,
            &CaptureOptions {
                video: true,
                video_size,
                depth_before_after: true,
                background: true,
            },
        )?;
        let sim = t0.elapsed();
        write_trial(std::path::Path::new(&a[2]), &trial)?;
        println!(
            "outcome {:?}; {} steps, {} video frames; simulated and rendered in {:.3} s, written in {:.3} s",
            trial.truth.ground.outcome,
            trial.truth.ground.steps.len(),
            trial.sensors.video.len(),
            sim.as_secs_f64(),
            (t0.elapsed() - sim).as_secs_f64()
        );
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
