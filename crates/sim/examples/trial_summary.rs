//! Runs one push trial's physics and prints a summary of the ground truth.
//!
//! `cargo run --example trial_summary -- scenes/kuka.toml handball flat_perpendicular centre 3`

use afford_sim::scene::Scene;
use afford_sim::trial::{simulate_trial, TrialRequest};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("usage: trial_summary SCENE OBJECT [POSE] [PUSH] [SEED]");
        std::process::exit(2);
    }
    let run = || -> afford_sim::Result<()> {
        let scene = Scene::load(&args[0])?;
        let req = TrialRequest {
            object: args[1].clone(),
            pose: args.get(2).cloned(),
            push: args.get(3).cloned(),
            seed: args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0),
        };
        let t0 = std::time::Instant::now();
        let g = simulate_trial(&scene, &req)?;
        let el = t0.elapsed().as_secs_f64();
        let first = &g.steps[0];
        let stop = g.at(g.push_end).unwrap();
        let last = g.last().unwrap();
        let sp = |r: &afford_sim::trial::StepRecord| {
            (r.linvel[0].powi(2) + r.linvel[1].powi(2) + r.linvel[2].powi(2)).sqrt()
        };
        println!(
            "outcome {:?}, {} steps in {:.3} s ({:.0} steps/s)",
            g.outcome,
            g.steps.len(),
            el,
            g.steps.len() as f64 / el
        );
        println!(
            "contact {:?}, push {:.3}..{:.3} s, jitter {:?}",
            g.contact_interval, g.push_start, g.push_end, g.jitter
        );
        println!("start  {:?}", first.position);
        println!("stop   {:?} speed {:.4}", stop.position, sp(stop));
        println!("final  {:?} t {:.3} quat {:?}", last.position, last.t, last.orientation);
        let max_dev = g
            .steps
            .iter()
            .map(|s| {
                ((s.tool[0] - s.tool_command[0]).powi(2)
                    + (s.tool[1] - s.tool_command[1]).powi(2)
                    + (s.tool[2] - s.tool_command[2]).powi(2))
                .sqrt()
            })
            .fold(0.0f32, f32::max);
        let max_tilt = g.steps.iter().map(|s| s.tool_tilt).fold(0.0f32, f32::max);
        println!(
            "max tool deviation {:.2} mm, max tilt {:.3} deg",
            max_dev * 1e3,
            max_tilt.to_degrees()
        );
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
