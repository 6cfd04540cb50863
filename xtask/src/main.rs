//! `cargo xtask`: the commands users type.
//!
//! Exit codes: 0 success; 2 bad input (arguments, scenario, an output directory holding another
//! sweep), reported before any work as one line on stderr, with nothing written; 1 a failure
//! while working (synthesis infeasible, I/O), also one line on stderr.

/// `println!` that ignores a closed stdout (e.g. `cargo xtask model x.json | head`) instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

mod commands;
mod error;
mod paths;
mod print;
mod progress;

use clap::{Parser, Subcommand};
use error::CliError;
use std::process::ExitCode;

/// urt-dobc: DOBC tracking control of urban rail trains (Zhou, Zhang & Yang 2023).
#[derive(Parser, Debug)]
#[command(name = "xtask", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The paper case (scenarios/paper.json): Tables 3 and 4 side by side; report, traces and figures in target/paper/.
    Paper,
    /// Run the four strategies (or --strategies) on a scenario: DIR/report.json (+ traces.csv, *.svg, index.html).
    Run(commands::run::RunArgs),
    /// The controller gain K (Theorem 2 or synthesis.K), its status and verification.
    Synth(commands::synth::SynthArgs),
    /// Monte Carlo over (seed × fault vector × strategy): DIR/runs.jsonl and DIR/summary.json; resumable, shardable.
    Sweep(commands::sweep::SweepArgs),
    /// Figures (metric against each swept parameter, box plots), runs.csv and index.html of a sweep directory.
    SweepReport(commands::sweep_report::SweepReportArgs),
    /// Join the outputs of all shards of a sweep into one summary.json.
    Merge(commands::merge::MergeArgs),
    /// The linear design model (n, masses, v*, A, B, B_rho, L·B).
    Model(commands::model::ModelArgs),
    /// Run the criterion benches (benches/) and print every median.
    Bench(commands::bench::BenchArgs),
    /// Build and run dobc's firmware on Cortex-M4F, Cortex-M7, RV32IMAC (QEMU) and wasm32 (node); compare the bits with the host's.
    Embedded(commands::embedded::EmbeddedArgs),
    /// Export the scenario's sampled controller as an FMI 3.0 co-simulation FMU: `DIR/<name>.fmu`.
    Fmu(commands::fmu::FmuArgs),
}

/// clap's error as one line: its text up to the first blank line, folded.
fn clap_line(e: &clap::Error) -> String {
    let text = e.to_string();
    let head: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    format!("{} (see --help)", head.join(" "))
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if !e.use_stderr() => {
            // --help, --version
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("{}", clap_line(&e));
            return ExitCode::from(2);
        }
    };
    // URT_ISA (the instruction set of every dispatch) is checked before any command starts, so
    // that a bad value is an input error whatever the command.
    if let Err(e) = sim_runner::isa::Isa::current() {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let result = match cli.command {
        Command::Paper => commands::paper::main(),
        Command::Run(a) => commands::run::main(a),
        Command::Synth(a) => commands::synth::main(a),
        Command::Sweep(a) => commands::sweep::main(a),
        Command::Merge(a) => commands::merge::main(a),
        Command::SweepReport(a) => commands::sweep_report::main(a),
        Command::Model(a) => commands::model::main(a),
        Command::Bench(a) => commands::bench::main(a),
        Command::Embedded(a) => commands::embedded::main(a),
        Command::Fmu(a) => commands::fmu::main(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e @ (CliError::Input(_) | CliError::Failure(_))) => {
            eprintln!("error: {}", e.message());
            e.exit_code()
        }
    }
}
