//! `fcm aim`: the command-line face of [`fcm_paper::aim`].

use std::path::PathBuf;

use fcm_model::Dimension;
use fcm_paper::aim::{aim, aim_with_drag, Aim, AimError, Drag, Solution};
use fcm_runtime::model;
use fcm_sim::scenario::{load_scenarios, parse_si, RawExperiment};

use crate::cli::Failure;

/// Arguments of `fcm aim`.
#[derive(Debug, clap::Args)]
pub struct AimArgs {
    /// The fire, in the base frame: X,Y,Z in m, or with units ("12 m,3 m,50 cm").
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub target: String,
    /// The scenario file whose `[jet]` gives the exit speed (and whose model, gravity).
    #[arg(long, default_value = "models/scenarios.toml")]
    pub scenarios: PathBuf,
    /// Override the jet's exit speed, e.g. "14 m/s".
    #[arg(long, allow_hyphen_values = true)]
    pub exit_velocity: Option<String>,
    /// Which trajectory: low (flat, the default) or high (lobbed).
    #[arg(long, default_value = "low")]
    pub solution: String,
    /// Print JSON: {"q": [...], "solution": ..., "time_of_flight": s, "miss": m}, SI units.
    #[arg(long)]
    pub json: bool,
    /// Write a scenario file for `fcm simulate`: the cannon slews from rest at zero to the
    /// aim while the jet builds up, then holds the aim against the jet.
    #[arg(short = 'o', long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Replace an existing --output file.
    #[arg(long)]
    pub force: bool,
    /// The slew's duration in the scenario (the jet ramps up over the same time).
    #[arg(long, default_value = "3 s", allow_hyphen_values = true)]
    pub slew_time: String,
    /// How long the scenario holds the aim after the slew.
    #[arg(long, default_value = "5 s", allow_hyphen_values = true)]
    pub hold: String,
    /// Write aim.png and aim.svg into this folder: the water's path, seen from the side.
    #[arg(long, value_name = "DIR")]
    pub figure: Option<PathBuf>,
    /// Air drag on the water as droplets of this diameter from the nozzle on (the bound of a
    /// jet that breaks up at once; without it, a coherent jet's drag-free flight), e.g.
    /// "5 mm" (`fcm_paper::aim::Drag`).
    #[arg(long, value_name = "DIAMETER", allow_hyphen_values = true)]
    pub drag: Option<String>,
}

fn target(text: &str) -> Result<[f64; 3], Failure> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(Failure(format!(
            "error: --target {}: expected X,Y,Z (three lengths), got {} values",
            text.escape_debug(),
            parts.len()
        )));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = match p.parse::<f64>() {
            Ok(x) => x,
            Err(_) => parse_si(p, Dimension::LENGTH, "12 m")
                .map_err(|e| Failure(format!("error: --target: {e}")))?,
        };
        if !o.is_finite() || o.abs() > 1e6 {
            return Err(Failure(format!(
                "error: --target {}: each coordinate is a finite length of at most 1000 km",
                text.escape_debug()
            )));
        }
    }
    Ok(out)
}

/// The side view of the flight: distance from the yaw axis against height, both solutions
/// where they exist, the nozzle and the target marked.
fn figure(
    chosen: &Aim,
    target: [f64; 3],
    speed: f64,
    gravity: f64,
    dir: &std::path::Path,
) -> Result<(), Failure> {
    use fcm_sim::study_plot::{write_paths_figure, Path2};
    let other = chosen.solution.other();
    let mut paths = Vec::new();
    for a in std::iter::once(Ok(*chosen)).chain([aim(target, speed, gravity, other)]) {
        let Ok(a) = a else { continue };
        let points = (0..=200)
            .map(|k| {
                let p = a.position(a.time_of_flight * f64::from(k) / 200.0, gravity);
                (p[0].hypot(p[1]), p[2])
            })
            .collect();
        paths.push(Path2 {
            label: format!(
                "{} (pitch {:.2} deg, {:.2} s)",
                a.solution.name(),
                a.q[1].to_degrees(),
                a.time_of_flight
            ),
            points,
        });
    }
    let nozzle = (chosen.nozzle[0].hypot(chosen.nozzle[1]), chosen.nozzle[2]);
    let fire = (target[0].hypot(target[1]), target[2]);
    let title = format!(
        "The water's path to ({}, {}, {}) m, yaw {:.2} deg, jet {speed} m/s, no drag",
        target[0],
        target[1],
        target[2],
        chosen.q[0].to_degrees()
    );
    write_paths_figure(
        "aim",
        &title,
        ("distance from the yaw axis (m)", "height (m)"),
        &paths,
        &[("  nozzle".into(), nozzle), ("  target".into(), fire)],
        dir,
        fcm_sim::plot::Formats::All,
    )
    .map_err(|e| Failure(format!("error: {}: {e}", dir.display())))?;
    Ok(())
}

