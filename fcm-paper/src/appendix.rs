//! The paper's appendix as a plant: its equations of motion exactly as printed (the readings
//! [`crate::errata::APPENDIX_READINGS`] names), `M_app(q) qdd + C_app(q, qd) qd + G_app(q) = tau`,
//! for `fcm simulate --plant appendix`. If the report's diagnosis is right, the paper's own
//! figures come out of this plant, not out of the correct one.

use fcm_runtime::dynamics::solve_spd;
use fcm_runtime::model::DOF;
use fcm_sim::simulate::Plant;

use crate::errata::{AppendixTerms, Failure};

/// The appendix's dynamics as a [`Plant`] (the simulator's external torques enter as in Eq. 7:
/// added to the commanded torque).
#[derive(Clone, Debug)]
pub struct AppendixPlant(AppendixTerms);

impl AppendixPlant {
    /// The appendix at the parameters of the model file at `path` (the paper's cannon: two
    /// joints; refused otherwise, and where its `M` is not positive definite at rest).
    pub fn load(path: &std::path::Path) -> Result<AppendixPlant, Failure> {
        if DOF != 2 {
            return Err(Failure(format!(
                "the appendix describes the paper's two-joint cannon; the compiled-in model has \
                 {DOF} joints"
            )));
        }
        let terms = AppendixTerms::load(path)?;
        let (m, c, g) = terms.eval(&[0.1, 0.2], &[0.3, -0.4]);
        let all = m.iter().chain(&c).flatten().chain(&g);
        if !all.clone().all(|x| x.is_finite()) {
            return Err(Failure(format!(
                "{}: the appendix's terms are not finite at the model's parameters",
                path.display()
            )));
        }
        if solve_spd(&m, &[1.0, 1.0]).is_none() {
            return Err(Failure(format!(
                "{}: the appendix's M is not positive definite at the model's parameters",
                path.display()
            )));
        }
        Ok(AppendixPlant(terms))
    }

    /// `(M, C, G)` at `(q, qd)`.
    pub fn terms(&self, q: &[f64; 2], qd: &[f64; 2]) -> ([[f64; 2]; 2], [[f64; 2]; 2], [f64; 2]) {
        self.0.eval(q, qd)
    }
}

impl Plant<DOF> for AppendixPlant {
    fn acceleration(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        tau: &[f64; DOF],
    ) -> Option<[f64; DOF]> {
        let (q2, qd2) = ([q[0], q[1]], [qd[0], qd[1]]);
        let (m, c, g) = self.0.eval(&q2, &qd2);
        let rhs: [f64; 2] =
            core::array::from_fn(|i| tau[i] - c[i][0] * qd2[0] - c[i][1] * qd2[1] - g[i]);
        let a = solve_spd(&m, &rhs)?;
        Some(core::array::from_fn(|i| a[i]))
    }
}
