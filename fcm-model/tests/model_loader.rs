//! The model loader: the paper's model loads exactly; every kind of mistake is reported with
//! the field path and the right line.
//!
//! The paper's numbers and the edits that must be rejected are checked on the frozen copy
//! `tests/models/fcm_paper.toml`, never on `models/fcm.toml`, the model a user edits (which
//! is only checked to load: `FCM_MODEL` names another, relative to the workspace root).

use std::path::PathBuf;

use fcm_model::Number;
use fcm_model::{load_model, parse_model, ModelError, MAX_JOINTS};
use fcm_model::{Angle, Convention, JointKind};

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path)
}

/// The frozen copy of the paper's model.
const PAPER_MODEL: &str = "tests/models/fcm_paper.toml";

fn fcm_text() -> String {
    std::fs::read_to_string(repo(PAPER_MODEL)).unwrap()
}

/// 1-based line of the first line containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("`{needle}` not in the text"))
        + 1
}

/// Replaces the only occurrence of `from` in the paper's model and parses the result.
fn fcm_with(from: &str, to: &str) -> (String, ModelError) {
    let text = fcm_text();
    assert_eq!(text.matches(from).count(), 1, "`{from}` must occur once");
    let text = text.replacen(from, to, 1);
    let err = parse_model(&text, "fcm.toml").expect_err("the edit must be rejected");
    (text, err)
}

fn assert_error(err: &ModelError, line: usize, field: &str, message_part: &str) {
    assert_eq!(err.file, "fcm.toml");
    assert_eq!(err.field, field, "{err}");
    assert_eq!(err.line, line, "{err}");
    assert!(
        err.message.contains(message_part),
        "message {:?} lacks {message_part:?}",
        err.message
    );
    // Display is the one rendering: reason, location, the line with carets labelled with
    // the field
    let shown = err.to_string();
    assert_eq!(shown, fcm_model::render_error(err).trim_end());
    assert!(shown.starts_with("error: "), "{shown}");
    let location = format!("--> fcm.toml:{line}:{}\n", err.column);
    assert!(shown.contains(&location), "{shown}");
    assert!(
        shown.contains(&format!("^ {field}"))
            || shown.contains(&format!("^... {field}"))
            || field.is_empty(),
        "{shown}"
    );
}

#[test]
fn paper_model_is_exact() {
    let model = load_model(&repo(PAPER_MODEL)).unwrap();
    assert!(model.warnings.is_empty(), "{:?}", model.warnings);
    let c = &model.chain;
    assert_eq!(c.name, "fcm");
    assert_eq!(c.convention, Convention::Standard);
    assert_eq!(c.dof(), 2);
    let (j1, j2) = (&c.joints[0], &c.joints[1]);
    assert_eq!(j1.kind, JointKind::Revolute);
    assert_eq!(j1.a, Number::ratio(1, 10));
    assert_eq!(j1.d, Number::ratio(28281, 100_000));
    assert_eq!(j1.alpha, Angle::Degrees(Number::int(90)));
    assert_eq!(j1.alpha.cos_sin(), (Number::ZERO, Number::ONE));
    assert_eq!(j2.a, Number::ratio(6889, 25000));
    assert_eq!(j2.alpha, Angle::Degrees(Number::ZERO));
    assert_eq!(j1.limits[0], 0.0);
    assert!((j1.limits[1] - 2.0 * std::f64::consts::PI).abs() < 1e-15);
    assert!((j2.limits[0] + 10f64.to_radians()).abs() < 1e-15);
    assert_eq!(c.links[0].mass, Number::ratio(755, 100));
    assert_eq!(c.links[1].mass, Number::ratio(406, 100));
    assert_eq!(
        c.links[0].com,
        [
            Number::ZERO,
            Number::ratio(-141405, 1_000_000),
            Number::ZERO
        ]
    );
    assert_eq!(
        c.links[1].com,
        [Number::ratio(-13778, 100_000), Number::ZERO, Number::ZERO]
    );
    assert_eq!(c.links[0].inertia[0][0], Number::ratio(5, 100));
    assert_eq!(c.links[1].inertia[2][2], Number::ratio(15, 1000));
    assert!(c.links[1].inertia[0][1].is_zero());
    assert_eq!(
        c.gravity,
        [Number::ZERO, Number::ZERO, Number::ratio(-981, 100)]
    );
    assert_eq!(c.tool.link, 1);
    assert_eq!(c.tool.axis, [Number::ONE, Number::ZERO, Number::ZERO]);
}

