//! The pest parser and the conversion of its parse tree into the AST.
//!
//! pest stops at the first syntax error. To report more than one, the parser
//! resumes at the next line that starts a statement and parses the rest of
//! the file again, as statements only, until the end.

use miette::SourceSpan;
use pest::error::{ErrorVariant, InputLocation};
use pest::iterators::Pair;
use pest::Parser;

use super::ast::*;
use crate::diagnostics::Error;

/// The pest parser generated from `grammar/porl.pest`.
#[derive(pest_derive::Parser)]
#[grammar = "../grammar/porl.pest"]
pub struct PorlParser;

/// At most this many syntax errors are reported for one file.
const MAX_SYNTAX_ERRORS: usize = 20;

/// Words that begin a statement, where parsing resumes after an error.
const STATEMENT_KEYWORDS: [&str; 11] = [
    "const", "grid", "cell", "var", "object", "move", "action", "reward", "goal", "start", "limit",
];

/// The words that cannot be names (the `keyword` rule of the grammar).
const RESERVED: [&str; 22] = [
    "domain",
    "const",
    "grid",
    "cell",
    "var",
    "object",
    "move",
    "action",
    "reward",
    "goal",
    "start",
    "when",
    "terminate",
    "stay",
    "uniform",
    "true",
    "false",
    "if",
    "then",
    "else",
    "col",
    "row",
];

/// Parses a whole `.dom` source into its AST, or returns every syntax error.
pub fn parse(src: &str) -> Result<File, Vec<Error>> {
    if let Some(e) = nesting(src) {
        return Err(vec![e]);
    }
    match PorlParser::parse(Rule::file, src) {
        Ok(mut pairs) => {
            let file = pairs.next().ok_or_else(|| vec![internal(span_at(0, 0))])?;
            build_file(file).map_err(|e| vec![e])
        }
        Err(first) => match parser_limit(&first, src, 0) {
            Some(e) => Err(vec![e]),
            None => Err(collect_syntax_errors(src, first)),
        },
    }
}

/// The deepest nesting the parser accepts: brackets, `if` expressions and
/// unary `-` and `!` count one level each. The parser, the AST, the
/// evaluator and the lowering all recurse over nesting (never over the
/// length of a sum or a list), so this bounds their stack use.
pub const MAX_NESTING: usize = 100;

/// A nesting error at `span`.
fn too_deep(what: &str, span: SourceSpan) -> Error {
    Error::NestingTooDeep {
        what: what.to_string(),
        limit: MAX_NESTING,
        span,
    }
}

/// The state of an `if` the scan is inside.
#[derive(Clone, Copy, PartialEq, Eq)]
enum IfPart {
    Cond,
    Then,
    Else,
}

/// Refuses, before pest runs, text whose brackets and `if` expressions nest
/// deeper than [`MAX_NESTING`]: pest recurses once per level of either.
/// Comments are skipped, and so is the raw text of a map (`{ … }` after
/// anything but `in`). The AST builder then counts the exact nesting,
/// unary operators included.
fn nesting(src: &str) -> Option<Error> {
    let bytes = src.as_bytes();
    // Per open bracket (and the top level): the `if`s open at that level.
    let mut levels: Vec<Vec<IfPart>> = vec![Vec::new()];
    let mut open = 0usize;
    let mut prev_in = false;
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        if c == b'#' {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if c.is_ascii_alphanumeric() || c == b'_' || c == b'.' && !src[i..].starts_with("..") {
            while i < bytes.len()
                && (bytes[i].is_ascii_alphanumeric()
                    || bytes[i] == b'_'
                    || bytes[i] == b'.' && !src[i..].starts_with(".."))
            {
                i += 1;
            }
        } else {
            i += src[i..].chars().next().map_or(1, char::len_utf8);
        }
        let word = &src[start..i];
        let was_in = std::mem::replace(&mut prev_in, word == "in");
        let level = levels.last_mut()?;
        // Whether the `if`s in their `else` part at this level continue.
        let continues_else = word
            .bytes()
            .next()
            .is_some_and(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'.')
            && !is_keyword(word)
            || [
                "+", "-", "*", "/", "%", "(", "col", "row", "if", "then", "else",
            ]
            .contains(&word);
        if !continues_else {
            while level.last() == Some(&IfPart::Else) {
                level.pop();
            }
        }
        match word {
            "(" | "{" => {
                if word == "{" && !was_in {
                    // A map: raw text up to the closing brace.
                    match src[i..].find('}') {
                        Some(k) => i += k + 1,
                        None => return None,
                    }
                    continue;
                }
                open += 1;
                levels.push(Vec::new());
            }
            ")" | "}" if open > 0 => {
                levels.pop();
                open -= 1;
            }
            "if" => level.push(IfPart::Cond),
            "then" | "else" => {
                let (from, to) = if word == "then" {
                    (IfPart::Cond, IfPart::Then)
                } else {
                    (IfPart::Then, IfPart::Else)
                };
                // `if`s finished inside this one's part end here.
                while level.last() == Some(&IfPart::Else) && from != IfPart::Else {
                    level.pop();
                }
                if let Some(last) = level.last_mut().filter(|p| **p == from) {
                    *last = to;
                }
            }
            _ => {}
        }
        let ifs: usize = levels.iter().map(Vec::len).sum();
        if open + ifs > MAX_NESTING {
            return Some(too_deep(
                "brackets and `if` expressions",
                span_at(start, i - start),
            ));
        }
    }
    None
}

