//! Sine and cosine of an `f32` in integer arithmetic: the `f32` [`Real`](crate::Real) uses
//! it on every target, so soft-float chips (Cortex-M3) pay about a hundred integer
//! instructions per angle instead of an emulated `f64` polynomial, and every target
//! computes the same bits.
//!
//! For 2⁻¹² ≤ |x| < 64 the argument is reduced by π/2 exactly in 58-bit fixed point (|x| has
//! at most 24 significant bits, all above 2⁻⁵⁸; π/2 is carried to 2⁻⁹⁰), and sin and cos of
//! the remainder |r| ≤ π/4 are Taylor polynomials evaluated in 32-bit fixed point (truncation
//! below 2⁻²⁹ relative). The result is within one ulp of the correctly rounded value, and is
//! the correctly rounded value for most arguments (tested against `f64` in
//! `fcm-runtime/tests/trig.rs`). Smaller arguments return `(x, 1)`, which is correctly
//! rounded there; larger ones, infinities and NaN go to `libm::sincosf`.

/// ⌊π/2 · 2⁵⁸⌋.
const PIO2_HI: u64 = 0x0648_7ed5_110b_4611;
/// The next 32 bits of π/2 · 2⁵⁸ (π/2 = (`PIO2_HI` + `PIO2_LO` / 2³²) / 2⁵⁸ to 2⁻⁹⁰).
const PIO2_LO: u64 = 0xa626_3314;
/// round(2/π · 2³²).
const TWO_OVER_PI: u64 = 0xa2f9_836e;

/// round(2³² / n!), n = 2, 4, …, 10: the cosine's Taylor coefficients, highest order first.
const COS: [u32; 5] = [q32(3_628_800), q32(40_320), q32(720), q32(24), q32(2)];
/// round(2³² / n!), n = 3, 5, …, 11: the sine's Taylor coefficients (of sin r / r), highest
/// order first.
const SIN: [u32; 5] = [q32(39_916_800), q32(362_880), q32(5_040), q32(120), q32(6)];

/// round(2³² / d).
const fn q32(d: u64) -> u32 {
    (((1u64 << 32) + d / 2) / d) as u32
}

/// The high 32 bits of `a · b`.
#[inline(always)]
fn mulhi(a: u32, b: u32) -> u32 {
    ((a as u64 * b as u64) >> 32) as u32
}

/// 1 − z (c₀ − z (c₁ − …)) in 32-bit fixed point, as a value in (0, 1] scaled by 2³².
#[inline(always)]
fn one_minus_series(z: u32, c: &[u32; 5]) -> u64 {
    let mut t = c[0];
    // every partial sum is positive (alternating terms that shrink, z < 1): no wrap
    t = c[1].wrapping_sub(mulhi(z, t));
    t = c[2].wrapping_sub(mulhi(z, t));
    t = c[3].wrapping_sub(mulhi(z, t));
    t = c[4].wrapping_sub(mulhi(z, t));
    (1u64 << 32) - mulhi(z, t) as u64
}

/// The `f32` of `m · 2^(e − 63)` for `m` with its top bit set, rounded to nearest.
#[inline(always)]
fn pack(m: u64, e: i32) -> f32 {
    let mant = ((m >> 40) + ((m >> 39) & 1)) as u32; // 24 bits, or 2²⁴ after rounding up
                                                     // biased exponent of 2^(e − 63 + 40 + 23) = 2^e; a rounding carry bumps it through the add
    f32::from_bits((((e + 126) as u32) << 23).wrapping_add(mant))
}

/// `(sin x, cos x)`; see the module documentation for the method and its accuracy.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    let bits = x.to_bits();
    let abs = bits & 0x7fff_ffff;
    if abs < 0x3980_0000 {
        // |x| < 2⁻¹²: x³/6 and x²/2 are below half an ulp of x and of 1
        return (x, 1.0);
    }
    if abs >= 0x4280_0000 {
        // |x| ≥ 64, inf, NaN
        return libm::sincosf(x);
    }
    // |x| = m · 2^(e − 23) exactly, as X / 2⁵⁸
    let e = (abs >> 23) as i32 - 127; // −12 ..= 5
    let m = ((abs & 0x7f_ffff) | 0x80_0000) as u64;
    let big_x = m << (e + 35) as u32;
    // k = round(|x| · 2/π); an off-by-one near a half-way point only makes |r| a hair > π/4
    let k = (((big_x >> 32) * TWO_OVER_PI + (1 << 57)) >> 58) as u32;
    // k π/2 exceeds 2⁶⁴ for k = 41; |x| − k π/2 is small, so arithmetic mod 2⁶⁴ is exact
    let k_pio2 = (k as u64)
        .wrapping_mul(PIO2_HI)
        .wrapping_add((k as u64 * PIO2_LO) >> 32);
    let r = big_x.wrapping_sub(k_pio2) as i64; // |x| − k π/2, scaled by 2⁵⁸
    let r_neg = r < 0;
    let ra = r.unsigned_abs();
    // z = r² scaled by 2³² (r scaled by 2³² first: |r| < 1)
    let r32 = (ra >> 26) as u32;
    let z = mulhi(r32, r32);

    // cos |r| ∈ [0.70, 1]: scaled by 2³², top bit 31 (or exactly 2³²)
    let c = one_minus_series(z, &COS);
    let cos_r = if c >> 32 != 0 { 1.0 } else { pack(c << 32, -1) };
    // sin |r| = |r| · S, S ∈ [0.89, 1]: the product of |r|'s normalised top 32 bits and S
    let sin_r = if ra == 0 {
        0.0
    } else {
        let lz = ra.leading_zeros() as i32;
        let r_top = ((ra << lz as u32) >> 32) as u32;
        let s = one_minus_series(z, &SIN).min(u32::MAX as u64);
        let p = r_top as u64 * s; // ≥ 2⁶² since r_top ≥ 2³¹ and S > 1/2
        let (p, n) = if p >> 63 != 0 { (p, 0) } else { (p << 1, 1) };
        // |r| = r_top · 2^(32 − lz − 58), sin |r| = p · 2^(−lz − 58 − n)
        pack(p, 5 - lz - n)
    };
    let sin_r = if r_neg { -sin_r } else { sin_r };
    let (s, c) = match k & 3 {
        0 => (sin_r, cos_r),
        1 => (cos_r, -sin_r),
        2 => (-sin_r, -cos_r),
        _ => (-cos_r, sin_r),
    };
    (if bits >> 31 != 0 { -s } else { s }, c)
}
