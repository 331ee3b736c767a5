//! The rigid-body derivation: a [`Chain`] in, symbolic `M(q)`, `C(q, qd)`, `G(q)`,
//! inverse dynamics and tool kinematics out, for any number of joints.
//!
//! - link transforms from the D-H table, with `sin q_i`, `cos q_i` as atoms;
//! - centres of mass, joint axes, linear and angular Jacobians (geometric, by cross products);
//! - `M = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i`;
//! - `C` from the Christoffel symbols of `M`, so `Mdot - 2C` is skew-symmetric;
//! - `G = dP/dq` with `P = -sum_i m_i g . p_ci`;
//! - `tau = M qdd + C qd + G`, simplified as one expression per joint;
//! - the tool point, its axis, its 3 x n linear Jacobian `J` and `J^T f`.
//!
//! Every quantity is simplified as it is formed ([`Simplifier`]), so intermediate results
//! stay canonical and shared.

use std::collections::{BTreeMap, HashMap};

use fcm_model::{Angle, Chain, Convention, JointKind, Model, ModelError};
use fcm_symbolic::{Arena, Id, Number, Simplifier, Var, VarKind};

/// How the derivation treats numeric model parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parameters {
    /// Fold every parameter into the equations as an exact constant (for code generation).
    Numeric,
    /// Keep nonzero lengths, masses, centres of mass, inertias and gravity as named
    /// symbols (`a1`, `m2`, `Ixx2`, `g`, ...), for textbook-style equations. Twists and
    /// angle offsets stay numeric so that their sines and cosines stay exact.
    Symbolic,
}

/// How `M` and the inverse dynamics are formed. Both give the same functions; they differ
/// in the size of the generated code and in derivation time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// `M = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i`, fully expanded (within the
    /// budget) and `tau = M qdd + C qd + G`: the shortest closed forms for short chains.
    Lagrangian,
    /// Composite-rigid-body `M` and recursive Newton-Euler `tau` over symbols, every
    /// intermediate quantity a shared temporary: for long chains.
    Recursive,
    /// `Lagrangian` up to 4 joints with at most one constant angle that is not a multiple
    /// of 90 degrees, `Recursive` otherwise (where it gives the smaller code and the faster
    /// derivation).
    Auto,
}

impl Method {
    /// The formulation [`derive()`] uses for `chain`: `Lagrangian` or `Recursive`.
    pub fn resolve(self, chain: &Chain) -> Method {
        match self {
            Method::Lagrangian | Method::Recursive => self,
            Method::Auto => {
                // Each constant angle that is not a multiple of 90 degrees adds a sine-cosine
                // pair of atoms to every expansion; beyond one of them the expanded forms
                // swell (a 3-joint arm with generic twists: 7,400 multiplications and 2.7 s
                // against 400 and 0.2 s recursively).
                if chain.dof() <= 4 && chain.oblique_angles() <= 1 {
                    Method::Lagrangian
                } else {
                    Method::Recursive
                }
            }
        }
    }
}

/// Options of [`derive()`].
#[derive(Clone, Copy, Debug)]
pub struct DeriveOptions {
    /// Numeric or symbolic parameters.
    pub parameters: Parameters,
    /// Expansion budget of the simplifier (terms per subexpression).
    pub budget: usize,
    /// Which formulation derives `M` and `tau`.
    pub method: Method,
    /// Replace the symbols of constant angles that are not multiples of 90 degrees
    /// (`theta3`, `alpha2`, ...) by their values at the end (default). Without folding, the
    /// results hold exactly as identities in those symbols, which is what exact checks such
    /// as the skew-symmetry of `Mdot - 2C` need; [`Derivation::evaluate`] still works.
    pub fold_angles: bool,
    /// The most simplifier work ([`Simplifier::work`]) [`try_derive`] spends before it
    /// gives up; [`MAX_WORK`] by default. [`derive()`] ignores it.
    pub max_work: u64,
}

/// The default [`DeriveOptions::max_work`], the model file's default
/// ([`fcm_model::MAX_DERIVATION_WORK`]).
pub const MAX_WORK: u64 = fcm_model::MAX_DERIVATION_WORK;