/// Whether `word` is a keyword that cannot continue an expression.
fn is_keyword(word: &str) -> bool {
    RESERVED.contains(&word) || ["per", "step", "in", "exit", "slip", "on"].contains(&word)
}

/// pest's own limits ("stack limit reached" when the thread's stack runs
/// low, "call limit reached"): not a syntax error, and the rest of the file
/// would hit them again.
fn parser_limit(e: &pest::error::Error<Rule>, src: &str, offset: usize) -> Option<Error> {
    let ErrorVariant::CustomError { message } = &e.variant else {
        return None;
    };
    if !message.ends_with("limit reached") {
        return None;
    }
    let (span, _) = found_at(src, offset + error_pos(e));
    Some(Error::ParserLimit {
        message: message.clone(),
        span,
    })
}

/// Converts the first error, then resumes at later statements for more.
fn collect_syntax_errors(src: &str, first: pest::error::Error<Rule>) -> Vec<Error> {
    let mut errors = Vec::new();
    let mut pos = error_pos(&first);
    let mut chunk = 0;
    errors.push(syntax_error(first, src, 0));
    while errors.len() < MAX_SYNTAX_ERRORS {
        // A statement that is cut short fails at the keyword of the next
        // one, at the start of a line: resume right there. Otherwise skip to
        // the next line that starts a statement.
        let line_start = src
            .get(..pos)
            .map_or(0, |before| before.rfind('\n').map_or(0, |i| i + 1));
        let at_line_start = src
            .get(line_start..pos)
            .is_some_and(|s| s.trim().is_empty());
        let start =
            if pos > chunk && at_line_start && starts_statement(src.get(pos..).unwrap_or("")) {
                pos
            } else {
                match next_statement_start(src, pos) {
                    Some(start) => start,
                    None => break,
                }
            };
        chunk = start;
        let rest = src.get(start..).unwrap_or("");
        match PorlParser::parse(Rule::statements, rest) {
            Ok(_) => break,
            Err(e) => {
                if let Some(limit) = parser_limit(&e, src, start) {
                    errors.push(limit);
                    break;
                }
                pos = start + error_pos(&e);
                errors.push(syntax_error(e, src, start));
            }
        }
    }
    errors
}

/// The byte offset at which a pest error was found.
fn error_pos(e: &pest::error::Error<Rule>) -> usize {
    match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    }
}

/// Whether `text` begins with a statement keyword.
fn starts_statement(text: &str) -> bool {
    let word: String = text
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    STATEMENT_KEYWORDS.contains(&word.as_str())
}

/// The byte offset of the first line after `pos` that begins with a
/// statement keyword.
fn next_statement_start(src: &str, pos: usize) -> Option<usize> {
    let mut offset = src.get(pos..)?.find('\n')? + pos + 1;
    for line in src.get(offset..)?.split_inclusive('\n') {
        let trimmed = line.trim_start();
        if starts_statement(trimmed) {
            return Some(offset + line.len() - trimmed.len());
        }
        offset += line.len();
    }
    None
}

/// Turns a pest error into a diagnostic, naming what was expected in words.
fn syntax_error(mut e: pest::error::Error<Rule>, src: &str, offset: usize) -> Error {
    if let ErrorVariant::ParsingError { positives, .. } = &mut e.variant {
        let mut seen = Vec::new();
        positives.retain(|r| {
            let name = rule_name(r);
            let fresh = !seen.contains(&name);
            seen.push(name);
            fresh
        });
        // Tokens first, then descriptions such as "an expression", then the
        // end of input.
        positives.sort_by_key(|r| match r {
            Rule::EOI => 2,
            r if rule_name(r).starts_with('`') => 0,
            _ => 1,
        });
    }
    let pos = offset + error_pos(&e);
    let e = e.renamed_rules(rule_name);
    let expected = match &e.variant {
        ErrorVariant::CustomError { message } => message.clone(),
        ErrorVariant::ParsingError { .. } => "unexpected input".to_string(),
    };
    let (span, found) = found_at(src, pos);
    let word = found.trim_matches('`');
    let label = if RESERVED.contains(&word) && expected.contains("a name") {
        format!("`{word}` is a reserved word, not a name")
    } else {
        format!("unexpected {found}")
    };
    Error::Syntax {
        message: format!("{expected}, found {found}"),
        span,
        label,
    }
}

