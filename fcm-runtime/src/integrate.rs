//! A fixed-step classical Runge-Kutta (RK4) step for `x' = f(t, x)`, on arrays.

use crate::Real;

/// One RK4 step of size `h` from `(t, x)`.
#[must_use]
pub fn rk4_step<R: Real, const S: usize>(
    f: &mut impl FnMut(R, &[R; S]) -> [R; S],
    t: R,
    x: &[R; S],
    h: R,
) -> [R; S] {
    let half = R::lit(0.5) * h;
    let k1 = f(t, x);
    let x2: [R; S] = core::array::from_fn(|i| x[i] + half * k1[i]);
    let k2 = f(t + half, &x2);
    let x3: [R; S] = core::array::from_fn(|i| x[i] + half * k2[i]);
    let k3 = f(t + half, &x3);
    let x4: [R; S] = core::array::from_fn(|i| x[i] + h * k3[i]);
    let k4 = f(t + h, &x4);
    let sixth = h / R::lit(6.0);
    core::array::from_fn(|i| {
        x[i] + sixth * (k1[i] + R::lit(2.0) * k2[i] + R::lit(2.0) * k3[i] + k4[i])
    })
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
