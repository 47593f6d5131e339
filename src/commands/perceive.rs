//! `afford perceive`: object and effect features from recorded push trials
//! (Sec. 6.2), from sensor data only.

use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};

use afford_perception::cloud::{write_ply, PlyFormat};
use afford_perception::perceive::{mask_image, perceive_trial, PerceiveParams, Rig, TrialPerception};
use afford_perception::trial_folder::TrialFolder;

use super::CliError;

/// Arguments of `afford perceive`.
#[derive(Debug, clap::Args)]
pub struct PerceiveArgs {
    /// A trial folder written by `afford push` (or recorded by a real rig in
    /// the same layout, crates/sim/README.md), or a folder of such trial
    /// folders. Repeatable.
    #[arg(long, required = true)]
    pub frames: Vec<PathBuf>,
    /// Output folder: features-katana.csv / features-kuka.csv (one row per
    /// trial), failures.csv, and per trial its masks (PNG), segmented clouds
    /// (PLY) and tracked trajectory (CSV).
    #[arg(long, default_value = "out/perceive")]
    pub out: PathBuf,
    /// Seed of RANSAC and of the particle filter.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

fn write_err(path: &Path, e: impl std::fmt::Display) -> CliError {
    CliError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// The trial folders named by `--frames`: each folder itself if it is a
/// trial, otherwise its sub-folders that are, sorted.
fn trial_folders(dirs: &[PathBuf]) -> Result<Vec<PathBuf>, CliError> {
    let mut out = Vec::new();
    for d in dirs {
        if d.join("sensors").is_dir() {
            out.push(d.clone());
            continue;
        }
        let entries = std::fs::read_dir(d).map_err(|e| CliError::Usage(format!("--frames {}: {e}", d.display())))?;
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.join("sensors").is_dir())
            .collect();
        if found.is_empty() {
            return Err(CliError::Usage(format!(
                "--frames {}: neither a trial folder (with sensors/) nor a folder of trial folders",
                d.display()
            )));
        }
        found.sort();
        out.extend(found);
    }
    Ok(out)
}

fn trial_name(dir: &Path) -> String {
    dir.file_name()
        .map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// Appends one row to `path`, writing `header` first if the file is new.
fn append_row(path: &Path, header: &str, row: &str) -> Result<(), CliError> {
    let new = !path.exists();
    let mut f = OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| write_err(path, e))?;
    if new {
        writeln!(f, "{header}").map_err(|e| write_err(path, e))?;
    }
    writeln!(f, "{row}").map_err(|e| write_err(path, e))
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn write_trial_outputs(dir: &Path, p: &TrialPerception) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| write_err(dir, e))?;
    let mut segs = vec![("before", &p.before)];
    if let Some(a) = &p.after {
        segs.push(("after", a));
    }
    for (stage, s) in segs {
        let m = dir.join(format!("mask_{stage}.png"));
        mask_image(&s.mask).save(&m).map_err(|e| write_err(&m, e))?;
        let c = dir.join(format!("object_{stage}.ply"));
        write_ply(&c, &s.object, PlyFormat::BinaryLittleEndian).map_err(|e| write_err(&c, e))?;
    }
    let t = dir.join("trajectory.csv");
    let mut s = String::from("frame,t,x,y,z,window_u,window_v,window_half_w,window_half_h\n");
    for q in &p.trajectory.points {
        let w = q.window.map_or(",,,".to_string(), |w| {
            format!(
                "{:.2},{:.2},{:.2},{:.2}",
                w.centre[0], w.centre[1], w.half_size[0], w.half_size[1]
            )
        });
        s.push_str(&format!(
            "{},{:.6},{:.6},{:.6},{:.6},{w}\n",
            q.frame, q.t, q.position[0], q.position[1], q.position[2]
        ));
    }
    std::fs::write(&t, s).map_err(|e| write_err(&t, e))
}

fn fmt_value(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v}")
    }
}

/// Runs `afford perceive`.
pub fn run(a: PerceiveArgs) -> Result<(), CliError> {
    let trials = trial_folders(&a.frames)?;
    std::fs::create_dir_all(&a.out).map_err(|e| write_err(&a.out, e))?;
    // The row files are appended trial by trial (an interrupted run keeps
    // what it perceived); a new run starts them afresh.
    for f in ["features-katana.csv", "features-kuka.csv", "failures.csv"] {
        let p = a.out.join(f);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| write_err(&p, e))?;
        }
    }
    let mut params = PerceiveParams::default();
    params.katana_segmentation.ransac.seed = a.seed;
    params.kuka_segmentation.ransac.seed = a.seed;
    params.colour_tracking.particle.seed = a.seed;
    let (mut ok, mut failed) = (0usize, 0usize);
    for dir in &trials {
        let name = trial_name(dir);
        let result = TrialFolder::open(dir).and_then(|f| perceive_trial(&f, &params));
        match result {
            Ok(p) => {
                write_trial_outputs(&a.out.join(&name), &p)?;
                let rig = match p.rig {
                    Rig::Katana => "katana",
                    Rig::Kuka => "kuka",
                };
                let names: Vec<&str> = p
                    .object_features
                    .names()
                    .iter()
                    .chain(p.effect_features.names())
                    .map(String::as_str)
                    .collect();
                let header = format!("trial,contact_frame,{}", names.join(","));
                let values: Vec<String> = p
                    .object_features
                    .values()
                    .iter()
                    .chain(p.effect_features.values())
                    .map(|&v| fmt_value(v))
                    .collect();
                let row = format!("{},{},{}", csv_field(&name), p.contact_frame, values.join(","));
                append_row(&a.out.join(format!("features-{rig}.csv")), &header, &row)?;
                println!(
                    "{name}: {rig}, {} object and {} effect features, contact at frame {}, {} object points",
                    p.object_features.len(),
                    p.effect_features.len(),
                    p.contact_frame,
                    p.before.object.len()
                );
                ok += 1;
            }
            Err(e) => {
                append_row(
                    &a.out.join("failures.csv"),
                    "trial,error",
                    &format!("{},{}", csv_field(&name), csv_field(&e.to_string())),
                )?;
                eprintln!("{name}: {e}");
                failed += 1;
            }
        }
    }
    println!(
        "{ok} trial(s) perceived, {failed} failed; results in {}",
        a.out.display()
    );
    if ok == 0 {
        return Err(CliError::Usage("no trial could be perceived (see failures.csv)".into()));
    }
    Ok(())
}
