//! `const NAME = VALUE`, in order, each able to use the consts above it;
//! `--set NAME=VALUE` replaces a value, and names no const it does not
//! find.

use super::{NameKind, Resolver};
use crate::check::quote_list;
use crate::diagnostics::{suggest, Error};
use crate::syntax::ast;

impl Resolver<'_> {
    pub(super) fn consts(&mut self, overrides: &[(String, f64)]) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Const(c) = item else { continue };
            if !self.declare(&c.name, NameKind::Const) {
                continue;
            }
            let value = match overrides.iter().rev().find(|(n, _)| *n == c.name.name) {
                Some(&(_, v)) if !v.is_finite() => {
                    self.errors.push(Error::NonFinite {
                        what: format!("`--set {}=…`", c.name.name),
                        value: v,
                        span: Some(c.name.span),
                    });
                    None
                }
                Some(&(_, v)) => Some(v),
                None => match self.scope.env.num(&c.value) {
                    Ok(v) => Some(v),
                    Err(e) => {
                        self.errors.extend(e);
                        None
                    }
                },
            };
            // A const whose value failed still counts as declared, so that
            // its uses do not report it as unknown.
            self.scope.env.define(&c.name.name, value, c.name.span);
        }
        let env = &self.scope.env;
        for (name, _) in overrides {
            if env.has(name) {
                continue;
            }
            let names: Vec<String> = env.names().cloned().collect();
            let close = suggest(name, names.iter());
            let help = match (&close, names.is_empty()) {
                (Some(s), _) => format!("did you mean `--set {s}=…`?"),
                (None, true) => "this domain declares no const".to_string(),
                (None, false) => format!("the consts are {}", quote_list(&names)),
            };
            self.errors.push(Error::UnknownOverride {
                name: name.clone(),
                help,
                span: close.and_then(|s| env.span(&s)),
            });
        }
    }
}
