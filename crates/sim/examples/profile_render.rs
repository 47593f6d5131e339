//! Renders the KUKA scene repeatedly (for profiling the ray caster).
//!
//! `cargo run --release --example profile_render -- [N] [WIDTH HEIGHT] [colour]`
use afford_sim::camera::Camera;
use afford_sim::physics::{Jittered, Rig};
use afford_sim::render::RenderScene;
use afford_sim::scene::Scene;
fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = a.first().and_then(|s| s.parse().ok()).unwrap_or(20);
    let w: u32 = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(640);
    let h: u32 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(480);
    let colour = a.get(3).is_some_and(|s| s == "colour");
    let s = Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/kuka.toml")).expect("scene");
    let mut rig = Rig::new(&s).expect("rig");
    let o = s.object("handball").expect("object");
    rig.place_object(
        &s,
        o,
        s.pose("flat_perpendicular").expect("pose"),
        0.0,
        Jittered::draw(&s, o, 0),
    );
    let rs = RenderScene::from_rig(&rig, &s.lighting);
    let cam = Camera::from_spec(&s.cameras[0]).scaled(w, h);
    let t0 = std::time::Instant::now();
    let mut px = 0usize;
    for _ in 0..n {
        px += rs.render(&cam, colour).instance.iter().filter(|&&i| i > 0).count();
    }
    println!(
        "{:.3} ms per frame ({} items, {} hit px)",
        t0.elapsed().as_secs_f64() * 1e3 / n as f64,
        rs.items.len(),
        px / n
    );
}
