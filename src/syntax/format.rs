//! `porl fmt`: the canonical layout of a `.dom` file, comments kept.
//!
//! The file is parsed, and its tokens are printed again in source order:
//! the AST decides where lines break and how they are indented, the source
//! gives the text of every token (a number stays `0.20`, brackets stay where
//! they were written), and only the space between tokens changes.
//!
//! - One statement per line, in the order written. Blank lines between
//!   statements (and before comments) are kept, a run of them as one.
//! - A map is re-indented to two spaces inside its braces, in the form it
//!   is written in (walled or compact); its rows are otherwise kept as
//!   written (trailing spaces dropped). A walled map that does not start
//!   with a `+` of the top border, or a map that holds a tab or a character
//!   that is not printable ASCII, is kept exactly as written.
//! - `action NAME`, then each clause on its own line, indented by two. A
//!   clause wider than [`MAX_WIDTH`] columns with several outcomes puts each
//!   outcome on its own line, aligned after `->`, with `|` in front. An
//!   `object` wider than that puts each encoded variable on its own line.
//! - One space around binary operators and after `,`; none inside brackets,
//!   around `..`, after a unary `-` or `!`, or before an outcome's `:`
//!   (`0.8: door := open`).
//! - Comments are not in the grammar's tree (pest skips them), so they are
//!   recovered from the source by position. A comment on a line of its own
//!   stays on a line of its own before the token that followed it (a
//!   statement, a clause, or the rest of a statement); a comment after code
//!   stays at the end of the line of the code before it, and the next token
//!   starts a new line. Trailing comments of consecutive lines are aligned.
//!
//! Before the text is returned it is checked: it must parse, its tokens must
//! be the source's tokens (maps compared as the map reader sees them), and
//! its comments the source's comments. If not, [`format`] returns
//! `porl::format_failed` rather than a text that would lose something.

use miette::SourceSpan;

use super::ast::*;
use crate::diagnostics::{Error, Report};

pub use super::diff::unified_diff;

/// The widest line [`format`] makes before it breaks a clause's outcomes or
/// an object's encodings onto lines of their own.
pub const MAX_WIDTH: usize = 100;

/// The canonical layout of `src` (named `name` in messages). Syntax errors
/// come back as the parser reports them.
pub fn format(name: &str, src: &str) -> Result<String, Report> {
    let report = |errors| Report::new(name, src, errors);
    let file = super::parse(src).map_err(report)?;
    let out = format_file(src, &file);
    verify(src, &file, &out).map_err(|what| report(vec![Error::FormatFailed { what }]))?;
    Ok(out)
}

/// Prints a parsed file; `file` must be the parse of `src`.
fn format_file(src: &str, file: &File) -> String {
    let (toks, comments) = lex(src, &map_spans(file));
    let mut p = Printer {
        src,
        toks,
        next: 0,
        comments,
        next_comment: 0,
        lines: Vec::new(),
        cur: None,
        indent: 0,
        cont: 2,
    };
    p.file(file);
    render(&p.lines)
}

// ------------------------------------------------------------------ tokens

/// What a token is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// A name or a keyword.
    Word,
    Number,
    /// An operator or a bracket.
    Punct,
    /// The raw text of a map, between its braces.
    Map,
}

/// One token of the source.
#[derive(Clone, Debug)]
struct Tok {
    start: usize,
    end: usize,
    kind: Kind,
    /// A blank line separates it from the token or comment before it.
    blank_before: bool,
    /// A unary `-` (set from the AST).
    unary: bool,
    /// An outcome's `:`, written without a space before it.
    tight: bool,
}

/// One `#` comment.
#[derive(Clone, Debug)]
struct Comment {
    start: usize,
    /// From `#` to the end of the line, trailing whitespace dropped.
    text: String,
    /// Nothing but whitespace before it on its line.
    own_line: bool,
    blank_before: bool,
}

/// The spans of the maps' raw text, in source order.
fn map_spans(file: &File) -> Vec<(usize, usize)> {
    let mut spans: Vec<(usize, usize)> = file
        .items
        .iter()
        .filter_map(|item| match item {
            Item::Grid(GridDecl { map: Some(m), .. }) => {
                Some((m.span.offset(), m.span.offset() + m.span.len()))
            }
            _ => None,
        })
        .collect();
    spans.sort_unstable();
    spans
}

/// The two-character operators, matched before single characters.
const TWO_CHAR: [&str; 7] = [":=", "->", "..", "==", "!=", "<=", ">="];

