//! `com_force_torque` through `Derivation::evaluate_with_link_forces`: gravity is one force
//! per link, `m_k g` at link `k`'s centre of mass, so feeding exactly those forces must give
//! `-G(q)` (`G` is the torque that holds the robot against gravity), for every model and
//! both formulations. Without link forces the same expressions are NaN, not a silent zero.

use std::path::Path;

use fcm_dynamics::{derive_model, DeriveOptions, Method};
use fcm_model::SplitMix64;

#[test]
fn gravity_is_the_torque_of_the_link_weights() {
    for file in [
        "../tests/models/fcm_paper.toml",
        "../tests/models/rrr_modified.toml",
        "../tests/models/stanford_like.toml",
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let model = fcm_model::load_model(&path).expect("model loads");
        let chain = &model.chain;
        let g = chain.gravity.map(|x| x.to_f64());
        let weights: Vec<[f64; 3]> = chain
            .links
            .iter()
            .map(|l| g.map(|gi| l.mass.to_f64() * gi))
            .collect();
        for method in [Method::Lagrangian, Method::Recursive] {
            let options = DeriveOptions {
                method,
                ..DeriveOptions::default()
            };
            let d = derive_model(&model, &options).expect("derives");
            let mut rng = SplitMix64::named(7, file);
            for _ in 0..50 {
                let q: Vec<f64> = (0..d.dof).map(|_| 3.0 * (2.0 * rng.unit() - 1.0)).collect();
                let zeros = vec![0.0; d.dof];
                let f = [0.0; 3];
                let gravity = d.evaluate(&d.gravity, &q, &zeros, &zeros, &f);
                let tau = d.evaluate_with_link_forces(
                    &d.com_force_torque,
                    &q,
                    &zeros,
                    &zeros,
                    &f,
                    &weights,
                );
                let scale = gravity.iter().fold(1.0f64, |m, x| m.max(x.abs()));
                for (t, gj) in tau.iter().zip(&gravity) {
                    assert!(
                        (t + gj).abs() <= 1e-12 * scale,
                        "{file} {method:?}: J^T (m g) = {tau:?}, G = {gravity:?}"
                    );
                }
                let unset = d.evaluate(&d.com_force_torque, &q, &zeros, &zeros, &f);
                // NaN wherever the torque depends on a link force at all
                assert!(
                    unset.iter().zip(&tau).all(|(u, t)| u.is_nan() || *t == 0.0),
                    "{unset:?}"
                );
                assert!(unset.iter().any(|x| x.is_nan()), "{unset:?}");
            }
        }
    }
}
