//! The generated module: which functions a derivation becomes, the header, formatting.

use std::fmt::Write as _;

use fcm_dynamics::{Derivation, OUTPUTS};
use fcm_model::JointKind;
use quote::quote;

use crate::emit::{emit_function, signature, Arg, Function, OpCounts, Shape};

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
    /// Revolute or prismatic, per joint.
    pub kinds: Vec<JointKind>,
}

/// Generated Rust source and what it cost.
#[derive(Clone, Debug)]
pub struct GeneratedCode {
    /// The formatted file, header included.
    pub code: String,
    /// Operation counts per function, in emission order.
    pub counts: Vec<(String, OpCounts)>,
    /// The number of standard parameters, of base parameters, and whether the base
    /// parameters' coefficients are exact ([`fcm_dynamics::BaseParameters::exact`]).
    pub parameters: (usize, usize, bool),
}

/// The emitted shape of a registry shape.
fn shape(s: fcm_dynamics::Shape, d: &Derivation) -> Shape {
    match s {
        fcm_dynamics::Shape::Scalar => Shape::Scalar,
        fcm_dynamics::Shape::Vector(v) => Shape::Vector(v.size(d)),
        fcm_dynamics::Shape::Matrix(r, c) => Shape::Matrix(r.size(d), c.size(d)),
    }
}

