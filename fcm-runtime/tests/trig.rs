//! The `f32` sine and cosine (`fcm_runtime::trig::sin_cos`) against `f64` libm rounded to
//! `f32`: within one ulp everywhere, correctly rounded almost everywhere, including the
//! arguments closest to multiples of π/2, where the reduction cancels the most.

use fcm_runtime::trig::sin_cos;

/// Distance in ulps between `got` and the correctly rounded `f32` of `want`.
fn ulps(got: f32, want: f64) -> f64 {
    let rounded = want as f32;
    if got == rounded {
        return 0.0;
    }
    let ulp = (f32::from_bits(rounded.abs().to_bits() + 1) - rounded.abs()) as f64;
    (got as f64 - want).abs() / ulp
}

struct Worst {
    ulps: f64,
    at: f32,
    exact: u64,
    total: u64,
}

impl Worst {
    fn new() -> Self {
        Worst {
            ulps: 0.0,
            at: 0.0,
            exact: 0,
            total: 0,
        }
    }
    fn check(&mut self, x: f32) {
        let (s, c) = sin_cos(x);
        let xd = x as f64;
        for (got, want) in [(s, libm::sin(xd)), (c, libm::cos(xd))] {
            let u = ulps(got, want);
            self.total += 1;
            if u == 0.0 {
                self.exact += 1;
            }
            if u > self.ulps {
                self.ulps = u;
                self.at = x;
            }
        }
    }
}

/// Every 97th `f32` bit pattern from 2⁻¹⁴ to 100 (both signs): ~11 million arguments,
/// spanning the tiny, the fixed-point and the libm ranges.
#[test]
fn within_one_ulp_over_the_range() {
    let mut worst = Worst::new();
    let (lo, hi) = (2f32.powi(-14).to_bits(), 100f32.to_bits());
    let mut b = lo;
    while b < hi {
        let x = f32::from_bits(b);
        worst.check(x);
        worst.check(-x);
        b += 97;
    }
    let exact = worst.exact as f64 / worst.total as f64;
    println!(
        "sin_cos: {} values, worst {:.3} ulp at x = {:e}, {:.4} % correctly rounded",
        worst.total,
        worst.ulps,
        worst.at,
        100.0 * exact
    );
    assert!(
        worst.ulps < 1.0,
        "worst {} ulp at {:e}",
        worst.ulps,
        worst.at
    );
    assert!(
        exact > 0.99,
        "only {:.4} % correctly rounded",
        100.0 * exact
    );
}

/// The 200 `f32` on each side of every multiple of π/2 below 64, where |x − k π/2| is as small
/// as it gets and the result is cancellation-sensitive.
#[test]
fn near_multiples_of_half_pi() {
    let mut worst = Worst::new();
    for k in 1..=40 {
        let centre = (k as f64 * core::f64::consts::FRAC_PI_2) as f32;
        for d in -200i32..=200 {
            let x = f32::from_bits((centre.to_bits() as i32 + d) as u32);
            worst.check(x);
        }
    }
    println!(
        "near k pi/2: worst {:.3} ulp at x = {:e}",
        worst.ulps, worst.at
    );
    assert!(
        worst.ulps < 1.0,
        "worst {} ulp at {:e}",
        worst.ulps,
        worst.at
    );
}

#[test]
fn special_values() {
    assert_eq!(sin_cos(0.0), (0.0, 1.0));
    let (s, c) = sin_cos(-0.0);
    assert!(s == 0.0 && s.is_sign_negative() && c == 1.0);
    assert_eq!(sin_cos(1e-30), (1e-30, 1.0));
    let (s, c) = sin_cos(f32::NAN);
    assert!(s.is_nan() && c.is_nan());
    let (s, c) = sin_cos(f32::INFINITY);
    assert!(s.is_nan() && c.is_nan());
    // the boundaries of the fixed-point path
    for x in [2f32.powi(-12), 64.0, f32::from_bits(64f32.to_bits() - 1)] {
        let (s, c) = sin_cos(x);
        assert!(ulps(s, libm::sin(x as f64)) < 1.0 && ulps(c, libm::cos(x as f64)) < 1.0);
    }
}