/// The jet and the gains describe an experiment, not the robot: a model file that still has
/// them is refused where they are written, saying which scenario-file tables they now are.
#[test]
fn old_jet_and_control_tables_say_where_they_moved() {
    let jet = "\n[jet]\ndensity = \"1000 kg/m^3\"\nnozzle_diameter = \"7 cm\"\nexit_velocity = \"14 m/s\"\n";
    let control = "\n[control.pd]\nkp = [90000, 90000]\nkd = [600, 600]\n\n[control.smc]\nlambda = [800, 800]\nk = [500, 400]\nphi = [1, 1]\n";
    for (extra, field, wants) in [
        (jet, "jet", &["`[jet]`", "scenario file", "as `[jet]`"][..]),
        (
            control,
            "control",
            &[
                "`[control.pd]` as `[gains.pd]`",
                "`[control.smc]` as `[gains.smc]`",
            ],
        ),
    ] {
        let text = format!("{}{extra}", fcm_text());
        let err = parse_model(&text, "fcm.toml").expect_err("an old table must be rejected");
        let header = 1 + text
            .lines()
            .position(|l| l.starts_with(&format!("[{field}")))
            .unwrap();
        assert_error(&err, header, field, "no longer belongs in a model file");
        assert_eq!(err.column, 2, "{err}");
        for w in wants {
            assert!(err.message.contains(w), "{err} lacks {w}");
        }
    }
}

#[test]
fn the_users_model_loads() {
    let path = match std::env::var_os("FCM_MODEL") {
        Some(p) => repo("").join(PathBuf::from(p)),
        None => repo("models/fcm.toml"),
    };
    let model = load_model(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(model.chain.dof() >= 1);
}

#[test]
fn test_models_load() {
    let m = load_model(&repo("tests/models/rrr_modified.toml")).unwrap();
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    assert_eq!(m.chain.convention, Convention::Modified);
    assert_eq!(m.chain.dof(), 3);
    assert_eq!(m.chain.links[2].mass, Number::ratio(5, 4));
    assert_eq!(m.chain.links[2].inertia[0][1], Number::ratio(25, 10_000));
    assert_eq!(m.chain.joints[2].theta, Angle::Radians(0.25));

    let m = load_model(&repo("tests/models/stanford_like.toml")).unwrap();
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    let boom = &m.chain.joints[2];
    assert_eq!(boom.kind, JointKind::Prismatic);
    assert_eq!(boom.d, Number::ratio(3, 10));
    assert_eq!(boom.limits, [0.0, 0.6]);
    assert_eq!(m.chain.joints[0].theta, Angle::ZERO);
    assert_eq!(m.chain.tool.link, 3);
    assert_eq!(m.chain.links[3].inertia[1][1], Number::ratio(1, 1000));
    assert_eq!(m.chain.links[3].inertia[2][0], Number::ratio(-5, 100_000));
}

#[test]
fn unknown_field() {
    let (text, err) = fcm_with("mass = \"4.06 kg\"", "mass = \"4.06 kg\"\ncolour = \"red\"");
    assert_error(
        &err,
        line_of(&text, "colour"),
        "links[1].colour",
        "unknown field `colour`",
    );
    assert_eq!(err.column, 1);
    let (text, err) = fcm_with(
        "ixy = \"0 kg m^2\", ixz = \"0 kg m^2\", iyz = \"0 kg m^2\" }   # Table 3, link 2",
        "ixy = \"0 kg m^2\", ixz = \"0 kg m^2\", iyz = \"0 kg m^2\", iyx = \"0 kg m^2\" }",
    );
    assert_error(
        &err,
        line_of(&text, "iyx"),
        "links[1].inertia.iyx",
        "unknown field `iyx`",
    );
    let (text, err) = fcm_with("[tool]", "[water]\nx = 1\n\n[tool]");
    assert_error(
        &err,
        line_of(&text, "[water]"),
        "water",
        "unknown field `water`",
    );
}

#[test]
fn missing_field() {
    let (text, err) = fcm_with("mass = \"7.55 kg\"", "");
    // Reported at the header of the table it is missing from.
    let header = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with("[[links]]"))
        .map(|(i, _)| i + 1)
        .next()
        .unwrap();
    assert_error(
        &err,
        header,
        "links[0]",
        "missing field `mass` in `links[0]`",
    );
    let (_, err) = fcm_with("[tool]", "[toll]");
    assert_eq!(err.field, "toll");
    let text = fcm_text().replacen("[tool]\n", "", 1);
    let err = parse_model(&text, "fcm.toml").unwrap_err();
    assert!(err.message.contains("unknown field `link`"), "{err}");
}