/// The functions a derivation is emitted as: one per entry of [`fcm_dynamics::OUTPUTS`],
/// documented with its arguments' and result's units and layout.
pub fn functions(d: &Derivation) -> Vec<Function> {
    OUTPUTS
        .iter()
        .map(|o| {
            let args: Vec<Arg> = o
                .inputs
                .iter()
                .map(|&i| Arg {
                    name: i.name().into(),
                    symbols: i.symbols(d),
                    columns: match i.shape() {
                        fcm_dynamics::Shape::Matrix(_, c) => Some(c.size(d)),
                        _ => None,
                    },
                })
                .collect();
            let parts: Vec<Shape> = o.result.iter().map(|p| shape(p.shape, d)).collect();
            let shape = match <[Shape; 1]>::try_from(parts.clone()) {
                Ok([one]) => one,
                Err(_) => Shape::Tuple(parts),
            };
            Function {
                name: o.name.into(),
                doc: o.doc_markdown(),
                args,
                shape,
                outputs: (o.values)(d),
            }
        })
        .collect()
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
    // a continuous joint's limits are infinite
    let limit = |x: f64| {
        if x == f64::INFINITY {
            quote!(f64::INFINITY)
        } else if x == f64::NEG_INFINITY {
            quote!(f64::NEG_INFINITY)
        } else {
            let l = proc_macro2::Literal::f64_unsuffixed(x);
            quote!(#l)
        }
    };
    let limits = info.joint_limits.iter().map(|&[lo, hi]| {
        let (lo, hi) = (limit(lo), limit(hi));
        quote!([#lo, #hi])
    });
    items.push(quote! {
        /// Joint limits `[min, max]`: rad for revolute joints, m for prismatic joints.
        pub const JOINT_LIMITS: [[f64; 2]; #n] = [#(#limits),*];
    });
    let kinds = info.kinds.iter().map(|k| match k {
        JointKind::Revolute => quote!(fcm_runtime::JointKind::Revolute),
        JointKind::Prismatic => quote!(fcm_runtime::JointKind::Prismatic),
    });
    items.push(quote! {
        /// Revolute or prismatic, base to tip.
        pub const JOINT_KINDS: [fcm_runtime::JointKind; #n] = [#(#kinds),*];
    });
    let p = proc_macro2::Literal::usize_unsuffixed(d.symbols.standard_parameters.len());
    let b = proc_macro2::Literal::usize_unsuffixed(d.base.columns.len());
    let parameter_names: Vec<&str> = d
        .symbols
        .standard_parameters
        .iter()
        .map(|&(v, _)| d.arena.symbol_name(v))
        .collect();
    let columns = d
        .base
        .columns
        .iter()
        .map(|&c| proc_macro2::Literal::usize_unsuffixed(c));
    let combinations: Vec<String> = d
        .base_parameters
        .iter()
        .map(|&id| d.arena.display(id).to_string())
        .collect();
    let exact_doc = if d.base.exact {
        " The coefficients are exact."
    } else {
        " The coefficients could not be found exactly (a float constant of the model in the \
         regressor, or a coefficient too long for the exact step), so they are floating-point \
         least-squares estimates."
    };
    items.push(quote! {
        /// Number of standard parameters (`regressor`'s columns): 13 per joint.
        pub const PARAMETERS: usize = #p;
        /// The standard parameters' names, in `regressor`'s column order.
        pub const PARAMETER_NAMES: [&str; #p] = [#(#parameter_names),*];
        /// Number of base parameters (`base_regressor`'s columns).
        pub const BASE_PARAMETERS: usize = #b;
        /// The standard parameter (index into `PARAMETER_NAMES`) of each base parameter's
        /// column of `regressor`.
        pub const BASE_PARAMETER_COLUMNS: [usize; #b] = [#(#columns),*];
        /// Each base parameter as its combination of the standard parameters.
        #[doc = #exact_doc]
        pub const BASE_PARAMETER_COMBINATIONS: [&str; #b] = [#(#combinations),*];
    });
    let mut counts = Vec::new();
    let mut methods = Vec::new();
    for (f, o) in functions(d).iter().zip(OUTPUTS) {
        let e = emit_function(&d.arena, f);
        counts.push((f.name.clone(), e.counts));
        items.push(e.tokens);
        if o.is_generic() {
            methods.push(method(f));
        }
    }
    let model_doc = format!(
        " The model `{}` as a type: [`fcm_runtime::Dynamics`] over the functions of this \
         module, for code generic over robots (controllers, integrators, simulators).",
        comment_text(&info.model_name)
    );
    items.push(quote! {
        #[doc = #model_doc]
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub struct Model;

        impl fcm_runtime::Dynamics<#n> for Model {
            const NAME: &'static str = MODEL_NAME;
            const JOINT_NAMES: [&'static str; #n] = JOINT_NAMES;
            const JOINT_LIMITS: [[f64; 2]; #n] = JOINT_LIMITS;
            const JOINT_KINDS: [fcm_runtime::JointKind; #n] = JOINT_KINDS;
            #(#methods)*
        }
    });
    let use_real = quote!(
        use fcm_runtime::Real;
    );
    let file: syn::File = syn::parse2(quote!(#use_real #(#items)*)).expect("emitted tokens parse");
    let body = prettyplease::unparse(&file);
    let mut code = String::new();
    let _ = writeln!(
        code,
        "// This file is @generated by fcm-codegen {} from {} (model \"{}\"). Do not edit:",
        env!("CARGO_PKG_VERSION"),
        comment_text(&info.source),
        comment_text(&info.model_name)
    );
    let _ = writeln!(code, "// change the model file and rebuild.");
    let _ = writeln!(code, "//");
    let _ = writeln!(code, "// Operation counts per function:");
    let _ = writeln!(
        code,
        "// {:<28} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5} {:>5}",
        "function", "mul", "add", "neg", "div", "sin", "cos", "sqrt"
    );
    for (name, c) in &counts {
        let _ = writeln!(
            code,
            "// {:<28} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5} {:>5}",
            name, c.mul, c.add, c.neg, c.div, c.sin, c.cos, c.sqrt
        );
    }
    let _ = writeln!(
        code,
        "//\n// Base parameters: {} of {} standard parameters ({}).",
        d.base.columns.len(),
        d.symbols.standard_parameters.len(),
        if d.base.exact {
            "exact"
        } else {
            "floating point"
        }
    );
    code.push('\n');
    code.push_str(&body);
    GeneratedCode {
        code,
        counts,
        parameters: (
            d.symbols.standard_parameters.len(),
            d.base.columns.len(),
            d.base.exact,
        ),
    }
}

/// The trait method of `f`: the same signature with `&self`, calling the free function.
fn method(f: &Function) -> proc_macro2::TokenStream {
    let name = proc_macro2::Ident::new(&f.name, proc_macro2::Span::call_site());
    let (params, ret) = signature(f);
    let args = f
        .args
        .iter()
        .map(|a| proc_macro2::Ident::new(&a.name, proc_macro2::Span::call_site()));
    quote! {
        #[inline]
        fn #name<R: Real>(&self, #(#params),*) -> #ret {
            #name(#(#args),*)
        }
    }
}
