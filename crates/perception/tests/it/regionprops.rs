//! O^a against scikit-image `regionprops` on the fixture masks written by
//! `tools/oracles/regionprops.py` (simple shapes and rendered object masks).

use afford_perception::shape2d::{shape2d, BinaryMask, SHAPE2D_NAMES};

#[test]
fn shape_features_agree_with_skimage_to_one_percent() {
    let fix = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fix.join("regionprops.json")).unwrap()).unwrap();
    let masks = json["masks"].as_object().unwrap();
    assert!(masks.len() >= 10, "fixture has {} masks", masks.len());
    assert!(
        masks.keys().any(|k| k.starts_with("katana_") || k.starts_with("kuka_")),
        "a rendered mask"
    );
    let keys = [
        "area",
        "convex_area",
        "eccentricity",
        "equivalent_diameter",
        "extent",
        "filled_area",
        "major_axis_length",
        "minor_axis_length",
        "perimeter",
    ];
    let mut worst = (0.0f64, String::new());
    for (file, want) in masks {
        let img = image::open(fix.join("masks").join(file)).unwrap().to_luma8();
        let got = shape2d(&BinaryMask::from_gray(&img, None)).unwrap().to_array();
        for (i, k) in keys.iter().enumerate() {
            let w = want[k].as_f64().unwrap();
            let rel = if w.abs() < 1e-9 {
                got[i].abs()
            } else {
                ((got[i] - w) / w).abs()
            };
            if rel > worst.0 {
                worst = (rel, format!("{file} {k} ({})", SHAPE2D_NAMES[i]));
            }
            assert!(
                rel <= 0.01,
                "{file}: {k} ({}) = {} but skimage says {w}",
                SHAPE2D_NAMES[i],
                got[i]
            );
        }
    }
    eprintln!(
        "largest relative deviation from skimage: {:.2e} at {}",
        worst.0, worst.1
    );
}
