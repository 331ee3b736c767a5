//! The command line: `fcm derive`, `fcm emit`, `fcm eval`, `fcm import`, `fcm export`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use fcm_dynamics::{DeriveOptions, Parameters};
use fcm_model::{load_model_with, LoadOptions, Model};

use crate::equations::{self, Format};
use crate::evaluate::evaluate;

/// fcm: a symbolic model compiler for robot manipulators.
#[derive(Debug, Parser)]
#[command(name = "fcm", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate the paper's experiments (PD and SMC, without and with the jet): CSV, plots,
    /// a summary against the paper's numbers.
    Simulate(crate::simulate::SimulateArgs),
    /// Run one experiment over a grid of parameters (gains, control rate, the jet's exit
    /// velocity, a link's mass), in parallel: one CSV row per run, a figure.
    Sweep(crate::study::SweepArgs),
    /// Run one experiment on many randomly perturbed plants (the controller's model
    /// nominal), reproducible from a seed: the distribution of its errors and torques.
    Montecarlo(crate::study::MonteCarloArgs),
    /// Report where the paper's appendix disagrees with the derived equations.
    Errata(crate::errata::ErrataArgs),
    /// The joint angles that land the water jet on a target (drag-free; the low and the
    /// high trajectory).
    Aim(crate::aim::AimArgs),
    /// Estimate a model's base parameters from a log of positions and torques, and write a
    /// model file with physically consistent parameters that reproduce them.
    Identify(crate::identify::IdentifyArgs),
    /// Write an excitation trajectory for identification (a Fourier series per joint,
    /// within the joints' limits, well conditioned) as a scenario file for `fcm simulate`.
    Excite(crate::excite::ExciteArgs),
    /// The state-space matrices A, B of xdot = f(x, tau), x = (q, qd), at one state, and with
    /// --dt the discrete ones (zero-order hold): for LQR design and model-predictive control.
    Linearize(crate::linearize::LinearizeArgs),
    /// Print the derived equations: M(q), C(q, qd), G(q), tau, tool kinematics.
    Derive {
        /// The model.
        #[command(flatten)]
        model: ModelArgs,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
        /// Keep the model's parameters as symbols (m2, a1, Ixx2, g, ...) instead of numbers.
        #[arg(long)]
        symbolic: bool,
        /// How M and tau are formed (as for `fcm emit`).
        #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
        method: MethodArg,
    },
    /// Print (or write) the generated Rust.
    Emit {
        /// The model.
        #[command(flatten)]
        model: ModelArgs,
        /// Write to this file (atomically, and only if it changed) instead of stdout.
        #[arg(short = 'o', long)]
        output: Option<PathBuf>,
        /// Print the operation counts of each function instead of the code.
        #[arg(long)]
        stats: bool,
        /// How M and tau are formed.
        #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
        method: MethodArg,
    },
    /// Evaluate M, C, C qd, G, T, tau and its derivatives, the tool position and Jacobian,
    /// the friction and the regressors at one state; with --tau, forward dynamics and its
    /// derivatives.
    Eval {
        /// The model.
        #[command(flatten)]
        model: ModelArgs,
        /// Joint positions, comma-separated (rad or m).
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            required = true
        )]
        q: Vec<f64>,
        /// Joint velocities (default: zeros).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        qd: Vec<f64>,
        /// Joint accelerations (default: zeros).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        qdd: Vec<f64>,
        /// Joint torques (N m or N): also the rigid-body forward dynamics under them and its
        /// derivatives (keys qdd: the accelerations they give, Minv, dqdd_dq, dqdd_dqd,
        /// taken at those accelerations; tau, dtau_dq and dtau_dqd stay the inverse dynamics
        /// at --qdd). Drive-train friction is not subtracted (`fcm linearize` includes it).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        tau: Vec<f64>,
        /// Print JSON (keys M, C, Cqd, G, T, tau, dtau_dq, dtau_dqd, tool_position,
        /// tool_jacobian, tool_jacobian_dot_qd, friction, regressor, parameters,
        /// base_regressor, base_parameters; derivatives as rows of the quantity, columns
        /// of the variable).
        #[arg(long)]
        json: bool,
    },
    /// Read a URDF file and write an fcm model file (TOML with units) to edit further.
    Import {
        /// The URDF file.
        urdf: PathBuf,
        /// The link at the end of the serial chain (required for a tree).
        #[arg(long, value_name = "LINK")]
        tip: Option<String>,
        /// The link the chain starts from (default: the root).
        #[arg(long, value_name = "LINK")]
        base: Option<String>,
        /// Write to this file (atomically) instead of stdout; an existing file is replaced
        /// only with `--force`.
        #[arg(short = 'o', long)]
        output: Option<PathBuf>,
        /// Replace an existing output file.
        #[arg(long)]
        force: bool,
    },
    /// Write a model in another format: URDF (for RViz, Pinocchio, MuJoCo) or an fcm model
    /// file.
    Export {
        /// The model.
        #[command(flatten)]
        model: ModelArgs,
        /// The format to write.
        #[arg(long, value_enum)]
        format: ExportFormat,
        /// Write to this file (atomically) instead of stdout.
        #[arg(short = 'o', long)]
        output: Option<PathBuf>,
    },
}

