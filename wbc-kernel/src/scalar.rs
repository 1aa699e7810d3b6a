//! The scalar trait every kernel algorithm is written over.

use nalgebra::{ArrayStorage, ComplexField, RealField, SMatrix};

/// A floating-point scalar the kernel can compute in: `f32` (the microcontroller path, hardware
/// FPU on a Cortex-M4F) or `f64` (the host reference path).
///
/// It is nalgebra's [`RealField`] plus `Copy`, a few constants, and [`Real::SINGLE`] /
/// [`Real::pick`], through which every default that differs between the two types is chosen.
pub trait Real: RealField + Copy + core::fmt::Debug + Default {
    /// Zero (for `const` initial values, e.g. a controller in a `static`).
    const ZERO: Self;
    /// Machine epsilon of the type.
    const EPSILON: Self;
    /// Largest finite value of the type.
    const MAX: Self;
    /// Smallest positive normal value of the type (below it values lose precision).
    const MIN_POSITIVE: Self;
    /// Positive infinity (an unbounded constraint side).
    const INFINITY: Self;
    /// `true` for `f32`, the single-precision (microcontroller) path, `false` for `f64`.
    const SINGLE: bool;

    /// Converts an `f64` constant into this type (rounding for `f32`).
    fn c(x: f64) -> Self;
    /// The per-type default: `f64_value` for `f64`, `f32_value` (rounded) for `f32`. Every
    /// default tolerance that differs between the types is chosen through this.
    #[inline(always)]
    fn pick(f64_value: f64, f32_value: f64) -> Self {
        Self::c(if Self::SINGLE { f32_value } else { f64_value })
    }
    /// `"f32"` or `"f64"`: the type's name, for reports.
    #[inline(always)]
    fn name() -> &'static str {
        if Self::SINGLE {
            "f32"
        } else {
            "f64"
        }
    }
    /// Converts to `f64` (exact for both implementations).
    fn to_f64(self) -> f64;
    /// `true` when the value is neither NaN nor infinite.
    fn finite(self) -> bool;
    /// `true` when the value is NaN.
    fn nan(self) -> bool;
    /// Square root, correctly rounded (IEEE 754). For `f32` on an Arm core with a hardware
    /// FPU (`eabihf`) it is the one-instruction `vsqrt.f32`, where nalgebra's `sqrt` would
    /// call libm's software `sqrtf` (about 65 instructions); elsewhere it is libm's `sqrt`.
    /// Both are correctly rounded, so the result is bit-identical on host and target.
    fn root(self) -> Self;
    /// The larger of `self` and `other`, inline (`f32::max` is a call to `fmaxf` on cores
    /// without `vmaxnm`, i.e. before Armv8). Returns `self` when the two compare equal or
    /// when `other` is NaN; a NaN `self` is returned as it is, so a NaN is never hidden.
    #[inline(always)]
    fn larger(self, other: Self) -> Self {
        if other > self {
            other
        } else {
            self
        }
    }
    /// The smaller of `self` and `other`, inline; NaN handling as [`Real::larger`].
    #[inline(always)]
    fn smaller(self, other: Self) -> Self {
        if other < self {
            other
        } else {
            self
        }
    }
    /// `(sin self, cos self)`. For `f32` it is computed in `f32` and integer arithmetic only
    /// (see [`sin_cos_f32`]): libm's `sinf`/`cosf` evaluate in `f64`, which is soft-float on a
    /// Cortex-M4F (about 2 000 instructions a pair). For `f64` it is libm's.
    fn sincos(self) -> (Self, Self);
    /// `atan2(self, x)`: the angle of the point `(x, self)` in `[-pi, pi]`. For `f32` it is
    /// computed in `f32` arithmetic only ([`atan2_f32`]), so that a microcontroller and a host
    /// give the same bits (libm's `atan2f` differs between platforms in the last bit);
    /// `f64` uses libm's.
    fn angle(self, x: Self) -> Self;
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const EPSILON: Self = f64::EPSILON;
    const MAX: Self = f64::MAX;
    const MIN_POSITIVE: Self = f64::MIN_POSITIVE;
    const INFINITY: Self = f64::INFINITY;
    const SINGLE: bool = false;
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline(always)]
    fn nan(self) -> bool {
        self.is_nan()
    }
    #[inline(always)]
    fn root(self) -> Self {
        ComplexField::sqrt(self)
    }
    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        ComplexField::sin_cos(self)
    }
    #[inline(always)]
    fn angle(self, x: Self) -> Self {
        RealField::atan2(self, x)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const EPSILON: Self = f32::EPSILON;
    const MAX: Self = f32::MAX;
    const MIN_POSITIVE: Self = f32::MIN_POSITIVE;
    const INFINITY: Self = f32::INFINITY;
    const SINGLE: bool = true;
    #[inline(always)]
    fn c(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline(always)]
    fn nan(self) -> bool {
        self.is_nan()
    }
    #[inline(always)]
    fn root(self) -> Self {
        sqrt_f32(self)
    }
    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        sin_cos_f32(self)
    }
    #[inline(always)]
    fn angle(self, x: Self) -> Self {
        atan2_f32(self, x)
    }
}

