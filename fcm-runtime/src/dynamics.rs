//! Forward dynamics of any generated model: `qdd = M(q)^-1 (tau - C(q, qd) qd - G(q))`.

use crate::{Dynamics, Real};

/// Solves `m x = b` for a symmetric positive definite `m` by Cholesky decomposition;
/// `None` if `m` is not positive definite (or not finite).
// Index loops mirror the textbook algorithm; `!(sum > 0)` deliberately rejects NaN too.
#[allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
#[must_use]
pub fn solve_spd<R: Real, const N: usize>(m: &[[R; N]; N], b: &[R; N]) -> Option<[R; N]> {
    // lower-triangular factor, row by row
    let mut l = [[R::ZERO; N]; N];
    for i in 0..N {
        for j in 0..=i {
            let mut sum = m[i][j];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                // `!(sum > 0)` also rejects NaN
                if !(sum > R::ZERO) {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [R::ZERO; N];
    for i in 0..N {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [R::ZERO; N];
    for i in (0..N).rev() {
        let mut sum = y[i];
        for k in i + 1..N {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    Some(x)
}

/// Joint accelerations `M^-1 (tau - C qd - G)` (rad/s^2 or m/s^2) at positions `q` (rad or
/// m) and velocities `qd` (rad/s or m/s), under the joint torques `tau` (N m, or N for a
/// prismatic joint; including any external torques): the generated
/// [`Dynamics::forward_dynamics`] (a straight-line `L^T D L` solve), `None` where its result
/// is not finite (a singular `M`, which a valid model does not have, or an overflow).
#[must_use]
pub fn forward_dynamics<R: Real, const N: usize>(
    model: &impl Dynamics<N>,
    q: &[R; N],
    qd: &[R; N],
    tau: &[R; N],
) -> Option<[R; N]> {
    let qdd = model.forward_dynamics(q, qd, tau);
    qdd.iter().all(|x| x.to_f64().is_finite()).then_some(qdd)
}

/// The derivatives of forward dynamics at `(q, qd, tau)`: `(qdd, d qdd / d q, d qdd / d qd,
/// M^-1)`, where `d qdd / d tau = M^-1` and `d qdd / d x = -M^-1 d tau / d x` at the
/// forward dynamics' accelerations `qdd` (as Pinocchio's `computeABADerivatives`). Row `i`
/// is `qdd_i`, column `j` the variable. This is the generated
/// [`Dynamics::forward_dynamics_derivatives`], one straight-line function that factors `M`
/// once: its `qdd` and `M^-1` are those of [`Dynamics::forward_dynamics`] and
/// [`Dynamics::mass_matrix_inverse`], and its derivatives those of
/// [`Dynamics::inverse_dynamics_derivatives`] at `qdd` times `-M^-1`, to rounding (the one
/// program may pair the factors of its products differently).
#[must_use]
#[allow(clippy::type_complexity)]
pub fn forward_dynamics_derivatives<R: Real, const N: usize>(
    model: &impl Dynamics<N>,
    q: &[R; N],
    qd: &[R; N],
    tau: &[R; N],
) -> ([R; N], [[R; N]; N], [[R; N]; N], [[R; N]; N]) {
    model.forward_dynamics_derivatives(q, qd, tau)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{self, Model, DOF};

    #[test]
    fn solves_and_rejects() {
        let m = [[4.0, 2.0], [2.0, 3.0]];
        let x = solve_spd(&m, &[2.0, 1.0]).unwrap();
        assert!((4.0 * x[0] + 2.0 * x[1] - 2.0_f64).abs() < 1e-15);
        assert!((2.0 * x[0] + 3.0 * x[1] - 1.0_f64).abs() < 1e-15);
        assert!(solve_spd(&[[1.0, 2.0], [2.0, 1.0]], &[1.0, 1.0]).is_none());
        assert!(solve_spd(&[[f64::NAN, 0.0], [0.0, 1.0]], &[1.0, 1.0]).is_none());
    }

    #[test]
    fn inverts_inverse_dynamics() {
        let q = [0.3, -0.7];
        let qd = [1.1, -0.4];
        let qdd = [2.0, -3.0];
        let tau = model::inverse_dynamics(&q, &qd, &qdd);
        let back = forward_dynamics(&Model, &q, &qd, &tau).unwrap();
        for i in 0..DOF {
            assert!((back[i] - qdd[i]).abs() < 1e-12, "{back:?}");
        }
    }
}
