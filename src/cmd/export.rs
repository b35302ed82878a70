//! `porl export`: the flat model as JSON.

use miette::Result;
use porl::export::write_flat_json;

use crate::args::ExportArgs;

pub fn run(a: ExportArgs) -> Result<()> {
    super::output::preflight(a.output.as_deref())?;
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
        Some(p) => super::write_atomic(p, fill)?,
        None => super::output::stream_stdout(fill)?,
    }
    Ok(())
}
