//! One 10 s experiment (SMC with the jet) and the four paper experiments, at 10 kHz,
//! recording at models/scenarios.toml's 1 kHz output rate; and the same experiment
//! recording every 10 kHz sample (as before the output rate existed), as the baseline.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use fcm_sim::scenario::{load_scenarios, RawExperiment, Scenario};

fn scenarios() -> Vec<Scenario> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/scenarios.toml");
    load_scenarios(&path, &RawExperiment::default()).expect("models/scenarios.toml loads")
}

fn bench(c: &mut Criterion) {
    let all = scenarios();
    let smc_jet = all.iter().find(|s| s.name == "smc_jet").unwrap().clone();
    let paper: Vec<Scenario> = all
        .iter()
        .filter(|s| ["pd", "pd_jet", "smc", "smc_jet"].contains(&s.name.as_str()))
        .cloned()
        .collect();
    assert_eq!(paper.len(), 4);
    let mut g = c.benchmark_group("simulate");
    g.sample_size(10);
    g.bench_function("smc_jet 10 s at 10 kHz", |b| {
        b.iter(|| black_box(smc_jet.run(|_| {}).unwrap()))
    });
    let mut every_sample = smc_jet.clone();
    every_sample.settings.record_every = 1;
    g.bench_function("smc_jet 10 s at 10 kHz, recording every sample", |b| {
        b.iter(|| black_box(every_sample.run(|_| {}).unwrap()))
    });
    g.bench_function("four paper experiments, 10 s at 10 kHz, one thread", |b| {
        b.iter(|| {
            for s in &paper {
                black_box(s.run(|_| {}).unwrap());
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
