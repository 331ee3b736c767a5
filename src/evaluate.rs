//! Numeric evaluation of a run-time derivation at one state (`fcm eval`).

use fcm_dynamics::Derivation;
use fcm_symbolic::Id;
use serde::Serialize;

/// The dynamics and tool kinematics at one state, SI units; matrices as arrays of rows.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Evaluation {
    /// Inertia matrix.
    #[serde(rename = "M")]
    pub m: Vec<Vec<f64>>,
    /// Coriolis matrix.
    #[serde(rename = "C")]
    pub c: Vec<Vec<f64>>,
    /// `C qd`.
    #[serde(rename = "Cqd")]
    pub c_qd: Vec<f64>,
    /// Gravity torques.
    #[serde(rename = "G")]
    pub g: Vec<f64>,
    /// `M qdd + C qd + G`.
    pub tau: Vec<f64>,
    /// Tool point in the base frame.
    pub tool_position: Vec<f64>,
    /// Linear Jacobian of the tool point, 3 x n.
    pub tool_jacobian: Vec<Vec<f64>>,
}

/// Evaluates `d` at `(q, qd, qdd)`; each slice must have `d.dof` elements.
pub fn evaluate(d: &Derivation, q: &[f64], qd: &[f64], qdd: &[f64]) -> Evaluation {
    let f = [0.0; 3];
    let eval = |ids: &[Id]| d.evaluate(ids, q, qd, qdd, &f);
    let mat = |m: &[Vec<Id>]| m.iter().map(|row| eval(row)).collect::<Vec<_>>();
    Evaluation {
        m: mat(&d.mass_matrix),
        c: mat(&d.coriolis_matrix),
        c_qd: eval(&d.coriolis_torque),
        g: eval(&d.gravity),
        tau: eval(&d.inverse_dynamics),
        tool_position: eval(&d.tool_position),
        tool_jacobian: mat(&d.tool_jacobian),
    }
}

impl Evaluation {
    /// Every entry as `(quantity, index, value)`, e.g. `("M", "[1,2]", 0.5)` (1-based).
    pub fn entries(&self) -> Vec<(&'static str, String, f64)> {
        let mut out = Vec::new();
        for (name, m) in [
            ("M", &self.m),
            ("C", &self.c),
            ("tool_jacobian", &self.tool_jacobian),
        ] {
            for (i, row) in m.iter().enumerate() {
                for (j, x) in row.iter().enumerate() {
                    out.push((name, format!("[{},{}]", i + 1, j + 1), *x));
                }
            }
        }
        for (name, v) in [
            ("Cqd", &self.c_qd),
            ("G", &self.g),
            ("tau", &self.tau),
            ("tool_position", &self.tool_position),
        ] {
            for (i, x) in v.iter().enumerate() {
                out.push((name, format!("[{}]", i + 1), *x));
            }
        }
        out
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
        let row = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:>14.8e}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let mut mat = |name: &str, m: &[Vec<f64>]| {
            let _ = writeln!(out, "{name} =");
            for r in m {
                let _ = writeln!(out, "  [{}]", row(r));
            }
        };
        mat("M", &self.m);
        mat("C", &self.c);
        mat("tool_jacobian", &self.tool_jacobian);
        for (name, v) in [
            ("Cqd", &self.c_qd),
            ("G", &self.g),
            ("tau", &self.tau),
            ("tool_position", &self.tool_position),
        ] {
            let _ = writeln!(out, "{name} = [{}]", row(v));
        }
        out
    }
}