impl Default for DeriveOptions {
    fn default() -> DeriveOptions {
        DeriveOptions {
            parameters: Parameters::Numeric,
            budget: 256,
            method: Method::Auto,
            fold_angles: true,
            max_work: MAX_WORK,
        }
    }
}

/// Why [`try_derive`] gave up.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DerivationTooLarge {
    /// The limit that was reached, [`DeriveOptions::max_work`].
    pub max_work: u64,
    /// The number of joints of the chain.
    pub joints: usize,
    /// Constant angles (twists, offsets) that are not multiples of 90 degrees.
    pub oblique_angles: usize,
}

impl core::fmt::Display for DerivationTooLarge {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "the derivation of this {}-joint chain ({} constant angles not multiples of 90 \
             degrees) exceeded its work limit of {} polynomial terms (about {} s and {:.1} GB), \
             and was stopped",
            self.joints,
            self.oblique_angles,
            self.max_work,
            self.max_work / 80_000,
            self.max_work as f64 * 1e-6
        )
    }
}

impl std::error::Error for DerivationTooLarge {}

/// The symbols of a derivation.
#[derive(Clone, Debug)]
pub struct Symbols {
    /// Joint positions `q1..qn`.
    pub q: Vec<Var>,
    /// Joint velocities `qd1..qdn`.
    pub qd: Vec<Var>,
    /// Joint accelerations `qdd1..qddn`.
    pub qdd: Vec<Var>,
    /// The force `fx, fy, fz` (base frame) applied at the tool point.
    pub force: [Var; 3],
    /// Per link `k`, a force `fkx, fky, fkz` (base frame) applied at its centre of mass.
    pub link_forces: Vec<[Var; 3]>,
    /// Symbolic parameters and their values (empty with [`Parameters::Numeric`]).
    pub parameters: Vec<(Var, Number)>,
}

/// Everything derived from a chain. Matrices are row-major `Vec<Vec<Id>>`.
#[derive(Clone, Debug)]
pub struct Derivation {
    /// The arena all ids point into.
    pub arena: Arena,
    /// The symbols.
    pub symbols: Symbols,
    /// Number of joints.
    pub dof: usize,
    /// Inertia matrix `M(q)`, n x n, symmetric.
    pub mass_matrix: Vec<Vec<Id>>,
    /// Christoffel-consistent Coriolis matrix `C(q, qd)`, n x n.
    pub coriolis_matrix: Vec<Vec<Id>>,
    /// `C(q, qd) qd`.
    pub coriolis_torque: Vec<Id>,
    /// Gravity torques `G(q) = dP/dq`.
    pub gravity: Vec<Id>,
    /// The bias torques `C(q, qd) qd + G(q)` (Pinocchio's non-linear effects).
    pub bias: Vec<Id>,
    /// Potential energy `P(q)`.
    pub potential_energy: Id,
    /// `tau = M(q) qdd + C(q, qd) qd + G(q)`.
    pub inverse_dynamics: Vec<Id>,
    /// Tool point in the base frame.
    pub tool_position: [Id; 3],
    /// Tool axis (unit) in the base frame.
    pub tool_axis: [Id; 3],
    /// Linear Jacobian of the tool point, 3 x n.
    pub tool_jacobian: Vec<Vec<Id>>,
    /// Joint torques `J^T f` of the force `f` at the tool point.
    pub tool_force_torque: Vec<Id>,
    /// Joint torques `sum_k Jv_k^T f_k` of one force per link at its centre of mass.
    pub com_force_torque: Vec<Id>,
    /// Kinetic energy `T(q, qd)`.
    pub kinetic_energy: Id,
    /// Pose of every link frame in the base frame: rotation rows and origin.
    pub link_frames: Vec<([[Id; 3]; 3], [Id; 3])>,
}

type V3 = [Id; 3];
type M3 = [[Id; 3]; 3];

struct Builder {
    ar: Arena,
    simp: Simplifier,
    mode: Parameters,
    params: Vec<(Var, Number)>,
    angles: BTreeMap<Var, f64>,
    fold: bool,
    /// Constant angles that are not multiples of 90 degrees become `f64` constants at once
    /// (the recursive formulation, folding): as symbols they would make every expansion a
    /// polynomial in two more atoms per angle, for exact identities that the recursive
    /// form, built of opaque temporaries, cannot use (an 8-joint chain with 30 degree
    /// twists: 77 s and 1.9 GB with symbols, 7 s and 0.5 GB without).
    numeric_angles: bool,
    /// [`DeriveOptions::max_work`], and whether it was reached: from then on every
    /// simplification returns zero, so that the rest of the derivation is instant and its
    /// result is discarded.
    max_work: u64,
    exhausted: bool,
}

