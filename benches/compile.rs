//! Compile speed: load + derive + simplify + CSE + emit, as the build script runs it, per
//! model. `cargo bench --bench compile`.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

fn compile(c: &mut Criterion) {
    let mut g = c.benchmark_group("compile");
    g.sample_size(10);
    for (name, file) in [
        ("fcm", "models/fcm.toml"),
        ("puma560", "models/puma560.toml"),
        ("panda", "models/panda.toml"),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        g.bench_function(name, |b| {
            b.iter(|| {
                let model = fcm_model::load_model(&path).expect("model loads");
                fcm_codegen::generate_model(&model, name)
                    .expect("derives")
                    .code
                    .len()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, compile);
criterion_main!(benches);
