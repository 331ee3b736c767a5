//! The generated module: which functions a derivation becomes, the header, formatting.

use std::fmt::Write as _;

use fcm_dynamics::Derivation;
use fcm_symbolic::Id;
use quote::quote;

use crate::emit::{emit_function, Arg, Function, OpCounts, Shape};

/// Facts about the model that the generated module states as constants and in its header.
#[derive(Clone, Debug)]
pub struct ModuleInfo {
    /// How the header names the source model (a file name, never an absolute path, so the
    /// output is the same on every machine).
    pub source: String,
    /// The model's name.
    pub model_name: String,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Joint limits `[min, max]`, rad or m.
    pub joint_limits: Vec<[f64; 2]>,
    /// `true` for revolute joints.
    pub revolute: Vec<bool>,
    /// Further `f64` constants `(NAME, doc, value)` (e.g. the jet's reaction force).
    pub constants: Vec<(String, String, f64)>,
}

/// Generated Rust source and what it cost.
#[derive(Clone, Debug)]
pub struct GeneratedCode {
    /// The formatted file, header included.
    pub code: String,
    /// Operation counts per function, in emission order.
    pub counts: Vec<(String, OpCounts)>,
}

fn flat(m: &[Vec<Id>]) -> Vec<Id> {
    m.iter().flatten().copied().collect()
}

/// The functions a derivation is emitted as.
pub fn functions(d: &Derivation) -> Vec<Function> {
    let n = d.dof;
    let s = &d.symbols;
    let q = Arg {
        name: "q".into(),
        symbols: s.q.clone(),
    };
    let qd = Arg {
        name: "qd".into(),
        symbols: s.qd.clone(),
    };
    let qdd = Arg {
        name: "qdd".into(),
        symbols: s.qdd.clone(),
    };
    let f = Arg {
        name: "f".into(),
        symbols: s.force.to_vec(),
    };
    let mut mcg = flat(&d.mass_matrix);
    mcg.extend(flat(&d.coriolis_matrix));
    mcg.extend(d.gravity.iter().copied());
    vec![
        Function {
            name: "mass_matrix".into(),
            doc: "Joint-space inertia matrix `M(q)` (symmetric positive definite), kg m^2 \
                  (or kg for prismatic rows and columns)."
                .into(),
            args: vec![q.clone()],
            shape: Shape::Matrix(n, n),
            outputs: flat(&d.mass_matrix),
        },
        Function {
            name: "coriolis_matrix".into(),
            doc: "Coriolis and centrifugal matrix `C(q, qd)` from the Christoffel symbols of \
                  `M`, so that `Mdot - 2 C` is skew-symmetric."
                .into(),
            args: vec![q.clone(), qd.clone()],
            shape: Shape::Matrix(n, n),
            outputs: flat(&d.coriolis_matrix),
        },
        Function {
            name: "coriolis_torque".into(),
            doc: "Coriolis and centrifugal torques `C(q, qd) qd`.".into(),
            args: vec![q.clone(), qd.clone()],
            shape: Shape::Vector(n),
            outputs: d.coriolis_torque.clone(),
        },
        Function {
            name: "gravity".into(),
            doc: "Gravity torques `G(q) = dP/dq`, N m (or N for prismatic joints).".into(),
            args: vec![q.clone()],
            shape: Shape::Vector(n),
            outputs: d.gravity.clone(),
        },
        Function {
            name: "potential_energy".into(),
            doc: "Potential energy `P(q) = -sum_i m_i g . p_ci`, J (zero at the base origin)."
                .into(),
            args: vec![q.clone()],
            shape: Shape::Vector(1),
            outputs: vec![d.potential_energy],
        },
        Function {
            name: "mass_coriolis_gravity".into(),
            doc: "`(M(q), C(q, qd), G(q))` in one call, sharing subexpressions.".into(),
            args: vec![q.clone(), qd.clone()],
            shape: Shape::Tuple(vec![
                Shape::Matrix(n, n),
                Shape::Matrix(n, n),
                Shape::Vector(n),
            ]),
            outputs: mcg,
        },
        Function {
            name: "mass_matrix_and_bias".into(),
            doc: "`(M(q), C(q, qd) qd + G(q))` in one call: what forward dynamics and \
                  computed-torque control need."
                .into(),
            args: vec![q.clone(), qd.clone()],
            shape: Shape::Tuple(vec![Shape::Matrix(n, n), Shape::Vector(n)]),
            outputs: {
                let mut v = flat(&d.mass_matrix);
                v.extend(d.bias.iter().copied());
                v
            },
        },
        Function {
            name: "inverse_dynamics".into(),
            doc: "Joint torques `tau = M(q) qdd + C(q, qd) qd + G(q)`, fused.".into(),
            args: vec![q.clone(), qd.clone(), qdd.clone()],
            shape: Shape::Vector(n),
            outputs: d.inverse_dynamics.clone(),
        },
        Function {
            name: "tool_position".into(),
            doc: "Position of the tool point (nozzle tip) in the base frame, m.".into(),
            args: vec![q.clone()],
            shape: Shape::Vector(3),
            outputs: d.tool_position.to_vec(),
        },
        Function {
            name: "tool_axis".into(),
            doc: "Unit tool axis (jet direction) in the base frame.".into(),
            args: vec![q.clone()],
            shape: Shape::Vector(3),
            outputs: d.tool_axis.to_vec(),
        },
        Function {
            name: "tool_jacobian".into(),
            doc: "Linear Jacobian of the tool point, 3 x n: `v_tool = J(q) qd`.".into(),
            args: vec![q.clone()],
            shape: Shape::Matrix(3, n),
            outputs: flat(&d.tool_jacobian),
        },
        Function {
            name: "tool_force_torque".into(),
            doc: "Joint torques `J(q)^T f` of a force `f` (base frame, N) applied at the \
                  tool point."
                .into(),
            args: vec![q.clone(), f],
            shape: Shape::Vector(n),
            outputs: d.tool_force_torque.clone(),
        },
        Function {
            name: "com_force_torque".into(),
            doc: "Joint torques `sum_k Jv_k(q)^T f_k` of one force per link (base frame, N), \
                  `f[k]` applied at link `k`'s centre of mass."
                .into(),
            args: vec![
                q,
                Arg {
                    name: "f".into(),
                    symbols: s.link_forces.iter().flatten().copied().collect(),
                },
            ],
            shape: Shape::Vector(n),
            outputs: d.com_force_torque.clone(),
        },
    ]
}

