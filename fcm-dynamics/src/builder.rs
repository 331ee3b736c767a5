//! The [`Builder`]: the arena, the simplifier and the model's parameters of one
//! derivation, with the 3-vector and 3 x 3 matrix operations the derivation is written in.
//! Every operation simplifies its result at once ([`Builder::s`]), so intermediate
//! quantities stay canonical and shared.

use std::collections::{BTreeMap, HashMap};

use fcm_model::{Angle, Chain, JointKind, Link};
use fcm_symbolic::{Arena, Id, Number, Simplifier, Var, VarKind};

use crate::derivation::{DeriveOptions, Parameters};

/// A 3-vector of expressions.
pub(crate) type V3 = [Id; 3];
/// A 3 x 3 matrix of expressions, row-major.
pub(crate) type M3 = [[Id; 3]; 3];

/// The state of one derivation: every expression lives in `ar`.
pub(crate) struct Builder {
    /// The arena all ids point into.
    pub(crate) ar: Arena,
    /// The simplifier, with its expansion budget and work counter.
    pub(crate) simp: Simplifier,
    /// Numeric or symbolic parameters.
    pub(crate) mode: Parameters,
    /// The symbolic parameters made so far and their values, in order of creation.
    pub(crate) params: Vec<(Var, Number)>,
    /// The symbols of constant angles and their values in radians, for
    /// [`Builder::fold_angles`].
    pub(crate) angles: BTreeMap<Var, f64>,
    /// [`DeriveOptions::fold_angles`].
    pub(crate) fold: bool,
    /// Constant angles that are not multiples of 90 degrees become `f64` constants at once
    /// (the recursive formulation, folding): as symbols they would make every expansion a
    /// polynomial in two more atoms per angle, for exact identities that the recursive
    /// form, built of opaque temporaries, cannot use (an 8-joint chain with 30 degree
    /// twists: 77 s and 1.9 GB with symbols, 7 s and 0.5 GB without).
    pub(crate) numeric_angles: bool,
    /// Quantities that a constant angle which is not a multiple of 90 degrees enters (a
    /// joint angle with an offset, the pose of a link frame) are kept as temporaries (the
    /// recursive formulation from 4 joints on), instead of multiplying the terms of every
    /// expansion downstream; chains of 2 or 3 joints keep the expansions, which stay small
    /// and whose trigonometric identities the closed forms can use.
    pub(crate) freeze_oblique: bool,
    /// [`DeriveOptions::max_work`], and whether it was reached: from then on every
    /// simplification returns zero, so that the rest of the derivation is instant and its
    /// result is discarded.
    pub(crate) max_work: u64,
    /// Whether `max_work` was reached.
    pub(crate) exhausted: bool,
}

impl Builder {
    /// An empty builder for `options`; [`Builder::numeric_angles`] and
    /// [`Builder::max_work`] are set once the formulation is known.
    pub(crate) fn new(options: &DeriveOptions) -> Builder {
        Builder {
            ar: Arena::new(),
            simp: Simplifier::with_budget(options.budget),
            mode: options.parameters,
            params: Vec::new(),
            angles: BTreeMap::new(),
            fold: options.fold_angles,
            numeric_angles: false,
            freeze_oblique: false,
            max_work: u64::MAX,
            exhausted: false,
        }
    }

    /// Simplifies `id` (zero once the work limit is reached).
    pub(crate) fn s(&mut self, id: Id) -> Id {
        if self.exhausted {
            return self.ar.int(0);
        }
        let r = self.simp.simplify(&mut self.ar, id);
        if self.simp.work() > self.max_work {
            self.exhausted = true;
        }
        r
    }

    /// Simplifies `id` and keeps the result as one opaque temporary from now on
    /// ([`Simplifier::freeze`]).
    pub(crate) fn freeze(&mut self, id: Id) -> Id {
        if self.exhausted {
            return self.ar.int(0);
        }
        self.simp.freeze(&mut self.ar, id)
    }

    /// [`Builder::freeze`], also for a single power such as a reciprocal
    /// ([`Simplifier::freeze_power`]).
    pub(crate) fn freeze_power(&mut self, id: Id) -> Id {
        if self.exhausted {
            return self.ar.int(0);
        }
        self.simp.freeze_power(&mut self.ar, id)
    }

    /// [`Builder::freeze`] of each component.
    pub(crate) fn freeze3(&mut self, v: V3) -> V3 {
        v.map(|x| self.freeze(x))
    }

    /// A constant.
    pub(crate) fn num(&mut self, n: Number) -> Id {
        self.ar.num(n)
    }

    // ---------------------------------------------------------------- parameters

    /// A parameter: a constant, or a symbol with a recorded value.
    pub(crate) fn param(&mut self, name: &str, value: Number) -> Id {
        if self.mode == Parameters::Numeric || value.is_zero() {
            return self.ar.num(value);
        }
        let v = self.ar.symbol(name, VarKind::Parameter);
        if !self.params.iter().any(|(w, _)| *w == v) {
            self.params.push((v, value));
        }
        self.ar.var(v)
    }

