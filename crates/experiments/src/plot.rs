//! Figure 7.1 (and 7.9, 7.14): bar plots of the final feature-relevance
//! weights, averaged over all folds and trials, with a group of bars per
//! feature (one bar per learner); and the online curves of Figs. 7.4–7.13
//! (mean ± one standard deviation over runs, the phase switch dashed).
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

/// Registers a system font with plotters once (as `sans-serif`); whether
/// one was found. Plots drawn without one have no text.
pub fn font_ready() -> bool {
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
/// `series[j] = (learner name, weights per feature)`, the bars labelled by
/// `feature_names` (by number, from 1, where it is empty or too short). The
/// legend sits to the right of the bars.
pub fn relevance_bars(path: &Path, title: &str, feature_names: &[String], series: &[(String, Vec<f64>)]) -> Result<()> {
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
    let legend_width = if text { 260 } else { 0 };
    let root = BitMapBackend::new(path, (width + legend_width, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (plot_area, legend_area) = root.split_horizontally(width);
    let mut builder = ChartBuilder::on(&plot_area);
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
                    let i = v.round() as usize;
                    feature_names.get(i).cloned().unwrap_or_else(|| format!("{}", i + 1))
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
        chart.draw_series(rects).map_err(|e| err(e.to_string()))?;
        if text {
            let y = 40 + 22 * j as i32;
            legend_area
                .draw(&Rectangle::new([(8, y - 5), (18, y + 5)], colour.filled()))
                .map_err(|e| err(e.to_string()))?;
            legend_area
                .draw(&Text::new(name.clone(), (24, y - 7), ("sans-serif", 14)))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// One line of [`line_bands`]: a name, x values, means and standard deviations.
pub struct Band<'a> {
    /// Legend entry.
    pub name: &'a str,
    /// x values.
    pub x: &'a [f64],
    /// Mean at each x.
    pub mean: &'a [f64],
    /// Standard deviation at each x (the band is mean ± one s.d.).
    pub std: &'a [f64],
}

/// Draws mean curves with ± one standard deviation bands to `path` (PNG),
/// in the style of Figs. 7.4–7.13; `switch` draws a dashed vertical line at
/// the phase switch. y runs from 0 to 1: a band that would pass 1 (or 0)
/// is cut there, and a grey line marks the cut. Each curve has its own
/// colour and marker shape, so coinciding curves stay visible, and a curve
/// identical to an earlier one says so in the legend (`= <name>`). The
/// legend sits to the right of the data; x ticks are whole numbers.
pub fn line_bands(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[Band<'_>],
    switch: Option<f64>,
) -> Result<()> {
    let err = |e: String| ExperimentError::Write {
        path: path.display().to_string(),
        message: e,
    };
    let xmax = lines
        .iter()
        .flat_map(|l| l.x.iter().copied())
        .fold(0.0f64, f64::max)
        .max(1.0);
    if lines.is_empty() {
        return Err(err("nothing to plot".into()));
    }
    let text = font_ready();
    let legend_width = if text { 440 } else { 0 };
    let root = BitMapBackend::new(path, (900 + legend_width, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (plot_area, legend_area) = root.split_horizontally(900);
    let mut builder = ChartBuilder::on(&plot_area);
    builder.margin(14);
    if text {
        builder
            .caption(title, ("sans-serif", 20))
            .x_label_area_size(40)
            .y_label_area_size(50);
    }
    let mut chart = builder
        .build_cartesian_2d(0.0..xmax, 0.0..1.02)
        .map_err(|e| err(e.to_string()))?;
    if text {
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .x_label_formatter(&|v| format!("{:.0}", v))
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    // The band's edge at y = 1.
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 1.0), (xmax, 1.0)],
            RGBColor(160, 160, 160).stroke_width(1),
        )))
        .map_err(|e| err(e.to_string()))?;
    let same = coinciding(lines);
    let same_as = |j: usize| same[j];
    for (j, l) in lines.iter().enumerate() {
        let colour = COLOURS[j % COLOURS.len()];
        let upper =
            l.x.iter()
                .zip(l.mean)
                .zip(l.std)
                .map(|((&x, &m), &s)| (x, (m + s).min(1.0)));
        let lower: Vec<(f64, f64)> =
            l.x.iter()
                .zip(l.mean)
                .zip(l.std)
                .map(|((&x, &m), &s)| (x, (m - s).max(0.0)))
                .collect();
        let band: Vec<(f64, f64)> = upper.chain(lower.into_iter().rev()).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(band, colour.mix(0.15).filled())))
            .map_err(|e| err(e.to_string()))?;
        chart
            .draw_series(LineSeries::new(
                l.x.iter().copied().zip(l.mean.iter().copied()),
                colour.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?;
        // Markers of a shape per curve, a few per curve, offset along x so
        // that coinciding curves show every marker.
        let every = (l.x.len() / 8).max(1);
        let offset = j % every;
        let points =
            l.x.iter()
                .zip(l.mean)
                .skip(offset)
                .step_by(every)
                .map(|(&x, &m)| (x, m));
        for (x, m) in points {
            draw_marker(&mut chart, j, (x, m), colour).map_err(err)?;
        }
        if text {
            let y = 40 + 22 * j as i32;
            legend_area
                .draw(&PathElement::new(vec![(8, y), (30, y)], colour.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?;
            let label = match same_as(j) {
                Some(i) => format!("{} (= {})", l.name, lines[i].name),
                None => l.name.to_string(),
            };
            legend_area
                .draw(&Text::new(label, (36, y - 7), ("sans-serif", 14)))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    if let Some(s) = switch {
        let dashes = (0..40).map(|i| {
            let y0 = i as f64 / 40.0 * 1.02;
            PathElement::new(vec![(s, y0), (s, y0 + 0.0127)], BLACK.stroke_width(1))
        });
        chart.draw_series(dashes).map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// For each curve, the first earlier curve it coincides with (the same x
/// and means within 1e-9), if any.
fn coinciding(lines: &[Band<'_>]) -> Vec<Option<usize>> {
    (0..lines.len())
        .map(|j| {
            (0..j).find(|&i| {
                lines[i].x == lines[j].x
                    && lines[i].mean.len() == lines[j].mean.len()
                    && lines[i]
                        .mean
                        .iter()
                        .zip(lines[j].mean)
                        .all(|(a, b)| (a - b).abs() < 1e-9)
            })
        })
        .collect()
}

/// Curve `j`'s marker at `at`: circle, triangle, square, cross, diamond, …
fn draw_marker<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    j: usize,
    at: (f64, f64),
    colour: RGBColor,
) -> std::result::Result<(), String> {
    let style = colour.stroke_width(2);
    let r = 4;
    let drawn = match j % 5 {
        0 => chart.draw_series(std::iter::once(Circle::new(at, r, style))),
        1 => chart.draw_series(std::iter::once(TriangleMarker::new(at, r + 1, style))),
        2 => chart.draw_series(std::iter::once(
            EmptyElement::at(at) + Rectangle::new([(-r, -r), (r, r)], style),
        )),
        3 => chart.draw_series(std::iter::once(Cross::new(at, r, style))),
        _ => chart.draw_series(std::iter::once(
            EmptyElement::at(at) + Polygon::new(vec![(0, -r - 1), (r + 1, 0), (0, r + 1), (-r - 1, 0)], style),
        )),
    };
    drawn.map(|_| ()).map_err(|e| e.to_string())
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
        let names = vec!["O1a".to_string(), "O2a".to_string()];
        relevance_bars(&p, "test", &names, &s).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).ok();
        assert!(relevance_bars(&p, "empty", &[], &[]).is_err());
    }

    #[test]
    fn writes_a_band_plot() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("curves.png");
        let x = [1.0, 2.0, 3.0];
        let line = Band {
            name: "A",
            x: &x,
            mean: &[0.2, 0.5, 0.9],
            std: &[0.1, 0.1, 0.05],
        };
        line_bands(&p, "t", "samples", "prediction", &[line], Some(1.5)).unwrap();
        assert_eq!(&std::fs::read(&p).unwrap()[1..4], b"PNG");
        // Three curves, the third the same as the first, a band past 1.
        const M1: [f64; 3] = [0.2, 0.5, 0.95];
        const M2: [f64; 3] = [0.1, 0.4, 0.6];
        let band = |name, mean: &'static [f64]| Band {
            name,
            x: &[1.0, 2.0, 3.0],
            mean,
            std: &[0.1, 0.1, 0.2],
        };
        let lines = [band("A", &M1), band("B", &M2), band("C", &M1)];
        assert_eq!(coinciding(&lines), vec![None, None, Some(0)]);
        line_bands(&p, "t", "samples", "prediction", &lines, None).unwrap();
        assert_eq!(&std::fs::read(&p).unwrap()[1..4], b"PNG");
        assert!(line_bands(&p, "t", "x", "y", &[], None).is_err());
    }
}