/// The token at `pos`, described in words, and its span. At the end of the
/// input the span moves onto the last character, where miette shows it.
fn found_at(src: &str, pos: usize) -> (SourceSpan, String) {
    let rest = src.get(pos..).unwrap_or("");
    let Some(c) = rest.chars().next() else {
        let last = src
            .char_indices()
            .next_back()
            .map(|(i, c)| (i, c.len_utf8()))
            .unwrap_or((0, 0));
        return (span_at(last.0, last.1), "end of input".to_string());
    };
    if c == '\n' || c == '\r' {
        return (span_at(pos, 1), "end of line".to_string());
    }
    let word: String = if c.is_ascii_alphanumeric() || c == '_' {
        rest.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '.')
            .collect()
    } else {
        let two: String = rest.chars().take(2).collect();
        if [":=", "->", "..", "==", "!=", "<=", ">="].contains(&two.as_str()) {
            two
        } else {
            c.to_string()
        }
    };
    (span_at(pos, word.len()), format!("`{word}`"))
}

/// How a rule is named in a syntax error.
fn rule_name(rule: &Rule) -> String {
    let quoted = |s: &str| format!("`{s}`");
    match rule {
        Rule::EOI => "end of input".into(),
        Rule::ident => "a name".into(),
        Rule::number => "a number".into(),
        Rule::expr | Rule::arith | Rule::term | Rule::factor => "an expression".into(),
        Rule::if_expr => "`if`".into(),
        Rule::bexpr | Rule::band | Rule::bnot | Rule::compare => "a comparison".into(),
        Rule::cond | Rule::cond_and | Rule::cond_not => "a condition".into(),
        Rule::in_test | Rule::cmp_test | Rule::blocked_test => "a condition".into(),
        Rule::unless_blocked => "`unless blocked`".into(),
        Rule::value => "a value".into(),
        Rule::coord => "a cell `(x, y)`".into(),
        Rule::dir_word => "a direction (`north`, `up`, …)".into(),
        Rule::slip => "`slip`".into(),
        Rule::range => "a range `LO..HI`".into(),
        Rule::name_list => "a list of values".into(),
        Rule::map_block => "a map `{ … }`".into(),
        Rule::clause => "`when` or `->`".into(),
        Rule::outcome => "an outcome".into(),
        Rule::outcome_reward | Rule::goal_reward => "`reward`".into(),
        Rule::effects | Rule::assign => "an assignment `VAR := VALUE`".into(),
        Rule::field => "`VAR = EXPR`".into(),
        Rule::goal_exit => "`exit`".into(),
        Rule::goal_when => "`when`".into(),
        Rule::start_uniform => "`uniform`".into(),
        Rule::domain_decl => "`domain`".into(),
        Rule::const_decl => "`const`".into(),
        Rule::grid_decl => "`grid`".into(),
        Rule::cell_decl => "`cell`".into(),
        Rule::var_decl => "`var`".into(),
        Rule::object_decl => "`object`".into(),
        Rule::move_decl => "`move`".into(),
        Rule::action_decl => "`action`".into(),
        Rule::reward_decl => "`reward`".into(),
        Rule::goal_decl => "`goal`".into(),
        Rule::start_decl => "`start`".into(),
        Rule::limit_decl => "`limit`".into(),
        Rule::into_rule => "`into`".into(),
        Rule::into_cells => "a cell set or `{…}`".into(),
        Rule::rel_slip | Rule::rel_dir => {
            "a slip direction (`forward`, `left`, `right`, `back`, `stay`)".into()
        }
        Rule::colon => quoted(":"),
        Rule::assign_op => quoted(":="),
        Rule::eq => quoted("="),
        Rule::arrow => quoted("->"),
        Rule::bar => quoted("|"),
        Rule::amp => quoted("&"),
        Rule::bang => quoted("!"),
        Rule::comma => quoted(","),
        Rule::lparen => quoted("("),
        Rule::rparen => quoted(")"),
        Rule::lbrace => quoted("{"),
        Rule::rbrace => quoted("}"),
        Rule::dotdot => quoted(".."),
        Rule::times => quoted("x"),
        Rule::cmp_op => "a comparison (`=`, `<`, …)".into(),
        Rule::add_op | Rule::mul_op => "an operator".into(),
        Rule::neg => quoted("-"),
        other => {
            let name = format!("{other:?}");
            match name.strip_prefix("kw_") {
                Some(word) => quoted(word),
                None => name,
            }
        }
    }
}