    /// The centre of mass `rx_k, ry_k, rz_k` of link `k` (1-based), in its link frame.
    pub(crate) fn com(&mut self, k: usize, link: &Link) -> V3 {
        [
            self.param(&format!("rx{k}"), link.com[0]),
            self.param(&format!("ry{k}"), link.com[1]),
            self.param(&format!("rz{k}"), link.com[2]),
        ]
    }

    /// The inertia `Ixx_k .. Izz_k` of link `k` (1-based) about its centre of mass, in its
    /// link frame; the symbols of the off-diagonal entries are shared by both halves.
    // Index loops over matrix entries read like the formulas they implement.
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn inertia(&mut self, k: usize, link: &Link) -> M3 {
        let zero = self.ar.int(0);
        let names = [
            ["Ixx", "Ixy", "Ixz"],
            ["Ixy", "Iyy", "Iyz"],
            ["Ixz", "Iyz", "Izz"],
        ];
        let mut inertia: M3 = [[zero; 3]; 3];
        for rr in 0..3 {
            for cc in 0..3 {
                inertia[rr][cc] =
                    self.param(&format!("{}{k}", names[rr][cc]), link.inertia[rr][cc]);
            }
        }
        inertia
    }

    /// Gravity as expressions: with symbolic parameters, a single nonzero component becomes
    /// `+-g`.
    pub(crate) fn gravity(&mut self, chain: &Chain) -> V3 {
        let nonzero: Vec<usize> = (0..3).filter(|&i| !chain.gravity[i].is_zero()).collect();
        if self.mode == Parameters::Symbolic && nonzero.len() == 1 {
            let i = nonzero[0];
            let gval = chain.gravity[i];
            let g = self.param("g", gval.abs());
            let mut out = [self.ar.int(0); 3];
            out[i] = if gval.is_negative() {
                self.ar.neg(g)
            } else {
                g
            };
            return out;
        }
        let names = ["gx", "gy", "gz"];
        [0, 1, 2].map(|i| self.param(names[i], chain.gravity[i]))
    }

    // ---------------------------------------------------------------- angles and joints

    /// `(cos, sin)` of a constant angle: exact numbers for multiples of 90 degrees,
    /// otherwise `cos(x)`, `sin(x)` of a symbol `x` that [`Builder::fold_angles`] replaces
    /// by its value at the end, so that `cos^2 + sin^2` cancels exactly on the way.
    pub(crate) fn angle(&mut self, name: &str, angle: &Angle) -> (Id, Id) {
        let (c, s) = angle.cos_sin();
        if (c.is_exact() && s.is_exact()) || self.numeric_angles {
            return (self.ar.num(c), self.ar.num(s));
        }
        let v = self.ar.symbol(name, VarKind::Parameter);
        self.angles.insert(v, angle.radians());
        let x = self.ar.var(v);
        (self.ar.cos(x), self.ar.sin(x))
    }

    /// `(cos theta, sin theta, d)` of joint `k` (1-based) with position symbol `q`:
    /// `theta = q + theta_offset` for a revolute joint, `d = q + d_offset` for a prismatic one.
    pub(crate) fn joint_motion(
        &mut self,
        joint: &fcm_model::Joint,
        k: usize,
        q: Var,
    ) -> (Id, Id, Id) {
        let qv = self.ar.var(q);
        let (c0, s0) = self.angle(&format!("theta{k}"), &joint.theta);
        match joint.kind {
            JointKind::Revolute => {
                let (cq, sq) = (self.ar.cos(qv), self.ar.sin(qv));
                let (ct, st) = self.angle_sum((cq, sq), (c0, s0));
                (ct, st, self.param(&format!("d{k}"), joint.d))
            }
            JointKind::Prismatic => {
                let off = self.param(&format!("d{k}"), joint.d);
                (c0, s0, self.ar.add(qv, off))
            }
        }
    }

    /// `(cos, sin)` of the sum of two angles from theirs (not simplified):
    /// `cos(a + b) = ca cb - sa sb`, `sin(a + b) = sa cb + ca sb`.
    pub(crate) fn angle_sum(&mut self, (ca, sa): (Id, Id), (cb, sb): (Id, Id)) -> (Id, Id) {
        let (x1, x2) = (self.ar.mul(ca, cb), self.ar.mul(sa, sb));
        let c = self.ar.sub(x1, x2);
        let (y1, y2) = (self.ar.mul(sa, cb), self.ar.mul(ca, sb));
        let s = self.ar.add(y1, y2);
        (c, s)
    }

    /// The constant origin of URDF-style joint `k` (1-based): its rotation as numbers, its
    /// translation as the parameters `px_k, py_k, pz_k`.
    pub(crate) fn origin(&mut self, k: usize, origin: &fcm_model::Origin) -> (M3, V3) {
        let r = origin.rotation.map(|row| row.map(|x| self.ar.num(x)));
        let p = ["px", "py", "pz"]
            .iter()
            .zip(origin.translation)
            .map(|(n, x)| self.param(&format!("{n}{k}"), x));
        let p: Vec<Id> = p.collect();
        (r, [p[0], p[1], p[2]])
    }

