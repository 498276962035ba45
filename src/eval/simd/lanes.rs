//! The lane abstraction of the vector CPU path: a [`Lanes`] value holds one f64 per design
//! (structure of arrays), a [`Mask`] one bool per design.
//!
//! Every operation is the IEEE operation the float64 reference performs, lane by lane:
//! `+ − × ÷ √` correctly rounded, `min`/`max` with the reference's `fmin`/`fmax` semantics
//! (`if a < b { a } else { b }`, which is what x86 `minpd`/`maxpd` compute), comparisons that
//! are false on NaN (except [`Lanes::ne`], true on NaN like Rust's `!=`). Nothing fuses or
//! reassociates, so a lane's results are bit-identical to the scalar step's.
//!
//! Implementations: `f64` (one lane, `bool` masks; the per-(bank, count) tables are built
//! with it), the bundles ([`Bundle4`] and its siblings: several vectors side by side, so the
//! masked step written once runs stage by stage over all of them and keeps that many
//! independent SOC chains in flight), and the x86 vectors in `super::x86` (AVX-512 8 lanes,
//! AVX2 4 lanes).

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// One bool per lane.
pub trait Mask: Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {
    /// Lanes in one mask.
    const LANES: usize;
    /// Every lane `b`.
    fn splat(b: bool) -> Self;
    /// Bit `l` set where lane `l` is.
    fn bits(self) -> u64;
    /// Some lane is set.
    fn any(self) -> bool;
    /// Every lane is set.
    fn all(self) -> bool;
}

/// One f64 per lane, with the reference's operations (see the module docs).
pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    type M: Mask;
    /// Lanes in one value.
    const LANES: usize;
    /// Vectors in one value (`G` for a bundle, else 1); lane `l` is in group
    /// `l / (LANES / GROUPS)`.
    const GROUPS: usize;

    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Group `g`'s lanes all `x[g]` (panics when `x` has fewer than `GROUPS` values).
    fn per_group(x: &[f64]) -> Self;
    /// Group `g`'s lanes all `x[g]` (panics when `x` has fewer than `GROUPS` values).
    fn mask_per_group(x: &[bool]) -> Self::M;
    /// Lanes `x[0..LANES]` (panics when `x` is shorter).
    fn load(x: &[f64]) -> Self;
    /// Writes the lanes to `out[0..LANES]` (panics when `out` is shorter).
    fn store(self, out: &mut [f64]);

    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// Toward zero.
    fn trunc(self) -> Self;
    /// `if self < b { self } else { b }`.
    fn min(self, b: Self) -> Self;
    /// `if self > b { self } else { b }`.
    fn max(self, b: Self) -> Self;

    fn lt(self, b: Self) -> Self::M;
    fn le(self, b: Self) -> Self::M;
    fn gt(self, b: Self) -> Self::M;
    fn ge(self, b: Self) -> Self::M;
    /// True where the lanes differ or either is NaN (Rust's `!=`).
    fn ne(self, b: Self) -> Self::M;
    fn is_nan(self) -> Self::M;

    /// `a` where `m`, else `b`.
    fn select(m: Self::M, a: Self, b: Self) -> Self;
    /// `self + x` where `m`, else `self` (untouched, so no `+ 0.0`).
    fn add_where(self, m: Self::M, x: Self) -> Self;

    /// `table[idx]` per lane.
    ///
    /// # Safety
    /// Every lane of `idx` is an integer in `0..table.len()`.
    unsafe fn gather(table: &[f64], idx: Self) -> Self;
}

