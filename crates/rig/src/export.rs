//! A campaign's dataset as the CSV `afford learn`, `cv` and `evaluate` read:
//! one row per perceived trial, `trial,object,pose,push,label` and then every
//! object and effect feature by name (empty cell = missing).

use std::io::Write;
use std::path::Path;

use crate::error::{Result, RigError};
use crate::log::Log;

/// Writes the perceived trials of `log` to `path`; returns the rows written.
pub fn export_csv(log: &Log, path: &Path) -> Result<usize> {
    let mut out = String::new();
    let h = &log.header;
    let mut header = vec!["trial", "object", "pose", "push", "label"];
    header.extend(h.object_names.iter().map(String::as_str));
    header.extend(h.effect_names.iter().map(String::as_str));
    out.push_str(&header.join(","));
    out.push('\n');
    let mut rows = 0;
    for r in &log.trials {
        let Some(f) = &r.features else { continue };
        let t = &r.planned;
        out.push_str(&format!(
            "{:04}-{},{},{},{},{}",
            t.trial, t.object, t.object, t.pose, t.push, r.truth.label
        ));
        for v in f.object.iter().chain(&f.effect) {
            out.push(',');
            if v.is_finite() {
                out.push_str(&format!("{v}"));
            }
        }
        out.push('\n');
        rows += 1;
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| RigError::io(dir, e))?;
    }
    let mut f = std::fs::File::create(path).map_err(|e| RigError::io(path, e))?;
    f.write_all(out.as_bytes()).map_err(|e| RigError::io(path, e))?;
    Ok(rows)
}
