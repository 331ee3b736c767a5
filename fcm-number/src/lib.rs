//! Numeric constants: exact rationals where the input was exact, `f64` otherwise; and
//! [`SplitMix64`], the seeded pseudo-random numbers of fcm's checks and tests.
//!
//! Model parameters typed as decimals (`"275.56 mm"`) are exact rationals, so folding
//! `m2 * a2^2 - m2 * a2 * L2` at generation time rounds once, at the end. Arithmetic that
//! would overflow `i128` falls back to `f64`, deterministically.

mod random;

pub use random::SplitMix64;

use core::cmp::Ordering;
use core::fmt;
use core::hash::{Hash, Hasher};

/// A reduced fraction `num / den` with `den > 0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Rational {
    num: i128,
    den: i128,
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    a = a.abs();
    b = b.abs();
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

impl Rational {
    /// `num / den`, reduced; `None` if `den == 0` or the reduction overflows.
    pub fn new(num: i128, den: i128) -> Option<Rational> {
        if den == 0 {
            return None;
        }
        let g = gcd(num, den).max(1);
        let (mut n, mut d) = (num / g, den / g);
        if d < 0 {
            n = n.checked_neg()?;
            d = d.checked_neg()?;
        }
        Some(Rational { num: n, den: d })
    }

    /// The integer `n`.
    pub const fn integer(n: i128) -> Rational {
        Rational { num: n, den: 1 }
    }

    /// Numerator (sign carrier).
    pub fn numer(&self) -> i128 {
        self.num
    }

    /// Denominator (always positive).
    pub fn denom(&self) -> i128 {
        self.den
    }

    /// Nearest `f64` (correctly rounded when numerator and denominator are exact in `f64`).
    pub fn to_f64(&self) -> f64 {
        if self.den == 1 {
            return self.num as f64;
        }
        // Exact integers below 2^53 divide with one rounding.
        const EXACT: i128 = 1 << 53;
        if self.num.abs() < EXACT && self.den < EXACT {
            return self.num as f64 / self.den as f64;
        }
        // Otherwise scale down with f64 arithmetic on the decomposed parts.
        let n = self.num as f64;
        let d = self.den as f64;
        n / d
    }

    fn checked_add(self, o: Rational) -> Option<Rational> {
        let g = gcd(self.den, o.den);
        let l = (self.den / g).checked_mul(o.den)?;
        let a = self.num.checked_mul(l / self.den)?;
        let b = o.num.checked_mul(l / o.den)?;
        Rational::new(a.checked_add(b)?, l)
    }

    fn checked_mul(self, o: Rational) -> Option<Rational> {
        let g1 = gcd(self.num, o.den).max(1);
        let g2 = gcd(o.num, self.den).max(1);
        let n = (self.num / g1).checked_mul(o.num / g2)?;
        let d = (self.den / g2).checked_mul(o.den / g1)?;
        Rational::new(n, d)
    }

    /// Parses a decimal literal such as `-275.56`, `1e-3` or `7.03370e-01` exactly.
    pub fn parse_decimal(text: &str) -> Option<Rational> {
        let t = text.trim();
        let (mantissa, exponent) = match t.find(['e', 'E']) {
            Some(i) => (&t[..i], t[i + 1..].parse::<i32>().ok()?),
            None => (t, 0),
        };
        let (neg, digits) = match mantissa.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, mantissa.strip_prefix('+').unwrap_or(mantissa)),
        };
        let (int_part, frac_part) = match digits.find('.') {
            Some(i) => (&digits[..i], &digits[i + 1..]),
            None => (digits, ""),
        };
        if int_part.is_empty() && frac_part.is_empty() {
            return None;
        }
        if !int_part
            .bytes()
            .chain(frac_part.bytes())
            .all(|b| b.is_ascii_digit())
        {
            return None;
        }
        let mut num: i128 = 0;
        for b in int_part.bytes().chain(frac_part.bytes()) {
            num = num.checked_mul(10)?.checked_add((b - b'0') as i128)?;
        }
        let scale = exponent.checked_sub(frac_part.len() as i32)?;
        let pow10 = |k: u32| -> Option<i128> { 10i128.checked_pow(k) };
        let r = if scale >= 0 {
            Rational::new(num.checked_mul(pow10(scale as u32)?)?, 1)?
        } else {
            Rational::new(num, pow10(scale.unsigned_abs())?)?
        };
        Some(if neg {
            Rational {
                num: -r.num,
                den: r.den,
            }
        } else {
            r
        })
    }
}

/// A constant in an expression: an exact rational or, failing that, an `f64`.
///
/// Equality and hashing are structural (`Rational(1/2) != Float(0.5)`), which is what
/// hash-consing needs; [`Number::to_f64`] compares values.
#[derive(Clone, Copy, Debug)]
pub enum Number {
    /// An exact rational.
    Rational(Rational),
    /// A floating-point value (never NaN; `-0.0` is normalised to `0.0`).
    Float(f64),
}

