//! The simulator: integrators against analytic solutions (with measured orders), the closed
//! loop against linear plants with known responses, external forces and the paper's two jet
//! readings against its appendix, SMC's boundary layer, PD vs SMC under the jet, and
//! bit-for-bit repeatability.
//!
//! The paper's experiments are read from the frozen `tests/scenarios/paper.toml`, not
//! from the user's `models/scenarios.toml` (which only has to load).

use std::path::Path;

use fcm_paper::jet::{paper, physical, reaction_force};
use fcm_runtime::model::{self, DOF};
use fcm_sim::force::{Direction, ExternalForce, ForceSet, Point, Ramp};
use fcm_sim::integrate::{dopri5, dopri5_step, rk4, Dopri5Options, Dopri5Stats};
use fcm_sim::scenario::{load_scenarios, ControllerKind, RawExperiment, Scenario};
use fcm_sim::simulate::{
    simulate, Command, Controller, Disturbance, Integrator, Plant, Sampling, Setpoint, Settings,
};
use fcm_sim::trace::Trace;

fn scenarios_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenarios/paper.toml")
}

/// The paper's scenarios (the frozen copy) with `duration` (and other overrides).
fn shipped(over: RawExperiment) -> Vec<Scenario> {
    load_scenarios(&scenarios_path(), &over).expect("tests/scenarios/paper.toml loads")
}

/// The paper's jet under one of its readings, as a disturbance.
fn jet(name: &str, force: ExternalForce) -> ForceSet {
    ForceSet {
        name: name.into(),
        forces: vec![force],
    }
}

fn with_duration(d: &str) -> RawExperiment {
    RawExperiment {
        duration: Some(d.into()),
        ..RawExperiment::default()
    }
}

fn find<'a>(s: &'a [Scenario], name: &str) -> &'a Scenario {
    s.iter().find(|s| s.name == name).expect(name)
}

/// Deterministic test states from fcm's one seeded generator.
struct States(fcm_model::SplitMix64);
impl States {
    fn new(seed: u64) -> States {
        States(fcm_model::SplitMix64::new(seed))
    }
    fn angle(&mut self) -> f64 {
        self.0.uniform(-std::f64::consts::PI, std::f64::consts::PI)
    }
}

// ---- integrators ------------------------------------------------------------------------

fn decay(_t: f64, x: &[f64; 1]) -> [f64; 1] {
    [-x[0]]
}

fn oscillator(_t: f64, x: &[f64; 2]) -> [f64; 2] {
    [x[1], -x[0]]
}

#[test]
fn rk4_matches_the_runtime_step_and_is_fourth_order() {
    // the same arithmetic as fcm_runtime's array RK4
    let a = rk4(&mut oscillator, 0.0, [1.0, 0.0], 0.1, 1);
    let b = fcm_runtime::integrate::rk4_step(&mut oscillator, 0.0, &[1.0, 0.0], 0.1);
    assert_eq!(a, b);
    let err = |n: u32| {
        let x = rk4(&mut decay, 0.0, [1.0], 1.0, n);
        (x[0] - (-1.0_f64).exp()).abs()
    };
    let order = (err(20) / err(40)).log2();
    assert!((order - 4.0).abs() < 0.1, "RK4 order {order}");
    let err = |n: u32| {
        let x = rk4(&mut oscillator, 0.0, [1.0, 0.0], 2.0, n);
        (x[0] - 2.0_f64.cos()).hypot(x[1] + 2.0_f64.sin())
    };
    let order = (err(16) / err(32)).log2();
    assert!((order - 4.0).abs() < 0.15, "RK4 order {order}");
}

#[test]
fn dormand_prince_is_fifth_order_on_fixed_steps() {
    let run = |n: u32| {
        let h = 2.0 / f64::from(n);
        let mut x = [1.0, 0.0];
        for i in 0..n {
            let t = f64::from(i) * h;
            let k1 = oscillator(t, &x);
            x = dopri5_step(&mut oscillator, t, &x, &k1, h).x;
        }
        (x[0] - 2.0_f64.cos()).hypot(x[1] + 2.0_f64.sin())
    };
    let order = (run(10) / run(20)).log2();
    assert!((order - 5.0).abs() < 0.3, "DP5 order {order}");
    let order = (run(20) / run(40)).log2();
    assert!((order - 5.0).abs() < 0.3, "DP5 order {order}");
    // the embedded estimate is of fourth order: it shrinks ~32x per halving... of h^5 local
    let est = |h: f64| {
        let x = [1.0, 0.0];
        let k1 = oscillator(0.0, &x);
        let e = dopri5_step(&mut oscillator, 0.0, &x, &k1, h).error;
        e[0].hypot(e[1])
    };
    let local = (est(0.2) / est(0.1)).log2();
    assert!((local - 5.0).abs() < 0.3, "local error order {local}");
}

#[test]
fn adaptive_dormand_prince_reaches_the_requested_tolerance() {
    let mut previous = f64::INFINITY;
    for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let o = Dopri5Options {
            rtol: tol,
            atol: tol,
            ..Dopri5Options::default()
        };
        let mut stats = Dopri5Stats::default();
        let mut h = 0.0;
        let t1 = 10.0;
        let x = dopri5(&mut oscillator, 0.0, [1.0, 0.0], t1, &o, &mut h, &mut stats).unwrap();
        let err = (x[0] - t1.cos()).hypot(x[1] + t1.sin());
        // global error of the order of the tolerance (a few periods of accumulation)
        assert!(err < 50.0 * tol, "tol {tol}: error {err}");
        assert!(err < previous, "tightening the tolerance reduces the error");
        previous = err;
        assert!(stats.accepted > 0);
        assert_eq!(stats.evaluations, 1 + 6 * (stats.accepted + stats.rejected));
        // exponential decay, relative tolerance
        let mut h = 0.0;
        let x = dopri5(&mut decay, 0.0, [1.0], 5.0, &o, &mut h, &mut stats).unwrap();
        assert!((x[0] / (-5.0_f64).exp() - 1.0).abs() < 50.0 * tol);
    }
    // a rough first step is rejected and retried
    let mut stats = Dopri5Stats::default();
    let mut h = 1.0;
    let o = Dopri5Options {
        rtol: 1e-10,
        atol: 1e-10,
        ..Dopri5Options::default()
    };
    dopri5(
        &mut oscillator,
        0.0,
        [1.0, 0.0],
        1.0,
        &o,
        &mut h,
        &mut stats,
    )
    .unwrap();
    assert!(stats.rejected >= 1, "{stats:?}");
}

