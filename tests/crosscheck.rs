//! The generated code of every test model against the independent numeric reference
//! (`fcm-reference`: RNEA, CRBA, Christoffel symbols by dual numbers, explicit kinematics), in
//! `f64` and in `f32`, on random states inside the joint limits.
//!
//! Run with `cargo test --test crosscheck -- --nocapture` to see the table of the largest
//! errors per model and function.

mod common;

use common::{max_abs, rel_err, State};

/// Random states per model.
const STATES: usize = 1000;
/// Largest relative error accepted for the `f64` code.
const TOL_F64: f64 = 1e-12;

/// [`TOL_F64`], but for the derivatives of forward dynamics, `-M^-1 d tau / d x`: a product
/// whose terms can be much larger than its result where `M` is ill-conditioned (up to
/// 1.6e-12 of the result's size on the test models: the PUMA's wrist near `q5 = 0`, the
/// cannon with its drives' armature), checked against the size of the terms at 1e-12 in
/// `derivatives.rs`.
fn tol_f64(function: &str) -> f64 {
    match function {
        "forward_dynamics_derivatives.1" | "forward_dynamics_derivatives.2" => 1e-11,
        _ => TOL_F64,
    }
}
/// Largest relative error accepted for the `f32` code (against the `f64` reference).
const TOL_F32: f64 = 1e-4;

/// The quantities compared: every part of every output of the registry
/// (`fcm_dynamics::OUTPUTS`), e.g. `mass_coriolis_gravity.2` for its `G`.
fn functions() -> Vec<String> {
    let mut out = Vec::new();
    for o in fcm_dynamics::OUTPUTS {
        if o.result.len() == 1 {
            out.push(o.name.to_string());
        } else {
            out.extend((0..o.result.len()).map(|k| format!("{}.{k}", o.name)));
        }
    }
    out
}

/// The force on link `k` in the checks of `com_force_torque`: varied per link, from the
/// state's tool force.
fn link_force(f: &[f64; 3], k: usize) -> [f64; 3] {
    let k = k as f64;
    [f[0] + 3.0 * k, f[1] - 7.0 * k, f[2] * (1.0 + 0.5 * k)]
}

/// Quantities more than this factor smaller than their largest magnitude over all sampled
/// states are judged relative to that largest magnitude times this factor (see
/// [`Errors::record`]).
const FLOOR: f64 = 1e-3;

/// The errors of one function in one precision over all states.
#[derive(Clone, Debug)]
struct Errors<const N: usize> {
    /// Largest relative error (denominator floored at `FLOOR` times the global scale), the
    /// asserted metric, and the state where it occurred.
    worst: f64,
    worst_state: Option<State<N>>,
    /// Largest plain relative error `max |g - r| / max |r|` at the same state.
    worst_plain: f64,
    worst_plain_state: Option<State<N>>,
    /// States where the plain relative error exceeds the tolerance.
    plain_over_tolerance: usize,
}

impl<const N: usize> Errors<N> {
    fn new() -> Errors<N> {
        Errors {
            worst: 0.0,
            worst_state: None,
            worst_plain: 0.0,
            worst_plain_state: None,
            plain_over_tolerance: 0,
        }
    }

    /// Records one state. The plain metric is `max |g - r| / max |r|`; the asserted metric
    /// divides by `max(max |r|, FLOOR * scale)` instead, where `scale` is the function's
    /// largest reference magnitude over all states. The floor only matters where a whole
    /// quantity nearly vanishes (e.g. every entry of `C` of the fcm model shares the factor
    /// `0.066072 cos q2 + 0.055939`, zero at q2 = 2.5804): there the reference itself is only
    /// accurate to about `eps * scale` in absolute terms (its `dM/dq` by dual numbers sums
    /// terms of the size of `M`), and no `f64` evaluation can be accurate relative to the
    /// vanishing value.
    fn record(&mut self, generated: &[f64], reference: &[f64], scale: f64, tol: f64, s: &State<N>) {
        let plain = rel_err(generated, reference);
        let floored = rel_err(generated, reference) * max_abs(reference).max(1e-300)
            / max_abs(reference).max(FLOOR * scale).max(1e-300);
        let floored = if plain.is_finite() { floored } else { plain };
        // (rel_err returns infinity, never NaN, for non-finite values)
        if floored > self.worst || self.worst_state.is_none() {
            self.worst = floored;
            self.worst_state = Some(*s);
        }
        if plain > self.worst_plain || self.worst_plain_state.is_none() {
            self.worst_plain = plain;
            self.worst_plain_state = Some(*s);
        }
        if plain > tol {
            self.plain_over_tolerance += 1;
        }
    }
}

