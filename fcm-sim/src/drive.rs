//! The motors' side of a run: what each joint's drive train ([`fcm_model::Drive`]) asks of
//! its motor so that the joint gets the torque the controller commanded, against the
//! motor's ratings.
//!
//! The paper's controllers command joint torques and its plant is the links alone; its
//! Table 2 puts a motor behind each joint through a 23:1 gear and a 50:1 worm. Per recorded
//! sample, with `N` the drive's ratio, `w = qd` the joint speed and `tau` the commanded
//! joint torque plus the drive's own joint friction (`Drive::friction`):
//!
//! - the motor turns at `N w`;
//! - where the joint takes power from the drive (`tau w > 0`) the motor supplies
//!   `tau / (N eta)`, `eta` the forward efficiency of the stages; where the load gives power
//!   back or is held (`tau w <= 0`), `eta_b tau / N`, `eta_b` the back-driving efficiency:
//!   zero for a self-locking worm, which holds the load by itself ("the worm holds");
//! - plus the torque that accelerates the motor's own rotor, `J_rotor N qdd` (`qdd` by
//!   central differences of the recorded speeds), which the paper's plant leaves out.
//!
//! `eta_b = 0` is the locking limit: lowering an overhauling load then takes no motor torque,
//! where a worm locked with margin takes some (that needs its lead and friction angles,
//! which a model file does not give). The motor's power is `tau_m N w`. What is neglected:
//! the rotor's gyroscopic coupling with the moving links (its axis turns with the link it is
//! mounted on: a torque of order `J_rotor N qd_i qd_j`, about 1e-4 N m on the paper's
//! trajectory against joint torques of 1 to 20 N m), the gears' backlash and elasticity,
//! and the electrical side (the schema has no torque constant, so no current).
//!
//! [`motor_demand`] is an account of the demand along a run's motion: for a run on the links
//! alone the motion is the run's, the reflected rotor inertia (`N^2 J_rotor`, the armature)
//! is what the motor must supply on top, and a motor that could not would change the
//! motion. [`DrivenPlant`] puts the drives in the loop instead (`plant = "drives"`), and
//! for its runs the account takes the recorded motor torques.

use fcm_model::Drive;

use super::trace::Trace;

/// One joint's motor over a run, per recorded sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MotorDemand {
    /// Motor torque, N m.
    pub torque: Vec<f64>,
    /// Motor speed, rad/s.
    pub speed: Vec<f64>,
    /// Mechanical power the motor delivers, W (negative: it brakes).
    pub power: Vec<f64>,
    /// Whether a self-locking stage holds the load at the sample.
    pub held: Vec<bool>,
    /// Where the worm holds, the load's torque that a back-drivable gear (`eta_b = eta`)
    /// would pass to the motor, `eta tau / N`; zero elsewhere.
    pub load_if_backdrivable: Vec<f64>,
    /// In a run through the drives: whether the motor was at its torque limit (the command
    /// asked for more).
    pub saturated: Vec<bool>,
}

