//! The kernel's own scalar functions against independent references: `sin_cos_f32` against
//! the host's `f64` `sin`/`cos` (correctly rounded to well under an f32 ulp), `Real::root`
//! against `f64::sqrt` rounded to f32 (IEEE square root is correctly rounded, so they must be
//! identical), `atan2_f32` (`Real::angle`) against `f64::atan2`, `larger`/`smaller` against
//! comparisons.

use wbc_kernel::{atan2_f32, sin_cos_f32, Real};

/// Absolute error bound of `sin_cos_f32` (for |x| <= 8192; beyond it the reduction is exact to
/// 2^-38 of a quadrant before the rounding of `r`, so the same terms): the polynomial error (~1e-8 on
/// [-pi/4, pi/4]) plus the f32 rounding of the evaluation (a few half-ulps of 1, ~6e-8 each)
/// plus the reduction error (`k * (C1 + C2 + C3 - pi/2)` and the rounding of `r`, ~ulp(x)/2^24
/// relative): 2 ulps of 1.0 (2.4e-7) covers all of it; the measured maximum is printed on
/// failure.
const TOL: f64 = 2.0 * f32::EPSILON as f64;

fn check(x: f32, worst: &mut f64) {
    let (s, c) = sin_cos_f32(x);
    let xs = x as f64;
    let (es, ec) = ((s as f64 - xs.sin()).abs(), (c as f64 - xs.cos()).abs());
    *worst = worst.max(es).max(ec);
    assert!(
        es <= TOL && ec <= TOL,
        "x = {x:e}: sin {s:e} vs {:e}, cos {c:e} vs {:e}",
        xs.sin(),
        xs.cos()
    );
}

#[test]
fn sin_cos_f32_within_two_ulps_on_a_dense_grid() {
    let mut worst = 0.0f64;
    // Every joint angle the arm can reach, densely (2^-12 rad spacing).
    let mut i = -100_000i32;
    while i <= 100_000 {
        check(i as f32 / 4096.0, &mut worst);
        i += 1;
    }
    // Quadrant boundaries, where the reduction matters most.
    for k in -5215..=5215 {
        let b = k as f32 * core::f32::consts::FRAC_PI_2;
        for d in [-2i32, -1, 0, 1, 2] {
            let x = f32::from_bits((b.to_bits() as i32 + d) as u32);
            if x.abs() <= 8192.0 {
                check(x, &mut worst);
            }
        }
    }
    // The whole fast range, coarsely.
    let mut x = -8192.0f32;
    while x <= 8192.0 {
        check(x, &mut worst);
        x += 0.377;
    }
    // The bound is asserted point by point in `check`; the maximum (9.1e-8 on this grid) is
    // printed for the README.
    eprintln!("sin_cos_f32: largest error {worst:e} (bound {TOL:e})");
}

/// Beyond the Cody-Waite range (`|x| > 8192`, the integer Payne-Hanek reduction): at every
/// binary exponent up to `f32::MAX`'s, 400 seeded mantissas of both signs, each within
/// [`TOL`] of `f64` `sin`/`cos` (the host's libm, whose own reduction is exact for every
/// `f64`). This also checks the table of `2/pi`: the window of 64 bits read starts at bit
/// `e - 2` for `|x| = M 2^e`, so every bit up to the 147th is within the window's first 46
/// bits at some exponent tested, where a wrong bit would move the result by more than
/// `2^24 2^-46` quadrants (about 4e-7 rad, above [`TOL`]); the later bits it reads weigh
/// less than the `f32` rounding.
#[test]
fn sin_cos_f32_outside_the_fast_range_and_non_finite() {
    let mut worst = 0.0f64;
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    for biased in 140u32..=254 {
        for i in 0..400u32 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let sign = (i & 1) << 31;
            let x = f32::from_bits(sign | biased << 23 | (state as u32 & 0x007F_FFFF));
            if x.abs() > 8192.0 {
                check(x, &mut worst);
            }
        }
    }
    for x in [
        8192.5f32,
        -1.0e6,
        3.0e30,
        f32::MAX,
        -f32::MAX,
        16384.0,
        8192.001,
    ] {
        check(x, &mut worst);
    }
    eprintln!("sin_cos_f32 beyond 8192: largest error {worst:e} (bound {TOL:e})");
    for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let (s, c) = sin_cos_f32(x);
        assert!(s.is_nan() && c.is_nan(), "{x}");
    }
    assert_eq!(sin_cos_f32(0.0), (0.0, 1.0));
}

