//! Physical properties of the generated equations of every test model, on random states:
//! `M` symmetric positive definite, `Mdot - 2C` skew-symmetric (numerically and exactly in the
//! symbolic derivation), `G = dP/dq`, energy conservation of the free motion, and the kinetic
//! energy `1/2 qd^T M qd` against the reference's link-velocity formula.

mod common;

/// Random states per model.
const STATES: usize = 200;

macro_rules! physics {
    ($($model:ident),* $(,)?) => {$(
        mod $model {
            use super::common::{self, to_dmatrix, Rng};
            use super::STATES;
            use fcm_test_models::$model as generated;

            const NAME: &str = stringify!($model);
            const N: usize = generated::DOF;

            fn positions(rng: &mut Rng) -> [f64; N] {
                rng.joint_positions(&generated::JOINT_LIMITS, &generated::JOINT_KINDS.map(|k| k == fcm_runtime::JointKind::Revolute))
            }

            #[test]
            fn mass_matrix_is_symmetric_positive_definite() {
                let mut rng = Rng::new(1, NAME);
                let mut smallest = f64::INFINITY;
                for _ in 0..STATES {
                    let q = positions(&mut rng);
                    let m = to_dmatrix(&generated::mass_matrix(&q));
                    assert_eq!(m, m.transpose(), "{NAME}: M not symmetric at q = {q:?}");
                    assert!(
                        m.clone().cholesky().is_some(),
                        "{NAME}: Cholesky of M fails at q = {q:?}: M = {m}"
                    );
                    let min = m.symmetric_eigenvalues().min();
                    assert!(min > 0.0, "{NAME}: smallest eigenvalue of M is {min:e} at q = {q:?}");
                    smallest = smallest.min(min);
                }
                println!("{NAME}: smallest eigenvalue of M over {STATES} states: {smallest:.6e}");
            }

            /// `Mdot - 2C` with `Mdot = sum_k dM/dq_k qd_k` from the reference's exact
            /// derivatives and `C` from the generated code.
            #[test]
            fn mdot_minus_two_c_is_skew_symmetric() {
                let r = common::reference(NAME);
                let mut rng = Rng::new(2, NAME);
                let mut worst = 0.0f64;
                for _ in 0..STATES {
                    let q = positions(&mut rng);
                    let qd: [f64; N] = rng.array(-2.0, 2.0);
                    let dm = fcm_reference::mass_matrix_derivatives(&r, &q);
                    let mdot = dm
                        .iter()
                        .zip(&qd)
                        .fold(nalgebra::DMatrix::zeros(N, N), |acc, (d, v)| acc + d * *v);
                    let c = to_dmatrix(&generated::coriolis_matrix(&q, &qd));
                    let n = &mdot - 2.0 * &c;
                    let scale = mdot.amax().max(2.0 * c.amax()).max(1e-300);
                    let err = (&n + n.transpose()).amax() / scale;
                    assert!(
                        err <= 1e-10,
                        "{NAME}: Mdot - 2C not skew-symmetric: |N + N^T| / scale = {err:e} at q = {q:?}, qd = {qd:?}"
                    );
                    worst = worst.max(err);
                }
                println!("{NAME}: largest |N + N^T| / max|entry| over {STATES} states: {worst:.3e}");
            }

            /// The exact statement, in the symbolic derivation the code is generated from.
            #[test]
            fn mdot_minus_two_c_is_symbolically_skew_symmetric() {
                use fcm_dynamics::{derive, DeriveOptions, Method};
                use fcm_symbolic::{Number, Simplifier};
                let chain = common::chain(NAME);
                if chain.dof() > 3 {
                    // Long chains are derived recursively, with intermediate quantities kept as
                    // opaque temporaries: Mdot - 2C is then skew as a function (checked
                    // numerically above) but not term by term, so the exact statement is
                    // made on the fully expanded Lagrangian form of the short chains.
                    return;
                }
                // Angle offsets stay symbols, so that the identity holds exactly (folded into
                // floats, cos(0.25) and sin(0.25) would leave rounding residue).
                let options = DeriveOptions {
                    fold_angles: false,
                    method: Method::Lagrangian,
                    ..DeriveOptions::default()
                };
                let mut d = derive(&chain, &options);
                let n = d.dof;
                assert_eq!(n, N);
                let mut simplifier = Simplifier::new();
                let ar = &mut d.arena;
                let qd: Vec<_> = d.symbols.qd.iter().map(|&v| ar.var(v)).collect();
                let mut skew = vec![vec![ar.int(0); n]; n];
                for i in 0..n {
                    for j in 0..n {
                        let mut mdot = ar.int(0);
                        for (k, &qk) in d.symbols.q.iter().enumerate() {
                            let dm = ar.diff(d.mass_matrix[i][j], qk);
                            let term = ar.mul(dm, qd[k]);
                            mdot = ar.add(mdot, term);
                        }
                        let two_c = ar.scale(d.coriolis_matrix[i][j], Number::int(2));
                        skew[i][j] = ar.sub(mdot, two_c);
                    }
                }
                // The residual of every pair, and its size at a random state relative to the
                // size of N there (for the failure message: exact zero is what is asserted).
                let mut rng = Rng::new(6, NAME);
                let q = positions(&mut rng);
                let qdv: [f64; N] = rng.array(-2.0, 2.0);
                let value = |v: fcm_symbolic::Var| {
                    let k = d.symbols.q.iter().position(|&x| x == v);
                    let l = d.symbols.qd.iter().position(|&x| x == v);
                    match (k, l) {
                        (Some(k), _) => q[k],
                        (_, Some(l)) => qdv[l],
                        _ => f64::NAN,
                    }
                };
                let all: Vec<_> = skew.iter().flatten().copied().collect();
                let n_scale = common::max_abs(&ar.eval(&all, &value)).max(1e-300);
                let mut failures = Vec::new();
                for i in 0..n {
                    for j in 0..=i {
                        let sum = ar.add(skew[i][j], skew[j][i]);
                        let s = simplifier.simplify(ar, sum);
                        if !ar.is_zero(s) {
                            let size = ar.eval(&[s], &value)[0].abs() / n_scale;
                            failures.push(format!(
                                "{NAME}: N[{i}][{j}] + N[{j}][{i}] simplifies to {} instead of 0 \
                                 (|value| / max|N| = {size:.2e} at q = {q:?}, qd = {qdv:?})",
                                ar.display(s)
                            ));
                        }
                    }
                }
                assert!(failures.is_empty(), "{}", failures.join("\n"));
            }

            /// `G` against central differences of the generated potential energy, within
            /// an absolute and a relative tolerance: central differences carry an absolute
            /// rounding error of about `eps |P| / h` (here ~1e-9), which no tolerance
            /// relative to a vanishing `G` (fcm: `G2 ~ cos q2`) can absorb.
            #[test]
            fn gravity_is_gradient_of_potential_energy() {
                let mut rng = Rng::new(3, NAME);
                let h = 1e-6;
                let qs: Vec<[f64; N]> = (0..STATES).map(|_| positions(&mut rng)).collect();
                let p_scale = qs
                    .iter()
                    .map(|q| generated::potential_energy(q).abs())
                    .fold(1.0, f64::max);
                // 64 roundings of |P| over the step 2h, doubled: far above what occurs,
                // far below any error in G
                let absolute = 64.0 * f64::EPSILON * p_scale / h;
                let relative = 1e-7;
                let (mut worst, mut worst_plain) = (0.0f64, 0.0f64);
                for q in &qs {
                    let g = generated::gravity(q);
                    let fd: [f64; N] = std::array::from_fn(|k| {
                        let (mut plus, mut minus) = (*q, *q);
                        plus[k] += h;
                        minus[k] -= h;
                        (generated::potential_energy(&plus)
                            - generated::potential_energy(&minus))
                            / (2.0 * h)
                    });
                    let plain = common::rel_err(&fd, &g);
                    let tol = absolute + relative * common::max_abs(&g);
                    let diff = plain * common::max_abs(&g).max(1e-300);
                    assert!(
                        diff <= tol,
                        "{NAME}: G = {g:?} but central differences of P give {fd:?} (difference {diff:e} > {tol:e}) at q = {q:?}"
                    );
                    worst = worst.max(diff / tol);
                    worst_plain = worst_plain.max(plain);
                }
                println!(
                    "{NAME}: largest error of G vs dP/dq (h = {h:e}) as a fraction of the tolerance {absolute:.1e} + {relative:e} |G|: {worst:.3} (plain max|fd-G|/max|G|: {worst_plain:.3e})"
                );
            }

            /// Free motion (tau = 0) with RK4 conserves `E = 1/2 qd^T M qd + P`.
            #[test]
            fn free_motion_conserves_energy() {
                const DT: f64 = 1e-4;
                const DURATION: f64 = 5.0;
                let mut rng = Rng::new(4, NAME);
                let mut q = positions(&mut rng);
                let mut qd: [f64; N] = rng.array(-1.0, 1.0);
                let acceleration = |q: &[f64; N], qd: &[f64; N]| -> [f64; N] {
                    let (m, c, g) = generated::mass_coriolis_gravity(q, qd);
                    let rhs: [f64; N] = std::array::from_fn(|i| {
                        -g[i] - (0..N).map(|j| c[i][j] * qd[j]).sum::<f64>()
                    });
                    fcm_runtime::dynamics::solve_spd(&m, &rhs)
                        .unwrap_or_else(|| panic!("{NAME}: M not positive definite at q = {q:?}"))
                };
                let kinetic = |q: &[f64; N], qd: &[f64; N]| {
                    0.5 * common::quadratic_form(qd, &generated::mass_matrix(q), qd)
                };
                let energy =
                    |q: &[f64; N], qd: &[f64; N]| kinetic(q, qd) + generated::potential_energy(q);
                let (q0, qd0) = (q, qd);
                let e0 = energy(&q, &qd);
                let scale = e0.abs().max(kinetic(&q, &qd));
                let steps = (DURATION / DT).round() as usize;
                let mut worst = 0.0f64;
                let start = std::time::Instant::now();
                for step in 1..=steps {
                    let x = fcm_runtime::integrate::rk4_step(
                        &mut |_, x: &[[f64; N]; 2]| [x[1], acceleration(&x[0], &x[1])],
                        0.0,
                        &[q, qd],
                        DT,
                    );
                    (q, qd) = (x[0], x[1]);
                    let drift = (energy(&q, &qd) - e0).abs() / scale;
                    assert!(
                        drift <= 1e-8,
                        "{NAME}: energy drift {drift:e} at t = {:.4} s (E0 = {e0}, q = {q:?}, qd = {qd:?}; start q = {q0:?}, qd = {qd0:?})",
                        step as f64 * DT
                    );
                    worst = worst.max(drift);
                }
                println!(
                    "{NAME}: free motion over {DURATION} s, dt = {DT:e} ({steps} RK4 steps, {:.2} s): E0 = {e0:.6} J, largest |E - E0| / {scale:.4} J = {worst:.3e}; final q = {q:?}",
                    start.elapsed().as_secs_f64()
                );
            }

            /// `1/2 qd^T M qd` (generated) against the reference's kinetic energy from the link
            /// velocities.
            #[test]
            fn kinetic_energy_matches_link_velocities() {
                let r = common::reference(NAME);
                let mut rng = Rng::new(5, NAME);
                let mut worst = 0.0f64;
                for _ in 0..STATES {
                    let q = positions(&mut rng);
                    let qd: [f64; N] = rng.array(-2.0, 2.0);
                    let t = 0.5 * common::quadratic_form(&qd, &generated::mass_matrix(&q), &qd);
                    let t_ref = fcm_reference::kinetic_energy(&r, &q, &qd);
                    let err = common::rel_err(&[t], &[t_ref]);
                    assert!(
                        err <= 1e-12,
                        "{NAME}: 1/2 qd^T M qd = {t:e} but the reference gives {t_ref:e} (relative error {err:e}) at q = {q:?}, qd = {qd:?}"
                    );
                    worst = worst.max(err);
                }
                println!("{NAME}: largest relative error of the kinetic energy: {worst:.3e}");
            }
        }
    )*};
}

fcm_test_models::checked_models!(physics);