/// `f32` square root: `vsqrt.f32` on a hard-float Arm core.
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[inline(always)]
#[allow(unsafe_code)]
fn sqrt_f32(x: f32) -> f32 {
    let mut bits = x.to_bits();
    // SAFETY: the `eabihf` ABI guarantees a VFP unit, and every VFP version has `vsqrt.f32`.
    // The block reads and writes only the named core register and `s15` (declared
    // clobbered), touches no memory and no stack, and has no side effect: an IEEE square root
    // (NaN for a negative input, as libm's `sqrtf`).
    unsafe {
        core::arch::asm!(
            "vmov s15, {0}",
            "vsqrt.f32 s15, s15",
            "vmov {0}, s15",
            inout(reg) bits,
            out("s15") _,
            options(pure, nomem, nostack, preserves_flags),
        );
    }
    f32::from_bits(bits)
}

/// `f32` square root: libm's (correctly rounded) everywhere but hard-float Arm.
#[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
#[inline(always)]
fn sqrt_f32(x: f32) -> f32 {
    ComplexField::sqrt(x)
}

/// `pi/2` split in three for the argument reduction: `C1` and `C2` have at most 11
/// significant bits, so `k * C1` and `k * C2` are exact in `f32` for `|k| <= 2^13`, and
/// `C1 + C2 + C3` is `pi/2` to about 2^-48.
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;
/// Largest `|x|` of the Cody-Waite reduction (`|k| <= 2^13`); beyond it the reduction is
/// [`reduce_large`]'s.
const SINCOS_F32_MAX: f32 = 8192.0;

/// The first 256 bits of `2/pi`, most significant first (`2/pi = 0.A2F9836E...` in hex; the
/// table of fdlibm's `__rem_pio2_large`, regrouped in 32-bit words). The bits [`reduce_large`]
/// reads (up to the 166th) are checked through it against `f64` `sin`/`cos` at every exponent
/// in the kernel's tests (`tests/scalar.rs`).
const TWO_OVER_PI: [u32; 8] = [
    0xA2F9_836E,
    0x4E44_1529,
    0xFC27_57D1,
    0xF534_DDC0,
    0xDB62_9599,
    0x3C43_9041,
    0xFE51_63AB,
    0xDEBB_C561,
];

/// 64 bits of `2/pi` from bit `off` on (0-based from the first bit after the binary point);
/// a negative `off` shifts in zeros (`2/pi < 1`: its bits before the point are zero).
fn two_over_pi_bits(off: i32) -> u64 {
    let word = |i: usize| u64::from(TWO_OVER_PI.get(i).copied().unwrap_or(0));
    let at = off.max(0) as u32;
    let (w, b) = ((at / 32) as usize, at % 32);
    let bits = ((word(w) << 32 | word(w + 1)) << b) | ((word(w + 2) << b) >> 32);
    // `off >= -11` here (|x| > 8192), so the shift is below 64.
    bits >> (at as i32 - off).min(63)
}

/// `|x| = k pi/2 + r` for a finite `|x| > 8192`, `|r| <= pi/4`: `(k mod 4, r)`, in integer
/// arithmetic (Payne-Hanek). `|x| = M 2^e` with the 24-bit integer `M`; the bits of `2/pi`
/// of weight above `2^-(e-1)` contribute multiples of 4 to `|x| 2/pi` and are skipped, and
/// the next 64 give `|x| 2/pi mod 4` as `M W mod 2^64` in units of `2^-62` (`W` the 64 bits):
/// its top two bits the quadrant, the other 62 the fraction, rounded to the nearest quadrant
/// and scaled by `pi/2`. The bits of `2/pi` beyond the 64 change the fraction by less than
/// `M 2^-62 < 2^-38` of a quadrant, far below the `f32` rounding of `r`.
fn reduce_large(x: f32) -> (u32, f32) {
    let bits = x.to_bits() & 0x7FFF_FFFF;
    let m = u64::from((bits & 0x007F_FFFF) | 0x0080_0000);
    // |x| = m 2^e; e >= -10 for |x| > 8192, e <= 104 for a finite x.
    let e = ((bits >> 23) & 0xFF) as i32 - 150;
    let w = two_over_pi_bits(e - 2);
    // M W mod 2^64, from 32-bit halves (no 128-bit product needed for the low 64 bits).
    let low = (m * (w & 0xFFFF_FFFF)).wrapping_add((m * (w >> 32)) << 32);
    let mut quadrant = (low >> 62) as u32;
    let mut frac = (low & ((1u64 << 62) - 1)) as i64;
    if frac >= 1i64 << 61 {
        quadrant = quadrant.wrapping_add(1);
        frac -= 1i64 << 62;
    }
    // 2^-62 pi/2: a power of two times f32 pi/2.
    const SCALE: f32 = core::f32::consts::FRAC_PI_2 / 4_611_686_018_427_387_904.0;
    (quadrant & 3, frac as f32 * SCALE)
}