fn span_at(offset: usize, len: usize) -> SourceSpan {
    SourceSpan::from((offset, len))
}

/// The span of a pair, ending at its last token: pest's spans of
/// non-atomic rules can run on over skipped whitespace and comments.
fn span_of(p: &Pair<'_, Rule>) -> SourceSpan {
    let start = p.as_span().start();
    span_at(start, end_of(p) - start)
}

fn end_of(p: &Pair<'_, Rule>) -> usize {
    let mut p = p.clone();
    while let Some(last) = p.clone().into_inner().last() {
        p = last;
    }
    p.as_span().end()
}

/// An error for a parse tree that does not have the shape the grammar
/// promises; it should never be seen.
fn internal(span: SourceSpan) -> Error {
    Error::Syntax {
        message: "internal error: unexpected parse tree".to_string(),
        span,
        label: "here".to_string(),
    }
}

type Res<T> = Result<T, Error>;

/// The children of a pair, without punctuation and keywords that carry no
/// information.
struct Children<'i> {
    items: std::vec::IntoIter<Pair<'i, Rule>>,
    span: SourceSpan,
}

impl<'i> Children<'i> {
    fn of(p: &Pair<'i, Rule>) -> Children<'i> {
        let items: Vec<_> = p
            .clone()
            .into_inner()
            .filter(|c| !is_punctuation(c.as_rule()))
            .collect();
        Children {
            items: items.into_iter(),
            span: span_of(p),
        }
    }

    fn next(&mut self) -> Res<Pair<'i, Rule>> {
        self.items.next().ok_or_else(|| internal(self.span))
    }

    fn peek(&self) -> Option<Rule> {
        self.items.as_slice().first().map(|p| p.as_rule())
    }

    fn rest(self) -> std::vec::IntoIter<Pair<'i, Rule>> {
        self.items
    }
}

/// Rules that only separate things.
fn is_punctuation(rule: Rule) -> bool {
    matches!(
        rule,
        Rule::colon
            | Rule::assign_op
            | Rule::eq
            | Rule::arrow
            | Rule::bar
            | Rule::amp
            | Rule::comma
            | Rule::lparen
            | Rule::rparen
            | Rule::lbrace
            | Rule::rbrace
            | Rule::dotdot
            | Rule::times
            | Rule::kw_domain
            | Rule::kw_const
            | Rule::kw_grid
            | Rule::kw_cell
            | Rule::kw_var
            | Rule::kw_object
            | Rule::kw_on
            | Rule::kw_move
            | Rule::kw_slip
            | Rule::kw_action
            | Rule::kw_when
            | Rule::kw_reward
            | Rule::kw_per
            | Rule::kw_step
            | Rule::kw_goal
            | Rule::kw_exit
            | Rule::kw_start
            | Rule::kw_in
            | Rule::kw_if
            | Rule::kw_then
            | Rule::kw_else
            | Rule::kw_limit
            | Rule::kw_steps
            | Rule::kw_unless
            | Rule::EOI
    )
}

fn build_file(p: Pair<'_, Rule>) -> Res<File> {
    let mut ch = Children::of(&p);
    let header = ch.next()?;
    let domain = ident(Children::of(&header).next()?);
    let mut items = Vec::new();
    for item in ch.rest() {
        items.push(build_item(item)?);
    }
    Ok(File { domain, items })
}

fn ident(p: Pair<'_, Rule>) -> Ident {
    Ident {
        name: p.as_str().to_string(),
        span: span_of(&p),
    }
}

fn build_item(p: Pair<'_, Rule>) -> Res<Item> {
    let span = span_of(&p);
    let mut ch = Children::of(&p);
    Ok(match p.as_rule() {
        Rule::const_decl => Item::Const(ConstDecl {
            name: ident(ch.next()?),
            value: top_expr(ch.next()?)?,
            span,
        }),
        Rule::grid_decl => Item::Grid(grid_decl(ch, span)?),
        Rule::cell_decl => Item::Cell(cell_decl(ch, span)?),
        Rule::var_decl => Item::Var(var_decl(ch, span)?),
        Rule::object_decl => Item::Object(object_decl(ch, span)?),
        Rule::move_decl => Item::Move(move_decl(ch, span)?),
        Rule::action_decl => {
            let name = ident(ch.next()?);
            let mut clauses = Vec::new();
            for c in ch.rest() {
                clauses.push(clause(c)?);
            }
            Item::Action(ActionDecl {
                name,
                clauses,
                span,
            })
        }
        Rule::reward_decl => Item::Reward(RewardDecl {
            value: top_expr(ch.next()?)?,
            span,
        }),
        Rule::goal_decl => Item::Goal(goal_decl(ch, span)?),
        Rule::limit_decl => Item::Limit(LimitDecl {
            steps: top_expr(ch.next()?)?,
            span,
        }),
        Rule::start_decl => Item::Start(start_decl(ch, span)?),
        _ => return Err(internal(span)),
    })
}

