//! [`Dynamics`]: what every generated model implements, so that controllers, integrators
//! and simulators are written once for every robot.

use crate::Real;

/// Whether a joint rotates or slides.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// A rotation about the joint axis: position in rad, torque in N m.
    Revolute,
    /// A translation along the joint axis: position in m, force in N.
    Prismatic,
}

/// The generated dynamics of an `N`-joint serial chain.
///
/// Each generated module declares `pub struct Model;` and implements this trait by calling
/// its free functions (same names, same arguments), so `model::mass_matrix(&q)` and
/// `model::Model.mass_matrix(&q)` are the same code. Arrays are indexed base to tip;
/// matrices are arrays of rows; positions are rad (revolute) or m (prismatic), forces N,
/// torques N m.
///
/// ```
/// use fcm_runtime::{model, Dynamics};
///
/// fn gravity_of<const N: usize, D: Dynamics<N>>(robot: &D, q: &[f64; N]) -> [f64; N] {
///     robot.gravity(q)
/// }
/// let q = [0.1, 0.2];
/// assert_eq!(gravity_of(&model::Model, &q), model::gravity(&q));
/// ```
pub trait Dynamics<const N: usize> {
    /// The model's name.
    const NAME: &'static str;
    /// Joint names, base to tip.
    const JOINT_NAMES: [&'static str; N];
    /// Joint limits `[min, max]`: rad for revolute joints, m for prismatic joints.
    const JOINT_LIMITS: [[f64; 2]; N];
    /// Revolute or prismatic, base to tip.
    const JOINT_KINDS: [JointKind; N];

    /// Joint-space inertia matrix `M(q)`.
    fn mass_matrix<R: Real>(&self, q: &[R; N]) -> [[R; N]; N];
    /// Coriolis matrix `C(q, qd)` (Christoffel symbols of `M`).
    fn coriolis_matrix<R: Real>(&self, q: &[R; N], qd: &[R; N]) -> [[R; N]; N];
    /// Coriolis and centrifugal torques `C(q, qd) qd`.
    fn coriolis_torque<R: Real>(&self, q: &[R; N], qd: &[R; N]) -> [R; N];
    /// Gravity torques `G(q)`.
    fn gravity<R: Real>(&self, q: &[R; N]) -> [R; N];
    /// Potential energy `P(q)`, J.
    fn potential_energy<R: Real>(&self, q: &[R; N]) -> R;
    /// `(M, C, G)` in one call.
    fn mass_coriolis_gravity<R: Real>(
        &self,
        q: &[R; N],
        qd: &[R; N],
    ) -> ([[R; N]; N], [[R; N]; N], [R; N]);
    /// `(M, C qd + G)` in one call.
    fn mass_matrix_and_bias<R: Real>(&self, q: &[R; N], qd: &[R; N]) -> ([[R; N]; N], [R; N]);
    /// Joint torques `tau = M qdd + C qd + G`.
    fn inverse_dynamics<R: Real>(&self, q: &[R; N], qd: &[R; N], qdd: &[R; N]) -> [R; N];
    /// Tool point in the base frame, m.
    fn tool_position<R: Real>(&self, q: &[R; N]) -> [R; 3];
    /// Unit tool axis in the base frame.
    fn tool_axis<R: Real>(&self, q: &[R; N]) -> [R; 3];
    /// Linear Jacobian of the tool point, 3 x N.
    fn tool_jacobian<R: Real>(&self, q: &[R; N]) -> [[R; N]; 3];
    /// Joint torques `J^T f` of a force `f` (base frame, N) at the tool point.
    fn tool_force_torque<R: Real>(&self, q: &[R; N], f: &[R; 3]) -> [R; N];
    /// Joint torques of one force per link (base frame, N) at its centre of mass.
    fn com_force_torque<R: Real>(&self, q: &[R; N], f: &[[R; 3]; N]) -> [R; N];
}