/// Splits `src` into tokens and comments as the grammar does: whitespace
/// (spaces, tabs, `\n`, `\r\n`, `\r`) separates tokens, `#` runs to the end of
/// the line, and the text of each map (`maps`, from the AST) is one token.
fn lex(src: &str, maps: &[(usize, usize)]) -> (Vec<Tok>, Vec<Comment>) {
    let bytes = src.as_bytes();
    let mut toks = Vec::new();
    let mut comments = Vec::new();
    let mut maps = maps.iter().peekable();
    // Line breaks since the last token or comment; `None` at the start.
    let mut breaks: Option<usize> = None;
    let mut i = 0;
    loop {
        if let Some(&&(start, end)) = maps.peek() {
            if start <= i {
                maps.next();
                toks.push(tok(start, end, Kind::Map, breaks));
                breaks = Some(0);
                i = end.max(i);
                continue;
            }
        }
        let Some(&c) = bytes.get(i) else { break };
        match c {
            b' ' | b'\t' => i += 1,
            b'\n' | b'\r' => {
                i += if c == b'\r' && bytes.get(i + 1) == Some(&b'\n') {
                    2
                } else {
                    1
                };
                breaks = Some(breaks.map_or(1, |n| n + 1));
            }
            b'#' => {
                let end = src[i..].find(['\n', '\r']).map_or(src.len(), |k| i + k);
                comments.push(Comment {
                    start: i,
                    text: src[i..end].trim_end().to_string(),
                    own_line: breaks != Some(0),
                    blank_before: breaks.is_some_and(|n| n >= 2),
                });
                breaks = Some(0);
                i = end;
            }
            _ => {
                let start = i;
                let kind = if c.is_ascii_digit() {
                    i = number_end(bytes, i);
                    Kind::Number
                } else if c.is_ascii_alphabetic() || c == b'_' {
                    while bytes
                        .get(i)
                        .is_some_and(|b| b.is_ascii_alphanumeric() || *b == b'_')
                    {
                        i += 1;
                    }
                    Kind::Word
                } else {
                    i += match TWO_CHAR.iter().find(|op| src[i..].starts_with(**op)) {
                        Some(op) => op.len(),
                        None => src[i..].chars().next().map_or(1, char::len_utf8),
                    };
                    Kind::Punct
                };
                toks.push(tok(start, i, kind, breaks));
                breaks = Some(0);
            }
        }
    }
    (toks, comments)
}

fn tok(start: usize, end: usize, kind: Kind, breaks: Option<usize>) -> Tok {
    Tok {
        start,
        end,
        kind,
        blank_before: breaks.is_some_and(|n| n >= 2),
        unary: false,
        tight: false,
    }
}

/// The end of the number at `i`: digits, then `.DIGITS` and an exponent
/// `e[+-]DIGITS` only when complete (so `0..9` is `0`, `..`, `9`).
fn number_end(b: &[u8], mut i: usize) -> usize {
    let digits = |mut i: usize| {
        while b.get(i).is_some_and(u8::is_ascii_digit) {
            i += 1;
        }
        i
    };
    i = digits(i);
    if b.get(i) == Some(&b'.') && b.get(i + 1).is_some_and(u8::is_ascii_digit) {
        i = digits(i + 1);
    }
    if matches!(b.get(i), Some(b'e' | b'E')) {
        let sign = usize::from(matches!(b.get(i + 1), Some(b'+' | b'-')));
        if b.get(i + 1 + sign).is_some_and(u8::is_ascii_digit) {
            i = digits(i + 1 + sign);
        }
    }
    i
}

// -------------------------------------------------------------------- maps

/// A map's rows as the map reader sees them, or `None` when the map is kept
/// exactly as written. The reader drops blank lines around the map, takes
/// as the indentation the column of the first `+` of the first line when
/// only spaces precede it (a walled map), or the first line's leading
/// spaces (a compact map, whose first line holds `.` or a letter), and
/// ignores trailing spaces; the rows returned are the lines from that
/// column on. Anything the reader would refuse or read differently once
/// re-indented (a tab, a character that is not printable ASCII, a line that
/// starts left of the indentation, a walled map's first line without `+`)
/// keeps the map verbatim.
fn map_rows(text: &str) -> Option<Vec<&str>> {
    let mut lines: Vec<&str> = text
        .split_inclusive('\n')
        .map(|raw| raw.trim_end_matches(['\n', '\r']))
        .collect();
    while lines.first().is_some_and(|l| l.trim().is_empty()) {
        lines.remove(0);
    }
    while lines.last().is_some_and(|l| l.trim().is_empty()) {
        lines.pop();
    }
    let first = lines.first()?;
    // A compact map's first line is a row of cells (`.` or letters); a
    // walled map's is its top border, indented to its first `+`.
    let compact = first.bytes().any(|b| b == b'.' || b.is_ascii_alphabetic());
    let indent = if compact {
        first.len() - first.trim_start_matches(' ').len()
    } else {
        first.find('+')?
    };
    if !first[..indent].bytes().all(|b| b == b' ') {
        return None;
    }
    let mut rows = Vec::with_capacity(lines.len());
    for line in lines {
        if !line.bytes().all(|b| (b' '..=b'~').contains(&b)) {
            return None;
        }
        let head = &line[..indent.min(line.len())];
        if !head.bytes().all(|b| b == b' ') {
            return None;
        }
        rows.push(line.get(indent..).unwrap_or("").trim_end());
    }
    Some(rows)
}

// ------------------------------------------------------------------- lines

/// One output line.
#[derive(Clone, Debug, Default)]
struct Line {
    indent: usize,
    code: String,
    /// A comment: after the code, or alone when there is no code.
    comment: Option<String>,
    /// Part of a map kept verbatim: printed exactly, trailing spaces too.
    raw: bool,
}

