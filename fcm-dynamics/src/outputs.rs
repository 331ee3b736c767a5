//! The registry of output quantities: every quantity fcm derives is declared once, here,
//! with its name, documentation, arguments, shape and units. Code generation, the printed
//! equations (`fcm derive`), numeric evaluation (`fcm eval`), the nalgebra API and the tests
//! iterate over [`OUTPUTS`]; adding a quantity is one entry (and, if it needs new algebra,
//! one module that computes it).
//!
//! ```
//! let names: Vec<&str> = fcm_dynamics::OUTPUTS.iter().map(|o| o.name).collect();
//! assert_eq!(&names[..3], ["mass_matrix", "coriolis_matrix", "coriolis_torque"]);
//! assert!(fcm_dynamics::output("gravity").is_some());
//! ```

use fcm_symbolic::{Id, Var};

use crate::Derivation;

/// An argument of a generated function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    /// Joint positions `q`.
    Q,
    /// Joint velocities `qd`.
    Qd,
    /// Joint accelerations `qdd`.
    Qdd,
    /// Joint torques `tau` (forward dynamics' input).
    Tau,
    /// One force at the tool point, base frame.
    ToolForce,
    /// One force per link at its centre of mass, base frame.
    LinkForces,
    /// The standard parameters `pi` ([`fcm_model::LINK_PARAMETERS`] per link).
    Parameters,
}

impl Input {
    /// The parameter's name in generated code.
    pub fn name(self) -> &'static str {
        match self {
            Input::Q => "q",
            Input::Qd => "qd",
            Input::Qdd => "qdd",
            Input::Tau => "tau",
            Input::ToolForce | Input::LinkForces => "f",
            Input::Parameters => "pi",
        }
    }

    /// What it holds, with units and layout, for generated docs.
    pub fn doc(self) -> &'static str {
        match self {
            Input::Q => "joint positions, base to tip: rad (revolute) or m (prismatic)",
            Input::Qd => "joint velocities: rad/s or m/s",
            Input::Qdd => "joint accelerations: rad/s^2 or m/s^2",
            Input::Tau => {
                "joint torques (forces for prismatic joints), external ones included: N m or N"
            }
            Input::ToolForce => "force `[fx, fy, fz]` at the tool point, base frame, N",
            Input::LinkForces => {
                "`f[k] = [fx, fy, fz]`, the force at link `k`'s centre of mass (base frame, N)"
            }
            Input::Parameters => PARAMETERS_DOC,
        }
    }

    /// Its shape.
    pub fn shape(self) -> Shape {
        match self {
            Input::Q | Input::Qd | Input::Qdd | Input::Tau => Shape::Vector(Dim::Joints),
            Input::ToolForce => Shape::Vector(Dim::Three),
            Input::LinkForces => Shape::Matrix(Dim::Joints, Dim::Three),
            Input::Parameters => Shape::Vector(Dim::Parameters),
        }
    }

    /// Its symbols in `d`, row-major.
    pub fn symbols(self, d: &Derivation) -> Vec<Var> {
        let s = &d.symbols;
        match self {
            Input::Q => s.q.clone(),
            Input::Qd => s.qd.clone(),
            Input::Qdd => s.qdd.clone(),
            Input::Tau => s.tau.clone(),
            Input::ToolForce => s.force.to_vec(),
            Input::LinkForces => s.link_forces.iter().flatten().copied().collect(),
            Input::Parameters => s.standard_parameters.iter().map(|&(v, _)| v).collect(),
        }
    }
}

/// A dimension of a shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// The number of joints.
    Joints,
    /// Three (a point or a direction in space).
    Three,
    /// The standard parameters: [`fcm_model::PARAMETERS_PER_LINK`] per joint.
    Parameters,
    /// The base parameters: their number depends on the chain's geometry
    /// ([`crate::BaseParameters`]).
    BaseParameters,
}

impl Dim {
    /// Its size in derivation `d`.
    pub fn size(self, d: &Derivation) -> usize {
        match self {
            Dim::Joints => d.dof,
            Dim::Three => 3,
            Dim::Parameters => fcm_model::PARAMETERS_PER_LINK * d.dof,
            Dim::BaseParameters => d.base.columns.len(),
        }
    }

