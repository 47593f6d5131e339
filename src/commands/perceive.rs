//! `afford perceive`: object and effect features from recorded push trials
//! (Sec. 6.2), from sensor data only.

use std::collections::{BTreeMap, HashMap};
use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};

use afford_perception::cloud::{write_ply, PlyFormat};
use afford_perception::perceive::{mask_image, perceive_trial, PerceiveParams, Rig, TrialPerception};
use afford_perception::quadric::QuadricFitting;
use afford_perception::trial_folder::TrialFolder;

use super::{csv_field, CliError};

/// Arguments of `afford perceive`.
#[derive(Debug, clap::Args)]
pub struct PerceiveArgs {
    /// A trial folder written by `afford push` (or recorded by a real rig in
    /// the same layout, crates/sim/README.md), or a folder of such trial
    /// folders. Repeatable. A trial is named after its folder: the name is its
    /// row's `trial` and its output folder. A folder reached more than once
    /// (the same path twice, a trial and its parent, a symlink) is perceived
    /// once, with a note on stderr; two different folders with the same name
    /// are an error, naming both, before any trial is perceived or any output
    /// written.
    #[arg(long, required = true)]
    pub frames: Vec<PathBuf>,
    /// Output folder: features-katana.csv / features-kuka.csv (one row per
    /// perceived trial of that rig), failures.csv (header `trial,error`, then
    /// one row per trial that could not be perceived; written even when none
    /// failed), and per trial a folder with its masks (PNG), segmented clouds
    /// (PLY) and tracked trajectory (CSV).
    #[arg(long, default_value = "out/perceive")]
    pub out: PathBuf,
    /// Seed of RANSAC and of the particle filter.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How the curvature features' quadric (Eq. 6.1) is fitted: least-squares
    /// (the thesis) or biweight (robust to stereo depth smeared across the
    /// object's edges; crates/perception/README.md).
    #[arg(long, default_value = "least-squares", value_parser = parse_quadric_fitting)]
    pub curvature_fit: QuadricFitting,
}

/// `--curvature-fit`'s parser.
pub fn parse_quadric_fitting(s: &str) -> Result<QuadricFitting, String> {
    QuadricFitting::parse(s).ok_or_else(|| {
        let names: Vec<&str> = QuadricFitting::ALL.iter().map(|(n, _)| *n).collect();
        format!("`{s}`: expected {}", names.join(" or "))
    })
}

