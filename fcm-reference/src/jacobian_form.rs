//! The second route to `M`: `sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i`, written on
//! plain `[T; 3]` arrays generic over a small scalar trait, so that the same code run on dual
//! numbers gives `dM/dq_k` exactly; and the Christoffel `C` built from those derivatives.
//!
//! Shares no code with the kinematics and spatial modules.

use crate::model::{RefJoint, RefModel};
use fcm_model::{Convention, JointKind};
use nalgebra::DMatrix;
use std::ops::{Add, Mul, Neg, Sub};

/// The arithmetic the Jacobian-form mass matrix needs.
pub(crate) trait Scalar:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    fn constant(x: f64) -> Self;
    fn cos(self) -> Self;
    fn sin(self) -> Self;
}

impl Scalar for f64 {
    fn constant(x: f64) -> f64 {
        x
    }
    fn cos(self) -> f64 {
        f64::cos(self)
    }
    fn sin(self) -> f64 {
        f64::sin(self)
    }
}

/// A dual number `re + du eps`, `eps^2 = 0`, over any [`Scalar`]: `Dual<f64>` carries first
/// derivatives, `Dual<Dual<f64>>` second ones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dual<T> {
    pub(crate) re: T,
    pub(crate) du: T,
}

impl<T: Scalar> Dual<T> {
    /// `re + du eps`.
    pub(crate) fn new(re: T, du: T) -> Dual<T> {
        Dual { re, du }
    }
}

impl<T: Scalar> Add for Dual<T> {
    type Output = Dual<T>;
    fn add(self, o: Dual<T>) -> Dual<T> {
        Dual::new(self.re + o.re, self.du + o.du)
    }
}

impl<T: Scalar> Sub for Dual<T> {
    type Output = Dual<T>;
    fn sub(self, o: Dual<T>) -> Dual<T> {
        Dual::new(self.re - o.re, self.du - o.du)
    }
}

impl<T: Scalar> Mul for Dual<T> {
    type Output = Dual<T>;
    fn mul(self, o: Dual<T>) -> Dual<T> {
        Dual::new(self.re * o.re, self.re * o.du + self.du * o.re)
    }
}

impl<T: Scalar> Neg for Dual<T> {
    type Output = Dual<T>;
    fn neg(self) -> Dual<T> {
        Dual::new(-self.re, -self.du)
    }
}

impl<T: Scalar> Scalar for Dual<T> {
    fn constant(x: f64) -> Dual<T> {
        Dual::new(T::constant(x), T::constant(0.0))
    }
    fn cos(self) -> Dual<T> {
        Dual::new(self.re.cos(), -(self.re.sin() * self.du))
    }
    fn sin(self) -> Dual<T> {
        Dual::new(self.re.sin(), self.re.cos() * self.du)
    }
}

pub(crate) type V3<T> = [T; 3];
/// Row-major: `m[r][c]`.
pub(crate) type M3<T> = [[T; 3]; 3];

pub(crate) fn k<T: Scalar>(x: f64) -> T {
    T::constant(x)
}

pub(crate) fn dot<T: Scalar>(a: &V3<T>, b: &V3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn add<T: Scalar>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub<T: Scalar>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross<T: Scalar>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn mat_vec<T: Scalar>(m: &M3<T>, v: &V3<T>) -> V3<T> {
    [dot(&m[0], v), dot(&m[1], v), dot(&m[2], v)]
}

fn mat_mul<T: Scalar>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    let mut c = [[k(0.0); 3]; 3];
    for (r, row) in c.iter_mut().enumerate() {
        for (col, x) in row.iter_mut().enumerate() {
            *x = a[r][0] * b[0][col] + a[r][1] * b[1][col] + a[r][2] * b[2][col];
        }
    }
    c
}

fn transpose<T: Scalar>(a: &M3<T>) -> M3<T> {
    let mut t = *a;
    for (r, row) in t.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = a[c][r];
        }
    }
    t
}

fn column<T: Scalar>(a: &M3<T>, c: usize) -> V3<T> {
    [a[0][c], a[1][c], a[2][c]]
}