impl Builder {
    fn s(&mut self, id: Id) -> Id {
        if self.exhausted {
            return self.ar.int(0);
        }
        let r = self.simp.simplify(&mut self.ar, id);
        if self.simp.work() > self.max_work {
            self.exhausted = true;
        }
        r
    }

    fn num(&mut self, n: Number) -> Id {
        self.ar.num(n)
    }

    /// `(cos, sin)` of a constant angle: exact numbers for multiples of 90 degrees,
    /// otherwise `cos(x)`, `sin(x)` of a symbol `x` that [`Builder::fold_angles`] replaces
    /// by its value at the end, so that `cos^2 + sin^2` cancels exactly on the way.
    fn angle(&mut self, name: &str, angle: &Angle) -> (Id, Id) {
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
    fn joint_motion(&mut self, joint: &fcm_model::Joint, k: usize, q: Var) -> (Id, Id, Id) {
        let qv = self.ar.var(q);
        let (c0, s0) = self.angle(&format!("theta{k}"), &joint.theta);
        match joint.kind {
            JointKind::Revolute => {
                let (cq, sq) = (self.ar.cos(qv), self.ar.sin(qv));
                // cos(q + t0) = cq c0 - sq s0, sin(q + t0) = sq c0 + cq s0
                let (x1, x2) = (self.ar.mul(cq, c0), self.ar.mul(sq, s0));
                let ct = self.ar.sub(x1, x2);
                let (y1, y2) = (self.ar.mul(sq, c0), self.ar.mul(cq, s0));
                let st = self.ar.add(y1, y2);
                (ct, st, self.param(&format!("d{k}"), joint.d))
            }
            JointKind::Prismatic => {
                let off = self.param(&format!("d{k}"), joint.d);
                (c0, s0, self.ar.add(qv, off))
            }
        }
    }

    /// Replaces the angle symbols by their values and re-simplifies.
    fn fold_angles(&mut self, id: Id) -> Id {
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

    /// A parameter: a constant, or a symbol with a recorded value.
    fn param(&mut self, name: &str, value: Number) -> Id {
        if self.mode == Parameters::Numeric || value.is_zero() {
            return self.ar.num(value);
        }
        let v = self.ar.symbol(name, VarKind::Parameter);
        if !self.params.iter().any(|(w, _)| *w == v) {
            self.params.push((v, value));
        }
        self.ar.var(v)
    }

    fn add3(&mut self, a: V3, b: V3) -> V3 {
        [0, 1, 2].map(|i| {
            let x = self.ar.add(a[i], b[i]);
            self.s(x)
        })
    }

    fn sub3(&mut self, a: V3, b: V3) -> V3 {
        [0, 1, 2].map(|i| {
            let x = self.ar.sub(a[i], b[i]);
            self.s(x)
        })
    }

    fn dot(&mut self, a: V3, b: V3) -> Id {
        let t: Vec<Id> = (0..3).map(|i| self.ar.mul(a[i], b[i])).collect();
        let x = self.ar.sum(&t);
        self.s(x)
    }

    fn cross(&mut self, a: V3, b: V3) -> V3 {
        [(1, 2), (2, 0), (0, 1)].map(|(i, j)| {
            let p = self.ar.mul(a[i], b[j]);
            let q = self.ar.mul(a[j], b[i]);
            let x = self.ar.sub(p, q);
            self.s(x)
        })
    }

    fn mat_vec(&mut self, m: &M3, v: V3) -> V3 {
        [0, 1, 2].map(|i| self.dot(m[i], v))
    }

    fn mat_t_vec(&mut self, m: &M3, v: V3) -> V3 {
        [0, 1, 2].map(|i| {
            let col = [m[0][i], m[1][i], m[2][i]];
            self.dot(col, v)
        })
    }

    fn mat_mul(&mut self, a: &M3, b: &M3) -> M3 {
        let mut out = *a;
        for (i, row) in out.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = self.dot(a[i], [b[0][j], b[1][j], b[2][j]]);
            }
        }
        out
    }
}