impl PartialEq for Number {
    fn eq(&self, other: &Number) -> bool {
        match (self, other) {
            (Number::Rational(a), Number::Rational(b)) => a == b,
            (Number::Float(a), Number::Float(b)) => a.to_bits() == b.to_bits(),
            _ => false,
        }
    }
}
impl Eq for Number {}

impl Hash for Number {
    fn hash<H: Hasher>(&self, state: &mut H) {
        match self {
            Number::Rational(r) => {
                0u8.hash(state);
                r.hash(state);
            }
            Number::Float(f) => {
                1u8.hash(state);
                f.to_bits().hash(state);
            }
        }
    }
}

impl PartialOrd for Number {
    fn partial_cmp(&self, other: &Number) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Number {
    /// A total order for canonical sorting: by value, then rationals before floats.
    fn cmp(&self, other: &Number) -> Ordering {
        self.to_f64()
            .total_cmp(&other.to_f64())
            .then_with(|| match (self, other) {
                (Number::Rational(a), Number::Rational(b)) => (a.num, a.den).cmp(&(b.num, b.den)),
                (Number::Rational(_), Number::Float(_)) => Ordering::Less,
                (Number::Float(_), Number::Rational(_)) => Ordering::Greater,
                (Number::Float(a), Number::Float(b)) => a.to_bits().cmp(&b.to_bits()),
            })
    }
}

impl Number {
    /// Zero.
    pub const ZERO: Number = Number::Rational(Rational::integer(0));
    /// One.
    pub const ONE: Number = Number::Rational(Rational::integer(1));
    /// Minus one.
    pub const MINUS_ONE: Number = Number::Rational(Rational::integer(-1));

    /// The integer `n`.
    pub const fn int(n: i128) -> Number {
        Number::Rational(Rational::integer(n))
    }

    /// `num / den` exactly.
    ///
    /// # Panics
    /// If `den == 0` (a programming error, never driven by input).
    pub fn ratio(num: i128, den: i128) -> Number {
        Number::Rational(Rational::new(num, den).expect("nonzero denominator"))
    }

    /// A float constant; `None` for NaN or infinities. Integer values (0, 1, -1, ...)
    /// become exact, so that every value has one representation where it matters for
    /// canonical forms: a sum's constant 0.98 - 0.98 is the same zero as an exact 0.
    pub fn float(x: f64) -> Option<Number> {
        if !x.is_finite() {
            return None;
        }
        const EXACT: f64 = 9_007_199_254_740_992.0; // 2^53
        if x.fract() == 0.0 && x.abs() < EXACT {
            return Some(Number::int(x as i128));
        }
        Some(Number::Float(x))
    }

    /// Parses a decimal literal exactly (falls back to `f64` if it does not fit `i128`).
    pub fn parse_decimal(text: &str) -> Option<Number> {
        match Rational::parse_decimal(text) {
            Some(r) => Some(Number::Rational(r)),
            None => text.trim().parse::<f64>().ok().and_then(Number::float),
        }
    }

    /// The value as `f64`.
    pub fn to_f64(&self) -> f64 {
        match self {
            Number::Rational(r) => r.to_f64(),
            Number::Float(f) => *f,
        }
    }

    /// `true` for the constant 0 (exact or float).
    pub fn is_zero(&self) -> bool {
        self.to_f64() == 0.0
    }

    /// `true` for the constant 1 (exact or float).
    pub fn is_one(&self) -> bool {
        self.to_f64() == 1.0
    }

    /// `true` for the constant -1 (exact or float).
    pub fn is_minus_one(&self) -> bool {
        self.to_f64() == -1.0
    }

    /// `true` if the value is negative.
    pub fn is_negative(&self) -> bool {
        self.to_f64() < 0.0
    }

    /// `true` if this is an exact rational.
    pub fn is_exact(&self) -> bool {
        matches!(self, Number::Rational(_))
    }

    /// The exact value as a rational, if it is one.
    pub fn as_rational(&self) -> Option<Rational> {
        match self {
            Number::Rational(r) => Some(*r),
            Number::Float(_) => None,
        }
    }

    /// The exact integer value, if it is one.
    pub fn as_integer(&self) -> Option<i128> {
        match self {
            Number::Rational(r) if r.den == 1 => Some(r.num),
            _ => None,
        }
    }

    fn from_f64_lossy(x: f64) -> Number {
        Number::float(x).unwrap_or(Number::ZERO)
    }

    /// `self + other`.
    #[allow(clippy::should_implement_trait)]
    pub fn add(self, other: Number) -> Number {
        if let (Number::Rational(a), Number::Rational(b)) = (self, other) {
            if let Some(r) = a.checked_add(b) {
                return Number::Rational(r);
            }
        }
        Number::from_f64_lossy(self.to_f64() + other.to_f64())
    }

    /// `self * other`.
    #[allow(clippy::should_implement_trait)]
    pub fn mul(self, other: Number) -> Number {
        if let (Number::Rational(a), Number::Rational(b)) = (self, other) {
            if let Some(r) = a.checked_mul(b) {
                return Number::Rational(r);
            }
        }
        if self.is_zero() || other.is_zero() {
            return Number::ZERO;
        }
        Number::from_f64_lossy(self.to_f64() * other.to_f64())
    }