/// `(sin x, cos x)` in `f32` arithmetic only: `x = k pi/2 + r`, `|r| <= pi/4` (Cody-Waite
/// reduction with the three-part `pi/2` above for `|x| <= 8192`, else `reduce_large`'s
/// integer Payne-Hanek reduction), then the minimax polynomials of Cephes' `sinf`/`cosf` (S.
/// Moshier) on `[-pi/4, pi/4]`, and the quadrant from `k mod 4`. No `f64` anywhere (libm's
/// `sinf`/`cosf` evaluate in `f64`, soft-float on a Cortex-M4F, and its reduction links
/// about 6 KB of it into the firmware).
///
/// Error: within 2.4e-7 of the exact value for every finite `x` (measured 9.1e-8 for `|x| <=
/// 8192`; asserted against `f64` `sin`/`cos` in the kernel's tests); NaN and infinities give
/// NaN like libm. The arm's joint angles are far inside the Cody-Waite range.
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    let (k, r) = if x.abs() <= SINCOS_F32_MAX {
        // Nearest integer to x * 2/pi (the cast truncates toward zero; |.| <= 2^13 + 1).
        let t = x * core::f32::consts::FRAC_2_PI;
        let k = (if t >= 0.0 { t + 0.5 } else { t - 0.5 }) as i32;
        let kf = k as f32;
        (k as u32, ((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3)
    } else if x.is_finite() {
        // sin(-x) = -sin x, cos(-x) = cos x: the quadrant of -x is -k, the remainder -r.
        let (k, r) = reduce_large(x);
        if x < 0.0 {
            (k.wrapping_neg(), -r)
        } else {
            (k, r)
        }
    } else {
        // NaN or an infinity: NaN, as libm.
        return (f32::NAN, f32::NAN);
    };
    let z = r * r;
    let s = r + r * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
    let c = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `tan(pi/8)`: above it the argument of the arctangent is reduced by `pi/4`.
const TAN_PI_8: f32 = 0.414_213_57;

/// `atan2(y, x)` in `f32` arithmetic only (basic IEEE operations, hence the same bits on every
/// platform): the ratio `t = min(|x|, |y|) / max(|x|, |y|)` in `[0, 1]`, reduced to
/// `|r| <= tan(pi/8)` by `atan t = pi/4 + atan((t - 1) / (t + 1))`, the minimax polynomial of
/// Cephes' `atanf` (S. Moshier) on that interval, then the octant and the signs. Signed zeros
/// and quadrants as libm (`atan2(0, -1) = pi`, `atan2(-0, -1) = -pi`).
///
/// Error: within 3e-7 of the exact value for finite inputs (asserted against `f64` `atan2`
/// in the kernel's tests); infinities and NaN go to libm's `atan2f`.
pub fn atan2_f32(y: f32, x: f32) -> f32 {
    let (ay, ax) = (y.abs(), x.abs());
    let big = if ay > ax { ay } else { ax };
    if !(y.is_finite() && x.is_finite()) || big == 0.0 {
        return RealField::atan2(y, x);
    }
    let t = if ay > ax { ax / ay } else { ay / ax };
    let (base, r) = if t > TAN_PI_8 {
        (core::f32::consts::FRAC_PI_4, (t - 1.0) / (t + 1.0))
    } else {
        (0.0, t)
    };
    let z = r * r;
    let p = ((8.053_744_5e-2 * z - 1.387_768_5e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1;
    let a = base + (p * z * r + r);
    let a = if ay > ax {
        core::f32::consts::FRAC_PI_2 - a
    } else {
        a
    };
    let a = if x < 0.0 {
        core::f32::consts::PI - a
    } else {
        a
    };
    if y.is_sign_negative() {
        -a
    } else {
        a
    }
}

/// An all-zero `R x C` matrix in a `const` context (nalgebra's `zeros()` is not `const`).
pub(crate) const fn zero_matrix<T: Real, const R: usize, const C: usize>() -> SMatrix<T, R, C> {
    SMatrix::from_array_storage(ArrayStorage([[T::ZERO; R]; C]))
}
