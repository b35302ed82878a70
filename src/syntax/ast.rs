//! The spanned AST of a `.dom` file: what was written, before names are
//! resolved. Spans are byte ranges into the source ([`SourceSpan`]), so the
//! AST owns its data and outlives the parser.

use miette::SourceSpan;

/// A whole `.dom` file.
#[derive(Clone, Debug)]
pub struct File {
    /// The name after `domain`.
    pub domain: Ident,
    /// The statements after the header, in source order.
    pub items: Vec<Item>,
}

/// A name with its span.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Ident {
    pub name: String,
    pub span: SourceSpan,
}

/// One statement.
#[derive(Clone, Debug)]
pub enum Item {
    Const(ConstDecl),
    Grid(GridDecl),
    Cell(CellDecl),
    Var(VarDecl),
    Object(ObjectDecl),
    Move(MoveDecl),
    Action(ActionDecl),
    Reward(RewardDecl),
    Goal(GoalDecl),
    Start(StartDecl),
    Limit(LimitDecl),
}

/// `const NAME = EXPR`.
#[derive(Clone, Debug)]
pub struct ConstDecl {
    pub name: Ident,
    pub value: Expr,
    pub span: SourceSpan,
}

/// `grid NAME W x H [{ MAP }]`.
#[derive(Clone, Debug)]
pub struct GridDecl {
    pub name: Ident,
    pub width: Expr,
    pub height: Expr,
    pub map: Option<MapText>,
    pub span: SourceSpan,
}

/// The raw text between a map's braces; `span` covers exactly `text`.
#[derive(Clone, Debug)]
pub struct MapText {
    pub text: String,
    pub span: SourceSpan,
}

/// `cell NAME = [GRID] (X, Y)` or `cell NAME = [GRID] LETTER`.
#[derive(Clone, Debug)]
pub struct CellDecl {
    pub name: Ident,
    pub grid: Option<Ident>,
    pub at: CellRef,
    pub span: SourceSpan,
}

/// Where a landmark is.
#[derive(Clone, Debug)]
pub enum CellRef {
    /// By coordinates.
    Coord(Coord),
    /// By the letter that marks it in the map.
    Mark(Ident),
}

/// `(X, Y)`.
#[derive(Clone, Debug)]
pub struct Coord {
    pub x: Expr,
    pub y: Expr,
    pub span: SourceSpan,
}

/// `var NAME : DOMAIN`.
#[derive(Clone, Debug)]
pub struct VarDecl {
    pub name: Ident,
    pub ty: VarType,
    pub span: SourceSpan,
}

/// The domain of a variable as written.
#[derive(Clone, Debug)]
pub enum VarType {
    /// `LO..HI`.
    Range {
        lo: Expr,
        hi: Expr,
        span: SourceSpan,
    },
    /// `a | b | …`; the first name may be a grid (then the rest are extras).
    Names(Vec<Ident>),
}

/// `object NAME on GRID : VAR = EXPR, …`.
#[derive(Clone, Debug)]
pub struct ObjectDecl {
    pub name: Ident,
    pub grid: Ident,
    pub fields: Vec<Field>,
    pub span: SourceSpan,
}

/// `VAR = EXPR` in an object.
#[derive(Clone, Debug)]
pub struct Field {
    pub var: Ident,
    pub expr: Expr,
    pub span: SourceSpan,
}

/// `move OBJ, … : DIR … [slip …] [into …]…`.
#[derive(Clone, Debug)]
pub struct MoveDecl {
    pub objects: Vec<Ident>,
    pub dirs: Vec<DirWord>,
    pub slip: Option<SlipDecl>,
    /// `unless blocked` after the slip: where the intended move is blocked,
    /// the object stays and does not slip either.
    pub unless_blocked: Option<SourceSpan>,
    /// What a move into certain cells does instead, first rule first.
    pub into: Vec<IntoRule>,
    pub span: SourceSpan,
}

/// `into CELLS [when COND] -> blocked | OUTCOME | …`.
#[derive(Clone, Debug)]
pub struct IntoRule {
    /// A landmark, a cell set or the grid by name, or the values of `{…}`.
    pub cells: Vec<ValueExpr>,
    pub guard: Option<Cond>,
    pub body: IntoBody,
    pub span: SourceSpan,
}

/// What an `into` rule does.
#[derive(Clone, Debug)]
pub enum IntoBody {
    /// `blocked`: the object stays where it is.
    Blocked(SourceSpan),
    /// Outcomes applied after the move.
    Outcomes(Vec<Outcome>),
}

/// A direction as written (`up` or `north`).
#[derive(Clone, Debug)]
pub struct DirWord {
    pub dir: Dir,
    pub word: String,
    pub span: SourceSpan,
}

/// `slip none`, `slip others P`, `slip sideways P`, or the general form
/// `slip forward P, left P, right P, back P, stay P` (`slip stay P` is one).
#[derive(Clone, Debug)]
pub enum SlipDecl {
    None(SourceSpan),
    Others(Expr),
    Sideways(Expr),
    Relative(Vec<RelSlip>),
}

/// One direction of a general slip and its probability.
#[derive(Clone, Debug)]
pub struct RelSlip {
    pub dir: RelDir,
    pub p: Expr,
    pub span: SourceSpan,
}

/// A direction relative to the intended one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RelDir {
    Forward,
    Left,
    Right,
    Back,
    Stay,
}

