//! One 10 s experiment (SMC with the jet; PD without it) and the four paper experiments,
//! at 10 kHz, recording at models/scenarios.toml's 1 kHz output rate; the same experiment
//! recording every 10 kHz sample (as before the output rate existed); and, as the baseline
//! measured in the same run, the loop that `../shared/peers` times in C (RK4 at 10 kHz, PD
//! on the paper's trajectory evaluated at every stage, a 2 x 2 solve of SymPy's M, C, G)
//! written in Rust on the generated `forward_dynamics`, with nothing of the simulator
//! around it: no controller sampling, metrics, recording or external force.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use fcm_sim::scenario::{load_scenarios, RawExperiment, Scenario};

fn scenarios() -> Vec<Scenario> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/scenarios.toml");
    load_scenarios(&path, &RawExperiment::default()).expect("models/scenarios.toml loads")
}

/// The peers' C loop (`bench_pin.cpp`, `simulate`): 100,000 RK4 steps of 0.1 ms, the PD law
/// `90000 e + 600 de` on `(0.1 sin pi t, 0.1 cos pi t)` at every stage; the final state.
fn bare_loop() -> [f64; 4] {
    use fcm_runtime::model;
    const DT: f64 = 1e-4;
    let w = std::f64::consts::PI;
    let f = |t: f64, x: &[f64; 4]| -> [f64; 4] {
        let (s, c) = (w * t).sin_cos();
        let tau = [
            90000.0 * (0.1 * s - x[0]) + 600.0 * (0.1 * w * c - x[2]),
            90000.0 * (0.1 * c - x[1]) + 600.0 * (-0.1 * w * s - x[3]),
        ];
        let a = model::forward_dynamics(&[x[0], x[1]], &[x[2], x[3]], &tau);
        [x[2], x[3], a[0], a[1]]
    };
    let mut x = [0.0, 0.1, 0.1 * w, 0.0];
    for k in 0..100_000 {
        let t = f64::from(k) * DT;
        let k1 = f(t, &x);
        let k2 = f(
            t + 0.5 * DT,
            &std::array::from_fn(|i| x[i] + 0.5 * DT * k1[i]),
        );
        let k3 = f(
            t + 0.5 * DT,
            &std::array::from_fn(|i| x[i] + 0.5 * DT * k2[i]),
        );
        let k4 = f(t + DT, &std::array::from_fn(|i| x[i] + DT * k3[i]));
        x = std::array::from_fn(|i| x[i] + DT / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    x
}

fn bench(c: &mut Criterion) {
    // the peers' runs all end here (../shared/peers/README.md): e2 = 5.967322e-5 rad
    let x = bare_loop();
    let e2 = 0.1 * (std::f64::consts::PI * 10.0).cos() - x[1];
    assert!(
        (e2 - 5.967322e-5).abs() < 1e-11,
        "the bare loop ends at e2 = {e2}"
    );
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
    // the experiment closest to the peers' C loop: PD on the links, no jet
    let pd = all.iter().find(|s| s.name == "pd").unwrap().clone();
    g.bench_function("pd 10 s at 10 kHz", |b| {
        b.iter(|| black_box(pd.run(|_| {}).unwrap()))
    });
    g.bench_function("baseline: the peers' C loop in Rust, 10 s at 10 kHz", |b| {
        b.iter(|| black_box(bare_loop()))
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
