//! Renders derived equations as text, LaTeX or JSON, one entry per matrix element.

use std::fmt::Write as _;

use fcm_symbolic::simplify::format_poly;
use fcm_symbolic::{Arena, Derivation, Id, Node, Poly, Simplifier};
use serde_json::{json, Value};

/// Output format of `fcm derive`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// One `name = expression` line per element.
    Text,
    /// An `align*` environment.
    Latex,
    /// A JSON object of expression strings.
    Json,
}

/// One named scalar equation, e.g. `M[1,2]`.
#[derive(Clone, Debug)]
pub struct Entry {
    /// Its name (1-based indices, as in the paper).
    pub name: String,
    /// The expression.
    pub id: Id,
}

/// The groups of equations `fcm derive` prints, in order.
pub fn entries(d: &Derivation) -> Vec<(&'static str, Vec<Entry>)> {
    let n = d.dof;
    let matrix = |prefix: &str, m: &[Vec<Id>]| -> Vec<Entry> {
        let mut out = Vec::new();
        for (i, row) in m.iter().enumerate() {
            for (j, &id) in row.iter().enumerate() {
                out.push(Entry {
                    name: format!("{prefix}[{},{}]", i + 1, j + 1),
                    id,
                });
            }
        }
        out
    };
    let vector = |prefix: &str, v: &[Id]| -> Vec<Entry> {
        v.iter()
            .enumerate()
            .map(|(i, &id)| Entry {
                name: format!("{prefix}[{}]", i + 1),
                id,
            })
            .collect()
    };
    let _ = n;
    vec![
        ("inertia matrix M(q)", matrix("M", &d.mass_matrix)),
        (
            "Coriolis matrix C(q, qd) (Christoffel)",
            matrix("C", &d.coriolis_matrix),
        ),
        ("gravity G(q) = dP/dq", vector("G", &d.gravity)),
        (
            "inverse dynamics tau = M qdd + C qd + G",
            vector("tau", &d.inverse_dynamics),
        ),
        ("tool position (base frame)", vector("p", &d.tool_position)),
        ("tool axis (base frame)", vector("z", &d.tool_axis)),
        ("tool Jacobian J(q)", matrix("J", &d.tool_jacobian)),
        (
            "torque of a tool force J^T f",
            vector("JTf", &d.tool_force_torque),
        ),
    ]
}

/// The expanded polynomial of an expression, if small enough to print expanded.
fn expanded(arena: &mut Arena, simp: &mut Simplifier, id: Id) -> Option<Poly> {
    simp.polynomial(arena, id).filter(|p| p.len() <= 64)
}

/// Text: a comment header, then `name = expression` per element.
pub fn text(d: &Derivation, header: &str) -> String {
    let mut arena = d.arena.clone();
    let mut simp = Simplifier::new();
    let mut out = String::new();
    for line in header.lines() {
        let _ = writeln!(out, "# {line}");
    }
    let _ = writeln!(out, "# sK = sin(qK), cK = cos(qK); SI units");
    for (title, group) in entries(d) {
        let _ = writeln!(out, "\n# {title}");
        let mut rest: Vec<Entry> = Vec::new();
        for e in group {
            match expanded(&mut arena, &mut simp, e.id) {
                Some(p) => {
                    let _ = writeln!(out, "{} = {}", e.name, format_poly(&arena, &p));
                }
                None => rest.push(e),
            }
        }
        // entries too large to expand: shared subexpressions named once per group
        if !rest.is_empty() {
            let ids: Vec<Id> = rest.iter().map(|e| e.id).collect();
            let (defs, bodies) = arena.format_shared(&ids);
            for (name, body) in defs {
                let _ = writeln!(out, "  {name} = {body}");
            }
            for (e, body) in rest.iter().zip(bodies) {
                let _ = writeln!(out, "{} = {}", e.name, body);
            }
        }
    }
    out
}

fn latex_symbol(name: &str) -> String {
    let split = name
        .find(|c: char| c.is_ascii_digit())
        .unwrap_or(name.len());
    let (base, index) = name.split_at(split);
    let base = match base {
        "q" => "q".to_string(),
        "qd" => "\\dot{q}".to_string(),
        "qdd" => "\\ddot{q}".to_string(),
        "fx" | "fy" | "fz" => return format!("f_{}", &name[1..]),
        b if b.starts_with('I') && b.len() == 3 => {
            return format!("I_{{{},{index}}}", &b[1..]);
        }
        b if b.starts_with('r') && b.len() == 2 => {
            return format!("r_{{{},{index}}}", &b[1..]);
        }
        b => b.to_string(),
    };
    if index.is_empty() {
        base
    } else {
        format!("{base}_{{{index}}}")
    }
}

