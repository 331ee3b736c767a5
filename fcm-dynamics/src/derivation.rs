//! The rigid-body derivation: a [`Chain`] in, symbolic `M(q)`, `C(q, qd)`, `G(q)`,
//! inverse dynamics and tool kinematics out, for any number of joints. This module holds
//! the options, the [`Derivation`] and the entry points; `derive_within` reads as the
//! sequence of the derivation:
//!
//! 1. kinematics (`kinematics`): link frames from the D-H table, with `sin q_i`,
//!    `cos q_i` as atoms; joint axes, centres of mass and their Jacobians;
//! 2. the formulation: the closed forms of `lagrangian` (expanded `M`, `C` from
//!    its Christoffel symbols, `G = dP/dq`, `tau = M qdd + C qd + G`), or
//!    `recursive` (`M` by CRBA, `C` by the recursive algorithm of Echeandia and Wensing,
//!    `G` from the CRBA's composite bodies, `tau` and `C qd` by RNEA);
//! 3. the outputs of the tool and of external forces (`tool`);
//! 4. folding the constant angles into numbers, then the kinetic energy.
//!
//! Every quantity is simplified as it is formed ([`fcm_symbolic::Simplifier`]), so intermediate results
//! stay canonical and shared. The order in which expressions are created decides the
//! canonical order of terms in the results, so the steps must keep their order (the
//! snapshots of the equations and of the generated code check it).

use std::collections::HashMap;

use fcm_model::{Chain, Model, ModelError};
use fcm_symbolic::{Arena, Id, Number, Var, VarKind};

use crate::base::BaseParameters;
use crate::builder::Builder;
use crate::lagrangian::Dynamics;
use crate::{derivatives, kinematics, lagrangian, recursive, tool};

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
    /// Composite-rigid-body `M`, recursive Newton-Euler `tau`, the recursive
    /// (Christoffel-consistent) `C` and `G` from the composite bodies, over symbols, every
    /// intermediate quantity a shared temporary: for long chains. Chains of at most 4
    /// joints, or at most 7 with right angles only, keep the smaller (in multiplications)
    /// of the recursive `C` and `G` and the closed forms (Christoffel symbols of `M`,
    /// `dP/dq`).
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
    /// The most simplifier work ([`fcm_symbolic::Simplifier::work`]) [`try_derive`] spends before it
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
    /// Joint torques `tau1..taun`, the input of forward dynamics.
    pub tau: Vec<Var>,
    /// The force `fx, fy, fz` (base frame) applied at the tool point.
    pub force: [Var; 3],
    /// Per link `k`, a force `fkx, fky, fkz` (base frame) applied at its centre of mass.
    pub link_forces: Vec<[Var; 3]>,
    /// Symbolic parameters and their values (empty with [`Parameters::Numeric`]).
    pub parameters: Vec<(Var, Number)>,
    /// The standard parameters `XX1, ..., FC<n>` ([`fcm_model::LINK_PARAMETERS`]), the
    /// inputs of `base_parameters`, and the model's values of them.
    pub standard_parameters: Vec<(Var, Number)>,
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
    /// `d tau_i / d q_j`, n x n, a function of `(q, qd, qdd)`.
    pub dtau_dq: Vec<Vec<Id>>,
    /// `d tau_i / d qd_j`, n x n, a function of `(q, qd)`: `2 C(q, qd)`.
    pub dtau_dqd: Vec<Vec<Id>>,
    /// Forward dynamics `qdd = M^-1 (tau - C qd - G)` of the symbols [`Symbols::tau`],
    /// by a straight-line `L^T D L` factorisation of `M`.
    pub forward_dynamics: Vec<Id>,
    /// `M(q)^-1`, n x n, exactly symmetric.
    pub mass_matrix_inverse: Vec<Vec<Id>>,
    /// `(d qdd / d q, d qdd / d qd)` at the forward dynamics' accelerations, functions of
    /// `(q, qd, tau)`: `-M^-1` times `dtau_dq` (at `qdd` =
    /// [`Derivation::forward_dynamics`]) and `dtau_dqd`. For code generation only: their
    /// temporaries are not the simplifier's.
    pub forward_dynamics_derivatives: (Vec<Vec<Id>>, Vec<Vec<Id>>),
    /// Tool point in the base frame.
    pub tool_position: [Id; 3],
    /// Tool axis (unit) in the base frame.
    pub tool_axis: [Id; 3],
    /// Linear Jacobian of the tool point, 3 x n.
    pub tool_jacobian: Vec<Vec<Id>>,
    /// `Jdot(q, qd) qd`: the tool point's acceleration at `qdd = 0`.
    pub tool_jacobian_dot_qd: [Id; 3],
    /// Joint torques `J^T f` of the force `f` at the tool point.
    pub tool_force_torque: Vec<Id>,
    /// Joint torques `sum_k Jv_k^T f_k` of one force per link at its centre of mass.
    pub com_force_torque: Vec<Id>,
    /// Kinetic energy `T(q, qd)`.
    pub kinetic_energy: Id,
    /// The drive trains' friction at the joints, `F_v qd + F_c qd / sqrt(qd^2 + v_s^2)`
    /// ([`fcm_model::Drive::friction`]); zero without drive trains.
    pub joint_friction: Vec<Id>,
    /// Pose of every link frame in the base frame: rotation rows and origin.
    pub link_frames: Vec<([[Id; 3]; 3], [Id; 3])>,
    /// The regressor `Y(q, qd, qdd)`, n x 13n: `Y pi = tau + friction` for the standard
    /// parameters `pi` ([`Symbols::standard_parameters`]).
    pub regressor: Vec<Vec<Id>>,
    /// The base parameters: which columns of `Y` are kept and what they stand for.
    pub base: BaseParameters,
    /// The base regressor `Y_B`, the columns [`BaseParameters::columns`] of `Y`:
    /// `Y_B beta = tau + friction`.
    pub base_regressor: Vec<Vec<Id>>,
    /// The base parameters `beta` as linear combinations of the standard parameters'
    /// symbols.
    pub base_parameters: Vec<Id>,
    /// The model's standard parameters `pi`, as constants.
    pub parameter_values: Vec<Id>,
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

