//! The tool's kinematics and the joint torques of external forces: the tool point and
//! axis, the tool point's 3 x n linear Jacobian `J` and `J^T f` for a force `f` at it, and
//! `sum_k Jv_k^T f_k` for one force `f_k` per link at its centre of mass.

use fcm_model::Chain;
use fcm_symbolic::{Id, Var, VarKind};

use crate::builder::{Builder, V3};
use crate::kinematics::{point_jacobian_column, LinkFrames};

/// The tool's kinematics and the torques of a force at the tool point.
pub(crate) struct Tool {
    /// Tool point in the base frame.
    pub(crate) position: V3,
    /// Tool axis (unit) in the base frame.
    pub(crate) axis: V3,
    /// Linear Jacobian of the tool point, 3 x n.
    pub(crate) jacobian: Vec<Vec<Id>>,
    /// `J^T f`.
    pub(crate) force_torque: Vec<Id>,
}

/// The tool point and axis of `chain` in the link frames `lf`, its Jacobian and the
/// torques `J^T f` of the force with components `force` (base frame).
pub(crate) fn tool(b: &mut Builder, chain: &Chain, lf: &LinkFrames, force: &[Var; 3]) -> Tool {
    let n = chain.dof();
    let zero = b.ar.int(0);
    let tool = &chain.tool;
    let tl = tool.link.min(n.saturating_sub(1));
    let (r_t, p_t) = lf.frames[tl];
    let point = tool.point.map(|x| b.num(x));
    let axis = tool.axis.map(|x| b.num(x));
    let off = b.mat_vec(&r_t, point);
    let position = b.add3(p_t, off);
    let axis = b.mat_vec(&r_t, axis);
    let mut jacobian = vec![vec![zero; n]; 3];
    for j in 0..=tl {
        let col = point_jacobian_column(b, chain, lf, j, position);
        for (row, x) in jacobian.iter_mut().zip(col) {
            row[j] = x;
        }
    }
    let f_ids = force.map(|v| b.ar.var(v));
    let force_torque: Vec<Id> = (0..n)
        .map(|j| {
            let col = [jacobian[0][j], jacobian[1][j], jacobian[2][j]];
            b.dot(col, f_ids)
        })
        .collect();
    Tool {
        position,
        axis,
        jacobian,
        force_torque,
    }
}

/// The symbols `fkx, fky, fkz` of a force at the centre of mass of each link `k` of `n`.
pub(crate) fn link_force_symbols(b: &mut Builder, n: usize) -> Vec<[Var; 3]> {
    (1..=n)
        .map(|k| ["x", "y", "z"].map(|c| b.ar.symbol(&format!("f{k}{c}"), VarKind::Rate)))
        .collect()
}

/// `sum_k Jv_k^T f_k`: the joint torques of the forces `link_forces` at the centres of
/// mass, whose Jacobians (columns `0..=k`) are `com_jacobians`.
pub(crate) fn com_force_torque(
    b: &mut Builder,
    com_jacobians: &[Vec<V3>],
    link_forces: &[[Var; 3]],
) -> Vec<Id> {
    let n = com_jacobians.len();
    let mut torques: Vec<Id> = Vec::with_capacity(n);
    for j in 0..n {
        let mut terms = Vec::new();
        for (i, jv) in com_jacobians.iter().enumerate() {
            if let Some(col) = jv.get(j) {
                let fi = link_forces[i].map(|v| b.ar.var(v));
                terms.push(b.dot(*col, fi));
            }
        }
        let x = b.ar.sum(&terms);
        torques.push(b.s(x));
    }
    torques
}
