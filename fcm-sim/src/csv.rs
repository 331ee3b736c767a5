//! CSV time series of a [`Trace`].
//!
//! Header `t`, then per joint `q_<joint>`, `q_des_<joint>`, `qd_<joint>`, `e_<joint>`,
//! `tau_<joint>`, `tau_ext_<joint>` and, for sliding-mode runs, `s_<joint>`; SI units (s,
//! rad, rad/s, N m). Numbers are written in Rust's shortest round-trip form, so equal traces
//! give byte-identical files and the file reads back to the same `f64`s.

use std::fmt::Write as _;

use super::trace::Trace;

/// The CSV text of every `every`-th row of `trace` (the first and every `every`-th after;
/// `every = 0` is taken as 1).
pub fn trace_csv(trace: &Trace, every: usize) -> String {
    let every = every.max(1);
    let has_s = !trace.s.is_empty();
    let mut out = String::from("t");
    for name in &trace.joint_names {
        for col in ["q", "q_des", "qd", "e", "tau", "tau_ext"] {
            let _ = write!(out, ",{col}_{name}");
        }
        if has_s {
            let _ = write!(out, ",s_{name}");
        }
    }
    out.push('\n');
    for k in (0..trace.len()).step_by(every) {
        let _ = write!(out, "{}", trace.t[k]);
        for j in 0..trace.dof() {
            let _ = write!(
                out,
                ",{:e},{:e},{:e},{:e},{:e},{:e}",
                trace.q[k][j],
                trace.q_des[k][j],
                trace.qd[k][j],
                trace.error(k, j),
                trace.tau[k][j],
                trace.tau_ext[k][j]
            );
            if has_s {
                let _ = write!(out, ",{:e}", trace.s[k][j]);
            }
        }
        out.push('\n');
    }
    out
}
