//! Ordinary differential equation solvers for the simulator: the classical fixed-step
//! Runge-Kutta method (RK4) and the adaptive Dormand-Prince 5(4) pair with error control.
//!
//! Both work on any [`OdeState`]: a fixed-size array `[f64; S]` or a pair of joint arrays
//! `[[f64; N]; 2]` (positions, velocities), so that sizes are known at compile time and the
//! stage loops unroll.
//!
//! ```
//! use fcm_sim::integrate::{dopri5, rk4_step, Dopri5Options, Dopri5Stats};
//!
//! // x' = -x, x(0) = 1
//! let mut f = |_t: f64, x: &[f64; 1]| [-x[0]];
//! let x = rk4_step(&mut f, 0.0, &[1.0], 0.01);
//! assert!((x[0] - (-0.01_f64).exp()).abs() < 1e-12);
//!
//! let mut stats = Dopri5Stats::default();
//! let mut h = 0.0; // 0: let the solver choose the first step
//! let x = dopri5(&mut f, 0.0, [1.0], 1.0, &Dopri5Options::default(), &mut h, &mut stats).unwrap();
//! assert!((x[0] - (-1.0_f64).exp()).abs() < 1e-8);
//! ```

// The state trait, the stage combination and the RK4 step are fcm-runtime's, shared with
// firmware; this module adds fixed-step runs and Dormand-Prince on top.
pub use fcm_runtime::integrate::{combine, rk4_step, rk4_step_of, OdeState, RightHandSide};

/// `n` RK4 steps of size `(t1 - t0) / n` from `(t0, x)`; the state at `t1`.
#[inline(always)]
pub fn rk4<X: OdeState<f64>>(
    f: &mut impl RightHandSide<f64, X>,
    t0: f64,
    x: X,
    t1: f64,
    n: u32,
) -> X {
    let h = (t1 - t0) / f64::from(n.max(1));
    let mut x = x;
    for i in 0..n.max(1) {
        x = rk4_step_of(f, t0 + f64::from(i) * h, &x, h);
    }
    x
}

// Dormand & Prince (1980), "A family of embedded Runge-Kutta formulae", the RK5(4)7M pair:
// Butcher tableau (c, a), 5th-order weights b (= the last row of a: FSAL) and the
// difference e = b - b* to the embedded 4th-order weights.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// The result of one Dormand-Prince step.
#[derive(Clone, Copy, Debug)]
pub struct Dopri5Step<X> {
    /// The fifth-order solution at `t + h`.
    pub x: X,
    /// The local error estimate (fifth- minus fourth-order solution).
    pub error: X,
    /// `f(t + h, x)`: the first stage of the next step (first same as last).
    pub f_new: X,
}

/// One Dormand-Prince 5(4) step of size `h` from `(t, x)`, given `k1 = f(t, x)`.
/// Six new evaluations of `f`.
#[inline]
pub fn dopri5_step<X: OdeState<f64>>(
    f: &mut impl RightHandSide<f64, X>,
    t: f64,
    x: &X,
    k1: &X,
    h: f64,
) -> Dopri5Step<X> {
    let k2 = f.eval(t + C2 * h, &combine(x, h, [(A21, k1)]));
    let k3 = f.eval(t + C3 * h, &combine(x, h, [(A31, k1), (A32, &k2)]));
    let k4 = f.eval(
        t + C4 * h,
        &combine(x, h, [(A41, k1), (A42, &k2), (A43, &k3)]),
    );
    let k5 = f.eval(
        t + C5 * h,
        &combine(x, h, [(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)]),
    );
    let k6 = f.eval(
        t + h,
        &combine(
            x,
            h,
            [(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
        ),
    );
    let x_new = combine(x, h, [(B1, k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)]);
    let k7 = f.eval(t + h, &x_new);
    let mut zero = *x;
    zero.components_mut().fill(0.0);
    let error = combine(
        &zero,
        h,
        [
            (E1, k1),
            (E3, &k3),
            (E4, &k4),
            (E5, &k5),
            (E6, &k6),
            (E7, &k7),
        ],
    );
    Dopri5Step {
        x: x_new,
        error,
        f_new: k7,
    }
}

/// Settings of [`dopri5`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance on each component.
    pub rtol: f64,
    /// Absolute tolerance on each component.
    pub atol: f64,
    /// Largest step, in the units of `t` (`f64::INFINITY` for none).
    pub max_step: f64,
    /// Safety factor on the optimal step, `< 1`.
    pub safety: f64,
    /// Smallest factor by which one step may shrink the next.
    pub min_factor: f64,
    /// Largest factor by which one step may grow the next.
    pub max_factor: f64,
    /// Give up once `stats` counts this many steps (accepted plus rejected), over all the
    /// calls that share it: the budget of a whole run.
    pub max_steps: u64,
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Dopri5Options {
            rtol: 1e-9,
            atol: 1e-12,
            max_step: f64::INFINITY,
            safety: 0.9,
            min_factor: 0.2,
            max_factor: 10.0,
            max_steps: 1_000_000,
        }
    }
}

/// Counters of [`dopri5`], accumulated over calls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Dopri5Stats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps (error above tolerance; retried with a smaller step).
    pub rejected: u64,
    /// Evaluations of `f`.
    pub evaluations: u64,
}

