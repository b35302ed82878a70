//! `porl export`: the flat model as JSON.

use miette::Result;
use porl::export::write_flat_json;

use crate::args::ExportArgs;

pub fn run(a: ExportArgs) -> Result<()> {
    let cm = super::load_domain(&a.domain)?;
    let limit = a.domain.max_states;
    cm.check_limit(limit).map_err(porl::Error::from)?;
    let fill = |w: &mut dyn std::io::Write| {
        write_flat_json(&cm, limit, &mut { w }).map_err(|e| match e {
            porl::Error::Write { source, .. } => source,
            other => std::io::Error::other(other.to_string()),
        })
    };
    match &a.output {
        Some(p) => super::write_atomic(p, fill),
        None => {
            let stdout = std::io::stdout();
            let mut lock = std::io::BufWriter::new(stdout.lock());
            fill(&mut lock)
                .and_then(|_| std::io::Write::flush(&mut lock))
                .map_err(|e| super::error::CliError::Stdout(e).into())
        }
    }
}