impl Line {
    fn is_blank(&self) -> bool {
        self.code.is_empty() && self.comment.is_none()
    }
}

/// The lines as text: trailing comments of consecutive code lines aligned
/// two columns past the widest code among them.
fn render(lines: &[Line]) -> String {
    let width = |l: &Line| l.indent + l.code.len();
    let trailing = |l: &Line| l.comment.is_some() && !l.code.is_empty() && !l.raw;
    let mut out = String::new();
    let mut i = 0;
    while i < lines.len() {
        let mut j = i;
        while j < lines.len() && trailing(&lines[j]) {
            j += 1;
        }
        if j > i {
            let column = lines[i..j].iter().map(width).max().unwrap_or(0) + 2;
            for l in &lines[i..j] {
                let comment = l.comment.as_deref().unwrap_or("");
                let pad = column - width(l);
                out.push_str(&format!(
                    "{:indent$}{}{:pad$}{comment}\n",
                    "",
                    l.code,
                    "",
                    indent = l.indent
                ));
            }
            i = j;
            continue;
        }
        let l = &lines[i];
        if l.raw {
            out.push_str(&l.code);
            if let Some(c) = &l.comment {
                out.push_str("  ");
                out.push_str(c);
            }
        } else if !l.is_blank() {
            let text = match &l.comment {
                Some(c) if l.code.is_empty() => c.as_str(),
                _ => l.code.as_str(),
            };
            out.push_str(&format!("{:indent$}{text}", "", indent = l.indent));
        }
        out.push('\n');
        i += 1;
    }
    while out.ends_with("\n\n") {
        out.pop();
    }
    if out.is_empty() {
        out.push('\n');
    }
    out
}

// ----------------------------------------------------------------- printer

/// Prints tokens in source order into lines, with the comments between them.
struct Printer<'a> {
    src: &'a str,
    toks: Vec<Tok>,
    /// The next token to print.
    next: usize,
    comments: Vec<Comment>,
    /// The next comment to place.
    next_comment: usize,
    /// The finished lines.
    lines: Vec<Line>,
    /// The line being written: `None`, or a line with no code yet, until
    /// the first token goes on it.
    cur: Option<Line>,
    /// The indentation of the statement or clause being printed.
    indent: usize,
    /// The indentation of its continuation lines.
    cont: usize,
}

