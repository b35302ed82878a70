//! `porl draw`: every grid of a domain as SVG, with the hierarchy's regions,
//! exits and multi-tasking actions over it, and a policy's first action per
//! cell when `--policy` gives one.

use miette::Result;
use porl::render::{context_state, PolicyOverlay};
use porl::HierarchicalPolicy;

use crate::args::DrawArgs;
use crate::cmd::error::CliError;

pub fn run(a: DrawArgs) -> Result<()> {
    super::output::preflight(a.output.as_deref())?;
    let cm = super::load(&a.domain.file, &a.domain.set)?;
    let bar = super::Bar::default();
    let ctx = super::context(&a.domain, &bar);
    // Everything the command line names is checked before the hierarchy is
    // built: the context's variables and values, the policy file's text.
    let context = context_state(&cm, &a.context, &ctx)?;
    let policy_text = match &a.policy {
        Some(path) => Some(
            std::fs::read_to_string(path).map_err(|e| CliError::Unreadable {
                what: "the policy",
                path: path.display().to_string(),
                reason: e.to_string(),
                written_by: "policy files are written by `porl solve --policy FILE`",
            })?,
        ),
        None => None,
    };
    let h = porl::decompose(&cm, super::choice(&cm, &a.discovery), &ctx)?;
    let policy = match &policy_text {
        Some(text) => Some(HierarchicalPolicy::from_json(text, &cm, &h)?),
        None => None,
    };
    let overlay = policy
        .as_ref()
        .map(|policy| PolicyOverlay { policy, context });
    let svg = porl::draw(&cm, &h, overlay.as_ref())?;
    super::emit(a.output.as_deref(), &svg)
}
