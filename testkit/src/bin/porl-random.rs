//! `porl-random SEED [-o FILE] [--max-states N] [--min-probability P]`:
//! the random domain of a seed as `.dom` text, to read or to feed to
//! `porl` (`cargo run -p porl-testkit --bin porl-random -- 42`).

use std::process::ExitCode;

use porl_testkit::random::{random_domain_with, RandomOptions, MAX_MIN_PROBABILITY, MIN_STATES};

const USAGE: &str = "\
usage: porl-random SEED [-o FILE] [--max-states N] [--min-probability P]

Writes the small random domain of SEED (porl_testkit::random_domain) as .dom
text, to standard output or to FILE.

  -o, --output FILE        write to FILE instead of standard output
  --max-states N           at most N states in the product of the domains
                           (default 4096, at least 16)
  --min-probability P      no written outcome rarer than P (default 0,
                           at most 0.2)";

/// What the command line asks for.
struct Args {
    seed: u64,
    output: Option<String>,
    opts: RandomOptions,
}

fn parse(mut args: impl Iterator<Item = String>) -> Result<Option<Args>, String> {
    let mut seed = None;
    let mut output = None;
    let mut opts = RandomOptions::default();
    while let Some(arg) = args.next() {
        let mut value = |flag: &str| args.next().ok_or(format!("{flag} needs a value"));
        match arg.as_str() {
            "-h" | "--help" => return Ok(None),
            "-o" | "--output" => output = Some(value(&arg)?),
            "--max-states" => {
                let v = value(&arg)?;
                opts.max_states = v
                    .parse()
                    .map_err(|_| format!("--max-states: `{v}` is not a count of states"))?;
            }
            "--min-probability" => {
                let v = value(&arg)?;
                opts.min_probability = match v.parse::<f64>() {
                    Ok(p) if (0.0..=MAX_MIN_PROBABILITY).contains(&p) => p,
                    _ => {
                        return Err(format!(
                            "--min-probability: `{v}` is not a probability from 0 to \
                             {MAX_MIN_PROBABILITY}"
                        ))
                    }
                };
            }
            s if s.starts_with('-') => return Err(format!("unknown option `{s}`")),
            s if seed.is_none() => {
                seed = Some(
                    s.parse()
                        .map_err(|_| format!("`{s}` is not a seed (an integer from 0)"))?,
                )
            }
            s => return Err(format!("one seed only: `{s}` is one too many")),
        }
    }
    if opts.max_states < MIN_STATES {
        return Err(format!("--max-states: at least {MIN_STATES}"));
    }
    let seed = seed.ok_or("a SEED is needed")?;
    Ok(Some(Args { seed, output, opts }))
}

fn main() -> ExitCode {
    let args = match parse(std::env::args().skip(1)) {
        Ok(Some(args)) => args,
        Ok(None) => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("porl-random: {e}\n\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let text = random_domain_with(args.seed, &args.opts);
    match &args.output {
        None => print!("{text}"),
        Some(path) => {
            if let Err(e) = std::fs::write(path, &text) {
                eprintln!("porl-random: cannot write {path}: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