impl Printer<'_> {
    fn text(&self, i: usize) -> &str {
        &self.src[self.toks[i].start..self.toks[i].end]
    }

    /// The index of the token that starts at `pos`.
    fn tok_at(&self, pos: usize) -> Option<usize> {
        self.toks.binary_search_by_key(&pos, |t| t.start).ok()
    }

    /// The start of the next token, or the end of the source.
    fn next_start(&self) -> usize {
        self.toks.get(self.next).map_or(usize::MAX, |t| t.start)
    }

    // ---------------------------------------------------------- spacing

    /// Whether token `i` is a unary `-`: marked from the AST, or after an
    /// operator or an opening bracket.
    fn is_unary(&self, i: usize) -> bool {
        if self.text(i) != "-" {
            return false;
        }
        if self.toks[i].unary || i == 0 {
            return true;
        }
        self.toks[i - 1].kind == Kind::Punct && !matches!(self.text(i - 1), ")" | "}")
    }

    /// Whether a space goes between tokens `a` and `b` on one line.
    fn space(&self, a: usize, b: usize) -> bool {
        let (x, y) = (self.text(a), self.text(b));
        if self.toks[a].kind == Kind::Map || self.toks[b].kind == Kind::Map {
            return false;
        }
        if matches!(y, "," | ")" | "}" | "..") || matches!(x, "(" | "{" | ".." | "!") {
            return false;
        }
        if y == ":" && self.toks[b].tight {
            return false;
        }
        !self.is_unary(a)
    }

    /// The width of the tokens that start in `span`, printed on one line.
    fn flat_width(&self, span: SourceSpan) -> usize {
        self.width(span.offset(), span.offset() + span.len())
    }

    /// The width of the tokens that start in `start..end`, on one line.
    fn width(&self, start: usize, end: usize) -> usize {
        let first = self.toks.partition_point(|t| t.start < start);
        let last = self.toks.partition_point(|t| t.start < end);
        let mut width = 0;
        for i in first..last {
            if i > first && self.space(i - 1, i) {
                width += 1;
            }
            width += self.toks[i].end - self.toks[i].start;
        }
        width
    }

    // ------------------------------------------------------------ lines

    /// The line being written, opened at the continuation indentation if
    /// there is none.
    fn line(&mut self) -> &mut Line {
        let cont = self.cont;
        self.cur.get_or_insert_with(|| Line {
            indent: cont,
            ..Line::default()
        })
    }

    /// Whether the line being written has code on it.
    fn has_code(&self) -> bool {
        self.cur.as_ref().is_some_and(|l| !l.code.is_empty())
    }

    /// Finishes the line being written (dropped if it holds nothing).
    fn close(&mut self) {
        if let Some(l) = self.cur.take() {
            if !l.is_blank() {
                self.lines.push(l);
            }
        }
    }

    /// A blank line, unless the output is empty or already ends in one.
    fn blank(&mut self) {
        if self.lines.last().is_some_and(|l| !l.is_blank()) {
            self.lines.push(Line::default());
        }
    }

    /// Places the comments that come before `pos`: a trailing one at the end
    /// of the line being written, one on its own line on a line of its own
    /// at `indent` (the next token then starts a new line).
    fn comments_before(&mut self, pos: usize, indent: usize) {
        while let Some(c) = self.comments.get(self.next_comment) {
            if c.start >= pos {
                break;
            }
            let c = c.clone();
            self.next_comment += 1;
            if !c.own_line && self.has_code() {
                let line = self.line();
                line.comment = Some(match line.comment.take() {
                    Some(before) => format!("{before} {}", c.text),
                    None => c.text,
                });
                continue;
            }
            self.close();
            if c.blank_before {
                self.blank();
            }
            self.lines.push(Line {
                indent,
                comment: Some(c.text),
                ..Line::default()
            });
        }
    }

    /// Starts a statement or clause at `indent`; `pos` is where it starts.
    fn start_line(&mut self, indent: usize, pos: usize) {
        self.upto(pos);
        self.comments_before(pos, indent);
        self.close();
        if self.toks.get(self.next).is_some_and(|t| t.blank_before) {
            self.blank();
        }
        self.indent = indent;
        self.cont = indent + 2;
        self.cur = Some(Line {
            indent,
            ..Line::default()
        });
    }

    /// Continues the statement on a new line at column `column`.
    fn break_line(&mut self, column: usize) {
        let pos = self.next_start();
        self.comments_before(pos, self.cont);
        self.close();
        self.cur = Some(Line {
            indent: column,
            ..Line::default()
        });
    }

    /// Prints every token that starts before `pos`.
    fn upto(&mut self, pos: usize) {
        while self.next < self.toks.len() && self.toks[self.next].start < pos {
            let start = self.toks[self.next].start;
            self.comments_before(start, self.cont);
            self.emit(self.next);
            self.next += 1;
        }
    }

    /// Puts token `i` on the line being written, or on a new line when a
    /// trailing comment ends the current one.
    fn emit(&mut self, i: usize) {
        if self.cur.as_ref().is_some_and(|l| l.comment.is_some()) {
            self.close();
        }
        if self.toks[i].kind == Kind::Map {
            self.map(i);
            return;
        }
        let space = self.has_code() && i > 0 && self.space(i - 1, i);
        let text = self.src[self.toks[i].start..self.toks[i].end].to_string();
        let line = self.line();
        if space {
            line.code.push(' ');
        }
        line.code.push_str(&text);
    }

    /// The column at which the next token will be printed.
    fn next_column(&self) -> usize {
        match &self.cur {
            Some(l) if !l.code.is_empty() && l.comment.is_none() => {
                let space = self.next > 0
                    && self.next < self.toks.len()
                    && self.space(self.next - 1, self.next);
                l.indent + l.code.len() + usize::from(space)
            }
            Some(l) if l.comment.is_none() => l.indent,
            _ => self.cont,
        }
    }

    /// A map (token `i`): its rows at two spaces, the closing brace on a
    /// line of its own; or, when [`map_rows`] keeps it, its text exactly.
    fn map(&mut self, i: usize) {
        let text = &self.src[self.toks[i].start..self.toks[i].end];
        match map_rows(text) {
            Some(rows) => {
                let rows: Vec<String> = rows.into_iter().map(str::to_string).collect();
                self.close();
                for row in rows {
                    self.lines.push(Line {
                        indent: 2,
                        code: row,
                        ..Line::default()
                    });
                }
                self.cur = Some(Line {
                    indent: self.indent,
                    ..Line::default()
                });
            }
            None => {
                // The line so far, the map's text and the closing brace,
                // exactly: the lines are printed as they are.
                let text = text.to_string();
                let mut l = self.cur.take().unwrap_or(Line {
                    indent: self.cont,
                    ..Line::default()
                });
                l.code = format!("{:indent$}{}", "", l.code, indent = l.indent);
                l.indent = 0;
                l.raw = true;
                let mut parts = text.split('\n');
                l.code.push_str(parts.next().unwrap_or(""));
                for part in parts {
                    self.lines.push(l);
                    l = Line {
                        code: part.to_string(),
                        raw: true,
                        ..Line::default()
                    };
                }
                self.cur = Some(l);
            }
        }
    }

    // ------------------------------------------------------ AST: layout

    fn file(&mut self, f: &File) {
        for item in &f.items {
            self.mark_item(item);
        }
        let first = self.toks.first().map_or(self.src.len(), |t| t.start);
        self.start_line(0, first);
        self.upto(f.domain.span.offset() + f.domain.span.len());
        for item in &f.items {
            self.item(item);
        }
        self.upto(usize::MAX);
        self.comments_before(usize::MAX, 0);
        self.close();
    }

    fn item(&mut self, item: &Item) {
        let span = item_span(item);
        self.start_line(0, span.offset());
        match item {
            Item::Grid(g) => self.grid(g),
            Item::Object(o) => self.object(o),
            Item::Move(m) => self.move_decl(m),
            Item::Action(a) => self.action(a),
            // One line each, as written.
            Item::Const(_)
            | Item::Cell(_)
            | Item::Var(_)
            | Item::Reward(_)
            | Item::Goal(_)
            | Item::Start(_)
            | Item::Limit(_) => {}
        }
        self.upto(span.offset() + span.len());
    }

    /// `grid NAME W x H {`, the map's rows, `}`.
    fn grid(&mut self, g: &GridDecl) {
        if let Some(m) = &g.map {
            // The brace, then the map's token, which `emit` lays out.
            self.upto(m.span.offset() + 1);
        }
    }

    /// On one line, or, wider than [`MAX_WIDTH`], `object NAME on GRID :`
    /// and then each encoded variable on a line of its own.
    fn object(&mut self, o: &ObjectDecl) {
        if self.flat_width(o.span) <= MAX_WIDTH {
            return;
        }
        for f in &o.fields {
            self.upto(f.span.offset());
            self.break_line(self.cont);
            self.upto(f.span.offset() + f.span.len());
        }
    }

    /// `move OBJ, … : DIR … [slip …]`, then each `into` rule on a line of
    /// its own, indented by two.
    fn move_decl(&mut self, m: &MoveDecl) {
        for r in &m.into {
            self.start_line(2, r.span.offset());
            self.move_rule(r);
        }
    }

    /// `into CELLS [when COND] -> blocked`, or `-> OUTCOME | …` laid out as
    /// a clause's outcomes are.
    fn move_rule(&mut self, r: &IntoRule) {
        match &r.body {
            IntoBody::Blocked(_) => {}
            IntoBody::Outcomes(outcomes) => self.outcomes(r.span, outcomes),
        }
    }

    /// `action NAME`, then one clause per line.
    fn action(&mut self, a: &ActionDecl) {
        self.upto(a.name.span.offset() + a.name.span.len());
        for c in &a.clauses {
            self.start_line(2, c.span.offset());
            self.clause(c);
        }
    }

    /// `[when COND | else] -> OUTCOME | …`.
    fn clause(&mut self, c: &ClauseDecl) {
        self.outcomes(c.span, &c.outcomes);
    }

    /// A clause or `into` rule (`span`) whose `outcomes` follow `->`: on one
    /// line. Wider than [`MAX_WIDTH`]: `->` on the next line first if the
    /// widest outcome would not fit after what precedes it, and then, if
    /// there are several outcomes and they still do not fit, one outcome per
    /// line, aligned after `->`.
    fn outcomes(&mut self, span: SourceSpan, list: &[Outcome]) {
        let Some((first, rest)) = list.split_first() else {
            return;
        };
        let (start, end) = (span.offset(), span.offset() + span.len());
        let outcomes = first.span.offset();
        let arrow = self
            .toks
            .partition_point(|t| t.start < outcomes)
            .checked_sub(1);
        let arrow = arrow.filter(|&i| self.text(i) == "->" && self.toks[i].start > start);
        if let Some(arrow) = arrow {
            let head = self.indent + self.width(start, outcomes) + 1;
            let widest = list
                .iter()
                .map(|o| self.width(o.span.offset(), o.span.offset() + o.span.len()))
                .max()
                .unwrap_or(0);
            if head + widest > MAX_WIDTH {
                self.upto(self.toks[arrow].start);
                self.break_line(self.cont);
            }
        }
        self.upto(outcomes);
        self.comments_before(self.next_start(), self.cont);
        let column = self.next_column();
        let split = !rest.is_empty() && column + self.width(outcomes, end) > MAX_WIDTH;
        self.upto(first.span.offset() + first.span.len());
        for o in rest {
            if split {
                self.break_line(column.saturating_sub(2).max(self.cont));
            }
            self.upto(o.span.offset() + o.span.len());
        }
    }

    // -------------------------------------------------- AST: token marks

    /// Marks the token at `pos` as a unary `-`.
    fn mark_unary(&mut self, pos: usize) {
        if let Some(i) = self.tok_at(pos) {
            self.toks[i].unary = true;
        }
    }

    fn mark_item(&mut self, item: &Item) {
        match item {
            Item::Const(c) => self.mark_expr(&c.value),
            Item::Grid(g) => {
                self.mark_expr(&g.width);
                self.mark_expr(&g.height);
            }
            Item::Cell(c) => match &c.at {
                CellRef::Coord(xy) => self.mark_coord(xy),
                CellRef::Mark(_) => {}
            },
            Item::Var(v) => match &v.ty {
                VarType::Range { lo, hi, .. } => {
                    self.mark_expr(lo);
                    self.mark_expr(hi);
                }
                VarType::Names(_) => {}
            },
            Item::Object(o) => {
                for f in &o.fields {
                    self.mark_expr(&f.expr);
                }
            }
            Item::Move(m) => {
                match &m.slip {
                    Some(SlipDecl::Others(p) | SlipDecl::Sideways(p)) => self.mark_expr(p),
                    Some(SlipDecl::Relative(parts)) => {
                        for r in parts {
                            self.mark_expr(&r.p);
                        }
                    }
                    Some(SlipDecl::None(_)) | None => {}
                }
                for r in &m.into {
                    self.mark_into(r);
                }
            }
            Item::Action(a) => {
                for c in &a.clauses {
                    self.mark_clause(c);
                }
            }
            Item::Reward(r) => self.mark_expr(&r.value),
            Item::Goal(g) => match g {
                GoalDecl::When { cond, reward, .. } => {
                    self.mark_cond(cond);
                    if let Some(r) = reward {
                        self.mark_expr(r);
                    }
                }
                GoalDecl::Exit { reward, .. } => self.mark_expr(reward),
            },
            Item::Start(s) => {
                if let Some(c) = &s.cond {
                    self.mark_cond(c);
                }
            }
            Item::Limit(l) => self.mark_expr(&l.steps),
        }
    }

    fn mark_into(&mut self, r: &IntoRule) {
        for v in &r.cells {
            self.mark_value(v);
        }
        if let Some(g) = &r.guard {
            self.mark_cond(g);
        }
        match &r.body {
            IntoBody::Blocked(_) => {}
            IntoBody::Outcomes(outcomes) => {
                for o in outcomes {
                    self.mark_outcome(o);
                }
            }
        }
    }

    fn mark_clause(&mut self, c: &ClauseDecl) {
        if let Some(g) = &c.guard {
            self.mark_cond(g);
        }
        for o in &c.outcomes {
            self.mark_outcome(o);
        }
    }

    /// An outcome's probability, with its `:` tight against it.
    fn mark_outcome(&mut self, o: &Outcome) {
        if let Some(p) = &o.prob {
            self.mark_expr(p);
            let after = p.span.offset() + p.span.len();
            let end = o.span.offset() + o.span.len();
            let first = self.toks.partition_point(|t| t.start < after);
            if let Some(i) = (first..self.toks.len())
                .take_while(|&i| self.toks[i].start < end)
                .find(|&i| self.text(i) == ":")
            {
                self.toks[i].tight = true;
            }
        }
        for a in &o.assigns {
            self.mark_value(&a.value);
        }
        if let Some(r) = &o.reward {
            self.mark_expr(r);
        }
    }

    fn mark_cond(&mut self, c: &Cond) {
        match c {
            Cond::True(_) | Cond::False(_) | Cond::Blocked { .. } => {}
            Cond::Cmp { value, .. } => self.mark_value(value),
            Cond::In { values, .. } => {
                for v in values {
                    self.mark_value(v);
                }
            }
            Cond::And(parts, _) | Cond::Or(parts, _) => {
                for p in parts {
                    self.mark_cond(p);
                }
            }
            Cond::Not(inner, _) => self.mark_cond(inner),
        }
    }

    fn mark_value(&mut self, v: &ValueExpr) {
        match v {
            ValueExpr::Coord(xy) => self.mark_coord(xy),
            ValueExpr::Expr(e) => self.mark_expr(e),
        }
    }

    fn mark_coord(&mut self, xy: &Coord) {
        self.mark_expr(&xy.x);
        self.mark_expr(&xy.y);
    }

    fn mark_expr(&mut self, e: &Expr) {
        match &e.kind {
            ExprKind::Num(_) | ExprKind::Name(_) | ExprKind::Col | ExprKind::Row => {}
            ExprKind::Neg(inner) => {
                self.mark_unary(e.span.offset());
                self.mark_expr(inner);
            }
            ExprKind::Chain(first, rest) => {
                self.mark_expr(first);
                for (_, operand) in rest {
                    self.mark_expr(operand);
                }
            }
            ExprKind::If(test, then, other) => {
                self.mark_bool(test);
                self.mark_expr(then);
                self.mark_expr(other);
            }
        }
    }

    fn mark_bool(&mut self, b: &BoolExpr) {
        match b {
            BoolExpr::Cmp(_, lhs, rhs) => {
                self.mark_expr(lhs);
                self.mark_expr(rhs);
            }
            BoolExpr::And(parts) | BoolExpr::Or(parts) => {
                for p in parts {
                    self.mark_bool(p);
                }
            }
            BoolExpr::Not(inner) => self.mark_bool(inner),
        }
    }
}

