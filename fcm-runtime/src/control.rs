//! Joint controllers for any generated model ([`Dynamics`]): PD (the paper's Eq. 11) and
//! sliding mode (Eq. 12-16). Gains are plain data, filled by the caller (e.g. from a
//! scenario file).

use crate::{Dynamics, Real};

/// A desired joint-space state, base to tip (SI: rad or m per joint, and their rates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired<R, const N: usize> {
    /// Positions: rad (revolute) or m (prismatic).
    pub q: [R; N],
    /// Velocities: rad/s or m/s.
    pub qd: [R; N],
    /// Accelerations: rad/s^2 or m/s^2.
    pub qdd: [R; N],
}

/// PD gains per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdGains<R, const N: usize> {
    /// Proportional gains: N m/rad (revolute) or N/m (prismatic).
    pub kp: [R; N],
    /// Derivative gains: N m s/rad (revolute) or N s/m (prismatic).
    pub kd: [R; N],
}

/// PD control, paper Eq. 11: `tau = Kp e + Kd edot`, `e = q_des - q`. It needs no model.
#[must_use]
pub fn pd<R: Real, const N: usize>(
    gains: &PdGains<R, N>,
    q: &[R; N],
    qd: &[R; N],
    q_des: &[R; N],
    qd_des: &[R; N],
) -> [R; N] {
    core::array::from_fn(|i| gains.kp[i] * (q_des[i] - q[i]) + gains.kd[i] * (qd_des[i] - qd[i]))
}

/// Sliding-mode parameters per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcGains<R, const N: usize> {
    /// Sliding-surface slope `lambda > 0`, 1/s.
    pub lambda: [R; N],
    /// Switching gain `K`, N m.
    pub k: [R; N],
    /// Boundary-layer thickness `phi > 0`, rad/s.
    pub phi: [R; N],
}

/// What the sliding-mode controller's model knows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcModel<R, const N: usize> {
    /// Factor on the nominal masses and inertias (1 = the true model). Scaling every mass
    /// and inertia by `k` scales `M`, `C` and `G` by exactly `k`.
    pub scale: R,
    /// The external joint torques the controller compensates, `J^T F` in Eq. 15 (the
    /// paper's variant passes the known jet torque, the robust variant zeros).
    pub known_external_torque: [R; N],
}

/// Output of [`smc`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcOutput<R, const N: usize> {
    /// Joint torques: N m (revolute) or forces, N (prismatic).
    pub tau: [R; N],
    /// The sliding variable `s = (qd - qd_des) + lambda (q - q_des)`.
    pub s: [R; N],
}

/// `sat(x)`: `x` clipped to `[-1, 1]`.
#[must_use]
pub fn sat<R: Real>(x: R) -> R {
    x.clamp_abs(R::ONE)
}

/// Sliding-mode control, paper Eq. 12-16:
/// `tau = M qdd_des - M lambda (qd - qd_des) + C qd + G - J^T F - K sat(s / phi)`.
///
/// Prepares the constants on every call; a fixed-rate loop builds an [`Smc`] once instead.
#[must_use]
pub fn smc<R: Real, const N: usize>(
    model: &impl Dynamics<N>,
    gains: &SmcGains<R, N>,
    nominal: &SmcModel<R, N>,
    q: &[R; N],
    qd: &[R; N],
    des: &Desired<R, N>,
) -> SmcOutput<R, N> {
    Smc::new(gains, nominal.scale).torque(model, q, qd, des, &nominal.known_external_torque)
}

/// The sliding-mode law of [`smc`] with its constants prepared once, for a control loop:
/// `K sat(s / phi)` is evaluated as `s K/phi` clamped to `±K` (a multiply instead of a
/// division), a unit `scale` costs nothing, and `M a + C qd + G` is the generated, fused
/// `inverse_dynamics`, which skips the structural zeros of `M`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smc<R, const N: usize> {
    lambda: [R; N],
    k: [R; N],
    k_over_phi: [R; N],
    /// `None` for a unit scale.
    scale: Option<R>,
}

impl<R: Real, const N: usize> Smc<R, N> {
    /// The law for `gains` (all positive, as the scenario loader checks) on a nominal model
    /// scaled by `scale` ([`SmcModel::scale`]).
    #[must_use]
    pub fn new(gains: &SmcGains<R, N>, scale: R) -> Self {
        Smc {
            lambda: gains.lambda,
            k: gains.k,
            k_over_phi: core::array::from_fn(|i| gains.k[i] / gains.phi[i]),
            scale: if scale == R::ONE { None } else { Some(scale) },
        }
    }

