//! The recursive formulation over symbols, in joint frames: frame `i` has its z axis along
//! joint `i`'s axis and its origin on it. `M` by the composite-rigid-body algorithm (CRBA),
//! `tau` by recursive Newton-Euler (RNEA). Every intermediate vector is frozen into a shared
//! temporary (SYMORO's customised approach), so the equations grow with the chain instead
//! of exploding.

use fcm_model::{Chain, Convention, JointKind};
use fcm_symbolic::{Id, Number, Var};

use crate::builder::{Builder, M3, V3};
use crate::lagrangian::Dynamics;

/// The inertial data of one link about its joint frame's origin.
pub(crate) struct JointFrameBody {
    mass: Id,
    /// First moment `m r` (r: centre of mass in the joint frame).
    first_moment: V3,
    /// Rotational inertia about the joint frame's origin.
    inertia: M3,
}

/// Constant transform from joint frame `i-1` to the frame in which joint `i` turns:
/// `Rx(alpha_c) Tx(a_c)`, then `Rz(theta) Tz(d)`.
pub(crate) struct JointFrames {
    /// Rotation of joint frame `i` in joint frame `i-1`.
    rot: Vec<M3>,
    /// Origin of joint frame `i` in joint frame `i-1`.
    pos: Vec<V3>,
    /// Link data in joint frames.
    bodies: Vec<JointFrameBody>,
    /// The kind of every joint.
    kinds: Vec<JointKind>,
}

/// Joint frames, relative transforms and link data in them, from the D-H table.
pub(crate) fn joint_frames(b: &mut Builder, chain: &Chain, q: &[Var]) -> JointFrames {
    let n = chain.dof();
    let zero = b.ar.int(0);
    let one = b.ar.int(1);
    let mut out = JointFrames {
        rot: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        bodies: Vec::with_capacity(n),
        kinds: Vec::with_capacity(n),
    };
    for (i, joint) in chain.joints.iter().enumerate() {
        let k = i + 1;
        // the constant part: Rx(alpha_c) Tx(a_c)
        let (a_c, ca, sa) = match chain.convention {
            Convention::Modified => {
                let (ca, sa) = b.angle(&format!("alpha{k}"), &joint.alpha);
                (b.param(&format!("a{k}"), joint.a), ca, sa)
            }
            Convention::Standard if i == 0 => (zero, one, zero),
            Convention::Standard => {
                let prev = &chain.joints[i - 1];
                let (ca, sa) = b.angle(&format!("alpha{i}"), &prev.alpha);
                (b.param(&format!("a{i}"), prev.a), ca, sa)
            }
        };
        let (ct, st, d) = b.joint_motion(joint, k, q[i]);
        let (ct, st, d) = (b.s(ct), b.s(st), b.s(d));
        let rxa = b.rx(ca, sa);
        let nst = b.ar.neg(st);
        let rz = [[ct, nst, zero], [st, ct, zero], [zero, zero, one]];
        out.rot.push(b.mat_mul(&rxa, &rz));
        let sad = b.ar.mul(sa, d);
        let nsad = b.ar.neg(sad);
        let cad = b.ar.mul(ca, d);
        out.pos.push([a_c, b.s(nsad), b.s(cad)]);
        out.kinds.push(joint.kind);

        // link i's data, given in link frame i, moved into joint frame i
        let link = &chain.links[i];
        let mass = b.param(&format!("m{k}"), link.mass);
        let r = b.com(k, link);
        let ic = b.inertia(k, link);
        let (r, ic) = match chain.convention {
            Convention::Modified => (r, ic),
            Convention::Standard => {
                // link frame i = joint frame i * Tx(a_i) Rx(alpha_i)
                let (ca, sa) = b.angle(&format!("alpha{k}"), &joint.alpha);
                let rl = b.rx(ca, sa);
                let a = b.param(&format!("a{k}"), joint.a);
                let rr = b.mat_vec(&rl, r);
                let r = b.add3([a, zero, zero], rr);
                let tmp = b.mat_mul(&rl, &ic);
                let ic = b.mat_mul(&tmp, &Builder::transpose(&rl));
                (r, ic)
            }
        };
        let h = b.scale3(mass, r);
        // J = Ic + m (|r|^2 1 - r r^T) = Ic + |r|^2 m 1 - r h^T
        let rr = b.dot(r, r);
        let mut inertia = ic;
        for (row, irow) in inertia.iter_mut().enumerate() {
            for (col, x) in irow.iter_mut().enumerate() {
                let rh = b.ar.mul(r[row], h[col]);
                let mut t = vec![*x];
                t.push(b.ar.neg(rh));
                if row == col {
                    t.push(b.ar.mul(mass, rr));
                }
                let e = b.ar.sum(&t);
                *x = b.s(e);
            }
        }
        out.bodies.push(JointFrameBody {
            mass,
            first_moment: h,
            inertia,
        });
    }
    out
}

