//! The recursive formulation over symbols, in joint frames: frame `i` has its z axis along
//! joint `i`'s axis and its origin on it. `M` by the composite-rigid-body algorithm (CRBA),
//! `tau` by recursive Newton-Euler (RNEA). Every intermediate vector is frozen into a shared
//! temporary (SYMORO's customised approach), so the equations grow with the chain instead
//! of exploding.

use fcm_model::{Chain, Convention, JointKind, Origin};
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

/// The transform of joint frame `i` in joint frame `i-1`: a rotation and the origin. The
/// rotation is `C_i Rz(q_i)` with a constant `C_i` (D-H: `Rx(alpha) Rz(theta_0)`;
/// URDF-style: the origin's rotation between the joints' axis alignments). Where `C_i` is
/// exact (multiples of 90 degrees) the product is formed and simplified; otherwise the two
/// factors are applied one after the other, each product frozen, so that a generic constant
/// rotation costs one constant 3 x 3 product per propagated vector instead of doubling the
/// terms of every entry downstream.
pub(crate) struct JointFrames {
    /// `C_i` where it is applied on its own.
    constant: Vec<Option<M3>>,
    /// The rotation: `C_i Rz(q_i)`, or `Rz(q_i)` alone where `constant[i]` is set.
    rot: Vec<M3>,
    /// Origin of joint frame `i` in joint frame `i-1`.
    pos: Vec<V3>,
    /// Link data in joint frames.
    bodies: Vec<JointFrameBody>,
    /// The kind of every joint.
    kinds: Vec<JointKind>,
}

impl JointFrames {
    /// `R_i v`.
    fn rot_vec(&self, b: &mut Builder, i: usize, v: V3) -> V3 {
        match &self.constant[i] {
            None => b.mat_vec(&self.rot[i], v),
            Some(c) => {
                let w = b.mat_vec(&self.rot[i], v);
                let w = b.freeze3(w);
                b.mat_vec(c, w)
            }
        }
    }

    /// `R_i^T v`.
    fn rot_t_vec(&self, b: &mut Builder, i: usize, v: V3) -> V3 {
        match &self.constant[i] {
            None => b.mat_t_vec(&self.rot[i], v),
            Some(c) => {
                let w = b.mat_t_vec(c, v);
                let w = b.freeze3(w);
                b.mat_t_vec(&self.rot[i], w)
            }
        }
    }

    /// `R_i J R_i^T` of a symmetric `J`.
    fn rotate_inertia(&self, b: &mut Builder, i: usize, j: &M3) -> M3 {
        let sandwich = |b: &mut Builder, r: &M3, j: &M3| {
            let rj = b.mat_mul(r, j);
            b.mat_mul(&rj, &Builder::transpose(r))
        };
        match &self.constant[i] {
            None => sandwich(b, &self.rot[i], j),
            Some(c) => {
                let inner = sandwich(b, &self.rot[i], j);
                let inner = inner.map(|row| row.map(|x| b.freeze(x)));
                sandwich(b, c, &inner)
            }
        }
    }
}

/// The rotation aligning `z` with the unit axis `u`: its columns are the joint frame's
/// axes in the link frame, the third one `u`. Exact signed permutations for coordinate
/// axes.
fn align_z(u: &[Number; 3]) -> [[Number; 3]; 3] {
    let zero = Number::ZERO;
    let nonzero: Vec<usize> = (0..3).filter(|&i| !u[i].is_zero()).collect();
    let (x, y) = if let [k] = nonzero[..] {
        // u = s e_k: x' = e_(k+1), y' = u x x' = s e_(k+2)
        let mut x = [zero; 3];
        x[(k + 1) % 3] = Number::ONE;
        let mut y = [zero; 3];
        y[(k + 2) % 3] = if u[k].is_negative() {
            Number::MINUS_ONE
        } else {
            Number::ONE
        };
        (x, y)
    } else {
        let uf = u.map(|x| x.to_f64());
        let k = (0..3)
            .min_by(|&a, &b| uf[a].abs().total_cmp(&uf[b].abs()))
            .unwrap_or(0);
        let mut e = [0.0; 3];
        e[k] = 1.0;
        let eu = uf[k];
        let v: [f64; 3] = std::array::from_fn(|i| e[i] - eu * uf[i]);
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let x: [f64; 3] = v.map(|c| c / norm);
        let y = [
            uf[1] * x[2] - uf[2] * x[1],
            uf[2] * x[0] - uf[0] * x[2],
            uf[0] * x[1] - uf[1] * x[0],
        ];
        let num = |c: f64| Number::float(c).unwrap_or(Number::ZERO);
        (x.map(num), y.map(num))
    };
    [0, 1, 2].map(|r| [x[r], y[r], u[r]])
}

