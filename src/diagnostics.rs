//! Diagnostics: one enum of problems with codes `porl::…`, rendered at the
//! edge.
//!
//! Every stage returns all the problems it finds as a `Vec<Error>`, each with
//! its own span; [`Report`] holds the source once and renders them together,
//! under the file name. Most problems are errors; the variants marked
//! `severity(Warning)` are warnings, which do not stop a load. The library
//! never prints, and this module calls no stage: it is a leaf that every
//! stage uses.

use miette::{Diagnostic, NamedSource, Severity, SourceSpan};
use thiserror::Error;

/// One problem found in a `.dom` file (or in a request about it).
#[derive(Clone, Debug, Error, Diagnostic)]
pub enum Error {
    /// The text does not follow the grammar.
    #[error("syntax error: {message}")]
    #[diagnostic(
        code(porl::syntax),
        help("see docs/language.md for the syntax of each statement")
    )]
    Syntax {
        message: String,
        #[label("{label}")]
        span: SourceSpan,
        label: String,
    },

    /// A name that nothing declares.
    #[error("unknown {kind} `{name}`")]
    #[diagnostic(code(porl::unknown_name), help("{help}"))]
    UnknownName {
        kind: String,
        name: String,
        #[label("not declared")]
        span: SourceSpan,
        help: String,
    },

    /// Two declarations with one name.
    #[error("`{name}` is declared twice")]
    #[diagnostic(
        code(porl::duplicate_name),
        help(
            "consts, grids, cells, variables and objects share one namespace; rename one of them"
        )
    )]
    DuplicateName {
        name: String,
        #[label("declared again here")]
        span: SourceSpan,
        #[label("first declared here")]
        first: SourceSpan,
    },

    /// Two actions with one name.
    #[error("two actions are named `{name}`")]
    #[diagnostic(
        code(porl::duplicate_action),
        help("action names must be unique; a move of one object names its actions by the direction word, a move of several `OBJECT_WORD`")
    )]
    DuplicateAction {
        name: String,
        #[label("second action `{name}`")]
        span: SourceSpan,
        #[label("first action `{name}`")]
        first: SourceSpan,
    },

    /// A statement that may appear only once appears twice.
    #[error("more than one `{what}` statement")]
    #[diagnostic(code(porl::duplicate_statement), help("keep one of them"))]
    DuplicateStatement {
        what: String,
        #[label("again here")]
        span: SourceSpan,
        #[label("first here")]
        first: SourceSpan,
    },

    /// The same name twice in one list (values, directions, assignments).
    #[error("`{name}` appears twice in this {list}")]
    #[diagnostic(code(porl::repeated_in_list), help("remove the repetition"))]
    RepeatedInList {
        name: String,
        list: String,
        #[label("again here")]
        span: SourceSpan,
        #[label("first here")]
        first: SourceSpan,
    },

    /// A value that is not in the variable's domain.
    #[error("`{value}` is not a value of `{var}`")]
    #[diagnostic(code(porl::value_out_of_domain), help("`{var}` takes {domain}"))]
    ValueOutOfDomain {
        var: String,
        value: String,
        domain: String,
        #[label("outside the domain of `{var}`")]
        span: SourceSpan,
    },

    /// An operator that makes no sense for the variable.
    #[error("`{op}` needs a range variable, and `{var}` is not one")]
    #[diagnostic(
        code(porl::order_on_non_range),
        help("named values and cells have no order: use `=`, `!=` or `in {{…}}`")
    )]
    OrderOnNonRange {
        var: String,
        op: String,
        #[label("ordered comparison")]
        span: SourceSpan,
    },

    /// A probability outside `[0, 1]`.
    #[error("probability {p} is outside [0, 1]")]
    #[diagnostic(
        code(porl::probability_range),
        help("a probability is a number from 0 to 1")
    )]
    ProbabilityRange {
        p: f64,
        #[label("this probability")]
        span: SourceSpan,
    },

    /// Outcome probabilities of a clause that do not add up to 1.
    #[error("the outcomes of action `{action}` sum to {sum}, not 1 (e.g. in state {state})")]
    #[diagnostic(
        code(porl::probability_sum),
        help("make the probabilities of the outcomes of one clause add up to 1; `stay` can take the rest")
    )]
    ProbabilitySum {
        action: String,
        sum: f64,
        state: String,
        #[label("these outcomes sum to {sum}")]
        span: SourceSpan,
    },

    /// Several outcomes, one of them without a probability.
    #[error("outcome without a probability")]
    #[diagnostic(
        code(porl::missing_probability),
        help("only a single outcome may omit its probability; write `P : …`")
    )]
    MissingProbability {
        #[label("needs `P :` in front")]
        span: SourceSpan,
    },

    /// Two guards of one action that hold in the same state.
    #[error("guards of action `{action}` overlap, e.g. in state {state}")]
    #[diagnostic(
        code(porl::overlapping_guards),
        help("at most one clause of an action may apply in a state; make the guards exclusive")
    )]
    OverlappingGuards {
        action: String,
        state: String,
        #[label("this guard holds")]
        span: SourceSpan,
        #[label("and so does this one")]
        other: SourceSpan,
    },

    /// Two cells of an encoded object get the same values.
    #[error("object `{object}` encodes cells {a} and {b} as the same values ({code})")]
    #[diagnostic(
        code(porl::aliasing),
        help("aliased cells make the problem partially observable: give every cell its own tuple of values")
    )]
    Aliasing {
        object: String,
        a: String,
        b: String,
        code: String,
        #[label("{a} and {b} both get {code}")]
        span: SourceSpan,
    },

    /// A range with no values.
    #[error("the domain of `{var}` is empty ({lo}..{hi})")]
    #[diagnostic(
        code(porl::empty_domain),
        help("a range `LO..HI` includes both ends and needs LO <= HI")
    )]
    EmptyDomain {
        var: String,
        lo: i64,
        hi: i64,
        #[label("no values")]
        span: SourceSpan,
    },

    /// A goal that no valid state satisfies.
    #[error("no state satisfies this goal")]
    #[diagnostic(
        code(porl::unsatisfiable_goal),
        severity(Warning),
        help("the goal can never be reached; check the condition against the variables' domains")
    )]
    UnsatisfiableGoal {
        #[label("never true in a valid state")]
        span: SourceSpan,
    },

    /// A start condition that no valid, non-terminal state satisfies.
    #[error("no valid, non-terminal state satisfies the start condition")]
    #[diagnostic(
        code(porl::no_start_state),
        help("episodes start in a state that satisfies this condition and no goal")
    )]
    NoStartState {
        #[label("no state to start in")]
        span: SourceSpan,
    },

    /// A map whose size differs from the grid's declared size.
    #[error("map of grid `{grid}` has {found}, but {expected} for a {width} x {height} grid")]
    #[diagnostic(
        code(porl::map_size),
        help("a W x H map has 2H+1 lines of 2W+1 characters: border lines such as `+-+-+` alternate with cell lines such as `|. .|`; a compact map, without walls, has H lines of W characters, one per cell, such as `SFFF`")
    )]
    MapSize {
        grid: String,
        found: String,
        expected: String,
        width: u32,
        height: u32,
        #[label("{found}")]
        span: SourceSpan,
    },

    /// A character in a map that is not allowed where it stands.
    #[error("malformed map of grid `{grid}`: {message}")]
    #[diagnostic(
        code(porl::malformed_map),
        help("cells are `.` or a letter; in a walled map, between cells `|` or ` `, in border lines `-` or ` ` over a cell and `+` or ` ` at corners; a compact map has one character per cell and no walls")
    )]
    MalformedMap {
        grid: String,
        message: String,
        #[label("{message}")]
        span: SourceSpan,
    },

    /// A letter in a map that no `cell` statement binds.
    #[error("map letter `{letter}` is not bound to a cell name")]
    #[diagnostic(
        code(porl::unbound_mark),
        help("add `cell NAME = {letter}`, or write `.` for a plain cell")
    )]
    UnboundMark {
        letter: char,
        #[label("unbound letter")]
        span: SourceSpan,
    },

    /// A set of cells where one cell is meant.
    #[error("`{name}` is a set of {count} cells, not one cell")]
    #[diagnostic(
        code(porl::set_as_value),
        help("test membership with `{var} in {name}`; a map letter that marks several cells names them all")
    )]
    SetAsValue {
        name: String,
        var: String,
        count: usize,
        #[label("a set of cells")]
        span: SourceSpan,
    },

    /// A name that is a value of the compared or assigned variable and also
    /// a variable or an object: it means the value, as it did before
    /// comparisons between variables.
    #[error("`{name}` is a value of `{var}` here, not the {other} `{name}`")]
    #[diagnostic(code(porl::value_shadows_name), severity(Warning), help("{help}"))]
    ValueShadowsName {
        name: String,
        var: String,
        other: String,
        help: String,
        #[label("the value `{name}` of `{var}`")]
        span: SourceSpan,
    },

    /// Two operands that share no value.
    #[error("`{left}` and `{right}` cannot be compared: {why}")]
    #[diagnostic(
        code(porl::incomparable),
        help("compare variables whose values share names (or integers), or a cell variable with a landmark or set")
    )]
    Incomparable {
        left: String,
        right: String,
        why: String,
        #[label("this comparison")]
        span: SourceSpan,
    },

    /// Arithmetic on a variable whose values are not numbers.
    #[error("`{name}` is not a number: it takes {domain}")]
    #[diagnostic(
        code(porl::not_a_number),
        help("arithmetic reads range variables and consts; compare named values with `=` or copy them with `:=`")
    )]
    NotANumber {
        name: String,
        domain: String,
        #[label("in arithmetic")]
        span: SourceSpan,
    },

    /// A construct that lowers to too many guarded cases.
    #[error("{what} needs {count} cases, more than the {limit} allowed")]
    #[diagnostic(
        code(porl::too_many_cases),
        help("each combination of the values it reads is a case; read fewer or smaller variables")
    )]
    TooManyCases {
        what: String,
        count: String,
        limit: String,
        #[label("here")]
        span: SourceSpan,
    },

    /// `else` that is not the last clause of its action.
    #[error("`else` must be the last clause of its action")]
    #[diagnostic(
        code(porl::misplaced_else),
        help("`else` holds where no earlier clause does: move it to the end, and write it once")
    )]
    MisplacedElse {
        #[label("not the last clause")]
        span: SourceSpan,
    },

    /// A slip whose probabilities do not sum to 1.
    #[error("the slip's probabilities sum to {sum}, not 1")]
    #[diagnostic(
        code(porl::slip_sum),
        help("name `forward` only if the list sums to 1; without it, `forward` takes what the others leave")
    )]
    SlipSum {
        sum: f64,
        #[label("these probabilities")]
        span: SourceSpan,
    },

    /// An `into` rule or `unless blocked` on a grid with doors in its outer wall.
    #[error("{what} need a grid without doors, and `{grid}` has {doors}")]
    #[diagnostic(
        code(porl::into_door),
        help("a move with `into` rules or `unless blocked` becomes guarded clauses, which cannot leave the state space; close the doors, or end the episode with a goal on a cell instead")
    )]
    IntoDoor {
        /// "`into` rules" or "`unless blocked` slips".
        what: String,
        grid: String,
        doors: String,
        /// "a rule of a move" or "a slip".
        #[label("{label} on `{grid}`")]
        span: SourceSpan,
        label: String,
    },

    /// A `limit` that is not a positive whole number of steps.
    #[error("a time limit is a whole number of steps from 1, not {value}")]
    #[diagnostic(code(porl::time_limit), help("write `limit N steps` with N ≥ 1"))]
    TimeLimit {
        value: String,
        #[label("here")]
        span: SourceSpan,
    },

    /// Two landmarks on one cell.
    #[error("cell {cell} already has a name")]
    #[diagnostic(code(porl::shared_cell), help("a cell has at most one landmark name"))]
    SharedCell {
        cell: String,
        #[label("second name for {cell}")]
        span: SourceSpan,
        #[label("first name")]
        first: SourceSpan,
    },

    /// A cell outside its grid.
    #[error("cell ({x}, {y}) is outside grid `{grid}` ({width} x {height})")]
    #[diagnostic(
        code(porl::cell_out_of_grid),
        help("x runs 0..{max_x} (west to east) and y runs 0..{max_y} (south to north)")
    )]
    CellOutOfGrid {
        x: i64,
        y: i64,
        grid: String,
        width: u32,
        height: u32,
        max_x: i64,
        max_y: i64,
        #[label("not a cell of `{grid}`")]
        span: SourceSpan,
    },

    /// A grid that cannot be chosen.
    #[error("{message}")]
    #[diagnostic(code(porl::which_grid), help("{help}"))]
    WhichGrid {
        message: String,
        help: String,
        #[label("which grid?")]
        span: SourceSpan,
    },

    /// A grid that is empty or too large.
    #[error("grid size {width} x {height} is not allowed")]
    #[diagnostic(code(porl::grid_size), help("width and height must be 1 to 1000"))]
    GridSize {
        width: i64,
        height: i64,
        #[label("bad size")]
        span: SourceSpan,
    },

    /// An encoding that gives a cell a value outside the variable's range.
    #[error(
        "object `{object}` gives `{var}` the value {value} in cell {cell}, outside {lo}..{hi}"
    )]
    #[diagnostic(
        code(porl::encoded_out_of_range),
        help("widen the range of `{var}`, or change the expression")
    )]
    EncodedOutOfRange {
        object: String,
        var: String,
        value: i64,
        cell: String,
        lo: i64,
        hi: i64,
        #[label("{value} in cell {cell}")]
        span: SourceSpan,
    },

    /// An encoded variable that is not an integer range.
    #[error("`{var}` is not a range variable, so an object cannot encode it")]
    #[diagnostic(
        code(porl::encoded_not_range),
        help("declare it as `var {var} : LO..HI`")
    )]
    EncodedNotRange {
        var: String,
        #[label("not a range")]
        span: SourceSpan,
    },

    /// A variable encoded by two objects (or twice by one).
    #[error("`{var}` is encoded twice")]
    #[diagnostic(
        code(porl::var_in_two_objects),
        help("each variable belongs to at most one object")
    )]
    VarInTwoObjects {
        var: String,
        #[label("encoded again here")]
        span: SourceSpan,
        #[label("first encoded here")]
        first: SourceSpan,
    },

    /// `move` of something that is not an object.
    #[error("cannot move `{name}`: it is {what}, not an object")]
    #[diagnostic(
        code(porl::move_non_object),
        help("objects are `object NAME on GRID : …` and variables of a grid type (`var NAME : GRID`)")
    )]
    MoveNonObject {
        name: String,
        what: String,
        #[label("not an object")]
        span: SourceSpan,
    },

    /// `--set NAME=VALUE` for a name that is no const.
    #[error("`--set {name}=…` names no const of this domain")]
    #[diagnostic(code(porl::unknown_override), help("{help}"))]
    UnknownOverride {
        name: String,
        help: String,
        #[label("did you mean this const?")]
        span: Option<SourceSpan>,
    },

    /// A number where an integer is needed.
    #[error("{value} is not an integer")]
    #[diagnostic(
        code(porl::not_integer),
        help("sizes, coordinates, range bounds and encodings are integers")
    )]
    NotInteger {
        value: f64,
        #[label("an integer is needed here")]
        span: SourceSpan,
    },

    /// An integer at or past ±2^53, where `f64` arithmetic stops being
    /// exact: refused rather than rounded.
    #[error("an integer at or beyond 2^53 = 9,007,199,254,740,992 in magnitude, where porl no longer computes exactly (about {value:e})")]
    #[diagnostic(
        code(porl::integer_too_large),
        help("integer arithmetic (sizes, bounds, coordinates, encodings, assignments) is exact below 2^53; write a smaller number")
    )]
    IntegerTooLarge {
        value: f64,
        #[label("this integer is too large to be exact")]
        span: SourceSpan,
    },

    /// A division by zero in an expression.
    #[error("division by zero")]
    #[diagnostic(
        code(porl::division_by_zero),
        help("the right side of `/` or `%` is 0")
    )]
    DivisionByZero {
        #[label("this is 0")]
        span: SourceSpan,
    },

    /// `col` or `row` outside an object's encoding.
    #[error("`{word}` is only defined in an object's encoding")]
    #[diagnostic(
        code(porl::col_row_outside_encoding),
        help("`col` and `row` are the coordinates of the cell being encoded in `object NAME on GRID : VAR = EXPR`")
    )]
    ColRowOutsideEncoding {
        word: String,
        #[label("no cell here")]
        span: SourceSpan,
    },

    /// An outcome that leads to a state no cell encodes.
    #[error("action `{action}` can lead to an invalid state, e.g. from {state}")]
    #[diagnostic(
        code(porl::invalid_next_state),
        help("after the assignment, the values of object `{object}` match no cell of its grid")
    )]
    InvalidNextState {
        action: String,
        object: String,
        state: String,
        #[label("gives `{object}` values that no cell has")]
        span: SourceSpan,
    },

    /// The state checks were not run: the product is too large to enumerate.
    #[error("the state checks were skipped: {reason}")]
    #[diagnostic(code(porl::checks_skipped), severity(Warning), help("{help}"))]
    ChecksSkipped {
        reason: String,
        help: String,
        size: String,
        #[label("{size} states")]
        span: SourceSpan,
    },

    /// Expressions or conditions nested deeper than the parser allows.
    #[error("{what} nested more than {limit} deep")]
    #[diagnostic(
        code(porl::nesting_too_deep),
        help("brackets, `if` expressions, unary `-` and `!` count one level each; name parts of the expression with `const`, or simplify it")
    )]
    NestingTooDeep {
        what: String,
        limit: usize,
        #[label("more than {limit} levels deep")]
        span: SourceSpan,
    },

    /// The parser stopped at one of its own limits, such as the stack.
    #[error("the parser stopped: {message}")]
    #[diagnostic(
        code(porl::parser_limit),
        help("the thread parsing this file has too little stack for its nesting; nest less, or parse on a thread with more stack (2 MiB is enough for the nesting limit)")
    )]
    ParserLimit {
        message: String,
        #[label("here")]
        span: SourceSpan,
    },

    /// A domain without state variables.
    #[error("domain `{domain}` declares no variables")]
    #[diagnostic(
        code(porl::no_variables),
        help("declare the state with `var NAME : DOMAIN` (e.g. `var x : 0..9`)")
    )]
    NoVariables {
        domain: String,
        #[label("no `var` in this domain")]
        span: SourceSpan,
    },

    /// A domain without actions.
    #[error("domain `{domain}` declares no actions")]
    #[diagnostic(
        code(porl::no_actions),
        help("declare actions with `move OBJECT : DIRECTIONS` or `action NAME -> OUTCOME`")
    )]
    NoActions {
        domain: String,
        #[label("no `move` or `action` in this domain")]
        span: SourceSpan,
    },

    /// More variables than a state can hold.
    #[error("{count} variables, more than the limit of {limit}")]
    #[diagnostic(
        code(porl::too_many_variables),
        help("the decomposition records which variables an action changes in one 64-bit set, so a domain has at most {limit} variables")
    )]
    TooManyVariables {
        count: usize,
        limit: usize,
        #[label("variable {} of {count}", limit + 1)]
        span: SourceSpan,
    },

    /// A product of domains whose states do not fit a 64-bit index.
    #[error("the state space has {size} states, more than a 64-bit state index can hold")]
    #[diagnostic(
        code(porl::state_space_too_large),
        help("states are numbered 0 to 2^64 - 1 (18,446,744,073,709,551,615); make the domains smaller or use fewer variables")
    )]
    StateSpaceTooLarge {
        size: String,
        #[label("the product passes 2^64 here")]
        span: SourceSpan,
    },

    /// An encoded object whose lookup table, or whose evaluation in every
    /// cell, would be too large.
    #[error("object `{object}` needs {what}, more than the limit of {limit}")]
    #[diagnostic(
        code(porl::encoding_too_large),
        help("the lookup table has one entry per combination of the encoded variables' values, and each expression is evaluated in every cell: narrow the ranges to the values the cells use, and keep the expressions short")
    )]
    EncodingTooLarge {
        object: String,
        what: String,
        limit: String,
        label: String,
        #[label("{label}")]
        span: SourceSpan,
    },

    /// A number that is infinite or not a number.
    #[error("{what} is {value}, not a finite number")]
    #[diagnostic(
        code(porl::non_finite),
        help("rewards, probabilities and consts must be finite, and so must a step reward plus any other reward")
    )]
    NonFinite {
        what: String,
        value: f64,
        #[label("not finite")]
        span: Option<SourceSpan>,
    },

    /// Grids with more cells together than the front end builds.
    #[error("the grids have {total} cells together, more than the limit of {limit}")]
    #[diagnostic(
        code(porl::too_many_cells),
        help("each cell gets its moves and labels in memory; use fewer or smaller grids")
    )]
    TooManyCells {
        total: String,
        limit: String,
        #[label("this grid passes the limit")]
        span: SourceSpan,
    },

    /// Drawing start states at random found none.
    #[error("no start state found in {draws} random draws from the {size} states of the product")]
    #[diagnostic(
        code(porl::no_start_found),
        help("the start condition may hold in no valid, non-terminal state, or in too few of them to find by chance; a start that pins every variable is found without drawing")
    )]
    NoStartFound { draws: String, size: String },

    /// A domain file that cannot be read as text.
    #[error("cannot read {path}: {reason}")]
    #[diagnostic(
        code(porl::unreadable),
        help("a domain is a UTF-8 text file; check the path and its permissions")
    )]
    Unreadable { path: String, reason: String },

    /// The formatter's own check of its output failed.
    #[error("cannot format this file safely: {what}")]
    #[diagnostic(
        code(porl::format_failed),
        help("the file is left as it was; this is a bug in `porl fmt`: please report it with the file")
    )]
    FormatFailed { what: String },

    /// Rewards so large that adding them up over an episode overflows.
    #[error("{what} is {value:e}, more than {limit:e} in magnitude")]
    #[diagnostic(
        code(porl::reward_too_large),
        help("values add up rewards over many steps, and would overflow to infinity; scale the rewards down")
    )]
    RewardTooLarge {
        what: String,
        value: f64,
        limit: f64,
        #[label("too large")]
        span: Option<SourceSpan>,
    },
}

