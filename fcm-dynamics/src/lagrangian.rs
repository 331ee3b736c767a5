//! The closed forms of the Lagrangian formulation: the expanded inertia matrix
//! `M = sum_i m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i`, the Coriolis matrix `C` from the
//! Christoffel symbols of `M` (so `Mdot - 2C` is skew-symmetric), `G = dP/dq` with
//! `P = -sum_i m_i g . p_ci`, and `tau = M qdd + C qd + G`, each simplified as one
//! expression per entry.

use fcm_model::Chain;
use fcm_symbolic::{Id, Number, Var};

use crate::builder::{Builder, V3};
use crate::kinematics::LinkBody;

/// The dynamics of a chain, as either formulation forms it.
pub(crate) struct Dynamics {
    /// `M(q)`.
    pub(crate) mass_matrix: Vec<Vec<Id>>,
    /// `C(q, qd)`.
    pub(crate) coriolis_matrix: Vec<Vec<Id>>,
    /// `C(q, qd) qd`.
    pub(crate) coriolis_torque: Vec<Id>,
    /// `P(q)`.
    pub(crate) potential_energy: Id,
    /// `G(q)`.
    pub(crate) gravity: Vec<Id>,
    /// `tau(q, qd, qdd)`.
    pub(crate) inverse_dynamics: Vec<Id>,
    /// `C qd + G` where the formulation forms it itself (the recursive one); otherwise
    /// it is summed after folding.
    pub(crate) bias: Option<Vec<Id>>,
}

/// Adds link `body`'s share `m Jv^T Jv + Jw^T I Jw` to the upper triangle of `m`, not
/// simplified.
// Index loops over matrix entries read like the formulas they implement.
#[allow(clippy::needless_range_loop)]
pub(crate) fn add_link_inertia(b: &mut Builder, m: &mut [Vec<Id>], body: &LinkBody) {
    let (jv, jw) = (&body.jv, &body.jw);
    let iw: Vec<V3> = jw.iter().map(|&w| b.mat_vec(&body.inertia, w)).collect();
    for r0 in 0..jv.len() {
        for c0 in r0..jv.len() {
            let lin = b.dot(jv[r0], jv[c0]);
            let lin = b.ar.mul(body.mass, lin);
            let rot_part = b.dot(jw[r0], iw[c0]);
            let x = b.ar.sum(&[m[r0][c0], lin, rot_part]);
            m[r0][c0] = x;
        }
    }
}

/// The expanded `M`: the upper triangle accumulated by [`add_link_inertia`], simplified
/// and mirrored.
// Index loops over matrix entries read like the formulas they implement.
#[allow(clippy::needless_range_loop)]
pub(crate) fn simplify_symmetric(b: &mut Builder, mut m: Vec<Vec<Id>>) -> Vec<Vec<Id>> {
    let n = m.len();
    for r0 in 0..n {
        for c0 in r0..n {
            let x = b.s(m[r0][c0]);
            m[r0][c0] = x;
            m[c0][r0] = x;
        }
    }
    m
}

/// From `M` (either formulation's) on: `C`, `C qd`, `P`, `G` and
/// `tau = M qdd + C qd + G`, in closed form.
pub(crate) fn closed_forms(
    b: &mut Builder,
    chain: &Chain,
    mass_matrix: Vec<Vec<Id>>,
    com_world: &[V3],
    q: &[Var],
    qd: &[Var],
    qdd: &[Var],
) -> Dynamics {
    let n = q.len();
    let coriolis_matrix = christoffel(b, &mass_matrix, q, qd);
    let qd_ids: Vec<Id> = qd.iter().map(|&v| b.ar.var(v)).collect();
    let qdd_ids: Vec<Id> = qdd.iter().map(|&v| b.ar.var(v)).collect();
    let coriolis_torque: Vec<Id> = (0..n)
        .map(|k| {
            let t: Vec<Id> = (0..n)
                .map(|j| b.ar.mul(coriolis_matrix[k][j], qd_ids[j]))
                .collect();
            let x = b.ar.sum(&t);
            b.s(x)
        })
        .collect();

    let gravity_vector = b.gravity(chain);
    let potential_energy = potential_energy(b, chain, gravity_vector, com_world);
    let gravity: Vec<Id> = q
        .iter()
        .map(|&qk| {
            let d = b.ar.diff(potential_energy, qk);
            b.s(d)
        })
        .collect();

    let inverse_dynamics: Vec<Id> = (0..n)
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
    Dynamics {
        mass_matrix,
        coriolis_matrix,
        coriolis_torque,
        potential_energy,
        gravity,
        inverse_dynamics,
        bias: None,
    }
}

/// `C_kj = sum_i (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) qd_i / 2`.
// Index loops over matrix entries read like the formulas they implement.
#[allow(clippy::needless_range_loop)]
pub(crate) fn christoffel(
    b: &mut Builder,
    mass_matrix: &[Vec<Id>],
    q: &[Var],
    qd: &[Var],
) -> Vec<Vec<Id>> {
    let n = q.len();
    let zero = b.ar.int(0);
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
    coriolis_matrix
}

/// `P = -sum_i m_i g . p_ci`.
pub(crate) fn potential_energy(
    b: &mut Builder,
    chain: &Chain,
    gravity: V3,
    com_world: &[V3],
) -> Id {
    let mut pe_terms = Vec::with_capacity(com_world.len());
    for (i, link) in chain.links.iter().enumerate() {
        let mass = b.param(&format!("m{}", i + 1), link.mass);
        let h = b.dot(gravity, com_world[i]);
        let t = b.ar.mul(mass, h);
        pe_terms.push((t, Number::MINUS_ONE));
    }
    let pe = b.ar.linear_combination(&pe_terms);
    b.s(pe)
}