/// The derivation of `chain`, with the simplifier's work bounded by `max_work`, and
/// whether that bound was reached (the result is then meaningless).
fn derive_within(chain: &Chain, options: &DeriveOptions, max_work: u64) -> (Derivation, bool) {
    let n = chain.dof();
    let mut b = Builder::new(options);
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
    let tau: Vec<Var> = (1..=n)
        .map(|i| b.ar.symbol(&format!("tau{i}"), VarKind::Rate))
        .collect();

    let zero = b.ar.int(0);
    let lagrangian = options.method.resolve(chain) == Method::Lagrangian;
    b.numeric_angles = !lagrangian && options.fold_angles;
    // from 4 joints on, temporaries are the smaller (growth bench, `constant_rotations`, run
    // once with this threshold moved: the 4-joint chain with 30 degree offsets has
    // M + C + G 420 multiplications against 555 expanded; at 3 joints 148 against 137)
    b.freeze_oblique = b.numeric_angles && n >= 4;
    b.max_work = max_work;

    // ---- kinematics, and each link's share of the expanded M as soon as its Jacobians
    // are known (in this order, which fixes the order of the terms)
    let lf = kinematics::link_frames(&mut b, chain, &q);
    let mut expanded_m = lagrangian.then(|| vec![vec![zero; n]; n]);
    let mut com_world = Vec::with_capacity(n);
    let mut com_jacobians = Vec::with_capacity(n);
    for i in 0..n {
        let body = kinematics::link_body(&mut b, chain, &lf, i);
        if let Some(m) = &mut expanded_m {
            lagrangian::add_link_inertia(&mut b, m, &body);
        }
        com_world.push(body.com);
        com_jacobians.push(body.jv);
    }

    // ---- the formulation: M, C, C qd, P, G and tau
    let mut dynamics = match expanded_m {
        Some(m) => {
            let m = lagrangian::simplify_symmetric(&mut b, m);
            lagrangian::closed_forms(&mut b, chain, m, &com_world, &q, &qd, &qdd)
        }
        None => {
            let jf = recursive::joint_frames(&mut b, chain, &q);
            let crba = recursive::crba(&mut b, &jf);
            let gravity_vector = b.gravity(chain);
            let pe = lagrangian::potential_energy(&mut b, chain, gravity_vector, &com_world);
            let compare = recursive::compare_closed_forms(chain);
            let vars = (&q[..], &qd[..], &qdd[..]);
            recursive::dynamics(&mut b, &jf, crba, gravity_vector, pe, vars, compare)
        }
    };

    // ---- the drive trains' reflected rotor inertias: constant, on M's diagonal (so C, the
    // bias and G are unchanged) and in tau as Ia qdd
    for (k, &qdd_k) in qdd.iter().enumerate() {
        let armature = chain.armature(k);
        if armature.is_zero() {
            continue;
        }
        let ia = b.param(&format!("Ia{}", k + 1), armature);
        let m = b.ar.add(dynamics.mass_matrix[k][k], ia);
        dynamics.mass_matrix[k][k] = b.s(m);
        let qdd_k = b.ar.var(qdd_k);
        let iaq = b.ar.mul(ia, qdd_k);
        let t = b.ar.add(dynamics.inverse_dynamics[k], iaq);
        dynamics.inverse_dynamics[k] = b.s(t);
    }

    // ---- the drive trains' friction, a function of qd alone
    let joint_friction: Vec<Id> = (0..n)
        .map(|k| {
            let Some(drive) = chain.drives.get(k) else {
                return zero;
            };
            let v = b.ar.var(qd[k]);
            let mut terms = Vec::new();
            if !drive.viscous_friction.is_zero() {
                let fv = b.param(&format!("Fv{}", k + 1), drive.viscous_friction);
                terms.push(b.ar.mul(fv, v));
            }
            if !drive.coulomb_friction.is_zero() {
                let fc = b.param(&format!("Fc{}", k + 1), drive.coulomb_friction);
                let vs = b.param(&format!("vs{}", k + 1), drive.friction_smoothing);
                let sign = smooth_sign(&mut b, v, vs);
                terms.push(b.ar.mul(fc, sign));
            }
            let f = b.ar.sum(&terms);
            b.s(f)
        })
        .collect();

    // ---- the tool, and the forces at the centres of mass
    let mut at_tool = tool::tool(&mut b, chain, &lf, &force);
    let link_forces = tool::link_force_symbols(&mut b, n);
    let mut com_force_torque = tool::com_force_torque(&mut b, &com_jacobians, &link_forces);

    // ---- constant angles that are not multiples of 90 degrees become numbers only now
    let mut frames = lf.frames;
    let bias = fold(
        &mut b,
        &mut dynamics,
        &mut at_tool,
        &mut com_force_torque,
        &mut frames,
    );
    if !b.fold {
        // unfolded angle symbols evaluate like parameters
        for (&v, &x) in &b.angles {
            b.params.push((v, Number::float(x).unwrap_or(Number::ZERO)));
        }
    }
    let qd_ids: Vec<Id> = qd.iter().map(|&v| b.ar.var(v)).collect();
    let regressor = regressor(&mut b, chain, &q, &qd, &qdd);
    let kinetic_energy = {
        let t = crate::kinetic_energy::kinetic_energy(&mut b.ar, &dynamics.mass_matrix, &qd_ids);
        b.s(t)
    };

    // ---- derivatives, forward dynamics, M^-1, Jdot qd (last, and making only their own
    // nodes temporaries: how everything above is generated stays as it was)
    let mut memo = HashMap::new();
    let fresh = derivatives::Fresh::now(&b);
    let dtau_dq = derivatives::jacobian(&mut b, fresh, &dynamics.inverse_dynamics, &q, &mut memo);
    // tau's only velocity terms are C(q, qd) qd = sum_jk Gamma_ijk qd_j qd_k with Christoffel
    // symbols symmetric in (j, k), so d tau_i / d qd_j = 2 sum_k Gamma_ijk qd_k = 2 C_ij: no
    // second pass, and the recursive C where it is the smaller
    let two = b.ar.int(2);
    let dtau_dqd: Vec<Vec<Id>> = dynamics
        .coriolis_matrix
        .iter()
        .map(|row| {
            row.iter()
                .map(|&c| {
                    let e = b.ar.mul(two, c);
                    b.s(e)
                })
                .collect()
        })
        .collect();
    let (l, inv_d) = derivatives::ltdl(&mut b, fresh, &dynamics.mass_matrix);
    let rhs: Vec<Id> = (0..n)
        .map(|i| {
            let t = b.ar.var(tau[i]);
            b.ar.sub(t, bias[i])
        })
        .collect();
    let forward_dynamics = derivatives::ltdl_solve(&mut b, fresh, &l, &inv_d, &rhs);
    let mass_matrix_inverse = derivatives::ltdl_inverse(&mut b, fresh, &l, &inv_d);
    let tool_jacobian_dot_qd = {
        let v: Vec<Id> = at_tool
            .jacobian
            .iter()
            .map(|row| {
                let terms: Vec<Id> = row
                    .iter()
                    .zip(&qd_ids)
                    .map(|(&j, &w)| b.ar.mul(j, w))
                    .collect();
                b.ar.sum(&terms)
            })
            .collect();
        let dv = derivatives::jacobian(&mut b, fresh, &v, &q, &mut memo);
        let rows: Vec<Id> = dv
            .iter()
            .map(|row| {
                let terms: Vec<Id> = row
                    .iter()
                    .zip(&qd_ids)
                    .map(|(&d, &w)| b.ar.mul(d, w))
                    .collect();
                let s = b.ar.sum(&terms);
                b.s(s)
            })
            .collect();
        [rows[0], rows[1], rows[2]]
    };

    // last: its temporaries are not the simplifier's
    let forward_dynamics_derivatives = derivatives::forward_dynamics_derivatives(
        &mut b,
        fresh,
        (&dtau_dq, &dtau_dqd),
        (&qdd, &forward_dynamics),
        &mass_matrix_inverse,
    );

    let exhausted = b.exhausted;
    let values = chain.standard_parameters();
    let standard_parameters: Vec<(Var, Number)> = chain
        .parameter_names()
        .iter()
        .zip(values)
        .map(|(name, x)| (b.ar.symbol(name, VarKind::Parameter), x))
        .collect();
    let parameter_values = standard_parameters
        .iter()
        .map(|&(_, x)| b.ar.num(x))
        .collect();
    let mut d = Derivation {
        symbols: Symbols {
            q,
            qd,
            qdd,
            tau,
            force,
            link_forces,
            parameters: b.params,
            standard_parameters,
        },
        arena: b.ar,
        dof: n,
        mass_matrix: dynamics.mass_matrix,
        coriolis_matrix: dynamics.coriolis_matrix,
        coriolis_torque: dynamics.coriolis_torque,
        gravity: dynamics.gravity,
        bias,
        potential_energy: dynamics.potential_energy,
        inverse_dynamics: dynamics.inverse_dynamics,
        dtau_dq,
        dtau_dqd,
        forward_dynamics,
        mass_matrix_inverse,
        forward_dynamics_derivatives,
        tool_position: at_tool.position,
        tool_axis: at_tool.axis,
        tool_jacobian: at_tool.jacobian,
        tool_jacobian_dot_qd,
        tool_force_torque: at_tool.force_torque,
        com_force_torque,
        kinetic_energy,
        joint_friction,
        link_frames: frames,
        regressor,
        base: BaseParameters {
            columns: Vec::new(),
            combinations: Vec::new(),
            exact: true,
        },
        base_regressor: Vec::new(),
        base_parameters: Vec::new(),
        parameter_values,
    };
    if !exhausted {
        let kinds: Vec<_> = chain.joints.iter().map(|j| j.kind).collect();
        d.base = crate::base::base_parameters(&d, &kinds);
        d.base_regressor = d
            .regressor
            .iter()
            .map(|row| d.base.columns.iter().map(|&c| row[c]).collect())
            .collect();
        // the symbols' nodes in parameter order, which sums keep
        for &(v, _) in &d.symbols.standard_parameters {
            d.arena.var(v);
        }
        d.base_parameters = d
            .base
            .combinations
            .iter()
            .map(|terms| {
                let terms: Vec<(Id, Number)> = terms
                    .iter()
                    .map(|&(c, k)| (d.arena.var(d.symbols.standard_parameters[c].0), k))
                    .collect();
                d.arena.linear_combination(&terms)
            })
            .collect();
    }
    (d, exhausted)
}

