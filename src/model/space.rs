//! The state space: mixed-radix indexing over the product of the variables,
//! first variable most significant, and validity of encoded objects.

use strength_reduce::StrengthReducedU64;

use super::types::{Cond, Model, Placement, Value};

/// A state: its mixed-radix index over the full product of the variables.
pub type State = u64;

/// Mixed-radix indexing of the product of the variables.
#[derive(Clone, Debug)]
pub struct Space {
    radix: Vec<u64>,
    stride: Vec<u64>,
    /// Division by a stride or a radix, without a hardware divide.
    fast_stride: Vec<StrengthReducedU64>,
    fast_radix: Vec<StrengthReducedU64>,
    len: u128,
}

impl Space {
    /// The product space of `model`'s variables.
    pub fn new(model: &Model) -> Space {
        let radix: Vec<u64> = model.vars.iter().map(|v| v.labels.len() as u64).collect();
        Space::from_radix(radix)
    }

    /// A product space with these domain sizes. The front end refuses a
    /// product above `u64::MAX` (`porl::state_space_too_large`), so for a
    /// lowered model no stride saturates; for any other input the length
    /// saturates at `u128::MAX` rather than wrap.
    pub fn from_radix(radix: Vec<u64>) -> Space {
        let mut stride = vec![0u64; radix.len()];
        let mut len: u128 = 1;
        for i in (0..radix.len()).rev() {
            stride[i] = u64::try_from(len).unwrap_or(u64::MAX);
            len = len.saturating_mul(radix[i] as u128);
        }
        let fast = |v: &u64| StrengthReducedU64::new((*v).max(1));
        Space {
            fast_stride: stride.iter().map(fast).collect(),
            fast_radix: radix.iter().map(fast).collect(),
            radix,
            stride,
            len,
        }
    }

    /// Size of the full product (valid or not).
    pub fn len(&self) -> u128 {
        self.len
    }

    /// Whether the product is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of variables.
    pub fn vars(&self) -> usize {
        self.radix.len()
    }

    /// Domain size of variable `i`.
    pub fn radix(&self, i: usize) -> u64 {
        self.radix[i]
    }

    /// Stride of variable `i` in the index.
    pub fn stride(&self, i: usize) -> u64 {
        self.stride[i]
    }

    /// The value of variable `i` in `state`.
    #[inline]
    pub fn get(&self, state: State, i: usize) -> Value {
        ((state / self.fast_stride[i]) % self.fast_radix[i]) as Value
    }

    /// `state` with variable `i` set to `value`.
    #[inline]
    pub fn set(&self, state: State, i: usize, value: Value) -> State {
        let old = self.get(state, i) as u64;
        state - old * self.stride[i] + value as u64 * self.stride[i]
    }

    /// All values of `state`, into `out` (one per variable).
    #[inline]
    pub fn decode(&self, state: State, out: &mut [Value]) {
        let mut q = state;
        for i in (0..self.radix.len()).rev() {
            let (div, rem) = StrengthReducedU64::div_rem(q, self.fast_radix[i]);
            out[i] = rem as Value;
            q = div;
        }
    }

    /// All values of `state` as a new vector.
    pub fn values(&self, state: State) -> Vec<Value> {
        let mut out = vec![0; self.radix.len()];
        self.decode(state, &mut out);
        out
    }

    /// The index of these values.
    #[inline]
    pub fn encode(&self, values: &[Value]) -> State {
        values
            .iter()
            .zip(&self.stride)
            .map(|(&v, &s)| v as u64 * s)
            .sum()
    }
}

/// Anything that can report the value of a variable: a decoded slice or a
/// packed state.
pub trait Values {
    fn value(&self, var: usize) -> Value;
}

impl Values for [Value] {
    fn value(&self, var: usize) -> Value {
        self[var]
    }
}

impl Values for Vec<Value> {
    fn value(&self, var: usize) -> Value {
        self[var]
    }
}

/// A packed state read through its space.
pub struct Packed<'a> {
    pub space: &'a Space,
    pub state: State,
}

impl Values for Packed<'_> {
    #[inline]
    fn value(&self, var: usize) -> Value {
        self.space.get(self.state, var)
    }
}

impl Cond {
    /// Whether the condition holds on these values.
    pub fn eval<V: Values + ?Sized>(&self, model: &Model, values: &V) -> bool {
        match self {
            Cond::True => true,
            Cond::Cmp { var, op, value } => op.holds(values.value(*var), *value),
            Cond::In { var, values: set } => set.contains(&values.value(*var)),
            Cond::At { object, cell } => model.object_cell(*object, values) == Some(*cell),
            Cond::And(cs) => cs.iter().all(|c| c.eval(model, values)),
            Cond::Or(cs) => cs.iter().any(|c| c.eval(model, values)),
            Cond::Not(c) => !c.eval(model, values),
        }
    }
}

impl Cond {
    /// The number of nodes of the condition: what one evaluation costs, at
    /// most. (Recursion is bounded by the front end's nesting limit.)
    pub fn size(&self) -> u64 {
        match self {
            Cond::True | Cond::Cmp { .. } | Cond::At { .. } => 1,
            Cond::In { values, .. } => 1 + values.len() as u64 / 8,
            Cond::And(cs) | Cond::Or(cs) => 1 + cs.iter().map(Cond::size).sum::<u64>(),
            Cond::Not(c) => 1 + c.size(),
        }
    }
}

impl Model {
    /// The cell an object stands on, or `None` when it is off the grid (an
    /// extra value such as the stomach) or the encoding matches no cell.
    pub fn object_cell<V: Values + ?Sized>(&self, object: usize, values: &V) -> Option<u32> {
        let obj = &self.objects[object];
        match &obj.placement {
            Placement::CellVar { var } => {
                let v = values.value(*var);
                (v < self.grids[obj.grid].cells()).then_some(v)
            }
            Placement::Encoded { vars, codes } => codes
                .iter()
                .position(|code| {
                    code.iter()
                        .zip(vars)
                        .all(|(&c, &var)| values.value(var) == c)
                })
                .map(|c| c as u32),
        }
    }

    /// The integer (for a range variable) or label of a value.
    pub fn label(&self, var: usize, value: Value) -> &str {
        &self.vars[var].labels[value as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixed_radix_first_variable_most_significant() {
        let space = Space::from_radix(vec![3, 4, 5]);
        assert_eq!(space.len(), 60);
        assert_eq!(space.encode(&[1, 2, 3]), 20 + 2 * 5 + 3);
        let s = space.encode(&[2, 3, 4]);
        assert_eq!(space.values(s), vec![2, 3, 4]);
        assert_eq!(space.get(space.set(s, 1, 0), 1), 0);
        assert_eq!(space.values(space.set(s, 1, 0)), vec![2, 0, 4]);
    }
}
