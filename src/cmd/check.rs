//! `porl check`: validate a domain and summarise it.

use std::fmt::Write;

use miette::Result;
use porl::decompose::valid_count;
use porl::group;

use crate::args::CheckArgs;

pub fn run(a: CheckArgs) -> Result<()> {
    let cm = super::load(&a.domain.file, &a.domain.set)?;
    let m = &cm.model;
    let mut out = String::new();
    let _ = writeln!(out, "domain {} ({}): ok", m.name, a.domain.file.display());
    let _ = writeln!(out);
    let width = m.vars.iter().map(|v| v.name.len()).max().unwrap_or(0);
    let _ = writeln!(out, "variables ({})", m.vars.len());
    for (i, v) in m.vars.iter().enumerate() {
        let all: Vec<u32> = (0..v.labels.len() as u32).collect();
        let _ = writeln!(
            out,
            "  {:width$}  {:>5} values  {}",
            v.name,
            v.labels.len(),
            porl::render::render_values(&cm, i, &all)
        );
    }
    let _ = writeln!(out, "actions ({})", m.actions.len());
    for chunk in m.actions.chunks(8) {
        let names: Vec<&str> = chunk.iter().map(|a| a.name.as_str()).collect();
        let _ = writeln!(out, "  {}", names.join(" "));
    }
    let states = valid_count(&cm);
    let actions = m.actions.len() as u128;
    let _ = writeln!(out);
    let _ = writeln!(out, "valid states |S|   {}", group(states));
    if cm.space.len() > porl::ENUMERATION_LIMIT {
        let _ = writeln!(
            out,
            "                   (counted, not enumerated: the product has {} states, \
             more than the {} the state checks enumerate)",
            group(cm.space.len()),
            group(porl::ENUMERATION_LIMIT)
        );
    }
    let _ = writeln!(out, "actions |A|        {}", actions);
    let flat = states
        .checked_mul(actions)
        .map_or_else(|| "more than 2^128".to_string(), group);
    let _ = writeln!(out, "flat |S|×|A|       {flat}");
    if let Some(n) = m.time_limit {
        let _ = writeln!(
            out,
            "time limit         {} steps per episode (outside the MDP)",
            group(u128::from(n))
        );
    }
    super::emit(None, &out)
}