/// Joint frames, relative transforms and link data in them, from the D-H table or the
/// URDF-style frames.
pub(crate) fn joint_frames(b: &mut Builder, chain: &Chain, q: &[Var]) -> JointFrames {
    let n = chain.dof();
    let mut out = JointFrames {
        constant: Vec::with_capacity(n),
        rot: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        bodies: Vec::with_capacity(n),
        kinds: Vec::with_capacity(n),
    };
    let mut prev_align = Origin::IDENTITY.rotation;
    for (i, joint) in chain.joints.iter().enumerate() {
        let k = i + 1;
        let qv = b.ar.var(q[i]);
        let (constant, rot, pos) = match chain.convention {
            Convention::Urdf => {
                let align = align_z(&joint.axis);
                let (c, t) = urdf_constant(b, k, joint, &prev_align, &align);
                prev_align = align;
                let zero = b.ar.int(0);
                motion(b, joint.kind, qv, c, t, zero)
            }
            Convention::Standard | Convention::Modified => {
                let (c, t) = dh_constant(b, chain, i);
                let d0 = joint.d;
                if is_exact(b, &c) {
                    // the product Rx(alpha) Rz(q + theta_0), simplified as a whole
                    exact_dh(b, joint, k, q[i], c, t)
                } else {
                    let (c0, s0) = b.angle(&format!("theta{k}"), &joint.theta);
                    let rz0 = rz(b, c0, s0);
                    let c = b.mat_mul(&c, &rz0);
                    let d0 = if joint.kind == JointKind::Prismatic {
                        b.param(&format!("d{k}"), d0)
                    } else {
                        // a revolute joint's d is part of the constant origin
                        b.ar.int(0)
                    };
                    let (cst, rot, pos) = motion(b, joint.kind, qv, c, t, d0);
                    if joint.kind == JointKind::Revolute {
                        let d = b.param(&format!("d{k}"), joint.d);
                        let dz = [0, 1, 2].map(|r| b.ar.mul(c[r][2], d));
                        let pos = b.add3(pos, dz);
                        (cst, rot, pos)
                    } else {
                        (cst, rot, pos)
                    }
                }
            }
        };
        out.constant.push(constant);
        out.rot.push(rot);
        out.pos.push(pos);
        out.kinds.push(joint.kind);

        // link i's data, given in link frame i, moved into joint frame i
        let link = &chain.links[i];
        let mass = b.param(&format!("m{k}"), link.mass);
        let r = b.com(k, link);
        let ic = b.inertia(k, link);
        let (r, ic) = match chain.convention {
            Convention::Modified => (r, ic),
            Convention::Urdf => {
                // link frame = joint frame * A^T: x_joint = A^T x_link
                let at = prev_align.map(|row| row.map(|x| b.ar.num(x)));
                let r = b.mat_t_vec(&at, r);
                let tmp = b.mat_mul(&Builder::transpose(&at), &ic);
                let ic = b.mat_mul(&tmp, &at);
                (r, ic)
            }
            Convention::Standard => {
                // link frame i = joint frame i * Tx(a_i) Rx(alpha_i)
                let zero = b.ar.int(0);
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

/// `Rz` by the angle of cosine `c` and sine `s` (not simplified).
fn rz(b: &mut Builder, c: Id, s: Id) -> M3 {
    let zero = b.ar.int(0);
    let one = b.ar.int(1);
    let ns = b.ar.neg(s);
    [[c, ns, zero], [s, c, zero], [zero, zero, one]]
}

/// Whether every entry of `m` is an exact number.
fn is_exact(b: &Builder, m: &M3) -> bool {
    m.iter()
        .flatten()
        .all(|&x| b.ar.as_num(x).is_some_and(|n| n.is_exact()))
}

/// The constant part of D-H row `i` (0-based) in joint frames, `Rx(alpha_c) Tx(a_c)`: the
/// row's own twist and length (modified), or the previous row's (standard).
fn dh_constant(b: &mut Builder, chain: &Chain, i: usize) -> (M3, V3) {
    let zero = b.ar.int(0);
    let one = b.ar.int(1);
    let k = i + 1;
    let joint = &chain.joints[i];
    let (a_c, ca, sa) = match chain.convention {
        Convention::Standard if i == 0 => (zero, one, zero),
        Convention::Standard => {
            let prev = &chain.joints[i - 1];
            let (ca, sa) = b.angle(&format!("alpha{i}"), &prev.alpha);
            (b.param(&format!("a{i}"), prev.a), ca, sa)
        }
        Convention::Modified | Convention::Urdf => {
            let (ca, sa) = b.angle(&format!("alpha{k}"), &joint.alpha);
            (b.param(&format!("a{k}"), joint.a), ca, sa)
        }
    };
    let rx = b.rx(ca, sa);
    let rx = rx.map(|row| row.map(|x| b.s(x)));
    (rx, [a_c, zero, zero])
}

/// D-H row `k` (1-based) with an exact constant rotation `c = Rx(alpha)`: the rotation
/// `Rx(alpha) Rz(q + theta_0)` formed as one product and the origin
/// `Tx(a) + Rx(alpha) d z`.
fn exact_dh(
    b: &mut Builder,
    joint: &fcm_model::Joint,
    k: usize,
    q: Var,
    c: M3,
    t: V3,
) -> (Option<M3>, M3, V3) {
    let (ct, st, d) = b.joint_motion(joint, k, q);
    let (ct, st, d) = (b.s(ct), b.s(st), b.s(d));
    let rz = rz(b, ct, st);
    let rot = b.mat_mul(&c, &rz);
    let (ca, sa) = (c[2][2], c[2][1]);
    let sad = b.ar.mul(sa, d);
    let nsad = b.ar.neg(sad);
    let cad = b.ar.mul(ca, d);
    (None, rot, [t[0], b.s(nsad), b.s(cad)])
}

/// The constant transform of URDF-style joint `k` between joint frames:
/// `A_(k-1)^T O_k A_k`, with `A` the axis alignments ([`align_z`]).
fn urdf_constant(
    b: &mut Builder,
    k: usize,
    joint: &fcm_model::Joint,
    prev_align: &[[Number; 3]; 3],
    align: &[[Number; 3]; 3],
) -> (M3, V3) {
    let pt = [0, 1, 2].map(|r| [0, 1, 2].map(|c| prev_align[c][r]));
    let rot = fcm_model::mat_mul(&fcm_model::mat_mul(&pt, &joint.origin.rotation), align);
    let (_, p) = b.origin(k, &joint.origin);
    let pt_ids = pt.map(|row| row.map(|x| b.ar.num(x)));
    let t = b.mat_vec(&pt_ids, p);
    (rot.map(|row| row.map(|x| b.ar.num(x))), t)
}

/// The joint frame's rotation and origin for a constant `c`, `t` and the motion `Rz(q)`
/// (revolute) or `Tz(q + d0)` (prismatic): one simplified product where `c` is exact,
/// otherwise `c` kept apart.
fn motion(b: &mut Builder, kind: JointKind, q: Id, c: M3, t: V3, d0: Id) -> (Option<M3>, M3, V3) {
    let zero = b.ar.int(0);
    let one = b.ar.int(1);
    let exact = is_exact(b, &c);
    let identity = [[one, zero, zero], [zero, one, zero], [zero, zero, one]];
    let (rz, pos) = match kind {
        JointKind::Revolute => {
            let (cq, sq) = (b.ar.cos(q), b.ar.sin(q));
            (rz(b, cq, sq), t)
        }
        JointKind::Prismatic => {
            let d = b.ar.add(q, d0);
            let dz = [0, 1, 2].map(|r| b.ar.mul(c[r][2], d));
            (identity, b.add3(t, dz))
        }
    };
    let pos = pos.map(|x| b.s(x));
    if exact {
        (None, b.mat_mul(&c, &rz), pos)
    } else if kind == JointKind::Prismatic {
        (None, c, pos)
    } else {
        (Some(c), rz, pos)
    }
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
        let p = jf.pos[i];
        let h1 = jf.rot_vec(b, i, hc);
        let j1 = jf.rotate_inertia(b, i, &jc);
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
            let p = jf.pos[j + 1];
            let f1 = jf.rot_vec(b, j + 1, f);
            let n1 = jf.rot_vec(b, j + 1, nm);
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
        let p = jf.pos[i];
        // acceleration of the new origin, in the parent frame, then rotated
        let wp = b.cross(w, p);
        let wwp = b.cross(w, wp);
        let wdp = b.cross(wd, p);
        let acc = b.add3(a, wdp);
        let acc = b.add3(acc, wwp);
        let mut ai = jf.rot_t_vec(b, i, acc);
        let wi0 = jf.rot_t_vec(b, i, w);
        let wdi0 = jf.rot_t_vec(b, i, wd);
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
            let p = jf.pos[i + 1];
            let rf = jf.rot_vec(b, i + 1, f_child);
            let rn = jf.rot_vec(b, i + 1, n_child);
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
