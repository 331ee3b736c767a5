//! How the cost grows with the number of joints: derivation + emission time and operation
//! counts of M, C, G and the inverse dynamics for a synthetic serial chain of 1 to 12 joints
//! (alternating twists, offsets in a and d, full inertia tensors, off-axis centres of mass).
//!
//! `cargo bench --bench growth` prints a Markdown table (both formulations) and writes the
//! plot `target/growth.svg`.

use std::time::Instant;

use fcm_codegen::emit::OpCounts;
use fcm_codegen::generate::{generate, ModuleInfo};
use fcm_symbolic::{
    derive, Angle, Chain, Convention, DeriveOptions, Joint, JointKind, Link, Method, Number, Tool,
};

fn num(x: &str) -> Number {
    Number::parse_decimal(x).expect("decimal")
}

/// A synthetic `n`-joint revolute arm in modified D-H.
fn chain(n: usize) -> Chain {
    let twists = [0, -90, 90, 90, -90, 90];
    let joints = (0..n)
        .map(|i| Joint {
            name: format!("j{}", i + 1),
            kind: JointKind::Revolute,
            a: num(&format!("0.{}", 1 + i % 4)),
            alpha: Angle::Degrees(Number::int(twists[i % twists.len()])),
            d: num(&format!("0.0{}", 5 + i % 3)),
            theta: Angle::ZERO,
            limits: [-3.0, 3.0],
        })
        .collect();
    let links = (0..n)
        .map(|i| {
            let m = num(&format!("{}.5", 1 + (n - i) % 4));
            let z = Number::ZERO;
            let (ixx, iyy, izz) = (num("0.031"), num("0.027"), num("0.012"));
            let (ixy, ixz, iyz) = (num("0.001"), num("-0.0007"), num("0.0004"));
            let _ = z;
            Link {
                name: format!("l{}", i + 1),
                mass: m,
                com: [num("0.021"), num("-0.013"), num("0.034")],
                inertia: [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]],
            }
        })
        .collect();
    Chain {
        name: format!("synthetic{n}"),
        convention: Convention::Modified,
        joints,
        links,
        gravity: [Number::ZERO, Number::ZERO, num("-9.81")],
        tool: Tool {
            link: n - 1,
            point: [Number::ZERO; 3],
            axis: [Number::ZERO, Number::ZERO, Number::ONE],
        },
    }
}

fn info(c: &Chain) -> ModuleInfo {
    ModuleInfo {
        source: "synthetic".into(),
        model_name: c.name.clone(),
        joint_names: c.joints.iter().map(|j| j.name.clone()).collect(),
        joint_limits: c.joints.iter().map(|j| j.limits).collect(),
        revolute: vec![true; c.dof()],
        constants: Vec::new(),
    }
}

/// Median seconds of `runs` derive + emit passes, and the op counts of the last.
fn measure(c: &Chain, method: Method, runs: usize) -> (f64, Vec<(String, OpCounts)>) {
    let options = DeriveOptions {
        method,
        ..DeriveOptions::default()
    };
    let mut times = Vec::new();
    let mut counts = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        let d = derive(c, &options);
        let g = generate(&d, &info(c));
        times.push(t.elapsed().as_secs_f64());
        counts = g.counts;
    }
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], counts)
}

/// Per formulation, `(joints, seconds, M+C+G multiplications)` points.
type Series = Vec<(Method, Vec<(usize, f64, usize)>)>;

fn mul(counts: &[(String, OpCounts)], f: &str) -> usize {
    counts
        .iter()
        .find(|(n, _)| n == f)
        .map_or(0, |(_, c)| c.mul)
}

fn main() {
    // `cargo bench` passes --bench; a filter argument selects nothing here.
    let max_lagrangian = 6; // beyond, the expanded forms take minutes
    println!(
        "| joints | method | derive + emit (s) | M mul | C mul | G mul | M+C+G mul | tau mul |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let mut series: Series = vec![
        (Method::Lagrangian, Vec::new()),
        (Method::Recursive, Vec::new()),
    ];
    for n in 1..=12 {
        for (method, points) in series.iter_mut() {
            if *method == Method::Lagrangian && n > max_lagrangian {
                continue;
            }
            let c = chain(n);
            let runs = if n <= 6 { 5 } else { 3 };
            let (t, counts) = measure(&c, *method, runs);
            let mcg = mul(&counts, "mass_coriolis_gravity");
            println!(
                "| {n} | {:?} | {t:.4} | {} | {} | {} | {mcg} | {} |",
                method,
                mul(&counts, "mass_matrix"),
                mul(&counts, "coriolis_matrix"),
                mul(&counts, "gravity"),
                mul(&counts, "inverse_dynamics"),
            );
            points.push((n, t, mcg));
        }
    }
    if let Err(e) = plot(&series) {
        eprintln!("plot not written: {e}");
    }
}

fn plot(series: &Series) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/growth.svg");
    let root = SVGBackend::new(&path, (720, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let max = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|x| x.2))
        .max()
        .unwrap_or(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(1f64..12f64, (1f64..max * 1.5).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("joints")
        .y_desc("M+C+G multiplications")
        .draw()?;
    for ((method, points), color) in series.iter().zip([RED, BLUE]) {
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|&(n, _, m)| (n as f64, m as f64)),
                color,
            ))?
            .label(format!("{method:?}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    chart.configure_series_labels().border_style(BLACK).draw()?;
    root.present()?;
    println!("\nplot: {}", path.display());
    Ok(())
}
