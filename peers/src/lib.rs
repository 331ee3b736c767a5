//! fcm's generated functions as `extern "C"`, for the Pinocchio benchmark harness of
//! `../shared/peers` (`bench_pin.cpp`): `scripts/peers.sh` links this staticlib into the
//! harness, which then times fcm round-robin with Pinocchio on the same 64 states, in the
//! same process.
//!
//! For each model `<m>` (`cannon`, `puma560`, `panda`, and from URDF files `ur5` and
//! `panda_urdf`), with `N` joints:
//!
//! * `fcm_<m>_mcg(q, qd, M, C, G)`: `mass_coriolis_gravity`, `M` and `C` row-major `N×N`;
//! * `fcm_<m>_m(q, M)`, `fcm_<m>_c(q, qd, C)`, `fcm_<m>_g(q, G)`: the three alone;
//! * `fcm_<m>_id(q, qd, qdd, tau)`: the fused `inverse_dynamics`;
//! * `fcm_<m>_reg(q, qd, qdd, Y)`: the `regressor`, row-major `N×13N`;
//! * `fcm_<m>_params(pi)`: the model's standard parameters, `13N`;
//! * `fcm_<m>_dof()`: `N`;
//! * `fcm_<m>_did`, `fcm_<m>_fd`, `fcm_<m>_minv`, `fcm_<m>_dfd`: the derivatives of the
//!   inverse dynamics, forward dynamics, `M^-1` and the derivatives of forward dynamics
//!   (see `export_derivatives!`).

/// The Panda from its URDF (`tests/fixtures/urdf/panda.urdf`, fingers locked, tip
/// `panda_hand`), compiled by this crate's build script.
pub mod panda_urdf {
    fcm_runtime::include_model!("panda_urdf");
}

/// Reads `N` doubles.
///
/// # Safety
/// `p` points to `N` readable doubles.
unsafe fn read<const N: usize>(p: *const f64) -> [f64; N] {
    // SAFETY: the caller guarantees N readable doubles; read_unaligned needs no alignment.
    unsafe { core::ptr::read_unaligned(p as *const [f64; N]) }
}

/// Writes a row-major `N×N` matrix.
///
/// # Safety
/// `p` points to `N * N` writable doubles.
unsafe fn write_matrix<const N: usize>(p: *mut f64, m: &[[f64; N]; N]) {
    // SAFETY: the caller guarantees N*N writable doubles; [[f64; N]; N] is row-major.
    unsafe { core::ptr::write_unaligned(p as *mut [[f64; N]; N], *m) }
}

/// Writes `N` doubles.
///
/// # Safety
/// `p` points to `N` writable doubles.
unsafe fn write_vector<const N: usize>(p: *mut f64, v: &[f64; N]) {
    // SAFETY: the caller guarantees N writable doubles.
    unsafe { core::ptr::write_unaligned(p as *mut [f64; N], *v) }
}

macro_rules! export {
    ($module:path, $dof:ident, $mcg:ident, $m:ident, $c:ident, $g:ident, $id:ident, $reg:ident, $params:ident) => {
        /// The regressor `Y` (row-major, `N x 13N`) at `(q, qd, qdd)`.
        ///
        /// # Safety
        /// `q`, `qd`, `qdd` point to `N` doubles, `y` to `13 N * N`.
        #[no_mangle]
        pub unsafe extern "C" fn $reg(q: *const f64, qd: *const f64, qdd: *const f64, y: *mut f64) {
            use $module as model;
            // SAFETY: as documented above; [[f64; P]; N] is row-major.
            unsafe {
                let r = model::regressor(&read(q), &read(qd), &read(qdd));
                core::ptr::write_unaligned(y as *mut [[f64; model::PARAMETERS]; model::DOF], r)
            }
        }

        /// The model's standard parameters (`13 N`).
        ///
        /// # Safety
        /// `pi` points to `13 N` writable doubles.
        #[no_mangle]
        pub unsafe extern "C" fn $params(pi: *mut f64) {
            use $module as model;
            // SAFETY: as documented above.
            unsafe { write_vector(pi, &model::parameters::<f64>()) }
        }

        /// The number of joints.
        #[no_mangle]
        pub extern "C" fn $dof() -> i32 {
            use $module as model;
            model::DOF as i32
        }

        /// `M`, `C` (row-major) and `G` at `(q, qd)`.
        ///
        /// # Safety
        /// `q`, `qd`, `g` point to `N` doubles, `m` and `c` to `N * N`.
        #[no_mangle]
        pub unsafe extern "C" fn $mcg(
            q: *const f64,
            qd: *const f64,
            m: *mut f64,
            c: *mut f64,
            g: *mut f64,
        ) {
            use $module as model;
            // SAFETY: as documented above.
            unsafe {
                let (mm, cc, gg) = model::mass_coriolis_gravity(&read(q), &read(qd));
                write_matrix(m, &mm);
                write_matrix(c, &cc);
                write_vector(g, &gg);
            }
        }

        /// `M` (row-major) at `q`.
        ///
        /// # Safety
        /// `q` points to `N` doubles, `m` to `N * N`.
        #[no_mangle]
        pub unsafe extern "C" fn $m(q: *const f64, m: *mut f64) {
            use $module as model;
            // SAFETY: as documented above.
            unsafe { write_matrix(m, &model::mass_matrix(&read(q))) }
        }

        /// `C` (row-major) at `(q, qd)`.
        ///
        /// # Safety
        /// `q`, `qd` point to `N` doubles, `c` to `N * N`.
        #[no_mangle]
        pub unsafe extern "C" fn $c(q: *const f64, qd: *const f64, c: *mut f64) {
            // SAFETY: as documented above.
            unsafe {
                use $module as model;
                let cc = model::coriolis_matrix(&read(q), &read(qd));
                write_matrix(c, &cc)
            }
        }

        /// `G` at `q`.
        ///
        /// # Safety
        /// `q` and `g` point to `N` doubles.
        #[no_mangle]
        pub unsafe extern "C" fn $g(q: *const f64, g: *mut f64) {
            use $module as model;
            // SAFETY: as documented above.
            unsafe { write_vector(g, &model::gravity(&read(q))) }
        }

        /// `tau = M qdd + C qd + G`, fused.
        ///
        /// # Safety
        /// `q`, `qd`, `qdd` and `tau` point to `N` doubles.
        #[no_mangle]
        pub unsafe extern "C" fn $id(
            q: *const f64,
            qd: *const f64,
            qdd: *const f64,
            tau: *mut f64,
        ) {
            // SAFETY: as documented above.
            unsafe {
                use $module as model;
                let t = model::inverse_dynamics(&read(q), &read(qd), &read(qdd));
                write_vector(tau, &t)
            }
        }
    };
}

