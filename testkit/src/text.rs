//! What both generators write alike: comparisons (the library's
//! [`CmpOp`], with the `==` spelling of `=`), cells by coordinates, `in`
//! lists and the direction words of `move`.

use porl::model::CmpOp;

/// A comparison as a generator writes it: the library's operator, and for
/// `=` whether it is spelt `==` (the parser reads both as [`CmpOp::Eq`]).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Cmp {
    pub op: CmpOp,
    /// `==` rather than `=`; only with [`CmpOp::Eq`].
    pub doubled: bool,
}

impl Cmp {
    pub const EQ: Cmp = Cmp::new(CmpOp::Eq);
    pub const EQ_EQ: Cmp = Cmp {
        op: CmpOp::Eq,
        doubled: true,
    };
    pub const NE: Cmp = Cmp::new(CmpOp::Ne);
    pub const LT: Cmp = Cmp::new(CmpOp::Lt);
    pub const LE: Cmp = Cmp::new(CmpOp::Le);
    pub const GT: Cmp = Cmp::new(CmpOp::Gt);
    pub const GE: Cmp = Cmp::new(CmpOp::Ge);

    /// The comparisons of value names: `=`, `==`, `!=`.
    pub const EQUALITIES: [Cmp; 3] = [Cmp::EQ, Cmp::EQ_EQ, Cmp::NE];
    /// The comparisons of integers only: `<`, `<=`, `>`, `>=`.
    pub const ORDERS: [Cmp; 4] = [Cmp::LT, Cmp::LE, Cmp::GT, Cmp::GE];
    /// Every comparison: the equalities, then the orders.
    pub const ALL: [Cmp; 7] = [
        Cmp::EQ,
        Cmp::EQ_EQ,
        Cmp::NE,
        Cmp::LT,
        Cmp::LE,
        Cmp::GT,
        Cmp::GE,
    ];

    /// `op`, spelt as [`CmpOp::text`] spells it.
    pub const fn new(op: CmpOp) -> Cmp {
        Cmp { op, doubled: false }
    }

    /// The operator as written.
    pub fn text(self) -> &'static str {
        if self.doubled {
            "=="
        } else {
            self.op.text()
        }
    }

    /// The comparison that holds exactly where this one does not (`==`
    /// negates to `!=`, which negates to `=`).
    pub fn negated(self) -> Cmp {
        Cmp::new(self.op.negated())
    }

    /// Whether `a OP b`, as the library decides it.
    pub fn holds<T: PartialOrd>(self, a: T, b: T) -> bool {
        self.op.holds(a, b)
    }

    /// Whether it compares integers only (`<`, `<=`, `>`, `>=`): not `=`,
    /// `==` or `!=`, which compare values by name.
    pub fn is_order(self) -> bool {
        !matches!(self.op, CmpOp::Eq | CmpOp::Ne)
    }
}

/// `LHS OP RHS`.
pub fn compare(lhs: &str, cmp: Cmp, rhs: &str) -> String {
    format!("{lhs} {} {rhs}", cmp.text())
}

/// A cell by its coordinates, `(X, Y)`.
pub fn coords(x: u32, y: u32) -> String {
    format!("({x}, {y})")
}

/// `NAME in {A, B, …}`.
pub fn member(name: &str, values: &[String]) -> String {
    format!("{name} in {{{}}}", values.join(", "))
}

/// The words of each direction, canonical first, in the order north, east,
/// south, west.
pub const DIRECTIONS: [[&str; 2]; 4] = [
    ["north", "up"],
    ["east", "right"],
    ["south", "down"],
    ["west", "left"],
];
