//! Embeds the bundled domains (`../domains/*.dom`) in the extension, so
//! that `gymnasium.make("porl/NAME-v0")` needs no file beside the package.

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../domains");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("the repository's domains/ folder")
        .filter_map(|e| {
            let name = e.ok()?.file_name().into_string().ok()?;
            name.strip_suffix(".dom").map(str::to_string)
        })
        .collect();
    names.sort();
    let mut out = String::from("/// The bundled domains: (name, source), by name.\n");
    out.push_str("pub const BUNDLED: &[(&str, &str)] = &[\n");
    for name in &names {
        let path = dir.join(format!("{name}.dom"));
        println!("cargo:rerun-if-changed={}", path.display());
        let path = path.canonicalize().expect("a readable domain file");
        let _ = writeln!(
            out,
            "    ({name:?}, include_str!({:?})),",
            path.display().to_string()
        );
    }
    out.push_str("];\n");
    let dest = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("bundled.rs");
    std::fs::write(dest, out).expect("OUT_DIR is writable");
}
