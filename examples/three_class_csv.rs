//! Writes the three-class dual-view set of Sec. 7.2.1.1 as a user's CSV on
//! standard output: columns x1…x13 (input view), y1…y13 (output view) and
//! the label `kind` (rolls / slides / topples), from `DRAWS` independent
//! draws of its 99 pairs (seeds 1…DRAWS), for trying `afford learn` and
//! `afford evaluate` on a data set of a chosen size.
//!
//! `cargo run --release --example three_class_csv -- [DRAWS] > data.csv`

use std::io::Write;

use afford_learner::synthetic::three_class_dual_view;

fn main() -> std::io::Result<()> {
    let draws: u64 = match std::env::args().nth(1) {
        None => 1,
        Some(a) => match a.parse() {
            Ok(n) if n >= 1 => n,
            _ => {
                eprintln!("error: DRAWS must be a whole number of at least 1, got `{a}`");
                std::process::exit(2);
            }
        },
    };
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let head: Vec<String> = (1..=13)
        .map(|i| format!("x{i}"))
        .chain((1..=13).map(|i| format!("y{i}")))
        .chain(["kind".to_string()])
        .collect();
    writeln!(out, "{}", head.join(","))?;
    for seed in 1..=draws {
        let d = three_class_dual_view(seed);
        for i in 0..d.len() {
            let row: Vec<String> = d.inputs[i].iter().chain(&d.outputs[i]).map(|v| v.to_string()).collect();
            writeln!(out, "{},{}", row.join(","), ["rolls", "slides", "topples"][d.labels[i]])?;
        }
    }
    out.flush()
}
