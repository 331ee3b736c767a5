//! The generated derivatives and forward dynamics of every test model against finite
//! differences of the generated functions themselves, and against what they must be: the
//! generated derivatives of forward dynamics against the dual-number oracle of
//! `fcm-reference` (`-M^-1 d tau / d x` there) and against `-M^-1` times the generated `tau`
//! derivatives, `M M^-1 = I`, forward dynamics the inverse of inverse dynamics. (The generated `dtau_dq`, `dtau_dqd`, `forward_dynamics`,
//! `mass_matrix_inverse` and `tool_jacobian_dot_qd` are checked against the reference in
//! `crosscheck.rs`, with every other output.)
//!
//! Run with `--nocapture` for the table of the largest errors.

mod common;

use common::{max_abs, Rng, State};

/// Random states per model.
const STATES: usize = 1000;
/// Largest error of a derivative against finite differences, relative to the largest
/// entry of the derivative at that state.
const TOL_FD: f64 = 1e-9;
/// Largest error against the dual-number oracle and of the identities, relative.
const TOL_EXACT: f64 = 1e-12;

/// A finite-difference step for one kind of variable.
#[derive(Clone, Copy)]
enum Step {
    /// The variable enters through sines and cosines (`q`): the fourth-order difference at
    /// `h` and `h/2` extrapolated to sixth order (Richardson), for the steps
    /// `h_k = 2^-k max(1, |x|) / 32`, `k = 0..6`; each entry takes the extrapolation that
    /// changed least from the one at the next longer step (where the truncation error, which
    /// falls with `h^6`, meets the rounding error, which grows with `1/h`).
    Trigonometric,
    /// The variable enters as a polynomial of degree at most 2 (`qd` in `tau` and `qdd`,
    /// `tau` in `qdd`): the fourth-order difference is exact but for rounding, which a long
    /// step, `max(1, |x|)`, keeps small.
    Polynomial,
}

/// The derivative of `f` at `x` along coordinate `j` by the fourth-order central difference
/// `(-f(x+2h) + 8 f(x+h) - 8 f(x-h) + f(x-2h)) / 12h`, exact for polynomials up to degree
/// 4, with the step for the variable's [`Step`].
fn central<const N: usize, const M: usize>(
    f: &dyn Fn(&[f64; N]) -> [f64; M],
    x: &[f64; N],
    j: usize,
    step: Step,
) -> [f64; M] {
    let at = |h: f64| -> [f64; M] {
        let point = |k: f64| {
            let mut y = *x;
            y[j] += k * h;
            f(&y)
        };
        let (p2, p1, m1, m2) = (point(2.0), point(1.0), point(-1.0), point(-2.0));
        std::array::from_fn(|i| (-p2[i] + 8.0 * p1[i] - 8.0 * m1[i] + m2[i]) / (12.0 * h))
    };
    let scale = x[j].abs().max(1.0);
    match step {
        Step::Polynomial => at(scale),
        Step::Trigonometric => {
            let d: Vec<[f64; M]> = (0..8).map(|k| at(scale / 32.0 * 0.5f64.powi(k))).collect();
            let r: Vec<[f64; M]> = d
                .windows(2)
                .map(|w| std::array::from_fn(|i| (16.0 * w[1][i] - w[0][i]) / 15.0))
                .collect();
            std::array::from_fn(|i| {
                let change = |k: usize| (r[k + 1][i] - r[k][i]).abs();
                let best = (0..r.len() - 1).min_by(|&a, &b| change(a).total_cmp(&change(b)));
                r[best.unwrap_or(0) + 1][i]
            })
        }
    }
}

/// `max |a - b| / max |b|` over all entries (`b` the expected matrix).
fn matrix_error<const R: usize, const C: usize>(a: &[[f64; C]; R], b: &[[f64; C]; R]) -> f64 {
    let flat = |m: &[[f64; C]; R]| m.iter().flatten().copied().collect::<Vec<f64>>();
    let (a, b) = (flat(a), flat(b));
    let diff = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    diff / max_abs(&b).max(1e-300)
}

