//! `fcm linearize`: the state-space matrices of `xdot = f(x, tau)`, `x = (q, qd)`, at one
//! state, continuous and (with a sample time) discrete with zero-order hold.

use nalgebra::DMatrix;
use serde::ser::{Serialize, SerializeMap, Serializer};

use crate::cli::{derive_checked, load, state, Failure, ModelArgs};
use crate::evaluate::{
    forward_dynamics_derivatives, mass_matrix_is_positive_definite, text_row, FdDerivatives,
};
use fcm_dynamics::DeriveOptions;

/// The arguments of `fcm linearize`.
#[derive(Debug, Clone, clap::Args)]
pub struct LinearizeArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Joint positions, comma-separated (rad or m).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    pub q: Vec<f64>,
    /// Joint velocities (default: zeros).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub qd: Vec<f64>,
    /// Joint torques, N m or N (default: `C(q, qd) qd + G(q)` plus the drive trains'
    /// friction, which holds the state at zero acceleration: an equilibrium where `qd = 0`).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub tau: Vec<f64>,
    /// Also the discrete matrices for this sample time, s, with zero-order hold on `tau`.
    #[arg(long, value_name = "SECONDS")]
    pub dt: Option<f64>,
    /// Print JSON (keys q, qd, tau, qdd, A, B and with --dt: dt, Ad, Bd).
    #[arg(long)]
    pub json: bool,
}

/// The linearisation of the forward dynamics at one state.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization {
    /// The state and the torques it is taken at.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// Joint torques.
    pub tau: Vec<f64>,
    /// The accelerations there.
    pub qdd: Vec<f64>,
    /// `A = [[0, I], [d qdd / d q, d qdd / d qd]]`, `2n x 2n`.
    pub a: DMatrix<f64>,
    /// `B = [[0], [M^-1]]`, `2n x n`.
    pub b: DMatrix<f64>,
    /// With a sample time `dt`: `(dt, Ad, Bd)`, `x[k+1] - x0 = Ad (x[k] - x0) + Bd (tau[k] -
    /// tau0)` to first order, `[[Ad, Bd], [0, I]] = exp([[A, B], [0, 0]] dt)`.
    pub discrete: Option<(f64, DMatrix<f64>, DMatrix<f64>)>,
}

/// The largest `|[A B] dt|` (sum of the entries' magnitudes) [`Linearization::discretize`]
/// takes: beyond, the exponential overflows `f64` for any system that is not strongly
/// damped, and a sample time that long is not one.
pub const MAX_EXPONENT_NORM: f64 = 1e6;

/// `A` and `B` from the derivatives of the rigid-body forward dynamics and the derivative
/// `d friction_j / d qd_j` of each joint's friction.
pub fn continuous(fd: &FdDerivatives, dfriction: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = fd.qdd.len();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let mut b = DMatrix::zeros(2 * n, n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = fd.dqdd_dq[i][j];
            a[(n + i, n + j)] = fd.dqdd_dqd[i][j] - fd.minv[i][j] * dfriction[j];
            b[(n + i, j)] = fd.minv[i][j];
        }
    }
    (a, b)
}

/// The drive trains' friction at `qd` and its derivatives `d friction_j / d qd_j` (zero for
/// a joint without a drive train).
pub fn friction(chain: &fcm_model::Chain, qd: &[f64]) -> (Vec<f64>, Vec<f64>) {
    qd.iter()
        .enumerate()
        .map(|(j, &v)| {
            chain
                .drives
                .get(j)
                .map_or((0.0, 0.0), |d| (d.friction(v), d.friction_derivative(v)))
        })
        .unzip()
}