/// Orientation and origin of every D-H frame `0..=n` in the base, from explicit closed forms
/// of the joint transforms.
pub(crate) fn frames<T: Scalar>(m: &RefModel, q: &[T]) -> Vec<(M3<T>, V3<T>)> {
    let (zero, one) = (k::<T>(0.0), k::<T>(1.0));
    let mut out = vec![(
        [[one, zero, zero], [zero, one, zero], [zero, zero, one]],
        [zero; 3],
    )];
    for (j, &qi) in m.joints.iter().zip(q) {
        let (rot, pos): (M3<T>, V3<T>) = if m.convention == Convention::Urdf {
            urdf_joint(j, qi)
        } else {
            dh_joint(m.convention, j, qi)
        };
        let (r_prev, o_prev) = *out.last().expect("base frame");
        out.push((
            mat_mul(&r_prev, &rot),
            add(&o_prev, &mat_vec(&r_prev, &pos)),
        ));
    }
    out
}

/// A D-H row at `q`: its rotation and origin in the previous frame.
fn dh_joint<T: Scalar>(convention: Convention, j: &RefJoint, q: T) -> (M3<T>, V3<T>) {
    let zero = k::<T>(0.0);
    let (ct, st, d) = match j.kind {
        JointKind::Revolute => {
            let (c, s) = (q.cos(), q.sin());
            let (c0, s0) = (k::<T>(j.cos_theta), k::<T>(j.sin_theta));
            (c * c0 - s * s0, s * c0 + c * s0, k::<T>(j.d))
        }
        JointKind::Prismatic => (k(j.cos_theta), k(j.sin_theta), q + k(j.d)),
    };
    let (ca, sa, a) = (k::<T>(j.cos_alpha), k::<T>(j.sin_alpha), k::<T>(j.a));
    match convention {
        // Rz(theta) Tz(d) Tx(a) Rx(alpha)
        Convention::Standard => (
            [
                [ct, -(st * ca), st * sa],
                [st, ct * ca, -(ct * sa)],
                [zero, sa, ca],
            ],
            [a * ct, a * st, d],
        ),
        // Rx(alpha) Tx(a) Rz(theta) Tz(d)
        Convention::Modified | Convention::Urdf => (
            [
                [ct, -st, zero],
                [ca * st, ca * ct, -sa],
                [sa * st, sa * ct, ca],
            ],
            [a, -(sa * d), ca * d],
        ),
    }
}

/// A URDF-style joint at `q`: its origin, then Rodrigues' rotation
/// `c 1 + s [u]x + (1 - c) u u^T` about its axis `u`, or the translation `q u`.
fn urdf_joint<T: Scalar>(j: &RefJoint, q: T) -> (M3<T>, V3<T>) {
    let o: M3<T> = std::array::from_fn(|r| std::array::from_fn(|c| k(j.origin[r][c])));
    let p: V3<T> = std::array::from_fn(|r| k(j.origin[r][3]));
    let u: V3<T> = j.axis.map(k);
    let zero = k::<T>(0.0);
    match j.kind {
        JointKind::Revolute => {
            let (c, s) = (q.cos(), q.sin());
            let one_c = k::<T>(1.0) - c;
            let ux: M3<T> = [
                [zero, -u[2], u[1]],
                [u[2], zero, -u[0]],
                [-u[1], u[0], zero],
            ];
            let motion: M3<T> = std::array::from_fn(|r| {
                std::array::from_fn(|cc| {
                    let id = if r == cc { c } else { zero };
                    id + s * ux[r][cc] + one_c * u[r] * u[cc]
                })
            });
            (mat_mul(&o, &motion), p)
        }
        JointKind::Prismatic => {
            let slide = mat_vec(&o, &[q * u[0], q * u[1], q * u[2]]);
            (o, add(&p, &slide))
        }
    }
}