/// All the problems of one file, rendered together under the file's name.
/// At most [`MAX_SHOWN`] of them are kept: rendering one reads the source
/// up to its line, so thousands would take minutes.
#[derive(Clone, Debug, Error)]
#[error("{}", .title)]
pub struct Report {
    /// Boxed, so that a `Result<_, Report>` stays small.
    src: Box<NamedSource<String>>,
    /// The problems shown: the first [`MAX_SHOWN`].
    errors: Vec<Error>,
    /// "3 errors and 1 warning in `FILE`", counting those not shown.
    title: String,
    /// Where a label lies too far right to draw: `(line, column)`, 1-based.
    too_wide: Option<(usize, usize)>,
}

/// The most problems one report shows.
pub const MAX_SHOWN: usize = 100;

/// "; the first 100 are shown" when some are not.
fn shown(shown: usize, total: usize) -> String {
    if shown < total {
        format!("; the first {shown} are shown")
    } else {
        String::new()
    }
}

/// Labels past this byte column of their line are not drawn: the renderer
/// cannot pad past column 65,535 (and a tab counts four), so the source is
/// left out and the report says where the problem is instead.
const MAX_LABEL_COLUMN: usize = 10_000;

/// The first label of `errors` that ends past [`MAX_LABEL_COLUMN`], as a
/// 1-based `(line, column)` of its start.
fn too_wide(src: &str, errors: &[Error]) -> Option<(usize, usize)> {
    errors
        .iter()
        .flat_map(|e| e.labels().into_iter().flatten())
        .find_map(|label| {
            let start = label.offset().min(src.len());
            let end = (label.offset() + label.len()).min(src.len());
            let line_start = src.get(..start)?.rfind('\n').map_or(0, |i| i + 1);
            (end - line_start > MAX_LABEL_COLUMN).then(|| {
                let line = src.get(..start).map_or(0, |b| b.matches('\n').count()) + 1;
                (line, start - line_start + 1)
            })
        })
}