/// Zero-order-hold discretisation: `(Ad, Bd)` from the exponential of the augmented matrix
/// `[[A, B], [0, 0]] dt`.
pub fn zero_order_hold(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    dt: f64,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let (s, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::zeros(s + m, s + m);
    aug.view_mut((0, 0), (s, s)).copy_from(&(a * dt));
    aug.view_mut((0, s), (s, m)).copy_from(&(b * dt));
    let e = aug.exp();
    (
        e.view((0, 0), (s, s)).into_owned(),
        e.view((0, s), (s, m)).into_owned(),
    )
}

/// Linearises `M(q) qdd + C(q, qd) qd + G(q) + friction(qd) = tau` (the friction of the
/// chain's drive trains) at `(q, qd, tau)`; `tau = None` takes `C qd + G + friction`.
/// Continuous only: [`Linearization::discretize`] adds the discrete matrices.
pub fn linearize(
    d: &fcm_dynamics::Derivation,
    chain: &fcm_model::Chain,
    q: &[f64],
    qd: &[f64],
    tau: Option<&[f64]>,
) -> Linearization {
    let (f, df) = friction(chain, qd);
    let tau = match tau {
        Some(t) => t.to_vec(),
        None => {
            let bias = d.evaluate(&d.bias, q, qd, &vec![0.0; q.len()], &[0.0; 3]);
            bias.iter().zip(&f).map(|(b, f)| b + f).collect()
        }
    };
    let rigid: Vec<f64> = tau.iter().zip(&f).map(|(t, f)| t - f).collect();
    let fd = forward_dynamics_derivatives(d, q, qd, &rigid);
    let (a, b) = continuous(&fd, &df);
    Linearization {
        q: q.to_vec(),
        qd: qd.to_vec(),
        tau,
        qdd: fd.qdd,
        a,
        b,
        discrete: None,
    }
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

impl Serialize for Linearization {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(None)?;
        map.serialize_entry("q", &self.q)?;
        map.serialize_entry("qd", &self.qd)?;
        map.serialize_entry("tau", &self.tau)?;
        map.serialize_entry("qdd", &self.qdd)?;
        map.serialize_entry("A", &rows(&self.a))?;
        map.serialize_entry("B", &rows(&self.b))?;
        if let Some((dt, ad, bd)) = &self.discrete {
            map.serialize_entry("dt", dt)?;
            map.serialize_entry("Ad", &rows(ad))?;
            map.serialize_entry("Bd", &rows(bd))?;
        }
        map.end()
    }
}

impl Linearization {
    /// Adds the zero-order-hold matrices for sample time `dt`; refuses (saying why) a `dt`
    /// for which `|[A B] dt|` is not finite or exceeds [`MAX_EXPONENT_NORM`], or whose
    /// matrices overflow.
    pub fn discretize(&mut self, dt: f64) -> Result<(), String> {
        let norm = (self.a.iter().chain(self.b.iter()))
            .map(|x| x.abs())
            .sum::<f64>()
            * dt;
        if norm.is_nan() || norm > MAX_EXPONENT_NORM {
            return Err(format!(
                "--dt {dt:e} s is too long for this state: |[A B] dt| = {norm:e} (the sum of its \
                 entries' magnitudes) exceeds {MAX_EXPONENT_NORM:e}, where the matrix \
                 exponential overflows f64; use a shorter sample time"
            ));
        }
        let (ad, bd) = zero_order_hold(&self.a, &self.b, dt);
        if !ad.iter().chain(bd.iter()).all(|x| x.is_finite()) {
            return Err(format!(
                "the discrete matrices for --dt {dt:e} s overflow f64 at this state; use a \
                 shorter sample time"
            ));
        }
        self.discrete = Some((dt, ad, bd));
        Ok(())
    }

    /// A human-readable rendering.
    pub fn to_text(&self) -> String {
        use std::fmt::Write as _;
        let line = text_row;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "xdot = A (x - x0) + B (tau - tau0), x = (q, qd), at\n  q    = [{}]\n  qd   = [{}]\n  tau  = [{}]\n  qdd  = [{}]",
            line(&self.q),
            line(&self.qd),
            line(&self.tau),
            line(&self.qdd)
        );
        let matrix = |out: &mut String, name: &str, m: &DMatrix<f64>| {
            let _ = writeln!(out, "{name} =");
            for r in rows(m) {
                let _ = writeln!(out, "  [{}]", line(&r));
            }
        };
        matrix(&mut out, "A", &self.a);
        matrix(&mut out, "B", &self.b);
        if let Some((dt, ad, bd)) = &self.discrete {
            let _ = writeln!(out, "zero-order hold, dt = {dt} s:");
            matrix(&mut out, "Ad", ad);
            matrix(&mut out, "Bd", bd);
        }
        out
    }
}

/// Runs `fcm linearize`; what to print.
pub fn run(args: LinearizeArgs) -> Result<String, Failure> {
    let m = load(&args.model)?;
    let n = m.chain.dof();
    let q = state("--q", args.q, n)?;
    let qd = state("--qd", args.qd, n)?;
    let tau = if args.tau.is_empty() {
        None
    } else {
        Some(state("--tau", args.tau, n)?)
    };
    if let Some(dt) = args.dt {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(Failure(format!(
                "error: --dt must be a positive, finite sample time in seconds, got {dt}"
            )));
        }
    }
    let d = derive_checked(&m, &DeriveOptions::default())?;
    if !mass_matrix_is_positive_definite(&d, &q) {
        return Err(Failure(format!(
            "error: M(q) is not positive definite at q = [{}]: forward dynamics, and so its \
             linearisation, does not exist there",
            q.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(",")
        )));
    }
    let mut l = linearize(&d, &m.chain, &q, &qd, tau.as_deref());
    let finite = |m: &DMatrix<f64>| m.iter().all(|x| x.is_finite());
    if !(finite(&l.a) && finite(&l.b) && l.qdd.iter().all(|x| x.is_finite())) {
        return Err(Failure(
            "error: the linearisation is not finite at this state: an intermediate result \
             overflowed f64"
                .to_string(),
        ));
    }
    if let Some(dt) = args.dt {
        l.discretize(dt)
            .map_err(|e| Failure(format!("error: {e}")))?;
    }
    if args.json {
        let mut s = serde_json::to_string_pretty(&l).map_err(|e| Failure(e.to_string()))?;
        s.push('\n');
        Ok(s)
    } else {
        Ok(l.to_text())
    }
}
