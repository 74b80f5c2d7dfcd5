//! The shaders without a GPU: every WGSL file validates with naga, and the WGSL structs shared
//! with Rust have the same members, offsets and sizes as the `#[repr(C)]` structs.

use crashsweep::gpu::shader::{
    kernel_source, struct_layout, validate_wgsl, MemberLayout, SHADER_FILES,
};
use crashsweep::model::layout::FieldLayout;
use crashsweep::model::{Outputs, Params};

fn check(name: &str, rust: &[FieldLayout], rust_size: usize) {
    let module = validate_wgsl(&kernel_source()).unwrap_or_else(|e| panic!("{e}"));
    let (members, span) =
        struct_layout(&module, name).unwrap_or_else(|| panic!("no struct {name} in the WGSL"));
    let wgsl: Vec<MemberLayout> = members;
    let rust: Vec<MemberLayout> = rust
        .iter()
        .map(|f| MemberLayout {
            name: f.name.to_string(),
            offset: f.offset as u32,
            size: f.size as u32,
        })
        .collect();
    for (i, (w, r)) in wgsl.iter().zip(&rust).enumerate() {
        assert_eq!(w, r, "{name} member {i}: WGSL {w:?} vs Rust {r:?}");
    }
    assert_eq!(
        wgsl.len(),
        rust.len(),
        "{name}: WGSL has {} members, Rust {}",
        wgsl.len(),
        rust.len()
    );
    assert_eq!(span as usize, rust_size, "{name}: struct size");
}

#[test]
fn params_layout_matches_rust() {
    check("Params", Params::FIELDS, std::mem::size_of::<Params>());
}

#[test]
fn outputs_layout_matches_rust() {
    check("Outputs", Outputs::FIELDS, std::mem::size_of::<Outputs>());
}

#[test]
fn every_shader_validates() {
    // The assembled kernel validates; and a syntax error in any file is reported with that
    // file's name and line (the files are assembled into one module).
    validate_wgsl(&kernel_source()).unwrap_or_else(|e| panic!("{e}"));
    for (name, text) in SHADER_FILES {
        // The file's first line (a comment) becomes a syntax error; no line moves.
        let first = text.lines().next().unwrap();
        let broken = text.replacen(first, "fn broken( {", 1);
        let src = kernel_source().replace(
            &format!("// ---- {name} ----\n{text}"),
            &format!("// ---- {name} ----\n{broken}"),
        );
        assert_ne!(src, kernel_source(), "{name}");
        let err = validate_wgsl(&src).unwrap_err();
        assert!(
            err.contains(&format!("shaders/{name}:1:")),
            "{name}: the error should point at its line 1: {err}"
        );
    }
}

#[test]
fn a_broken_shader_is_reported_with_its_file_and_line() {
    let src = kernel_source().replace(
        "fn wheel_slip(vx: f32, omega: f32) -> f32 {",
        "fn wheel_slip(vx: f32, omega: f32) -> f32 { let broken: u32 = 1.5;",
    );
    let err = validate_wgsl(&src).unwrap_err();
    assert!(err.contains("shaders/tyre.wgsl"), "{err}");
}

#[test]
fn model_files_have_their_shader_mirror() {
    // One model, two implementations: each file of src/model has a WGSL twin (layout.rs, the
    // Rust-only layout macro, derive.rs, the host-side parameter derivations whose results
    // the shaders receive in Params, and method.rs, the method descriptor the host reads and
    // hands the shaders as pipeline constants, excepted).
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/model");
    for entry in std::fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().to_string();
        let stem = name.trim_end_matches(".rs");
        if ["mod", "layout", "derive", "method"].contains(&stem) {
            continue;
        }
        let wgsl = format!("{stem}.wgsl");
        assert!(
            SHADER_FILES.iter().any(|(f, _)| *f == wgsl),
            "src/model/{name} has no shaders/{wgsl}"
        );
    }
}
