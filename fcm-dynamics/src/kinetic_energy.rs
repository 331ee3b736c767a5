//! Kinetic energy `T(q, qd) = qd^T M(q) qd / 2`, from the inertia matrix.

use fcm_symbolic::{Arena, Id, Number};

/// `qd^T M qd / 2` for a symmetric `m`: each product above the diagonal counted twice, so
/// the sum has `n (n + 1) / 2` terms.
pub(crate) fn kinetic_energy(ar: &mut Arena, m: &[Vec<Id>], qd: &[Id]) -> Id {
    let mut terms = Vec::new();
    for (i, row) in m.iter().enumerate() {
        for (j, &mij) in row.iter().enumerate().skip(i) {
            let v = ar.mul(qd[i], qd[j]);
            let t = ar.mul(v, mij);
            let weight = if i == j {
                Number::ratio(1, 2)
            } else {
                Number::ONE
            };
            terms.push((t, weight));
        }
    }
    ar.linear_combination(&terms)
}