// ---- linear plants with closed-form responses -------------------------------------------

/// `m x'' = u`.
struct DoubleIntegrator {
    m: f64,
}
impl Plant<1> for DoubleIntegrator {
    fn acceleration(&self, _q: &[f64; 1], _qd: &[f64; 1], tau: &[f64; 1]) -> Option<[f64; 1]> {
        Some([tau[0] / self.m])
    }
}

struct LinearPd {
    kp: f64,
    kd: f64,
}
impl Controller<1> for LinearPd {
    fn command(&self, q: &[f64; 1], qd: &[f64; 1], des: &Setpoint<1>, _: &[f64; 1]) -> Command<1> {
        Command {
            tau: [self.kp * (des.q[0] - q[0]) + self.kd * (des.qd[0] - qd[0])],
            s: None,
        }
    }
}

struct Constant(f64);
impl Disturbance<1> for Constant {
    fn torque(&self, _t: f64, _q: &[f64; 1]) -> [f64; 1] {
        [self.0]
    }
}

fn rest(_t: f64) -> Setpoint<1> {
    Setpoint {
        q: [0.0],
        qd: [0.0],
        qdd: [0.0],
    }
}

fn settings1(duration: f64, sampling: Sampling, integrator: Integrator) -> Settings<1> {
    Settings {
        duration,
        sampling,
        integrator,
        torque_limit: None,
        joint_limits: None,
        initial_state: None,
        record_every: 1,
        keep_at_most: 0,
    }
}

/// Step response of `m x'' + kd x' + kp x = d` from rest (underdamped).
fn step_response(m: f64, kp: f64, kd: f64, d: f64, t: f64) -> (f64, f64) {
    let wn = (kp / m).sqrt();
    let zeta = kd / (2.0 * (kp * m).sqrt());
    assert!(zeta < 1.0);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let sigma = zeta * wn;
    let e = (-sigma * t).exp();
    let x = d / kp * (1.0 - e * ((wd * t).cos() + sigma / wd * (wd * t).sin()));
    let v = d / kp * e * (wn * wn / wd) * (wd * t).sin();
    (x, v)
}

#[test]
fn continuous_pd_on_a_double_integrator_matches_its_step_response() {
    let (m, kp, kd, d) = (2.0, 400.0, 8.0, 5.0);
    let plant = DoubleIntegrator { m };
    let pd = LinearPd { kp, kd };
    for integrator in [
        Integrator::Rk4 { substeps: 1 },
        Integrator::Dopri5(Dopri5Options {
            rtol: 1e-11,
            atol: 1e-13,
            ..Dopri5Options::default()
        }),
    ] {
        let run = simulate(
            &plant,
            &pd,
            &Constant(d),
            rest,
            &settings1(2.0, Sampling::Continuous(1000.0), integrator),
            |_| {},
        )
        .unwrap();
        assert_eq!(run.t.len(), 2001);
        let mut worst = 0.0_f64;
        for (k, t) in run.t.iter().enumerate() {
            let (x, v) = step_response(m, kp, kd, d, *t);
            worst = worst
                .max((run.q[k][0] - x).abs())
                .max((run.qd[k][0] - v).abs() / 20.0);
        }
        // amplitude d/kp = 1.25e-2
        assert!(
            worst < 1e-9,
            "{}: worst deviation {worst}",
            integrator.name()
        );
    }
}

#[test]
fn zero_order_hold_pd_matches_the_exact_discretisation() {
    // With the torque held, the double integrator is exactly x+ = x + T v + T^2/2m u,
    // v+ = v + T/m u; RK4 is exact on it (the solution is quadratic in t).
    let (m, kp, kd, d, rate) = (0.1, 90000.0, 600.0, 3.0, 10_000.0);
    let run = simulate(
        &DoubleIntegrator { m },
        &LinearPd { kp, kd },
        &Constant(d),
        rest,
        &settings1(
            0.5,
            Sampling::ZeroOrderHold(rate),
            Integrator::Rk4 { substeps: 1 },
        ),
        |_| {},
    )
    .unwrap();
    let h = 1.0 / rate;
    let (mut x, mut v) = (0.0_f64, 0.0_f64);
    for k in 0..run.t.len() {
        assert!(
            (run.q[k][0] - x).abs() < 1e-12 * (1.0 + x.abs() * 1e3),
            "k {k}"
        );
        assert!((run.qd[k][0] - v).abs() < 1e-9, "k {k}");
        let u = -kp * x - kd * v + d;
        assert_eq!(run.tau[k][0], -kp * run.q[k][0] - kd * run.qd[k][0]);
        (x, v) = (x + h * v + h * h / (2.0 * m) * u, v + h / m * u);
    }
    // and it settles at d / kp
    let last = run.q.last().unwrap()[0];
    assert!((last - d / kp).abs() < 1e-9 * d / kp * 1e3);
}

// ---- the jet ----------------------------------------------------------------------------

#[test]
fn the_physical_jet_exerts_no_joint_torque_on_the_cannon() {
    let jet = jet("physical", physical(reaction_force()));
    let mut rng = States::new(7);
    for _ in 0..1000 {
        let q = [rng.angle(), rng.angle()];
        let tau = jet.torque(0.0, &q);
        for t in tau {
            assert!(t.abs() < 1e-12 * reaction_force(), "{q:?}: {tau:?}");
        }
    }
    // ... so PD with the physical jet tracks exactly as without it
    let s = shipped(RawExperiment {
        duration: Some("0.5 s".into()),
        disturbance: Some("physical".into()),
        ..RawExperiment::default()
    });
    let with = find(&s, "pd_jet").run(|_| {}).unwrap();
    let without = find(&shipped(with_duration("0.5 s")), "pd")
        .run(|_| {})
        .unwrap();
    for j in 0..DOF {
        assert!(with.peak_abs_external_torque(j) < 1e-9);
        assert!((with.max_abs_error(j) - without.max_abs_error(j)).abs() < 1e-12);
    }
}