/// "1 error", "3 errors", "1 warning", "2 errors and 1 warning".
fn count(errors: &[Error]) -> String {
    let warnings = errors.iter().filter(|e| e.is_warning()).count();
    let plural = |n: usize, word: &str| match n {
        1 => format!("1 {word}"),
        n => format!("{n} {word}s"),
    };
    match (errors.len() - warnings, warnings) {
        (e, 0) => plural(e, "error"),
        (0, w) => plural(w, "warning"),
        (e, w) => format!("{} and {}", plural(e, "error"), plural(w, "warning")),
    }
}

impl Diagnostic for Report {
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        match self.too_wide {
            None => Some(&*self.src),
            Some(_) => None,
        }
    }

    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        let (line, column) = self.too_wide?;
        Some(Box::new(format!(
            "the source is not shown: a problem lies at line {line}, column {column}, \
             too far right to draw"
        )))
    }

    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn Diagnostic> + 'a>> {
        Some(Box::new(self.errors.iter().map(|e| e as &dyn Diagnostic)))
    }

    /// A report of warnings only is a warning.
    fn severity(&self) -> Option<Severity> {
        self.is_warning().then_some(Severity::Warning)
    }
}

impl Error {
    /// Whether this problem is a warning rather than an error.
    pub fn is_warning(&self) -> bool {
        self.severity() == Some(Severity::Warning)
    }
}