/// Why an integration stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum IntegrateError {
    /// The step size fell below the resolution of `t`.
    StepUnderflow {
        /// Where.
        t: f64,
        /// The step that was too small.
        h: f64,
    },
    /// More than [`Dopri5Options::max_steps`] steps.
    TooManySteps(u64),
    /// The right-hand side returned NaN or infinity.
    NotFinite(f64),
}

impl std::fmt::Display for IntegrateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IntegrateError::StepUnderflow { t, h } => write!(
                f,
                "step size underflow at t = {t} (h = {h:e}): the problem is too stiff or singular"
            ),
            IntegrateError::TooManySteps(n) => write!(
                f,
                "Dormand-Prince took {n} steps (accepted and rejected) without finishing: the \
                 tolerances are too tight for this run, or the dynamics too stiff; loosen \
                 rtol/atol, or raise max_steps"
            ),
            IntegrateError::NotFinite(t) => write!(f, "the state is not finite at t = {t}"),
        }
    }
}

impl std::error::Error for IntegrateError {}

/// The scaled RMS norm of the error, Hairer-Norsett-Wanner (II.4.11).
fn error_norm<X: OdeState<f64>>(x: &X, x_new: &X, err: &X, o: &Dopri5Options) -> f64 {
    let (x, x_new, err) = (x.components(), x_new.components(), err.components());
    let mut sum = 0.0;
    for i in 0..x.len() {
        let scale = o.atol + o.rtol * x[i].abs().max(x_new[i].abs());
        let r = err[i] / scale;
        sum += r * r;
    }
    (sum / x.len().max(1) as f64).sqrt()
}

/// An initial step guess (Hairer-Norsett-Wanner II.4, "starting step size", simplified):
/// `0.01 * |x| / |f|` in the tolerance-scaled norm, at most `max_step` and `t1 - t0`.
fn initial_step<X: OdeState<f64>>(x: &X, k1: &X, span: f64, o: &Dopri5Options) -> f64 {
    let (x, k1) = (x.components(), k1.components());
    let (mut d0, mut d1) = (0.0, 0.0);
    for i in 0..x.len() {
        let scale = o.atol + o.rtol * x[i].abs();
        d0 += (x[i] / scale).powi(2);
        d1 += (k1[i] / scale).powi(2);
    }
    let h = if d0 < 1e-10 || d1 < 1e-10 {
        1e-6
    } else {
        0.01 * (d0 / d1).sqrt()
    };
    h.min(o.max_step).min(span)
}

/// Integrates `x' = f(t, x)` from `(t0, x0)` to `t1 > t0` with the adaptive Dormand-Prince
/// 5(4) method (local extrapolation, FSAL, error per component against
/// `atol + rtol |x|`), landing exactly on `t1`. `h` is the step to try first (`<= 0`:
/// estimate one) and returns the step the controller proposes next, so that a caller
/// restarting the solver at every control sample keeps its step size. Counts go to `stats`.
pub fn dopri5<X: OdeState<f64>>(
    f: &mut impl RightHandSide<f64, X>,
    t0: f64,
    x0: X,
    t1: f64,
    options: &Dopri5Options,
    h: &mut f64,
    stats: &mut Dopri5Stats,
) -> Result<X, IntegrateError> {
    let o = options;
    let mut t = t0;
    let mut x = x0;
    let mut k1 = f.eval(t, &x);
    stats.evaluations += 1;
    if *h <= 0.0 || !h.is_finite() {
        *h = initial_step(&x, &k1, t1 - t0, o);
    }
    while t < t1 {
        let remaining = t1 - t;
        // Land exactly on t1; avoid a sliver of a last step.
        let mut step = h.min(o.max_step);
        let last = step >= remaining || step * 1.01 >= remaining;
        if last {
            step = remaining;
        }
        if step <= f64::EPSILON * t.abs().max(1.0) * 4.0 {
            return Err(IntegrateError::StepUnderflow { t, h: step });
        }
        if stats.accepted + stats.rejected >= o.max_steps {
            return Err(IntegrateError::TooManySteps(o.max_steps));
        }
        let r = dopri5_step(f, t, &x, &k1, step);
        stats.evaluations += 6;
        let err = error_norm(&x, &r.x, &r.error, o);
        if !err.is_finite() {
            return Err(IntegrateError::NotFinite(t));
        }
        // Optimal factor for a 5(4) pair: err^(-1/5).
        let factor = if err == 0.0 {
            o.max_factor
        } else {
            (o.safety * err.powf(-0.2)).clamp(o.min_factor, o.max_factor)
        };
        if err <= 1.0 {
            stats.accepted += 1;
            t = if last { t1 } else { t + step };
            x = r.x;
            k1 = r.f_new;
            // A step clipped to land on t1 says little about the step size: keep the
            // proposal unless the clipped step itself asks for more.
            let proposed = step * factor;
            *h = if last && step < *h {
                h.max(proposed)
            } else {
                proposed
            }
            .min(o.max_step);
        } else {
            stats.rejected += 1;
            *h = step * factor.min(1.0);
        }
    }
    Ok(x)
}
