//! The campaign log: JSON Lines, one header line naming the campaign and
//! one line per trial, appended and flushed as each trial completes.
//!
//! ```text
//! {"format":"afford-campaign","version":1,"spec":{…},"object_names":[…],"effect_names":[…],"shard":null,…}
//! {"trial":0,"object":"pepsi_can","pose":"flat_perpendicular",…,"features":{…},"prediction":{…},"truth":{…}}
//! …
//! ```
//!
//! A process killed while writing leaves at most one torn last line:
//! [`read_log`] detects it (no final newline, or not valid JSON) and cuts it
//! off, so only that trial is redone. Any other unreadable line is an error
//! naming the line.

use std::io::Write;
use std::path::{Path, PathBuf};

use afford_sim::physics::Jittered;
use serde::{Deserialize, Serialize};

use crate::error::{Result, RigError};
use crate::observe::Features;
use crate::plan::{CampaignSpec, PlannedTrial};
use crate::truth::TruthRecord;

/// The `format` of a campaign log's header.
pub const FORMAT: &str = "afford-campaign";
/// The log version this build writes and reads.
pub const VERSION: u32 = 1;

/// The first line of a campaign log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// The scene file the campaign ran (absolute where it could be resolved).
    pub scene_path: String,
    /// The campaign.
    pub spec: CampaignSpec,
    /// Names of the logged object features.
    pub object_names: Vec<String>,
    /// Names of the logged effect features.
    pub effect_names: Vec<String>,
    /// `Some((i, n))` for shard `i` of `n`: observations only, learned by `merge`.
    pub shard: Option<(usize, usize)>,
    /// The saved learner of a frozen (predict-only) campaign.
    pub frozen_model: Option<String>,
}

/// The learner's answer for a trial, given before the push.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictionRecord {
    /// The predicted affordance class (an output meta-cluster, 0-based), if any.
    pub class: Option<usize>,
    /// Its posteriors over the `k*` classes (Alg. 4).
    pub posteriors: Option<Vec<f64>>,
    /// The number of classes the learner saw at that time.
    pub k_star: usize,
    /// The cluster the trial's effect fell into under the same classifier
    /// (filled in after the push, before the update).
    pub effect_class: Option<usize>,
    /// Scoring: the ground-truth label the predicted class was matched to
    /// on the earlier trials (Sec. 7.2.2), if any.
    pub matched_label: Option<String>,
    /// Scoring: the matched label equals this trial's ground truth.
    pub correct: bool,
    /// Scoring, Sec. 7.2.2's stricter form: also the effect fell into the predicted class.
    pub correct_strict: bool,
}

/// One trial of the campaign log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// The planned trial (index, object, pose, push, seed).
    #[serde(flatten)]
    pub planned: PlannedTrial,
    /// The drawn perturbation (offset, yaw, friction, mass).
    pub jitter: Jittered,
    /// What perception extracted; `None` when it failed.
    pub features: Option<Features>,
    /// Why perception failed.
    pub failure: Option<String>,
    /// The prediction made before the push (`None` in a shard, or before the
    /// learner could classify).
    pub prediction: Option<PredictionRecord>,
    /// Whether the learner was updated with this trial.
    pub learned: bool,
    /// Ground truth, for scoring only.
    pub truth: TruthRecord,
}

/// An open campaign log, appended to line by line.
pub struct LogWriter {
    path: PathBuf,
    file: std::fs::File,
}

impl LogWriter {
    /// Creates `path` with its header; an error if it exists.
    pub fn create(path: &Path, header: &Header) -> Result<LogWriter> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| RigError::io(path, e))?;
        let mut w = LogWriter {
            path: path.to_path_buf(),
            file,
        };
        w.append(header)?;
        Ok(w)
    }

    /// Opens an existing log (already repaired by [`read_log`]) for appending.
    pub fn append_to(path: &Path) -> Result<LogWriter> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| RigError::io(path, e))?;
        Ok(LogWriter {
            path: path.to_path_buf(),
            file,
        })
    }

    /// Appends one line and flushes it to disk.
    pub fn append<T: Serialize>(&mut self, value: &T) -> Result<()> {
        let mut line = serde_json::to_string(value).map_err(|e| RigError::io(&self.path, e))?;
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .and_then(|_| self.file.sync_data())
            .map_err(|e| RigError::io(&self.path, e))
    }
}

/// A log read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// The header.
    pub header: Header,
    /// The trials, in order.
    pub trials: Vec<TrialRecord>,
    /// Whether a torn last line was cut off.
    pub repaired: bool,
}

/// Reads a campaign log. With `repair`, a torn last line is cut off the
/// file; without, it is only left out of the result.
pub fn read_log(path: &Path, repair: bool) -> Result<Log> {
    let bytes = std::fs::read(path).map_err(|e| RigError::io(path, e))?;
    let shown = path.display().to_string();
    let bad = |line: usize, message: String| RigError::Log {
        path: shown.clone(),
        line,
        message,
    };
    let mut lines: Vec<&[u8]> = bytes.split_inclusive(|&b| b == b'\n').collect();
    let mut keep = bytes.len();
    let mut repaired = false;
    // A torn last line: no newline, or not valid JSON.
    if let Some(last) = lines.last() {
        let complete = last.ends_with(b"\n");
        let parses = serde_json::from_slice::<serde_json::Value>(last).is_ok();
        if !complete || !parses {
            keep -= last.len();
            lines.pop();
            repaired = true;
        }
    }
    if lines.is_empty() {
        return Err(bad(1, "no header line: not a campaign log, or empty".into()));
    }
    let header: Header = serde_json::from_slice(lines[0]).map_err(|e| bad(1, format!("header: {e}")))?;
    if header.format != FORMAT {
        return Err(bad(
            1,
            format!("format `{}`: not a campaign log ({FORMAT})", header.format),
        ));
    }
    if header.version != VERSION {
        return Err(bad(
            1,
            format!("log version {} (this build reads version {VERSION})", header.version),
        ));
    }
    let mut trials = Vec::with_capacity(lines.len() - 1);
    for (i, l) in lines.iter().enumerate().skip(1) {
        let r: TrialRecord = serde_json::from_slice(l).map_err(|e| bad(i + 1, format!("trial record: {e}")))?;
        trials.push(r);
    }
    if repaired && repair {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| RigError::io(path, e))?;
        f.set_len(keep as u64).map_err(|e| RigError::io(path, e))?;
        f.sync_data().map_err(|e| RigError::io(path, e))?;
    }
    Ok(Log {
        header,
        trials,
        repaired,
    })
}

/// Serde helpers: NaN (a missing feature) as JSON `null`.
pub(crate) mod nan_as_null_impl {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|x| if x.is_nan() { None } else { Some(*x) }))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Vec<f64>, D::Error> {
        let v: Vec<Option<f64>> = Vec::deserialize(d)?;
        Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_that_is_not_a_log_names_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("campaign.jsonl");
        std::fs::write(&p, "{\"format\":\"other\"}\n").unwrap();
        let e = read_log(&p, false).unwrap_err().to_string();
        assert!(e.contains("campaign.jsonl:1"), "{e}");
        std::fs::write(&p, "").unwrap();
        assert!(read_log(&p, false).is_err());
    }
}