impl Mask for bool {
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(b: bool) -> bool {
        b
    }
    #[inline(always)]
    fn bits(self) -> u64 {
        self as u64
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
}

/// The scalar lane: the reference's own `f64` operations.
impl Lanes for f64 {
    type M = bool;
    const LANES: usize = 1;
    const GROUPS: usize = 1;

    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn per_group(x: &[f64]) -> f64 {
        x[0]
    }
    #[inline(always)]
    fn mask_per_group(x: &[bool]) -> bool {
        x[0]
    }
    #[inline(always)]
    fn load(x: &[f64]) -> f64 {
        x[0]
    }
    #[inline(always)]
    fn store(self, out: &mut [f64]) {
        out[0] = self;
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn trunc(self) -> f64 {
        f64::trunc(self)
    }
    #[inline(always)]
    fn min(self, b: f64) -> f64 {
        if self < b { self } else { b }
    }
    #[inline(always)]
    fn max(self, b: f64) -> f64 {
        if self > b { self } else { b }
    }
    #[inline(always)]
    fn lt(self, b: f64) -> bool {
        self < b
    }
    #[inline(always)]
    fn le(self, b: f64) -> bool {
        self <= b
    }
    #[inline(always)]
    fn gt(self, b: f64) -> bool {
        self > b
    }
    #[inline(always)]
    fn ge(self, b: f64) -> bool {
        self >= b
    }
    #[inline(always)]
    fn ne(self, b: f64) -> bool {
        self != b
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline(always)]
    fn select(m: bool, a: f64, b: f64) -> f64 {
        if m { a } else { b }
    }
    #[inline(always)]
    fn add_where(self, m: bool, x: f64) -> f64 {
        if m { self + x } else { self }
    }
    #[inline(always)]
    unsafe fn gather(table: &[f64], idx: f64) -> f64 {
        table[idx as usize]
    }
}

/// Defines a bundle of vectors operated on together, `$n` groups indexed `$g`: one call of
/// the masked step advances every group stage by stage. Each operation is written out per
/// group (no loops or closures), so every group's values, masks included, stay separate
/// values that inline into the ISA kernels.
macro_rules! bundle {
    ($name:ident, $mask:ident, $n:literal, [$($g:tt),*]) => {
        #[doc = concat!("`", stringify!($n), "` vectors side by side.")]
        #[derive(Clone, Copy)]
        pub struct $name<V>(pub [V; $n]);

        #[doc = concat!("The masks of a [`", stringify!($name), "`].")]
        #[derive(Clone, Copy)]
        pub struct $mask<M>(pub [M; $n]);

        impl<M: Mask> BitAnd for $mask<M> {
            type Output = Self;
            #[inline(always)]
            fn bitand(self, b: Self) -> Self {
                $mask([$(self.0[$g] & b.0[$g]),*])
            }
        }

        impl<M: Mask> BitOr for $mask<M> {
            type Output = Self;
            #[inline(always)]
            fn bitor(self, b: Self) -> Self {
                $mask([$(self.0[$g] | b.0[$g]),*])
            }
        }

        impl<M: Mask> Not for $mask<M> {
            type Output = Self;
            #[inline(always)]
            fn not(self) -> Self {
                $mask([$(!self.0[$g]),*])
            }
        }

        impl<M: Mask> Mask for $mask<M> {
            const LANES: usize = M::LANES * $n;
            #[inline(always)]
            fn splat(b: bool) -> Self {
                $mask([M::splat(b); $n])
            }
            #[inline(always)]
            fn bits(self) -> u64 {
                // Each group's bits follow the previous group's.
                0 $(| self.0[$g].bits() << ($g * M::LANES))*
            }
            #[inline(always)]
            fn any(self) -> bool {
                false $(| self.0[$g].any())*
            }
            #[inline(always)]
            fn all(self) -> bool {
                true $(& self.0[$g].all())*
            }
        }

        bundle!(@binop $name, Add, add, [$($g),*]);
        bundle!(@binop $name, Sub, sub, [$($g),*]);
        bundle!(@binop $name, Mul, mul, [$($g),*]);
        bundle!(@binop $name, Div, div, [$($g),*]);

        impl<V: Lanes> Neg for $name<V> {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                $name([$(-self.0[$g]),*])
            }
        }

        impl<V: Lanes> Lanes for $name<V> {
            type M = $mask<V::M>;
            const LANES: usize = V::LANES * $n;
            const GROUPS: usize = $n;

            #[inline(always)]
            fn splat(x: f64) -> Self {
                $name([V::splat(x); $n])
            }
            #[inline(always)]
            fn per_group(x: &[f64]) -> Self {
                let x = &x[..$n];
                $name([$(V::splat(x[$g])),*])
            }
            #[inline(always)]
            fn mask_per_group(x: &[bool]) -> Self::M {
                let x = &x[..$n];
                $mask([$(V::M::splat(x[$g])),*])
            }
            #[inline(always)]
            fn load(x: &[f64]) -> Self {
                $name([$(V::load(&x[$g * V::LANES..])),*])
            }
            #[inline(always)]
            fn store(self, out: &mut [f64]) {
                $(self.0[$g].store(&mut out[$g * V::LANES..]);)*
            }
            bundle!(@map [$($g),*], sqrt);
            bundle!(@map [$($g),*], abs);
            bundle!(@map [$($g),*], trunc);
            bundle!(@zip [$($g),*], min);
            bundle!(@zip [$($g),*], max);
            bundle!(@cmp $mask, [$($g),*], lt);
            bundle!(@cmp $mask, [$($g),*], le);
            bundle!(@cmp $mask, [$($g),*], gt);
            bundle!(@cmp $mask, [$($g),*], ge);
            bundle!(@cmp $mask, [$($g),*], ne);
            #[inline(always)]
            fn is_nan(self) -> Self::M {
                $mask([$(self.0[$g].is_nan()),*])
            }
            #[inline(always)]
            fn select(m: Self::M, a: Self, b: Self) -> Self {
                $name([$(V::select(m.0[$g], a.0[$g], b.0[$g])),*])
            }
            #[inline(always)]
            fn add_where(self, m: Self::M, x: Self) -> Self {
                $name([$(self.0[$g].add_where(m.0[$g], x.0[$g])),*])
            }
            #[inline(always)]
            unsafe fn gather(table: &[f64], idx: Self) -> Self {
                // SAFETY: the caller's promise covers every lane of every group.
                unsafe { $name([$(V::gather(table, idx.0[$g])),*]) }
            }
        }
    };
    (@binop $name:ident, $tr:ident, $f:ident, [$($g:tt),*]) => {
        impl<V: Lanes> $tr for $name<V> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                $name([$(self.0[$g].$f(b.0[$g])),*])
            }
        }
    };
    (@map [$($g:tt),*], $f:ident) => {
        #[inline(always)]
        fn $f(self) -> Self {
            Self([$(self.0[$g].$f()),*])
        }
    };
    (@zip [$($g:tt),*], $f:ident) => {
        #[inline(always)]
        fn $f(self, b: Self) -> Self {
            Self([$(self.0[$g].$f(b.0[$g])),*])
        }
    };
    (@cmp $mask:ident, [$($g:tt),*], $f:ident) => {
        #[inline(always)]
        fn $f(self, b: Self) -> Self::M {
            $mask([$(self.0[$g].$f(b.0[$g])),*])
        }
    };
}

bundle!(Bundle2, Bundle2Mask, 2, [0, 1]);
bundle!(Bundle3, Bundle3Mask, 3, [0, 1, 2]);
bundle!(Bundle4, Bundle4Mask, 4, [0, 1, 2, 3]);
bundle!(Bundle6, Bundle6Mask, 6, [0, 1, 2, 3, 4, 5]);
