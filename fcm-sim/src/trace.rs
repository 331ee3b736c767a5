//! The time series of one simulated experiment.

use super::scenario::ControllerKind;

/// A table of rows of equal width stored in one allocation: `rows[k]` is row `k`, a slice.
/// A trace's series are these, so that recording a sample costs no allocation.
#[derive(Clone, Debug, Default)]
pub struct Rows<T = f64> {
    width: usize,
    data: Vec<T>,
}

impl<T: Copy> Rows<T> {
    /// No rows, each `width` wide.
    pub fn new(width: usize) -> Rows<T> {
        Rows {
            width,
            data: Vec::new(),
        }
    }

    /// The rows of fixed-size arrays, in one copy.
    pub fn from_arrays<const N: usize>(rows: &[[T; N]]) -> Rows<T> {
        Rows {
            width: N,
            data: rows.as_flattened().to_vec(),
        }
    }

    /// Appends a row; it must be as wide as the others (the first row of an empty table of
    /// width 0, e.g. [`Rows::default`], sets the width).
    ///
    /// # Panics
    /// If `row.len()` is not the width.
    pub fn push(&mut self, row: &[T]) {
        if self.data.is_empty() && self.width == 0 {
            self.width = row.len();
        }
        assert_eq!(
            row.len(),
            self.width,
            "a row of {} in rows of {}",
            row.len(),
            self.width
        );
        self.data.extend_from_slice(row);
    }

    /// The width of each row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.width).unwrap_or(0)
    }

    /// `true` without rows.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Row `k`, if there is one.
    pub fn get(&self, k: usize) -> Option<&[T]> {
        (k < self.len()).then(|| &self[k])
    }

    /// The rows in order.
    pub fn iter(&self) -> std::slice::ChunksExact<'_, T> {
        self.data.chunks_exact(self.width.max(1))
    }

    /// The rows in order, mutable.
    pub fn iter_mut(&mut self) -> std::slice::ChunksExactMut<'_, T> {
        self.data.chunks_exact_mut(self.width.max(1))
    }
}

impl<T> std::ops::Index<usize> for Rows<T> {
    type Output = [T];
    fn index(&self, k: usize) -> &[T] {
        &self.data[k * self.width..(k + 1) * self.width]
    }
}

impl<T> std::ops::IndexMut<usize> for Rows<T> {
    fn index_mut(&mut self, k: usize) -> &mut [T] {
        &mut self.data[k * self.width..(k + 1) * self.width]
    }
}

impl<'a, T: Copy> IntoIterator for &'a mut Rows<T> {
    type Item = &'a mut [T];
    type IntoIter = std::slice::ChunksExactMut<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter_mut()
    }
}

impl<'a, T: Copy> IntoIterator for &'a Rows<T> {
    type Item = &'a [T];
    type IntoIter = std::slice::ChunksExact<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// Equal rows; two tables without rows are equal whatever their width.
impl<T: PartialEq> PartialEq for Rows<T> {
    fn eq(&self, other: &Rows<T>) -> bool {
        self.data == other.data && (self.width == other.width || self.data.is_empty())
    }
}

impl<T: Copy> From<Vec<Vec<T>>> for Rows<T> {
    /// # Panics
    /// If the rows are not all as wide as the first.
    fn from(rows: Vec<Vec<T>>) -> Rows<T> {
        let width = rows.first().map_or(0, Vec::len);
        let mut data = Vec::with_capacity(width * rows.len());
        for r in &rows {
            assert_eq!(r.len(), width, "a row of {} in rows of {width}", r.len());
            data.extend_from_slice(r);
        }
        Rows { width, data }
    }
}

/// Samples of one experiment, one row per control period. Angles in rad, torques in N m.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Experiment name, e.g. `pd_jet`.
    pub experiment: String,
    /// Controller.
    pub controller: ControllerKind,
    /// Disturbance model (`none`, `physical`, `paper`).
    pub disturbance: String,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Joint positions, `q[sample][joint]`.
    pub q: Rows,
    /// Desired positions.
    pub q_des: Rows,
    /// Joint velocities.
    pub qd: Rows,
    /// Commanded joint torques (held over the control period).
    pub tau: Rows,
    /// External joint torques of the disturbance, `J^T F`.
    pub tau_ext: Rows,
    /// SMC's sliding variable (empty for PD).
    pub s: Rows,
    /// The motor torques of a run through the drive trains (`plant = "drives"`), per sample;
    /// empty otherwise.
    pub motor: Rows,
    /// With [`Trace::motor`]: per sample, the joints whose self-locking gear held the load.
    pub motor_held: Rows<bool>,
    /// The drive trains behind the joints, where the scenario names a drive-train file:
    /// the summary and the figures then show the motors' side ([`crate::drive`]).
    pub drives: Option<Vec<fcm_model::Drive>>,
    /// A sliding-mode controller's boundary layer `phi` per joint (rad/s); `None` for
    /// other controllers.
    pub boundary_layer: Option<Vec<f64>>,
    /// The robust SMC's factor on its model's masses and inertias; `None` for the other
    /// controllers (whose models, if any, are the plant's).
    pub nominal_scale: Option<f64>,
    /// Whether the run is one of the paper's experiments (its Section 5 trajectory, on the
    /// links alone): only then do the summary and the figures set the paper's numbers
    /// beside it.
    pub paper_trajectory: bool,
    /// Of how many recorded samples (CSV rows) one is in the rows above: 1 (or 0, as in
    /// [`Trace::default`]) when they are all there; a power of 2 when a long run kept only a
    /// bounded number ([`crate::simulate::Settings::keep_at_most`]), its CSV streamed whole.
    pub kept_every: u64,
    /// Per joint, the figures over every simulated sample, where the rows above are only
    /// every `record_every`-th of them (and of those every [`Trace::kept_every`]-th) (`None`: the rows are all there is, e.g. a trace
    /// read back from elsewhere). [`Trace::max_abs_error`] and the others use them.
    pub metrics: Option<Vec<super::simulate::JointMetrics>>,
}

