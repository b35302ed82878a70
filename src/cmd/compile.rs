//! `porl compile`: the partial-order task hierarchy as text, DOT or JSON.

use miette::Result;
use porl::baseline::hexq::hexq;
use porl::render::{render_dot, render_json, render_text};

use crate::args::{CompileArgs, HierarchyFormat};

pub fn run(a: CompileArgs) -> Result<()> {
    super::output::preflight(a.output.as_deref())?;
    let cm = super::load(&a.domain.file, &a.domain.set)?;
    let bar = super::Bar::default();
    let ctx = super::context(&a.domain, &bar);
    let h = porl::decompose(&cm, super::choice(&cm, &a.discovery), &ctx)?;
    // HEXQ is a baseline: computed only when asked for.
    let hq = if a.hexq {
        Some(hexq(&cm, &h.projections, &ctx)?)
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
