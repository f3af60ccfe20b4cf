//! Integer time and libm-free numerics: the phase accumulator (sample index and remainder in
//! µs·‰ units, so playback does not drift over hours) and the clamp / ceiling / rounding
//! helpers that compile to plain compares and conversions on the Cortex-M4F.

/// Phase inside a segment: sample index and remainder in µs·‰ units (one sample =
/// `duration_us × 1000` units).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Phase {
    pub(crate) k: usize,
    pub(crate) r: u64,
}

impl Phase {
    /// Advances by `inc` units of a segment whose samples are `unit` units long.
    #[inline]
    pub(crate) fn advance(&mut self, inc: u64, unit: u64) {
        self.r += inc;
        if self.r >= unit {
            if self.r < 2 * unit {
                self.r -= unit;
                self.k += 1;
            } else {
                let q = self.r / unit;
                self.k += usize::try_from(q).unwrap_or(usize::MAX / 2);
                self.r %= unit;
            }
        }
    }

    /// The same instant in the next segment, for a phase that has run past sample `end` of a
    /// segment of `n_from` samples (`unit_from` units each): the time past `end` — whole samples
    /// and remainder, since one tick may cross several samples when samples are closer than a
    /// tick — rescaled to a segment of `n_to` samples, `unit_to` units each. Units are µs × 1000
    /// × samples / duration, so one unit of the first segment is `n_to / n_from` of the second.
    /// A crossing beyond `max_k` (a tick longer than the whole next segment) stops at `max_k`.
    #[inline]
    pub(crate) fn carried(
        self,
        end: usize,
        unit_from: u64,
        n_from: usize,
        n_to: usize,
        unit_to: u64,
        max_k: usize,
    ) -> Phase {
        let whole = u64::try_from(self.k.saturating_sub(end)).unwrap_or(u64::MAX);
        let past = whole.saturating_mul(unit_from).saturating_add(self.r);
        let scaled = past.saturating_mul(n_to as u64) / n_from.max(1) as u64;
        let unit_to = unit_to.max(1);
        let k = usize::try_from(scaled / unit_to).unwrap_or(usize::MAX);
        if k > max_k {
            Phase { k: max_k, r: 0 }
        } else {
            Phase {
                k,
                r: scaled % unit_to,
            }
        }
    }

    /// `r / unit` in [0, 1): the Catmull–Rom parameter `u` of (6).
    ///
    /// In `f32` from `u32`s: a `u64 → f32` conversion is a software routine on the Cortex-M4F
    /// (`__aeabi_ul2f`, about 30 instructions, and the compiler runs it whatever branch guards
    /// it). A segment's unit (µs × 1000) fits in 32 bits for every segment shorter than 4.29 s;
    /// then this is exactly `r as f32 / unit as f32`. Longer segments drop the low bits of both
    /// first (`u` within a few parts in 10⁷ of that quotient, far below a servo tick).
    #[inline]
    pub(crate) fn fraction(&self, unit: u64) -> f32 {
        let unit = unit.max(1);
        let shift = (u64::BITS - unit.leading_zeros()).saturating_sub(32);
        let r = u32::try_from(self.r >> shift).unwrap_or(u32::MAX);
        let unit = u32::try_from(unit >> shift).unwrap_or(u32::MAX);
        r as f32 / unit as f32
    }
}

/// `x` limited to `[lo, hi]` (NaN gives `lo`). Unlike `f32::clamp` it has no panic path, and
/// unlike `f32::max`/`min` it compiles to compares on the Cortex-M4F (no `fmaxf` call).
#[inline]
pub(crate) fn clamp(x: f32, lo: f32, hi: f32) -> f32 {
    if x >= lo {
        if x > hi {
            hi
        } else {
            x
        }
    } else {
        lo
    }
}

/// `⌈x⌉` for `x ≥ 0` (and NaN, which stays NaN as with `libm::ceilf`, so the clamp after it
/// gives its lower bound), without the libm call (software on the Cortex-M4F, 23 calls a tick):
/// truncation, then up by one when a fraction was cut. Exact: below 2^24 every integer is an
/// `f32`, above it every `f32` is an integer; beyond `i32::MAX` the result saturates, which the
/// clamp to the speed limit that follows absorbs.
#[inline]
pub(crate) fn ceil_nonneg(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    let t = x as i32;
    if (t as f32) < x {
        t.saturating_add(1) as f32
    } else {
        t as f32
    }
}

