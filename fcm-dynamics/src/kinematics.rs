//! Kinematics in link frames, from the D-H table: the world pose of every link frame, the
//! joint axes and origins, and per link its centre of mass and the geometric Jacobians of
//! it (linear, by cross products) and of the link's angular velocity.

use fcm_model::{Chain, Convention, JointKind};
use fcm_symbolic::{Arena, Id, Var};

use crate::builder::{Builder, M3, V3};

/// The chain's link frames in the base frame.
pub(crate) struct LinkFrames {
    /// Pose of every link frame: rotation rows and origin.
    pub(crate) frames: Vec<(M3, V3)>,
    /// The axis of every joint (unit).
    pub(crate) axes: Vec<V3>,
    /// A point on the axis of every joint.
    pub(crate) origins: Vec<V3>,
}

/// The world pose of every link frame, the product of the D-H transforms, with the axis
/// and an origin of every joint.
pub(crate) fn link_frames(b: &mut Builder, chain: &Chain, q: &[Var]) -> LinkFrames {
    let n = chain.dof();
    let zero = b.ar.int(0);
    let one = b.ar.int(1);
    let mut rot: M3 = [[one, zero, zero], [zero, one, zero], [zero, zero, one]];
    let mut pos: V3 = [zero, zero, zero];
    let mut axes: Vec<V3> = Vec::with_capacity(n);
    let mut origins: Vec<V3> = Vec::with_capacity(n);
    let mut frames: Vec<(M3, V3)> = Vec::with_capacity(n);
    for (i, joint) in chain.joints.iter().enumerate() {
        let k = i + 1;
        let (ca, sa) = b.angle(&format!("alpha{k}"), &joint.alpha);
        let (ct, st, d) = b.joint_motion(joint, k, q[i]);
        let a = b.param(&format!("a{k}"), joint.a);
        let (local_r, local_p): (M3, V3) = match chain.convention {
            Convention::Standard => {
                let m = |ar: &mut Arena, x: Id, y: Id| ar.mul(x, y);
                let st_ca = m(&mut b.ar, st, ca);
                let st_sa = m(&mut b.ar, st, sa);
                let ct_ca = m(&mut b.ar, ct, ca);
                let ct_sa = m(&mut b.ar, ct, sa);
                let n_st_ca = b.ar.neg(st_ca);
                let n_ct_sa = b.ar.neg(ct_sa);
                let act = m(&mut b.ar, a, ct);
                let ast = m(&mut b.ar, a, st);
                (
                    [[ct, n_st_ca, st_sa], [st, ct_ca, n_ct_sa], [zero, sa, ca]],
                    [act, ast, d],
                )
            }
            Convention::Modified => {
                let m = |ar: &mut Arena, x: Id, y: Id| ar.mul(x, y);
                let n_st = b.ar.neg(st);
                let ca_st = m(&mut b.ar, ca, st);
                let ca_ct = m(&mut b.ar, ca, ct);
                let sa_st = m(&mut b.ar, sa, st);
                let sa_ct = m(&mut b.ar, sa, ct);
                let n_sa = b.ar.neg(sa);
                let sad = m(&mut b.ar, sa, d);
                let n_sad = b.ar.neg(sad);
                let cad = m(&mut b.ar, ca, d);
                (
                    [[ct, n_st, zero], [ca_st, ca_ct, n_sa], [sa_st, sa_ct, ca]],
                    [a, n_sad, cad],
                )
            }
        };
        let local_r = local_r.map(|row| row.map(|x| b.s(x)));
        let local_p = local_p.map(|x| b.s(x));
        // joint i turns about z of link frame i-1 (standard) or of link frame i (modified)
        if chain.convention == Convention::Standard {
            axes.push([rot[0][2], rot[1][2], rot[2][2]]);
            origins.push(pos);
        }
        let moved = b.mat_vec(&rot, local_p);
        pos = b.add3(pos, moved);
        rot = b.mat_mul(&rot, &local_r);
        if chain.convention == Convention::Modified {
            axes.push([rot[0][2], rot[1][2], rot[2][2]]);
            origins.push(pos);
        }
        frames.push((rot, pos));
    }
    LinkFrames {
        frames,
        axes,
        origins,
    }
}

/// One link's centre of mass, its inertial data and its Jacobians.
pub(crate) struct LinkBody {
    /// The centre of mass in the base frame.
    pub(crate) com: V3,
    /// The mass.
    pub(crate) mass: Id,
    /// The inertia about the centre of mass, in the link frame.
    pub(crate) inertia: M3,
    /// Columns `0..=i` of the linear Jacobian of the centre of mass (base frame).
    pub(crate) jv: Vec<V3>,
    /// Columns `0..=i` of the angular Jacobian, in the link frame.
    pub(crate) jw: Vec<V3>,
}

/// Link `i` (0-based): its centre of mass and Jacobians in the link frames `lf`.
pub(crate) fn link_body(b: &mut Builder, chain: &Chain, lf: &LinkFrames, i: usize) -> LinkBody {
    let k = i + 1;
    let link = &chain.links[i];
    let (r_i, p_i) = lf.frames[i];
    let r = b.com(k, link);
    let off = b.mat_vec(&r_i, r);
    let com = b.add3(p_i, off);
    let mass = b.param(&format!("m{k}"), link.mass);
    let inertia = b.inertia(k, link);
    let zero = b.ar.int(0);
    let mut jv: Vec<V3> = Vec::with_capacity(i + 1);
    let mut jw: Vec<V3> = Vec::with_capacity(i + 1);
    for j in 0..=i {
        jv.push(point_jacobian_column(b, chain, lf, j, com));
        jw.push(match chain.joints[j].kind {
            JointKind::Revolute => b.mat_t_vec(&r_i, lf.axes[j]),
            JointKind::Prismatic => [zero; 3],
        });
    }
    LinkBody {
        com,
        mass,
        inertia,
        jv,
        jw,
    }
}

/// The linear Jacobian column of joint `j` at the point `p` (base frame).
pub(crate) fn point_jacobian_column(
    b: &mut Builder,
    chain: &Chain,
    lf: &LinkFrames,
    j: usize,
    p: V3,
) -> V3 {
    match chain.joints[j].kind {
        JointKind::Revolute => {
            let lever = b.sub3(p, lf.origins[j]);
            b.cross(lf.axes[j], lever)
        }
        JointKind::Prismatic => lf.axes[j],
    }
}
