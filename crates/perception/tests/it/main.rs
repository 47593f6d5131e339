//! afford-perception's integration tests, built as one test binary (`it`)
//! with a module per area, so `cargo test` compiles and links them once
//! rather than once per file (`common` is shared with the benchmarks).
//! Test names carry the module: `cargo test -p afford-perception --test it
//! tracking::` runs the tracking tests only.

mod common;
mod features;
mod pipeline;
mod regionprops;
mod rendered;
mod segmentation;
mod tracking;
