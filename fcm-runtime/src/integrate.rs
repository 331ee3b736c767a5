//! The classical fourth-order Runge-Kutta (RK4) step for `x' = f(t, x)`, on any fixed-size
//! state ([`OdeState`]: `[R; S]`, or `[[R; N]; 2]` for positions and velocities). fcm's one
//! RK4: firmware, the simulator and the tests step with it.

use crate::Real;

/// A state the integrators can step: a fixed number of [`Real`] components.
pub trait OdeState<R: Real>: Copy {
    /// The components.
    fn components(&self) -> &[R];
    /// The components, mutable.
    fn components_mut(&mut self) -> &mut [R];
}

impl<R: Real, const S: usize> OdeState<R> for [R; S] {
    #[inline(always)]
    fn components(&self) -> &[R] {
        self
    }
    #[inline(always)]
    fn components_mut(&mut self) -> &mut [R] {
        self
    }
}

/// Positions and velocities, `[q, qd]`.
impl<R: Real, const N: usize> OdeState<R> for [[R; N]; 2] {
    #[inline(always)]
    fn components(&self) -> &[R] {
        self.as_flattened()
    }
    #[inline(always)]
    fn components_mut(&mut self) -> &mut [R] {
        self.as_flattened_mut()
    }
}

/// `x + h * sum_i c_i k_i`, component by component (the stages of Runge-Kutta methods).
#[inline(always)]
#[must_use]
pub fn combine<R: Real, X: OdeState<R>, const K: usize>(x: &X, h: R, terms: [(R, &X); K]) -> X {
    let mut out = *x;
    for (i, o) in out.components_mut().iter_mut().enumerate() {
        let mut acc = R::ZERO;
        for (c, k) in &terms {
            acc += *c * k.components()[i];
        }
        *o += h * acc;
    }
    out
}

/// The right-hand side `f(t, x)` of `x' = f(t, x)`. Every `FnMut(R, &X) -> X` closure is
/// one; a type of one's own whose `eval` is `#[inline(always)]` (which a closure cannot be)
/// lets a large right-hand side be inlined into each stage, without the state's round trip
/// through memory at every call.
pub trait RightHandSide<R, X> {
    /// `f(t, x)`.
    fn eval(&mut self, t: R, x: &X) -> X;
}

impl<R, X, F: FnMut(R, &X) -> X> RightHandSide<R, X> for F {
    #[inline(always)]
    fn eval(&mut self, t: R, x: &X) -> X {
        self(t, x)
    }
}

/// One RK4 step of size `h` from `(t, x)`.
#[inline]
#[must_use]
pub fn rk4_step<R: Real, X: OdeState<R>>(f: &mut impl FnMut(R, &X) -> X, t: R, x: &X, h: R) -> X {
    rk4_step_of(f, t, x, h)
}

/// [`rk4_step`] on any [`RightHandSide`].
#[inline(always)]
#[must_use]
pub fn rk4_step_of<R: Real, X: OdeState<R>>(
    f: &mut impl RightHandSide<R, X>,
    t: R,
    x: &X,
    h: R,
) -> X {
    let half = R::lit(0.5) * h;
    let (one, two) = (R::ONE, R::lit(2.0));
    let k1 = f.eval(t, x);
    let k2 = f.eval(t + half, &combine(x, half, [(one, &k1)]));
    let k3 = f.eval(t + half, &combine(x, half, [(one, &k2)]));
    let k4 = f.eval(t + h, &combine(x, h, [(one, &k3)]));
    combine(
        x,
        h / R::lit(6.0),
        [(one, &k1), (two, &k2), (two, &k3), (one, &k4)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fourth_order_on_exponential_decay() {
        // x' = -x, x(0) = 1: error at t = 1 shrinks 16x per halving of h
        let run = |n: u32| {
            let h = 1.0 / n as f64;
            let mut x = [1.0_f64];
            for k in 0..n {
                x = rk4_step(&mut |_, x: &[f64; 1]| [-x[0]], k as f64 * h, &x, h);
            }
            (x[0] - (-1.0_f64).exp()).abs()
        };
        let ratio = run(20) / run(40);
        assert!((ratio.log2() - 4.0).abs() < 0.1, "order {}", ratio.log2());
    }
}
