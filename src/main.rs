//! The `porl` command line: one line per subcommand, each in its own module.

mod args;
mod cmd;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = match args::Cli::try_parse() {
        Ok(cli) => cli,
        // `--help` and `--version` are answers, not errors.
        Err(e) if !e.use_stderr() => {
            let _ = cmd::output::print(&e.render().to_string());
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            let report = miette::Report::new(cmd::error::CliError::Usage {
                message: e.render().to_string().trim_end().to_string(),
            });
            cmd::output::eprint(&format!("{report:?}\n"));
            return ExitCode::from(1);
        }
    };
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
        args::Command::Draw(a) => cmd::draw::run(a),
        args::Command::Fmt(a) => cmd::fmt::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(report) => {
            cmd::output::eprint(&format!("{report:?}\n"));
            ExitCode::from(1)
        }
    }
}
