//! The `porl` command line: one line per subcommand, each in its own module.

mod args;
mod cmd;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    let result = match cli.command {
        args::Command::Check(a) => cmd::check::run(a),
        args::Command::Generate(a) => cmd::generate::run(a),
        args::Command::Scaling(a) => cmd::scaling::run(a),
        args::Command::Simulate(a) => cmd::simulate::run(a),
        args::Command::Export(a) => cmd::export::run(a),
        args::Command::Compile(a) => cmd::compile::run(a),
        args::Command::Stats(a) => cmd::stats::run(a),
        args::Command::Solve(a) => cmd::solve::run(a),
        args::Command::Learn(a) => cmd::learn::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(report) => {
            cmd::output::eprint(&format!("{report:?}\n"));
            ExitCode::from(1)
        }
    }
}