/// The regressor: the inertial columns by Newton-Euler ([`recursive::inertial_regressor`],
/// over the joint frames in either formulation, folded like every result), and per joint
/// `k` the drive train's columns in row `k`: `qdd_k` (armature), `qd_k` (viscous friction)
/// and `qd_k / sqrt(qd_k^2 + v_s^2)` (Coulomb, [`fcm_model::Drive::friction`]).
fn regressor(b: &mut Builder, chain: &Chain, q: &[Var], qd: &[Var], qdd: &[Var]) -> Vec<Vec<Id>> {
    let jf = recursive::joint_frames(b, chain, q);
    let gravity = b.gravity(chain);
    let qd_ids: Vec<Id> = qd.iter().map(|&v| b.ar.var(v)).collect();
    let qdd_ids: Vec<Id> = qdd.iter().map(|&v| b.ar.var(v)).collect();
    let mut y = recursive::inertial_regressor(b, &jf, gravity, &qd_ids, &qdd_ids);
    b.fold_mat(&mut y);
    let per = fcm_model::PARAMETERS_PER_LINK;
    for k in 0..chain.dof() {
        let v = qd_ids[k];
        let vs = b.param(&format!("vs{}", k + 1), chain.friction_smoothing(k));
        let coulomb = smooth_sign(b, v, vs);
        y[k][per * k + per - 3] = qdd_ids[k];
        y[k][per * k + per - 2] = v;
        y[k][per * k + per - 1] = b.s(coulomb);
    }
    y
}