/// The appendix's force terms: `tau1` contains `+ F s1 (a1 + l c2)`, `tau2` contains
/// `+ F c1 s2 l`, with `l = a2 + x_c2` the distance of link 2's centre of mass from joint 2
/// (the paper writes `a1 - L2/2 c2 + a2 c2` and `-1/2 F c1 s2 (L2 - 2 a2)`, `x_c2 = -L2/2`).
/// These are the torques the actuators supply against the force, i.e. `-tau_ext`.
fn appendix_force_terms(f: f64, (a1, a2, xc2): (f64, f64, f64), q: &[f64; 2]) -> [f64; 2] {
    let (s1, c1, s2, c2) = (q[0].sin(), q[0].cos(), q[1].sin(), q[1].cos());
    let l = a2 + xc2;
    [f * s1 * (a1 + l * c2), f * c1 * s2 * l]
}

#[test]
fn the_paper_jet_reproduces_the_appendix_force_terms() {
    // The paper's numbers, a1 = 0.1 m, a2 = L2 = 0.27556 m, in the frozen paper model's code.
    let f = reaction_force();
    assert!((f - 754.3).abs() < 0.05, "{f}");
    let mut rng = States::new(13);
    for _ in 0..1000 {
        let q = [rng.angle(), rng.angle()];
        let tau = fcm_test_models::fcm_paper::com_force_torque(&q, &[[0.0; 3], [f, 0.0, 0.0]]);
        let appendix = appendix_force_terms(f, (0.1, 0.27556, -0.27556 / 2.0), &q);
        for j in 0..DOF {
            assert!(
                (tau[j] + appendix[j]).abs() < 1e-10 * f,
                "{q:?}: {tau:?}, {appendix:?}"
            );
        }
    }
    // The simulator's paper jet on the compiled-in model (the user's, with its lengths: the
    // appendix's terms hold for any masses and lengths of the cannon's geometry).
    let model = fcm_model::load_model(&fcm_test_models::user_model()).unwrap();
    let lengths = (
        model.chain.joints[0].a.to_f64(),
        model.chain.joints[1].a.to_f64(),
        model.chain.links[1].com[0].to_f64(),
    );
    let jet = jet("paper", paper(f));
    let mut rng = States::new(11);
    for _ in 0..1000 {
        let q = [rng.angle(), rng.angle()];
        let appendix = appendix_force_terms(f, lengths, &q);
        let tau = jet.torque(0.0, &q);
        for j in 0..DOF {
            assert!(
                (tau[j] + appendix[j]).abs() < 1e-10 * f,
                "{q:?}: tau_ext {tau:?}, appendix {appendix:?}"
            );
        }
    }
    // the ramp scales it and reaches full force
    let ramped = ExternalForce {
        ramp: Ramp::Smoothstep { time: 0.5 },
        ..paper(f)
    };
    assert_eq!(ramped.magnitude_at(0.0), 0.0);
    assert_eq!(ramped.magnitude_at(0.25), 0.5 * f);
    assert_eq!(ramped.magnitude_at(0.5), f);
    let q = [0.3, 0.2];
    assert_eq!(ramped.torque(1.0, &q), jet.torque(0.0, &q));
}

/// External forces in general: a force's torque is `J_p^T f` of its point, a set sums its
/// forces, and a force along the tool axis turns with the robot.
#[test]
fn external_forces_map_to_joint_torques() {
    let q = [0.4, -0.7];
    let at_tool = ExternalForce {
        point: Point::Tool,
        direction: Direction::Fixed([0.0, 0.6, 0.8]),
        magnitude: 10.0,
        ramp: Ramp::None,
    };
    assert_eq!(
        at_tool.torque(0.0, &q),
        model::tool_force_torque(&q, &[0.0, 6.0, 8.0])
    );
    let at_com1 = ExternalForce {
        point: Point::CentreOfMass(0),
        direction: Direction::Fixed([0.0, 0.0, -1.0]),
        magnitude: 5.0,
        ramp: Ramp::Linear { time: 2.0 },
    };
    assert_eq!(
        at_com1.torque(1.0, &q),
        model::com_force_torque(&q, &[[0.0, 0.0, -2.5], [0.0, 0.0, 0.0]])
    );
    let along = ExternalForce {
        point: Point::Tool,
        direction: Direction::ToolAxis(1.0),
        magnitude: 3.0,
        ramp: Ramp::None,
    };
    let a = model::tool_axis(&q);
    assert_eq!(
        along.torque(0.0, &q),
        model::tool_force_torque(&q, &[3.0 * a[0], 3.0 * a[1], 3.0 * a[2]])
    );
    let set = ForceSet {
        name: "two".into(),
        forces: vec![at_tool, at_com1],
    };
    let (t1, t2) = (at_tool.torque(1.0, &q), at_com1.torque(1.0, &q));
    assert_eq!(set.torque(1.0, &q), [t1[0] + t2[0], t1[1] + t2[1]]);
    assert_eq!(ForceSet::none().torque(1.0, &q), [0.0; DOF]);
}

// ---- the cannon -------------------------------------------------------------------------

#[test]
fn the_shipped_scenarios_are_the_paper_experiments() {
    let s = shipped(RawExperiment::default());
    let none = ForceSet::none();
    let paper_jet = jet("paper", paper(reaction_force()));
    for (name, c, d) in [
        ("pd", ControllerKind::Pd, &none),
        ("pd_jet", ControllerKind::Pd, &paper_jet),
        ("smc", ControllerKind::Smc, &none),
        ("smc_jet", ControllerKind::Smc, &paper_jet),
    ] {
        let e = find(&s, name);
        assert_eq!((e.controller, &e.disturbance), (c, d), "{name}");
        assert_eq!(e.settings.duration, 10.0);
        assert_eq!(e.settings.sampling, Sampling::ZeroOrderHold(10_000.0));
        assert!(e.settings.torque_limit.is_none() && e.settings.joint_limits.is_none());
        let sp = fcm_sim::scenario::setpoint(&e.trajectory, 0.3);
        let pi = std::f64::consts::PI;
        assert!((sp.q[0] - 0.1 * (pi * 0.3).sin()).abs() < 1e-15);
        assert!((sp.q[1] - 0.1 * (pi * 0.3).cos()).abs() < 1e-15);
    }
    let g = find(&s, "pd").pd.unwrap();
    assert_eq!((g.kp, g.kd), ([90000.0; 2], [600.0; 2]));
    let g = find(&s, "smc").smc.unwrap();
    assert_eq!(
        (g.lambda, g.k, g.phi),
        ([800.0; 2], [500.0, 400.0], [1.0; 2])
    );
    // The file's `physical` reading is fcm_paper's too, and a ramp applies to its forces.
    let s = shipped(RawExperiment {
        disturbance: Some("physical".into()),
        jet_ramp: Some("linear".into()),
        ..RawExperiment::default()
    });
    let ramped = ExternalForce {
        ramp: Ramp::Linear { time: 0.5 },
        ..physical(reaction_force())
    };
    assert_eq!(find(&s, "pd").disturbance, jet("physical", ramped));
}

