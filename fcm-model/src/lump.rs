//! Merging fixed joints: the URDF-style chain of a file (a URDF, or a TOML model with
//! `convention = "urdf"`), where some joints are fixed, becomes a [`Chain`](crate::Chain)'s
//! moving joints and rigid bodies.
//!
//! A fixed joint's child body merges into the moving body it hangs from
//! ([`Link::absorb`], at the composed pose), and its origin composes into the next moving
//! joint's origin ([`Origin::then`]). Bodies fixed to the base before the first moving joint
//! do not move: they are dropped, and their origins compose into the first moving joint's.
//! This is Pinocchio's `buildReducedModel` at the neutral configuration; it is exact where
//! the inputs are exact rationals.

use fcm_number::{Number, Rational};

use crate::chain::{mat_mul, mat_vec, Angle, Joint, Link, Origin};

/// One joint of a URDF-style chain and the body it moves, before fixed joints are merged.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// The joint; for a fixed joint only [`Joint::origin`] (and the name) matter.
    pub joint: Joint,
    /// `true` for a fixed joint.
    pub fixed: bool,
    /// The child body, in its own frame (the joint frame).
    pub link: Link,
}

/// The chain that [`lump_fixed_joints`] makes of a sequence of [`Segment`]s.
#[derive(Clone, Debug, PartialEq)]
pub struct Lumped {
    /// The moving joints, base to tip, with the fixed origins before each composed in.
    pub joints: Vec<Joint>,
    /// `links[i]` is moved by `joints[i]`: its own body and every body fixed to it.
    pub links: Vec<Link>,
    /// `moving[i]` is the index of the segment of `joints[i]`.
    pub moving: Vec<usize>,
    /// For each segment, where its body's frame ended up: the index of the chain link it
    /// moves with and its pose in that link's frame, or `None` for a body fixed to the base
    /// (before the first moving joint).
    pub frames: Vec<Option<(usize, Origin)>>,
}

impl Lumped {
    /// A point and a direction given in segment `segment`'s body frame, expressed in the
    /// chain link it moves with: `(link, point, direction)`, or `None` if that body is fixed
    /// to the base (or `segment` is out of range).
    pub fn place(
        &self,
        segment: usize,
        point: &[Number; 3],
        direction: &[Number; 3],
    ) -> Option<(usize, [Number; 3], [Number; 3])> {
        let (link, pose) = self.frames.get(segment)?.as_ref()?;
        let p = mat_vec(&pose.rotation, point);
        let point = [0, 1, 2].map(|i| p[i].add(pose.translation[i]));
        Some((*link, point, mat_vec(&pose.rotation, direction)))
    }
}

/// Merges the fixed joints of a URDF-style chain (see the module docs). The result may have
/// no joints (every joint fixed); the caller reports that.
pub fn lump_fixed_joints(segments: &[Segment]) -> Lumped {
    let mut out = Lumped {
        joints: Vec::new(),
        links: Vec::new(),
        moving: Vec::new(),
        frames: Vec::with_capacity(segments.len()),
    };
    // the frame of the current segment's parent, in the current moving body's frame (or the
    // base frame before the first moving joint)
    let mut pending = Origin::IDENTITY;
    for (k, s) in segments.iter().enumerate() {
        if s.fixed {
            let pose = pending.then(&s.joint.origin);
            match (out.links.len().checked_sub(1), out.links.last_mut()) {
                (Some(c), Some(body)) => {
                    *body = body.absorb(&s.link, &pose);
                    out.frames.push(Some((c, pose)));
                }
                _ => out.frames.push(None),
            }
            pending = pose;
        } else {
            let mut joint = s.joint.clone();
            joint.origin = pending.then(&s.joint.origin);
            out.frames.push(Some((out.joints.len(), Origin::IDENTITY)));
            out.joints.push(joint);
            out.links.push(s.link.clone());
            out.moving.push(k);
            pending = Origin::IDENTITY;
        }
    }
    out
}

/// The inertia tensor `R I R^T` of a body whose inertial frame has rotation `R` in the link
/// frame (URDF's `<inertial><origin rpy>`), given about the centre of mass in the inertial
/// frame.
pub fn rotate_inertia(rotation: &[[Number; 3]; 3], inertia: &[[Number; 3]; 3]) -> [[Number; 3]; 3] {
    let rt = [0, 1, 2].map(|i| [0, 1, 2].map(|j| rotation[j][i]));
    mat_mul(&mat_mul(rotation, inertia), &rt)
}

/// How far (in radians) an rpy angle may be from a multiple of `pi/2` to be taken as that
/// exact multiple ([`snap_right_angle`]).
pub const RIGHT_ANGLE_TOLERANCE: f64 = 1e-12;

