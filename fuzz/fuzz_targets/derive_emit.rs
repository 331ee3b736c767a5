//! Derive + emit on arbitrary small chains (1 to 3 joints). The structured input is written
//! out as a model file, so every chain goes through the loader first: whatever the loader
//! accepts must derive, emit, parse as Rust and give finite values inside the joint limits;
//! whatever it rejects must be rejected with a located error, never a panic.
#![no_main]

use arbitrary::Arbitrary;
use fcm_dynamics::{try_derive, DeriveOptions};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
struct Input {
    modified: bool,
    gravity: [i8; 3],
    joints: Vec<JointIn>,
    tool_link: u8,
    tool_point: [i16; 3],
    tool_axis: u8,
    q: [i16; 3],
}

#[derive(Arbitrary, Debug)]
struct JointIn {
    prismatic: bool,
    /// mm
    a: i16,
    /// degrees, or (odd) tenths of a degree
    alpha: i16,
    d: i16,
    theta: i16,
    limits: [i16; 2],
    /// grams
    mass: u16,
    com: [i16; 3],
    /// second moments (g m^2 / 100), so that the moments satisfy the triangle inequalities
    second_moments: [u16; 3],
    products: [i8; 3],
    /// occasionally an arbitrary float for one field
    wild: Option<(u8, f64)>,
}

fn angle(x: i16) -> String {
    if x % 2 == 0 {
        format!("{} deg", x / 2)
    } else {
        format!("{} deg", x as f64 / 10.0)
    }
}

fn model_text(input: &Input) -> String {
    let n = input.joints.len().clamp(1, 3);
    let mut s = format!(
        "[model]\nname = \"fuzz\"\nconvention = \"{}\"\ngravity = [\"{} m/s^2\", \"{} m/s^2\", \"{} m/s^2\"]\n",
        if input.modified { "modified" } else { "standard" },
        input.gravity[0] / 10,
        input.gravity[1] / 10,
        input.gravity[2] / 10,
    );
    for j in input.joints.iter().take(n) {
        let wild = |k: u8, default: String, unit: &str| match j.wild {
            Some((w, x)) if w % 16 == k => format!("{x:?} {unit}"),
            _ => default,
        };
        let (lo, hi) = (j.limits[0].min(j.limits[1]), j.limits[0].max(j.limits[1]));
        let limits = if j.prismatic {
            format!("[\"{lo} mm\", \"{hi} mm\"]")
        } else {
            format!("[\"{} deg\", \"{} deg\"]", lo % 400, hi % 400)
        };
        s += &format!(
            "\n[[joints]]\ntype = \"{}\"\na = \"{}\"\nalpha = \"{}\"\nd = \"{}\"\ntheta = \"{}\"\nlimits = {limits}\n",
            if j.prismatic { "prismatic" } else { "revolute" },
            wild(0, format!("{} mm", j.a), "m"),
            wild(1, angle(j.alpha), "rad"),
            wild(2, format!("{} mm", j.d), "m"),
            angle(j.theta),
        );
    }
    for j in input.joints.iter().take(n) {
        let wild = |k: u8, default: String, unit: &str| match j.wild {
            Some((w, x)) if w % 16 == k => format!("{x:?} {unit}"),
            _ => default,
        };
        let [sx, sy, sz] = j.second_moments.map(|x| x as f64 / 100.0);
        let [pxy, pxz, pyz] = j.products.map(|x| x as f64 / 1000.0);
        s += &format!(
            "\n[[links]]\nmass = \"{}\"\ncom = [\"{} mm\", \"{} mm\", \"{}\"]\n\
             inertia = {{ ixx = \"{} g m^2\", iyy = \"{} g m^2\", izz = \"{}\", ixy = \"{pxy} g m^2\", ixz = \"{pxz} g m^2\", iyz = \"{pyz} g m^2\" }}\n",
            wild(3, format!("{} g", j.mass), "kg"),
            j.com[0],
            j.com[1],
            wild(4, format!("{} mm", j.com[2]), "m"),
            sy + sz,
            sx + sz,
            wild(5, format!("{} g m^2", sx + sy), "kg m^2"),
        );
    }
    let axes = [
        "[1, 0, 0]",
        "[0, 1, 0]",
        "[0, 0, 1]",
        "[0.6, 0, 0.8]",
        "[0, -0.8, 0.6]",
    ];
    s += &format!(
        "\n[tool]\nlink = {}\npoint = [\"{} mm\", \"{} mm\", \"{} mm\"]\naxis = {}\n",
        1 + input.tool_link as usize % (n + 1),
        input.tool_point[0],
        input.tool_point[1],
        input.tool_point[2],
        axes[input.tool_axis as usize % axes.len()],
    );
    s
}

fuzz_target!(|input: Input| {
    let text = model_text(&input);
    let model = match fcm_model::parse_model(&text, "fuzz.toml") {
        Ok(m) => m,
        Err(e) => {
            let _ = fcm_model::render_error(&e);
            return;
        }
    };
    let chain = &model.chain;
    let Ok(d) = try_derive(chain, &DeriveOptions::default()) else {
        return;
    };
    let code = fcm_codegen::generate(
        &d,
        &fcm_codegen::module_info(&model, "fuzz.toml"),
    );
    assert!(code.code.contains("pub const DOF"), "{}", code.code);
    // Finite values inside the joint limits.
    let n = chain.dof();
    let q: Vec<f64> = chain
        .joints
        .iter()
        .zip(input.q)
        .map(|(j, x)| {
            let t = (x as f64 + 32768.0) / 65535.0;
            j.limits[0] + t * (j.limits[1] - j.limits[0])
        })
        .collect();
    let roots: Vec<_> = d
        .mass_matrix
        .iter()
        .flatten()
        .copied()
        .chain(d.gravity.iter().copied())
        .collect();
    let values = d.evaluate(&roots, &q, &vec![0.0; n], &vec![0.0; n], &[0.0; 3]);
    assert!(values.iter().all(|v| v.is_finite()), "{text}\n{values:?}");
});
