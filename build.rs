//! Regenerates `generated/` from `model/*.toml` when the `regenerate` feature is on
//! (the default). With it off the committed `generated/` code is compiled as it is.

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=model");
    println!("cargo::rerun-if-changed=codegen/src");
    #[cfg(feature = "regenerate")]
    regenerate();
}

#[cfg(feature = "regenerate")]
fn regenerate() {
    use std::path::Path;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // All Symbolica work happens on this, the build script's only thread.
    let result = biped_codegen::read_models(&root.join("model"))
        .and_then(|models| biped_codegen::generate_all(&models))
        .and_then(|g| biped_codegen::write(&g, &root.join("generated")));
    match result {
        Ok(written) => {
            for p in written {
                println!("cargo::warning=regenerated {}", p.display());
            }
        }
        Err(e) => {
            println!("cargo::error={e}");
            std::process::exit(1);
        }
    }
}