/// `grid NAME W x H`, with its map if one follows.
fn grid_decl(mut ch: Children<'_>, span: SourceSpan) -> Res<GridDecl> {
    let name = ident(ch.next()?);
    let width = top_expr(ch.next()?)?;
    let height = top_expr(ch.next()?)?;
    let map = match ch.next() {
        Ok(block) => {
            let text = Children::of(&block).next()?;
            Some(MapText {
                text: text.as_str().to_string(),
                span: span_of(&text),
            })
        }
        Err(_) => None,
    };
    Ok(GridDecl {
        name,
        width,
        height,
        map,
        span,
    })
}

/// `cell NAME = [GRID] (x, y)` or `cell NAME = [GRID] LETTER`.
fn cell_decl(mut ch: Children<'_>, span: SourceSpan) -> Res<CellDecl> {
    let name = ident(ch.next()?);
    let first = ch.next()?;
    let (grid, at) = if first.as_rule() == Rule::coord {
        (None, CellRef::Coord(coord(first, 0)?))
    } else {
        match ch.next() {
            Ok(second) if second.as_rule() == Rule::coord => {
                (Some(ident(first)), CellRef::Coord(coord(second, 0)?))
            }
            Ok(second) => (Some(ident(first)), CellRef::Mark(ident(second))),
            Err(_) => (None, CellRef::Mark(ident(first))),
        }
    };
    Ok(CellDecl {
        name,
        grid,
        at,
        span,
    })
}

/// `var NAME : LO..HI` or `var NAME : A | B | …`.
fn var_decl(mut ch: Children<'_>, span: SourceSpan) -> Res<VarDecl> {
    let name = ident(ch.next()?);
    let ty = ch.next()?;
    let ty_span = span_of(&ty);
    let mut parts = Children::of(&ty);
    let ty = if ty.as_rule() == Rule::range {
        VarType::Range {
            lo: top_expr(parts.next()?)?,
            hi: top_expr(parts.next()?)?,
            span: ty_span,
        }
    } else {
        VarType::Names(parts.rest().map(ident).collect())
    };
    Ok(VarDecl { name, ty, span })
}

/// `object NAME on GRID : VAR = EXPR, …`.
fn object_decl(mut ch: Children<'_>, span: SourceSpan) -> Res<ObjectDecl> {
    let name = ident(ch.next()?);
    let grid = ident(ch.next()?);
    let mut fields = Vec::new();
    for f in ch.rest() {
        let fspan = span_of(&f);
        let mut fc = Children::of(&f);
        fields.push(Field {
            var: ident(fc.next()?),
            expr: top_expr(fc.next()?)?,
            span: fspan,
        });
    }
    Ok(ObjectDecl {
        name,
        grid,
        fields,
        span,
    })
}

/// `move OBJECT, …: DIRS`, with its slip and `into` rules.
fn move_decl(ch: Children<'_>, span: SourceSpan) -> Res<MoveDecl> {
    let mut objects = Vec::new();
    let mut dirs = Vec::new();
    let mut slip = None;
    let mut unless_blocked = None;
    let mut into = Vec::new();
    for c in ch.rest() {
        match c.as_rule() {
            Rule::ident => objects.push(ident(c)),
            Rule::dir_word => dirs.push(dir_word(&c)),
            Rule::slip => {
                unless_blocked = c
                    .clone()
                    .into_inner()
                    .find(|p| p.as_rule() == Rule::unless_blocked)
                    .map(|p| span_of(&p));
                slip = Some(slip_decl(c)?);
            }
            Rule::into_rule => into.push(into_rule(c)?),
            _ => return Err(internal(span_of(&c))),
        }
    }
    Ok(MoveDecl {
        objects,
        dirs,
        slip,
        unless_blocked,
        into,
        span,
    })
}

