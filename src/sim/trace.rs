//! The time series of one simulated experiment.

/// Samples of one experiment, one row per control period. Angles in rad, torques in N m.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Experiment name, e.g. `pd_jet`.
    pub experiment: String,
    /// Controller (`pd`, `smc`, `smc_robust`).
    pub controller: String,
    /// Disturbance model (`none`, `physical`, `paper`).
    pub disturbance: String,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Joint positions, `q[sample][joint]`.
    pub q: Vec<Vec<f64>>,
    /// Desired positions.
    pub q_des: Vec<Vec<f64>>,
    /// Joint velocities.
    pub qd: Vec<Vec<f64>>,
    /// Commanded joint torques (held over the control period).
    pub tau: Vec<Vec<f64>>,
    /// External joint torques of the disturbance, `J^T F`.
    pub tau_ext: Vec<Vec<f64>>,
    /// SMC's sliding variable (empty for PD).
    pub s: Vec<Vec<f64>>,
}

impl Trace {
    /// The tracking error `e = q_des - q` (paper Eq. 11) of joint `j` at sample `k`.
    pub fn error(&self, k: usize, j: usize) -> f64 {
        self.q_des[k][j] - self.q[k][j]
    }
}