fn latex_atom(arena: &Arena, id: Id) -> String {
    match arena.node(id) {
        Node::Var(v) => latex_symbol(arena.symbol_name(*v)),
        Node::Sin(x) | Node::Cos(x) => {
            let letter = if matches!(arena.node(id), Node::Sin(_)) {
                "s"
            } else {
                "c"
            };
            match arena.node(*x) {
                Node::Var(v) => {
                    let name = arena.symbol_name(*v);
                    format!("{letter}_{{{}}}", name.trim_start_matches('q'))
                }
                _ => format!(
                    "\\{}\\left({}\\right)",
                    if letter == "s" { "sin" } else { "cos" },
                    latex_expr(arena, *x)
                ),
            }
        }
        _ => format!("\\left({}\\right)", latex_expr(arena, id)),
    }
}

fn latex_expr(arena: &Arena, id: Id) -> String {
    // Non-polynomial leftovers are rare in printed equations; fall back to plain text.
    arena.display_short(id).to_string().replace('*', " ")
}

fn latex_poly(arena: &Arena, p: &Poly) -> String {
    if p.is_zero() {
        return "0".to_string();
    }
    let mut terms: Vec<_> = p.terms().collect();
    terms.sort_by_key(|(m, _)| std::cmp::Reverse(fcm_symbolic::simplify::degree(m)));
    let mut out = String::new();
    for (i, (m, c)) in terms.into_iter().enumerate() {
        let neg = c.is_negative();
        let mag = c.abs();
        out.push_str(match (i, neg) {
            (0, true) => "-",
            (0, false) => "",
            (_, true) => " - ",
            (_, false) => " + ",
        });
        if m.is_empty() || !mag.is_one() {
            let _ = write!(out, "{mag}");
            if !m.is_empty() {
                out.push(' ');
            }
        }
        let atoms: Vec<String> = m
            .iter()
            .map(|&(a, e)| {
                let s = latex_atom(arena, a);
                if e == 1 {
                    s
                } else {
                    format!("{s}^{{{e}}}")
                }
            })
            .collect();
        out.push_str(&atoms.join(" "));
    }
    out
}

/// LaTeX: an `align*` environment.
pub fn latex(d: &Derivation) -> String {
    let mut arena = d.arena.clone();
    let mut simp = Simplifier::new();
    let mut out = String::from("\\begin{align*}\n");
    for (_, group) in entries(d) {
        for e in group {
            let body = match expanded(&mut arena, &mut simp, e.id) {
                Some(p) => latex_poly(&arena, &p),
                None => latex_expr(&arena, e.id),
            };
            let name = e.name.replace('[', "_{").replace(']', "}");
            let _ = writeln!(out, "{name} &= {body} \\\\");
        }
    }
    out.push_str("\\end{align*}\n");
    out
}

/// JSON: `{"M": [["..", ..], ..], "C": .., "G": [..], ...}` of expression strings.
pub fn json(d: &Derivation, model: &str) -> Value {
    let mut arena = d.arena.clone();
    let mut simp = Simplifier::new();
    let mut render = |id: Id| -> Value {
        let s = match expanded(&mut arena, &mut simp, id) {
            Some(p) => format_poly(&arena, &p),
            None => arena.display_short(id).to_string(),
        };
        Value::String(s)
    };
    let mut mat = |m: &[Vec<Id>]| -> Value {
        Value::Array(
            m.iter()
                .map(|row| Value::Array(row.iter().map(|&id| render(id)).collect()))
                .collect(),
        )
    };
    let m = mat(&d.mass_matrix);
    let c = mat(&d.coriolis_matrix);
    let j = mat(&d.tool_jacobian);
    let as_rows = |v: &[Id]| vec![v.to_vec()];
    let row = |x: Value| match x {
        Value::Array(mut rows) if rows.len() == 1 => rows.swap_remove(0),
        other => other,
    };
    let g = row(mat(&as_rows(&d.gravity)));
    let tau = row(mat(&as_rows(&d.inverse_dynamics)));
    let p = row(mat(&as_rows(&d.tool_position)));
    let z = row(mat(&as_rows(&d.tool_axis)));
    let jtf = row(mat(&as_rows(&d.tool_force_torque)));
    json!({
        "model": model,
        "dof": d.dof,
        "notation": "sK = sin(qK), cK = cos(qK); SI units",
        "M": m,
        "C": c,
        "G": g,
        "tau": tau,
        "tool_position": p,
        "tool_axis": z,
        "tool_jacobian": j,
        "tool_force_torque": jtf,
    })
}