/// `goal exit reward R` or `goal when COND [reward R]`.
fn goal_decl(mut ch: Children<'_>, span: SourceSpan) -> Res<GoalDecl> {
    let g = ch.next()?;
    let mut gc = Children::of(&g);
    Ok(if g.as_rule() == Rule::goal_exit {
        GoalDecl::Exit {
            reward: top_expr(gc.next()?)?,
            span,
        }
    } else {
        let cond = cond(gc.next()?, 0)?;
        let reward = match gc.next() {
            Ok(r) => Some(top_expr(Children::of(&r).next()?)?),
            Err(_) => None,
        };
        GoalDecl::When { cond, reward, span }
    })
}

/// `start COND` or `start uniform [when COND]`.
fn start_decl(mut ch: Children<'_>, span: SourceSpan) -> Res<StartDecl> {
    let s = ch.next()?;
    let cond = if s.as_rule() == Rule::start_uniform {
        let mut sc = Children::of(&s);
        sc.next()?; // `uniform`
        match sc.next() {
            Ok(c) => Some(cond(c, 0)?),
            Err(_) => None,
        }
    } else {
        Some(cond(s, 0)?)
    };
    Ok(StartDecl { cond, span })
}

fn dir_word(p: &Pair<'_, Rule>) -> DirWord {
    let word = p.as_str().to_string();
    let dir = match word.as_str() {
        "north" | "up" => Dir::North,
        "east" | "right" => Dir::East,
        "south" | "down" => Dir::South,
        _ => Dir::West,
    };
    DirWord {
        dir,
        word,
        span: span_of(p),
    }
}

fn slip_decl(p: Pair<'_, Rule>) -> Res<SlipDecl> {
    let mut ch = Children::of(&p);
    let kind = ch.next()?;
    Ok(match kind.as_rule() {
        Rule::kw_none => SlipDecl::None(span_of(&kind)),
        Rule::kw_others => SlipDecl::Others(top_expr(ch.next()?)?),
        Rule::kw_sideways => SlipDecl::Sideways(top_expr(ch.next()?)?),
        _ => {
            let mut parts = Vec::new();
            let rest = ch.rest().filter(|r| r.as_rule() != Rule::unless_blocked);
            for r in std::iter::once(kind).chain(rest) {
                let rspan = span_of(&r);
                let mut rc = Children::of(&r);
                let word = rc.next()?;
                let dir = match word.as_str() {
                    "forward" => RelDir::Forward,
                    "left" => RelDir::Left,
                    "right" => RelDir::Right,
                    "back" => RelDir::Back,
                    _ => RelDir::Stay,
                };
                parts.push(RelSlip {
                    dir,
                    p: top_expr(rc.next()?)?,
                    span: rspan,
                });
            }
            SlipDecl::Relative(parts)
        }
    })
}

fn into_rule(p: Pair<'_, Rule>) -> Res<IntoRule> {
    let span = span_of(&p);
    let mut cells = Vec::new();
    let mut guard = None;
    let mut outcomes = Vec::new();
    let mut blocked = None;
    for c in Children::of(&p).rest() {
        match c.as_rule() {
            Rule::kw_into => {}
            Rule::into_cells => {
                for v in Children::of(&c).rest() {
                    cells.push(match v.as_rule() {
                        Rule::ident => name_value(v),
                        _ => value(v, 1)?,
                    });
                }
            }
            Rule::cond => guard = Some(cond(c, 0)?),
            Rule::kw_blocked => blocked = Some(span_of(&c)),
            Rule::outcome => outcomes.push(outcome(c)?),
            _ => return Err(internal(span_of(&c))),
        }
    }
    let body = match blocked {
        Some(s) => IntoBody::Blocked(s),
        None => IntoBody::Outcomes(outcomes),
    };
    Ok(IntoRule {
        cells,
        guard,
        body,
        span,
    })
}

/// A bare name as a value (`agent in holes`).
fn name_value(p: Pair<'_, Rule>) -> ValueExpr {
    let id = ident(p);
    ValueExpr::Expr(Expr {
        span: id.span,
        kind: ExprKind::Name(id),
    })
}

fn clause(p: Pair<'_, Rule>) -> Res<ClauseDecl> {
    let span = span_of(&p);
    let mut guard = None;
    let mut otherwise = None;
    let mut outcomes = Vec::new();
    // `else` is punctuation inside `if`, so it is read from the raw pairs.
    for c in p.clone().into_inner() {
        match c.as_rule() {
            Rule::kw_else => otherwise = Some(span_of(&c)),
            Rule::cond => guard = Some(cond(c, 0)?),
            Rule::outcome => outcomes.push(outcome(c)?),
            r if is_punctuation(r) => {}
            _ => return Err(internal(span_of(&c))),
        }
    }
    Ok(ClauseDecl {
        guard,
        otherwise,
        outcomes,
        span,
    })
}

