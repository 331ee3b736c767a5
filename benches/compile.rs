//! Compile speed: load + derive + simplify + CSE + emit, as the build script runs it, per
//! model. `cargo bench --bench compile`.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

fn compile(c: &mut Criterion) {
    let mut g = c.benchmark_group("compile");
    g.sample_size(10);
    for (name, file, tip) in [
        ("fcm", "models/fcm.toml", None),
        ("puma560", "models/puma560.toml", None),
        ("panda", "models/panda.toml", None),
        (
            "ur5_urdf",
            "tests/fixtures/urdf/ur5_robot.urdf",
            Some("tool0"),
        ),
        (
            "panda_urdf",
            "tests/fixtures/urdf/panda.urdf",
            Some("panda_hand"),
        ),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let options = fcm_model::LoadOptions {
            tip: tip.map(str::to_string),
            ..fcm_model::LoadOptions::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                let model = fcm_model::load_model_with(&path, &options).expect("model loads");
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