/// The user's scenario file loads (whatever its numbers: the tests of the paper's numbers
/// read the frozen copy).
#[test]
fn the_users_scenarios_load() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/scenarios.toml");
    let s = load_scenarios(&path, &with_duration("0.01 s")).unwrap_or_else(|e| panic!("{e}"));
    assert!(!s.is_empty());
}

#[test]
fn scenario_errors_name_the_file_and_the_field() {
    let dir = std::env::temp_dir().join(format!("fcm-sim-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("models/fcm.toml"),
        dir.join("fcm.toml"),
    )
    .unwrap();
    let check = |text: &str, wants: &[&str]| {
        let path = dir.join("s.toml");
        let gains = "\n[gains.pd]\nkp = [1, 1]\nkd = [1, 1]\n";
        std::fs::write(&path, format!("{text}{gains}")).unwrap();
        let e = load_scenarios(&path, &RawExperiment::default())
            .unwrap_err()
            .to_string();
        for w in wants {
            assert!(e.contains(w), "{e:?} lacks {w:?}");
        }
    };
    check(
        "[[experiment]]\nname = \"a\"\ncontroler = \"pd\"\n",
        &["s.toml", "controler"],
    );
    check(
        "[[experiment]]\nname = \"a\"\nduration = \"10 m\"\n",
        &["s.toml:3:12", "experiment[0].duration", "not a time"],
    );
    check(
        "[[experiment]]\nname = \"a\"\ncontrol_rate = \"10 kW\"\n",
        &["s.toml", "control_rate", "kHz"],
    );
    check(
        "[[experiment]]\nname = \"a\"\ndisturbance = \"wind\"\n",
        &[
            "s.toml:3:15",
            "experiment[0].disturbance",
            "wind",
            "[[disturbance.<name>]]",
        ],
    );
    check(
        "[[experiment]]\nname = \"a\"\nmodel = \"nope.toml\"\n",
        &["model", "nope.toml"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn max_err(t: &Trace) -> [f64; DOF] {
    core::array::from_fn(|j| t.max_abs_error(j))
}

#[test]
fn smc_beats_pd_under_the_jet() {
    let s = shipped(with_duration("2 s"));
    let pd = find(&s, "pd_jet").run(|_| {}).unwrap();
    let smc = find(&s, "smc_jet").run(|_| {}).unwrap();
    let robust = find(&s, "smc_robust_jet").run(|_| {}).unwrap();
    let (pd, smc, robust) = (max_err(&pd), max_err(&smc), max_err(&robust));
    for j in 0..DOF {
        // the paper's SMC knows the jet: far better; the robust one rejects it by switching
        assert!(
            smc[j] < 0.1 * pd[j],
            "joint {j}: SMC {} vs PD {}",
            smc[j],
            pd[j]
        );
        assert!(
            robust[j] < 0.5 * pd[j],
            "joint {j}: robust SMC {} vs PD {}",
            robust[j],
            pd[j]
        );
        assert!(pd[j] > 0.0);
    }
}

#[test]
fn smc_reaches_the_boundary_layer_and_stays_in_it() {
    // Robust SMC (no jet knowledge, 80 % nominal model) under the paper's jet, started off
    // the trajectory so that s(0) = lambda e(0) is far outside |s| <= phi.
    let s = shipped(with_duration("1 s"));
    let mut e = find(&s, "smc_robust_jet").clone();
    let start = fcm_sim::scenario::setpoint(&e.trajectory, 0.0);
    e.settings.initial_state = Some([[start.q[0] + 0.05, start.q[1] - 0.05], start.qd]);
    let phi = e.smc.unwrap().phi;
    let trace = e.run(|_| {}).unwrap();
    assert_eq!(trace.s.len(), trace.len());
    for (j, &phi) in phi.iter().enumerate() {
        assert!(trace.s[0][j].abs() > 10.0 * phi, "starts outside");
        let reach = (0..trace.len())
            .find(|&k| trace.s[k][j].abs() <= phi)
            .expect("s reaches the boundary layer");
        assert!(
            trace.t[reach] < 0.2,
            "joint {j} reaches at {}",
            trace.t[reach]
        );
        let after = trace.max_abs_s_after(j, trace.t[reach]);
        eprintln!(
            "joint {j}: reaches |s| <= phi at {} s, then max |s| = {after}",
            trace.t[reach]
        );
        assert!(after <= phi, "joint {j}: |s| = {after} after reaching");
    }
}

#[test]
fn ten_kilohertz_resolves_the_closed_loop() {
    // The zero-order hold at 10 kHz agrees with 20 kHz and with the continuous controller.
    let run = |name: &str, rate: &str, control: Option<&str>| {
        let s = shipped(RawExperiment {
            duration: Some("1 s".into()),
            control_rate: Some(rate.into()),
            control: control.map(Into::into),
            ..RawExperiment::default()
        });
        max_err(&find(&s, name).run(|_| {}).unwrap())
    };
    for name in ["pd_jet", "pd", "smc_robust_jet"] {
        let base = run(name, "10 kHz", None);
        let fine = run(name, "20 kHz", None);
        let cont = run(name, "10 kHz", Some("continuous"));
        for j in 0..DOF {
            let rel = |x: f64| (x - cont[j]).abs() / cont[j];
            assert!(
                rel(base[j]) < 0.1,
                "{name} joint {j}: 10 kHz {} vs continuous {}",
                base[j],
                cont[j]
            );
            assert!(
                rel(fine[j]) <= rel(base[j]) + 1e-3,
                "{name} joint {j}: 20 kHz closer"
            );
        }
    }
}

#[test]
fn identical_inputs_give_bit_identical_traces() {
    let s = shipped(with_duration("0.5 s"));
    for name in ["pd_jet", "smc_jet"] {
        let a = find(&s, name).run(|_| {}).unwrap();
        let b = find(&s, name).run(|_| {}).unwrap();
        let bits = |t: &Trace| -> Vec<u64> {
            let mut v: Vec<u64> = t.t.iter().map(|x| x.to_bits()).collect();
            for m in [&t.q, &t.q_des, &t.qd, &t.tau, &t.tau_ext, &t.s] {
                v.extend(m.iter().flatten().map(|x| x.to_bits()));
            }
            v
        };
        assert_eq!(bits(&a), bits(&b), "{name}");
        assert_eq!(
            fcm_sim::csv::trace_csv(&a, 10),
            fcm_sim::csv::trace_csv(&b, 10)
        );
    }
    // and the adaptive integrator agrees with RK4 on the cannon
    let d = shipped(RawExperiment {
        duration: Some("0.5 s".into()),
        integrator: Some("dopri5".into()),
        ..RawExperiment::default()
    });
    let a = max_err(&find(&s, "pd_jet").run(|_| {}).unwrap());
    let b = max_err(&find(&d, "pd_jet").run(|_| {}).unwrap());
    for j in 0..DOF {
        assert!(
            (a[j] - b[j]).abs() < 1e-3 * a[j],
            "rk4 {a:?} vs dopri5 {b:?}"
        );
    }
    let _ = model::JOINT_NAMES;
}

/// Recording every 10th sample (what `fcm simulate` does at its 1 kHz output rate) keeps a
/// tenth of the rows and changes no figure: the metrics cover every sample, in order.
#[test]
fn decimated_recording_keeps_every_figure() {
    let mut s = find(&shipped(with_duration("1 s")), "smc_jet").clone();
    assert_eq!(
        s.settings.record_every, 10,
        "the paper's scenarios record at 1 kHz"
    );
    s.settings.record_every = 1;
    let full = s.run(|_| {}).unwrap();
    s.settings.record_every = 10;
    let part = s.run(|_| {}).unwrap();
    assert_eq!(full.len(), 10_001);
    assert_eq!(part.len(), 1_001);
    for (k, row) in part.q.iter().enumerate() {
        assert_eq!(row, &full.q[10 * k]);
        assert_eq!(part.tau[k], full.tau[10 * k]);
    }
    let stats = fcm_sim::summary::joint_stats;
    assert_eq!(stats(&part), stats(&full));
    // and the same as computed from the full rows, without the run's metrics
    let mut rows_only = full.clone();
    rows_only.metrics = None;
    assert_eq!(stats(&rows_only), stats(&full));
    for j in 0..DOF {
        assert_eq!(
            part.max_abs_error(j).to_bits(),
            rows_only.max_abs_error(j).to_bits()
        );
        assert_eq!(
            part.peak_abs_torque(j).to_bits(),
            rows_only.peak_abs_torque(j).to_bits()
        );
        let (a, b) = (part.rms_error(j), rows_only.rms_error(j));
        assert!((a - b).abs() <= 1e-15 * b, "rms {a} vs {b}");
    }
}

/// A long run keeps a bounded number of samples in memory (every other one dropped as often
/// as needed, on a regular grid), while every recorded sample reaches the sink in order: the
/// streamed CSV is byte for byte the CSV of the whole trace, and the metrics are unchanged.
#[test]
fn a_long_run_keeps_bounded_memory_and_streams_every_sample() {
    use std::ops::ControlFlow;
    for name in ["smc_jet", "pd_jet"] {
        let with_s = name.starts_with("smc");
        let mut s = find(&shipped(with_duration("2 s")), name).clone();
        s.settings.keep_at_most = 0;
        let mut streamed_full = String::new();
        let full = s
            .run_into(|_| {}, &mut |x| {
                fcm_sim::csv::push_sample(&mut streamed_full, x, with_s);
                ControlFlow::Continue(())
            })
            .unwrap();
        assert_eq!((full.len(), full.kept_every), (2_001, 1));
        let whole = fcm_sim::csv::trace_csv(&full, 1);
        let header = fcm_sim::csv::header(&full.joint_names, with_s);
        assert_eq!(format!("{header}{streamed_full}"), whole, "{name}");
        // (asked, held at most): odd limits are taken as the even one below, and at least 2
        for (asked, bound) in [
            (1, 2),
            (2, 2),
            (3, 2),
            (63, 62),
            (64, 64),
            (2_000, 2_000),
            (2_001, 2_000),
            (2_002, 2_002),
        ] {
            s.settings.keep_at_most = asked;
            let mut streamed = header.clone();
            let kept = s
                .run_into(|_| {}, &mut |x| {
                    fcm_sim::csv::push_sample(&mut streamed, x, with_s);
                    ControlFlow::Continue(())
                })
                .unwrap();
            assert_eq!(
                streamed, whole,
                "{name}, {asked}: the sink sees every sample"
            );
            // the smallest power of 2 whose grid over the 2,001 samples fits in the bound
            let every = (0..)
                .map(|p| 1u64 << p)
                .find(|e| 2_000 / e < bound as u64)
                .unwrap();
            assert_eq!(kept.kept_every, every, "{name}, {asked}");
            assert_eq!(kept.len() as u64, 2_000 / every + 1, "{name}, {asked}");
            assert!(kept.len() <= bound);
            for k in 0..kept.len() {
                let at = every as usize * k;
                assert_eq!(kept.t[k].to_bits(), full.t[at].to_bits());
                assert_eq!(kept.q[k], full.q[at]);
                assert_eq!(kept.tau[k], full.tau[at]);
                assert_eq!(kept.tau_ext[k], full.tau_ext[at]);
                if with_s {
                    assert_eq!(kept.s[k], full.s[at]);
                }
            }
            assert_eq!(
                kept.metrics, full.metrics,
                "{name}: metrics over every sample"
            );
            if every > 1 {
                let md = fcm_sim::summary::summary_markdown(std::slice::from_ref(&kept));
                let line = format!(
                    "- `{name}`: every {} ({} kept,",
                    fcm_sim::summary::ordinal(every),
                    kept.len()
                );
                assert!(md.contains(&line), "{md}");
            }
        }
        assert!(!fcm_sim::summary::summary_markdown(&[full]).contains("## Long runs"));
    }
    assert_eq!(
        [1, 2, 3, 4, 11, 12, 13, 21, 22, 23, 32, 101, 111].map(fcm_sim::summary::ordinal),
        [
            "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "23rd", "32nd",
            "101st", "111th"
        ]
    );
    // a sink that breaks stops the run there
    let s = find(&shipped(with_duration("2 s")), "pd").clone();
    let mut seen = 0;
    let stopped = s.run_into(|_| {}, &mut |_| {
        seen += 1;
        if seen == 5 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    assert_eq!(
        stopped.unwrap_err(),
        fcm_sim::simulate::SimError::Stopped(0.004)
    );
}

/// The loop evaluates the disturbance once where the sample and the solver's first stage
/// meet (same `t`, same `q`), and again at that stage when the plant's `sample` moved the
/// state: RK4 then calls it 1 + 3 or 1 + 4 times a period.
#[test]
fn the_disturbance_at_the_sample_is_reused_only_where_the_state_did_not_move() {
    use std::cell::Cell;
    struct Counted<'a>(&'a Cell<u64>);
    impl Disturbance<1> for Counted<'_> {
        fn torque(&self, _t: f64, q: &[f64; 1]) -> [f64; 1] {
            self.0.set(self.0.get() + 1);
            [-0.5 * q[0]]
        }
    }
    struct Mass(bool);
    impl Plant<1> for Mass {
        fn acceleration(&self, _q: &[f64; 1], _qd: &[f64; 1], tau: &[f64; 1]) -> Option<[f64; 1]> {
            Some([tau[0]])
        }
        fn sample(&self, x: &mut [[f64; 1]; 2], _tau: &[f64; 1], _ext: &[f64; 1]) {
            if self.0 {
                x[0][0] += 1e-9;
            }
        }
    }
    struct Pd;
    impl Controller<1> for Pd {
        fn command(
            &self,
            q: &[f64; 1],
            qd: &[f64; 1],
            des: &Setpoint<1>,
            _e: &[f64; 1],
        ) -> Command<1> {
            Command {
                tau: [10.0 * (des.q[0] - q[0]) - 2.0 * qd[0]],
                s: None,
            }
        }
    }
    let settings = settings1(
        1.0,
        Sampling::ZeroOrderHold(100.0),
        Integrator::Rk4 { substeps: 1 },
    );
    let step = |t: f64| Setpoint {
        q: [if t > 0.0 { 1.0 } else { 0.0 }],
        qd: [0.0],
        qdd: [0.0],
    };
    for (moves, per_period) in [(false, 4), (true, 5)] {
        let calls = Cell::new(0);
        let run = simulate(&Mass(moves), &Pd, &Counted(&calls), step, &settings, |_| {}).unwrap();
        assert_eq!(run.t.len(), 101);
        // 100 periods, and the sample at t = 1 s
        assert_eq!(calls.get(), 100 * per_period + 1, "moves: {moves}");
    }
}

/// `fcm simulate`'s path: the CSVs stream into staged files that replace the old ones only
/// once every run and figure is done; a failing run leaves the folder as it was, and a
/// trace that kept a part of its samples cannot be written as if it were whole.
#[test]
fn streamed_outputs_replace_the_old_ones_only_when_all_succeed() {
    let dir = std::env::temp_dir().join(format!("fcm-streamed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut scenarios: Vec<Scenario> = shipped(with_duration("0.5 s"))
        .into_iter()
        .filter(|s| s.name == "pd" || s.name == "smc_jet")
        .collect();
    scenarios[1].settings.keep_at_most = 16;
    std::fs::write(dir.join("pd.csv"), "old").unwrap();
    let mut failing = scenarios.clone();
    failing[1].settings.sampling = Sampling::ZeroOrderHold(100.0); // unstable at 100 Hz
    failing[1].settings.duration = 5.0;
    let go = std::sync::atomic::AtomicBool::new(false);
    let err = fcm_sim::run_all_to(&failing, false, &dir, &go).unwrap_err();
    assert!(err.0.contains("smc_jet"), "{err}");
    let names = |dir: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(&dir), ["pd.csv"], "no staged file is left behind");
    assert_eq!(std::fs::read_to_string(dir.join("pd.csv")).unwrap(), "old");

    // a stop (Ctrl-C) stops every run and leaves the folder as it was too
    let stop = std::sync::atomic::AtomicBool::new(true);
    let err = fcm_sim::run_all_to(&scenarios, false, &dir, &stop).unwrap_err();
    assert!(err.0.contains("stopped at t = 0 s"), "{err}");
    assert_eq!(names(&dir), ["pd.csv"]);
    let runs = fcm_sim::run_all_to(&scenarios, false, &dir, &go).unwrap();
    assert_eq!(std::fs::read_to_string(dir.join("pd.csv")).unwrap(), "old");
    let traces: Vec<Trace> = runs.iter().map(|(t, _)| t.clone()).collect();
    assert!(traces[1].kept_every > 1 && traces[1].len() <= 16);
    let refused =
        fcm_sim::write_outputs_as(&scenarios, &traces, &dir, fcm_sim::plot::Formats::None)
            .unwrap_err();
    assert!(
        refused.contains("smc_jet") && refused.contains("streamed"),
        "{refused}"
    );
    let (summary, written) =
        fcm_sim::write_streamed_outputs(&scenarios, runs, &dir, fcm_sim::plot::Formats::None)
            .unwrap();
    assert!(summary.contains("## Long runs"));
    assert_eq!(names(&dir), ["pd.csv", "smc_jet.csv", "summary.md"]);
    assert_eq!(written.len(), 3);
    // each CSV is that of the whole run
    for s in &scenarios {
        let mut whole = s.clone();
        whole.settings.keep_at_most = 0;
        let trace = whole.run(|_| {}).unwrap();
        let csv = std::fs::read_to_string(dir.join(format!("{}.csv", s.name))).unwrap();
        assert_eq!(csv, fcm_sim::csv::trace_csv(&trace, 1), "{}", s.name);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The recording rate: the scenario file's `output_rate` (1 kHz in the paper's scenarios),
/// replaced by either command-line option, which also replace each other.
#[test]
fn output_settings_layer_as_documented() {
    let every = |over: RawExperiment| find(&shipped(over), "pd").settings.record_every;
    assert_eq!(every(RawExperiment::default()), 10);
    assert_eq!(
        every(RawExperiment {
            output_every: Some(5u64.into()),
            ..RawExperiment::default()
        }),
        5
    );
    assert_eq!(
        every(RawExperiment {
            output_rate: Some("100 Hz".into()),
            ..RawExperiment::default()
        }),
        100
    );
    // a layer that sets one output setting replaces the other below it
    let file = RawExperiment {
        output_every: Some(7u64.into()),
        ..RawExperiment::default()
    };
    let cli = RawExperiment {
        output_rate: Some("2 kHz".into()),
        ..RawExperiment::default()
    };
    let layered = file.overridden_by(&cli);
    assert!(layered.output_every.is_none());
    assert_eq!(layered.output_rate.unwrap().value, "2 kHz");
}

/// The simulator integrates the compiled-in model: a scenario naming a model file with
/// other dynamics (here a heavier nozzle) is refused, not silently simulated with the
/// compiled-in masses.
#[test]
fn a_model_file_with_other_dynamics_is_refused() {
    let dir = std::env::temp_dir().join(format!("fcm-heavy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let user = fcm_test_models::user_model();
    let text = std::fs::read_to_string(&user).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mass = lines
        .iter()
        .rposition(|l| l.trim_start().starts_with("mass = "))
        .expect("a mass line");
    lines[mass] = "mass = \"123 kg\"".to_string();
    std::fs::write(dir.join("heavy.toml"), lines.join("\n")).unwrap();
    std::fs::write(
        dir.join("s.toml"),
        "[[experiment]]\nname = \"a\"\nmodel = \"heavy.toml\"\n\n[gains.pd]\nkp = [1, 1]\nkd = [1, 1]\n",
    )
    .unwrap();
    let e = load_scenarios(&dir.join("s.toml"), &RawExperiment::default()).unwrap_err();
    let shown = e.to_string();
    assert!(shown.contains("describes other dynamics"), "{shown}");
    assert_eq!(
        (e.0.line, e.0.field.as_str()),
        (3, "experiment[0].model"),
        "{shown}"
    );
    // the same file unchanged is accepted
    std::fs::write(dir.join("heavy.toml"), &text).unwrap();
    assert!(load_scenarios(&dir.join("s.toml"), &RawExperiment::default()).is_ok());
    std::fs::remove_dir_all(&dir).ok();
}

// ---- studies: sweeps and Monte Carlo ------------------------------------------------------

/// `integral_0^inf e^2 dt` of `e'' + (kd/m) e' + (kp/m) e = 0` from `e(0) = e0`, `e'(0) = 0`:
/// `x0^T P x0` with `A^T P + P A = -diag(1, 0)`, i.e. `e0^2 (1 + 4 zeta^2) / (4 zeta wn)`.
fn integral_of_squared_error(m: f64, kp: f64, kd: f64, e0: f64) -> f64 {
    let wn = (kp / m).sqrt();
    let zeta = kd / (2.0 * (kp * m).sqrt());
    e0 * e0 * (1.0 + 4.0 * zeta * zeta) / (4.0 * zeta * wn)
}

#[test]
fn a_sweep_of_a_double_integrator_gives_its_closed_form_error() {
    use fcm_sim::simulate::NoDisturbance;
    use fcm_sim::study::{sweep_with, Axis, Key};
    #[derive(Clone)]
    struct Case {
        kp: f64,
        kd: f64,
    }
    let (m, e0, rate) = (2.0, 0.1, 1000.0);
    let axes = [
        Axis::parse("kp=100:400:3").unwrap(),
        Axis::parse("kd=4:16:2").unwrap(),
    ];
    let rows = sweep_with(
        &Case { kp: 0.0, kd: 0.0 },
        &axes,
        2,
        |c, axis, v| {
            match axis.key {
                Key::Kp(None) => c.kp = v,
                Key::Kd(None) => c.kd = v,
                other => return Err(format!("{other:?}")),
            }
            Ok(())
        },
        |c| {
            let mut s = settings1(
                20.0,
                Sampling::Continuous(rate),
                Integrator::Rk4 { substeps: 4 },
            );
            s.initial_state = Some([[-e0], [0.0]]);
            let run = simulate(
                &DoubleIntegrator { m },
                &LinearPd { kp: c.kp, kd: c.kd },
                &NoDisturbance,
                rest,
                &s,
                |_| {},
            )
            .map_err(|e| e.to_string())?;
            Ok(run.metrics[0])
        },
    )
    .unwrap();
    assert_eq!(rows.len(), 6);
    for (point, metrics) in &rows {
        let (kp, kd) = (point[0], point[1]);
        // the samples' sum is rate * integral plus half the first (and last, ~0) sample:
        // the trapezoidal rule, whose error terms vanish with e'(0) = 0 and e'(T) ~ 0
        let expected = rate * integral_of_squared_error(m, kp, kd, e0) + e0 * e0 / 2.0;
        let got = metrics.sum_sq_error;
        assert!(
            (got - expected).abs() <= 1e-6 * expected,
            "kp {kp} kd {kd}: {got} vs {expected}"
        );
        assert_eq!(metrics.max_abs_error, e0);
    }
    // the grid's order: kp slowest, kd fastest
    let kps: Vec<f64> = rows.iter().map(|r| r.0[0]).collect();
    assert_eq!(kps, [100.0, 100.0, 250.0, 250.0, 400.0, 400.0]);
}

fn figures_of(t: &Trace) -> fcm_sim::study::Figures {
    fcm_sim::study::Figures {
        max_abs_error: core::array::from_fn(|j| t.max_abs_error(j)),
        rms_error: core::array::from_fn(|j| t.rms_error(j)),
        peak_abs_torque: core::array::from_fn(|j| t.peak_abs_torque(j)),
    }
}

#[test]
fn a_sweep_of_the_jet_speed_and_gains_reproduces_the_plain_runs() {
    use fcm_sim::study::{sweep, Axis, Outcome};
    let all = shipped(with_duration("0.2 s"));
    let smc_jet = find(&all, "smc_jet");
    let plain = Outcome::Done(figures_of(&smc_jet.run(|_| {}).unwrap()));
    let rows = sweep(smc_jet, &[Axis::parse("exit_velocity=0:14:3").unwrap()], 2).unwrap();
    // at the file's own 14 m/s: the experiment itself, to the bit
    assert_eq!(rows[2].0, vec![14.0]);
    assert_eq!(rows[2].1, plain);
    // at 0 m/s: the experiment without its force
    let mut still = smc_jet.clone();
    for f in &mut still.disturbance.forces {
        f.magnitude = 0.0;
    }
    assert_eq!(
        rows[0].1,
        Outcome::Done(figures_of(&still.run(|_| {}).unwrap()))
    );
    // the jet's reaction grows as v^2: so does the torque it takes (7 m/s lies between)
    let peak = |o: &Outcome| match o {
        Outcome::Done(f) => f.peak_abs_torque[0],
        Outcome::Unstable(t) => panic!("unstable at {t}"),
    };
    assert!(peak(&rows[0].1) < peak(&rows[1].1) && peak(&rows[1].1) < peak(&rows[2].1));

    // PD gains: the file's own values give the plain run
    let pd = find(&all, "pd_jet");
    let kp = pd.pd.unwrap().kp[1];
    let rows = sweep(pd, &[Axis::parse(&format!("kp.2={kp}:{kp}:1")).unwrap()], 1).unwrap();
    assert_eq!(
        rows[0].1,
        Outcome::Done(figures_of(&pd.run(|_| {}).unwrap()))
    );
    // keys that do not apply are refused before anything runs
    for (s, key) in [
        (pd, "phi=0.1:1:2"),
        (smc_jet, "kp=1:2:2"),
        (pd, "nominal_scale=1:2:2"),
    ] {
        let e = sweep(s, &[Axis::parse(key).unwrap()], 1).unwrap_err();
        assert!(e.contains(&s.name) || e.contains("robust"), "{e}");
    }
    // a PD far too slow for its gains: unstable, reported, not an error
    let rows = sweep(pd, &[Axis::parse("control_rate=200:200:1").unwrap()], 1).unwrap();
    assert!(matches!(rows[0].1, Outcome::Unstable(_)), "{:?}", rows[0].1);
}

#[test]
fn a_changed_plant_at_the_nominal_parameters_is_the_generated_plant() {
    use fcm_sim::parametric::ParametricPlant;
    use fcm_sim::study::{montecarlo, run_once, sweep, Axis, Outcome, Uncertainty};
    let all = shipped(with_duration("0.2 s"));
    let s = find(&all, "smc_robust_jet");
    let Outcome::Done(plain) = run_once(s, None).unwrap() else {
        panic!("unstable")
    };
    let close = |o: &Outcome| {
        let Outcome::Done(f) = o else {
            panic!("unstable")
        };
        for j in 0..DOF {
            for (a, b) in [
                (f.max_abs_error[j], plain.max_abs_error[j]),
                (f.peak_abs_torque[j], plain.peak_abs_torque[j]),
            ] {
                assert!((a - b).abs() <= 1e-7 * b.abs(), "{a} vs {b}");
            }
        }
    };
    let mass = ParametricPlant::nominal().link(1).mass;
    let rows = sweep(
        s,
        &[Axis::parse(&format!("mass.2={mass}:{mass}:1")).unwrap()],
        1,
    )
    .unwrap();
    close(&rows[0].1);
    // zero uncertainty: every run is the nominal plant
    let none = Uncertainty::parse("masses=0%,inertias=0%,com=0mm").unwrap();
    for (_, o) in montecarlo(s, &none, 3, 5, 2).unwrap() {
        close(&o);
    }
    // a heavier pitch link needs more torque to follow the same trajectory
    let heavier = sweep(
        s,
        &[Axis::parse(&format!("mass.2={}:{}:1", 1.5 * mass, 1.5 * mass)).unwrap()],
        1,
    )
    .unwrap();
    let Outcome::Done(h) = &heavier[0].1 else {
        panic!("unstable")
    };
    assert!(
        h.peak_abs_torque[1] > plain.peak_abs_torque[1] * 1.1,
        "{h:?} {plain:?}"
    );
}

#[test]
fn sweep_keys_set_what_they_name() {
    use fcm_sim::parametric::ParametricPlant;
    use fcm_sim::study::{apply, Key};
    let all = shipped(with_duration("0.2 s"));
    let mut smc = find(&all, "smc_jet").clone();
    let mut plant = ParametricPlant::nominal();
    let set = |s: &mut Scenario, plant: &mut ParametricPlant, text: &str, v: f64| {
        apply(s, plant, text, Key::parse(text).unwrap(), v).unwrap()
    };
    set(&mut smc, &mut plant, "lambda.1", 11.0);
    set(&mut smc, &mut plant, "k", 22.0);
    set(&mut smc, &mut plant, "phi.pitch", 0.5);
    let g = smc.smc.unwrap();
    assert_eq!(g.lambda, [11.0, 800.0]);
    assert_eq!(g.k, [22.0, 22.0]);
    assert_eq!(g.phi, [1.0, 0.5]);
    let mut pd = find(&all, "pd_jet").clone();
    set(&mut pd, &mut plant, "kd.2", 33.0);
    set(&mut pd, &mut plant, "kp", 44.0);
    set(&mut pd, &mut plant, "control_rate", 20_000.0);
    assert_eq!(pd.pd.unwrap().kd, [600.0, 33.0]);
    assert_eq!(pd.pd.unwrap().kp, [44.0, 44.0]);
    assert_eq!(pd.settings.sampling.rate(), 20_000.0);
    // the jet's reaction follows its speed, as rho A v^2
    let f14 = pd.disturbance.forces[0].magnitude;
    set(&mut pd, &mut plant, "exit_velocity", 7.0);
    let f7 = pd.disturbance.forces[0].magnitude;
    assert!((f7 * 4.0 - f14).abs() < 1e-9 * f14, "{f7} {f14}");
    // a link's mass in the plant only, the rest of the link kept
    let before = plant.link(1);
    set(&mut pd, &mut plant, "mass.2", 2.0 * before.mass);
    let after = plant.link(1);
    assert_eq!(after.mass, 2.0 * before.mass);
    for i in 0..3 {
        assert!((after.com[i] - before.com[i]).abs() < 1e-15);
        for j in 0..3 {
            assert!((after.inertia[i][j] - before.inertia[i][j]).abs() < 1e-15);
        }
    }
}