/// `M(q)` by the composite-rigid-body algorithm.
pub(crate) fn crba(b: &mut Builder, jf: &JointFrames) -> Vec<Vec<Id>> {
    let n = jf.rot.len();
    let zero = b.ar.int(0);
    let mut m = vec![vec![zero; n]; n];
    // composite bodies, tip to base
    let mut comp: Vec<(Id, V3, M3)> = jf
        .bodies
        .iter()
        .map(|x| (x.mass, x.first_moment, x.inertia))
        .collect();
    for i in (1..n).rev() {
        let (mc, hc, jc) = comp[i];
        let (r, p) = (jf.rot[i], jf.pos[i]);
        let h1 = b.mat_vec(&r, hc);
        let rj = b.mat_mul(&r, &jc);
        let j1 = b.mat_mul(&rj, &Builder::transpose(&r));
        let mp = b.scale3(mc, p);
        let pp = b.dot(p, p);
        let ph = b.dot(p, h1);
        let (pm, hm, jm) = comp[i - 1];
        let mass = b.ar.add(pm, mc);
        let mass = b.freeze(mass);
        let hsum = b.add3(hm, h1);
        let h = b.add3(hsum, mp);
        let h = b.freeze3(h);
        let mut jn = jm;
        for row in 0..3 {
            for col in row..3 {
                // J1 + mc (|p|^2 1 - p p^T) + (2 p.h1 1 - p h1^T - h1 p^T)
                let mut t = vec![jm[row][col], j1[row][col]];
                let mpp = b.ar.mul(mp[row], p[col]);
                t.push(b.ar.neg(mpp));
                let x1 = b.ar.mul(p[row], h1[col]);
                let x2 = b.ar.mul(h1[row], p[col]);
                t.push(b.ar.neg(x1));
                t.push(b.ar.neg(x2));
                if row == col {
                    t.push(b.ar.mul(mc, pp));
                    t.push(b.ar.scale(ph, Number::int(2)));
                }
                let e = b.ar.sum(&t);
                let e = b.freeze(e);
                jn[row][col] = e;
                jn[col][row] = e;
            }
        }
        comp[i - 1] = (mass, h, jn);
    }
    for i in 0..n {
        let (mc, hc, jc) = comp[i];
        // wrench (force f, moment n about the origin) of composite i under unit qdd_i
        let (mut f, mut nm) = match jf.kinds[i] {
            JointKind::Revolute => {
                let nhy = b.ar.neg(hc[1]);
                ([nhy, hc[0], zero], [jc[0][2], jc[1][2], jc[2][2]])
            }
            JointKind::Prismatic => {
                let nhx = b.ar.neg(hc[0]);
                ([zero, zero, mc], [hc[1], nhx, zero])
            }
        };
        m[i][i] = joint_component(jf.kinds[i], f, nm);
        for j in (0..i).rev() {
            let (r, p) = (jf.rot[j + 1], jf.pos[j + 1]);
            let f1 = b.mat_vec(&r, f);
            let n1 = b.mat_vec(&r, nm);
            let pf = b.cross(p, f1);
            let n2 = b.add3(n1, pf);
            f = b.freeze3(f1);
            nm = b.freeze3(n2);
            let x = joint_component(jf.kinds[j], f, nm);
            m[i][j] = x;
            m[j][i] = x;
        }
    }
    for row in m.iter_mut() {
        for x in row.iter_mut() {
            *x = b.s(*x);
        }
    }
    m
}

