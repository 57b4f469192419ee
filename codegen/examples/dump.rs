fn main() {
    let models = biped_codegen::read_models(std::path::Path::new("model")).unwrap();
    let t = std::time::Instant::now();
    let g = biped_codegen::generate_all(&models).unwrap();
    eprintln!("generated in {:?}", t.elapsed());
    println!("{}", g.expressions);
    for m in &g.models { eprintln!("{:?}", m.flops); }
    std::fs::write("/tmp/three_link.rs", &g.models[1].code).unwrap();
}
