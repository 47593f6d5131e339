//! Runs every object × pose × push of a scene (physics only) and prints the
//! outcome and the object's displacement — a quick look at what the physics
//! does with the whole catalogue.
//!
//! `cargo run --release --example sweep -- scenes/kuka.toml [SEED]`

use afford_sim::scene::Scene;
use afford_sim::trial::{simulate_trial, TrialRequest};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = a.first() else {
        eprintln!("usage: sweep SCENE [SEED]");
        std::process::exit(2);
    };
    let seed = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    let scene = match Scene::load(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    println!("object,pose,push,outcome,dx,dy,tilt_deg,final_speed");
    for object in &scene.objects {
        for pose in scene.poses.keys() {
            for push in scene.pushes.keys() {
                let req = TrialRequest {
                    object: object.clone(),
                    pose: Some(pose.clone()),
                    push: Some(push.clone()),
                    seed,
                };
                match simulate_trial(&scene, &req) {
                    Ok(g) => {
                        let (first, last) = (&g.steps[0], g.steps.last().unwrap_or(&g.steps[0]));
                        // Tilt: angle between the object's initial and final "up" axes.
                        let up = |q: [f32; 4]| {
                            let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
                            // Third column of the rotation matrix: R·(local axis that was up).
                            [
                                2.0 * (x * z + w * y),
                                2.0 * (y * z - w * x),
                                1.0 - 2.0 * (x * x + y * y),
                            ]
                        };
                        let (a0, a1) = (up(first.orientation), up(last.orientation));
                        let dot = (a0[0] * a1[0] + a0[1] * a1[1] + a0[2] * a1[2]).clamp(-1.0, 1.0);
                        let v = (last.linvel[0].powi(2) + last.linvel[1].powi(2) + last.linvel[2].powi(2)).sqrt();
                        println!(
                            "{object},{pose},{push},{:?},{:.3},{:.3},{:.0},{:.3}",
                            g.outcome,
                            last.position[0] - first.position[0],
                            last.position[1] - first.position[1],
                            dot.acos().to_degrees(),
                            v
                        );
                    }
                    Err(e) => println!("{object},{pose},{push},error: {e},,,,"),
                }
            }
        }
    }
}
