//! CSV time series of a [`Trace`].
//!
//! Header `t`, then per joint `q_<joint>`, `q_des_<joint>`, `qd_<joint>`, `e_<joint>`,
//! `tau_<joint>`, `tau_ext_<joint>` and, for sliding-mode runs, `s_<joint>`; SI units (s,
//! rad, rad/s, N m). Numbers are written in Rust's shortest round-trip form, so equal traces
//! give byte-identical files and the file reads back to the same `f64`s.

use std::fmt::Write as _;

use super::simulate::Sample;
use super::trace::Trace;

/// The header line (with its newline) of the CSV of joints `joint_names`, with the sliding
/// variable's columns if `with_s`.
pub fn header(joint_names: &[impl AsRef<str>], with_s: bool) -> String {
    let mut out = String::from("t");
    for name in joint_names {
        let name = name.as_ref();
        for col in ["q", "q_des", "qd", "e", "tau", "tau_ext"] {
            let _ = write!(out, ",{col}_{name}");
        }
        if with_s {
            let _ = write!(out, ",s_{name}");
        }
    }
    out.push('\n');
    out
}

/// Appends one row (with its newline) to `out`: time, then per joint `q`, `q_des`, `qd`,
/// `e = q_des - q`, `tau`, `tau_ext` and, with `s`, the sliding variable.
#[allow(clippy::too_many_arguments)]
fn push_row(
    out: &mut String,
    joints: usize,
    t: f64,
    q: &[f64],
    q_des: &[f64],
    qd: &[f64],
    tau: &[f64],
    tau_ext: &[f64],
    s: Option<&[f64]>,
) {
    let _ = write!(out, "{t}");
    for j in 0..joints {
        let _ = write!(
            out,
            ",{:e},{:e},{:e},{:e},{:e},{:e}",
            q[j],
            q_des[j],
            qd[j],
            q_des[j] - q[j],
            tau[j],
            tau_ext[j]
        );
        if let Some(s) = s {
            let _ = write!(out, ",{:e}", s[j]);
        }
    }
    out.push('\n');
}

/// Appends the row of one recorded sample to `out`, as [`trace_csv`] writes it (the
/// sliding variable's columns if `with_s`, zero where the sample has none): streaming a
/// run's samples this way gives the file [`trace_csv`] gives of its whole trace.
pub fn push_sample<const N: usize>(out: &mut String, sample: &Sample<N>, with_s: bool) {
    let s = with_s.then(|| sample.s.unwrap_or([0.0; N]));
    push_row(
        out,
        N,
        sample.t,
        &sample.q,
        &sample.q_des,
        &sample.qd,
        &sample.tau,
        &sample.tau_ext,
        s.as_ref().map(|s| &s[..]),
    );
}

/// The CSV text of every `every`-th row of `trace` (the first and every `every`-th after;
/// `every = 0` is taken as 1): of its rows, which for a long run are every
/// [`Trace::kept_every`]-th recorded sample ([`crate::run_all_to`] streams them all).
pub fn trace_csv(trace: &Trace, every: usize) -> String {
    let every = every.max(1);
    let has_s = !trace.s.is_empty();
    let mut out = header(&trace.joint_names, has_s);
    for k in (0..trace.len()).step_by(every) {
        push_row(
            &mut out,
            trace.dof(),
            trace.t[k],
            &trace.q[k],
            &trace.q_des[k],
            &trace.qd[k],
            &trace.tau[k],
            &trace.tau_ext[k],
            has_s.then(|| &trace.s[k]),
        );
    }
    out
}
