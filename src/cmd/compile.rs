//! `porl compile`: the partial-order task hierarchy as text, DOT or JSON.

use miette::{miette, Result};
use porl::decompose::{decompose, DecomposeError};
use porl::render::{render_dot, render_json, render_text};

use crate::args::{CompileArgs, HierarchyFormat};

pub fn run(a: CompileArgs) -> Result<()> {
    super::output::preflight(a.output.as_deref())?;
    let cm = super::load_domain(&a.domain)?;
    let choice = super::choice(&cm, &a.discovery);
    let h = decompose(&cm, choice, a.domain.max_states).map_err(decompose_error)?;
    let text = match a.format {
        HierarchyFormat::Text => render_text(&cm, &h),
        HierarchyFormat::Dot => render_dot(&cm, &h),
        HierarchyFormat::Json => render_json(&cm, &h),
    };
    super::emit(a.output.as_deref(), &text)
}

/// A decomposition failure as a diagnostic.
pub fn decompose_error(e: DecomposeError) -> miette::Report {
    match e {
        DecomposeError::Limit(l) => super::limit_error(l),
        DecomposeError::Sample(s) => miette!("sampled discovery failed: {s}"),
    }
}