/// Derives the dynamics and tool kinematics of `chain`, however long it takes (trusted
/// chains: tests, benchmarks); [`try_derive`] bounds the work.
pub fn derive(chain: &Chain, options: &DeriveOptions) -> Derivation {
    derive_within(chain, options, u64::MAX).0
}

/// [`derive()`], stopped with an error once the simplifier's work exceeds
/// [`DeriveOptions::max_work`]: time and memory stay bounded whatever the chain.
pub fn try_derive(
    chain: &Chain,
    options: &DeriveOptions,
) -> Result<Derivation, DerivationTooLarge> {
    let (d, exhausted) = derive_within(chain, options, options.max_work);
    if exhausted {
        return Err(DerivationTooLarge {
            max_work: options.max_work,
            joints: chain.dof(),
            oblique_angles: chain.oblique_angles(),
        });
    }
    Ok(d)
}

/// Derives a loaded model within its work limit: a chain too long or too oblique to derive
/// in reasonable time and memory is a located error, not a hang. The limit is the model's
/// ([`Model::max_derivation_work`], where a user raises it); `options.max_work` is not used.
pub fn derive_model(model: &Model, options: &DeriveOptions) -> Result<Derivation, Box<ModelError>> {
    let options = DeriveOptions {
        max_work: model.max_derivation_work,
        ..*options
    };
    try_derive(&model.chain, &options).map_err(|e| {
        Box::new(model.chain_error(format!(
            "{e}\nhelp: docs/performance.md gives the cost of long and oblique chains; if this \
             one is meant, raise the limit with `max_derivation_work = {}` in [model]",
            e.max_work.saturating_mul(4)
        )))
    })
}