/// A scenario file slewing from rest at zero to `a` and holding it, for `fcm simulate`.
fn scenario(
    args: &AimArgs,
    first: &fcm_sim::scenario::Scenario,
    a: &Aim,
    target: [f64; 3],
    speed: f64,
) -> Result<String, Failure> {
    use std::fmt::Write as _;
    let slew = parse_si(&args.slew_time, Dimension::TIME, "3 s")
        .map_err(|e| Failure(format!("error: --slew-time: {e}")))?;
    let hold = parse_si(&args.hold, Dimension::TIME, "5 s")
        .map_err(|e| Failure(format!("error: --hold: {e}")))?;
    if !((1e-3..=3600.0).contains(&slew) && (0.0..=3600.0).contains(&hold)) {
        return Err(Failure(
            "error: --slew-time is from 1 ms to an hour, --hold from 0 to an hour".into(),
        ));
    }
    let (Some(pd), Some(smc), Some(jet)) = (first.pd, first.smc, first.jet) else {
        return Err(Failure(format!(
            "error: {}: the scenario file needs [gains.pd], [gains.smc] and [jet] to write an \
             aiming scenario",
            args.scenarios.display()
        )));
    };
    // within the drive trains' speed limits, where the scenario file names drive trains
    let peak = fcm_sim::scenario::Slew {
        from: [0.0; model::DOF],
        to: a.q,
        start: 0.0,
        time: slew,
    }
    .peak_speed();
    for (j, d) in first.drives.iter().flatten().enumerate().take(model::DOF) {
        let Some(m) = &d.motor else { continue };
        let motor = peak[j] * d.ratio().to_f64();
        let limit = m.max_speed.to_f64();
        if motor > limit {
            return Err(Failure(format!(
                "error: the slew needs {:.0} rpm of joint {}'s ({}) motor ({:.4} rad/s at the \
                 joint through {}:1), above its {:.0} rpm\n = help: a longer --slew-time",
                motor * 60.0 / std::f64::consts::TAU,
                j + 1,
                model::JOINT_NAMES[j],
                peak[j],
                d.ratio().to_f64(),
                limit * 60.0 / std::f64::consts::TAU
            )));
        }
    }
    let out = args
        .output
        .as_deref()
        .unwrap_or(std::path::Path::new("aim.toml"));
    let model = crate::excite::relative_to(&first.model_path, out);
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let short = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let angles = |v: &[f64]| {
        v.iter()
            .map(|x| format!("\"{x} rad\""))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Aiming the jet at ({}, {}, {}) m, written by fcm {} aim: the {} solution, {}.\n\
         # The cannon slews from rest at zero to the aim in {slew} s on a minimum-jerk profile \
         while the jet\n# builds up (smoothstep over the same time), then holds the aim for \
         {hold} s. Peak joint speeds: {} rad/s.\n# Run it with `fcm simulate --scenarios FILE`.",
        target[0],
        target[1],
        target[2],
        env!("CARGO_PKG_VERSION"),
        a.solution.name(),
        a.q.iter()
            .zip(model::JOINT_NAMES)
            .map(|(q, n)| format!("{n} {:.4} deg", q.to_degrees()))
            .collect::<Vec<_>>()
            .join(", "),
        short(
            &fcm_sim::scenario::Slew {
                from: [0.0; model::DOF],
                to: a.q,
                start: 0.0,
                time: slew
            }
            .peak_speed()
        )
    );
    let _ = writeln!(s, "\n[defaults]");
    let _ = writeln!(s, "model = {}", crate::excite::toml_str(&model));
    let _ = writeln!(s, "duration = \"{} s\"", slew + hold);
    s.push_str("control_rate = \"10 kHz\"\noutput_rate = \"1 kHz\"\njet_ramp = \"smoothstep\"\n");
    let _ = writeln!(s, "jet_ramp_time = \"{slew} s\"");
    let _ = writeln!(
        s,
        "slew = {{ to = [{}], time = \"{slew} s\" }}",
        angles(&a.q)
    );
    let _ = writeln!(
        s,
        "\n[gains.pd]\nkp = [{}]\nkd = [{}]",
        list(&pd.kp),
        list(&pd.kd)
    );
    let _ = writeln!(
        s,
        "\n[gains.smc]\nlambda = [{}]\nk = [{}]\nphi = [{}]",
        list(&smc.lambda),
        list(&smc.k),
        list(&smc.phi)
    );
    let _ = writeln!(
        s,
        "\n[jet]\ndensity = \"{} kg/m^3\"\nnozzle_diameter = \"{} m\"\nexit_velocity = \"{speed} m/s\"",
        jet.density, jet.nozzle_diameter
    );
    s.push_str(
        "\n[[disturbance.physical]]     # the reaction along the nozzle, at the nozzle\n\
         point = \"tool\"\ndirection = \"-tool_axis\"\nmagnitude = \"jet\"\n\n\
         [[disturbance.paper]]        # the appendix's reading: +F along x0 at link 2's centre of mass\n\
         point = \"com\"\nlink = 2\ndirection = [1, 0, 0]\nmagnitude = \"jet\"\n\n\
         [[experiment]]\nname = \"aim_pd\"\ncontroller = \"pd\"\ndisturbance = \"physical\"\n\n\
         [[experiment]]\nname = \"aim_smc\"\ncontroller = \"smc\"\ndisturbance = \"physical\"\n\n\
         [[experiment]]\nname = \"aim_smc_paper_jet\"\ncontroller = \"smc\"\ndisturbance = \"paper\"\n",
    );
    Ok(s)
}