/// The derivatives and forward dynamics of one model: `fcm_<m>_did(q, qd, qdd, tau, dtau_dq,
/// dtau_dqd)` (`inverse_dynamics_derivatives`), `fcm_<m>_fd(q, qd, tau, qdd)`
/// (`forward_dynamics`), `fcm_<m>_minv(q, Minv)` (`mass_matrix_inverse`, full) and
/// `fcm_<m>_dfd(q, qd, tau, qdd, dqdd_dq, dqdd_dqd, Minv)` (the runtime's
/// `forward_dynamics_derivatives`); matrices row-major, row `i` the quantity's entry `i`.
macro_rules! export_derivatives {
    ($module:path, $did:ident, $fd:ident, $minv:ident, $dfd:ident) => {
        /// `(tau, d tau / d q, d tau / d qd)` at `(q, qd, qdd)`.
        ///
        /// # Safety
        /// `q`, `qd`, `qdd`, `tau` point to `N` doubles, `dq` and `dqd` to `N * N`.
        #[no_mangle]
        pub unsafe extern "C" fn $did(
            q: *const f64,
            qd: *const f64,
            qdd: *const f64,
            tau: *mut f64,
            dq: *mut f64,
            dqd: *mut f64,
        ) {
            use $module as model;
            // SAFETY: as documented above.
            unsafe {
                let (t, a, b) =
                    model::inverse_dynamics_derivatives(&read(q), &read(qd), &read(qdd));
                write_vector(tau, &t);
                write_matrix(dq, &a);
                write_matrix(dqd, &b);
            }
        }

        /// `qdd` of forward dynamics at `(q, qd, tau)`.
        ///
        /// # Safety
        /// `q`, `qd`, `tau`, `qdd` point to `N` doubles.
        #[no_mangle]
        pub unsafe extern "C" fn $fd(
            q: *const f64,
            qd: *const f64,
            tau: *const f64,
            qdd: *mut f64,
        ) {
            use $module as model;
            // SAFETY: as documented above.
            unsafe {
                write_vector(
                    qdd,
                    &model::forward_dynamics(&read(q), &read(qd), &read(tau)),
                )
            }
        }

        /// `M^-1` (full, row-major) at `q`.
        ///
        /// # Safety
        /// `q` points to `N` doubles, `minv` to `N * N`.
        #[no_mangle]
        pub unsafe extern "C" fn $minv(q: *const f64, minv: *mut f64) {
            use $module as model;
            // SAFETY: as documented above.
            unsafe { write_matrix(minv, &model::mass_matrix_inverse(&read(q))) }
        }

        /// `(qdd, d qdd / d q, d qdd / d qd, M^-1)` at `(q, qd, tau)`.
        ///
        /// # Safety
        /// `q`, `qd`, `tau`, `qdd` point to `N` doubles, `dq`, `dqd`, `minv` to `N * N`.
        #[no_mangle]
        pub unsafe extern "C" fn $dfd(
            q: *const f64,
            qd: *const f64,
            tau: *const f64,
            qdd: *mut f64,
            dq: *mut f64,
            dqd: *mut f64,
            minv: *mut f64,
        ) {
            use $module as model;
            // SAFETY: as documented above.
            unsafe {
                let (a, b, c, d) = fcm_runtime::dynamics::forward_dynamics_derivatives(
                    &model::Model,
                    &read(q),
                    &read(qd),
                    &read(tau),
                );
                write_vector(qdd, &a);
                write_matrix(dq, &b);
                write_matrix(dqd, &c);
                write_matrix(minv, &d);
            }
        }
    };
}

