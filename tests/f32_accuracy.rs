//! How accurate is the generated code in `f32`? Every generated function of every test model,
//! evaluated in `f32` and in `f64` at the same (f32-representable) inputs over random states
//! inside the joint limits; the largest error of the `f32` result relative to the `f64` one.
//!
//! `cargo test --test f32_accuracy -- --nocapture` prints the table that `docs/accuracy.md`
//! reproduces. Two figures per function:
//! - **error / scale**: `max |f32 - f64|` over the outputs, divided by the largest `|f64|` output
//!   of that function over all states. This is the asserted metric (bound [`BOUND`]).
//! - **worst entry**: per output entry, `max |f32 - f64|` divided by that entry's own largest
//!   `|f64|` over all states; the worst entry is named. An entry whose value is a small
//!   difference of large terms (cancellation) stands out here even when the function as a
//!   whole is accurate.

mod common;

use common::{cast, Rng, State};

/// Random states per model.
const STATES: usize = 2000;
/// Largest accepted `f32` error relative to the function's scale: about 100 ulp of `f32`.
const BOUND: f64 = 1e-5;
/// Largest accepted per-entry error relative to the entry's own scale (entries that are
/// identically zero in exact arithmetic are skipped, see [`ENTRY_FLOOR`]).
const ENTRY_BOUND: f64 = 1e-5;
/// Entries whose largest magnitude is below this fraction of their function's scale are
/// structurally zero (or nearly) and are not judged on their own.
const ENTRY_FLOOR: f64 = 1e-9;

/// The largest errors of one function.
struct Row {
    function: &'static str,
    entries: usize,
    max_abs_err: Vec<f64>,
    max_abs_val: Vec<f64>,
}

impl Row {
    fn new(function: &'static str, entries: usize) -> Row {
        Row {
            function,
            entries,
            max_abs_err: vec![0.0; entries],
            max_abs_val: vec![0.0; entries],
        }
    }

    fn record(&mut self, lo: &[f64], hi: &[f64]) {
        assert_eq!(lo.len(), self.entries, "{}", self.function);
        for (k, (a, b)) in lo.iter().zip(hi).enumerate() {
            let e = if a.is_finite() {
                (a - b).abs()
            } else {
                f64::INFINITY
            };
            self.max_abs_err[k] = self.max_abs_err[k].max(e);
            self.max_abs_val[k] = self.max_abs_val[k].max(b.abs());
        }
    }

    fn scale(&self) -> f64 {
        self.max_abs_val.iter().fold(0.0f64, |a, b| a.max(*b))
    }

    /// Error relative to the function's scale.
    fn relative(&self) -> f64 {
        let err = self.max_abs_err.iter().fold(0.0f64, |a, b| a.max(*b));
        if self.scale() == 0.0 {
            err
        } else {
            err / self.scale()
        }
    }

    /// The worst entry relative to its own scale, and its index.
    fn worst_entry(&self) -> (usize, f64) {
        let floor = ENTRY_FLOOR * self.scale();
        (0..self.entries)
            .filter(|&k| self.max_abs_val[k] > floor)
            .map(|k| (k, self.max_abs_err[k] / self.max_abs_val[k]))
            .fold((0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc })
    }
}

/// A name for entry `k` of a function's flattened output.
fn entry_name(function: &str, n: usize, k: usize) -> String {
    let matrix = |cols: usize, k: usize| format!("[{}][{}]", k / cols, k % cols);
    match function {
        "mass_matrix" | "coriolis_matrix" | "tool_jacobian" => matrix(n, k),
        "mass_coriolis_gravity" => {
            let (names, k) = if k < n * n {
                ("M", k)
            } else if k < 2 * n * n {
                ("C", k - n * n)
            } else {
                return format!("G[{}]", k - 2 * n * n);
            };
            format!("{names}{}", matrix(n, k))
        }
        "mass_matrix_and_bias" => {
            if k < n * n {
                format!("M{}", matrix(n, k))
            } else {
                format!("bias[{}]", k - n * n)
            }
        }
        _ => format!("[{k}]"),
    }
}

macro_rules! accuracy {
    ($($model:ident),* $(,)?) => {$(
        mod $model {
            use super::*;
            use fcm_test_models::$model as generated;
            use fcm_test_models::Real;

            const N: usize = generated::DOF;

            /// Every generated function at `s` in precision `R`, flattened to `f64`.
            fn evaluate<R: Real + fcm_test_models::Flat>(
                s: &State<N>,
                link_forces: &[f64; 3 * N],
            ) -> Vec<(&'static str, Vec<f64>)> {
                let (q, qd, qdd, f) = (cast::<R, N>(&s.q), cast(&s.qd), cast(&s.qdd), cast(&s.f));
                let lf: [[R; 3]; N] =
                    std::array::from_fn(|k| std::array::from_fn(|i| R::lit(link_forces[3 * k + i])));
                fcm_dynamics::OUTPUTS
                    .iter()
                    .map(|o| {
                        let parts = generated::evaluate(o.name, &q, &qd, &qdd, &cast(&s.tau()), &f, &lf)
                            .unwrap_or_else(|| panic!("no generated function `{}`", o.name));
                        (o.name, parts.concat())
                    })
                    .collect()
            }

            #[test]
            fn f32_error_is_bounded() {
                let name = stringify!($model);
                let mut rng = Rng::new(0xF32A_CC00_0000_0001, name);
                let mut rows: Vec<Row> = Vec::new();
                for i in 0..STATES {
                    let s = State::sample(&mut rng, &generated::JOINT_LIMITS, &generated::JOINT_KINDS.map(|k| k == fcm_runtime::JointKind::Revolute))
                        .rounded_to_f32();
                    let lf: [f64; 3 * N] = std::array::from_fn(|_| f64::from(rng.uniform(-100.0, 100.0) as f32));
                    let lo = evaluate::<f32>(&s, &lf);
                    let hi = evaluate::<f64>(&s, &lf);
                    if i == 0 {
                        rows = lo.iter().map(|(f, v)| Row::new(f, v.len())).collect();
                    }
                    for (row, ((_, a), (_, b))) in rows.iter_mut().zip(lo.iter().zip(&hi)) {
                        row.record(a, b);
                    }
                }
                let mut table = format!(
                    "\nf32 accuracy of {name} ({N} joints, {STATES} states): \
                     max|f32 - f64| / max|f64|, and the worst entry relative to its own scale\n\
                     {:<28} {:>12} {:>12}  {}\n",
                    "function", "error/scale", "worst entry", "entry"
                );
                let mut failures = Vec::new();
                for row in &rows {
                    let (k, e) = row.worst_entry();
                    let entry = entry_name(row.function, N, k);
                    table += &format!(
                        "{:<28} {:>12.2e} {:>12.2e}  {entry}\n",
                        row.function,
                        row.relative(),
                        e
                    );
                    if row.relative().is_nan() || row.relative() > BOUND {
                        failures.push(format!("{name}::{} error/scale {:.2e} > {BOUND:e}", row.function, row.relative()));
                    }
                    if e.is_nan() || e > ENTRY_BOUND {
                        failures.push(format!("{name}::{}{entry} entry error {e:.2e} > {ENTRY_BOUND:e}", row.function));
                    }
                }
                println!("{table}");
                assert!(failures.is_empty(), "{}\n{table}", failures.join("\n"));
            }
        }
    )*};
}

accuracy!(fcm, rrr_modified, stanford_like, ur5, mixed, drives);