fn write_err(path: &Path, e: impl std::fmt::Display) -> CliError {
    CliError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// One trial to perceive.
#[derive(Debug)]
struct Trial {
    /// Its folder, as reached from `--frames`.
    dir: PathBuf,
    /// Its folder's name: the `trial` of its row and the name of its output folder.
    name: String,
}

fn is_trial(dir: &Path) -> bool {
    dir.join("sensors").is_dir()
}

fn canonical(dir: &Path) -> Result<PathBuf, CliError> {
    std::fs::canonicalize(dir).map_err(|e| CliError::Usage(format!("--frames {}: {e}", dir.display())))
}

/// A trial's name: the last component of its folder as given, or of the
/// folder it resolves to when given as `.` or `..`.
fn trial_name(dir: &Path, canonical: &Path) -> String {
    dir.file_name()
        .or_else(|| canonical.file_name())
        .map_or_else(|| canonical.display().to_string(), |n| n.to_string_lossy().into_owned())
}

/// The trial folders named by `--frames`: each folder itself if it is a
/// trial, otherwise its sub-folders that are, sorted; in the order given.
///
/// A folder reached twice (by the same `--frames` twice, through a trial
/// and its parent, or through a symlink: the same canonical path) is kept
/// once, at its first place, with a note on stderr. Two different folders
/// with the same name would write rows that cannot be told apart into one
/// output folder: that is an error naming them, before any work starts.
fn trial_folders(dirs: &[PathBuf]) -> Result<Vec<Trial>, CliError> {
    let mut args_seen: HashMap<PathBuf, &Path> = HashMap::new();
    // Each trial's canonical path: its folder as first reached, and the
    // --frames argument it was reached from.
    let mut seen: HashMap<PathBuf, (PathBuf, &Path)> = HashMap::new();
    let mut trials: Vec<Trial> = Vec::new();
    for d in dirs {
        let canonical_d = canonical(d)?;
        if let Some(first) = args_seen.get(&canonical_d) {
            eprintln!(
                "note: --frames {} is the same folder as --frames {}; perceived once",
                d.display(),
                first.display()
            );
            continue;
        }
        args_seen.insert(canonical_d, d);
        let found = if is_trial(d) {
            vec![d.clone()]
        } else {
            let entries =
                std::fs::read_dir(d).map_err(|e| CliError::Usage(format!("--frames {}: {e}", d.display())))?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| is_trial(p))
                .collect();
            if found.is_empty() {
                return Err(CliError::Usage(format!(
                    "--frames {}: neither a trial folder (with sensors/) nor a folder of trial folders",
                    d.display()
                )));
            }
            found.sort();
            found
        };
        for dir in found {
            let c = canonical(&dir)?;
            if let Some((first_dir, first_arg)) = seen.get(&c) {
                // Name the earlier folder too when it was spelt differently
                // (through a symlink, or `./`).
                let as_first = if first_dir == &dir {
                    String::new()
                } else {
                    format!(" (as {})", first_dir.display())
                };
                eprintln!(
                    "note: {} (from --frames {}) is already included by --frames {}{as_first}; perceived once",
                    dir.display(),
                    d.display(),
                    first_arg.display()
                );
                continue;
            }
            seen.insert(c.clone(), (dir.clone(), d));
            trials.push(Trial {
                name: trial_name(&dir, &c),
                dir,
            });
        }
    }
    let mut by_name: BTreeMap<&str, Vec<&Path>> = BTreeMap::new();
    for t in &trials {
        by_name.entry(&t.name).or_default().push(&t.dir);
    }
    let clashes: Vec<String> = by_name
        .iter()
        .filter(|(_, dirs)| dirs.len() > 1)
        .map(|(name, dirs)| {
            let dirs: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
            format!("  {name}: {}", dirs.join(", "))
        })
        .collect();
    if !clashes.is_empty() {
        return Err(CliError::Usage(format!(
            "--frames: different trial folders have the same name, and a trial's name is its row's \
             `trial` and its output folder:\n{}\nrename them, or perceive them into separate --out folders",
            clashes.join("\n")
        )));
    }
    Ok(trials)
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
    let mut s = String::from("frame,t,x,y,z,window_u,window_v,window_half_w,window_half_h,qx,qy,qz,qw\n");
    for (i, q) in p.trajectory.points.iter().enumerate() {
        // The depth tracker's rotation since the pre-push model (KUKA).
        let o = p
            .orientations
            .as_ref()
            .and_then(|o| o.get(i))
            .map_or(",,,".to_string(), |o| {
                format!("{:.6},{:.6},{:.6},{:.6}", o[0], o[1], o[2], o[3])
            });
        let w = q.window.map_or(",,,".to_string(), |w| {
            format!(
                "{:.2},{:.2},{:.2},{:.2}",
                w.centre[0], w.centre[1], w.half_size[0], w.half_size[1]
            )
        });
        s.push_str(&format!(
            "{},{:.6},{:.6},{:.6},{:.6},{w},{o}\n",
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

/// The header row of failures.csv.
const FAILURES_HEADER: &str = "trial,error";

/// Runs `afford perceive`.
pub fn run(a: PerceiveArgs) -> Result<(), CliError> {
    let trials = trial_folders(&a.frames)?;
    std::fs::create_dir_all(&a.out).map_err(|e| write_err(&a.out, e))?;
    // The row files are appended trial by trial (an interrupted run keeps
    // what it perceived); a new run starts them afresh. failures.csv is
    // written now, header only, so that it exists after every run that gets
    // this far, whether or not a trial fails.
    for f in ["features-katana.csv", "features-kuka.csv"] {
        let p = a.out.join(f);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| write_err(&p, e))?;
        }
    }
    let failures = a.out.join("failures.csv");
    std::fs::write(&failures, format!("{FAILURES_HEADER}\n")).map_err(|e| write_err(&failures, e))?;
    let mut params = PerceiveParams::default();
    params.katana_segmentation.ransac.seed = a.seed;
    params.kuka_segmentation.ransac.seed = a.seed;
    params.colour_tracking.particle.seed = a.seed;
    params.features3d.quadric_fitting = a.curvature_fit;
    let (mut ok, mut failed) = (0usize, 0usize);
    let mut stdout_error: Option<CliError> = None;
    for Trial { dir, name } in &trials {
        let result = TrialFolder::open(dir).and_then(|f| perceive_trial(&f, &params));
        match result {
            Ok(p) => {
                write_trial_outputs(&a.out.join(name), &p)?;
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
                let row = format!("{},{},{}", csv_field(name), p.contact_frame, values.join(","));
                append_row(&a.out.join(format!("features-{rig}.csv")), &header, &row)?;
                // The campaign goes on if standard output fails; the error is
                // reported once every trial is written.
                let progress = outln!(
                    "{name}: {rig}, {} object and {} effect features, contact at frame {}, {} object points",
                    p.object_features.len(),
                    p.effect_features.len(),
                    p.contact_frame,
                    p.before.object.len()
                );
                if let Err(e) = progress {
                    stdout_error.get_or_insert(e);
                }
                ok += 1;
            }
            Err(e) => {
                append_row(
                    &failures,
                    FAILURES_HEADER,
                    &format!("{},{}", csv_field(name), csv_field(&e.to_string())),
                )?;
                eprintln!("{name}: {e}");
                failed += 1;
            }
        }
    }
    if let Some(e) = stdout_error {
        return Err(e);
    }
    outln!(
        "{ok} trial(s) perceived, {failed} failed; results in {}",
        a.out.display()
    )?;
    if ok == 0 {
        return Err(CliError::Usage(format!(
            "no trial could be perceived (see {})",
            failures.display()
        )));
    }
    Ok(())
}