fn outcome(p: Pair<'_, Rule>) -> Res<Outcome> {
    let span = span_of(&p);
    let mut prob = None;
    let mut assigns = Vec::new();
    let mut terminate = false;
    let mut reward = None;
    let mut reward_total = false;
    for c in Children::of(&p).rest() {
        match c.as_rule() {
            Rule::expr => prob = Some(top_expr(c)?),
            Rule::outcome_reward => {
                reward_total = c
                    .clone()
                    .into_inner()
                    .any(|r| r.as_rule() == Rule::assign_op);
                reward = Some(top_expr(Children::of(&c).next()?)?);
            }
            Rule::effects => {
                for e in Children::of(&c).rest() {
                    match e.as_rule() {
                        Rule::kw_stay => {}
                        Rule::kw_terminate => terminate = true,
                        Rule::assign => {
                            let aspan = span_of(&e);
                            let mut ac = Children::of(&e);
                            assigns.push(Assign {
                                var: ident(ac.next()?),
                                value: value(ac.next()?, 0)?,
                                span: aspan,
                            });
                        }
                        _ => return Err(internal(span_of(&e))),
                    }
                }
            }
            _ => return Err(internal(span_of(&c))),
        }
    }
    Ok(Outcome {
        prob,
        assigns,
        terminate,
        reward,
        reward_total,
        span,
    })
}

/// An expression at the top of a statement: nesting level 0.
fn top_expr(p: Pair<'_, Rule>) -> Res<Expr> {
    expr(p, 0)
}

/// `depth` levels plus `more`, or an error at `p` past [`MAX_NESTING`].
fn deeper(p: &Pair<'_, Rule>, depth: usize, more: usize) -> Res<usize> {
    let d = depth.saturating_add(more);
    if d > MAX_NESTING {
        return Err(too_deep("expressions and conditions", span_of(p)));
    }
    Ok(d)
}

fn value(p: Pair<'_, Rule>, depth: usize) -> Res<ValueExpr> {
    let inner = Children::of(&p).next()?;
    Ok(if inner.as_rule() == Rule::coord {
        ValueExpr::Coord(coord(inner, depth)?)
    } else {
        ValueExpr::Expr(expr(inner, depth)?)
    })
}

fn coord(p: Pair<'_, Rule>, depth: usize) -> Res<Coord> {
    let span = span_of(&p);
    let depth = deeper(&p, depth, 1)?;
    let mut ch = Children::of(&p);
    Ok(Coord {
        x: expr(ch.next()?, depth)?,
        y: expr(ch.next()?, depth)?,
        span,
    })
}

fn cmp_op(p: &Pair<'_, Rule>) -> CmpOp {
    match p.as_str() {
        "!=" => CmpOp::Ne,
        "<" => CmpOp::Lt,
        "<=" => CmpOp::Le,
        ">" => CmpOp::Gt,
        ">=" => CmpOp::Ge,
        _ => CmpOp::Eq,
    }
}

/// The number of leading `rule` children (`-` or `!`), taken from `ch`.
fn count_prefix(ch: &mut Children<'_>, rule: Rule) -> Res<usize> {
    let mut n = 0;
    while ch.peek() == Some(rule) {
        ch.next()?;
        n += 1;
    }
    Ok(n)
}

fn cond(p: Pair<'_, Rule>, depth: usize) -> Res<Cond> {
    let span = span_of(&p);
    match p.as_rule() {
        Rule::cond | Rule::cond_and => {
            let is_or = p.as_rule() == Rule::cond;
            let mut parts = Vec::new();
            for c in Children::of(&p).rest() {
                parts.push(cond(c, depth)?);
            }
            if parts.len() == 1 {
                return parts.pop().ok_or_else(|| internal(span));
            }
            Ok(if is_or {
                Cond::Or(parts, span)
            } else {
                Cond::And(parts, span)
            })
        }
        Rule::cond_not => {
            let mut ch = Children::of(&p);
            let nots = count_prefix(&mut ch, Rule::bang)?;
            let atom = ch.next()?;
            let bracket = usize::from(atom.as_rule() == Rule::cond);
            let inner = deeper(&p, depth, nots + bracket)?;
            let mut c = cond(atom, inner)?;
            for _ in 0..nots {
                c = Cond::Not(Box::new(c), span);
            }
            Ok(c)
        }
        Rule::kw_true => Ok(Cond::True(span)),
        Rule::kw_false => Ok(Cond::False(span)),
        Rule::in_test => {
            let inner = deeper(&p, depth, 1)?;
            let mut ch = Children::of(&p);
            let var = ident(ch.next()?);
            let mut values = Vec::new();
            for v in ch.rest() {
                values.push(match v.as_rule() {
                    Rule::ident => name_value(v),
                    _ => value(v, inner)?,
                });
            }
            Ok(Cond::In { var, values, span })
        }
        Rule::blocked_test => {
            let mut ch = Children::of(&p);
            let object = ident(ch.next()?);
            ch.next()?; // `blocked`
            let dir = dir_word(&ch.next()?);
            Ok(Cond::Blocked { object, dir, span })
        }
        Rule::cmp_test => {
            let mut ch = Children::of(&p);
            let var = ident(ch.next()?);
            let op = cmp_op(&ch.next()?);
            let value = value(ch.next()?, depth)?;
            Ok(Cond::Cmp {
                var,
                op,
                value,
                span,
            })
        }
        _ => Err(internal(span)),
    }
}

