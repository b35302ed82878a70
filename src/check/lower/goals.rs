//! The statements about the whole episode: `reward R per step` (read
//! before the actions), `limit N steps`, `goal exit reward R`, `goal when
//! COND [reward R]` and `start …`; and the bound on what one step can earn.

use miette::SourceSpan;

use super::{Lowered, Lowerer};
use crate::check::MAX_REWARD;
use crate::diagnostics::Error;
use crate::model::{ActionKind, Cond, Goal, Start};
use crate::syntax::ast;

impl Lowerer<'_> {
    /// The step reward, read before the actions: an outcome's reward is
    /// lowered to the step's whole reward.
    pub(super) fn step_reward(&mut self) {
        let file = self.file;
        for item in &file.items {
            let ast::Item::Reward(r) = item else { continue };
            if let Some((_, first)) = self.out.step_reward {
                self.errors.push(Error::DuplicateStatement {
                    what: "reward … per step".to_string(),
                    span: r.span,
                    first,
                });
                continue;
            }
            if let Some(v) = self.num(&r.value) {
                self.out.step_reward = Some((v, r.span));
            }
        }
    }

    pub(super) fn rewards_goals_start(&mut self) {
        let file = self.file;
        for item in &file.items {
            match item {
                ast::Item::Limit(lim) => self.limit(lim),
                ast::Item::Goal(ast::GoalDecl::Exit { reward, span }) => self.exit(reward, *span),
                ast::Item::Goal(ast::GoalDecl::When { cond, reward, span }) => {
                    let c = self.cond(cond);
                    let r = match reward {
                        Some(r) => self.num(r),
                        None => Some(0.0),
                    };
                    if let (Some(cond), Some(reward)) = (c, r) {
                        self.out.goals.push(Goal {
                            cond,
                            reward,
                            span: *span,
                        });
                    }
                }
                ast::Item::Start(s) => self.start(s),
                _ => {}
            }
        }
    }

    /// `limit N steps`, once.
    fn limit(&mut self, lim: &ast::LimitDecl) {
        if let Some((_, first)) = self.out.time_limit {
            self.errors.push(Error::DuplicateStatement {
                what: "limit … steps".to_string(),
                span: lim.span,
                first,
            });
            return;
        }
        match self.scope.env.num(&lim.steps) {
            Ok(n) if n >= 1.0 && n.fract() == 0.0 && n <= 1e15 => {
                self.out.time_limit = Some((n as u64, lim.span));
            }
            Ok(n) => self.errors.push(Error::TimeLimit {
                value: n.to_string(),
                span: lim.steps.span,
            }),
            Err(e) => self.errors.extend(e),
        }
    }

    /// `goal exit reward R`, once.
    fn exit(&mut self, reward: &ast::Expr, span: SourceSpan) {
        if let Some((_, first)) = self.out.exit_reward {
            self.errors.push(Error::DuplicateStatement {
                what: "goal exit".to_string(),
                span,
                first,
            });
            return;
        }
        if let Some(v) = self.num(reward) {
            self.out.exit_reward = Some((v, span));
        }
    }

    /// `start COND` or `start uniform [when COND]`, once.
    fn start(&mut self, s: &ast::StartDecl) {
        if let Some(first) = &self.out.start {
            self.errors.push(Error::DuplicateStatement {
                what: "start".to_string(),
                span: s.span,
                first: first.span,
            });
            return;
        }
        let cond = match &s.cond {
            Some(c) => self.cond(c),
            None => Some(Cond::True),
        };
        if let Some(cond) = cond {
            self.out.start = Some(Start { cond, span: s.span });
        }
    }
}

impl Lowered {
    /// Every sum of rewards one step can earn is finite: the step reward,
    /// an outcome's, the exit reward and a goal's, at their largest.
    pub(in crate::check) fn rewards_finite(&self, errors: &mut Vec<Error>) {
        let effects = self.actions.iter().flat_map(|a| match &a.kind {
            ActionKind::Rule { clauses } => clauses.iter().flat_map(|c| &c.effects).collect(),
            ActionKind::Move { .. } => Vec::new(),
        });
        let largest = |it: &mut dyn Iterator<Item = f64>| it.map(f64::abs).fold(0.0, f64::max);
        // An outcome's reward is the step's whole reward, in place of the
        // step reward.
        let total = self
            .step_reward
            .map_or(0.0, |r| r.0.abs())
            .max(largest(&mut effects.map(|e| e.reward)))
            + self.exit_reward.map_or(0.0, |r| r.0.abs())
            + largest(&mut self.goals.iter().map(|g| g.reward));
        let what = "the largest reward of one step (step, outcome, exit and goal rewards added)";
        if !total.is_finite() {
            errors.push(Error::NonFinite {
                what: what.to_string(),
                value: total,
                span: self.step_reward.map(|r| r.1),
            });
        } else if total > MAX_REWARD {
            errors.push(Error::RewardTooLarge {
                what: what.to_string(),
                value: total,
                limit: MAX_REWARD,
                span: self.step_reward.map(|r| r.1),
            });
        }
    }
}