impl MotorDemand {
    /// Largest `|torque|`.
    pub fn peak_torque(&self) -> f64 {
        self.torque.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// RMS torque (the thermal load, against the continuous rating).
    pub fn rms_torque(&self) -> f64 {
        rms(&self.torque)
    }

    /// Largest `|speed|`.
    pub fn peak_speed(&self) -> f64 {
        self.speed.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// Largest power delivered.
    pub fn peak_power(&self) -> f64 {
        self.power.iter().fold(0.0, |m, x| m.max(*x))
    }

    /// The fraction of samples in which the motor was at its torque limit.
    pub fn saturated_fraction(&self) -> f64 {
        if self.saturated.is_empty() {
            return 0.0;
        }
        self.saturated.iter().filter(|h| **h).count() as f64 / self.saturated.len() as f64
    }

    /// The fraction of samples in which the worm holds the load.
    pub fn held_fraction(&self) -> f64 {
        if self.held.is_empty() {
            return 0.0;
        }
        self.held.iter().filter(|h| **h).count() as f64 / self.held.len() as f64
    }

    /// Largest `|load_if_backdrivable|`: the load a back-drivable gear would pass to the
    /// motor where the self-locking one holds it.
    pub fn peak_load_if_backdrivable(&self) -> f64 {
        self.load_if_backdrivable
            .iter()
            .fold(0.0, |m, x| m.max(x.abs()))
    }

    /// Largest `|torque|` where the worm holds (the rotor's own torque only).
    pub fn peak_torque_held(&self) -> f64 {
        self.torque
            .iter()
            .zip(&self.held)
            .filter(|(_, h)| **h)
            .fold(0.0, |m, (x, _)| m.max(x.abs()))
    }
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// The motor torque for joint torque `tau` moving the joint in direction `w` (its speed, or
/// at rest its acceleration) through a gear of ratio `n`, forward efficiency `eta` and
/// back-driving efficiency `eta_b`; whether the gear holds.
fn through_gear(tau: f64, w: f64, n: f64, eta: f64, eta_b: f64) -> (f64, bool) {
    if tau * w > 0.0 {
        (tau / (n * eta), false)
    } else {
        (eta_b * tau / n, eta_b == 0.0 && tau != 0.0)
    }
}

/// Each joint's motor over `trace`, for the drive trains `drives` (one per joint). A run
/// through the drives in the loop (`plant = "drives"`) recorded its motor torques and where
/// the worms held: they are taken as they are.
pub fn motor_demand(trace: &Trace, drives: &[Drive]) -> Vec<MotorDemand> {
    let len = trace.len();
    if trace.motor.len() == len && len > 0 {
        return drives
            .iter()
            .enumerate()
            .map(|(j, d)| {
                let n = d.ratio().to_f64();
                let jd = JointDrive::new(d);
                let mut out = MotorDemand::default();
                for k in 0..len {
                    let (tm, w) = (trace.motor[k][j], trace.qd[k][j]);
                    let wanted = jd.motor_torque_wanted(trace.tau[k][j], w);
                    out.saturated
                        .push(wanted.abs() > tm.abs() * (1.0 + 1e-12) + 1e-300);
                    out.torque.push(tm);
                    out.speed.push(n * w);
                    out.power.push(tm * n * w);
                    out.held.push(trace.motor_held.get(k).is_some_and(|h| h[j]));
                    out.load_if_backdrivable.push(0.0);
                }
                out
            })
            .collect();
    }
    drives
        .iter()
        .enumerate()
        .map(|(j, d)| {
            let n = d.ratio().to_f64();
            let (eta, eta_b) = (d.efficiency().to_f64(), d.backdrive_efficiency().to_f64());
            let rotor = d.rotor_inertia.to_f64();
            let mut out = MotorDemand::default();
            for k in 0..len {
                let w = trace.qd[k][j];
                let (a, b) = (k.saturating_sub(1), (k + 1).min(len - 1));
                let qdd = if b > a {
                    (trace.qd[b][j] - trace.qd[a][j]) / (trace.t[b] - trace.t[a])
                } else {
                    0.0
                };
                let tau = trace.tau[k][j] + d.friction(w);
                let dir = if w != 0.0 { w } else { qdd };
                let (through, held) = through_gear(tau, dir, n, eta, eta_b);
                let inertial = rotor * n * qdd;
                out.torque.push(through + inertial);
                out.load_if_backdrivable.push(if held {
                    through_gear(tau, dir, n, eta, eta).0
                } else {
                    0.0
                });
                out.speed.push(n * w);
                out.power.push((through + inertial) * n * w);
                out.held.push(held);
            }
            out
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::ControllerKind;
    use crate::simulate::{Plant, RigidBodyPlant};
    use fcm_model::{GearStage, Number};
    use fcm_runtime::model::{Model, DOF};

    #[test]
    fn a_direct_drive_is_the_links_and_a_worm_holds_against_the_load() {
        let direct = JointDrive::new(&Drive::default());
        let plant = DrivenPlant::new(Model, [direct; DOF]);
        let links = RigidBodyPlant(Model);
        // any model compiled in (FCM_MODEL): states of its size
        let f = |a: f64, b: f64| -> [f64; DOF] { core::array::from_fn(|j| a + b * j as f64) };
        let (q, qd, tau) = (f(0.3, 0.5), f(0.2, -0.6), f(1.5, 2.5));
        let mut x = [q, qd];
        plant.sample(&mut x, &tau, &[0.0; DOF]);
        let a = plant.acceleration(&q, &qd, &tau).unwrap();
        let b = links.acceleration(&q, &qd, &tau).unwrap();
        for j in 0..DOF {
            assert!(
                (a[j] - b[j]).abs() <= 1e-12 * b[j].abs().max(1.0),
                "{a:?} {b:?}"
            );
        }
        // behind self-locking worms, with the motors off: gravity and an external torque
        // cannot move the joints at rest; behind back-drivable gears they do
        let locked = JointDrive::new(&worm());
        let plant = DrivenPlant::new(Model, [locked; DOF]);
        let ext = f(3.0, -5.0);
        let mut x = [q, [0.0; DOF]];
        plant.sample(&mut x, &[0.0; DOF], &ext);
        let a = plant.acceleration(&q, &[0.0; DOF], &ext).unwrap();
        assert_eq!(a, [0.0; DOF]);
        assert_eq!(plant.actuator().unwrap().1, [true; DOF]);
        let mut free = worm();
        free.stages[1].backdrive_efficiency = Some(Number::ratio(1, 4));
        let plant = DrivenPlant::new(Model, [JointDrive::new(&free); DOF]);
        plant.sample(&mut x, &[0.0; DOF], &ext);
        let a = plant.acceleration(&q, &[0.0; DOF], &ext).unwrap();
        assert!(a.iter().all(|x| *x != 0.0), "{a:?}");
        // a motor driving a worm: (M + eta N^2 J) qdd = eta N tau_m - b on each row
        let plant = DrivenPlant::new(Model, [locked; DOF]);
        let tau = f(2.0, 7.0);
        let slow = [0.1; DOF];
        let mut x = [q, slow];
        plant.sample(&mut x, &tau, &[0.0; DOF]);
        let a = plant.acceleration(&q, &slow, &tau).unwrap();
        let (m, bias) = fcm_runtime::Dynamics::mass_matrix_and_bias(&Model, &q, &slow);
        // a controller evaluated continuously: a command other than the sampled one goes
        // through the motors as it is, as if sampled
        let other = f(-1.0, 3.0);
        let continuous = plant
            .driven_acceleration(&q, &slow, &other, &[0.0; DOF])
            .unwrap();
        let resampled = DrivenPlant::new(Model, [locked; DOF]);
        resampled.sample(&mut [q, slow], &other, &[0.0; DOF]);
        assert_eq!(
            continuous,
            resampled.acceleration(&q, &slow, &other).unwrap()
        );
        let (tm, held) = plant.actuator().unwrap();
        // the rows the motor drives (on the cannon, both)
        for j in (0..DOF).filter(|&j| !held[j]) {
            let lhs: f64 =
                (0..DOF).map(|k| m[j][k] * a[k]).sum::<f64>() + 0.3 * locked.armature * a[j];
            let rhs = 0.3 * 1150.0 * tm[j] - bias[j];
            assert!(
                (lhs - rhs).abs() < 1e-12 * rhs.abs().max(1.0),
                "{j}: {lhs} {rhs}"
            );
        }
    }

    fn worm() -> Drive {
        Drive {
            stages: vec![
                GearStage {
                    ratio: Number::int(23),
                    efficiency: Number::ratio(3, 4),
                    backdrive_efficiency: None,
                },
                GearStage {
                    ratio: Number::int(50),
                    efficiency: Number::ratio(2, 5),
                    backdrive_efficiency: Some(Number::ZERO),
                },
            ],
            rotor_inertia: Number::ratio(22, 10_000_000),
            ..Drive::default()
        }
    }

    #[test]
    fn the_motor_drives_through_the_efficiency_and_the_worm_holds_what_pushes_back() {
        // constant speed, so no rotor torque: driving, then pushed back, then at rest
        let trace = Trace {
            experiment: "x".into(),
            controller: ControllerKind::Pd,
            disturbance: "none".into(),
            joint_names: vec!["a".into()],
            t: vec![0.0, 0.1, 0.2],
            q: vec![vec![0.0]; 3].into(),
            q_des: vec![vec![0.0]; 3].into(),
            qd: vec![vec![0.5]; 3].into(),
            tau: vec![vec![6.9], vec![-6.9], vec![0.0]].into(),
            tau_ext: vec![vec![0.0]; 3].into(),
            ..Trace::default()
        };
        let m = &motor_demand(&trace, &[worm()])[0];
        // 6.9 / (1150 * 0.3) = 0.02 N m
        assert!((m.torque[0] - 0.02).abs() < 1e-15);
        assert_eq!((m.torque[1], m.held[1]), (0.0, true));
        assert!((m.load_if_backdrivable[1] + 6.9 * 0.3 / 1150.0).abs() < 1e-15);
        assert_eq!(
            (m.load_if_backdrivable[0], m.load_if_backdrivable[2]),
            (0.0, 0.0)
        );
        assert!(!m.held[2]);
        assert_eq!(m.speed, [575.0; 3]);
        assert!((m.power[0] - 0.02 * 575.0).abs() < 1e-12);
        assert!((m.held_fraction() - 1.0 / 3.0).abs() < 1e-15);
        // accelerating: the rotor's J N qdd on top
        let mut acc = trace.clone();
        acc.qd = vec![vec![0.0], vec![0.1], vec![0.2]].into();
        acc.tau = vec![vec![0.0]; 3].into();
        let m = &motor_demand(&acc, &[worm()])[0];
        assert!((m.torque[1] - 22e-7 * 1150.0 * 1.0).abs() < 1e-15);
    }
}

/// One joint's drive train as the closed loop uses it (SI, motor side where it says so).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointDrive {
    /// Total ratio `N`.
    pub ratio: f64,
    /// Forward efficiency.
    pub efficiency: f64,
    /// Back-driving efficiency; 0 for a self-locking stage.
    pub backdrive_efficiency: f64,
    /// The armature `N^2 J_rotor`, at the joint.
    pub armature: f64,
    /// The motor's peak torque (infinite without ratings).
    pub peak_torque: f64,
    /// The motor's top speed, rad/s (infinite without ratings).
    pub max_speed: f64,
    /// Viscous friction at the joint.
    pub viscous_friction: f64,
    /// Coulomb friction at the joint.
    pub coulomb_friction: f64,
    /// Its smoothing speed.
    pub friction_smoothing: f64,
}

impl JointDrive {
    /// The closed-loop form of `d`.
    pub fn new(d: &Drive) -> JointDrive {
        let (peak, speed) = d
            .motor
            .as_ref()
            .map_or((f64::INFINITY, f64::INFINITY), |m| {
                (m.peak_torque.to_f64(), m.max_speed.to_f64())
            });
        JointDrive {
            ratio: d.ratio().to_f64(),
            efficiency: d.efficiency().to_f64(),
            backdrive_efficiency: d.backdrive_efficiency().to_f64(),
            armature: d.armature().to_f64(),
            peak_torque: peak,
            max_speed: speed,
            viscous_friction: d.viscous_friction.to_f64(),
            coulomb_friction: d.coulomb_friction.to_f64(),
            friction_smoothing: d.friction_smoothing.to_f64(),
        }
    }

    /// The drive's friction torque at joint speed `w` ([`Drive::friction`]).
    pub fn friction(&self, w: f64) -> f64 {
        let vs = self.friction_smoothing;
        self.viscous_friction * w + self.coulomb_friction * w / (w * w + vs * vs).sqrt()
    }

    /// The motor torque for commanded joint torque `tau` at joint speed `w`, as a driver that
    /// knows its gear converts it: `tau / (N eta)` where the joint takes power, `eta_b tau /
    /// N` where it brakes a load through a back-drivable gear (so that the joint gets `tau`
    /// either way); behind a self-locking gear, `tau / (N eta)` throughout. Within the
    /// torque the motor has at its speed: its peak torque, falling linearly to zero at its
    /// top speed where it drives with the motion.
    pub fn motor_torque(&self, tau: f64, w: f64) -> f64 {
        self.motor_torque_wanted(tau, w)
            .clamp(-self.available(tau, w), self.available(tau, w))
    }

    /// [`JointDrive::motor_torque`] before the motor's limits.
    pub fn motor_torque_wanted(&self, tau: f64, w: f64) -> f64 {
        if tau * w < 0.0 && self.backdrive_efficiency > 0.0 {
            self.backdrive_efficiency * tau / self.ratio
        } else {
            tau / (self.ratio * self.efficiency)
        }
    }

    /// The motor torque available for commanded joint torque `tau` at joint speed `w`.
    fn available(&self, tau: f64, w: f64) -> f64 {
        let speed = (self.ratio * w).abs();
        let available = if tau * w > 0.0 {
            self.peak_torque * (1.0 - speed / self.max_speed).max(0.0)
        } else {
            self.peak_torque
        };
        if available.is_nan() {
            f64::INFINITY
        } else {
            available
        }
    }

    /// Whether the gear cannot be driven from the load's side.
    pub fn self_locking(&self) -> bool {
        self.backdrive_efficiency == 0.0
    }
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting; `None` if `a` is singular
/// (or not finite).
#[allow(clippy::needless_range_loop)]
fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    for c in 0..N {
        let p = (c..N).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if !(a[p][c].abs() > 0.0 && a[p][c].is_finite()) {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..N {
            let f = a[r][c] / a[c][c];
            for k in c..N {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; N];
    for r in (0..N).rev() {
        let s: f64 = (r + 1..N).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The motor torques and commands of a [`DrivenPlant`] at the last control sample.
#[derive(Clone, Copy, Debug, PartialEq)]
struct DriveState<const N: usize> {
    /// The joint torque commanded (held over the period).
    commanded: [f64; N],
    /// The motor torque.
    motor: [f64; N],
    /// The joints whose self-locking gear takes the load's power at the sample.
    held: [bool; N],
}

/// The links of a generated model driven through drive trains, in the loop: the controller
/// commands joint torques, each motor gives [`JointDrive::motor_torque`] of it (saturated
/// in torque and speed, held over the control period), and a rigid gear of ratio `N` ties
/// the motor's rotor (`J`, motor side) to the joint: `theta_m = N q`. With `tau_in` the
/// torque into the gear and `tau_out` the torque it gives the link,
///
/// - motor: `J N qdd = tau_m - tau_in`; links: `M qdd + b = tau_out + tau_ext - friction`;
/// - where the motor drives the gear (`tau_in qd >= 0`): `tau_out = eta N tau_in`, so
///   `(M + eta N^2 J) qdd = eta N tau_m - b + ...` on the joint's row;
/// - where the load drives it back (`tau_out qd < 0`): `tau_in = eta_b tau_out / N`, so
///   `eta_b (M qdd + b - ...) + N^2 J qdd = N tau_m` on the joint's row. For a self-locking
///   gear (`eta_b = 0`) that is `N J qdd = tau_m`: the load's power cannot reach the motor,
///   the worm's friction takes it, and the joint moves as the motor's own rotor does: only
///   the motor can stop or turn it, the external torque cannot.
///
/// Each joint's mode is chosen at every evaluation: the gear drives where that is
/// consistent (`tau_in qd >= 0`, or `tau_in qdd >= 0` at rest), else the load does; a
/// self-locking joint at rest for which neither is consistent (the load pushes harder than
/// the motor drives) is held, `qdd = 0`. The rows are no longer symmetric, so the solve is
/// Gaussian elimination.
#[derive(Debug)]
pub struct DrivenPlant<D, const N: usize> {
    /// The links' dynamics.
    pub model: D,
    /// One drive train per joint.
    pub drives: [JointDrive; N],
    state: std::cell::Cell<DriveState<N>>,
}

impl<D, const N: usize> DrivenPlant<D, N> {
    /// The links `model` behind `drives`.
    pub fn new(model: D, drives: [JointDrive; N]) -> Self {
        DrivenPlant {
            model,
            drives,
            state: std::cell::Cell::new(DriveState {
                commanded: [0.0; N],
                motor: [0.0; N],
                held: [false; N],
            }),
        }
    }
}

impl<D: fcm_runtime::Dynamics<N>, const N: usize> DrivenPlant<D, N> {
    /// Accelerations under motor torques `motor` and external torques `external`, and the
    /// joints whose load drives their gear back.
    fn accelerations(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        external: &[f64; N],
        motor: &[f64; N],
    ) -> Option<([f64; N], [bool; N])> {
        let (m, bias) = self.model.mass_matrix_and_bias(q, qd);
        // the load side of each row: M qdd + b - tau_ext + friction
        let load: [f64; N] =
            core::array::from_fn(|j| bias[j] - external[j] + self.drives[j].friction(qd[j]));
        let mut backward = [false; N];
        // a self-locking joint at rest that neither mode can move (the load pushes harder
        // than the motor drives it): held, `qdd = 0`
        let mut stuck = [false; N];
        let mut last = None;
        for _ in 0..=3 * N {
            let mut a = [[0.0; N]; N];
            let mut r = [0.0; N];
            for j in 0..N {
                let d = &self.drives[j];
                let (n, jr) = (d.ratio, d.armature / (d.ratio * d.ratio));
                if stuck[j] {
                    a[j][j] = 1.0;
                } else if backward[j] {
                    let eb = d.backdrive_efficiency;
                    for k in 0..N {
                        a[j][k] = eb * m[j][k];
                    }
                    a[j][j] += n * n * jr;
                    r[j] = n * motor[j] - eb * load[j];
                } else {
                    let e = d.efficiency;
                    a[j] = m[j];
                    a[j][j] += e * n * n * jr;
                    r[j] = e * n * motor[j] - load[j];
                }
            }
            let qdd = solve(a, r)?;
            let held: [bool; N] = core::array::from_fn(|j| backward[j] || stuck[j]);
            last = Some((qdd, held));
            // switch the first joint whose mode is inconsistent with its solution
            let wrong = (0..N).filter(|&j| !stuck[j]).find(|&j| {
                let d = &self.drives[j];
                let (n, jr) = (d.ratio, d.armature / (d.ratio * d.ratio));
                // the direction of motion: the speed, or at rest the acceleration
                let dir = if qd[j] != 0.0 { qd[j] } else { qdd[j] };
                if backward[j] {
                    // the load drives: the gear's output must take power from the link
                    let out: f64 = (0..N).map(|k| m[j][k] * qdd[k]).sum::<f64>() + load[j];
                    out * dir > 0.0
                } else {
                    // the gear drives: the torque into it must go the way of the motion
                    let tau_in = motor[j] - jr * n * qdd[j];
                    tau_in * dir < 0.0
                }
            });
            match wrong {
                // back from backward to forward: neither is consistent
                Some(j) if backward[j] && self.drives[j].self_locking() => {
                    backward[j] = false;
                    stuck[j] = true;
                }
                Some(j) => backward[j] = !backward[j],
                None => return Some((qdd, held)),
            }
        }
        // no consistent set of modes within the rounds (a joint exactly at the switch): the
        // last solution
        last
    }
}

impl<D: fcm_runtime::Dynamics<N>, const N: usize> crate::simulate::Plant<N> for DrivenPlant<D, N> {
    fn acceleration(&self, q: &[f64; N], qd: &[f64; N], tau: &[f64; N]) -> Option<[f64; N]> {
        // `tau` taken as the held command plus the external torque
        let s = self.state.get();
        let external: [f64; N] = core::array::from_fn(|j| tau[j] - s.commanded[j]);
        self.driven_acceleration(q, qd, &s.commanded, &external)
    }

    fn driven_acceleration(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        tau: &[f64; N],
        tau_ext: &[f64; N],
    ) -> Option<[f64; N]> {
        let s = self.state.get();
        // the command held since the sample has the motor torques set there; a controller
        // evaluated continuously commands anew at every evaluation
        let motor = if *tau == s.commanded {
            s.motor
        } else {
            core::array::from_fn(|j| self.drives[j].motor_torque(tau[j], qd[j]))
        };
        self.accelerations(q, qd, tau_ext, &motor)
            .map(|(qdd, _)| qdd)
    }

    fn sample(&self, x: &mut [[f64; N]; 2], tau: &[f64; N], tau_ext: &[f64; N]) {
        let motor: [f64; N] =
            core::array::from_fn(|j| self.drives[j].motor_torque(tau[j], x[1][j]));
        let backward = self
            .accelerations(&x[0], &x[1], tau_ext, &motor)
            .map_or([false; N], |(_, b)| b);
        let held = core::array::from_fn(|j| backward[j] && self.drives[j].self_locking());
        self.state.set(DriveState {
            commanded: *tau,
            motor,
            held,
        });
    }

    fn actuator(&self) -> Option<([f64; N], [bool; N])> {
        let s = self.state.get();
        Some((s.motor, s.held))
    }
}
