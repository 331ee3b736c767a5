//! Run speed of every generated function per model, next to the in-repo numeric baseline
//! (`fcm-reference`: recursive Newton-Euler and composite-rigid-body on nalgebra) measured in
//! the same run, so that the ratio is meaningful on a noisy machine.
//!
//! `cargo bench --bench dynamics`; criterion prints the median of each, and the groups are
//! named `<model>/<function>`.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use fcm_reference::{self as reference, RefModel};

/// 64 fixed pseudo-random states cycled through, as the Pinocchio harness in
/// ../shared/peers does (splitmix64, so the states are the same on every run).
fn states<const N: usize>(seed: u64) -> Vec<([f64; N], [f64; N], [f64; N])> {
    let mut rng = fcm_model::SplitMix64::new(seed);
    let mut next = move || rng.unit() * 2.0 - 1.0;
    (0..64)
        .map(|_| {
            let q = std::array::from_fn(|_| std::f64::consts::PI * next());
            let qd = std::array::from_fn(|_| 2.0 * next());
            let qdd = std::array::from_fn(|_| 5.0 * next());
            (q, qd, qdd)
        })
        .collect()
}

fn reference_model(file: &str) -> RefModel {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let model = fcm_model::load_model(&path).expect("model loads");
    RefModel::new(&model.chain)
}

macro_rules! bench_model {
    ($c:expr, $module:ident, $file:literal) => {{
        use fcm_test_models::$module as generated;
        const N: usize = generated::DOF;
        let s = states::<N>(0x5EED);
        let r = reference_model($file);
        let name = stringify!($module);
        let mut g = $c.benchmark_group(name);
        let mut i = 0usize;
        let mut pick = move || {
            i = (i + 1) & 63;
            i
        };
        g.bench_function("mass_matrix", |b| {
            b.iter(|| generated::mass_matrix(black_box(&s[pick()].0)))
        });
        g.bench_function("coriolis_matrix", |b| {
            b.iter(|| {
                let k = pick();
                generated::coriolis_matrix(black_box(&s[k].0), black_box(&s[k].1))
            })
        });
        g.bench_function("gravity", |b| {
            b.iter(|| generated::gravity(black_box(&s[pick()].0)))
        });
        g.bench_function("mass_coriolis_gravity", |b| {
            b.iter(|| {
                let k = pick();
                generated::mass_coriolis_gravity(black_box(&s[k].0), black_box(&s[k].1))
            })
        });
        g.bench_function("inverse_dynamics", |b| {
            b.iter(|| {
                let k = pick();
                generated::inverse_dynamics(
                    black_box(&s[k].0),
                    black_box(&s[k].1),
                    black_box(&s[k].2),
                )
            })
        });
        g.bench_function("coriolis_torque", |b| {
            b.iter(|| {
                let k = pick();
                generated::coriolis_torque(black_box(&s[k].0), black_box(&s[k].1))
            })
        });
        g.bench_function("mass_matrix_and_bias", |b| {
            b.iter(|| {
                let k = pick();
                generated::mass_matrix_and_bias(black_box(&s[k].0), black_box(&s[k].1))
            })
        });
        g.bench_function("potential_energy", |b| {
            b.iter(|| generated::potential_energy(black_box(&s[pick()].0)))
        });
        g.bench_function("tool_position", |b| {
            b.iter(|| generated::tool_position(black_box(&s[pick()].0)))
        });
        g.bench_function("tool_axis", |b| {
            b.iter(|| generated::tool_axis(black_box(&s[pick()].0)))
        });
        g.bench_function("tool_jacobian", |b| {
            b.iter(|| generated::tool_jacobian(black_box(&s[pick()].0)))
        });
        let force = [120.0, -35.0, 60.0];
        g.bench_function("tool_force_torque", |b| {
            b.iter(|| generated::tool_force_torque(black_box(&s[pick()].0), black_box(&force)))
        });
        let link_forces = [[15.0; 3]; N];
        g.bench_function("com_force_torque", |b| {
            b.iter(|| generated::com_force_torque(black_box(&s[pick()].0), black_box(&link_forces)))
        });
        g.bench_function("baseline_rnea", |b| {
            b.iter(|| {
                let k = pick();
                reference::rnea(
                    &r,
                    black_box(&s[k].0),
                    black_box(&s[k].1),
                    black_box(&s[k].2),
                )
            })
        });
        g.bench_function("baseline_crba", |b| {
            b.iter(|| reference::crba(&r, black_box(&s[pick()].0)))
        });
        g.finish();
    }};
}

fn dynamics(c: &mut Criterion) {
    bench_model!(c, fcm, "models/fcm.toml");
    bench_model!(c, puma560, "models/puma560.toml");
    bench_model!(c, panda, "models/panda.toml");
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
