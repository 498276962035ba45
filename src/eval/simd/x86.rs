//! x86 vectors for the lane trait: [`F64x8`] (AVX-512F, 8 lanes, `__mmask8` masks) and
//! [`F64x4`] (AVX2, 4 lanes, all-ones/all-zeros lane masks).
//! (The AVX-512 kernel is compiled with AVX-512DQ too, for 8-bit mask instructions.)
//!
//! Each operation is one instruction with the reference's semantics: `vaddpd`…`vdivpd` and
//! `vsqrtpd` round to nearest like their scalar forms, `vminpd a, b` is `a < b ? a : b` (the
//! reference's `fmin`), `vmaxpd` likewise, ordered comparisons are false on NaN, `≠` is the
//! unordered `NEQ_UQ` (Rust's `!=`), truncation is `vroundpd`/`vrndscalepd` toward zero,
//! negation and `abs` flip or clear the sign bit.
//!
//! # The invariant behind every `unsafe` block here
//! Values of these types are only made inside the kernels that `super::kernel` compiles with
//! `#[target_feature(enable = "avx512f")]` / `"avx2"`, and `super` enters those only after
//! `is_x86_feature_detected!` said the CPU has the feature (see `super::CpuPath::available`).
//! So every intrinsic below runs on a CPU that has it. Loads and stores go through slices
//! whose length is asserted first; gathers rely on the caller's index contract.

use super::lanes::{Lanes, Mask};
use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// 8 f64 lanes in an AVX-512 register.
#[derive(Clone, Copy)]
pub struct F64x8(__m512d);

/// 8 lanes' bools in an AVX-512 mask register.
#[derive(Clone, Copy)]
pub struct M8(__mmask8);

/// 4 f64 lanes in an AVX register.
#[derive(Clone, Copy)]
pub struct F64x4(__m256d);

/// 4 lanes' bools, each lane all ones (true) or all zeros (false).
#[derive(Clone, Copy)]
pub struct M4(__m256d);

// ---- AVX-512 ----------------------------------------------------------------------------

macro_rules! op512 {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F64x8 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                // SAFETY: AVX-512F is present (module docs).
                F64x8(unsafe { $intr(self.0, b.0) })
            }
        }
    };
}
op512!(Add, add, _mm512_add_pd);
op512!(Sub, sub, _mm512_sub_pd);
op512!(Mul, mul, _mm512_mul_pd);
op512!(Div, div, _mm512_div_pd);

impl Neg for F64x8 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        // SAFETY: AVX-512F is present (module docs). Flips the sign bit only.
        F64x8(unsafe {
            _mm512_castsi512_pd(_mm512_xor_si512(
                _mm512_castpd_si512(self.0),
                _mm512_set1_epi64(i64::MIN),
            ))
        })
    }
}

impl BitAnd for M8 {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, b: Self) -> Self {
        M8(self.0 & b.0)
    }
}
impl BitOr for M8 {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, b: Self) -> Self {
        M8(self.0 | b.0)
    }
}
impl Not for M8 {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        M8(!self.0)
    }
}

impl Mask for M8 {
    const LANES: usize = 8;
    #[inline(always)]
    fn splat(b: bool) -> Self {
        M8(if b { 0xff } else { 0 })
    }
    #[inline(always)]
    fn bits(self) -> u64 {
        self.0 as u64
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0 != 0
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0 == 0xff
    }
}

macro_rules! cmp512 {
    ($($f:ident => $pred:ident),*) => {$(
        #[inline(always)]
        fn $f(self, b: Self) -> M8 {
            // SAFETY: AVX-512F is present (module docs).
            M8(unsafe { _mm512_cmp_pd_mask::<$pred>(self.0, b.0) })
        }
    )*};
}