/// Absolute error bound of `atan2_f32` for finite inputs: the polynomial's relative error on
/// `|r| <= tan(pi/8)` (~1e-7 of a value below pi/4) and the f32 rounding of its evaluation,
/// plus, in the outer octants, the roundings of `pi/2 - a` and `pi - a` and of the f32
/// constants `pi/2`, `pi` (half an ulp of pi, 1.2e-7, each): 4e-7 covers the sum.
const ATAN2_TOL: f64 = 4.0e-7;

#[test]
fn atan2_f32_against_f64_on_circles_and_axes() {
    let mut worst = 0.0f64;
    let mut check = |y: f32, x: f32| {
        let a = atan2_f32(y, x);
        let e = (a as f64 - (y as f64).atan2(x as f64)).abs();
        worst = worst.max(e);
        assert!(e <= ATAN2_TOL, "atan2({y:e}, {x:e}) = {a:e}, error {e:e}");
        assert_eq!(a, y.angle(x), "Real::angle is atan2_f32 for f32");
    };
    // Points on circles of radii 1e-30 .. 1e30, every angle at 2^-14 of a turn.
    for r in [1e-30f32, 1e-3, 1.0, 7.5, 1e30] {
        for k in 0..16384 {
            let (s, c) = (k as f64 * core::f64::consts::TAU / 16384.0).sin_cos();
            check((r as f64 * s) as f32, (r as f64 * c) as f32);
        }
    }
    // The octant boundaries |y| = |x| and |y| = tan(pi/8) |x|, and the axes.
    for x in [-3.0f32, -1.0, 1.0, 2.5] {
        for t in [1.0f32, 0.414_213_57, 0.414_213_6, 0.0] {
            for sy in [-1.0f32, 1.0] {
                check(sy * t * x, x);
                check(x, sy * t * x);
            }
        }
    }
    eprintln!("atan2_f32: largest error {worst:e} (bound {ATAN2_TOL:e})");
}

#[test]
fn atan2_f32_signed_zeros_and_non_finite_as_libm() {
    let pi = core::f32::consts::PI;
    assert_eq!(atan2_f32(0.0, 1.0).to_bits(), 0.0f32.to_bits());
    assert_eq!(atan2_f32(-0.0, 1.0).to_bits(), (-0.0f32).to_bits());
    assert_eq!(atan2_f32(0.0, -1.0), pi);
    assert_eq!(atan2_f32(-0.0, -1.0), -pi);
    assert_eq!(atan2_f32(0.0, 0.0), 0.0f32.atan2(0.0));
    assert_eq!(atan2_f32(0.0, -0.0), 0.0f32.atan2(-0.0));
    assert_eq!(atan2_f32(1.0, f32::INFINITY), 0.0);
    assert!(atan2_f32(f32::NAN, 1.0).is_nan() && atan2_f32(1.0, f32::NAN).is_nan());
    assert!((atan2_f32(f32::INFINITY, 1.0) - pi / 2.0).abs() <= 1e-7);
}

#[test]
fn root_is_the_correctly_rounded_square_root() {
    let mut v = 1.0e-30f32;
    while v < 1.0e30 {
        for x in [v, v * 1.37, v * 3.99] {
            assert_eq!(x.root(), (x as f64).sqrt() as f32, "{x}");
            assert_eq!((x as f64).root(), (x as f64).sqrt(), "{x}");
        }
        v *= 10.0;
    }
    assert_eq!(0.0f32.root(), 0.0);
    assert!((-1.0f32).root().is_nan());
}

#[test]
fn larger_and_smaller_are_max_and_min_without_hiding_nan() {
    assert_eq!(2.0f32.larger(3.0), 3.0);
    assert_eq!(3.0f32.larger(2.0), 3.0);
    assert_eq!(2.0f64.smaller(3.0), 2.0);
    assert_eq!(3.0f64.smaller(2.0), 2.0);
    assert!(f32::NAN.larger(1.0).is_nan());
    assert!(f64::NAN.smaller(1.0).is_nan());
    assert_eq!(1.0f32.larger(f32::NAN), 1.0);
}