export_derivatives!(
    fcm_test_models::fcm,
    fcm_cannon_did,
    fcm_cannon_fd,
    fcm_cannon_minv,
    fcm_cannon_dfd
);
export_derivatives!(
    fcm_test_models::puma560,
    fcm_puma560_did,
    fcm_puma560_fd,
    fcm_puma560_minv,
    fcm_puma560_dfd
);
export_derivatives!(
    fcm_test_models::panda,
    fcm_panda_did,
    fcm_panda_fd,
    fcm_panda_minv,
    fcm_panda_dfd
);
export_derivatives!(
    fcm_test_models::ur5,
    fcm_ur5_did,
    fcm_ur5_fd,
    fcm_ur5_minv,
    fcm_ur5_dfd
);
export_derivatives!(
    panda_urdf,
    fcm_panda_urdf_did,
    fcm_panda_urdf_fd,
    fcm_panda_urdf_minv,
    fcm_panda_urdf_dfd
);

export!(
    fcm_test_models::fcm,
    fcm_cannon_dof,
    fcm_cannon_mcg,
    fcm_cannon_m,
    fcm_cannon_c,
    fcm_cannon_g,
    fcm_cannon_id,
    fcm_cannon_reg,
    fcm_cannon_params
);
export!(
    fcm_test_models::puma560,
    fcm_puma560_dof,
    fcm_puma560_mcg,
    fcm_puma560_m,
    fcm_puma560_c,
    fcm_puma560_g,
    fcm_puma560_id,
    fcm_puma560_reg,
    fcm_puma560_params
);
export!(
    fcm_test_models::panda,
    fcm_panda_dof,
    fcm_panda_mcg,
    fcm_panda_m,
    fcm_panda_c,
    fcm_panda_g,
    fcm_panda_id,
    fcm_panda_reg,
    fcm_panda_params
);
export!(
    fcm_test_models::ur5,
    fcm_ur5_dof,
    fcm_ur5_mcg,
    fcm_ur5_m,
    fcm_ur5_c,
    fcm_ur5_g,
    fcm_ur5_id,
    fcm_ur5_reg,
    fcm_ur5_params
);
export!(
    panda_urdf,
    fcm_panda_urdf_dof,
    fcm_panda_urdf_mcg,
    fcm_panda_urdf_m,
    fcm_panda_urdf_c,
    fcm_panda_urdf_g,
    fcm_panda_urdf_id,
    fcm_panda_urdf_reg,
    fcm_panda_urdf_params
);

#[cfg(test)]
mod tests {
    use super::*;

    /// The C entry points write what the generated functions return.
    #[test]
    fn entry_points_write_the_generated_values() {
        let q = [0.3, -0.7, 0.2, 1.1, -0.4, 0.9, 0.5];
        let qd = [0.1, 0.2, -0.3, 0.4, -0.5, 0.6, -0.7];
        let qdd = [1.0, -1.0, 0.5, -0.5, 0.25, -0.25, 2.0];
        let (mut m, mut c, mut g, mut tau) = ([0.0; 49], [0.0; 49], [0.0; 7], [0.0; 7]);
        assert_eq!(fcm_panda_dof(), 7);
        // SAFETY: 7 joints; every buffer is large enough.
        unsafe {
            fcm_panda_mcg(
                q.as_ptr(),
                qd.as_ptr(),
                m.as_mut_ptr(),
                c.as_mut_ptr(),
                g.as_mut_ptr(),
            );
            fcm_panda_id(q.as_ptr(), qd.as_ptr(), qdd.as_ptr(), tau.as_mut_ptr());
        }
        let (mm, cc, gg) = fcm_test_models::panda::mass_coriolis_gravity(&q, &qd);
        for i in 0..7 {
            assert_eq!(g[i], gg[i]);
            let mut want = gg[i];
            for j in 0..7 {
                assert_eq!(m[7 * i + j], mm[i][j]);
                assert_eq!(c[7 * i + j], cc[i][j]);
                want += mm[i][j] * qdd[j] + cc[i][j] * qd[j];
            }
            assert!((tau[i] - want).abs() < 1e-9 * (1.0 + want.abs()));
        }
        let mut m2 = [0.0; 4];
        // SAFETY: 2 joints.
        unsafe { fcm_cannon_m(q.as_ptr(), m2.as_mut_ptr()) };
        assert_eq!(m2[1], 0.0);
        assert_eq!(fcm_cannon_dof(), 2);
        assert_eq!(fcm_puma560_dof(), 6);
    }
}
