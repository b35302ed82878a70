//! Baselines that porl is measured against. They are computed only where
//! they are reported (`porl stats`, `porl compile --hexq`), never as part
//! of the decomposition itself.

pub mod hexq;