/// An angle in radians as an [`Angle`]: within [`RIGHT_ANGLE_TOLERANCE`] of a multiple of
/// `pi/2` it becomes that exact multiple of 90 degrees (so that the `1.5707963267948966`
/// of URDF files gives exact zeros and ones, changing the value by less than `1e-12`),
/// otherwise it stays [`Angle::Radians`].
pub fn snap_right_angle(radians: f64) -> Angle {
    let quarter = std::f64::consts::FRAC_PI_2;
    let k = (radians / quarter).round();
    if radians.is_finite()
        && k.abs() < 1e6
        && (radians - k * quarter).abs() <= RIGHT_ANGLE_TOLERANCE
    {
        Angle::Degrees(Number::int(90 * k as i128))
    } else {
        Angle::Radians(radians)
    }
}

/// A joint axis scaled to unit length: exact when the squared length is the square of a
/// rational (coordinate axes, `[3, 4, 0]`), else in floating point. `None` for a zero (or
/// non-finite) vector.
pub fn normalise_axis(axis: &[Number; 3]) -> Option<[Number; 3]> {
    let n2 = axis.iter().fold(Number::ZERO, |acc, x| acc.add(x.mul(*x)));
    let f = n2.to_f64();
    if n2.is_zero() || !f.is_finite() {
        return None;
    }
    if n2.is_exact() && n2.is_one() {
        return Some(*axis);
    }
    if let Some(root) = n2.as_rational().and_then(exact_sqrt) {
        let inv = Number::Rational(root).recip()?;
        return Some(axis.map(|x| x.mul(inv)));
    }
    let norm = f.sqrt();
    let mut out = [Number::ZERO; 3];
    for (o, x) in out.iter_mut().zip(axis) {
        *o = Number::float(x.to_f64() / norm)?;
    }
    Some(out)
}

/// The rational square root of `r`, if it has one.
fn exact_sqrt(r: Rational) -> Option<Rational> {
    let isqrt = |n: i128| -> Option<i128> {
        if n < 0 {
            return None;
        }
        let mut s = (n as f64).sqrt() as i128;
        while s > 0 && s.checked_mul(s).is_none_or(|sq| sq > n) {
            s -= 1;
        }
        while (s + 1).checked_mul(s + 1).is_some_and(|sq| sq <= n) {
            s += 1;
        }
        (s.checked_mul(s) == Some(n)).then_some(s)
    };
    Rational::new(isqrt(r.numer())?, isqrt(r.denom())?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::JointKind;

    fn link(name: &str, mass: i128, com: [i128; 3]) -> Link {
        Link {
            name: name.into(),
            mass: Number::int(mass),
            com: com.map(Number::int),
            inertia: [[Number::ZERO; 3]; 3],
        }
    }

    fn joint(name: &str, z: i128) -> Joint {
        Joint {
            name: name.into(),
            kind: JointKind::Revolute,
            a: Number::ZERO,
            alpha: Angle::ZERO,
            d: Number::ZERO,
            theta: Angle::ZERO,
            limits: [-1.0, 1.0],
            origin: Origin::from_xyz_rpy([0, 0, z].map(Number::int), [Angle::ZERO; 3]),
            axis: Joint::Z,
        }
    }

    #[test]
    fn fixed_joints_merge_and_compose() {
        let seg = |j: Joint, fixed, l| Segment {
            joint: j,
            fixed,
            link: l,
        };
        let s = [
            seg(joint("f0", 1), true, link("plate", 5, [0, 0, 0])),
            seg(joint("j1", 2), false, link("a", 1, [0, 0, 0])),
            seg(joint("f1", 3), true, link("b", 1, [0, 0, 0])),
            seg(joint("j2", 4), false, link("c", 2, [1, 0, 0])),
        ];
        let l = lump_fixed_joints(&s);
        assert_eq!(l.joints.len(), 2);
        assert_eq!(l.moving, vec![1, 3]);
        assert_eq!(l.joints[0].origin.translation[2], Number::int(3));
        assert_eq!(l.joints[1].origin.translation[2], Number::int(7));
        assert_eq!(l.links[0].mass, Number::int(2));
        assert_eq!(l.links[0].com[2], Number::ratio(3, 2));
        assert_eq!(l.frames[0], None);
        let (c, p, _) = l.place(2, &[Number::ZERO; 3], &Joint::Z).unwrap();
        assert_eq!((c, p[2]), (0, Number::int(3)));
    }

    #[test]
    fn axes_and_angles() {
        let n = |v: [i128; 3]| normalise_axis(&v.map(Number::int));
        assert_eq!(n([0, 0, 2]), Some(Joint::Z));
        assert_eq!(n([0, 0, 0]), None);
        assert_eq!(
            n([3, 4, 0]),
            Some([Number::ratio(3, 5), Number::ratio(4, 5), Number::ZERO])
        );
        assert!(!n([1, 1, 0]).unwrap()[0].is_exact());
        assert_eq!(
            snap_right_angle(std::f64::consts::FRAC_PI_2 + 1e-13),
            Angle::Degrees(Number::int(90))
        );
        assert_eq!(
            snap_right_angle(-std::f64::consts::PI),
            Angle::Degrees(Number::int(-180))
        );
        assert_eq!(snap_right_angle(0.5), Angle::Radians(0.5));
    }
}
