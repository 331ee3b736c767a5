//! Forward kinematics by literal products of the elementary 4x4 transforms, and the tool.

use crate::model::{RefJoint, RefModel};
use fcm_model::{Convention, JointKind};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Vector3};

/// The transform of frame `i` in frame `i-1` for joint `j` at position `q`: fcm-model's
/// numeric D-H transform (literal products of the elementary transforms), as nalgebra.
pub(crate) fn joint_transform(convention: Convention, j: &RefJoint, q: f64) -> Matrix4<f64> {
    let t = j.transform(convention, q);
    Matrix4::from_fn(|r, c| t[r][c])
}

/// Rotation block of a homogeneous transform.
pub(crate) fn rotation(t: &Matrix4<f64>) -> Matrix3<f64> {
    t.fixed_view::<3, 3>(0, 0).into_owned()
}

/// Translation block of a homogeneous transform.
pub(crate) fn translation(t: &Matrix4<f64>) -> Vector3<f64> {
    t.fixed_view::<3, 1>(0, 3).into_owned()
}

/// The pose (homogeneous transform) of each link's frame in the base frame: element `i` is
/// frame `i + 1` of the D-H table, the frame of link `i`.
///
/// # Panics
/// If `q.len() != m.dof()`.
pub fn forward_kinematics(m: &RefModel, q: &[f64]) -> Vec<Matrix4<f64>> {
    m.check("q", q);
    let mut t = Matrix4::identity();
    m.joints
        .iter()
        .zip(q)
        .map(|(j, &qi)| {
            t *= joint_transform(m.convention, j, qi);
            t
        })
        .collect()
}

/// For each joint, its axis direction and a point on it, in the base frame, given the frames
/// from [`forward_kinematics`].
pub(crate) fn joint_axes(
    m: &RefModel,
    frames: &[Matrix4<f64>],
) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    (0..m.dof())
        .map(|i| {
            let t = match m.convention {
                // about z_{i-1}: the frame before the joint's transform
                Convention::Standard if i == 0 => Matrix4::identity(),
                Convention::Standard => frames[i - 1],
                // about z_i: the frame after it
                Convention::Modified => frames[i],
                // about the axis u of the frame after it, which its own rotation keeps
                Convention::Urdf => {
                    let u = Vector3::from(m.joints[i].axis);
                    return (rotation(&frames[i]) * u, translation(&frames[i]));
                }
            };
            (rotation(&t).column(2).into_owned(), translation(&t))
        })
        .collect()
}

/// The tool point in the base frame.
///
/// # Panics
/// If `q.len() != m.dof()`.
pub fn tool_position(m: &RefModel, q: &[f64]) -> Vector3<f64> {
    let t = forward_kinematics(m, q)[m.tool.link];
    rotation(&t) * m.tool.point + translation(&t)
}

/// The tool axis in the base frame.
///
/// # Panics
/// If `q.len() != m.dof()`.
pub fn tool_axis(m: &RefModel, q: &[f64]) -> Vector3<f64> {
    let t = forward_kinematics(m, q)[m.tool.link];
    rotation(&t) * m.tool.axis
}

/// The `3 x n` linear Jacobian of the tool point: `d tool_position / dq`.
///
/// # Panics
/// If `q.len() != m.dof()`.
pub fn tool_jacobian(m: &RefModel, q: &[f64]) -> DMatrix<f64> {
    point_jacobian(m, q, m.tool.link, &m.tool.point)
}

/// The `3 x n` linear Jacobian of a point fixed to link `link` (given in that link's
/// frame): `d p / dq`. Columns of joints beyond the link are zero.
///
/// # Panics
/// If `q.len() != m.dof()` or `link >= m.dof()`.
pub fn point_jacobian(m: &RefModel, q: &[f64], link: usize, point: &Vector3<f64>) -> DMatrix<f64> {
    let frames = forward_kinematics(m, q);
    let t = frames[link];
    let p = rotation(&t) * point + translation(&t);
    let mut jac = DMatrix::zeros(3, m.dof());
    for (i, (z, o)) in joint_axes(m, &frames)
        .into_iter()
        .enumerate()
        .take(link + 1)
    {
        let col = match m.joints[i].kind {
            JointKind::Revolute => z.cross(&(p - o)),
            JointKind::Prismatic => z,
        };
        jac.set_column(i, &col);
    }
    jac
}

/// The joint torques `sum_k Jv_k^T f_k` of one force per link (base frame, N), `forces[k]`
/// applied at link `k`'s centre of mass.
///
/// # Panics
/// If `q.len() != m.dof()` or `forces.len() != m.dof()`.
pub fn com_force_torque(m: &RefModel, q: &[f64], forces: &[Vector3<f64>]) -> DVector<f64> {
    assert_eq!(forces.len(), m.dof(), "one force per link");
    let mut tau = DVector::zeros(m.dof());
    for (k, (link, f)) in m.links.iter().zip(forces).enumerate() {
        tau += point_jacobian(m, q, k, &link.com).transpose() * f;
    }
    tau
}

/// The potential energy `P = -sum_i m_i g . p_ci` (zero at the base origin), J.
///
/// # Panics
/// If `q.len() != m.dof()`.
pub fn potential_energy(m: &RefModel, q: &[f64]) -> f64 {
    forward_kinematics(m, q)
        .iter()
        .zip(&m.links)
        .map(|(t, l)| -l.mass * m.gravity.dot(&(rotation(t) * l.com + translation(t))))
        .sum()
}
