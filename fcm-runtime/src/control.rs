//! The paper's joint controllers on the generated model: PD (Eq. 11) and sliding mode
//! (Eq. 12-16). Gains are plain data, filled from the model file by the caller.

use crate::model::{self, DOF};
use crate::Real;

/// A desired joint-space state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired<R> {
    /// Positions.
    pub q: [R; DOF],
    /// Velocities.
    pub qd: [R; DOF],
    /// Accelerations.
    pub qdd: [R; DOF],
}

/// PD gains per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdGains<R> {
    /// Proportional gains, N m/rad.
    pub kp: [R; DOF],
    /// Derivative gains, N m s/rad.
    pub kd: [R; DOF],
}

/// PD control, paper Eq. 11: `tau = Kp e + Kd edot`, `e = q_des - q`.
#[must_use]
pub fn pd<R: Real>(gains: &PdGains<R>, q: &[R; DOF], qd: &[R; DOF], des: &Desired<R>) -> [R; DOF] {
    core::array::from_fn(|i| gains.kp[i] * (des.q[i] - q[i]) + gains.kd[i] * (des.qd[i] - qd[i]))
}

/// Sliding-mode parameters per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcGains<R> {
    /// Sliding-surface slope `lambda > 0`, 1/s.
    pub lambda: [R; DOF],
    /// Switching gain `K`, N m.
    pub k: [R; DOF],
    /// Boundary-layer thickness `phi > 0`, rad/s.
    pub phi: [R; DOF],
}

/// What the sliding-mode controller's model knows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcModel<R> {
    /// Factor on the nominal masses and inertias (1 = the true model). Scaling every mass
    /// and inertia by `k` scales `M`, `C` and `G` by exactly `k`.
    pub scale: R,
    /// The external joint torques the controller compensates, `J^T F` in Eq. 15 (the
    /// paper's variant passes the known jet torque, the robust variant zeros).
    pub known_external_torque: [R; DOF],
}

/// Output of [`smc`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcOutput<R> {
    /// Joint torques.
    pub tau: [R; DOF],
    /// The sliding variable `s = (qd - qd_des) + lambda (q - q_des)`.
    pub s: [R; DOF],
}

/// `sat(x)`: `x` clipped to `[-1, 1]`.
#[must_use]
pub fn sat<R: Real>(x: R) -> R {
    if x > R::ONE {
        R::ONE
    } else if x < -R::ONE {
        -R::ONE
    } else {
        x
    }
}

/// Sliding-mode control, paper Eq. 12-16:
/// `tau = M qdd_des - M lambda (qd - qd_des) + C qd + G - J^T F - K sat(s / phi)`.
#[must_use]
pub fn smc<R: Real>(
    gains: &SmcGains<R>,
    nominal: &SmcModel<R>,
    q: &[R; DOF],
    qd: &[R; DOF],
    des: &Desired<R>,
) -> SmcOutput<R> {
    let (m, bias) = model::mass_matrix_and_bias(q, qd);
    let ev: [R; DOF] = core::array::from_fn(|i| qd[i] - des.qd[i]);
    let s: [R; DOF] = core::array::from_fn(|i| ev[i] + gains.lambda[i] * (q[i] - des.q[i]));
    // a = qdd_des - lambda (qd - qd_des), the acceleration that keeps s constant
    let a: [R; DOF] = core::array::from_fn(|i| des.qdd[i] - gains.lambda[i] * ev[i]);
    let tau = core::array::from_fn(|i| {
        let mut ma = R::ZERO;
        for (mij, aj) in m[i].iter().zip(a.iter()) {
            ma += *mij * *aj;
        }
        nominal.scale * (ma + bias[i])
            - nominal.known_external_torque[i]
            - gains.k[i] * sat(s[i] / gains.phi[i])
    });
    SmcOutput { tau, s }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smc_on_the_surface_is_computed_torque() {
        let q = [0.2, -0.3];
        let qd = [0.5, 0.1];
        let des = Desired {
            q,
            qd,
            qdd: [1.0, -2.0],
        };
        let gains = SmcGains {
            lambda: [800.0; DOF],
            k: [500.0, 400.0],
            phi: [1.0; DOF],
        };
        let nominal = SmcModel {
            scale: 1.0,
            known_external_torque: [0.0; DOF],
        };
        let out = smc(&gains, &nominal, &q, &qd, &des);
        let tau = model::inverse_dynamics(&q, &qd, &des.qdd);
        for ((s, got), want) in out.s.iter().zip(out.tau).zip(tau) {
            assert_eq!(*s, 0.0);
            assert!((got - want).abs() < 1e-12);
        }
    }

    #[test]
    fn pd_and_sat() {
        let gains = PdGains {
            kp: [2.0; DOF],
            kd: [3.0; DOF],
        };
        let des = Desired {
            q: [1.0; DOF],
            qd: [1.0; DOF],
            qdd: [0.0; DOF],
        };
        let tau = pd(&gains, &[0.0; DOF], &[0.0; DOF], &des);
        assert_eq!(tau, [5.0; DOF]);
        assert_eq!(sat(3.0), 1.0);
        assert_eq!(sat(-3.0), -1.0);
        assert_eq!(sat(0.25), 0.25);
    }
}