/// `v / sqrt(v^2 + v_s^2)`, the smooth sign of the Coulomb friction
/// ([`fcm_model::Drive::friction`]), not simplified.
fn smooth_sign(b: &mut Builder, v: Id, vs: Id) -> Id {
    let (v2, vs2) = (b.ar.mul(v, v), b.ar.mul(vs, vs));
    let sum = b.ar.add(v2, vs2);
    let root = b.ar.sqrt(sum);
    let inv = b.ar.pow(root, -1);
    b.ar.mul(v, inv)
}

/// Folds the constant angles into every result ([`Builder::fold_angles`]), and returns the
/// bias `C qd + G`: folded if the formulation formed it, otherwise summed from the folded
/// `C qd` and `G`.
fn fold(
    b: &mut Builder,
    d: &mut Dynamics,
    at_tool: &mut tool::Tool,
    com_force_torque: &mut [Id],
    frames: &mut [([[Id; 3]; 3], [Id; 3])],
) -> Vec<Id> {
    b.fold_mat(&mut d.mass_matrix);
    b.fold_mat(&mut d.coriolis_matrix);
    b.fold_mat(&mut at_tool.jacobian);
    b.fold_vec(&mut d.coriolis_torque);
    b.fold_vec(&mut d.gravity);
    b.fold_vec(&mut d.inverse_dynamics);
    b.fold_vec(&mut at_tool.force_torque);
    b.fold_vec(com_force_torque);
    b.fold_vec(&mut at_tool.position);
    b.fold_vec(&mut at_tool.axis);
    d.potential_energy = b.fold_angles(d.potential_energy);
    let bias: Vec<Id> = match d.bias.take() {
        Some(v) => v.into_iter().map(|x| b.fold_angles(x)).collect(),
        None => (0..d.gravity.len())
            .map(|k| {
                let x = b.ar.add(d.coriolis_torque[k], d.gravity[k]);
                b.s(x)
            })
            .collect(),
    };
    for (r, p) in frames.iter_mut() {
        for row in r.iter_mut() {
            b.fold_vec(row);
        }
        b.fold_vec(p);
    }
    bias
}