/// Where the model comes from: a model file (`.toml`) or a URDF file (`.urdf`), and for a
/// URDF tree the serial chain to take from it.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelArgs {
    /// The model: an fcm model file (TOML) or a URDF file (`.urdf`).
    #[arg(long, default_value = "models/fcm.toml")]
    pub model: PathBuf,
    /// URDF: the link at the end of the serial chain (required for a tree; joints off the
    /// chain are locked at zero and their bodies merged into the chain).
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// URDF: the link the chain starts from (default: the root).
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,
}

/// `fcm export --format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// URDF (XML), for RViz, Pinocchio, MuJoCo, Drake.
    Urdf,
    /// An fcm model file (TOML with units).
    Toml,
}

/// `--method`: the derivation's formulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Expanded Lagrangian closed forms (best for short chains).
    Lagrangian,
    /// Composite-rigid-body M and recursive Newton-Euler tau (best for long chains).
    Recursive,
    /// Lagrangian for short chains with right-angle twists, recursive otherwise.
    Auto,
}

impl MethodArg {
    fn method(self) -> fcm_dynamics::Method {
        match self {
            MethodArg::Lagrangian => fcm_dynamics::Method::Lagrangian,
            MethodArg::Recursive => fcm_dynamics::Method::Recursive,
            MethodArg::Auto => fcm_dynamics::Method::Auto,
        }
    }
}

/// An error to report: a message, already rendered with its context.
#[derive(Debug)]
pub struct Failure(pub String);

pub(crate) fn load(args: &ModelArgs) -> Result<Model, Failure> {
    use fcm_model::{render_error, render_warning};
    let options = LoadOptions {
        tip: args.tip.clone(),
        base: args.base.clone(),
        ..LoadOptions::default()
    };
    let model = load_model_with(&args.model, &options)
        .map_err(|e| Failure(render_error(&e).trim_end().to_string()))?;
    for w in &model.warnings {
        eprint!("{}", render_warning(w));
    }
    Ok(model)
}

/// Derives within the model's work limit; the error rendered like a loading error.
pub(crate) fn derive_checked(
    m: &Model,
    options: &DeriveOptions,
) -> Result<fcm_dynamics::Derivation, Failure> {
    fcm_dynamics::derive_model(m, options)
        .map_err(|e| Failure(fcm_model::render_error(&e).trim_end().to_string()))
}

pub(crate) fn state(name: &str, v: Vec<f64>, n: usize) -> Result<Vec<f64>, Failure> {
    if v.is_empty() && name != "--q" {
        return Ok(vec![0.0; n]);
    }
    if v.len() != n {
        return Err(Failure(format!(
            "{name} has {} values but the model has {n} joints",
            v.len()
        )));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(Failure(format!("{name} contains {x}, which is not finite")));
    }
    Ok(v)
}

