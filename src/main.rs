//! `afford`: self-supervised learning of object push affordances from the
//! command line.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod commands;
mod data;

/// Learn object affordances online, without labels, from two co-occurring
/// data views (Ridge, 2014).
#[derive(Debug, Parser)]
#[command(name = "afford", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run an online push campaign: the robot pushes objects, predicts each
    /// one's affordance before the push and learns from what it sees
    /// (Secs. 7.3–7.4 in simulation); `export`, `merge`, `report` work on a
    /// campaign folder.
    Campaign(Box<commands::campaign::CampaignArgs>),
    /// Train the self-supervised multi-view learner online and report the
    /// classes it discovered.
    Learn(commands::learn::LearnArgs),
    /// Predict the class of every row of a CSV file with a saved learner.
    Predict(commands::predict::PredictArgs),
    /// Reproduce the thesis's Tables 7.2/7.3 (supervised relevance
    /// determination) or the online curves of Sec. 7.2 (synthetic, synthetic-5class).
    Reproduce(commands::reproduce::ReproduceArgs),
    /// Online class-discovery and class-prediction curves of self-supervised
    /// (and supervised) learners on a two-view CSV file (Sec. 7.2.2).
    Evaluate(commands::evaluate::EvaluateArgs),
    /// Cross-validate supervised LVQ learners on a labelled CSV file.
    Cv(commands::cv::CvArgs),
    /// Render the pre-push colour image, depth PNG and PLY of an object in a
    /// simulated scene.
    Render(commands::sim::RenderArgs),
    /// Run one simulated push trial and write its video, depth before and
    /// after, and true trajectory.
    Push(commands::sim::PushArgs),
    /// Segment, track and describe recorded push trials: object features
    /// (O^a, O^b or O^c) and effect features (E^a, E^d or E^b, E^c) as CSV,
    /// with masks, clouds and trajectories (Sec. 6.2).
    Perceive(commands::perceive::PerceiveArgs),
    /// Score perception against the simulator's ground truth over a seed
    /// set: mask IoU, object-cloud purity, tracking error, contact-frame
    /// error and failures, per rig, video size and sensor model.
    ScorePerception(commands::score::ScoreArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Campaign(a) => commands::campaign::run_command(*a),
        Command::Learn(a) => commands::learn::run(a),
        Command::Predict(a) => commands::predict::run(a),
        Command::Reproduce(a) => commands::reproduce::run(a),
        Command::Evaluate(a) => commands::evaluate::evaluate(a),
        Command::Cv(a) => commands::cv::run(a),
        Command::Render(a) => commands::sim::render(a),
        Command::Push(a) => commands::sim::push(a),
        Command::Perceive(a) => commands::perceive::run(a),
        Command::ScorePerception(a) => commands::score::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