/// Runs `fcm aim`.
pub fn run(args: AimArgs) -> Result<String, Failure> {
    let target = target(&args.target)?;
    let solution = match args.solution.as_str() {
        "low" => Solution::Low,
        "high" => Solution::High,
        other => {
            return Err(Failure(format!(
                "error: --solution {}: low or high",
                other.escape_debug()
            )))
        }
    };
    let scenarios = load_scenarios(&args.scenarios, &RawExperiment::default())
        .map_err(|e| Failure(e.to_string()))?;
    let first = scenarios.first().ok_or_else(|| {
        Failure(format!(
            "error: {}: no experiments",
            args.scenarios.display()
        ))
    })?;
    let speed = match &args.exit_velocity {
        Some(v) => parse_si(v, Dimension::VELOCITY, "14 m/s")
            .map_err(|e| Failure(format!("error: --exit-velocity: {e}")))?,
        None => {
            first
                .jet
                .ok_or_else(|| {
                    Failure(format!(
                        "error: {}: no [jet] table to take the exit speed from; give \
                     --exit-velocity",
                        args.scenarios.display()
                    ))
                })?
                .exit_velocity
        }
    };
    let m = fcm_model::load_model(&first.model_path).map_err(|e| Failure(e.to_string()))?;
    let g = m.chain.gravity.map(|x| x.to_f64());
    if !(g[0] == 0.0 && g[1] == 0.0 && g[2] < 0.0) {
        return Err(Failure(format!(
            "error: {}: aiming takes gravity along -z of the base frame; the model's is \
             ({}, {}, {}) m/s^2",
            first.model_path.display(),
            g[0],
            g[1],
            g[2]
        )));
    }
    let gravity = -g[2];
    let drag = match &args.drag {
        None => None,
        Some(d) => {
            let d = parse_si(d, Dimension::LENGTH, "5 mm")
                .map_err(|e| Failure(format!("error: --drag: {e}")))?;
            if !(d > 0.0 && d <= 1.0) {
                return Err(Failure(format!(
                    "error: --drag {d} m: a droplet diameter above 0 and at most 1 m"
                )));
            }
            if args.figure.is_some() {
                return Err(Failure(
                    "error: --figure draws the drag-free flight; leave out --drag for it".into(),
                ));
            }
            Some(Drag::droplets(d))
        }
    };
    let solve = |s: Solution| -> Result<Aim, AimError> {
        match &drag {
            None => aim(target, speed, gravity, s),
            Some(d) => aim_with_drag(target, speed, gravity, d, s),
        }
    };
    let result = solve(solution);
    if args.output.is_some() || args.figure.is_some() {
        let chosen = result.clone().map_err(|e| Failure(format!("error: {e}")))?;
        // the scenario first: if it cannot be written, nothing is
        if let Some(out) = &args.output {
            let text = scenario(&args, first, &chosen, target, speed)?;
            crate::cli::write_output(Some(out), &text, args.force)?;
        }
        if let Some(dir) = &args.figure {
            figure(&chosen, target, speed, gravity, dir)?;
        }
    }
    if args.json {
        let chosen = result.map_err(|e| Failure(format!("error: {e}")))?;
        let v = serde_json::json!({
            "q": chosen.q,
            "solution": chosen.solution.name(),
            "time_of_flight": chosen.time_of_flight,
            "miss": chosen.miss,
        });
        return Ok(serde_json::to_string_pretty(&v).unwrap_or_default() + "\n");
    }
    let drag_text = match &drag {
        None => "no drag".to_string(),
        Some(d) => format!(
            "drag on droplets of {} mm (C_d {}, air {} kg/m^3)",
            d.droplet_diameter * 1e3,
            d.drag_coefficient,
            d.air_density
        ),
    };
    let mut text = format!(
        "aiming at ({}, {}, {}) m: jet {speed} m/s from the nozzle, gravity {gravity} m/s^2, \
         {drag_text}\n\n",
        target[0], target[1], target[2]
    );
    let other = solution.other();
    let line = |a: &Aim| {
        format!(
            "{:<5} {}: time of flight {:.4} s, apex {:.3} m, miss {:.1e} m\n",
            a.solution.name(),
            a.q.iter()
                .zip(model::JOINT_NAMES)
                .map(|(q, n)| format!("{n} {:.4} deg ({q:.6} rad)", q.to_degrees()))
                .collect::<Vec<_>>()
                .join(", "),
            a.time_of_flight,
            a.apex_height,
            a.miss
        )
    };
    // both trajectories, the chosen one first; an error only where neither exists
    let results = [result, solve(other)];
    if let [Err(e), Err(_)] = &results {
        return Err(Failure(format!("error: {e}")));
    }
    for (r, s) in results.iter().zip([solution, other]) {
        match r {
            Ok(a) => text += &line(a),
            Err(e) => text += &format!("{:<5} none: {e}\n", s.name()),
        }
    }
    Ok(text)
}