/// `M(q)` from the link Jacobians, generic over the scalar; `mass[r][c]`.
pub(crate) fn mass_matrix_generic<T: Scalar>(m: &RefModel, q: &[T]) -> Vec<Vec<T>> {
    let n = m.dof();
    let f = frames(m, q);
    // axis direction and a point on it, per joint
    let axes: Vec<(V3<T>, V3<T>)> = (0..n)
        .map(|i| {
            match m.convention {
                Convention::Standard => (column(&f[i].0, 2), f[i].1),
                Convention::Modified => (column(&f[i + 1].0, 2), f[i + 1].1),
                // the axis u of the joint frame, which the joint's own rotation keeps
                Convention::Urdf => {
                    let u = m.joints[i].axis.map(k::<T>);
                    (mat_vec(&f[i + 1].0, &u), f[i + 1].1)
                }
            }
        })
        .collect();
    let mut mass = vec![vec![k::<T>(0.0); n]; n];
    for (i, link) in m.links.iter().enumerate() {
        let (r, o) = f[i + 1];
        let com = add(
            &o,
            &mat_vec(&r, &[k(link.com.x), k(link.com.y), k(link.com.z)]),
        );
        let inertia: M3<T> =
            std::array::from_fn(|a| std::array::from_fn(|b| k(link.inertia[(a, b)])));
        let inertia_world = mat_mul(&mat_mul(&r, &inertia), &transpose(&r));
        let zero = [k::<T>(0.0); 3];
        let (jv, jw): (Vec<V3<T>>, Vec<V3<T>>) = axes
            .iter()
            .take(i + 1)
            .zip(&m.joints)
            .map(|((z, p), joint)| match joint.kind {
                JointKind::Revolute => (cross(z, &sub(&com, p)), *z),
                JointKind::Prismatic => (*z, zero),
            })
            .unzip();
        let mass_i = k::<T>(link.mass);
        for a in 0..=i {
            let iw = mat_vec(&inertia_world, &jw[a]);
            for b in 0..=i {
                mass[b][a] = mass[b][a] + mass_i * dot(&jv[b], &jv[a]) + dot(&jw[b], &iw);
            }
        }
    }
    mass
}

/// The mass matrix by a route independent of [`crba`](crate::crba): link Jacobians from
/// explicit forward kinematics, `M = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i`, plus
/// the armature on the diagonal.
///
/// # Panics
/// If `q.len() != m.dof()`.
pub fn mass_matrix_jacobians(m: &RefModel, q: &[f64]) -> DMatrix<f64> {
    m.check("q", q);
    let n = m.dof();
    let mass = mass_matrix_generic(m, q);
    DMatrix::from_fn(n, n, |r, c| {
        mass[r][c] + if r == c { m.armature[r] } else { 0.0 }
    })
}

/// `dM/dq_k` for every `k`, exact to rounding: the Jacobian-form mass matrix evaluated on dual
/// numbers seeded in `q_k`.
///
/// # Panics
/// If `q.len() != m.dof()`.
pub fn mass_matrix_derivatives(m: &RefModel, q: &[f64]) -> Vec<DMatrix<f64>> {
    m.check("q", q);
    let n = m.dof();
    (0..n)
        .map(|seed| {
            let qd: Vec<Dual<f64>> = q
                .iter()
                .enumerate()
                .map(|(i, &re)| Dual::new(re, if i == seed { 1.0 } else { 0.0 }))
                .collect();
            let mass = mass_matrix_generic(m, &qd);
            DMatrix::from_fn(n, n, |r, c| mass[r][c].du)
        })
        .collect()
}

/// The Coriolis/centrifugal matrix from the Christoffel symbols of the first kind:
/// `C[k][j] = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) qd_i`, so that
/// `Mdot - 2 C` is skew-symmetric.
///
/// # Panics
/// If a slice's length differs from `m.dof()`.
pub fn coriolis_matrix(m: &RefModel, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
    m.check("qd", qd);
    let dm = mass_matrix_derivatives(m, q);
    let n = m.dof();
    DMatrix::from_fn(n, n, |kk, j| {
        (0..n)
            .map(|i| 0.5 * (dm[i][(kk, j)] + dm[j][(kk, i)] - dm[kk][(i, j)]) * qd[i])
            .sum()
    })
}