    /// The torque at `(q, qd)` tracking `des` on the nominal `model`, compensating
    /// `known_external_torque` ([`SmcModel::known_external_torque`]).
    #[must_use]
    pub fn torque(
        &self,
        model: &impl Dynamics<N>,
        q: &[R; N],
        qd: &[R; N],
        des: &Desired<R, N>,
        known_external_torque: &[R; N],
    ) -> SmcOutput<R, N> {
        let ev: [R; N] = core::array::from_fn(|i| qd[i] - des.qd[i]);
        let s: [R; N] = core::array::from_fn(|i| ev[i] + self.lambda[i] * (q[i] - des.q[i]));
        // a = qdd_des - lambda (qd - qd_des), the acceleration that keeps s constant
        let a: [R; N] = core::array::from_fn(|i| des.qdd[i] - self.lambda[i] * ev[i]);
        let id = model.inverse_dynamics(q, qd, &a);
        let tau = core::array::from_fn(|i| {
            let nominal = match self.scale {
                None => id[i],
                Some(scale) => scale * id[i],
            };
            nominal - known_external_torque[i] - (s[i] * self.k_over_phi[i]).clamp_abs(self.k[i])
        });
        SmcOutput { tau, s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{self, Model, DOF};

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
        let out = smc(&Model, &gains, &nominal, &q, &qd, &des);
        let tau = model::inverse_dynamics(&q, &qd, &des.qdd);
        for ((s, got), want) in out.s.iter().zip(out.tau).zip(tau) {
            assert_eq!(*s, 0.0);
            assert!((got - want).abs() < 1e-12);
        }
    }

    /// `Smc` against Eq. 12-16 written out with `M`, `C qd + G` and a division by `phi`:
    /// equal to rounding, in and out of the boundary layer, with and without a scale.
    #[test]
    fn smc_is_eq_12_to_16() {
        let gains = SmcGains {
            lambda: [800.0, 600.0],
            k: [500.0, 400.0],
            phi: [1.0, 0.5],
        };
        for (i, scale) in [1.0, 0.8].into_iter().enumerate() {
            for j in 0..50 {
                let t = (i * 50 + j) as f64 * 0.37;
                let q = [0.3 * t.sin(), -0.2 * (1.3 * t).cos()];
                let qd = [0.5 * (0.7 * t).cos(), 0.4 * t.sin()];
                let des = Desired {
                    q: [q[0] + 1e-3 * (2.1 * t).sin(), q[1] - 4e-3 * t.cos()],
                    qd: [qd[0] - 0.3 * t.cos(), qd[1] + 0.2],
                    qdd: [1.0, -2.0],
                };
                let ext = [0.3 * t, -1.0];
                let nominal = SmcModel {
                    scale,
                    known_external_torque: ext,
                };
                let out = smc(&Model, &gains, &nominal, &q, &qd, &des);
                let (m, bias) = model::mass_matrix_and_bias(&q, &qd);
                for r in 0..DOF {
                    let ev = qd[r] - des.qd[r];
                    let s = ev + gains.lambda[r] * (q[r] - des.q[r]);
                    let a: [f64; DOF] = core::array::from_fn(|c| {
                        des.qdd[c] - gains.lambda[c] * (qd[c] - des.qd[c])
                    });
                    let ma: f64 = (0..DOF).map(|c| m[r][c] * a[c]).sum();
                    let want = scale * (ma + bias[r]) - ext[r] - gains.k[r] * sat(s / gains.phi[r]);
                    assert!(
                        (out.tau[r] - want).abs() < 1e-9 * (1.0 + want.abs()),
                        "{out:?} vs {want}"
                    );
                    assert_eq!(out.s[r], s);
                }
            }
        }
    }

    /// The `f32` bit-pattern clamp equals the generic comparisons, NaN and signed zeros included.
    #[test]
    fn clamp_abs_f32_is_the_comparison() {
        fn generic(x: f32, b: f32) -> f32 {
            if x > b {
                b
            } else if x < -b {
                -b
            } else {
                x
            }
        }
        let values = [
            0.0,
            -0.0,
            1e-40,
            -1e-40,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.0000001,
            -1.0000001,
            3.0,
            -3.0,
            f32::MAX,
            -f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        for &x in &values {
            for b in [0.0, 1e-40, 1.0, 2.5, f32::MAX, f32::INFINITY] {
                assert_eq!(x.clamp_abs(b).to_bits(), generic(x, b).to_bits(), "{x} {b}");
            }
            assert!(f32::NAN.clamp_abs(x.abs()).is_nan());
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
        let tau = pd(&gains, &[0.0; DOF], &[0.0; DOF], &des.q, &des.qd);
        assert_eq!(tau, [5.0; DOF]);
        assert_eq!(sat(3.0), 1.0);
        assert_eq!(sat(-3.0), -1.0);
        assert_eq!(sat(0.25), 0.25);
    }
}