    /// Whether its size follows from the number of joints alone (`N`, `3`), so that a
    /// model-independent signature can name it.
    pub fn is_generic(self) -> bool {
        matches!(self, Dim::Joints | Dim::Three)
    }
}

/// The shape of a value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// One number.
    Scalar,
    /// A vector.
    Vector(Dim),
    /// A matrix, `(rows, columns)`, row-major.
    Matrix(Dim, Dim),
}

impl Shape {
    /// `(rows, columns)` in derivation `d`; a vector is one column, a scalar 1 x 1.
    pub fn size(self, d: &Derivation) -> (usize, usize) {
        match self {
            Shape::Scalar => (1, 1),
            Shape::Vector(v) => (v.size(d), 1),
            Shape::Matrix(r, c) => (r.size(d), c.size(d)),
        }
    }

    /// Number of scalars.
    pub fn len(self, d: &Derivation) -> usize {
        let (r, c) = self.size(d);
        r * c
    }

    /// Whether every dimension is [`Dim::is_generic`].
    pub fn is_generic(self) -> bool {
        match self {
            Shape::Scalar => true,
            Shape::Vector(v) => v.is_generic(),
            Shape::Matrix(r, c) => r.is_generic() && c.is_generic(),
        }
    }
}

/// One part of a result (a function returns one part, or a tuple of several).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Part {
    /// Its shape.
    pub shape: Shape,
    /// Its units, e.g. `"kg m^2 (kg for prismatic rows and columns)"`.
    pub units: &'static str,
}

/// How `fcm derive` prints a quantity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Printing {
    /// Title, e.g. `"inertia matrix M(q)"`.
    pub title: &'static str,
    /// Key in the JSON output, e.g. `"M"`.
    pub key: &'static str,
    /// Entry names' prefix, e.g. `"M"` for `M[1,2]`.
    pub prefix: &'static str,
    /// The LaTeX symbol, e.g. `"M(q)"`.
    pub latex: &'static str,
}

/// One output quantity: a generated function, an entry of `fcm eval`, a group of `fcm
/// derive`.
#[derive(Clone, Copy, Debug)]
pub struct Output {
    /// The generated function's name, e.g. `mass_matrix`.
    pub name: &'static str,
    /// What it is (the generated doc's first paragraph).
    pub doc: &'static str,
    /// Its arguments, in order.
    pub inputs: &'static [Input],
    /// Its result: one part, or a tuple of several.
    pub result: &'static [Part],
    /// Its key in `fcm eval`'s output, if it is evaluated there.
    pub eval_key: Option<&'static str>,
    /// How `fcm derive` prints it, if it does.
    pub printing: Option<Printing>,
    /// Its expressions in a derivation, row-major, parts concatenated.
    pub values: fn(&Derivation) -> Vec<Id>,
}

impl Output {
    /// The documentation of the generated function (Markdown): [`Output::doc`], then one
    /// line per argument and one for the result, with their units and layout.
    pub fn doc_markdown(&self) -> String {
        let mut doc = format!("{}\n", self.doc);
        for i in self.inputs {
            doc.push_str(&format!("\n- `{}`: {}", i.name(), i.doc()));
        }
        let units: Vec<&str> = self.result.iter().map(|p| p.units).collect();
        doc.push_str(&format!("\n- returns: {}", units.join("; ")));
        doc
    }

    /// Number of scalars of the result in derivation `d`.
    pub fn len(&self, d: &Derivation) -> usize {
        self.result.iter().map(|p| p.shape.len(d)).sum()
    }

    /// `true` if the result has no scalars (a chain of zero joints).
    pub fn is_empty(&self, d: &Derivation) -> bool {
        self.len(d) == 0
    }

    /// Whether its arguments and result have sizes that follow from the number of joints
    /// alone: the outputs of the model-independent `Dynamics<N>` trait. The regressors'
    /// sizes (`13 N`, the number of base parameters) cannot be named there.
    pub fn is_generic(&self) -> bool {
        self.inputs.iter().all(|i| i.shape().is_generic())
            && self.result.iter().all(|p| p.shape.is_generic())
    }
}

