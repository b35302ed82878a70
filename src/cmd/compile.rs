//! `porl compile`: the partial-order task hierarchy as text, DOT or JSON.

use miette::Result;
use porl::baseline::hexq::hexq;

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
    let format = match a.format {
        HierarchyFormat::Text => porl::HierarchyFormat::Text,
        HierarchyFormat::Dot => porl::HierarchyFormat::Dot,
        HierarchyFormat::Json => porl::HierarchyFormat::Json,
    };
    let text = porl::render(&cm, &h, hq.as_ref(), format);
    super::emit(a.output.as_deref(), &text)
}