impl Lanes for F64x8 {
    type M = M8;
    const LANES: usize = 8;
    const GROUPS: usize = 1;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: AVX-512F is present (module docs).
        F64x8(unsafe { _mm512_set1_pd(x) })
    }
    #[inline(always)]
    fn per_group(x: &[f64]) -> Self {
        Self::splat(x[0])
    }
    #[inline(always)]
    fn mask_per_group(x: &[bool]) -> M8 {
        M8::splat(x[0])
    }
    #[inline(always)]
    fn load(x: &[f64]) -> Self {
        let x = &x[..8];
        // SAFETY: AVX-512F is present (module docs); `x` holds the 8 f64 read.
        F64x8(unsafe { _mm512_loadu_pd(x.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        let out = &mut out[..8];
        // SAFETY: AVX-512F is present (module docs); `out` holds the 8 f64 written.
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: AVX-512F is present (module docs).
        F64x8(unsafe { _mm512_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: AVX-512F is present (module docs).
        F64x8(unsafe { _mm512_abs_pd(self.0) })
    }
    #[inline(always)]
    fn trunc(self) -> Self {
        // SAFETY: AVX-512F is present (module docs).
        F64x8(unsafe { _mm512_roundscale_pd::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(self.0) })
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        // SAFETY: AVX-512F is present (module docs). `vminpd a, b` = `a < b ? a : b`.
        F64x8(unsafe { _mm512_min_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        // SAFETY: AVX-512F is present (module docs). `vmaxpd a, b` = `a > b ? a : b`.
        F64x8(unsafe { _mm512_max_pd(self.0, b.0) })
    }
    cmp512!(lt => _CMP_LT_OQ, le => _CMP_LE_OQ, gt => _CMP_GT_OQ, ge => _CMP_GE_OQ,
        ne => _CMP_NEQ_UQ);
    #[inline(always)]
    fn is_nan(self) -> M8 {
        // SAFETY: AVX-512F is present (module docs).
        M8(unsafe { _mm512_cmp_pd_mask::<_CMP_UNORD_Q>(self.0, self.0) })
    }
    #[inline(always)]
    fn select(m: M8, a: Self, b: Self) -> Self {
        // SAFETY: AVX-512F is present (module docs). Blend takes its second operand where set.
        F64x8(unsafe { _mm512_mask_blend_pd(m.0, b.0, a.0) })
    }
    #[inline(always)]
    fn add_where(self, m: M8, x: Self) -> Self {
        // SAFETY: AVX-512F is present (module docs). Lanes outside `m` keep `self`.
        F64x8(unsafe { _mm512_mask_add_pd(self.0, m.0, self.0, x.0) })
    }
    #[inline(always)]
    unsafe fn gather(table: &[f64], idx: Self) -> Self {
        // SAFETY: AVX-512F is present (module docs); the caller promises every lane of `idx`
        // is an integer in 0..table.len() (< 2^31, so the i32 conversion is exact), so each
        // of the 8 loads is inside `table`.
        F64x8(unsafe {
            let i = _mm512_cvttpd_epi32(idx.0);
            _mm512_i32gather_pd::<8>(i, table.as_ptr())
        })
    }
}

// ---- AVX2 -------------------------------------------------------------------------------

macro_rules! op256 {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F64x4 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                // SAFETY: AVX2 is present (module docs).
                F64x4(unsafe { $intr(self.0, b.0) })
            }
        }
    };
}
op256!(Add, add, _mm256_add_pd);
op256!(Sub, sub, _mm256_sub_pd);
op256!(Mul, mul, _mm256_mul_pd);
op256!(Div, div, _mm256_div_pd);

impl Neg for F64x4 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        // SAFETY: AVX2 is present (module docs). Flips the sign bit only.
        F64x4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
}

macro_rules! mask256 {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for M4 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                // SAFETY: AVX2 is present (module docs).
                M4(unsafe { $intr(self.0, b.0) })
            }
        }
    };
}
mask256!(BitAnd, bitand, _mm256_and_pd);
mask256!(BitOr, bitor, _mm256_or_pd);