#[test]
fn wrong_dimensions_and_units() {
    let (text, err) = fcm_with("a = \"100 mm\"", "a = \"100 kg\"");
    assert_error(
        &err,
        line_of(&text, "\"100 kg\""),
        "joints[0].a",
        "expected length (m), got mass (kg)",
    );
    let (text, err) = fcm_with("alpha = \"90 deg\"", "alpha = \"90 m\"");
    assert_error(
        &err,
        line_of(&text, "\"90 m\""),
        "joints[0].alpha",
        "expected angle (rad), got length (m)",
    );
    let (text, err) = fcm_with("d = \"282.81 mm\"", "d = 282.81");
    assert_error(
        &err,
        line_of(&text, "d = 282.81"),
        "joints[0].d",
        "missing unit",
    );
    let (text, err) = fcm_with("d = \"282.81 mm\"", "d = \"282.81\"");
    assert_error(
        &err,
        line_of(&text, "d = \"282.81\""),
        "joints[0].d",
        "missing unit, e.g. \"100 mm\"",
    );
    let (text, err) = fcm_with("\"-9.81 m/s^2\"", "\"-9.81 m/s\"");
    assert_error(
        &err,
        line_of(&text, "gravity = "),
        "model.gravity[2]",
        "expected acceleration (m/s^2), got velocity (m/s)",
    );
    let (text, err) = fcm_with("\"0.026 kg m^2\"", "\"0.026 kgm^2\"");
    assert_error(
        &err,
        line_of(&text, "kgm^2"),
        "links[1].inertia.ixx",
        "unknown unit `kgm`",
    );
}

#[test]
fn non_finite_and_malformed_numbers() {
    let (text, err) = fcm_with("mass = \"4.06 kg\"", "mass = \"NaN kg\"");
    assert_error(
        &err,
        line_of(&text, "NaN"),
        "links[1].mass",
        "not a finite number",
    );
    let (text, err) = fcm_with("mass = \"4.06 kg\"", "mass = \"4.0.6 kg\"");
    assert_error(
        &err,
        line_of(&text, "4.0.6"),
        "links[1].mass",
        "malformed number",
    );
    let (text, err) = fcm_with("axis = [1, 0, 0]", "axis = [inf, 0, 0]");
    assert_error(
        &err,
        line_of(&text, "inf"),
        "tool.axis[0]",
        "not a finite number",
    );
}

#[test]
fn negative_mass() {
    let (text, err) = fcm_with("mass = \"7.55 kg\"", "mass = \"-7.55 kg\"");
    assert_error(
        &err,
        line_of(&text, "-7.55"),
        "links[0].mass",
        "negative mass",
    );
}

#[test]
fn inertia_not_psd() {
    let (text, err) = fcm_with(
        "ixx = \"0.026 kg m^2\", iyy = \"0.015 kg m^2\", izz = \"0.015 kg m^2\", ixy = \"0 kg m^2\"",
        "ixx = \"0.026 kg m^2\", iyy = \"0.015 kg m^2\", izz = \"0.015 kg m^2\", ixy = \"0.03 kg m^2\"",
    );
    assert_error(
        &err,
        line_of(&text, "0.03 kg m^2"),
        "links[1].inertia",
        "not positive semi-definite",
    );
    let (text, err) = fcm_with(
        "izz = \"0.015 kg m^2\", ixy",
        "izz = \"-0.015 kg m^2\", ixy",
    );
    assert_error(
        &err,
        line_of(&text, "-0.015"),
        "links[1].inertia.izz",
        "izz = -0.015 kg m^2 is negative",
    );
}

#[test]
fn inertia_triangle() {
    // PSD, but ixx > iyy + izz.
    let (text, err) = fcm_with("ixx = \"0.026 kg m^2\"", "ixx = \"0.031 kg m^2\"");
    assert_error(
        &err,
        line_of(&text, "0.031"),
        "links[1].inertia.ixx",
        "triangle inequality iyy + izz >= ixx",
    );
    // Diagonal fine, but a product of inertia makes the principal moments violate it.
    let (text, err) = fcm_with(
        "ixx = \"0.050 kg m^2\", iyy = \"0.045 kg m^2\", izz = \"0.045 kg m^2\", ixy = \"0 kg m^2\", ixz = \"0 kg m^2\", iyz = \"0 kg m^2\"",
        "ixx = \"0.050 kg m^2\", iyy = \"0.030 kg m^2\", izz = \"0.030 kg m^2\", ixy = \"0 kg m^2\", ixz = \"0 kg m^2\", iyz = \"0.029 kg m^2\"",
    );
    assert_error(
        &err,
        line_of(&text, "0.029"),
        "links[0].inertia",
        "principal moments violate the triangle inequality",
    );
}

