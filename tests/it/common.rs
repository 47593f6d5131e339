//! Helpers shared by the end-to-end tests: running the `afford` binary in a
//! scratch folder and reading what it printed.

#![allow(dead_code)] // each test file uses its own subset

use std::path::Path;
use std::process::{Command, Output};

/// Runs `afford ARGS…` in `dir`.
pub fn afford(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_afford"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the afford binary runs")
}

/// Bytes printed, as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// What a run printed on standard output.
pub fn stdout(o: &Output) -> String {
    text(&o.stdout)
}

/// What a run printed on standard error.
pub fn stderr(o: &Output) -> String {
    text(&o.stderr)
}

/// A fresh, empty folder for one test (`name` keeps tests apart), removed
/// when the test ends. A failing test keeps it and prints where it is, so
/// what the binary wrote can be looked at.
pub fn scratch(name: &str) -> Scratch {
    let dir = tempfile::Builder::new()
        .prefix(&format!("afford-e2e-{name}-"))
        .tempdir()
        .expect("a scratch folder can be made");
    Scratch(Some(dir))
}

/// The folder [`scratch`] made; dereferences to its path.
pub struct Scratch(Option<tempfile::TempDir>);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.0.as_ref().expect("present until dropped").path()
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        self
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if let Some(dir) = self.0.take() {
            if std::thread::panicking() {
                eprintln!("test failed; its folder is kept at {}", dir.keep().display());
            }
        }
    }
}

/// Writes the three-class dual-view set (Sec. 7.2.1.1, drawn from `seed`) as
/// a user's CSV: columns x1…x13, y1…y13 and a label column `kind`
/// (rolls / slides / topples).
pub fn write_three_class_csv(path: &Path, seed: u64) {
    let d = afford_learner::synthetic::three_class_dual_view(seed);
    let head: Vec<String> = (1..=13)
        .map(|i| format!("x{i}"))
        .chain((1..=13).map(|i| format!("y{i}")))
        .chain(["kind".to_string()])
        .collect();
    let mut s = head.join(",") + "\n";
    for i in 0..d.len() {
        let row: Vec<String> = d.inputs[i].iter().chain(&d.outputs[i]).map(|v| v.to_string()).collect();
        s.push_str(&format!(
            "{},{}\n",
            row.join(","),
            ["rolls", "slides", "topples"][d.labels[i]]
        ));
    }
    std::fs::write(path, s).unwrap();
}
