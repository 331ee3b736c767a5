//! Numeric evaluation of a run-time derivation at one state (`fcm eval`): every output of
//! the registry (`fcm_dynamics::OUTPUTS`) that has an `eval_key`.

use fcm_dynamics::{Derivation, Shape};
use serde::ser::{Serialize, SerializeMap, Serializer};

/// One evaluated quantity.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    /// Its key, e.g. `M`.
    pub key: &'static str,
    /// Its shape.
    pub shape: Shape,
    /// `(rows, columns)`.
    pub size: (usize, usize),
    /// Its entries, row-major.
    pub values: Vec<f64>,
}

impl Quantity {
    fn rows(&self) -> Vec<&[f64]> {
        self.values.chunks(self.size.1.max(1)).collect()
    }
}

/// The dynamics and tool kinematics at one state, SI units, in the registry's order.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// The quantities.
    pub quantities: Vec<Quantity>,
}

/// JSON: an object with one key per quantity; matrices as arrays of rows.
impl Serialize for Evaluation {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.quantities.len()))?;
        for q in &self.quantities {
            match q.shape {
                Shape::Scalar => map.serialize_entry(q.key, &q.values.first().copied())?,
                Shape::Vector(_) => map.serialize_entry(q.key, &q.values)?,
                Shape::Matrix(..) => map.serialize_entry(q.key, &q.rows())?,
            }
        }
        map.end()
    }
}

/// The derivatives of forward dynamics at one state, rows of `qdd`, columns of the variable.
#[derive(Clone, Debug, PartialEq)]
pub struct FdDerivatives {
    /// `qdd = M^-1 (tau - C qd - G)`.
    pub qdd: Vec<f64>,
    /// `d qdd / d q = -M^-1 d tau / d q` at `qdd`.
    pub dqdd_dq: Vec<Vec<f64>>,
    /// `d qdd / d qd = -M^-1 d tau / d qd`.
    pub dqdd_dqd: Vec<Vec<f64>>,
    /// `M^-1 = d qdd / d tau`.
    pub minv: Vec<Vec<f64>>,
}

/// One row of numbers as `fcm eval` and `fcm linearize` print them: `%14.8e` each, an exact
/// zero without its sign.
pub(crate) fn text_row(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{:>14.8e}", x + 0.0))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `true` if `M(q)` is positive definite (a Cholesky factorisation of it exists): where it
/// is not, forward dynamics, `M^-1` and their derivatives do not exist.
pub fn mass_matrix_is_positive_definite(d: &Derivation, q: &[f64]) -> bool {
    let n = d.dof;
    let flat: Vec<fcm_symbolic::Id> = d.mass_matrix.iter().flatten().copied().collect();
    let m = d.evaluate(&flat, q, &vec![0.0; n], &vec![0.0; n], &[0.0; 3]);
    m.iter().all(|x| x.is_finite())
        && nalgebra::DMatrix::from_row_slice(n, n, &m)
            .cholesky()
            .is_some()
}

/// The derivatives of forward dynamics at `(q, qd, tau)`: the derivation's
/// `forward_dynamics_derivatives` (what the generated function of that name computes).
pub fn forward_dynamics_derivatives(
    d: &Derivation,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> FdDerivatives {
    let n = d.dof;
    let f = [0.0; 3];
    let square = |ids: &[Vec<fcm_symbolic::Id>]| -> Vec<Vec<f64>> {
        let flat: Vec<fcm_symbolic::Id> = ids.iter().flatten().copied().collect();
        let v = d.evaluate_with_torques(&flat, q, qd, tau, &f);
        v.chunks(n.max(1)).map(<[f64]>::to_vec).collect()
    };
    let (dq, dqd) = &d.forward_dynamics_derivatives;
    FdDerivatives {
        qdd: d.evaluate_with_torques(&d.forward_dynamics, q, qd, tau, &f),
        dqdd_dq: square(dq),
        dqdd_dqd: square(dqd),
        minv: square(&d.mass_matrix_inverse),
    }
}

/// Evaluates `d` at `(q, qd, qdd)`; each slice must have `d.dof` elements. With joint
/// torques `tau`, also forward dynamics and its derivatives: the keys `qdd`, `Minv`,
/// `dqdd_dq`, `dqdd_dqd`.
pub fn evaluate(
    d: &Derivation,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: Option<&[f64]>,
) -> Evaluation {
    let f = [0.0; 3];
    let mut quantities: Vec<Quantity> = fcm_dynamics::OUTPUTS
        .iter()
        .filter_map(|o| {
            let key = o.eval_key?;
            let part = o.result.first()?;
            let needs_tau = o.inputs.contains(&fcm_dynamics::Input::Tau);
            if needs_tau && tau.is_none() {
                return None;
            }
            let roots = (o.values)(d);
            Some(Quantity {
                key,
                shape: part.shape,
                size: part.shape.size(d),
                values: d.evaluate_all(&roots, q, qd, qdd, tau.unwrap_or(&[]), &f, &[]),
            })
        })
        .collect();
    if let Some(tau) = tau {
        let fd = forward_dynamics_derivatives(d, q, qd, tau);
        let square = Shape::Matrix(fcm_dynamics::Dim::Joints, fcm_dynamics::Dim::Joints);
        for (key, m) in [
            ("Minv", &fd.minv),
            ("dqdd_dq", &fd.dqdd_dq),
            ("dqdd_dqd", &fd.dqdd_dqd),
        ] {
            quantities.push(Quantity {
                key,
                shape: square,
                size: (d.dof, d.dof),
                values: m.iter().flatten().copied().collect(),
            });
        }
    }
    Evaluation { quantities }
}

impl Evaluation {
    /// Every entry as `(quantity, index, value)`, e.g. `("M", "[1,2]", 0.5)` (1-based):
    /// the matrices first, then the vectors and scalars.
    pub fn entries(&self) -> Vec<(&'static str, String, f64)> {
        let mut out = Vec::new();
        for q in self.matrices() {
            for (k, x) in q.values.iter().enumerate() {
                let c = q.size.1.max(1);
                out.push((q.key, format!("[{},{}]", k / c + 1, k % c + 1), *x));
            }
        }
        for q in self.vectors() {
            for (i, x) in q.values.iter().enumerate() {
                out.push((q.key, format!("[{}]", i + 1), *x));
            }
        }
        out
    }

    fn matrices(&self) -> impl Iterator<Item = &Quantity> {
        self.quantities
            .iter()
            .filter(|q| matches!(q.shape, Shape::Matrix(..)))
    }

    fn vectors(&self) -> impl Iterator<Item = &Quantity> {
        self.quantities
            .iter()
            .filter(|q| !matches!(q.shape, Shape::Matrix(..)))
    }

    /// The first entry that is NaN or infinite, as in [`Evaluation::entries`]. `f64`
    /// overflows where the state is extreme (`qd = 1e200` squares to infinity even when the
    /// exact result is finite), and such a value must not pass for a result.
    pub fn first_non_finite(&self) -> Option<(&'static str, String, f64)> {
        self.entries().into_iter().find(|e| !e.2.is_finite())
    }

    /// A human-readable rendering.
    pub fn to_text(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        let row = text_row;
        for q in self.matrices() {
            let _ = writeln!(out, "{} =", q.key);
            for r in q.rows() {
                let _ = writeln!(out, "  [{}]", row(r));
            }
        }
        for q in self.vectors() {
            let _ = writeln!(out, "{} = [{}]", q.key, row(&q.values));
        }
        out
    }
}