/// `tau(q, qd, qdd)` by recursive Newton-Euler (with gravity); `qd`, `qdd` may be zero
/// nodes.
fn rnea(b: &mut Builder, jf: &JointFrames, gravity: V3, qd: &[Id], qdd: &[Id]) -> Vec<Id> {
    let n = jf.rot.len();
    let zero = b.ar.int(0);
    let mut w: V3 = [zero; 3];
    let mut wd: V3 = [zero; 3];
    let mut a: V3 = gravity.map(|g| b.ar.neg(g));
    let mut forces: Vec<(V3, V3)> = Vec::with_capacity(n);
    for i in 0..n {
        let (r, p) = (jf.rot[i], jf.pos[i]);
        // acceleration of the new origin, in the parent frame, then rotated
        let wp = b.cross(w, p);
        let wwp = b.cross(w, wp);
        let wdp = b.cross(wd, p);
        let acc = b.add3(a, wdp);
        let acc = b.add3(acc, wwp);
        let mut ai = b.mat_t_vec(&r, acc);
        let wi0 = b.mat_t_vec(&r, w);
        let wdi0 = b.mat_t_vec(&r, wd);
        let (wi, wdi) = match jf.kinds[i] {
            JointKind::Revolute => {
                let z = [zero, zero, qd[i]];
                let wz = b.cross(wi0, z);
                let wd1 = b.add3(wdi0, wz);
                let wd2 = b.add3(wd1, [zero, zero, qdd[i]]);
                (b.add3(wi0, z), wd2)
            }
            JointKind::Prismatic => {
                let z = [zero, zero, qd[i]];
                let wz = b.cross(wi0, z);
                let two_wz = wz.map(|x| b.ar.scale(x, Number::int(2)));
                let a1 = b.add3(ai, two_wz);
                ai = b.add3(a1, [zero, zero, qdd[i]]);
                (wi0, wdi0)
            }
        };
        w = b.freeze3(wi);
        wd = b.freeze3(wdi);
        a = b.freeze3(ai);
        let body = &jf.bodies[i];
        let h = body.first_moment;
        // f = m a + wd x h + w x (w x h);  n = J wd + w x (J w) + h x a
        let ma = b.scale3(body.mass, a);
        let wdh = b.cross(wd, h);
        let wh = b.cross(w, h);
        let wwh = b.cross(w, wh);
        let f1 = b.add3(ma, wdh);
        let f = b.add3(f1, wwh);
        let jwd = b.mat_vec(&body.inertia, wd);
        let jw = b.mat_vec(&body.inertia, w);
        let wjw = b.cross(w, jw);
        let ha = b.cross(h, a);
        let n1 = b.add3(jwd, wjw);
        let nn = b.add3(n1, ha);
        forces.push((b.freeze3(f), b.freeze3(nn)));
    }
    let mut tau = vec![zero; n];
    let mut f_child: V3 = [zero; 3];
    let mut n_child: V3 = [zero; 3];
    for i in (0..n).rev() {
        let (fi, ni) = forces[i];
        let (f, nm) = if i + 1 < n {
            let (r, p) = (jf.rot[i + 1], jf.pos[i + 1]);
            let rf = b.mat_vec(&r, f_child);
            let rn = b.mat_vec(&r, n_child);
            let prf = b.cross(p, rf);
            let f = b.add3(fi, rf);
            let n1 = b.add3(ni, rn);
            (f, b.add3(n1, prf))
        } else {
            (fi, ni)
        };
        f_child = b.freeze3(f);
        n_child = b.freeze3(nm);
        tau[i] = joint_component(jf.kinds[i], f_child, n_child);
    }
    tau.into_iter().map(|x| b.s(x)).collect()
}

/// The component of a wrench (force `f`, moment `n`, in joint `j`'s frame) that joint `j`
/// transmits: the moment about its axis (revolute) or the force along it (prismatic).
fn joint_component(kind: JointKind, f: V3, n: V3) -> Id {
    match kind {
        JointKind::Revolute => n[2],
        JointKind::Prismatic => f[2],
    }
}

/// Replaces the closed forms of `tau` and `C qd` in `d` by Newton-Euler ones, and forms the
/// bias `C qd + G` the same way.
pub(crate) fn newton_euler(
    b: &mut Builder,
    jf: &JointFrames,
    qd: &[Var],
    qdd: &[Var],
    d: &mut Dynamics,
) {
    let n = jf.rot.len();
    let zero = b.ar.int(0);
    let qd_ids: Vec<Id> = qd.iter().map(|&v| b.ar.var(v)).collect();
    let qdd_ids: Vec<Id> = qdd.iter().map(|&v| b.ar.var(v)).collect();
    d.inverse_dynamics = rnea(b, jf, d.gravity_vector, &qd_ids, &qdd_ids);
    let zeros = vec![zero; n];
    d.bias = Some(rnea(b, jf, d.gravity_vector, &qd_ids, &zeros));
    // C qd is the Newton-Euler torque at qdd = 0 without gravity: O(n) temporaries
    // instead of the n^2 products of the Christoffel matrix
    d.coriolis_torque = rnea(b, jf, [zero; 3], &qd_ids, &zeros);
}