    /// `-self`.
    #[allow(clippy::should_implement_trait)]
    pub fn neg(self) -> Number {
        match self {
            Number::Rational(r) => match r.num.checked_neg() {
                Some(n) => Number::Rational(Rational { num: n, den: r.den }),
                None => Number::from_f64_lossy(-r.to_f64()),
            },
            Number::Float(f) => Number::from_f64_lossy(-f),
        }
    }

    /// `1 / self`; `None` for zero.
    pub fn recip(self) -> Option<Number> {
        if self.is_zero() {
            return None;
        }
        Some(match self {
            Number::Rational(r) => match Rational::new(r.den, r.num) {
                Some(x) => Number::Rational(x),
                None => Number::from_f64_lossy(1.0 / r.to_f64()),
            },
            Number::Float(f) => Number::from_f64_lossy(1.0 / f),
        })
    }

    /// `self ^ exp` for an integer exponent; `None` for `0 ^ negative`.
    pub fn powi(self, exp: i32) -> Option<Number> {
        let base = if exp < 0 { self.recip()? } else { self };
        let mut acc = Number::ONE;
        for _ in 0..exp.unsigned_abs() {
            acc = acc.mul(base);
        }
        Some(acc)
    }

    /// Absolute value.
    pub fn abs(self) -> Number {
        if self.is_negative() {
            self.neg()
        } else {
            self
        }
    }
}

impl fmt::Display for Number {
    /// Exact rationals print as `a/b`, floats with the shortest round-trip representation.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Number::Rational(r) if r.den == 1 => write!(f, "{}", r.num),
            Number::Rational(r) => match exact_decimal(*r) {
                Some(text) => write!(f, "{text}"),
                None => write!(f, "{}/{}", r.num, r.den),
            },
            Number::Float(x) => write!(f, "{x:?}"),
        }
    }
}

/// The exact decimal expansion of a rational whose denominator has no prime factor other
/// than 2 and 5 (`6889/25000` is `0.27556`); `None` otherwise or on overflow.
fn exact_decimal(r: Rational) -> Option<String> {
    let (mut twos, mut fives, mut d) = (0u32, 0u32, r.den);
    while d % 2 == 0 {
        d /= 2;
        twos += 1;
    }
    while d % 5 == 0 {
        d /= 5;
        fives += 1;
    }
    if d != 1 {
        return None;
    }
    let k = twos.max(fives);
    // num / den = num * (10^k / den) / 10^k
    let scale = 10i128.checked_pow(k)? / r.den;
    let digits = r.num.checked_mul(scale)?.unsigned_abs().to_string();
    let k = k as usize;
    let (int, frac) = if digits.len() > k {
        (
            digits[..digits.len() - k].to_string(),
            digits[digits.len() - k..].to_string(),
        )
    } else {
        (
            "0".to_string(),
            format!("{}{digits}", "0".repeat(k - digits.len())),
        )
    };
    let frac = frac.trim_end_matches('0');
    let sign = if r.num < 0 { "-" } else { "" };
    Some(if frac.is_empty() {
        format!("{sign}{int}")
    } else {
        format!("{sign}{int}.{frac}")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_decimals_exactly() {
        let r = Rational::parse_decimal("275.56").unwrap();
        assert_eq!((r.numer(), r.denom()), (6889, 25));
        let r = Rational::parse_decimal("-7.03370e-01").unwrap();
        assert_eq!((r.numer(), r.denom()), (-70337, 100000));
        let r = Rational::parse_decimal("1e3").unwrap();
        assert_eq!((r.numer(), r.denom()), (1000, 1));
        assert!(Rational::parse_decimal("1.2.3").is_none());
        assert!(Rational::parse_decimal("").is_none());
        assert!(Rational::parse_decimal(".").is_none());
    }

    #[test]
    fn arithmetic_is_exact_and_falls_back() {
        let a = Number::parse_decimal("0.1").unwrap();
        let b = Number::parse_decimal("0.2").unwrap();
        assert_eq!(a.add(b), Number::parse_decimal("0.3").unwrap());
        let big = Number::ratio(i128::MAX / 3, 1);
        let p = big.mul(big);
        assert!(!p.is_exact());
        assert!((p.to_f64() / (big.to_f64() * big.to_f64()) - 1.0).abs() < 1e-15);
        assert_eq!(Number::ratio(1, 3).powi(-2), Some(Number::int(9)));
        assert_eq!(Number::ZERO.recip(), None);
    }

    #[test]
    fn displays_short_decimals() {
        assert_eq!(
            Number::parse_decimal("275.56").unwrap().to_string(),
            "275.56"
        );
        assert_eq!(Number::ratio(1, 3).to_string(), "1/3");
        assert_eq!(Number::int(-2).to_string(), "-2");
        assert_eq!(Number::ratio(-1, 8).to_string(), "-0.125");
        assert_eq!(
            Number::ratio(164448757736927, 100000000000000000).to_string(),
            "0.00164448757736927"
        );
    }
}
