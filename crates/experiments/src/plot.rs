//! Figure 7.1: bar plots of the final feature-relevance weights, averaged
//! over all folds and trials, one PNG per dataset with a group of bars per
//! feature (one bar per learner).
//!
//! Text is drawn with a TrueType font read at run time from the usual
//! system locations (DejaVu Sans, Liberation Sans); without one the plot is
//! drawn without captions, labels or legend rather than failing.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

use crate::error::{ExperimentError, Result};

const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers a system font with plotters once; whether one was found.
fn font_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        for p in FONT_PATHS {
            if let Ok(bytes) = std::fs::read(p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Draws a grouped bar plot of relevance weights to `path` (PNG):
/// `series[j] = (learner name, weights per feature)`.
pub fn relevance_bars(path: &Path, title: &str, series: &[(String, Vec<f64>)]) -> Result<()> {
    let err = |e: String| ExperimentError::Write {
        path: path.display().to_string(),
        message: e,
    };
    let dim = series.first().map_or(0, |s| s.1.len());
    if dim == 0 || series.is_empty() {
        return Err(err("nothing to plot".into()));
    }
    let text = font_ready();
    let ymax = series
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-3)
        * 1.35;
    let width = (220 + dim as u32 * (14 * series.len() as u32 + 10)).clamp(640, 2400);
    let root = BitMapBackend::new(path, (width, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut builder = ChartBuilder::on(&root);
    builder.margin(12);
    if text {
        builder
            .caption(title, ("sans-serif", 20))
            .x_label_area_size(36)
            .y_label_area_size(50);
    }
    let mut chart = builder
        .build_cartesian_2d(-0.5..dim as f64 - 0.5, 0.0..ymax)
        .map_err(|e| err(e.to_string()))?;
    if text {
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(dim + 1)
            .x_label_formatter(&|v| {
                if (v - v.round()).abs() < 1e-6 && *v >= 0.0 {
                    format!("{}", v.round() as usize + 1)
                } else {
                    String::new()
                }
            })
            .x_desc("feature")
            .y_desc("mean final λ")
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    let k = series.len() as f64;
    let bar = 0.8 / k;
    for (j, (name, w)) in series.iter().enumerate() {
        let colour = COLOURS[j % COLOURS.len()];
        let rects = w.iter().enumerate().map(move |(l, &v)| {
            let x0 = l as f64 - 0.4 + j as f64 * bar;
            Rectangle::new([(x0, 0.0), (x0 + bar, v.max(0.0))], colour.filled())
        });
        let drawn = chart.draw_series(rects).map_err(|e| err(e.to_string()))?;
        if text {
            drawn
                .label(name.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour.filled()));
        }
    }
    if text {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_png() {
        let dir = std::env::temp_dir().join(format!("afford-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bars.png");
        let s = vec![
            ("A".to_string(), vec![0.5, 0.3, 0.2]),
            ("B".to_string(), vec![0.1, 0.1, 0.8]),
        ];
        relevance_bars(&p, "test", &s).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).ok();
        assert!(relevance_bars(&p, "empty", &[]).is_err());
    }
}
