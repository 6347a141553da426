//! The `sbw` command-line tool.
//!
//! `sbw demo` runs the main job on built-in defaults; `sbw params` shows,
//! checks and writes parameter files. Errors are printed as one
//! `error: …` line (exit code 1); usage errors exit with code 2, and so
//! does `sbw tune` when the request is infeasible.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;

/// Haptic feedback control for steer-by-wire force-feedback wheels
/// (Chugh et al., ITSC 2018).
#[derive(Parser)]
#[command(name = "sbw", version, about, long_about = None)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the demonstration on the built-in defaults.
    Demo(cli::demo::DemoArgs),
    /// One closed-loop run with a virtual driver, logged to MCAP or CSV.
    Simulate(cli::simulate::SimulateArgs),
    /// Margins, bandwidths and the reproduction table; figure sweeps.
    Analyze(cli::analyze::AnalyzeArgs),
    /// Identify J_mot, b_mot from a logged test (paper §II.C–D, Fig. 2).
    Identify(cli::identify::IdentifyArgs),
    /// Tune the torque or position gains to a phase margin and bandwidth
    /// (exit code 2 when infeasible).
    Tune(cli::tune::TuneArgs),
    /// Show, check or write parameter sets.
    #[command(subcommand)]
    Params(cli::params::ParamsCommand),
    /// Decode a bus log (candump, ASC, BLF, MDF4 CAN bus logging) with the
    /// CAN codecs or DBC files: summary, optional CSV.
    Replay(cli::replay::ReplayArgs),
    /// Drive the feedback motor over CAN at 1 kHz (virtual bus or SocketCAN).
    Run(cli::run::RunArgs),
    /// The simulated rig (plant, drive, torque sensor) on a SocketCAN bus.
    VirtualWheel(cli::run::VirtualWheelArgs),
    /// Log tools: `sbw log recover FILE` repairs a cut-off MCAP log.
    #[command(subcommand)]
    Log(cli::log::LogCommand),
}

fn main() -> ExitCode {
    let args = Args::parse();
    let result = match args.command {
        Command::Analyze(a) => cli::analyze::run(&a),
        Command::Demo(a) => cli::demo::run(&a),
        Command::Identify(a) => cli::identify::run(&a),
        Command::Log(c) => cli::log::run(&c),
        Command::Params(c) => cli::params::run(&c),
        Command::Replay(a) => cli::replay::run(&a),
        Command::Run(a) => cli::run::run(&a),
        Command::VirtualWheel(a) => cli::run::virtual_wheel(&a),
        Command::Simulate(a) => cli::simulate::run(&a),
        Command::Tune(a) => match cli::tune::run(&a) {
            Ok(cli::tune::Status::Tuned) => Ok(()),
            Ok(cli::tune::Status::Infeasible) => return ExitCode::from(2),
            Err(e) => Err(e),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            let mut source = e.source();
            while let Some(s) = source {
                eprintln!("  caused by: {s}");
                source = s.source();
            }
            ExitCode::FAILURE
        }
    }
}