/// `text` made safe inside a `//` comment: printable ASCII is kept, everything else
/// (newlines, carriage returns, Unicode line separators, NUL, non-ASCII) and `"`, `\\` are
/// escaped as in a Rust string literal, so the comment cannot end early.
fn comment_text(text: &str) -> String {
    text.chars().flat_map(char::escape_default).collect()
}

/// Emits the whole module for `d`: constants, functions, header; formatted.
pub fn generate(d: &Derivation, info: &ModuleInfo) -> GeneratedCode {
    let n = proc_macro2::Literal::usize_unsuffixed(d.dof);
    let mut items = Vec::new();
    let model_doc = " Name of the model this module was generated from.";
    let model_name = &info.model_name;
    items.push(quote! {
        #[doc = #model_doc]
        pub const MODEL_NAME: &str = #model_name;
        /// Number of joints.
        pub const DOF: usize = #n;
    });
    let names = &info.joint_names;
    items.push(quote! {
        /// Joint names, base to tip.
        pub const JOINT_NAMES: [&str; #n] = [#(#names),*];
    });
    let limits = info.joint_limits.iter().map(|[lo, hi]| {
        let (lo, hi) = (
            proc_macro2::Literal::f64_unsuffixed(*lo),
            proc_macro2::Literal::f64_unsuffixed(*hi),
        );
        quote!([#lo, #hi])
    });
    items.push(quote! {
        /// Joint limits `[min, max]`: rad for revolute joints, m for prismatic joints.
        pub const JOINT_LIMITS: [[f64; 2]; #n] = [#(#limits),*];
    });
    let revolute = &info.revolute;
    items.push(quote! {
        /// `true` for revolute joints, `false` for prismatic joints.
        pub const JOINT_IS_REVOLUTE: [bool; #n] = [#(#revolute),*];
    });
    for (name, doc, value) in &info.constants {
        let id = proc_macro2::Ident::new(name, proc_macro2::Span::call_site());
        let lit = proc_macro2::Literal::f64_unsuffixed(*value);
        let doc = format!(" {doc}");
        items.push(quote! {
            #[doc = #doc]
            pub const #id: f64 = #lit;
        });
    }
    let mut counts = Vec::new();
    for f in functions(d) {
        let e = emit_function(&d.arena, &f);
        counts.push((f.name.clone(), e.counts));
        items.push(e.tokens);
    }
    let file: syn::File = syn::parse2(quote!(#(#items)*)).expect("emitted tokens parse");
    let body = prettyplease::unparse(&file);
    let mut code = String::new();
    let _ = writeln!(
        code,
        "// This file is @generated by fcm-codegen {} from {} (model \"{}\"). Do not edit:",
        env!("CARGO_PKG_VERSION"),
        comment_text(&info.source),
        comment_text(&info.model_name)
    );
    let _ = writeln!(
        code,
        "// change the model file and rebuild; review equation changes with `cargo insta review`."
    );
    let _ = writeln!(code, "//");
    let _ = writeln!(code, "// Operation counts per function:");
    let _ = writeln!(
        code,
        "// {:<24} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5} {:>5}",
        "function", "mul", "add", "neg", "div", "sin", "cos", "sqrt"
    );
    for (name, c) in &counts {
        let _ = writeln!(
            code,
            "// {:<24} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5} {:>5}",
            name, c.mul, c.add, c.neg, c.div, c.sin, c.cos, c.sqrt
        );
    }
    code.push('\n');
    code.push_str(&body);
    GeneratedCode { code, counts }
}