impl Derivation {
    /// Evaluates expressions at a state: positions `q` (rad or m), rates `qd`, `qdd`, the tool
    /// force `f` (N, base frame); symbolic and standard parameters take their recorded
    /// values. Each slice
    /// must have [`Derivation::dof`] elements. The per-link forces of `com_force_torque`
    /// are not inputs here: an expression that uses them evaluates to NaN (use
    /// [`Derivation::evaluate_with_link_forces`]), as does any missing entry, never a
    /// silent zero.
    pub fn evaluate(
        &self,
        roots: &[Id],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        f: &[f64; 3],
    ) -> Vec<f64> {
        self.evaluate_with_link_forces(roots, q, qd, qdd, f, &[])
    }

    /// [`Derivation::evaluate`] with one force per link, `link_forces[k]` (N, base frame)
    /// at link `k`'s centre of mass.
    pub fn evaluate_with_link_forces(
        &self,
        roots: &[Id],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        f: &[f64; 3],
        link_forces: &[[f64; 3]],
    ) -> Vec<f64> {
        self.evaluate_all(roots, q, qd, qdd, &[], f, link_forces)
    }

    /// [`Derivation::evaluate`] with joint torques `tau` (the input of
    /// [`Derivation::forward_dynamics`]; N m, or N for prismatic joints).
    pub fn evaluate_with_torques(
        &self,
        roots: &[Id],
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        f: &[f64; 3],
    ) -> Vec<f64> {
        self.evaluate_all(roots, q, qd, &[], tau, f, &[])
    }

