//! The derivatives of the inverse dynamics and the tool point's `Jdot qd`, exact to
//! rounding, by dual numbers: the Lagrangian form `tau = M qdd + C qd + G` written generic
//! over the scalar (`M` from the link Jacobians, `C` from the Christoffel symbols of `dM/dq`,
//! `G = dP/dq`, each derivative by a nested dual number) and evaluated on dual numbers seeded
//! in one variable. Shares no code with the symbolic path, nor with the spatial RNEA it is
//! checked against.

use crate::jacobian_form::{add, dot, frames, k, mass_matrix_generic, mat_vec, Dual, Scalar};
use crate::model::RefModel;
use nalgebra::{DMatrix, DVector, Vector3};

/// `x` with the derivative part `1` at `i` and `0` elsewhere.
fn seeded<T: Scalar>(x: &[T], i: usize) -> Vec<Dual<T>> {
    x.iter()
        .enumerate()
        .map(|(j, &re)| Dual::new(re, k(if i == j { 1.0 } else { 0.0 })))
        .collect()
}

fn constant<T: Scalar>(x: &[T]) -> Vec<Dual<T>> {
    x.iter().map(|&re| Dual::new(re, k(0.0))).collect()
}

/// `P(q) = -sum_i m_i g . p_ci`.
fn potential_generic<T: Scalar>(m: &RefModel, q: &[T]) -> T {
    let f = frames(m, q);
    let g = [m.gravity.x, m.gravity.y, m.gravity.z].map(k::<T>);
    m.links.iter().enumerate().fold(k(0.0), |acc, (i, link)| {
        let (r, o) = f[i + 1];
        let com = add(
            &o,
            &mat_vec(&r, &[k(link.com.x), k(link.com.y), k(link.com.z)]),
        );
        acc - k::<T>(link.mass) * dot(&g, &com)
    })
}

/// `tau = (M + armature) qdd + C qd + G`, generic over the scalar.
fn inverse_dynamics_generic<T: Scalar>(m: &RefModel, q: &[T], qd: &[T], qdd: &[T]) -> Vec<T> {
    let n = m.dof();
    let mass = mass_matrix_generic(m, q);
    // dm[i][r][c] = dM_rc / dq_i, g[i] = dP / dq_i
    let dm: Vec<Vec<Vec<T>>> = (0..n)
        .map(|i| {
            mass_matrix_generic(m, &seeded(q, i))
                .into_iter()
                .map(|row| row.into_iter().map(|x| x.du).collect())
                .collect()
        })
        .collect();
    let half = k::<T>(0.5);
    (0..n)
        .map(|r| {
            let mut tau = potential_generic(m, &seeded(q, r)).du + k::<T>(m.armature[r]) * qdd[r];
            for c in 0..n {
                tau = tau + mass[r][c] * qdd[c];
                for i in 0..n {
                    let christoffel = half * (dm[i][r][c] + dm[c][r][i] - dm[r][i][c]);
                    tau = tau + christoffel * qd[i] * qd[c];
                }
            }
            tau
        })
        .collect()
}

/// The inverse dynamics in the Lagrangian form, `M qdd + C qd + G` with `C` and `G` by dual
/// numbers: a second route to [`crate::rnea`].
///
/// # Panics
/// If a slice's length differs from `m.dof()`.
pub fn inverse_dynamics_lagrangian(
    m: &RefModel,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> DVector<f64> {
    m.check("q", q);
    m.check("qd", qd);
    m.check("qdd", qdd);
    DVector::from_vec(inverse_dynamics_generic(m, q, qd, qdd))
}

/// `(d tau / d q, d tau / d qd)`, `n x n` each (row `i` is `tau_i`, column `j` the
/// variable), exact to rounding: [`inverse_dynamics_lagrangian`] on dual numbers seeded in
/// each variable in turn.
///
/// # Panics
/// If a slice's length differs from `m.dof()`.
pub fn inverse_dynamics_derivatives(
    m: &RefModel,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>) {
    m.check("q", q);
    m.check("qd", qd);
    m.check("qdd", qdd);
    let n = m.dof();
    let (cq, cqd, cqdd) = (constant(q), constant(qd), constant(qdd));
    let mut dq = DMatrix::zeros(n, n);
    let mut dqd = DMatrix::zeros(n, n);
    for j in 0..n {
        let by_q = inverse_dynamics_generic(m, &seeded(q, j), &cqd, &cqdd);
        let by_qd = inverse_dynamics_generic(m, &cq, &seeded(qd, j), &cqdd);
        for i in 0..n {
            dq[(i, j)] = by_q[i].du;
            dqd[(i, j)] = by_qd[i].du;
        }
    }
    (dq, dqd)
}

/// `Jdot(q, qd) qd` of the tool point: the second derivative of the tool position along
/// `q + s qd` at `s = 0`, by a dual number nested in a dual number.
///
/// # Panics
/// If a slice's length differs from `m.dof()`.
pub fn tool_jacobian_dot_qd(m: &RefModel, q: &[f64], qd: &[f64]) -> Vector3<f64> {
    m.check("q", q);
    m.check("qd", qd);
    // q + (e1 + e2) qd: the e1 e2 coefficient of any f of it is the second derivative
    let x: Vec<Dual<Dual<f64>>> = q
        .iter()
        .zip(qd)
        .map(|(&qi, &vi)| Dual::new(Dual::new(qi, vi), Dual::new(vi, 0.0)))
        .collect();
    let (r, o) = frames(m, &x)[m.tool.link + 1];
    let t = m.tool.point;
    let p = add(&o, &mat_vec(&r, &[k(t.x), k(t.y), k(t.z)]));
    Vector3::new(p[0].du.du, p[1].du.du, p[2].du.du)
}
