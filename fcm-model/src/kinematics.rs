//! Numeric joint kinematics in `f64` (D-H rows and URDF-style frames): the one numeric
//! implementation of a joint's transform, used by the loader's checks and by the independent reference
//! (`fcm-reference`). The symbolic derivation (`fcm-dynamics`) builds its own transforms
//! from symbols and shares nothing with this module.

use crate::{Convention, Joint, JointKind};

/// A 4 x 4 homogeneous transform, row-major.
pub type Transform = [[f64; 4]; 4];

/// The identity transform.
pub const IDENTITY: Transform = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// A D-H row in `f64`: the sines and cosines of its constant angles are taken once, exactly
/// for multiples of 90 degrees given in degrees ([`crate::Angle::cos_sin`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhJoint {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Link length `a`, m.
    pub a: f64,
    /// `cos alpha`.
    pub cos_alpha: f64,
    /// `sin alpha`.
    pub sin_alpha: f64,
    /// Offset `d`, m (for a prismatic joint, added to `q`).
    pub d: f64,
    /// `cos theta` of the constant angle (for a revolute joint, its offset).
    pub cos_theta: f64,
    /// `sin theta` of the constant angle.
    pub sin_theta: f64,
    /// [`Convention::Urdf`]: the joint frame in the parent link's frame.
    pub origin: Transform,
    /// [`Convention::Urdf`]: the unit axis of motion in the joint frame (`z` for D-H).
    pub axis: [f64; 3],
}

impl DhJoint {
    /// The `f64` form of `joint`.
    pub fn new(joint: &Joint) -> DhJoint {
        let (ca, sa) = joint.alpha.cos_sin();
        let (ct, st) = joint.theta.cos_sin();
        DhJoint {
            kind: joint.kind,
            a: joint.a.to_f64(),
            cos_alpha: ca.to_f64(),
            sin_alpha: sa.to_f64(),
            d: joint.d.to_f64(),
            cos_theta: ct.to_f64(),
            sin_theta: st.to_f64(),
            origin: std::array::from_fn(|r| {
                std::array::from_fn(|c| match (r, c) {
                    (3, 3) => 1.0,
                    (3, _) => 0.0,
                    (_, 3) => joint.origin.translation[r].to_f64(),
                    _ => joint.origin.rotation[r][c].to_f64(),
                })
            }),
            axis: joint.axis.map(|x| x.to_f64()),
        }
    }

    /// `(cos theta, sin theta, d)` at joint position `q`: `theta = q + theta_0` for a
    /// revolute joint (by the angle-sum formulas, so an offset of 90 degrees stays exact),
    /// `d = q + d_0` for a prismatic one.
    pub fn variables(&self, q: f64) -> (f64, f64, f64) {
        match self.kind {
            JointKind::Revolute => {
                let (s, c) = q.sin_cos();
                (
                    c * self.cos_theta - s * self.sin_theta,
                    s * self.cos_theta + c * self.sin_theta,
                    self.d,
                )
            }
            JointKind::Prismatic => (self.cos_theta, self.sin_theta, q + self.d),
        }
    }

    /// The transform of this joint's frame in the previous one at position `q`, as the
    /// literal product of the elementary transforms: `Rz(theta) Tz(d) Tx(a) Rx(alpha)`
    /// (standard) or `Rx(alpha) Tx(a) Rz(theta) Tz(d)` (modified), or `O Motion(axis, q)`
    /// (URDF-style: Rodrigues' rotation about the axis, or a translation along it).
    pub fn transform(&self, convention: Convention, q: f64) -> Transform {
        let (ct, st, d) = self.variables(q);
        let rz = rot_z(ct, st);
        let rx = rot_x(self.cos_alpha, self.sin_alpha);
        let (tz, tx) = (translation(2, d), translation(0, self.a));
        match convention {
            Convention::Standard => mul(&mul(&mul(&rz, &tz), &tx), &rx),
            Convention::Modified => mul(&mul(&mul(&rx, &tx), &rz), &tz),
            Convention::Urdf => mul(&self.origin, &self.motion(q)),
        }
    }

    /// URDF-style motion at `q`: Rodrigues' rotation `c 1 + s [u]x + (1 - c) u u^T` about
    /// the unit axis `u`, or the translation `q u`.
    fn motion(&self, q: f64) -> Transform {
        let u = self.axis;
        let mut m = IDENTITY;
        match self.kind {
            JointKind::Revolute => {
                let (s, c) = q.sin_cos();
                let ux = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
                for (r, row) in m.iter_mut().take(3).enumerate() {
                    for (k, x) in row.iter_mut().take(3).enumerate() {
                        let id = if r == k { c } else { 0.0 };
                        *x = id + s * ux[r][k] + (1.0 - c) * u[r] * u[k];
                    }
                }
            }
            JointKind::Prismatic => {
                for (r, row) in m.iter_mut().take(3).enumerate() {
                    row[3] = q * u[r];
                }
            }
        }
        m
    }
}

/// `a b`.
pub fn mul(a: &Transform, b: &Transform) -> Transform {
    let mut c = [[0.0; 4]; 4];
    for (r, row) in c.iter_mut().enumerate() {
        for (k, x) in row.iter_mut().enumerate() {
            *x = (0..4).map(|m| a[r][m] * b[m][k]).sum();
        }
    }
    c
}

fn rot_z(c: f64, s: f64) -> Transform {
    let mut t = IDENTITY;
    (t[0][0], t[0][1], t[1][0], t[1][1]) = (c, -s, s, c);
    t
}

fn rot_x(c: f64, s: f64) -> Transform {
    let mut t = IDENTITY;
    (t[1][1], t[1][2], t[2][1], t[2][2]) = (c, -s, s, c);
    t
}

fn translation(axis: usize, x: f64) -> Transform {
    let mut t = IDENTITY;
    t[axis][3] = x;
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Angle, Number};

    /// A standard row `a = 1, alpha = 90 deg, theta = 90 deg` at `q = 0`: frame 1 sits at
    /// `(0, 1, 0)` with its `z` axis along `x0`, exactly, since the right angles are exact.
    #[test]
    fn right_angles_are_exact() {
        let joint = Joint {
            name: "j".into(),
            kind: JointKind::Revolute,
            a: Number::int(1),
            alpha: Angle::Degrees(Number::int(90)),
            d: Number::ZERO,
            theta: Angle::Degrees(Number::int(90)),
            limits: [-1.0, 1.0],
            origin: crate::Origin::IDENTITY,
            axis: Joint::Z,
        };
        let t = DhJoint::new(&joint).transform(Convention::Standard, 0.0);
        let want = [
            [0.0, 0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        for (r, row) in t.iter().enumerate() {
            for (c, x) in row.iter().enumerate() {
                assert_eq!(x.abs(), want[r][c], "{t:?}");
            }
        }
    }
}