fn flat(m: &[Vec<Id>]) -> Vec<Id> {
    m.iter().flatten().copied().collect()
}

const JOINTS: Shape = Shape::Vector(Dim::Joints);
const SQUARE: Shape = Shape::Matrix(Dim::Joints, Dim::Joints);
const POINT: Shape = Shape::Vector(Dim::Three);
const INERTIA: Part = Part {
    shape: SQUARE,
    units: "kg m^2 (kg in prismatic rows and columns, kg m in mixed ones)",
};
const TORQUES: Part = Part {
    shape: JOINTS,
    units: "N m (N for prismatic joints)",
};

const DTAU_DQ: Part = Part {
    shape: SQUARE,
    units: "N m/rad (N/m, N/rad and N m/m where prismatic joints are involved)",
};
const DTAU_DQD: Part = Part {
    shape: SQUARE,
    units: "N m s/rad (N s/m, N s/rad and N m s/m where prismatic joints are involved)",
};

/// Every output quantity, in the order of the generated module.
pub const OUTPUTS: &[Output] = &[
    Output {
        name: "mass_matrix",
        doc: "Joint-space inertia matrix `M(q)` (symmetric positive definite).",
        inputs: &[Input::Q],
        result: &[INERTIA],
        eval_key: Some("M"),
        printing: Some(Printing {
            title: "inertia matrix M(q)",
            key: "M",
            prefix: "M",
            latex: "M(q)",
        }),
        values: |d| flat(&d.mass_matrix),
    },
    Output {
        name: "coriolis_matrix",
        doc: "Coriolis and centrifugal matrix `C(q, qd)` from the Christoffel symbols of \
              `M`, so that `Mdot - 2 C` is skew-symmetric.",
        inputs: &[Input::Q, Input::Qd],
        result: &[Part {
            shape: SQUARE,
            units: "N m s/rad (per unit of `qd`)",
        }],
        eval_key: Some("C"),
        printing: Some(Printing {
            title: "Coriolis matrix C(q, qd) (Christoffel)",
            key: "C",
            prefix: "C",
            latex: "C(q, \\dot{q})",
        }),
        values: |d| flat(&d.coriolis_matrix),
    },
    Output {
        name: "coriolis_torque",
        doc: "Coriolis and centrifugal torques `C(q, qd) qd`.",
        inputs: &[Input::Q, Input::Qd],
        result: &[TORQUES],
        eval_key: Some("Cqd"),
        printing: None,
        values: |d| d.coriolis_torque.clone(),
    },
    Output {
        name: "gravity",
        doc: "Gravity torques `G(q) = dP/dq`.",
        inputs: &[Input::Q],
        result: &[TORQUES],
        eval_key: Some("G"),
        printing: Some(Printing {
            title: "gravity G(q) = dP/dq",
            key: "G",
            prefix: "G",
            latex: "G(q)",
        }),
        values: |d| d.gravity.clone(),
    },
    Output {
        name: "potential_energy",
        doc: "Potential energy `P(q) = -sum_i m_i g . p_ci` (zero at the base origin).",
        inputs: &[Input::Q],
        result: &[Part {
            shape: Shape::Scalar,
            units: "J",
        }],
        eval_key: None,
        printing: None,
        values: |d| vec![d.potential_energy],
    },
    Output {
        name: "kinetic_energy",
        doc: "Kinetic energy `T(q, qd) = qd^T M(q) qd / 2`.",
        inputs: &[Input::Q, Input::Qd],
        result: &[Part {
            shape: Shape::Scalar,
            units: "J",
        }],
        eval_key: Some("T"),
        printing: None,
        values: |d| vec![d.kinetic_energy],
    },
    Output {
        name: "mass_coriolis_gravity",
        doc: "`(M(q), C(q, qd), G(q))` in one call, sharing subexpressions.",
        inputs: &[Input::Q, Input::Qd],
        result: &[
            INERTIA,
            Part {
                shape: SQUARE,
                units: "N m s/rad",
            },
            TORQUES,
        ],
        eval_key: None,
        printing: None,
        values: |d| {
            let mut v = flat(&d.mass_matrix);
            v.extend(flat(&d.coriolis_matrix));
            v.extend(d.gravity.iter().copied());
            v
        },
    },
    Output {
        name: "mass_matrix_and_bias",
        doc: "`(M(q), C(q, qd) qd + G(q))` in one call: what forward dynamics and \
              computed-torque control need.",
        inputs: &[Input::Q, Input::Qd],
        result: &[INERTIA, TORQUES],
        eval_key: None,
        printing: None,
        values: |d| {
            let mut v = flat(&d.mass_matrix);
            v.extend(d.bias.iter().copied());
            v
        },
    },
    Output {
        name: "inverse_dynamics",
        doc: "Joint torques `tau = M(q) qdd + C(q, qd) qd + G(q)`, fused.",
        inputs: &[Input::Q, Input::Qd, Input::Qdd],
        result: &[TORQUES],
        eval_key: Some("tau"),
        printing: Some(Printing {
            title: "inverse dynamics tau = M qdd + C qd + G",
            key: "tau",
            prefix: "tau",
            latex: "\\tau",
        }),
        values: |d| d.inverse_dynamics.clone(),
    },
    Output {
        name: "dtau_dq",
        doc: "`d tau / d q` of the inverse dynamics, n x n (row `i` is `tau_i`, column `j` \
              the variable `q_j`): forward-mode derivatives of the expressions of `tau`, \
              sharing their subexpressions.",
        inputs: &[Input::Q, Input::Qd, Input::Qdd],
        result: &[DTAU_DQ],
        eval_key: Some("dtau_dq"),
        printing: None,
        values: |d| flat(&d.dtau_dq),
    },
    Output {
        name: "dtau_dqd",
        doc: "`d tau / d qd` of the inverse dynamics, n x n (row `i` is `tau_i`, column `j` \
              the variable `qd_j`): `2 C(q, qd)`, since the velocity terms `C qd` are \
              quadratic in `qd` with Christoffel symbols symmetric in their last two \
              indices. (`d tau / d qdd` is `M`.)",
        inputs: &[Input::Q, Input::Qd],
        result: &[DTAU_DQD],
        eval_key: Some("dtau_dqd"),
        printing: None,
        values: |d| flat(&d.dtau_dqd),
    },
    Output {
        name: "inverse_dynamics_derivatives",
        doc: "`(tau, d tau / d q, d tau / d qd)` in one call, sharing subexpressions: what \
              the derivatives of forward dynamics (`-M^-1` times these at `qdd`) and \
              trajectory optimisation need.",
        inputs: &[Input::Q, Input::Qd, Input::Qdd],
        result: &[TORQUES, DTAU_DQ, DTAU_DQD],
        eval_key: None,
        printing: None,
        values: |d| {
            let mut v = d.inverse_dynamics.clone();
            v.extend(flat(&d.dtau_dq));
            v.extend(flat(&d.dtau_dqd));
            v
        },
    },
    Output {
        name: "forward_dynamics",
        doc: "Forward dynamics `qdd = M(q)^-1 (tau - C(q, qd) qd - G(q))`, straight-line: \
              `M = L^T D L` factored from the tip (Featherstone's LTDL; structurally zero \
              entries of `M` cost nothing), no square roots, one division per joint. Not \
              finite where `M` is singular, which it is not for a valid model.",
        inputs: &[Input::Q, Input::Qd, Input::Tau],
        result: &[Part {
            shape: JOINTS,
            units: "rad/s^2 (m/s^2 for prismatic joints)",
        }],
        eval_key: Some("qdd"),
        printing: None,
        values: |d| d.forward_dynamics.clone(),
    },
    Output {
        name: "mass_matrix_inverse",
        doc: "`M(q)^-1` from the same `L^T D L` factors as `forward_dynamics`, exactly \
              symmetric: `d qdd / d tau`.",
        inputs: &[Input::Q],
        result: &[Part {
            shape: SQUARE,
            units: "1/(kg m^2) (1/kg in prismatic rows and columns)",
        }],
        eval_key: None,
        printing: None,
        values: |d| flat(&d.mass_matrix_inverse),
    },
    Output {
        name: "forward_dynamics_derivatives",
        doc: "`(qdd, d qdd / d q, d qdd / d qd, M^-1)` in one call, `M` factored once: \
              forward dynamics as `forward_dynamics`, `M^-1` as `mass_matrix_inverse` \
              (`d qdd / d tau`), and `d qdd / d x = -M^-1 d tau / d x` at the forward \
              dynamics' accelerations (Pinocchio's `computeABADerivatives`). Row `i` is \
              `qdd_i`, column `j` the variable.",
        inputs: &[Input::Q, Input::Qd, Input::Tau],
        result: &[
            Part {
                shape: JOINTS,
                units: "rad/s^2 (m/s^2 for prismatic joints)",
            },
            Part {
                shape: SQUARE,
                units: "1/s^2 (m/(rad s^2) and rad/(m s^2) where prismatic joints are involved)",
            },
            Part {
                shape: SQUARE,
                units: "1/s (m/(rad s) and rad/(m s) where prismatic joints are involved)",
            },
            Part {
                shape: SQUARE,
                units: "1/(kg m^2) (1/kg in prismatic rows and columns)",
            },
        ],
        eval_key: None,
        printing: None,
        values: |d| {
            let mut v = d.forward_dynamics.clone();
            v.extend(flat(&d.forward_dynamics_derivatives.0));
            v.extend(flat(&d.forward_dynamics_derivatives.1));
            v.extend(flat(&d.mass_matrix_inverse));
            v
        },
    },
    Output {
        name: "tool_position",
        doc: "Position of the tool point in the base frame.",
        inputs: &[Input::Q],
        result: &[Part {
            shape: POINT,
            units: "m",
        }],
        eval_key: Some("tool_position"),
        printing: Some(Printing {
            title: "tool position (base frame)",
            key: "tool_position",
            prefix: "p",
            latex: "p(q)",
        }),
        values: |d| d.tool_position.to_vec(),
    },
    Output {
        name: "tool_axis",
        doc: "Unit tool axis in the base frame.",
        inputs: &[Input::Q],
        result: &[Part {
            shape: POINT,
            units: "1 (a unit vector)",
        }],
        eval_key: None,
        printing: Some(Printing {
            title: "tool axis (base frame)",
            key: "tool_axis",
            prefix: "z",
            latex: "z(q)",
        }),
        values: |d| d.tool_axis.to_vec(),
    },
    Output {
        name: "tool_jacobian",
        doc: "Linear Jacobian of the tool point, 3 x n: `v_tool = J(q) qd`.",
        inputs: &[Input::Q],
        result: &[Part {
            shape: Shape::Matrix(Dim::Three, Dim::Joints),
            units: "m/rad (1 in prismatic columns)",
        }],
        eval_key: Some("tool_jacobian"),
        printing: Some(Printing {
            title: "tool Jacobian J(q)",
            key: "tool_jacobian",
            prefix: "J",
            latex: "J(q)",
        }),
        values: |d| flat(&d.tool_jacobian),
    },
    Output {
        name: "tool_jacobian_dot_qd",
        doc: "`Jdot(q, qd) qd`, the tool point's acceleration when `qdd = 0` (base frame): \
              task-space control sets `J qdd = a_desired - Jdot qd`.",
        inputs: &[Input::Q, Input::Qd],
        result: &[Part {
            shape: POINT,
            units: "m/s^2",
        }],
        eval_key: Some("tool_jacobian_dot_qd"),
        printing: None,
        values: |d| d.tool_jacobian_dot_qd.to_vec(),
    },
    Output {
        name: "tool_force_torque",
        doc: "Joint torques `J(q)^T f` of a force `f` applied at the tool point.",
        inputs: &[Input::Q, Input::ToolForce],
        result: &[TORQUES],
        eval_key: None,
        printing: Some(Printing {
            title: "torque of a tool force J^T f",
            key: "tool_force_torque",
            prefix: "JTf",
            latex: "J(q)^T f",
        }),
        values: |d| d.tool_force_torque.clone(),
    },
    Output {
        name: "com_force_torque",
        doc: "Joint torques `sum_k Jv_k(q)^T f_k` of one force per link, each applied at \
              that link's centre of mass.",
        inputs: &[Input::Q, Input::LinkForces],
        result: &[TORQUES],
        eval_key: None,
        printing: None,
        values: |d| d.com_force_torque.clone(),
    },
    Output {
        name: "joint_friction",
        doc: "The drive trains' friction at the joints, taken from the motion (a drive must \
              supply `tau` plus this): `F_v qd + F_c qd / sqrt(qd^2 + v_s^2)`, viscous plus a \
              smooth Coulomb term (99.5 % of `F_c` at `10 v_s`); zero for joints without a \
              drive train.",
        inputs: &[Input::Qd],
        result: &[TORQUES],
        eval_key: Some("friction"),
        printing: Some(Printing {
            title: "joint friction of the drive trains",
            key: "friction",
            prefix: "Ff",
            latex: "\\tau_f(\\dot q)",
        }),
        values: |d| d.joint_friction.clone(),
    },
    Output {
        name: "regressor",
        doc: "The regressor `Y(q, qd, qdd)`, n x 13n: `Y pi = tau + friction` \
              (`inverse_dynamics` plus `joint_friction`) for the standard parameters `pi` \
              (`parameters()`), in which the dynamics are linear. Column `13 k + p` is link \
              `k`'s parameter `p`: `XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M, IA, FV, FC`.",
        inputs: &[Input::Q, Input::Qd, Input::Qdd],
        result: &[Part {
            shape: Shape::Matrix(Dim::Joints, Dim::Parameters),
            units: "joint torque (force) per unit of each parameter",
        }],
        eval_key: Some("regressor"),
        printing: None,
        values: |d| flat(&d.regressor),
    },
    Output {
        name: "parameters",
        doc: "The model's standard parameters `pi`, the unknowns of `regressor`.",
        inputs: &[],
        result: &[Part {
            shape: Shape::Vector(Dim::Parameters),
            units: PARAMETERS_DOC,
        }],
        eval_key: Some("parameters"),
        printing: None,
        values: |d| d.parameter_values.clone(),
    },
    Output {
        name: "base_regressor",
        doc: "The base regressor `Y_B(q, qd, qdd)`, n x b: the columns of `regressor` that \
              are independent of the columns before them, so that `Y_B beta = tau + \
              friction` for the base parameters `beta = base_parameters(pi)`; the identifiable \
              form of the dynamics.",
        inputs: &[Input::Q, Input::Qd, Input::Qdd],
        result: &[Part {
            shape: Shape::Matrix(Dim::Joints, Dim::BaseParameters),
            units: "joint torque (force) per unit of each base parameter",
        }],
        eval_key: Some("base_regressor"),
        printing: None,
        values: |d| flat(&d.base_regressor),
    },
    Output {
        name: "base_parameters",
        doc: "The base parameters `beta` of standard parameters `pi`: each the parameter of \
              one column of `base_regressor` plus the dependent columns' parameters merged into \
              it.",
        inputs: &[Input::Parameters],
        result: &[Part {
            shape: Shape::Vector(Dim::BaseParameters),
            units: "those of the first standard parameter in each",
        }],
        eval_key: Some("base_parameters"),
        printing: Some(Printing {
            title: "base parameters (combinations of the standard parameters)",
            key: "base_parameters",
            prefix: "beta",
            latex: "\\beta",
        }),
        values: |d| d.base_parameters.clone(),
    },
];

/// What the standard parameters `pi` hold, for generated docs.
const PARAMETERS_DOC: &str =
    "the standard parameters, per link base to tip `XX, XY, XZ, YY, YZ, ZZ` \
     (inertia about the link frame's origin, kg m^2), `MX, MY, MZ` (first moment, kg m), `M` \
     (mass, kg), `IA` (armature, kg m^2), `FV` (viscous friction, N m s/rad), `FC` (Coulomb \
     friction, N m); N, kg and N s/m for prismatic joints";

/// The output named `name`.
pub fn output(name: &str) -> Option<&'static Output> {
    OUTPUTS.iter().find(|o| o.name == name)
}