    /// Evaluates expressions at every input at once: positions, rates, accelerations,
    /// torques, the tool force and the per-link forces (an empty slice for inputs that the
    /// expressions do not use; their symbols then evaluate to NaN).
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate_all(
        &self,
        roots: &[Id],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &[f64],
        f: &[f64; 3],
        link_forces: &[[f64; 3]],
    ) -> Vec<f64> {
        let s = &self.symbols;
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(f64::NAN);
        let value = |v: Var| -> f64 {
            if let Some(i) = s.q.iter().position(|&w| w == v) {
                return at(q, i);
            }
            if let Some(i) = s.qd.iter().position(|&w| w == v) {
                return at(qd, i);
            }
            if let Some(i) = s.qdd.iter().position(|&w| w == v) {
                return at(qdd, i);
            }
            if let Some(i) = s.tau.iter().position(|&w| w == v) {
                return at(tau, i);
            }
            if let Some(i) = s.force.iter().position(|&w| w == v) {
                return f[i];
            }
            for (k, link) in s.link_forces.iter().enumerate() {
                if let Some(i) = link.iter().position(|&w| w == v) {
                    return link_forces.get(k).map_or(f64::NAN, |l| l[i]);
                }
            }
            s.parameters
                .iter()
                .chain(&s.standard_parameters)
                .find(|(w, _)| *w == v)
                .map_or(f64::NAN, |(_, x)| x.to_f64())
        };
        self.arena.eval(roots, &value)
    }
}