/// Where a statement is written.
fn item_span(item: &Item) -> SourceSpan {
    match item {
        Item::Const(d) => d.span,
        Item::Grid(d) => d.span,
        Item::Cell(d) => d.span,
        Item::Var(d) => d.span,
        Item::Object(d) => d.span,
        Item::Move(d) => d.span,
        Item::Action(d) => d.span,
        Item::Reward(d) => d.span,
        Item::Goal(GoalDecl::When { span, .. } | GoalDecl::Exit { span, .. }) => *span,
        Item::Start(d) => d.span,
        Item::Limit(d) => d.span,
    }
}

// ------------------------------------------------------------------ checks

/// A map as the reader sees it: its rows, or its exact text.
#[derive(Debug, PartialEq, Eq)]
enum MapKey<'a> {
    Rows(Vec<&'a str>),
    Verbatim(&'a str),
}

fn map_key(text: &str) -> MapKey<'_> {
    match map_rows(text) {
        Some(rows) => MapKey::Rows(rows),
        None => MapKey::Verbatim(text),
    }
}

/// Whether `out` says what `src` says: it parses, it has the same tokens
/// (maps as the reader sees them) and the same comments.
fn verify(src: &str, file: &File, out: &str) -> Result<(), String> {
    let new = super::parse(out).map_err(|e| {
        let first = e.first().map_or(String::new(), |e| format!(" ({e})"));
        format!("the formatted text does not parse{first}")
    })?;
    let (old_toks, old_comments) = lex(src, &map_spans(file));
    let (new_toks, new_comments) = lex(out, &map_spans(&new));
    if old_toks.len() != new_toks.len() {
        return Err(format!(
            "the formatted text has {} tokens where the source has {}",
            new_toks.len(),
            old_toks.len()
        ));
    }
    for (a, b) in old_toks.iter().zip(&new_toks) {
        let (x, y) = (&src[a.start..a.end], &out[b.start..b.end]);
        let same = match (a.kind, b.kind) {
            (Kind::Map, Kind::Map) => map_key(x) == map_key(y),
            (k, l) => k == l && x == y,
        };
        if !same {
            return Err(format!("`{y}` stands where the source has `{x}`"));
        }
    }
    let mut old: Vec<&str> = old_comments.iter().map(|c| c.text.as_str()).collect();
    let mut new: Vec<&str> = new_comments.iter().map(|c| c.text.as_str()).collect();
    old.sort_unstable();
    new.sort_unstable();
    if old != new {
        let lost = old.iter().find(|c| !new.contains(c));
        return Err(match lost {
            Some(c) => format!("the comment `{c}` would be lost"),
            None => "the comments would change".to_string(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmt(src: &str) -> String {
        let out = format("test.dom", src).unwrap_or_else(|e| panic!("{e:?}"));
        let again = format("test.dom", &out).unwrap_or_else(|e| panic!("{e:?}"));
        assert_eq!(again, out, "not idempotent on\n{src}");
        out
    }

    #[test]
    fn spacing_is_canonical_and_numbers_are_kept() {
        let src = "domain  d\nconst p=0.20\nconst q = -( p+1)*2\nvar x:0..9\nvar m : a|b\n\
                   action a when x<3&!(m=a) -> p:x:=x_1|1-p : stay reward -1\n";
        assert_eq!(
            fmt(src),
            "domain d\nconst p = 0.20\nconst q = -(p + 1) * 2\nvar x : 0..9\nvar m : a | b\n\
             action a\n  when x < 3 & !(m = a) -> p: x := x_1 | 1 - p: stay reward -1\n"
        );
    }

    #[test]
    fn comments_stay_where_they_were() {
        let src =
            "# head\n\n\n# more\ndomain d # the name\nvar x : 0..1   # x\nvar yy : 0..1 # y\n\n\
                   action a # first\n  # before the clause\n  when x = 0 -> x := 1\n# the end\n";
        assert_eq!(
            fmt(src),
            "# head\n\n# more\ndomain d       # the name\nvar x : 0..1   # x\nvar yy : 0..1  # y\n\n\
             action a  # first\n  # before the clause\n  when x = 0 -> x := 1\n# the end\n"
        );
    }

    #[test]
    fn a_comment_inside_a_statement_breaks_the_line() {
        let src = "domain d\nvar x : 0..1\naction a -> 0.5 : x := 0 # half\n | 0.5 : x := 1\n\
                   goal when x = 1 &\n  # never mind\n  x = 0\n";
        assert_eq!(
            fmt(src),
            "domain d\nvar x : 0..1\naction a\n  -> 0.5: x := 0  # half\n    | 0.5: x := 1\n\
             goal when x = 1 &\n  # never mind\n  x = 0\n"
        );
    }

    #[test]
    fn maps_are_reindented() {
        let src = "domain d\ngrid g 2 x 1 {\n\n      +-+ +\n      |. .|   \n      +-+-+\n   }\nvar p : g\n";
        assert_eq!(
            fmt(src),
            "domain d\ngrid g 2 x 1 {\n  +-+ +\n  |. .|\n  +-+-+\n}\nvar p : g\n"
        );
        // A `#` in a map is map text, not a comment.
        let src = "domain d\ngrid g 1 x 1 { +-+\n |#|\n +-+ } # after\nvar p : g\n";
        assert_eq!(
            fmt(src),
            "domain d\ngrid g 1 x 1 {\n  +-+\n  |#|\n  +-+\n}  # after\nvar p : g\n"
        );
    }

    #[test]
    fn odd_maps_are_kept_verbatim() {
        let src = "domain d\ngrid g 1 x 1 {\n\t+-+ \n |.|\n +-+\n}\nvar p : g\n";
        assert_eq!(fmt(src), src);
        // A walled map whose first line does not start with `+`.
        let src = "domain d\ngrid g 1 x 1 {|-|\n}\nvar p : g\n";
        assert_eq!(fmt(src), src);
    }

    #[test]
    fn compact_maps_stay_compact() {
        let src = "domain d\ngrid g 2 x 2 {x.\n.x  \n}\nvar p : g\n";
        assert_eq!(
            fmt(src),
            "domain d\ngrid g 2 x 2 {\n  x.\n  .x\n}\nvar p : g\n"
        );
        let src = "domain d\ngrid g 2 x 2 {\n    SF\n    HG\n}\nvar p : g\n";
        assert_eq!(
            fmt(src),
            "domain d\ngrid g 2 x 2 {\n  SF\n  HG\n}\nvar p : g\n"
        );
    }

    #[test]
    fn long_clauses_put_outcomes_on_lines_of_their_own() {
        let src = "domain d\nvar door : shut | open | broken | something_with_a_long_name\n\
                   action kick when door != broken -> 0.1 : door := broken, terminate reward -5 | \
                   0.8 : door := something_with_a_long_name | 0.1 : stay\n";
        assert_eq!(
            fmt(src),
            "domain d\nvar door : shut | open | broken | something_with_a_long_name\n\
             action kick\n  when door != broken -> 0.1: door := broken, terminate reward -5\n\
             \x20                      | 0.8: door := something_with_a_long_name\n\
             \x20                      | 0.1: stay\n"
        );
    }

    #[test]
    fn long_objects_put_encodings_on_lines_of_their_own() {
        let src = "domain d\ngrid maze 10 x 10\nvar a : 0..29\nvar b : 0..11\n\
                   object agent on maze : a = if col < 5 then col else 5 + col % 5 + 5 * (row % 5), \
                   b = if col < 5 then row else 10 + row / 5\n";
        assert_eq!(
            fmt(src),
            "domain d\ngrid maze 10 x 10\nvar a : 0..29\nvar b : 0..11\nobject agent on maze :\n  \
             a = if col < 5 then col else 5 + col % 5 + 5 * (row % 5),\n  \
             b = if col < 5 then row else 10 + row / 5\n"
        );
    }

    #[test]
    fn unary_minus_after_a_word() {
        let src = "domain d\nconst p = -0.1\nvar x : -3..-1\nobject o on g : x = - col\n\
                   move o : up slip others -p\nreward - 1 per step\n";
        assert_eq!(
            fmt(src),
            "domain d\nconst p = -0.1\nvar x : -3..-1\nobject o on g : x = -col\n\
             move o : up slip others -p\nreward -1 per step\n"
        );
    }

    #[test]
    fn crlf_and_lone_carriage_returns() {
        let src = "domain d\r\nvar x : 0..1 # c\r\n\r\n\r\naction a -> stay\r";
        assert_eq!(
            fmt(src),
            "domain d\nvar x : 0..1  # c\n\naction a\n  -> stay\n"
        );
    }

    #[test]
    fn the_constructs_of_rules_and_moves() {
        let src = "domain d\ngrid g 3 x 1\ncell c = (1, 0)\nvar a : g\nvar x : 0..3\nvar m : p | q\n\
                   move a : east west slip forward 0.8,left 0.1 , right 0.1 into c when m = p -> blocked \
                   into {(2, 0)} -> 0.5 : a := c reward := -10 | 0.5 : stay\n\
                   action dec when x > 0 -> x := x-1 else -> m := p reward := - 1\n\
                   goal when a in {c} & m != q\nlimit  5*2 steps\n";
        assert_eq!(
            fmt(src),
            "domain d\ngrid g 3 x 1\ncell c = (1, 0)\nvar a : g\nvar x : 0..3\nvar m : p | q\n\
             move a : east west slip forward 0.8, left 0.1, right 0.1\n  into c when m = p -> blocked\n  \
             into {(2, 0)} -> 0.5: a := c reward := -10 | 0.5: stay\n\
             action dec\n  when x > 0 -> x := x - 1\n  else -> m := p reward := -1\n\
             goal when a in {c} & m != q\nlimit 5 * 2 steps\n"
        );
    }

    #[test]
    fn syntax_errors_are_reported() {
        let e = format("bad.dom", "domain d\nvar x 0..1\n").unwrap_err();
        assert_eq!(e.errors().len(), 1);
        assert!(matches!(e.errors()[0], Error::Syntax { .. }));
    }

    #[test]
    fn the_check_refuses_a_lost_comment() {
        let src = "domain d # c\nvar x : 0..1\n";
        let file = crate::syntax::parse(src).unwrap();
        assert!(verify(src, &file, "domain d\nvar x : 0..1\n")
            .unwrap_err()
            .contains("`# c`"));
        assert!(verify(src, &file, "domain d # c\nvar x : 0..2\n").is_err());
        assert!(verify(src, &file, "domain d # c\nvar x : 0..\n").is_err());
        assert!(verify(src, &file, "domain d # c\nvar x: 0..1\n").is_ok());
    }
}
