//! What the benchmarks share: the bundled breakfast, compiled.

/// `domains/breakfast.dom`, compiled.
pub fn breakfast() -> porl::model::Compiled {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/domains/breakfast.dom");
    let src = std::fs::read_to_string(path).expect("domains/breakfast.dom");
    porl::compile(path, &src, &[]).expect("breakfast compiles")
}