// Index loops over matrix entries read like the formulas they implement.
#[allow(clippy::needless_range_loop)]
fn derive_within(chain: &Chain, options: &DeriveOptions, max_work: u64) -> (Derivation, bool) {
    let n = chain.dof();
    let mut b = Builder {
        ar: Arena::new(),
        simp: Simplifier::with_budget(options.budget),
        mode: options.parameters,
        params: Vec::new(),
        angles: BTreeMap::new(),
        fold: options.fold_angles,
        numeric_angles: false,
        max_work: u64::MAX,
        exhausted: false,
    };
    let q: Vec<Var> = (1..=n)
        .map(|i| b.ar.symbol(&format!("q{i}"), VarKind::Position))
        .collect();
    let qd: Vec<Var> = (1..=n)
        .map(|i| b.ar.symbol(&format!("qd{i}"), VarKind::Rate))
        .collect();
    let qdd: Vec<Var> = (1..=n)
        .map(|i| b.ar.symbol(&format!("qdd{i}"), VarKind::Rate))
        .collect();
    let force = ["fx", "fy", "fz"].map(|s| b.ar.symbol(s, VarKind::Rate));

    let zero = b.ar.int(0);
    let one = b.ar.int(1);
    let lagrangian = options.method.resolve(chain) == Method::Lagrangian;
    b.numeric_angles = !lagrangian && options.fold_angles;
    b.max_work = max_work;

    // ---- kinematics: world pose of every link frame, joint axes and origins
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

    // ---- centres of mass and Jacobians
    let revolute: Vec<bool> = chain
        .joints
        .iter()
        .map(|j| j.kind == JointKind::Revolute)
        .collect();
    let mut com_world: Vec<V3> = Vec::with_capacity(n);
    let mut com_jacobians: Vec<Vec<V3>> = Vec::with_capacity(n);
    let mut mass_matrix = vec![vec![zero; n]; n];
    for (i, link) in chain.links.iter().enumerate() {
        let k = i + 1;
        let (r_i, p_i) = frames[i];
        let r = [
            b.param(&format!("rx{k}"), link.com[0]),
            b.param(&format!("ry{k}"), link.com[1]),
            b.param(&format!("rz{k}"), link.com[2]),
        ];
        let off = b.mat_vec(&r_i, r);
        let pc = b.add3(p_i, off);
        com_world.push(pc);
        let mass = b.param(&format!("m{k}"), link.mass);
        let names = [
            ["Ixx", "Ixy", "Ixz"],
            ["Ixy", "Iyy", "Iyz"],
            ["Ixz", "Iyz", "Izz"],
        ];
        let mut inertia: M3 = [[zero; 3]; 3];
        for rr in 0..3 {
            for cc in 0..3 {
                inertia[rr][cc] = b.param(&format!("{}{k}", names[rr][cc]), link.inertia[rr][cc]);
            }
        }
        // Jv columns (world) and Jw columns in the link frame, for joints 0..=i
        let mut jv: Vec<V3> = Vec::with_capacity(i + 1);
        let mut jw: Vec<V3> = Vec::with_capacity(i + 1);
        for j in 0..=i {
            if revolute[j] {
                let lever = b.sub3(pc, origins[j]);
                jv.push(b.cross(axes[j], lever));
                jw.push(b.mat_t_vec(&r_i, axes[j]));
            } else {
                jv.push(axes[j]);
                jw.push([zero; 3]);
            }
        }
        com_jacobians.push(jv.clone());
        if !lagrangian {
            continue;
        }
        let iw: Vec<V3> = jw.iter().map(|&w| b.mat_vec(&inertia, w)).collect();
        for r0 in 0..=i {
            for c0 in r0..=i {
                let lin = b.dot(jv[r0], jv[c0]);
                let lin = b.ar.mul(mass, lin);
                let rot_part = b.dot(jw[r0], iw[c0]);
                let x = b.ar.sum(&[mass_matrix[r0][c0], lin, rot_part]);
                mass_matrix[r0][c0] = x;
            }
        }
    }
    for r0 in 0..n {
        for c0 in r0..n {
            let x = b.s(mass_matrix[r0][c0]);
            mass_matrix[r0][c0] = x;
            mass_matrix[c0][r0] = x;
        }
    }
    let frames_j = (!lagrangian).then(|| joint_frames(&mut b, chain, &q));
    if let Some(jf) = &frames_j {
        mass_matrix = crba(&mut b, jf);
    }

    // ---- Coriolis matrix from the Christoffel symbols
    // dm[k][i][j] = d M_ij / d q_k
    let mut dm = vec![vec![vec![zero; n]; n]; n];
    for (k, &qk) in q.iter().enumerate() {
        for r0 in 0..n {
            for c0 in r0..n {
                let d = b.ar.diff(mass_matrix[r0][c0], qk);
                let d = b.s(d);
                dm[k][r0][c0] = d;
                dm[k][c0][r0] = d;
            }
        }
    }
    let half = Number::ratio(1, 2);
    let mut coriolis_matrix = vec![vec![zero; n]; n];
    for k in 0..n {
        for j in 0..n {
            let mut parts = Vec::with_capacity(3 * n);
            for (i, &qdi) in qd.iter().enumerate() {
                let v = b.ar.var(qdi);
                let g1 = b.ar.mul(dm[i][k][j], v);
                let g2 = b.ar.mul(dm[j][k][i], v);
                let g3 = b.ar.mul(dm[k][i][j], v);
                parts.push((g1, half));
                parts.push((g2, half));
                parts.push((g3, half.neg()));
            }
            let x = b.ar.linear_combination(&parts);
            coriolis_matrix[k][j] = b.s(x);
        }
    }
    let qd_ids: Vec<Id> = qd.iter().map(|&v| b.ar.var(v)).collect();
    let qdd_ids: Vec<Id> = qdd.iter().map(|&v| b.ar.var(v)).collect();
    let mut coriolis_torque: Vec<Id> = (0..n)
        .map(|k| {
            let t: Vec<Id> = (0..n)
                .map(|j| b.ar.mul(coriolis_matrix[k][j], qd_ids[j]))
                .collect();
            let x = b.ar.sum(&t);
            b.s(x)
        })
        .collect();

    // ---- gravity
    let gravity_vec: V3 = gravity_parameters(&mut b, chain);
    let mut pe_terms = Vec::with_capacity(n);
    for (i, link) in chain.links.iter().enumerate() {
        let mass = b.param(&format!("m{}", i + 1), link.mass);
        let h = b.dot(gravity_vec, com_world[i]);
        let t = b.ar.mul(mass, h);
        pe_terms.push((t, Number::MINUS_ONE));
    }
    let pe = b.ar.linear_combination(&pe_terms);
    let potential_energy = b.s(pe);
    let gravity: Vec<Id> = q
        .iter()
        .map(|&qk| {
            let d = b.ar.diff(potential_energy, qk);
            b.s(d)
        })
        .collect();

    // ---- inverse dynamics
    let mut inverse_dynamics: Vec<Id> = (0..n)
        .map(|k| {
            let mut t: Vec<Id> = (0..n)
                .map(|j| b.ar.mul(mass_matrix[k][j], qdd_ids[j]))
                .collect();
            t.push(coriolis_torque[k]);
            t.push(gravity[k]);
            let x = b.ar.sum(&t);
            b.s(x)
        })
        .collect();

    let mut recursive_bias = None;
    if let Some(jf) = &frames_j {
        inverse_dynamics = rnea(&mut b, jf, gravity_vec, &qd_ids, &qdd_ids);
        let zeros = vec![zero; n];
        recursive_bias = Some(rnea(&mut b, jf, gravity_vec, &qd_ids, &zeros));
        // C qd is the Newton-Euler torque at qdd = 0 without gravity: O(n) temporaries
        // instead of the n^2 products of the Christoffel matrix
        coriolis_torque = rnea(&mut b, jf, [zero; 3], &qd_ids, &zeros);
    }

    // ---- tool
    let tool = &chain.tool;
    let tl = tool.link.min(n.saturating_sub(1));
    let (r_t, p_t) = frames[tl];
    let point = tool.point.map(|x| b.num(x));
    let axis = tool.axis.map(|x| b.num(x));
    let off = b.mat_vec(&r_t, point);
    let tool_position = b.add3(p_t, off);
    let tool_axis = b.mat_vec(&r_t, axis);
    let mut tool_jacobian = vec![vec![zero; n]; 3];
    for j in 0..=tl {
        let col = if revolute[j] {
            let lever = b.sub3(tool_position, origins[j]);
            b.cross(axes[j], lever)
        } else {
            axes[j]
        };
        for (row, x) in tool_jacobian.iter_mut().zip(col) {
            row[j] = x;
        }
    }
    let f_ids = force.map(|v| b.ar.var(v));
    let tool_force_torque: Vec<Id> = (0..n)
        .map(|j| {
            let col = [
                tool_jacobian[0][j],
                tool_jacobian[1][j],
                tool_jacobian[2][j],
            ];
            b.dot(col, f_ids)
        })
        .collect();

    // torques of one force per link, applied at its centre of mass
    let link_forces: Vec<[Var; 3]> = (1..=n)
        .map(|k| ["x", "y", "z"].map(|c| b.ar.symbol(&format!("f{k}{c}"), VarKind::Rate)))
        .collect();
    let mut com_force_torque: Vec<Id> = Vec::with_capacity(n);
    for j in 0..n {
        let mut terms = Vec::new();
        for (i, jv) in com_jacobians.iter().enumerate() {
            if let Some(col) = jv.get(j) {
                let fi = link_forces[i].map(|v| b.ar.var(v));
                terms.push(b.dot(*col, fi));
            }
        }
        let x = b.ar.sum(&terms);
        com_force_torque.push(b.s(x));
    }

    // constant angles that are not multiples of 90 degrees become numbers only now
    let mut fold = |m: &mut Vec<Vec<Id>>| {
        for row in m.iter_mut() {
            for x in row.iter_mut() {
                *x = b.fold_angles(*x);
            }
        }
    };
    fold(&mut mass_matrix);
    fold(&mut coriolis_matrix);
    fold(&mut tool_jacobian);
    let fold_vec = |b: &mut Builder, v: &mut [Id]| {
        for x in v.iter_mut() {
            *x = b.fold_angles(*x);
        }
    };
    let mut gravity = gravity;
    let mut tool_force_torque = tool_force_torque;
    let mut tool_position = tool_position;
    let mut tool_axis = tool_axis;
    fold_vec(&mut b, &mut coriolis_torque);
    fold_vec(&mut b, &mut gravity);
    fold_vec(&mut b, &mut inverse_dynamics);
    fold_vec(&mut b, &mut tool_force_torque);
    fold_vec(&mut b, &mut com_force_torque);
    fold_vec(&mut b, &mut tool_position);
    fold_vec(&mut b, &mut tool_axis);
    let potential_energy = b.fold_angles(potential_energy);
    let bias: Vec<Id> = match recursive_bias {
        Some(v) => v.into_iter().map(|x| b.fold_angles(x)).collect(),
        None => (0..n)
            .map(|k| {
                let x = b.ar.add(coriolis_torque[k], gravity[k]);
                b.s(x)
            })
            .collect(),
    };
    for (r, p) in frames.iter_mut() {
        for row in r.iter_mut() {
            fold_vec(&mut b, row);
        }
        fold_vec(&mut b, p);
    }

    if !b.fold {
        // unfolded angle symbols evaluate like parameters
        for (&v, &x) in &b.angles {
            b.params.push((v, Number::float(x).unwrap_or(Number::ZERO)));
        }
    }
    let kinetic_energy = {
        let t = crate::kinetic_energy::kinetic_energy(&mut b.ar, &mass_matrix, &qd_ids);
        b.s(t)
    };
    let exhausted = b.exhausted;
    let d = Derivation {
        symbols: Symbols {
            q,
            qd,
            qdd,
            force,
            link_forces,
            parameters: b.params,
        },
        arena: b.ar,
        dof: n,
        mass_matrix,
        coriolis_matrix,
        coriolis_torque,
        gravity,
        bias,
        potential_energy,
        inverse_dynamics,
        tool_position,
        tool_axis,
        tool_jacobian,
        tool_force_torque,
        com_force_torque,
        kinetic_energy,
        link_frames: frames,
    };
    (d, exhausted)
}

