//! `hexcpg`: the command-line program of the hexcpg project.
//!
//! Subcommands: `rollout` (one episode with fixed CPG parameters), `bench` (physics
//! throughput), the GA pipeline (`ga`, `validate`, `merge`), the PGM's (`train`,
//! `evaluate`) the tuned tripod's grid search (`tune-tripod`), the headroom study (`headroom`), the library diagnosis (`diagnose`), the fitted table's condition table and fit (`conditions`, `fit-table`) and
//! the environment server (`serve`, dm_env_rpc over gRPC; the cargo feature `serve`, on by default). Errors print one line
//! naming the bad field and exit with status 2.
//!
//! One file a subcommand, with its flags and its `run`; `flags` holds the flags several
//! subcommands share, `output` the JSON-or-text printing and the flag-error wording.

use std::process::ExitCode;

use clap::error::ErrorKind;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

mod bar;
mod bench;
mod conditions;
mod diagnose;
mod evaluate;
mod fit_table;
mod flags;
mod ga;
mod headroom;
mod merge;
mod output;
mod rollout;
#[cfg(feature = "serve")]
mod serve;
mod table_records;
mod throughput;
mod train;
mod tune_tripod;
mod validate;
mod video;
mod walking;

#[derive(Parser)]
#[command(
    name = "hexcpg",
    version,
    about = "Hexapod CPG simulator and controllers"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Train the PGM on a GA dataset (one candle-nn network per factor) and write the model.
    Train(train::TrainArgs),
    /// The paper's evaluation: paths x terrains x runs for the PGM and the baselines,
    /// Tables I-III, results.json and plots with --out.
    Evaluate(evaluate::EvaluateArgs),
    /// Run one episode with fixed CPG parameters.
    Rollout(rollout::RolloutArgs),
    /// The GA sweep (docs/design.md section 6): one genetic algorithm per (robot, obstacle
    /// height, curvature), rollouts on a thread pool, a checkpoint after every generation, the
    /// dataset written atomically at the end. Defaults are the paper's budget.
    Ga(ga::GaArgs),
    /// Re-scores every record of a GA dataset on obstacle fields the GA never saw, and writes
    /// the dataset with each record's `validation` (train's --max-fell-fraction uses it).
    Validate(validate::ValidateArgs),
    /// Concatenates GA datasets (same obstacle density, no GA run twice) into one: runs in
    /// order, record provenance re-indexed, each part's config kept under config.merged.
    Merge(merge::MergeArgs),
    /// Physics throughput: one episode on one thread, then N episodes on N threads.
    Bench(bench::BenchArgs),
    /// The walking checks at a physics setting (rate, solver passes): the battery of gait runs
    /// and the joint-error bound a setting must pass to replace the default; exit 1 on a fail.
    Walking(walking::WalkingArgs),
    /// The grid search of the tuned-tripod baseline: every (a0, b, h) of a grid on the
    /// protocol's selection episodes (docs/protocol.md), successive halving, the file
    /// `hexcpg evaluate --tuned-tripod` reads.
    TuneTripod(tune_tripod::TuneTripodArgs),
    /// The headroom study: the tuned tripod's failed selection episodes replayed with one
    /// change of gait chosen with hindsight (how many a switch of gait could save, and which).
    Headroom(headroom::HeadroomArgs),
    /// The library diagnosis: every record of a GA library and the two tripods on the same
    /// long rollouts per (robot, obstacle height, curvature): fall hazard, stuck rate and
    /// progress rate, and whether any record beats the tuned tripod.
    Diagnose(diagnose::DiagnoseArgs),
    /// The condition table of the fitted table (issue 35, step 1): the tuned tripod on the
    /// selection episodes, per bin of (obstacle ahead H, |B|) its time, the falls and
    /// time-outs that start there, and the 5 % merge; the file fit-table reads.
    Conditions(conditions::ConditionsArgs),
    /// The fit of the table (issue 35, step 2): per bin CMA-ES on the fitting split, a McNemar
    /// race on the confirming split, checkpoints and --resume; the table as a dataset that
    /// `evaluate --controllers oracle --dataset` plays.
    FitTable(fit_table::FitTableArgs),
    /// What a fitted table plays over a grid of (H, B), as dataset records a PGM trains on
    /// (issue 35, step 3), alone or after a GA library's (--with).
    TableRecords(table_records::TableRecordsArgs),
    /// Serve HexCPG-v0 worlds over DeepMind's dm_env_rpc v1 protocol (gRPC): any dm_env_rpc
    /// client in any language (Python: hexcpg.remote.RemoteEnv) creates, joins and steps them.
    #[cfg(feature = "serve")]
    Serve(serve::ServeArgs),
}

/// The command line parsed, with every subcommand taking negative numbers as values (so that
/// `--population -5` is an error about `--population`, not an unexpected argument `-5`). A
/// parse error prints one `error:` line (clap's message with its context lines joined) and
/// gives exit status 2; `--help` and `--version` print as clap prints them.
fn parse_cli() -> Result<Cli, ExitCode> {
    let cmd = Cli::command().mut_subcommands(|s| s.allow_negative_numbers(true));
    let parsed = cmd
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m));
    parsed.map_err(|e| match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
        _ => {
            eprintln!("error: {}", one_line(&e.to_string()));
            ExitCode::from(2)
        }
    })
}

/// clap's error text as one line: its lines before `Usage:` or `For more information`, trimmed
/// and joined (`the following required arguments were not provided: --out <OUT>`).
fn one_line(text: &str) -> String {
    let mut parts = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if line.starts_with("Usage:") || line.starts_with("For more information") {
            break;
        }
        if !line.is_empty() {
            parts.push(line.strip_prefix("error: ").unwrap_or(line));
        }
    }
    let mut out = String::new();
    for (i, p) in parts.iter().enumerate() {
        if i > 0 {
            out.push_str(if parts[i - 1].ends_with(':') {
                " "
            } else {
                "; "
            });
        }
        out.push_str(p);
    }
    out
}

fn main() -> ExitCode {
    let cli = match parse_cli() {
        Ok(c) => c,
        Err(code) => return code,
    };
    let result = match cli.command {
        Command::Train(a) => train::run(&a),
        Command::Evaluate(a) => evaluate::run(&a),
        Command::Rollout(a) => rollout::run(&a),
        Command::Ga(a) => ga::run(&a),
        Command::Validate(a) => validate::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Walking(a) => walking::run(&a),
        Command::TuneTripod(a) => tune_tripod::run(&a),
        Command::Headroom(a) => headroom::run(&a),
        Command::Diagnose(a) => diagnose::run(&a),
        Command::Conditions(a) => conditions::run(&a),
        Command::FitTable(a) => fit_table::run(&a),
        Command::TableRecords(a) => table_records::run(&a),
        #[cfg(feature = "serve")]
        Command::Serve(a) => serve::run_serve(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
