//! What model-predictive control, estimation and control design need beyond `M`, `C`, `G`
//! and `tau`: the derivatives of the inverse dynamics, forward dynamics by a straight-line
//! factorisation of `M`, `M^-1` and `Jdot qd` of the tool point.
//!
//! The derivatives in `q` (of `tau`, and of the tool point's velocity for `Jdot qd`) are
//! forward-mode differentiation of the expression graph that `tau` already is (the
//! recursive Newton-Euler temporaries, or the closed forms of short chains): each temporary
//! `t` gets one temporary `dt/dx` per variable `x`, built from the temporaries `t` is built
//! from, so the derivatives share every subexpression with `tau` and with each other, and
//! their size grows like `n` times that of `tau`. (`d tau / d qd` needs none of this: it is
//! `2 C`, see [`crate::Derivation::dtau_dqd`].)
//!
//! Forward dynamics factors `M = L^T D L` (Featherstone's LTDL, from the tip: no fill-in
//! for branch-induced sparsity) symbolically, so an entry of `M` that is structurally zero
//! (e.g. `M12` of the paper's cannon) costs nothing, and solves `M qdd = tau - C qd - G`
//! by two triangular substitutions: no square roots, `n` divisions.

use std::collections::HashMap;

use fcm_symbolic::{Id, Var};

use crate::builder::Builder;

/// The first node of the arena that the quantities of this module may make a temporary:
/// nodes made before them (the expressions of `M`, `tau` and every other output) are never
/// frozen here, so that how those outputs are generated and printed does not change.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Fresh(usize);

impl Fresh {
    /// From now on.
    pub(crate) fn now(b: &Builder) -> Fresh {
        Fresh(b.ar.len())
    }

    /// [`Builder::freeze`], unless the simplified result is a node older than `self`.
    fn freeze(self, b: &mut Builder, id: Id) -> Id {
        let r = b.s(id);
        if r.index() < self.0 {
            r
        } else {
            b.freeze(r)
        }
    }

    /// [`Builder::freeze_power`], unless the simplified result is older than `self`.
    fn freeze_power(self, b: &mut Builder, id: Id) -> Id {
        let r = b.s(id);
        if r.index() < self.0 {
            r
        } else {
            b.freeze_power(r)
        }
    }
}

/// The Jacobian `d f_i / d x_j` of expressions `f` with respect to symbols `x`, row `i`,
/// each entry simplified; the derivative of each opaque temporary is a temporary itself
/// ([`fcm_symbolic::Arena::diff_with`]).
pub(crate) fn jacobian(
    b: &mut Builder,
    fresh: Fresh,
    f: &[Id],
    x: &[Var],
    memo: &mut HashMap<(Id, Var), Id>,
) -> Vec<Vec<Id>> {
    let mut d = vec![Vec::with_capacity(x.len()); f.len()];
    for (row, &fi) in d.iter_mut().zip(f) {
        for &xj in x {
            // the arena differentiates while the builder freezes: the builder lends its arena
            // to the differentiation and takes it back for each freeze
            let mut ar = std::mem::take(&mut b.ar);
            let e = ar.diff_with(fi, xj, memo, &mut |ar, node, e| {
                if !ar.is_opaque(node) {
                    return e;
                }
                std::mem::swap(ar, &mut b.ar);
                let r = fresh.freeze(b, e);
                std::mem::swap(ar, &mut b.ar);
                r
            });
            b.ar = ar;
            row.push(b.s(e));
        }
    }
    d
}

/// `M = L^T D L` by Featherstone's LTDL (RBDA, Table 6.3) on the lower triangle of `m`:
/// `l[i][j]` (`j < i`) the unit lower-triangular factor's entries, `inv_d[i] = 1 / D_i`.
/// Every entry a temporary; structurally zero entries of `M` stay zero. A pivot that is
/// identically zero (`M` singular at every `q`) gives `inv_d[i] = NaN`.
pub(crate) fn ltdl(b: &mut Builder, fresh: Fresh, m: &[Vec<Id>]) -> (Vec<Vec<Id>>, Vec<Id>) {
    let n = m.len();
    let mut h: Vec<Vec<Id>> = (0..n).map(|i| m[i][..=i].to_vec()).collect();
    let mut inv_d = vec![b.ar.int(0); n];
    for k in (0..n).rev() {
        let inv = if b.ar.is_zero(h[k][k]) {
            // M is singular at every q (a joint that moves no mass, inertia or armature): no
            // factorisation exists, and 0^-1 would fold to 0. sqrt(-1) makes whatever needs
            // 1/D_k NaN at run time, as a numeric solve reports it
            let minus_one = b.ar.int(-1);
            b.ar.sqrt(minus_one)
        } else {
            b.ar.pow(h[k][k], -1)
        };
        inv_d[k] = fresh.freeze_power(b, inv);
        for i in (0..k).rev() {
            if b.ar.is_zero(h[k][i]) {
                continue;
            }
            let a = b.ar.mul(h[k][i], inv_d[k]);
            let a = fresh.freeze(b, a);
            for j in (0..=i).rev() {
                if b.ar.is_zero(h[k][j]) {
                    continue;
                }
                let p = b.ar.mul(h[k][j], a);
                let u = b.ar.sub(h[i][j], p);
                h[i][j] = fresh.freeze(b, u);
            }
            h[k][i] = a;
        }
    }
    (h, inv_d)
}