/// Gravity as expressions: with symbolic parameters, a single nonzero component becomes
/// `+-g`.
fn gravity_parameters(b: &mut Builder, chain: &Chain) -> V3 {
    let nonzero: Vec<usize> = (0..3).filter(|&i| !chain.gravity[i].is_zero()).collect();
    if b.mode == Parameters::Symbolic && nonzero.len() == 1 {
        let i = nonzero[0];
        let gval = chain.gravity[i];
        let g = b.param("g", gval.abs());
        let mut out = [b.ar.int(0); 3];
        out[i] = if gval.is_negative() { b.ar.neg(g) } else { g };
        return out;
    }
    let names = ["gx", "gy", "gz"];
    [0, 1, 2].map(|i| b.param(names[i], chain.gravity[i]))
}

impl Derivation {
    /// Evaluates expressions at a state: `q`, `qd`, `qdd`, force `f`; symbolic parameters
    /// take their recorded values.
    pub fn evaluate(
        &self,
        roots: &[Id],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        f: &[f64; 3],
    ) -> Vec<f64> {
        let s = &self.symbols;
        let value = |v: Var| -> f64 {
            if let Some(i) = s.q.iter().position(|&w| w == v) {
                return q.get(i).copied().unwrap_or(0.0);
            }
            if let Some(i) = s.qd.iter().position(|&w| w == v) {
                return qd.get(i).copied().unwrap_or(0.0);
            }
            if let Some(i) = s.qdd.iter().position(|&w| w == v) {
                return qdd.get(i).copied().unwrap_or(0.0);
            }
            if let Some(i) = s.force.iter().position(|&w| w == v) {
                return f[i];
            }
            s.parameters
                .iter()
                .find(|(w, _)| *w == v)
                .map_or(0.0, |(_, x)| x.to_f64())
        };
        self.arena.eval(roots, &value)
    }
}