impl Trace {
    /// The tracking error `e = q_des - q` (paper Eq. 11) of joint `j` at sample `k`.
    pub fn error(&self, k: usize, j: usize) -> f64 {
        self.q_des[k][j] - self.q[k][j]
    }
}

impl Trace {
    /// Converts the samples of a [`super::simulate::Run`] (those it kept).
    pub fn from_run<const N: usize>(
        experiment: &str,
        controller: ControllerKind,
        disturbance: &str,
        joint_names: &[&str],
        run: &super::simulate::Run<N>,
    ) -> Trace {
        let rows = |v: &[[f64; N]]| Rows::from_arrays(v);
        Trace {
            experiment: experiment.to_string(),
            controller,
            disturbance: disturbance.to_string(),
            joint_names: joint_names.iter().map(|s| s.to_string()).collect(),
            t: run.t.clone(),
            q: rows(&run.q),
            q_des: rows(&run.q_des),
            qd: rows(&run.qd),
            tau: rows(&run.tau),
            tau_ext: rows(&run.tau_ext),
            s: rows(&run.s),
            paper_trajectory: true,
            boundary_layer: None,
            nominal_scale: None,
            drives: None,
            motor: Rows::new(N),
            motor_held: Rows::new(N),
            metrics: Some(run.metrics.clone()),
            kept_every: run.kept_every,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` without samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// `max_k |e_j(t_k)|` over every sample, rad.
    pub fn max_abs_error(&self, j: usize) -> f64 {
        if let Some(m) = self.metrics.as_ref().and_then(|m| m.get(j)) {
            return m.max_abs_error;
        }
        (0..self.len())
            .map(|k| self.error(k, j).abs())
            .fold(0.0, f64::max)
    }

    /// Root mean square of `e_j` over every sample, rad.
    pub fn rms_error(&self, j: usize) -> f64 {
        if let Some(m) = self.metrics.as_ref().and_then(|m| m.get(j)) {
            return (m.sum_sq_error / m.samples.max(1) as f64).sqrt();
        }
        if self.is_empty() {
            return 0.0;
        }
        let sum: f64 = (0..self.len()).map(|k| self.error(k, j).powi(2)).sum();
        (sum / self.len() as f64).sqrt()
    }

    /// `max_k |tau_j(t_k)|`, N m.
    pub fn peak_abs_torque(&self, j: usize) -> f64 {
        if let Some(m) = self.metrics.as_ref().and_then(|m| m.get(j)) {
            return m.peak_abs_torque;
        }
        self.tau.iter().map(|r| r[j].abs()).fold(0.0, f64::max)
    }

    /// `max_k |tau_ext_j(t_k)|`, N m.
    pub fn peak_abs_external_torque(&self, j: usize) -> f64 {
        if let Some(m) = self.metrics.as_ref().and_then(|m| m.get(j)) {
            return m.peak_abs_external_torque;
        }
        self.tau_ext.iter().map(|r| r[j].abs()).fold(0.0, f64::max)
    }

    /// `max |s_j|` over every sample (over the recorded ones without [`Trace::metrics`]).
    pub fn max_abs_s(&self, j: usize) -> f64 {
        if let Some(m) = self.metrics.as_ref().and_then(|m| m.get(j)) {
            return m.max_abs_s;
        }
        self.max_abs_s_after(j, f64::NEG_INFINITY)
    }

    /// `max |s_j|` over the recorded samples at or after `t_from` (0 without `s`).
    pub fn max_abs_s_after(&self, j: usize, t_from: f64) -> f64 {
        self.s
            .iter()
            .zip(&self.t)
            .filter(|(_, t)| **t >= t_from)
            .map(|(r, _)| r[j].abs())
            .fold(0.0, f64::max)
    }
}