/// Runs one command, returning what to print on stdout.
pub fn run(cli: Cli) -> Result<String, Failure> {
    match cli.command {
        Command::Simulate(args) => crate::simulate::run(args),
        Command::Sweep(args) => crate::study::sweep(args),
        Command::Montecarlo(args) => crate::study::montecarlo(args),
        Command::Errata(args) => crate::errata::run(args),
        Command::Aim(args) => crate::aim::run(args),
        Command::Identify(args) => crate::identify::run(args),
        Command::Excite(args) => crate::excite::run(args),
        Command::Linearize(args) => crate::linearize::run(args),
        Command::Derive {
            model,
            format,
            symbolic,
            method,
        } => {
            let m = load(&model)?;
            let options = DeriveOptions {
                parameters: if symbolic {
                    Parameters::Symbolic
                } else {
                    Parameters::Numeric
                },
                method: method.method(),
                ..DeriveOptions::default()
            };
            let d = derive_checked(&m, &options)?;
            let name = file_label(&model.model);
            let title = format!(
                "fcm {}: equations of model \"{}\" ({name}), {} joints",
                env!("CARGO_PKG_VERSION"),
                m.chain.name,
                d.dof
            );
            Ok(match format {
                Format::Text => {
                    let mut header = title;
                    if symbolic {
                        let params: Vec<String> = d
                            .symbols
                            .parameters
                            .iter()
                            .map(|(v, x)| format!("{} = {}", d.arena.symbol_name(*v), x))
                            .collect();
                        header.push_str("\nparameters: ");
                        header.push_str(&params.join(", "));
                    }
                    equations::text(&d, &header)
                }
                Format::Latex => equations::latex(&d, &title),
                Format::Json => {
                    let mut s = serde_json::to_string_pretty(&equations::json(&d, &m.chain.name))
                        .map_err(|e| Failure(e.to_string()))?;
                    s.push('\n');
                    s
                }
            })
        }
        Command::Emit {
            model,
            output,
            stats,
            method,
        } => {
            let m = load(&model)?;
            let options = DeriveOptions {
                method: method.method(),
                ..DeriveOptions::default()
            };
            let code = fcm_codegen::generate_model_with(&m, &file_label(&model.model), &options)
                .map_err(|e| {
                    Failure(fcm_codegen::render_compile_error(&e).trim_end().to_string())
                })?;
            let (p, b, exact) = code.parameters;
            let table = format!(
                "{}base parameters: {b} of {p} ({})\n",
                stats_table(&code.counts),
                if exact { "exact" } else { "floating point" }
            );
            match output {
                Some(path) => {
                    let changed = fcm_codegen::write_if_changed(&path, code.code.as_bytes())
                        .map_err(|e| Failure(e.to_string()))?;
                    eprintln!(
                        "{} {}",
                        if changed { "wrote" } else { "unchanged:" },
                        path.display()
                    );
                    Ok(if stats { table } else { String::new() })
                }
                None => Ok(if stats { table } else { code.code }),
            }
        }
        Command::Eval {
            model,
            q,
            qd,
            qdd,
            tau,
            json,
        } => {
            let m = load(&model)?;
            let n = m.chain.dof();
            let q = state("--q", q, n)?;
            let qd = state("--qd", qd, n)?;
            let qdd = state("--qdd", qdd, n)?;
            let tau = if tau.is_empty() {
                None
            } else {
                Some(state("--tau", tau, n)?)
            };
            let d = derive_checked(&m, &DeriveOptions::default())?;
            if tau.is_some() && !crate::evaluate::mass_matrix_is_positive_definite(&d, &q) {
                return Err(Failure(format!(
                    "error: M(q) is not positive definite at q = [{}]: forward dynamics (--tau) \
                     does not exist there",
                    q.iter()
                        .map(|x| format!("{x:e}"))
                        .collect::<Vec<_>>()
                        .join(",")
                )));
            }
            let e = evaluate(&d, &q, &qd, &qdd, tau.as_deref());
            if let Some((name, index, x)) = e.first_non_finite() {
                let show = |v: &[f64]| {
                    v.iter()
                        .map(|x| format!("{x:e}"))
                        .collect::<Vec<_>>()
                        .join(",")
                };
                let tau = tau
                    .as_deref()
                    .map(|t| format!(", tau = [{}]", show(t)))
                    .unwrap_or_default();
                return Err(Failure(format!(
                    "error: {name}{index} evaluates to {x} at q = [{}], qd = [{}], qdd = [{}]{tau}: \
                     an intermediate result overflowed f64 at this state, so no number is \
                     printed (the exact value may well be finite)",
                    show(&q),
                    show(&qd),
                    show(&qdd)
                )));
            }
            if json {
                let mut s = serde_json::to_string_pretty(&e).map_err(|e| Failure(e.to_string()))?;
                s.push('\n');
                Ok(s)
            } else {
                Ok(e.to_text())
            }
        }
        Command::Import {
            urdf,
            tip,
            base,
            output,
            force,
        } => {
            let args = ModelArgs {
                model: urdf.clone(),
                tip,
                base,
            };
            let m = load(&args)?;
            let mut notes = vec![format!(
                "imported by fcm {} from {} ({} moving joints{})",
                env!("CARGO_PKG_VERSION"),
                file_label(&urdf),
                m.chain.dof(),
                args.tip
                    .as_ref()
                    .map_or(String::new(), |t| format!(", tip link {t}"))
            )];
            notes.push(
                "fixed joints and the bodies off the chain are merged into the moving bodies; \
                 origins are the composed transforms"
                    .to_string(),
            );
            notes.push("gravity is fcm's default for URDF files (URDF has none)".to_string());
            let text = fcm_model::to_toml(&m.chain, &notes);
            write_output(output.as_deref(), &text, force)
        }
        Command::Export {
            model,
            format,
            output,
        } => {
            let m = load(&model)?;
            let urdf_gravity = [0.0, 0.0, -9.81];
            if format == ExportFormat::Urdf
                && (0..3).any(|i| m.chain.gravity[i].to_f64() != urdf_gravity[i])
            {
                eprintln!(
                    "warning: URDF has no gravity, and readers assume [0, 0, -9.81] m/s^2; this \
                     model's is [{}] m/s^2 (written in the file's header comment only)",
                    m.chain
                        .gravity
                        .iter()
                        .map(|g| g.to_f64().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            let geared =
                m.chain.drives.iter().any(|d| {
                    !d.stages.is_empty() || !d.rotor_inertia.is_zero() || d.motor.is_some()
                });
            if format == ExportFormat::Urdf && geared {
                eprintln!(
                    "warning: URDF has no gears, rotor inertias or motor ratings; the drive \
                     trains' friction is written as <dynamics damping friction>, the rest is \
                     left out (`--format toml` keeps it)"
                );
            }
            let text = match format {
                ExportFormat::Urdf => fcm_model::to_urdf(&m.chain),
                ExportFormat::Toml => fcm_model::to_toml(
                    &m.chain,
                    &[format!("exported by fcm from {}", file_label(&model.model))],
                ),
            };
            write_output(output.as_deref(), &text, true)
        }
    }
}

/// Writes `text` to `path` atomically (refusing to replace an existing file unless
/// `replace`), or returns it for stdout.
pub(crate) fn write_output(
    path: Option<&Path>,
    text: &str,
    replace: bool,
) -> Result<String, Failure> {
    let Some(path) = path else {
        return Ok(text.to_string());
    };
    if !replace && path.exists() {
        return Err(Failure(format!(
            "error: {} exists; nothing was written\nhelp: pass --force to replace it",
            path.display()
        )));
    }
    fcm_codegen::write_if_changed(path, text.as_bytes()).map_err(|e| Failure(e.to_string()))?;
    eprintln!("wrote {}", path.display());
    Ok(String::new())
}

/// The operation-count table of `fcm emit --stats`.
pub fn stats_table(counts: &[(String, fcm_codegen::OpCounts)]) -> String {
    let mut out = format!(
        "{:<28} {:>7} {:>7} {:>5} {:>5} {:>5} {:>5} {:>5}\n",
        "function", "mul", "add", "neg", "div", "sin", "cos", "sqrt"
    );
    for (name, c) in counts {
        out.push_str(&format!(
            "{:<28} {:>7} {:>7} {:>5} {:>5} {:>5} {:>5} {:>5}\n",
            name, c.mul, c.add, c.neg, c.div, c.sin, c.cos, c.sqrt
        ));
    }
    out
}

pub(crate) fn file_label(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Parses the arguments, runs, prints; the process's exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(out) => {
            print!("{out}");
            ExitCode::SUCCESS
        }
        Err(Failure(msg)) => {
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}