// ------------------------------------------------------------------------------------------
// Recursive algorithms over symbols (composite rigid body for M, Newton-Euler for tau), in
// joint frames: frame i has its z axis along joint i's axis and its origin on it. Every
// intermediate vector is frozen into a shared temporary (SYMORO's customised approach), so
// the equations grow with the chain instead of exploding.

/// The inertial data of one link about its joint frame's origin.
struct JointFrameBody {
    mass: Id,
    /// First moment `m r` (r: centre of mass in the joint frame).
    first_moment: V3,
    /// Rotational inertia about the joint frame's origin.
    inertia: M3,
}

/// Constant transform from joint frame `i-1` to the frame in which joint `i` turns:
/// `Rx(alpha_c) Tx(a_c)`, then `Rz(theta) Tz(d)`.
struct JointFrames {
    /// Rotation of joint frame `i` in joint frame `i-1`.
    rot: Vec<M3>,
    /// Origin of joint frame `i` in joint frame `i-1`.
    pos: Vec<V3>,
    /// Link data in joint frames.
    bodies: Vec<JointFrameBody>,
    /// `true` for revolute joints.
    revolute: Vec<bool>,
}

impl Builder {
    fn freeze(&mut self, id: Id) -> Id {
        if self.exhausted {
            return self.ar.int(0);
        }
        self.simp.freeze(&mut self.ar, id)
    }

