//! `porl compile`: the partial-order task hierarchy as text, DOT or JSON.

use miette::Result;
use porl::baseline::hexq::hexq_with_progress;
use porl::render::{render_dot, render_json, render_text};

use crate::args::{CompileArgs, HierarchyFormat};

pub fn run(a: CompileArgs) -> Result<()> {
    super::output::preflight(a.output.as_deref())?;
    let cm = super::load_domain(&a.domain)?;
    let choice = super::choice(&cm, &a.discovery);
    let limit = a.domain.max_states;
    let h = super::decompose(&cm, choice, limit)?;
    // HEXQ is a baseline: computed only when asked for.
    let hq = if a.hexq {
        Some(hexq_with_progress(
            &cm,
            &h.projections,
            limit,
            &super::Bar::default(),
        )?)
    } else {
        None
    };
    let text = match a.format {
        HierarchyFormat::Text => render_text(&cm, &h, hq.as_ref()),
        HierarchyFormat::Dot => render_dot(&cm, &h),
        HierarchyFormat::Json => render_json(&cm, &h, hq.as_ref()),
    };
    super::emit(a.output.as_deref(), &text)
}