impl Not for M4 {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        // SAFETY: AVX2 is present (module docs).
        M4(unsafe { _mm256_xor_pd(self.0, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) })
    }
}

impl Mask for M4 {
    const LANES: usize = 4;
    #[inline(always)]
    fn splat(b: bool) -> Self {
        // SAFETY: AVX2 is present (module docs).
        M4(unsafe { _mm256_castsi256_pd(_mm256_set1_epi64x(if b { -1 } else { 0 })) })
    }
    #[inline(always)]
    fn bits(self) -> u64 {
        // SAFETY: AVX2 is present (module docs).
        (unsafe { _mm256_movemask_pd(self.0) }) as u64
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.bits() != 0
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.bits() == 0xf
    }
}

macro_rules! cmp256 {
    ($($f:ident => $pred:ident),*) => {$(
        #[inline(always)]
        fn $f(self, b: Self) -> M4 {
            // SAFETY: AVX2 is present (module docs).
            M4(unsafe { _mm256_cmp_pd::<$pred>(self.0, b.0) })
        }
    )*};
}

impl Lanes for F64x4 {
    type M = M4;
    const LANES: usize = 4;
    const GROUPS: usize = 1;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: AVX2 is present (module docs).
        F64x4(unsafe { _mm256_set1_pd(x) })
    }
    #[inline(always)]
    fn per_group(x: &[f64]) -> Self {
        Self::splat(x[0])
    }
    #[inline(always)]
    fn mask_per_group(x: &[bool]) -> M4 {
        M4::splat(x[0])
    }
    #[inline(always)]
    fn load(x: &[f64]) -> Self {
        let x = &x[..4];
        // SAFETY: AVX2 is present (module docs); `x` holds the 4 f64 read.
        F64x4(unsafe { _mm256_loadu_pd(x.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        let out = &mut out[..4];
        // SAFETY: AVX2 is present (module docs); `out` holds the 4 f64 written.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: AVX2 is present (module docs).
        F64x4(unsafe { _mm256_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: AVX2 is present (module docs). Clears the sign bit only.
        F64x4(unsafe { _mm256_and_pd(self.0, _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX))) })
    }
    #[inline(always)]
    fn trunc(self) -> Self {
        // SAFETY: AVX2 is present (module docs).
        F64x4(unsafe { _mm256_round_pd::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(self.0) })
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        // SAFETY: AVX2 is present (module docs). `vminpd a, b` = `a < b ? a : b`.
        F64x4(unsafe { _mm256_min_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        // SAFETY: AVX2 is present (module docs). `vmaxpd a, b` = `a > b ? a : b`.
        F64x4(unsafe { _mm256_max_pd(self.0, b.0) })
    }
    cmp256!(lt => _CMP_LT_OQ, le => _CMP_LE_OQ, gt => _CMP_GT_OQ, ge => _CMP_GE_OQ,
        ne => _CMP_NEQ_UQ);
    #[inline(always)]
    fn is_nan(self) -> M4 {
        // SAFETY: AVX2 is present (module docs).
        M4(unsafe { _mm256_cmp_pd::<_CMP_UNORD_Q>(self.0, self.0) })
    }
    #[inline(always)]
    fn select(m: M4, a: Self, b: Self) -> Self {
        // SAFETY: AVX2 is present (module docs). `blendv(b, a, m)` takes `a` where m is set.
        F64x4(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
    }
    #[inline(always)]
    fn add_where(self, m: M4, x: Self) -> Self {
        Self::select(m, self + x, self)
    }
    #[inline(always)]
    unsafe fn gather(table: &[f64], idx: Self) -> Self {
        // SAFETY: AVX2 is present (module docs); the caller promises every lane of `idx` is an
        // integer in 0..table.len() (< 2^31, so the i32 conversion is exact), so each of the
        // 4 loads is inside `table`.
        F64x4(unsafe {
            let i = _mm256_cvttpd_epi32(idx.0);
            _mm256_i32gather_pd::<8>(table.as_ptr(), i)
        })
    }
}