/// Prints the error table of one model and asserts the tolerances, naming the worst state of
/// every function that fails.
fn report<const N: usize>(model: &str, e64: &[Errors<N>], e32: &[Errors<N>]) {
    let mut table = format!(
        "\ncrosscheck {model}: largest relative error over {STATES} states \
         (asserted: floored at {FLOOR:e} x the largest magnitude; plain: max|g-r|/max|r|; \
         n>tol: states whose plain error exceeds the tolerance)\n\
         {:<34} {:>10} {:>10} {:>7} {:>10} {:>10} {:>7}\n",
        "function", "f64", "f64 plain", "n>tol", "f32", "f32 plain", "n>tol"
    );
    let names = functions();
    for (name, (a, b)) in names.iter().zip(e64.iter().zip(e32)) {
        table += &format!(
            "{name:<34} {:>10.3e} {:>10.3e} {:>7} {:>10.3e} {:>10.3e} {:>7}\n",
            a.worst,
            a.worst_plain,
            a.plain_over_tolerance,
            b.worst,
            b.worst_plain,
            b.plain_over_tolerance
        );
    }
    println!("{table}");
    let mut failures = Vec::new();
    for (name, (a, b)) in names.iter().zip(e64.iter().zip(e32)) {
        for (kind, e, tol) in [("f64", a, tol_f64(name)), ("f32", b, TOL_F32)] {
            if e.worst > tol {
                failures.push(format!(
                    "{model}::{name} ({kind}): relative error {:.3e} > {tol:e} at {:?}",
                    e.worst, e.worst_state
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

macro_rules! crosscheck {
    ($($model:ident),* $(,)?) => {$(
        mod $model {
            use super::common::{self, cast, dmatrix_rows, Rng, State};
            use super::*;
            use fcm_reference as reference;
            use fcm_test_models::$model as generated;
            use fcm_test_models::Real;

            const NAME: &str = stringify!($model);
            const N: usize = generated::DOF;

            /// Every output of the registry on `s`, evaluated by the generated code in `R`,
            /// each part flattened to `f64`, in the order of [`functions`].
            fn evaluate<R: Real + fcm_test_models::Flat>(s: &State<N>) -> Vec<Vec<f64>> {
                let (q, qd, qdd, f) = (cast::<R, N>(&s.q), cast(&s.qd), cast(&s.qdd), cast(&s.f));
                let forces: [[R; 3]; N] = std::array::from_fn(|k| cast(&link_force(&s.f, k)));
                fcm_dynamics::OUTPUTS
                    .iter()
                    .flat_map(|o| {
                        generated::evaluate(o.name, &q, &qd, &qdd, &cast(&s.tau()), &f, &forces)
                            .unwrap_or_else(|| panic!("{NAME} has no function `{}`", o.name))
                    })
                    .collect()
            }

            /// The reference values of the same quantities, in the same order: from
            /// `fcm-reference` (RNEA, CRBA, Christoffel symbols by dual numbers, explicit
            /// kinematics), which shares no code with the symbolic path.
            fn expected(r: &reference::RefModel, s: &State<N>) -> Vec<Vec<f64>> {
                let m = reference::crba(r, &s.q);
                let minv = m.clone().cholesky().expect("M positive definite").inverse();
                let c = reference::coriolis_matrix(r, &s.q, &s.qd);
                let g = reference::gravity(r, &s.q);
                let bias = reference::rnea(r, &s.q, &s.qd, &[0.0; N]);
                let jac = reference::tool_jacobian(r, &s.q);
                // by dual numbers on the Lagrangian form
                let derivatives = reference::inverse_dynamics_derivatives(r, &s.q, &s.qd, &s.qdd);
                let mut out = Vec::new();
                for o in fcm_dynamics::OUTPUTS {
                    let parts = match o.name {
                        "mass_matrix" => vec![dmatrix_rows(&m)],
                        "coriolis_matrix" => vec![dmatrix_rows(&c)],
                        "coriolis_torque" => {
                            vec![(&c * nalgebra::DVector::from_column_slice(&s.qd)).as_slice().to_vec()]
                        }
                        "gravity" => vec![g.as_slice().to_vec()],
                        "potential_energy" => vec![vec![reference::potential_energy(r, &s.q)]],
                        "kinetic_energy" => vec![vec![reference::kinetic_energy(r, &s.q, &s.qd)]],
                        "mass_coriolis_gravity" => {
                            vec![dmatrix_rows(&m), dmatrix_rows(&c), g.as_slice().to_vec()]
                        }
                        "mass_matrix_and_bias" => vec![dmatrix_rows(&m), bias.as_slice().to_vec()],
                        "inverse_dynamics" => {
                            vec![reference::rnea(r, &s.q, &s.qd, &s.qdd).as_slice().to_vec()]
                        }
                        "dtau_dq" => vec![dmatrix_rows(&derivatives.0)],
                        "dtau_dqd" => vec![dmatrix_rows(&derivatives.1)],
                        "inverse_dynamics_derivatives" => vec![
                            reference::rnea(r, &s.q, &s.qd, &s.qdd).as_slice().to_vec(),
                            dmatrix_rows(&derivatives.0),
                            dmatrix_rows(&derivatives.1),
                        ],
                        "forward_dynamics" => {
                            vec![reference::forward_dynamics(r, &s.q, &s.qd, &s.tau()).as_slice().to_vec()]
                        }
                        "mass_matrix_inverse" => vec![dmatrix_rows(&minv)],
                        "forward_dynamics_derivatives" => {
                            // -M^-1 d tau / d x at the reference's own accelerations
                            let qdd = reference::forward_dynamics(r, &s.q, &s.qd, &s.tau());
                            let (dq, dqd) =
                                reference::inverse_dynamics_derivatives(r, &s.q, &s.qd, qdd.as_slice());
                            vec![
                                qdd.as_slice().to_vec(),
                                dmatrix_rows(&-(&minv * dq)),
                                dmatrix_rows(&-(&minv * dqd)),
                                dmatrix_rows(&minv),
                            ]
                        }
                        "tool_jacobian_dot_qd" => {
                            vec![reference::tool_jacobian_dot_qd(r, &s.q, &s.qd).as_slice().to_vec()]
                        }
                        "tool_position" => vec![reference::tool_position(r, &s.q).as_slice().to_vec()],
                        "tool_axis" => vec![reference::tool_axis(r, &s.q).as_slice().to_vec()],
                        "tool_jacobian" => vec![dmatrix_rows(&jac)],
                        "tool_force_torque" => {
                            vec![common::jacobian_transpose_times(&jac, &s.f).as_slice().to_vec()]
                        }
                        "com_force_torque" => {
                            let forces: Vec<nalgebra::Vector3<f64>> = (0..N)
                                .map(|k| nalgebra::Vector3::from(link_force(&s.f, k)))
                                .collect();
                            vec![reference::com_force_torque(r, &s.q, &forces).as_slice().to_vec()]
                        }
                        "joint_friction" => {
                            vec![reference::joint_friction(r, &s.qd).as_slice().to_vec()]
                        }
                        "regressor" => vec![dmatrix_rows(&reference::regressor(r, &s.q, &s.qd, &s.qdd))],
                        "parameters" => vec![reference::standard_parameters(r).as_slice().to_vec()],
                        "base_regressor" => {
                            let y = reference::regressor(r, &s.q, &s.qd, &s.qdd);
                            vec![(0..N)
                                .flat_map(|i| generated::BASE_PARAMETER_COLUMNS.map(|c| y[(i, c)]))
                                .collect()]
                        }
                        "base_parameters" => vec![base_parameters(r).clone()],
                        other => panic!("crosscheck has no reference for the output `{other}`: add one"),
                    };
                    out.extend(parts);
                }
                out
            }

            /// The base parameters by least squares on the reference: `Y_B beta = Y pi` over
            /// random states, `Y` and `pi` from the reference and `Y_B` its columns
            /// `BASE_PARAMETER_COLUMNS`; computed once.
            fn base_parameters(r: &reference::RefModel) -> &'static Vec<f64> {
                static BETA: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();
                BETA.get_or_init(|| common::base_parameters_by_least_squares(
                    r,
                    &generated::BASE_PARAMETER_COLUMNS,
                    &generated::JOINT_LIMITS,
                ))
            }

            fn states() -> Vec<State<N>> {
                let mut rng = Rng::new(0x5EED_C805_5C4E_C4ED, NAME);
                (0..STATES)
                    .map(|_| {
                        State::sample(
                            &mut rng,
                            &generated::JOINT_LIMITS,
                            &generated::JOINT_KINDS.map(|k| k == fcm_runtime::JointKind::Revolute),
                        )
                    })
                    .collect()
            }

            #[test]
            fn model_file_matches_generated_constants() {
                let chain = common::chain(NAME);
                assert_eq!(chain.dof(), N, "{NAME}: DOF");
                assert_eq!(generated::MODEL_NAME, chain.name, "{NAME}: model name");
                for (i, joint) in chain.joints.iter().enumerate() {
                    assert_eq!(joint.limits, generated::JOINT_LIMITS[i], "{NAME}: limits of joint {i}");
                    let kind = match joint.kind {
                        fcm_model::JointKind::Revolute => fcm_runtime::JointKind::Revolute,
                        fcm_model::JointKind::Prismatic => fcm_runtime::JointKind::Prismatic,
                    };
                    assert_eq!(kind, generated::JOINT_KINDS[i], "{NAME}: kind of joint {i}");
                }
            }

            #[test]
            fn generated_code_matches_reference() {
                let r = common::reference(NAME);
                let states = states();
                // the largest magnitude of every quantity over all states
                let mut scale = vec![0.0f64; functions().len()];
                for s in &states {
                    for (k, e) in expected(&r, s).iter().enumerate() {
                        scale[k] = scale[k].max(max_abs(e));
                    }
                }
                let names = functions();
                let mut e64: Vec<Errors<N>> = names.iter().map(|_| Errors::new()).collect();
                let mut e32 = e64.clone();
                for s in &states {
                    let reference = expected(&r, s);
                    for (k, (g, e)) in evaluate::<f64>(s).iter().zip(&reference).enumerate() {
                        e64[k].record(g, e, scale[k], tol_f64(&names[k]), s);
                    }
                    // f32: the same inputs rounded to f32, so only the arithmetic differs
                    let s32 = s.rounded_to_f32();
                    let reference = expected(&r, &s32);
                    for (k, (g, e)) in evaluate::<f32>(&s32).iter().zip(&reference).enumerate() {
                        e32[k].record(g, e, scale[k], TOL_F32, &s32);
                    }
                }
                report(NAME, &e64, &e32);
            }

            #[test]
            fn mass_matrix_is_exactly_symmetric() {
                fn check<R: Real>(s: &State<N>) {
                    let q = cast::<R, N>(&s.q);
                    let qd = cast::<R, N>(&s.qd);
                    let from_mcg = generated::mass_coriolis_gravity(&q, &qd).0;
                    for (which, m) in [("mass_matrix", generated::mass_matrix(&q)), ("mass_coriolis_gravity.M", from_mcg)] {
                        for i in 0..N {
                            for j in 0..i {
                                let (a, b) = (m[i][j].to_f64(), m[j][i].to_f64());
                                assert_eq!(
                                    a.to_bits(),
                                    b.to_bits(),
                                    "{NAME}::{which} ({}): M[{i}][{j}] = {a:e} but M[{j}][{i}] = {b:e} at {s:?}",
                                    std::any::type_name::<R>()
                                );
                            }
                        }
                    }
                }
                for s in &states() {
                    check::<f64>(s);
                    check::<f32>(&s.rounded_to_f32());
                }
            }

            /// `Y pi` and `Y_B beta` of the generated code against the reference's torques
            /// (RNEA plus friction), at every state, with the generated `pi` and `beta`: the
            /// regressor form is the dynamics, column by column and with the model's values.
            #[test]
            fn regressors_times_parameters_are_the_torques() {
                let r = common::reference(NAME);
                let pi = generated::parameters::<f64>();
                let beta = generated::base_parameters(&pi);
                let mut worst = (0.0f64, 0.0f64);
                for s in &states() {
                    let want = reference::rnea(&r, &s.q, &s.qd, &s.qdd)
                        + reference::joint_friction(&r, &s.qd);
                    let y = generated::regressor(&s.q, &s.qd, &s.qdd);
                    let yb = generated::base_regressor(&s.q, &s.qd, &s.qdd);
                    let full: Vec<f64> = y.iter().map(|row| row.iter().zip(&pi).map(|(a, b)| a * b).sum()).collect();
                    let base: Vec<f64> = yb.iter().map(|row| row.iter().zip(&beta).map(|(a, b)| a * b).sum()).collect();
                    // relative to the largest term of the sum, the scale of its round-off
                    let terms = y.iter().flat_map(|row| row.iter().zip(&pi).map(|(a, b)| (a * b).abs())).fold(max_abs(want.as_slice()), f64::max);
                    worst.0 = worst.0.max(max_abs(&full.iter().zip(want.iter()).map(|(a, b)| a - b).collect::<Vec<_>>()) / terms);
                    worst.1 = worst.1.max(max_abs(&base.iter().zip(want.iter()).map(|(a, b)| a - b).collect::<Vec<_>>()) / terms);
                }
                println!("{NAME}: Y pi vs tau {:.1e}, Y_B beta vs tau {:.1e}", worst.0, worst.1);
                assert!(worst.0 < TOL_F64 && worst.1 < TOL_F64, "{NAME}: {worst:?}");
            }

            /// The number of base parameters is the numerical rank of the reference's
            /// regressor stacked over random states (columns scaled to unit norm, those of
            /// round-off set to zero; singular values above `1e-9` of the largest), and the base
            /// columns alone have that rank.
            #[test]
            fn base_parameter_count_is_the_numerical_rank() {
                let r = common::reference(NAME);
                let cols = fcm_model::PARAMETERS_PER_LINK * N;
                let states: Vec<State<N>> = states().into_iter().take(4 * cols / N + 8).collect();
                let stacked = |columns: &[usize]| {
                    let mut a = nalgebra::DMatrix::zeros(states.len() * N, columns.len());
                    for (k, s) in states.iter().enumerate() {
                        let y = reference::regressor(&r, &s.q, &s.qd, &s.qdd);
                        for i in 0..N {
                            for (j, &c) in columns.iter().enumerate() {
                                a[(k * N + i, j)] = y[(i, c)];
                            }
                        }
                    }
                    // a column of round-off (a parameter that no joint feels: 1e-17 where
                    // exactly zero) is zero, not a unit vector of noise
                    let largest = a.column_iter().map(|c| c.norm()).fold(0.0, f64::max);
                    for mut c in a.column_iter_mut() {
                        let n = c.norm();
                        if n > 1e-12 * largest {
                            c /= n;
                        } else {
                            c.fill(0.0);
                        }
                    }
                    common::numerical_rank(&a, 1e-9)
                };
                let all: Vec<usize> = (0..cols).collect();
                let rank = stacked(&all);
                println!("{NAME}: {} base parameters of {cols}; numerical rank {rank}", generated::BASE_PARAMETERS);
                assert_eq!(generated::BASE_PARAMETERS, rank, "{NAME}");
                assert_eq!(stacked(&generated::BASE_PARAMETER_COLUMNS), rank, "{NAME}: base columns");
            }

            #[test]
            fn functions_are_pure() {
                fn check<R: Real + fcm_test_models::Flat>(s: &State<N>) {
                    let first = evaluate::<R>(s);
                    // interleave other evaluations, then repeat
                    let _ = evaluate::<R>(&State { q: s.qd, ..*s });
                    let again = evaluate::<R>(s);
                    for (k, (a, b)) in first.iter().zip(&again).enumerate() {
                        assert_eq!(
                            common::bits(a),
                            common::bits(b),
                            "{NAME}::{} ({}) is not deterministic at {s:?}",
                            functions()[k],
                            std::any::type_name::<R>()
                        );
                    }
                }
                for s in states().iter().take(200) {
                    check::<f64>(s);
                    check::<f32>(&s.rounded_to_f32());
                }
            }
        }
    )*};
}

fcm_test_models::checked_models!(crosscheck);