    /// Rodrigues' rotation `c 1 + s [u]x + (1 - c) u u^T` about the unit axis `u` (numbers)
    /// by the angle of cosine `c` and sine `s`, simplified: for a coordinate axis, the
    /// plain elementary rotation.
    pub(crate) fn axis_rotation(&mut self, u: &[Number; 3], c: Id, s: Id) -> M3 {
        let one = self.ar.int(1);
        let one_minus_c = self.ar.sub(one, c);
        let ux = [
            [Number::ZERO, u[2].neg(), u[1]],
            [u[2], Number::ZERO, u[0].neg()],
            [u[1].neg(), u[0], Number::ZERO],
        ];
        [0, 1, 2].map(|r| {
            [0, 1, 2].map(|k| {
                let mut t = Vec::with_capacity(3);
                if r == k {
                    t.push(c);
                }
                if !ux[r][k].is_zero() {
                    t.push(self.ar.scale(s, ux[r][k]));
                }
                let uu = u[r].mul(u[k]);
                if !uu.is_zero() {
                    t.push(self.ar.scale(one_minus_c, uu));
                }
                let x = self.ar.sum(&t);
                self.s(x)
            })
        })
    }

    /// Replaces the angle symbols by their values and re-simplifies.
    pub(crate) fn fold_angles(&mut self, id: Id) -> Id {
        if self.angles.is_empty() || !self.fold {
            return id;
        }
        let map: HashMap<Var, Id> = self
            .angles
            .iter()
            .map(|(&v, &x)| (v, self.ar.num(Number::float(x).unwrap_or(Number::ZERO))))
            .collect();
        let r = self.ar.substitute(id, &map);
        self.s(r)
    }

    /// [`Builder::fold_angles`] of each entry.
    pub(crate) fn fold_vec(&mut self, v: &mut [Id]) {
        for x in v.iter_mut() {
            *x = self.fold_angles(*x);
        }
    }

    /// [`Builder::fold_angles`] of each entry.
    pub(crate) fn fold_mat(&mut self, m: &mut [Vec<Id>]) {
        for row in m.iter_mut() {
            self.fold_vec(row);
        }
    }

    // ---------------------------------------------------------------- vectors and matrices

    /// `a + b`.
    pub(crate) fn add3(&mut self, a: V3, b: V3) -> V3 {
        [0, 1, 2].map(|i| {
            let x = self.ar.add(a[i], b[i]);
            self.s(x)
        })
    }

    /// `a - b`.
    pub(crate) fn sub3(&mut self, a: V3, b: V3) -> V3 {
        [0, 1, 2].map(|i| {
            let x = self.ar.sub(a[i], b[i]);
            self.s(x)
        })
    }

    /// `k v` for a scalar `k`.
    pub(crate) fn scale3(&mut self, k: Id, v: V3) -> V3 {
        v.map(|x| {
            let p = self.ar.mul(k, x);
            self.s(p)
        })
    }

    /// `a . b`.
    pub(crate) fn dot(&mut self, a: V3, b: V3) -> Id {
        let t: Vec<Id> = (0..3).map(|i| self.ar.mul(a[i], b[i])).collect();
        let x = self.ar.sum(&t);
        self.s(x)
    }

    /// `a x b`.
    pub(crate) fn cross(&mut self, a: V3, b: V3) -> V3 {
        [(1, 2), (2, 0), (0, 1)].map(|(i, j)| {
            let p = self.ar.mul(a[i], b[j]);
            let q = self.ar.mul(a[j], b[i]);
            let x = self.ar.sub(p, q);
            self.s(x)
        })
    }

    /// `m v`.
    pub(crate) fn mat_vec(&mut self, m: &M3, v: V3) -> V3 {
        [0, 1, 2].map(|i| self.dot(m[i], v))
    }

    /// `m^T v`.
    pub(crate) fn mat_t_vec(&mut self, m: &M3, v: V3) -> V3 {
        [0, 1, 2].map(|i| {
            let col = [m[0][i], m[1][i], m[2][i]];
            self.dot(col, v)
        })
    }

    /// `a b`.
    pub(crate) fn mat_mul(&mut self, a: &M3, b: &M3) -> M3 {
        let mut out = *a;
        for (i, row) in out.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = self.dot(a[i], [b[0][j], b[1][j], b[2][j]]);
            }
        }
        out
    }

    /// The rotation `Rx` about x by the angle of cosine `c` and sine `s` (not simplified).
    pub(crate) fn rx(&mut self, c: Id, s: Id) -> M3 {
        let zero = self.ar.int(0);
        let one = self.ar.int(1);
        let ns = self.ar.neg(s);
        [[one, zero, zero], [zero, c, ns], [zero, s, c]]
    }

    /// `m^T`.
    pub(crate) fn transpose(m: &M3) -> M3 {
        [0, 1, 2].map(|i| [m[0][i], m[1][i], m[2][i]])
    }
}
