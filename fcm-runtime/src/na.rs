//! The generated functions on nalgebra types (feature `nalgebra`).

use nalgebra::{SMatrix, SVector, Scalar};

use crate::model::{self, DOF};
use crate::Real;

/// Joint-space vector.
pub type JointVector<R> = SVector<R, DOF>;
/// Joint-space matrix.
pub type JointMatrix<R> = SMatrix<R, DOF, DOF>;

fn arr<R: Real + Scalar>(v: &JointVector<R>) -> [R; DOF] {
    core::array::from_fn(|i| v[i])
}

fn vec<R: Real + Scalar>(a: [R; DOF]) -> JointVector<R> {
    JointVector::from_fn(|i, _| a[i])
}

fn mat<R: Real + Scalar, const C: usize, const RR: usize>(a: [[R; C]; RR]) -> SMatrix<R, RR, C> {
    SMatrix::from_fn(|r, c| a[r][c])
}

/// [`model::mass_matrix`].
pub fn mass_matrix<R: Real + Scalar>(q: &JointVector<R>) -> JointMatrix<R> {
    mat(model::mass_matrix(&arr(q)))
}

/// [`model::coriolis_matrix`].
pub fn coriolis_matrix<R: Real + Scalar>(
    q: &JointVector<R>,
    qd: &JointVector<R>,
) -> JointMatrix<R> {
    mat(model::coriolis_matrix(&arr(q), &arr(qd)))
}

/// [`model::gravity`].
pub fn gravity<R: Real + Scalar>(q: &JointVector<R>) -> JointVector<R> {
    vec(model::gravity(&arr(q)))
}

/// [`model::inverse_dynamics`].
pub fn inverse_dynamics<R: Real + Scalar>(
    q: &JointVector<R>,
    qd: &JointVector<R>,
    qdd: &JointVector<R>,
) -> JointVector<R> {
    vec(model::inverse_dynamics(&arr(q), &arr(qd), &arr(qdd)))
}

/// [`model::tool_position`].
pub fn tool_position<R: Real + Scalar>(q: &JointVector<R>) -> SVector<R, 3> {
    let p = model::tool_position(&arr(q));
    SVector::<R, 3>::from_fn(|i, _| p[i])
}

/// [`model::tool_jacobian`].
pub fn tool_jacobian<R: Real + Scalar>(q: &JointVector<R>) -> SMatrix<R, 3, DOF> {
    mat(model::tool_jacobian(&arr(q)))
}

/// [`model::tool_force_torque`].
pub fn tool_force_torque<R: Real + Scalar>(
    q: &JointVector<R>,
    f: &SVector<R, 3>,
) -> JointVector<R> {
    vec(model::tool_force_torque(&arr(q), &[f[0], f[1], f[2]]))
}