    fn freeze3(&mut self, v: V3) -> V3 {
        v.map(|x| self.freeze(x))
    }

    fn scale3(&mut self, k: Id, v: V3) -> V3 {
        v.map(|x| {
            let p = self.ar.mul(k, x);
            self.s(p)
        })
    }

    fn rx(&mut self, c: Id, s: Id) -> M3 {
        let zero = self.ar.int(0);
        let one = self.ar.int(1);
        let ns = self.ar.neg(s);
        [[one, zero, zero], [zero, c, ns], [zero, s, c]]
    }

    fn transpose(m: &M3) -> M3 {
        [0, 1, 2].map(|i| [m[0][i], m[1][i], m[2][i]])
    }
}

/// Joint frames, relative transforms and link data in them, from the D-H table.
fn joint_frames(b: &mut Builder, chain: &Chain, q: &[Var]) -> JointFrames {
    let n = chain.dof();
    let zero = b.ar.int(0);
    let one = b.ar.int(1);
    let mut out = JointFrames {
        rot: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        bodies: Vec::with_capacity(n),
        revolute: Vec::with_capacity(n),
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
        out.revolute.push(joint.kind == JointKind::Revolute);

        // link i's data, given in link frame i, moved into joint frame i
        let link = &chain.links[i];
        let mass = b.param(&format!("m{k}"), link.mass);
        let r = [
            b.param(&format!("rx{k}"), link.com[0]),
            b.param(&format!("ry{k}"), link.com[1]),
            b.param(&format!("rz{k}"), link.com[2]),
        ];
        let names = [
            ["Ixx", "Ixy", "Ixz"],
            ["Ixy", "Iyy", "Iyz"],
            ["Ixz", "Iyz", "Izz"],
        ];
        let mut ic: M3 = [[zero; 3]; 3];
        for rr in 0..3 {
            for cc in 0..3 {
                ic[rr][cc] = b.param(&format!("{}{k}", names[rr][cc]), link.inertia[rr][cc]);
            }
        }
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
fn crba(b: &mut Builder, jf: &JointFrames) -> Vec<Vec<Id>> {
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
        let (mut f, mut nm) = if jf.revolute[i] {
            let nhy = b.ar.neg(hc[1]);
            ([nhy, hc[0], zero], [jc[0][2], jc[1][2], jc[2][2]])
        } else {
            let nhx = b.ar.neg(hc[0]);
            ([zero, zero, mc], [hc[1], nhx, zero])
        };
        m[i][i] = if jf.revolute[i] { nm[2] } else { f[2] };
        for j in (0..i).rev() {
            let (r, p) = (jf.rot[j + 1], jf.pos[j + 1]);
            let f1 = b.mat_vec(&r, f);
            let n1 = b.mat_vec(&r, nm);
            let pf = b.cross(p, f1);
            let n2 = b.add3(n1, pf);
            f = b.freeze3(f1);
            nm = b.freeze3(n2);
            let x = if jf.revolute[j] { nm[2] } else { f[2] };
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
        let (wi, wdi) = if jf.revolute[i] {
            let z = [zero, zero, qd[i]];
            let wz = b.cross(wi0, z);
            let wd1 = b.add3(wdi0, wz);
            let wd2 = b.add3(wd1, [zero, zero, qdd[i]]);
            (b.add3(wi0, z), wd2)
        } else {
            let z = [zero, zero, qd[i]];
            let wz = b.cross(wi0, z);
            let two_wz = wz.map(|x| b.ar.scale(x, Number::int(2)));
            let a1 = b.add3(ai, two_wz);
            ai = b.add3(a1, [zero, zero, qdd[i]]);
            (wi0, wdi0)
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
        tau[i] = if jf.revolute[i] {
            n_child[2]
        } else {
            f_child[2]
        };
    }
    tau.into_iter().map(|x| b.s(x)).collect()
}