/// `x = M^-1 rhs` from the factors of [`ltdl`]: `L^T y = rhs`, `z = D^-1 y`, `L x = z`.
pub(crate) fn ltdl_solve(
    b: &mut Builder,
    fresh: Fresh,
    l: &[Vec<Id>],
    inv_d: &[Id],
    rhs: &[Id],
) -> Vec<Id> {
    let n = rhs.len();
    let mut y = rhs.to_vec();
    for i in (0..n).rev() {
        for j in 0..i {
            if b.ar.is_zero(l[i][j]) || b.ar.is_zero(y[i]) {
                continue;
            }
            let p = b.ar.mul(l[i][j], y[i]);
            let u = b.ar.sub(y[j], p);
            y[j] = fresh.freeze(b, u);
        }
    }
    let mut x: Vec<Id> = (0..n)
        .map(|i| {
            let p = b.ar.mul(y[i], inv_d[i]);
            fresh.freeze(b, p)
        })
        .collect();
    for i in 0..n {
        for j in 0..i {
            if b.ar.is_zero(l[i][j]) || b.ar.is_zero(x[j]) {
                continue;
            }
            let p = b.ar.mul(l[i][j], x[j]);
            let u = b.ar.sub(x[i], p);
            x[i] = fresh.freeze(b, u);
        }
    }
    x.into_iter().map(|e| b.s(e)).collect()
}

/// `M^-1` from the factors of [`ltdl`], column by column (`M^-1 e_k`), its upper triangle
/// mirrored so that it is exactly symmetric.
pub(crate) fn ltdl_inverse(
    b: &mut Builder,
    fresh: Fresh,
    l: &[Vec<Id>],
    inv_d: &[Id],
) -> Vec<Vec<Id>> {
    let n = inv_d.len();
    let (zero, one) = (b.ar.int(0), b.ar.int(1));
    let cols: Vec<Vec<Id>> = (0..n)
        .map(|k| {
            let e: Vec<Id> = (0..n).map(|i| if i == k { one } else { zero }).collect();
            ltdl_solve(b, fresh, l, inv_d, &e)
        })
        .collect();
    (0..n)
        .map(|i| (0..n).map(|j| cols[i.max(j)][i.min(j)]).collect())
        .collect()
}

/// The derivatives of forward dynamics, `(d qdd / d q, d qdd / d qd)` = `-M^-1 d tau / d x`
/// at `qdd` = the forward dynamics' accelerations `fd` (Pinocchio's
/// `computeABADerivatives`): `dtau_dq`'s symbols `qdd` replaced by `fd`, each a temporary,
/// with `dtau_dq`'s temporaries kept ([`fcm_symbolic::Arena::substitute_keeping_temporaries`]),
/// times `-minv`. Built for one generated function that factors `M` once; the products
/// are not simplified (nothing is derived from them).
pub(crate) fn forward_dynamics_derivatives(
    b: &mut Builder,
    fresh: Fresh,
    (dtau_dq, dtau_dqd): (&[Vec<Id>], &[Vec<Id>]),
    (qdd, fd): (&[Var], &[Id]),
    minv: &[Vec<Id>],
) -> (Vec<Vec<Id>>, Vec<Vec<Id>>) {
    let n = fd.len();
    // each entry one term where it is used (the solve's entries are temporaries already;
    // this only keeps it so)
    let map: HashMap<Var, Id> = qdd
        .iter()
        .zip(fd)
        .map(|(&v, &e)| (v, fresh.freeze(b, e)))
        .collect();
    let flat: Vec<Id> = dtau_dq.iter().flatten().copied().collect();
    let at_fd = b.ar.substitute_keeping_temporaries(&flat, &map);
    let at_fd: Vec<&[Id]> = at_fd.chunks(n.max(1)).collect();
    let mut times_minus_minv = |d: &dyn Fn(usize, usize) -> Id| -> Vec<Vec<Id>> {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        let terms: Vec<(Id, fcm_symbolic::Number)> = (0..n)
                            .map(|k| {
                                (
                                    b.ar.mul(minv[i][k], d(k, j)),
                                    fcm_symbolic::Number::MINUS_ONE,
                                )
                            })
                            .collect();
                        b.ar.linear_combination(&terms)
                    })
                    .collect()
            })
            .collect()
    };
    let dq = times_minus_minv(&|k, j| at_fd[k][j]);
    let dqd = times_minus_minv(&|k, j| dtau_dqd[k][j]);
    (dq, dqd)
}
