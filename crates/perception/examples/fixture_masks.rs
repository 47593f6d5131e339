//! Renders object masks with afford-sim and saves them as binary PNGs
//! (0 / 255) under `crates/perception/fixtures/masks/` for the regionprops
//! oracle (`tools/oracles/regionprops.py`). Run from the workspace root:
//! `cargo run -p afford-perception --example fixture_masks`.

use afford_sim::capture::render_pre_push;
use afford_sim::scene::Scene;
use afford_sim::trial::TrialRequest;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/masks");
    std::fs::create_dir_all(&out)?;
    for (scene, object) in [
        ("katana", "pepsi_can"),
        ("katana", "book"),
        ("kuka", "biscuit_box"),
        ("kuka", "handball"),
    ] {
        let s = Scene::load(root.join(format!("scenes/{scene}.toml")))?;
        let req = TrialRequest {
            object: object.into(),
            pose: None,
            push: None,
            seed: 1,
        };
        let pre = match render_pre_push(&s, &req) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("skipping {scene}/{object}: {e}");
                continue;
            }
        };
        // The depth camera's mask (the Katana bumblebee, the KUKA kinect).
        let depth_cam = pre
            .frames
            .iter()
            .find(|f| f.depth.is_some())
            .map(|f| f.camera.name.clone());
        let m = pre
            .truth
            .masks
            .iter()
            .find(|m| Some(&m.camera) == depth_cam.as_ref())
            .ok_or("no mask")?;
        let data: Vec<u8> = m.data.iter().map(|&v| if v == 4 { 255 } else { 0 }).collect();
        let img = image::GrayImage::from_raw(m.width, m.height, data).ok_or("mask size")?;
        let path = out.join(format!("{scene}_{object}.png"));
        img.save(&path)?;
        println!("{} ({} object pixels)", path.display(), m.object_pixels());
    }
    Ok(())
}
