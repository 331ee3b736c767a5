//! Two generated robots in one program, prost-style: `build.rs` compiles the cannon of
//! `models/fcm.toml` and the 3-joint arm of `models/arm3.toml` into one module each, and the
//! same generic code (a sliding-mode controller sampled at 1 kHz, forward dynamics and RK4
//! from fcm-runtime) tracks a trajectory on both.
//!
//! `cargo run -p two-robots` prints the largest tracking error of each robot.

use fcm_runtime::control::{Desired, Smc, SmcGains};
use fcm_runtime::{dynamics, integrate, Dynamics};

/// The cannon (2 joints).
pub mod cannon {
    fcm_runtime::include_model!("cannon");
}

/// The 3-joint arm.
pub mod arm {
    fcm_runtime::include_model!("arm");
}

/// Control (and integration) steps per second.
const RATE: f64 = 1000.0;

/// The desired trajectory of joint `i` at `t`: a swing of 0.3 rad about the middle of its
/// limits, at 0.5 Hz, with its velocity and acceleration.
fn desired<const N: usize, D: Dynamics<N>>(t: f64) -> Desired<f64, N> {
    let w = std::f64::consts::PI;
    let mid = |i: usize| 0.5 * (D::JOINT_LIMITS[i][0] + D::JOINT_LIMITS[i][1]);
    Desired {
        q: std::array::from_fn(|i| mid(i) + 0.3 * (w * t).sin()),
        qd: std::array::from_fn(|_| 0.3 * w * (w * t).cos()),
        qdd: std::array::from_fn(|_| -0.3 * w * w * (w * t).sin()),
    }
}

/// Tracks [`desired`] for `seconds` with the sliding-mode law on `robot` (which is also the
/// plant: the controller's model is exact), starting 0.05 rad off on every joint. Returns
/// the largest `|q - q_des|` per joint over the last half of the run, rad.
pub fn track<const N: usize, D: Dynamics<N>>(robot: &D, seconds: f64) -> [f64; N] {
    let gains = SmcGains {
        lambda: [20.0; N],
        k: [5.0; N],
        phi: [0.5; N],
    };
    let law = Smc::new(&gains, 1.0);
    let start = desired::<N, D>(0.0);
    // the state: positions and velocities
    let mut x = [start.q.map(|q| q + 0.05), [0.0; N]];
    let h = 1.0 / RATE;
    let steps = (seconds * RATE) as usize;
    let mut worst = [0.0f64; N];
    for k in 0..steps {
        let t = k as f64 * h;
        let [q, qd] = x;
        let des = desired::<N, D>(t);
        if k >= steps / 2 {
            for i in 0..N {
                worst[i] = worst[i].max((q[i] - des.q[i]).abs());
            }
        }
        // zero-order hold: the torque is held over the step
        let tau = law.torque(robot, &q, &qd, &des, &[0.0; N]).tau;
        x = integrate::rk4_step(
            &mut |_, [q, qd]: &[[f64; N]; 2]| {
                let qdd = dynamics::forward_dynamics(robot, q, qd, &tau).unwrap_or([f64::NAN; N]);
                [*qd, qdd]
            },
            t,
            &x,
            h,
        );
    }
    worst
}

fn report<const N: usize, D: Dynamics<N>>(worst: [f64; N]) {
    println!("{} ({N} joints):", D::NAME);
    for (name, e) in D::JOINT_NAMES.iter().zip(worst) {
        println!("  {name:<10} max |q - q_des| = {:.3e} rad", e);
    }
}

fn main() {
    report::<2, cannon::Model>(track(&cannon::Model, 4.0));
    report::<3, arm::Model>(track(&arm::Model, 4.0));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both robots, one generic controller: after the initial error has decayed (lambda =
    /// 20/s), both track to well under a milliradian.
    #[test]
    fn both_robots_track_with_the_same_controller() {
        let cannon = track(&cannon::Model, 4.0);
        let arm = track(&arm::Model, 4.0);
        for e in cannon.iter().chain(&arm) {
            assert!(e.is_finite() && *e < 1e-4, "cannon {cannon:?}, arm {arm:?}");
        }
    }

    /// The two modules are different robots with their own constants.
    #[test]
    fn the_modules_are_distinct() {
        assert_eq!(cannon::DOF, 2);
        assert_eq!(arm::DOF, 3);
        assert_eq!(
            <arm::Model as Dynamics<3>>::JOINT_NAMES,
            ["base", "shoulder", "elbow"]
        );
        let q = [0.1, 0.2, 0.3];
        assert_eq!(arm::Model.mass_matrix(&q), arm::mass_matrix(&q));
    }
}