fn expr(p: Pair<'_, Rule>, depth: usize) -> Res<Expr> {
    let span = span_of(&p);
    match p.as_rule() {
        Rule::expr => expr(Children::of(&p).next()?, depth),
        Rule::if_expr => {
            let inner = deeper(&p, depth, 1)?;
            let mut ch = Children::of(&p);
            let test = bexpr(ch.next()?, inner)?;
            let then = expr(ch.next()?, inner)?;
            let other = expr(ch.next()?, inner)?;
            Ok(Expr {
                kind: ExprKind::If(Box::new(test), Box::new(then), Box::new(other)),
                span,
            })
        }
        Rule::arith | Rule::term => {
            let mut ch = Children::of(&p);
            let first = expr(ch.next()?, depth)?;
            let mut rest = Vec::new();
            while let Ok(op) = ch.next() {
                let rhs = expr(ch.next()?, depth)?;
                let op = match op.as_str() {
                    "+" => BinOp::Add,
                    "-" => BinOp::Sub,
                    "*" => BinOp::Mul,
                    "/" => BinOp::Div,
                    _ => BinOp::Rem,
                };
                rest.push((op, rhs));
            }
            if rest.is_empty() {
                return Ok(first);
            }
            Ok(Expr {
                kind: ExprKind::Chain(Box::new(first), rest),
                span,
            })
        }
        Rule::factor => {
            let mut ch = Children::of(&p);
            let negs = count_prefix(&mut ch, Rule::neg)?;
            let atom = ch.next()?;
            let bracket = usize::from(atom.as_rule() == Rule::expr);
            let inner = deeper(&p, depth, negs + bracket)?;
            let mut e = expr(atom, inner)?;
            for _ in 0..negs {
                e = Expr {
                    kind: ExprKind::Neg(Box::new(e)),
                    span,
                };
            }
            Ok(e)
        }
        Rule::number => {
            let value: f64 = p.as_str().parse().map_err(|_| Error::Syntax {
                message: format!("`{}` is not a number", p.as_str()),
                span,
                label: "not a number".to_string(),
            })?;
            Ok(Expr {
                kind: ExprKind::Num(value),
                span,
            })
        }
        Rule::ident => Ok(Expr {
            kind: ExprKind::Name(ident(p)),
            span,
        }),
        Rule::kw_col => Ok(Expr {
            kind: ExprKind::Col,
            span,
        }),
        Rule::kw_row => Ok(Expr {
            kind: ExprKind::Row,
            span,
        }),
        _ => Err(internal(span)),
    }
}

fn bexpr(p: Pair<'_, Rule>, depth: usize) -> Res<BoolExpr> {
    let span = span_of(&p);
    match p.as_rule() {
        Rule::bexpr | Rule::band => {
            let is_or = p.as_rule() == Rule::bexpr;
            let mut parts = Vec::new();
            for c in Children::of(&p).rest() {
                parts.push(bexpr(c, depth)?);
            }
            if parts.len() == 1 {
                return parts.pop().ok_or_else(|| internal(span));
            }
            Ok(if is_or {
                BoolExpr::Or(parts)
            } else {
                BoolExpr::And(parts)
            })
        }
        Rule::bnot => {
            let mut ch = Children::of(&p);
            let nots = count_prefix(&mut ch, Rule::bang)?;
            let atom = ch.next()?;
            let bracket = usize::from(atom.as_rule() == Rule::bexpr);
            let inner = deeper(&p, depth, nots + bracket)?;
            let mut b = bexpr(atom, inner)?;
            for _ in 0..nots {
                b = BoolExpr::Not(Box::new(b));
            }
            Ok(b)
        }
        Rule::compare => {
            let mut ch = Children::of(&p);
            let lhs = expr(ch.next()?, depth)?;
            let op = cmp_op(&ch.next()?);
            let rhs = expr(ch.next()?, depth)?;
            Ok(BoolExpr::Cmp(op, lhs, rhs))
        }
        _ => Err(internal(span)),
    }
}