/// `x` rounded to the nearest integer (halves up) within the integers `[lo, hi]`, without a
/// libm call: clamp first, then floor of `x + ½` by truncation and correction.
#[inline]
pub(crate) fn round_in(x: f32, lo: f32, hi: f32) -> i32 {
    let y = clamp(x, lo, hi) + 0.5;
    let t = y as i32;
    if (t as f32) > y {
        t - 1
    } else {
        t
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_fraction_is_the_plain_quotient_below_2_pow_32_and_close_above() {
        let plain = |r: u64, unit: u64| r as f32 / unit as f32;
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for i in 0..200_000u32 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // Units up to 2^43 (a 8.8e6 µs segment, ×1000), every bit length equally often.
            let unit = (x >> (21 + i % 43)).max(1);
            let r = (x.rotate_left(17) >> 1) % unit;
            let u = Phase { k: 0, r }.fraction(unit);
            if unit <= u64::from(u32::MAX) {
                assert_eq!(u.to_bits(), plain(r, unit).to_bits(), "r {r}, unit {unit}");
            } else {
                assert!(
                    (u - plain(r, unit)).abs() <= 4.0 * f32::EPSILON,
                    "r {r}, unit {unit}"
                );
            }
            assert!((0.0..=1.0).contains(&u));
        }
        // The edges: the largest 32-bit unit, the smallest 33-bit one.
        for unit in [u64::from(u32::MAX), 1 << 32, (1 << 32) + 1] {
            let r = unit - 1;
            assert!((Phase { k: 0, r }.fraction(unit) - plain(r, unit)).abs() <= f32::EPSILON);
        }
    }

    #[test]
    fn phase_accumulator_does_not_drift_over_ten_hours() {
        // 1 kHz ticks for 10 h, a 0.8 s stride of 40 samples at 1.013× speed: at the end the
        // phase equals the closed form (ticks × tick × speed) mod stride, to the unit.
        let (tick_us, speed, n, duration_us) = (1000u64, 1013u64, 40u64, 800_000u64);
        let unit = duration_us * 1000;
        let inc = tick_us * speed * n;
        let mut p = Phase::default();
        let ticks = 36_000_000u64;
        for _ in 0..ticks {
            p.advance(inc, unit);
            p.k %= n as usize;
        }
        let total = u128::from(ticks) * u128::from(inc);
        let ring = u128::from(unit) * u128::from(n);
        let expect = total % ring;
        assert_eq!(
            p.k as u128 * u128::from(unit) + u128::from(p.r),
            expect,
            "phase after 10 h"
        );
    }

    #[test]
    #[allow(clippy::float_cmp)]
    fn rounding_and_clamping_without_libm() {
        assert_eq!(round_in(511.5, 0.0, 1023.0), 512);
        assert_eq!(round_in(511.49, 0.0, 1023.0), 511);
        assert_eq!(round_in(-3.0, 0.0, 1023.0), 0);
        assert_eq!(round_in(2000.0, 0.0, 1023.0), 1023);
        assert_eq!(round_in(-2.5, -10.0, 10.0), -2);
        assert_eq!(round_in(-2.6, -10.0, 10.0), -3);
        assert_eq!(round_in(f32::NAN, 3.0, 10.0), 3);
        assert_eq!(clamp(f32::NAN, -1.0, 1.0), -1.0);
    }

    #[test]
    fn large_increments_take_one_division() {
        let mut p = Phase::default();
        p.advance(7 * 1000 + 5, 1000);
        assert_eq!(p, Phase { k: 7, r: 5 });
        p.advance(1500, 1000);
        assert_eq!(p, Phase { k: 8, r: 505 });
    }

    #[test]
    fn ceil_nonneg_and_clamp_agree_with_libm_and_f32_clamp() {
        // Independent references: libm's ceilf, and f32::clamp for finite ordered bounds.
        let mut x = 0.0f32;
        while x < 3000.0 {
            assert_eq!(
                ceil_nonneg(x).to_bits(),
                libm::ceilf(x).to_bits(),
                "ceil {x}"
            );
            assert_eq!(
                ceil_nonneg(x + 0.5).to_bits(),
                libm::ceilf(x + 0.5).to_bits()
            );
            x += 0.37;
        }
        for x in [
            1.0e9f32,
            2.1e9,
            3.0e9,
            1.0e30,
            16_777_217.0,
            f32::MIN_POSITIVE,
        ] {
            let want = libm::ceilf(x).clamp(1.0, 1023.0);
            assert_eq!(
                clamp(ceil_nonneg(x), 1.0, 1023.0).to_bits(),
                want.to_bits(),
                "{x}"
            );
        }
        assert_eq!(clamp(ceil_nonneg(f32::NAN), 1.0, 516.5), 1.0);
        assert_eq!(clamp(ceil_nonneg(f32::INFINITY), 1.0, 516.5), 516.5);
        for (x, lo, hi) in [
            (-2.0f32, -1.0, 1.0),
            (0.5, -1.0, 1.0),
            (7.0, -1.0, 1.0),
            (1.0, 1.0, 1.0),
        ] {
            assert_eq!(clamp(x, lo, hi), x.clamp(lo, hi));
        }
        assert_eq!(clamp(f32::NAN, -1.0, 1.0), -1.0);
    }
}
