//! `porl stats`: Table 1 rows, one per domain, plus HEXQ's total.

use miette::Result;
use porl::baseline::hexq::hexq;
use porl::decompose::Stats;
use serde::Serialize;

use crate::args::{StatsArgs, StatsFormat};

/// One row of `porl stats`.
#[derive(Serialize)]
struct Row {
    domain: String,
    file: String,
    discovery: porl::decompose::Discovery,
    hexq_order: Option<Vec<String>>,
    #[serde(flatten)]
    stats: Stats,
    /// HEXQ's total, when the state space can be enumerated.
    hexq_entries: Option<u64>,
}

pub fn run(a: StatsArgs) -> Result<()> {
    let mut rows = Vec::new();
    for file in &a.files {
        let cm = super::load(file, &a.set)?;
        let bar = super::Bar::default();
        let ctx = super::limits(a.max_states, a.max_memory).with_progress(&bar);
        let h = porl::decompose(&cm, super::choice(&cm, &a.discovery), &ctx)?;
        let hq = if cm.check_limit(&ctx).is_ok() {
            Some(hexq(&cm, &h.projections, &ctx)?)
        } else {
            None
        };
        rows.push(Row {
            domain: cm.model.name.clone(),
            file: file.display().to_string(),
            discovery: h.discovery,
            hexq_order: hq.as_ref().map(|x| x.order.clone()),
            hexq_entries: hq.as_ref().map(|x| x.total_entries),
            stats: h.stats,
        });
    }
    let out = match a.format {
        StatsFormat::Json => {
            let mut s = serde_json::to_string_pretty(&rows).expect("rows serialize");
            s.push('\n');
            s
        }
        StatsFormat::Text => table(&rows),
    };
    super::emit(None, &out)
}

fn table(rows: &[Row]) -> String {
    let mut out = format!(
        "{:<16} {:>12} {:>6} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9}  {}\n",
        "domain", "flat", "|S|", "A/S", "Σ|S||A|", "Σ%", "Tot%", "total", "HEXQ", "HEXQ order"
    );
    for r in rows {
        let s = &r.stats;
        out.push_str(&format!(
            "{:<16} {:>12} {:>6} {:>7.2} {:>9} {:>9.3} {:>9.2} {:>9} {:>9}  {}\n",
            r.domain,
            s.flat_entries,
            s.abstract_states,
            s.mtas_per_state,
            s.root_entries,
            s.root_percent,
            s.total_percent,
            s.total_entries,
            r.hexq_entries.map_or("-".to_string(), |h| h.to_string()),
            r.hexq_order
                .as_ref()
                .map_or("-".to_string(), |o| o.join(", ")),
        ));
    }
    out
}
