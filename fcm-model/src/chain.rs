//! The description of a serial chain that the derivation consumes: plain data in SI units.
//!
//! Nothing here knows about files or units; the model loader ([`crate::load_model`]) builds
//! a [`Chain`] from a TOML file, and tests build them directly.

use fcm_number::Number;

/// Which Denavit-Hartenberg convention the joint table uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Convention {
    /// Standard (distal) D-H: `T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`; joint `i` moves
    /// about or along `z_{i-1}`, and link `i` carries frame `i` at its distal end.
    Standard,
    /// Modified (proximal, Craig) D-H: `T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)`;
    /// row `i` of the table holds `a_{i-1}`, `alpha_{i-1}`, `d_i`, `theta_i`, joint `i` moves
    /// about or along `z_i`, and link `i` carries frame `i` on its joint axis.
    Modified,
}

/// Whether a joint rotates or slides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// `theta = q + theta_offset`.
    Revolute,
    /// `d = q + d_offset`.
    Prismatic,
}

/// An angle that remembers whether it was given exactly in degrees, so that multiples of
/// 90 degrees have exact sines and cosines (a twist of 90 degrees must give `cos = 0`, not
/// `6.1e-17`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Angle {
    /// An exact number of degrees.
    Degrees(Number),
    /// Radians.
    Radians(f64),
}

impl Angle {
    /// Zero.
    pub const ZERO: Angle = Angle::Degrees(Number::ZERO);

    /// The angle in radians.
    pub fn radians(&self) -> f64 {
        match self {
            Angle::Degrees(d) => d.to_f64().to_radians(),
            Angle::Radians(r) => *r,
        }
    }

    /// `(cos, sin)`, exact for multiples of 90 degrees given in degrees.
    pub fn cos_sin(&self) -> (Number, Number) {
        if let Angle::Degrees(d) = self {
            if let Some(r) = d.as_rational() {
                // multiple of 90 degrees?
                if r.denom() == 1 && r.numer() % 90 == 0 {
                    let k = (r.numer() / 90).rem_euclid(4);
                    let (c, s) = [(1, 0), (0, 1), (-1, 0), (0, -1)][k as usize];
                    return (Number::int(c), Number::int(s));
                }
            }
        }
        let x = self.radians();
        (
            Number::float(x.cos()).unwrap_or(Number::ZERO),
            Number::float(x.sin()).unwrap_or(Number::ZERO),
        )
    }
}

/// One row of the D-H table.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// A name for messages and generated docs (`"yaw"`, `"j1"`).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Link length `a` in metres (`a_{i-1}` for modified D-H).
    pub a: Number,
    /// Link twist `alpha` (`alpha_{i-1}` for modified D-H).
    pub alpha: Angle,
    /// Offset `d` in metres; for a prismatic joint, the constant added to `q`.
    pub d: Number,
    /// Angle `theta`; for a revolute joint, the constant added to `q`.
    pub theta: Angle,
    /// Joint limits `[min, max]` in rad (revolute) or m (prismatic).
    pub limits: [f64; 2],
}

/// The inertial parameters of one link, in that link's own D-H frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// A name for messages and generated docs.
    pub name: String,
    /// Mass in kg.
    pub mass: Number,
    /// Centre of mass in the link frame, m.
    pub com: [Number; 3],
    /// Inertia tensor about the centre of mass, axes parallel to the link frame, kg m^2;
    /// symmetric, `inertia[r][c]`.
    pub inertia: [[Number; 3]; 3],
}

/// A point of interest on a link (e.g. a nozzle tip or a gripper's centre) and an axis through it (e.g. the direction of a jet or an approach axis).
#[derive(Clone, Debug, PartialEq)]
pub struct Tool {
    /// Index of the link (0-based) the tool is fixed to.
    pub link: usize,
    /// The point in that link's frame, m.
    pub point: [Number; 3],
    /// A unit direction in that link's frame.
    pub axis: [Number; 3],
}

/// A serial chain: a D-H table, one link per joint, gravity and a tool.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    /// The model's name.
    pub name: String,
    /// D-H convention of `joints`.
    pub convention: Convention,
    /// Joints from base to tip.
    pub joints: Vec<Joint>,
    /// `links[i]` is moved by `joints[i]`.
    pub links: Vec<Link>,
    /// Gravitational acceleration in the base frame, m/s^2 (e.g. `[0, 0, -9.81]`).
    pub gravity: [Number; 3],
    /// The tool point on one of the links.
    pub tool: Tool,
}

impl Chain {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Number of constant angles (twists and joint offsets) that are not multiples of 90
    /// degrees: each makes the derivation's expansions larger.
    pub fn oblique_angles(&self) -> usize {
        self.joints
            .iter()
            .flat_map(|j| [j.alpha, j.theta])
            .filter(|a| !a.cos_sin().0.is_exact())
            .count()
    }
}