/// Column `j` of a finite-difference Jacobian into `out[.][j]`.
fn set_column<const R: usize, const C: usize>(out: &mut [[f64; C]; R], j: usize, col: &[f64; R]) {
    for i in 0..R {
        out[i][j] = col[i];
    }
}

/// Matrices more than this factor smaller than their largest magnitude over all states are
/// judged relative to that magnitude times this factor: where a derivative nearly vanishes
/// (`C` of the cannon does at `q2 = 2.58`), the rounding of the terms it is computed from,
/// of the size of its largest values, cannot be small relative to it.
const FLOOR: f64 = 1e-3;

/// The worst error of each check over all states, printed and asserted; with the largest
/// magnitude of each check's expected value over all states, from a first pass.
struct Worst(
    Vec<(&'static str, f64, f64)>,
    Option<Vec<(&'static str, f64)>>,
);

impl Worst {
    /// Records `|got - want|` relative to `max |want|` (floored at [`FLOOR`] times the
    /// largest over all states); in the first pass, only that largest magnitude.
    fn compare<const R: usize, const C: usize>(
        &mut self,
        name: &'static str,
        got: &[[f64; C]; R],
        want: &[[f64; C]; R],
        tol: f64,
    ) {
        self.compare_to(name, got, want, max_abs(&want.concat()), tol);
    }

    /// [`Worst::compare`] relative to `magnitude` instead of `max |want|`.
    fn compare_to<const R: usize, const C: usize>(
        &mut self,
        name: &'static str,
        got: &[[f64; C]; R],
        want: &[[f64; C]; R],
        magnitude: f64,
        tol: f64,
    ) {
        match &mut self.1 {
            None => self.record(name, magnitude, tol),
            Some(scales) => {
                let scale = scales.iter().find(|(n, _)| *n == name).map_or(0.0, |s| s.1);
                let diff = matrix_error(got, want) * max_abs(&want.concat());
                self.record(name, diff / magnitude.max(FLOOR * scale).max(1e-300), tol);
            }
        }
    }

    fn record(&mut self, name: &'static str, error: f64, tol: f64) {
        match self.0.iter_mut().find(|(n, ..)| *n == name) {
            Some(row) => row.1 = row.1.max(error),
            None => self.0.push((name, error, tol)),
        }
    }

    /// Ends the first pass.
    fn scales_known(&mut self) {
        self.1 = Some(self.0.drain(..).map(|(n, e, _)| (n, e)).collect());
    }

    fn report(&self, model: &str) {
        let mut table =
            format!("\nderivatives {model}: largest relative error over {STATES} states\n");
        for (name, e, tol) in &self.0 {
            table += &format!("{name:<44} {e:>10.3e}  (tolerance {tol:e})\n");
        }
        println!("{table}");
        let failures: Vec<String> = self
            .0
            .iter()
            .filter(|(_, e, tol)| e.is_nan() || e > tol)
            .map(|(name, e, tol)| format!("{model}::{name}: {e:e} > {tol:e}"))
            .collect();
        assert!(failures.is_empty(), "{}", failures.join("\n"));
    }
}

macro_rules! derivatives {
    ($($model:ident),* $(,)?) => {$(
        mod $model {
            use super::*;
            use fcm_test_models::$model as generated;

            const N: usize = generated::DOF;

            #[test]
            fn derivatives_match_finite_differences_and_the_oracle() {
                let name = stringify!($model);
                let r = common::reference(name);
                let revolute = generated::JOINT_KINDS.map(|k| k == fcm_runtime::JointKind::Revolute);
                let mut worst = Worst(Vec::new(), None);
                // the same states twice: the scales of every quantity, then the errors
                for pass in 0..2 {
                let mut rng = Rng::new(0xD7A0_D00D_0000_0015, name);
                for _ in 0..STATES {
                    let s = State::sample(&mut rng, &generated::JOINT_LIMITS, &revolute);
                    let (q, qd, qdd, tau) = (s.q, s.qd, s.qdd, s.tau());

                    // d tau / d q and d tau / d qd against differences of the generated tau
                    let (t, dq, dqd) = generated::inverse_dynamics_derivatives(&q, &qd, &qdd);
                    // the fused function and the single ones: the same sums, possibly in
                    // another order
                    worst.compare("inverse_dynamics_derivatives = inverse_dynamics", &[t], &[generated::inverse_dynamics(&q, &qd, &qdd)], TOL_EXACT);
                    worst.compare("inverse_dynamics_derivatives = dtau_dq", &dq, &generated::dtau_dq(&q, &qd, &qdd), TOL_EXACT);
                    worst.compare("inverse_dynamics_derivatives = dtau_dqd", &dqd, &generated::dtau_dqd(&q, &qd), TOL_EXACT);
                    let (mut fd_q, mut fd_qd) = ([[0.0; N]; N], [[0.0; N]; N]);
                    for j in 0..N {
                        set_column(&mut fd_q, j, &central(&|x| generated::inverse_dynamics(x, &qd, &qdd), &q, j, Step::Trigonometric));
                        set_column(&mut fd_qd, j, &central(&|x| generated::inverse_dynamics(&q, x, &qdd), &qd, j, Step::Polynomial));
                    }
                    worst.compare("dtau_dq vs differences of tau", &dq, &fd_q, TOL_FD);
                    worst.compare("dtau_dqd vs differences of tau", &dqd, &fd_qd, TOL_FD);

                    // forward dynamics: the inverse of inverse dynamics, M M^-1 = I
                    let a = generated::forward_dynamics(&q, &qd, &tau);
                    let back = generated::inverse_dynamics(&q, &qd, &a);
                    let err = back.iter().zip(&tau).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                    let scale = generated::mass_matrix_and_bias(&q, &qd).1.iter().chain(&tau).fold(0.0f64, |m, x| m.max(x.abs()));
                    worst.record("inverse_dynamics(forward_dynamics(tau)) = tau", err / scale, TOL_EXACT);
                    let (m, minv) = (generated::mass_matrix(&q), generated::mass_matrix_inverse(&q));
                    let product: [[f64; N]; N] = std::array::from_fn(|i| {
                        std::array::from_fn(|j| (0..N).map(|k| m[i][k] * minv[k][j]).sum())
                    });
                    let identity: [[f64; N]; N] = std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j))));
                    // relative to the conditioning M's norms give the product's rounding
                    let norms = max_abs(&m.concat()) * max_abs(&minv.concat()) * N as f64;
                    worst.record("M M^-1 = I (over |M| |M^-1| n)", matrix_error(&product, &identity) / norms, TOL_EXACT);
                    for i in 0..N {
                        for j in 0..i {
                            assert_eq!(minv[i][j].to_bits(), minv[j][i].to_bits(), "{name}: M^-1 symmetric");
                        }
                    }

                    // the derivatives of forward dynamics, one generated function (through the
                    // runtime's entry point): its qdd and M^-1 those of the single functions and
                    // its derivatives -M^-1 times the tau derivatives at qdd, to rounding (one
                    // program shares its products differently)
                    let (a2, da_dq, da_dqd, minv2) =
                        fcm_runtime::dynamics::forward_dynamics_derivatives(&generated::Model, &q, &qd, &tau);
                    worst.compare("forward_dynamics_derivatives: qdd = forward_dynamics", &[a2], &[a], TOL_EXACT);
                    worst.compare("forward_dynamics_derivatives: M^-1 = mass_matrix_inverse", &minv2, &minv, TOL_EXACT);
                    for i in 0..N {
                        for j in 0..i {
                            assert_eq!(minv2[i][j].to_bits(), minv2[j][i].to_bits(), "{name}: forward_dynamics_derivatives' M^-1 symmetric");
                        }
                    }
                    let (_, dq_at, dqd_at) = generated::inverse_dynamics_derivatives(&q, &qd, &a);
                    let times_minus_minv = |d: &[[f64; N]; N]| -> [[f64; N]; N] {
                        std::array::from_fn(|i| std::array::from_fn(|j| -(0..N).map(|k| minv[i][k] * d[k][j]).sum::<f64>()))
                    };
                    // relative to the size of the product's terms, as against the oracle below
                    let terms = |d: &[[f64; N]; N]| N as f64 * max_abs(&minv.concat()) * max_abs(&d.concat());
                    worst.compare_to("dqdd_dq = -M^-1 dtau_dq(qdd) (over n |M^-1| |dtau_dq|)", &da_dq, &times_minus_minv(&dq_at), terms(&dq_at), TOL_EXACT);
                    worst.compare_to("dqdd_dqd = -M^-1 dtau_dqd (over n |M^-1| |dtau_dqd|)", &da_dqd, &times_minus_minv(&dqd_at), terms(&dqd_at), TOL_EXACT);
                    let (mut fd_aq, mut fd_aqd, mut fd_atau) = ([[0.0; N]; N], [[0.0; N]; N], [[0.0; N]; N]);
                    for j in 0..N {
                        set_column(&mut fd_aq, j, &central(&|x| generated::forward_dynamics(x, &qd, &tau), &q, j, Step::Trigonometric));
                        set_column(&mut fd_aqd, j, &central(&|x| generated::forward_dynamics(&q, x, &tau), &qd, j, Step::Polynomial));
                        set_column(&mut fd_atau, j, &central(&|x| generated::forward_dynamics(&q, &qd, x), &tau, j, Step::Polynomial));
                    }
                    worst.compare("dqdd_dq vs differences of forward_dynamics", &da_dq, &fd_aq, TOL_FD);
                    worst.compare("dqdd_dqd vs differences of forward_dynamics", &da_dqd, &fd_aqd, TOL_FD);
                    worst.compare("M^-1 vs differences of forward_dynamics in tau", &minv, &fd_atau, TOL_FD);
                    // against the oracle: -M^-1 d tau / d x at qdd, all by the reference
                    let (rq, rqd) = fcm_reference::inverse_dynamics_derivatives(&r, &q, &qd, &a);
                    let rminv = fcm_reference::crba(&r, &q).cholesky().expect("M positive definite").inverse();
                    let oracle = |d: &nalgebra::DMatrix<f64>| -> [[f64; N]; N] {
                        let x = -(&rminv * d);
                        std::array::from_fn(|i| std::array::from_fn(|j| x[(i, j)]))
                    };
                    // relative to the size of the terms of the product (its rounding), which can
                    // cancel to a much smaller result where M is ill-conditioned
                    let terms = |d: &nalgebra::DMatrix<f64>| N as f64 * rminv.amax() * d.amax();
                    worst.compare_to("dqdd_dq vs the oracle (over n |M^-1| |dtau_dq|)", &da_dq, &oracle(&rq), terms(&rq), TOL_EXACT);
                    worst.compare_to("dqdd_dqd vs the oracle (over n |M^-1| |dtau_dqd|)", &da_dqd, &oracle(&rqd), terms(&rqd), TOL_EXACT);

                    // Jdot qd: the derivative of J(q) qd along qd
                    let jdot = generated::tool_jacobian_dot_qd(&q, &qd);
                    let v = |x: &[f64; N]| -> [f64; 3] {
                        let j = generated::tool_jacobian(x);
                        std::array::from_fn(|r| (0..N).map(|c| j[r][c] * qd[c]).sum())
                    };
                    let mut fd = [0.0; 3];
                    for j in 0..N {
                        let col = central(&v, &q, j, Step::Trigonometric);
                        for r in 0..3 {
                            fd[r] += col[r] * qd[j];
                        }
                    }
                    worst.compare("tool_jacobian_dot_qd vs differences of J qd", &[jdot], &[fd], TOL_FD);
                }
                if pass == 0 {
                    worst.scales_known();
                }
                }
                worst.report(name);
            }
        }
    )*};
}

fcm_test_models::checked_models!(derivatives);