/// `action NAME CLAUSE…`.
#[derive(Clone, Debug)]
pub struct ActionDecl {
    pub name: Ident,
    pub clauses: Vec<ClauseDecl>,
    pub span: SourceSpan,
}

/// `[when COND | else] -> OUTCOME | …`.
#[derive(Clone, Debug)]
pub struct ClauseDecl {
    pub guard: Option<Cond>,
    /// The span of `else`: the clause holds where no earlier one does.
    pub otherwise: Option<SourceSpan>,
    pub outcomes: Vec<Outcome>,
    pub span: SourceSpan,
}

/// `[P :] EFFECTS [reward EXPR]`.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub prob: Option<Expr>,
    /// Empty for `stay`.
    pub assigns: Vec<Assign>,
    pub terminate: bool,
    pub reward: Option<Expr>,
    /// `reward := EXPR`: the reward is the step's whole reward, instead of
    /// being added to the step reward.
    pub reward_total: bool,
    pub span: SourceSpan,
}

/// `VAR := VALUE`.
#[derive(Clone, Debug)]
pub struct Assign {
    pub var: Ident,
    pub value: ValueExpr,
    pub span: SourceSpan,
}

/// A value on the right of `=`, `:=` or in `in {…}`.
#[derive(Clone, Debug)]
pub enum ValueExpr {
    /// A cell by coordinates.
    Coord(Coord),
    /// A number expression, or a bare name (see [`Expr::as_name`]).
    Expr(Expr),
}

impl ValueExpr {
    /// Where the value is written.
    pub fn span(&self) -> SourceSpan {
        match self {
            ValueExpr::Coord(c) => c.span,
            ValueExpr::Expr(e) => e.span,
        }
    }
}

/// A condition over the state.
#[derive(Clone, Debug)]
pub enum Cond {
    True(SourceSpan),
    False(SourceSpan),
    /// `VAR OP VALUE`.
    Cmp {
        var: Ident,
        op: CmpOp,
        value: ValueExpr,
        span: SourceSpan,
    },
    /// `VAR in {VALUE, …}`.
    In {
        var: Ident,
        values: Vec<ValueExpr>,
        span: SourceSpan,
    },
    /// `OBJECT blocked DIR`: a move of the object in `dir` is blocked.
    Blocked {
        object: Ident,
        dir: DirWord,
        span: SourceSpan,
    },
    And(Vec<Cond>, SourceSpan),
    Or(Vec<Cond>, SourceSpan),
    Not(Box<Cond>, SourceSpan),
}

impl Cond {
    /// Where the condition is written.
    pub fn span(&self) -> SourceSpan {
        match self {
            Cond::True(s) | Cond::False(s) | Cond::And(_, s) | Cond::Or(_, s) | Cond::Not(_, s) => {
                *s
            }
            Cond::Cmp { span, .. } | Cond::In { span, .. } | Cond::Blocked { span, .. } => *span,
        }
    }
}

/// `reward EXPR per step`.
#[derive(Clone, Debug)]
pub struct RewardDecl {
    pub value: Expr,
    pub span: SourceSpan,
}

/// `goal when COND [reward EXPR]` or `goal exit reward EXPR`.
#[derive(Clone, Debug)]
pub enum GoalDecl {
    When {
        cond: Cond,
        reward: Option<Expr>,
        span: SourceSpan,
    },
    Exit {
        reward: Expr,
        span: SourceSpan,
    },
}

/// `limit N steps`.
#[derive(Clone, Debug)]
pub struct LimitDecl {
    pub steps: Expr,
    pub span: SourceSpan,
}

/// `start uniform [when COND]` or `start COND`.
#[derive(Clone, Debug)]
pub struct StartDecl {
    /// `None` for plain `start uniform`.
    pub cond: Option<Cond>,
    pub span: SourceSpan,
}

/// A number expression.
#[derive(Clone, Debug)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: SourceSpan,
}

impl Expr {
    /// The name if the expression is a bare name.
    pub fn as_name(&self) -> Option<&Ident> {
        match &self.kind {
            ExprKind::Name(id) => Some(id),
            _ => None,
        }
    }
}

/// The shapes of a number expression.
#[derive(Clone, Debug)]
pub enum ExprKind {
    Num(f64),
    /// A const (or, as a value, a named value or landmark).
    Name(Ident),
    /// The column of the cell being encoded.
    Col,
    /// The row of the cell being encoded.
    Row,
    Neg(Box<Expr>),
    /// `first op e op e …`, left-associative: a flat list, so that a long
    /// sum is a wide node rather than a deep chain of boxes.
    Chain(Box<Expr>, Vec<(BinOp, Expr)>),
    If(Box<BoolExpr>, Box<Expr>, Box<Expr>),
}

/// A binary arithmetic operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Rem,
}

/// A formula over number comparisons (inside `if`).
#[derive(Clone, Debug)]
pub enum BoolExpr {
    Cmp(CmpOp, Expr, Expr),
    And(Vec<BoolExpr>),
    Or(Vec<BoolExpr>),
    Not(Box<BoolExpr>),
}

/// A comparison operator as written (`==` is `=`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CmpOp {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
}

/// A compass direction as written; `up`, `right`, `down` and `left` are
/// `North`, `East`, `South` and `West`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    North,
    East,
    South,
    West,
}
