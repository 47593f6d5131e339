//! Renders the pre-push scene and writes colour/intensity, 16-bit depth PNG,
//! PLY and camera JSON — what `afford render` does.
//!
//! `cargo run --release --example render -- scenes/katana.toml pepsi_can OUT_DIR [POSE] [PUSH] [SEED]`

use afford_sim::capture::render_pre_push;
use afford_sim::output::write_pre_push;
use afford_sim::scene::Scene;
use afford_sim::trial::TrialRequest;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 3 {
        eprintln!("usage: render SCENE OBJECT OUT_DIR [POSE] [PUSH] [SEED]");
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
        let pre = render_pre_push(&scene, &req)?;
        for p in write_pre_push(std::path::Path::new(&a[2]), &pre)? {
            println!("{}", p.display());
        }
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