#[test]
fn limits_reversed() {
    let (text, err) = fcm_with("[\"-10 deg\", \"185 deg\"]", "[\"185 deg\", \"-10 deg\"]");
    assert_error(
        &err,
        line_of(&text, "\"185 deg\", \"-10 deg\""),
        "joints[1].limits",
        "minimum limit is greater",
    );
}

#[test]
fn tool_link_out_of_range() {
    let (text, err) = fcm_with("link = 2 ", "link = 3 ");
    assert_error(
        &err,
        line_of(&text, "link = 3"),
        "tool.link",
        "out of range",
    );
    let (_, err) = fcm_with("link = 2 ", "link = 0 ");
    assert!(err.message.contains("1..=2"), "{err}");
    let (text, err) = fcm_with("axis = [1, 0, 0]", "axis = [1, 1, 0]");
    assert_error(&err, line_of(&text, "axis ="), "tool.axis", "unit vector");
}

#[test]
fn toml_syntax_error() {
    let (text, err) = fcm_with("axis = [1, 0, 0]", "axis = [1, 0, 0");
    assert!(err.message.starts_with("TOML syntax error"), "{err}");
    assert_eq!(err.field, "");
    let line = err.line;
    assert!(line >= line_of(&text, "axis = [1, 0, 0"), "{err}");
    let (text, err) = fcm_with("name = \"pitch\"", "name = pitch");
    assert_error(
        &err,
        line_of(&text, "name = pitch"),
        "",
        "TOML syntax error",
    );
}

#[test]
fn counts() {
    // A third joint without a third link.
    let text = fcm_text();
    let extra = "[[joints]]\ntype = \"revolute\"\na = \"0 m\"\nalpha = \"0 deg\"\nd = \"0 m\"\nlimits = [\"0 deg\", \"1 deg\"]\n";
    let err = parse_model(&format!("{text}\n{extra}"), "fcm.toml").unwrap_err();
    assert_eq!(err.field, "links");
    assert!(err.message.contains("3 joints but 2 links"), "{err}");
    // Too many joints.
    let mut many = text.clone();
    for _ in 0..MAX_JOINTS {
        many.push_str(extra);
    }
    let err = parse_model(&many, "fcm.toml").unwrap_err();
    assert_eq!(err.field, "joints");
    assert!(err.message.contains("at most 32"), "{err}");
}

#[test]
fn warnings() {
    let text = fcm_text()
        .replacen("mass = \"4.06 kg\"", "mass = \"0 kg\"", 1)
        .replacen("\"-137.78 mm\"", "\"-13.778 km\"", 1);
    let m = parse_model(&text, "fcm.toml").unwrap();
    let fields: Vec<&str> = m.warnings.iter().map(|w| w.field.as_str()).collect();
    assert_eq!(fields, ["links[1].mass", "links[1].com"]);
    assert_eq!(m.warnings[0].line, line_of(&text, "mass = \"0 kg\""));
    let shown = m.warnings[1].to_string();
    assert!(shown.starts_with("warning: "), "{shown}");
    assert!(shown.contains("^ links[1].com"), "{shown}");
}

#[test]
fn io_error_and_arbitrary_input_never_panic() {
    let err = load_model(&repo("models/does-not-exist.toml")).unwrap_err();
    assert!(err.message.contains("cannot read"), "{err}");
    assert_eq!(err.line, 0);
    let _ = err.to_string();
    // Every prefix of a valid file, and a few odd inputs, give Ok or Err, never a panic.
    let text = fcm_text();
    for (i, _) in text.char_indices().step_by(7) {
        if let Err(e) = parse_model(&text[..i], "fcm.toml") {
            let _ = e.to_string();
        }
    }
    for odd in [
        "",
        "joints = 3",
        "[model]\nname = 1",
        "[[links]]\n[[links]]",
        "model = []",
        "[tool]\nlink = 99999999999999999999999",
        "\u{feff}[model]",
        "a = \"é\"\n[x",
    ] {
        if let Err(e) = parse_model(odd, "odd.toml") {
            let _ = e.to_string();
        }
    }
}