impl Report {
    /// Bundles the problems of one source file.
    pub fn new(file_name: &str, src: &str, mut errors: Vec<Error>) -> Report {
        let title = format!(
            "{} in `{file_name}`{}",
            count(&errors),
            shown(errors.len().min(MAX_SHOWN), errors.len())
        );
        errors.truncate(MAX_SHOWN);
        Report {
            src: Box::new(NamedSource::new(file_name, src.to_string())),
            too_wide: too_wide(src, &errors),
            errors,
            title,
        }
    }

    /// The individual problems, errors and warnings (the first
    /// [`MAX_SHOWN`]).
    pub fn errors(&self) -> &[Error] {
        &self.errors
    }

    /// Whether every problem in the report is a warning.
    pub fn is_warning(&self) -> bool {
        self.errors.iter().all(Error::is_warning)
    }
}

/// The candidate closest to `name`, if it is close enough to be a typo.
/// Names longer than `MAX_SUGGESTED` (32) characters get no suggestion, and
/// candidates whose length differs by more than the allowed distance are
/// skipped, so that many unknown names against many candidates stay cheap.
pub fn suggest<'c>(name: &str, candidates: impl Iterator<Item = &'c String>) -> Option<String> {
    let len = name.chars().count();
    if len > MAX_SUGGESTED {
        return None;
    }
    let limit = len.div_ceil(3);
    candidates
        .filter(|c| c.len().abs_diff(len) <= limit && c.len() <= 4 * MAX_SUGGESTED)
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.cmp(b.1)))
        .map(|(_, c)| c.clone())
}

/// The longest name [`suggest`] looks for a near miss of.
const MAX_SUGGESTED: usize = 32;

/// Levenshtein distance.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == cb {
                prev
            } else {
                1 + prev.min(row[j]).min(row[j + 1])
            };
            prev = cur;
        }
    }
    row[b.len()]
}

/// `13130000` as `13,130,000`.
pub fn group(n: u128) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (k, c) in s.chars().enumerate() {
        if k > 0 && (s.len() - k).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}
