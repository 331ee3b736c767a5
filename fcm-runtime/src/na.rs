//! Every function of [`Dynamics`] on nalgebra types (feature `nalgebra`), for any model:
//! `na::mass_matrix(&model::Model, &q)` with `q: SVector<f64, 2>`. Forward dynamics too.
//!
//! fcm-runtime depends on nalgebra with its default features off, so that this module also
//! builds without `std`; the statically sized vectors and matrices used here need none of
//! nalgebra's features.

use nalgebra::{SMatrix, SVector, Scalar};

use crate::{Dynamics, Real};

fn arr<R: Real + Scalar, const N: usize>(v: &SVector<R, N>) -> [R; N] {
    core::array::from_fn(|i| v[i])
}

fn vector<R: Real + Scalar, const N: usize>(a: [R; N]) -> SVector<R, N> {
    SVector::from_fn(|i, _| a[i])
}

fn matrix<R: Real + Scalar, const C: usize, const RR: usize>(a: [[R; C]; RR]) -> SMatrix<R, RR, C> {
    SMatrix::from_fn(|r, c| a[r][c])
}

/// [`Dynamics::mass_matrix`].
pub fn mass_matrix<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
) -> SMatrix<R, N, N> {
    matrix(model.mass_matrix(&arr(q)))
}

/// [`Dynamics::coriolis_matrix`].
pub fn coriolis_matrix<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
    qd: &SVector<R, N>,
) -> SMatrix<R, N, N> {
    matrix(model.coriolis_matrix(&arr(q), &arr(qd)))
}

/// [`Dynamics::coriolis_torque`].
pub fn coriolis_torque<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
    qd: &SVector<R, N>,
) -> SVector<R, N> {
    vector(model.coriolis_torque(&arr(q), &arr(qd)))
}

/// [`Dynamics::gravity`].
pub fn gravity<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
) -> SVector<R, N> {
    vector(model.gravity(&arr(q)))
}

/// [`Dynamics::potential_energy`].
pub fn potential_energy<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
) -> R {
    model.potential_energy(&arr(q))
}

/// [`Dynamics::mass_coriolis_gravity`].
#[allow(clippy::type_complexity)]
pub fn mass_coriolis_gravity<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
    qd: &SVector<R, N>,
) -> (SMatrix<R, N, N>, SMatrix<R, N, N>, SVector<R, N>) {
    let (m, c, g) = model.mass_coriolis_gravity(&arr(q), &arr(qd));
    (matrix(m), matrix(c), vector(g))
}

/// [`Dynamics::mass_matrix_and_bias`].
pub fn mass_matrix_and_bias<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
    qd: &SVector<R, N>,
) -> (SMatrix<R, N, N>, SVector<R, N>) {
    let (m, b) = model.mass_matrix_and_bias(&arr(q), &arr(qd));
    (matrix(m), vector(b))
}

/// [`Dynamics::inverse_dynamics`].
pub fn inverse_dynamics<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
    qd: &SVector<R, N>,
    qdd: &SVector<R, N>,
) -> SVector<R, N> {
    vector(model.inverse_dynamics(&arr(q), &arr(qd), &arr(qdd)))
}

/// [`crate::dynamics::forward_dynamics`]; `None` if `M(q)` is not positive definite.
pub fn forward_dynamics<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
    qd: &SVector<R, N>,
    tau: &SVector<R, N>,
) -> Option<SVector<R, N>> {
    crate::dynamics::forward_dynamics(model, &arr(q), &arr(qd), &arr(tau)).map(vector)
}

/// [`Dynamics::tool_position`].
pub fn tool_position<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
) -> SVector<R, 3> {
    vector(model.tool_position(&arr(q)))
}

/// [`Dynamics::tool_axis`].
pub fn tool_axis<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
) -> SVector<R, 3> {
    vector(model.tool_axis(&arr(q)))
}

/// [`Dynamics::tool_jacobian`].
pub fn tool_jacobian<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
) -> SMatrix<R, 3, N> {
    matrix(model.tool_jacobian(&arr(q)))
}

/// [`Dynamics::tool_force_torque`].
pub fn tool_force_torque<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
    f: &SVector<R, 3>,
) -> SVector<R, N> {
    vector(model.tool_force_torque(&arr(q), &arr(f)))
}

/// [`Dynamics::com_force_torque`]: column `k` of `f` is the force on link `k`.
pub fn com_force_torque<R: Real + Scalar, const N: usize>(
    model: &impl Dynamics<N>,
    q: &SVector<R, N>,
    f: &SMatrix<R, 3, N>,
) -> SVector<R, N> {
    let forces: [[R; 3]; N] = core::array::from_fn(|k| core::array::from_fn(|i| f[(i, k)]));
    vector(model.com_force_torque(&arr(q), &forces))
}
