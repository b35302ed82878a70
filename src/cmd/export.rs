//! `porl export`: the flat model as JSON or DRN (streamed, with a progress
//! bar, its size said first), or the rules as PRISM.

use miette::Result;
use porl::export::{write_drn, write_flat_json_with_progress, write_prism};

use crate::args::{ExportArgs, ExportFormat};

pub fn run(a: ExportArgs) -> Result<()> {
    super::output::preflight(a.output.as_deref())?;
    let cm = super::load_domain(&a.domain)?;
    let limit = a.domain.max_states;
    let to_io = |e: porl::Error| match e {
        porl::Error::Write { source, .. } => source,
        other => std::io::Error::other(other.to_string()),
    };
    if a.format == ExportFormat::Prism {
        let fill = |w: &mut dyn std::io::Write| write_prism(&cm, &mut { w }).map_err(to_io);
        return match &a.output {
            Some(p) => Ok(super::write_atomic(p, fill)?),
            None => Ok(super::output::stream_stdout(fill)?),
        };
    }
    cm.check_limit(limit).map_err(porl::Error::from)?;
    let states = cm.valid_states(limit).map_err(porl::Error::from)?.len() as u64;
    let estimate = porl::export::estimate_size(&cm, a.format.into(), limit)?;
    super::output::eprint(&format!(
        "{}: {} states x {} actions, about {}\n",
        a.format.name(),
        states,
        cm.num_actions(),
        porl::error::bytes(u128::from(estimate))
    ));
    let bar = super::bar(states, "export");
    let fill = |w: &mut dyn std::io::Write| {
        let r = match a.format {
            ExportFormat::Json => {
                write_flat_json_with_progress(&cm, limit, &mut { w }, &|n| bar.inc(n))
            }
            ExportFormat::Drn => write_drn(&cm, limit, &mut { w }, &|n| bar.inc(n)),
            ExportFormat::Prism => unreachable!("written above"),
        };
        r.map_err(to_io)
    };
    let r = match &a.output {
        Some(p) => super::write_atomic(p, fill),
        None => super::output::stream_stdout(fill),
    };
    bar.finish_and_clear();
    Ok(r?)
}
