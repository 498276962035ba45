//! The CPU/GPU mirror written down once, for both kernel precisions.
//!
//! `gpu_structs!` defines each struct that crosses to the GPU twice — in module `single`
//! (the float32 kernel: `Real = f32`, `Pair` = [`F32x2`]) and in module `double` (the
//! float64 kernel: `Real = f64`, `Pair` = [`F64x2`]) — each `#[repr(C)]` and bytemuck
//! `Pod` (so neither has hidden padding), with its WGSL `struct` text and field table
//! (name, WGSL type, offset), and a [`Narrow`] conversion between the two (the host builds
//! the float64 records and narrows them for the float32 kernel; the float32 kernel's
//! results are widened back). `shared_consts!` defines `u32` constants that both sides use
//! (step flags, generator modes, …) and their WGSL `const` lines. [`prelude`] joins them,
//! with the type alias `real` and the switch `COMPENSATED`, into the text that
//! `kernel::shader_source` puts before the `.wgsl` files, which therefore declare none of
//! these structs or constants themselves: one kernel text serves both precisions.
//! `tests/it/shader_validation.rs` checks with naga that the assembled WGSL lays every
//! struct out as Rust does, in both precisions, and holds every constant.

use bytemuck::{Pod, Zeroable};

/// A Rust type with a WGSL twin.
pub trait Wgsl {
    /// The WGSL type name.
    fn wgsl() -> String;
}

impl Wgsl for u32 {
    fn wgsl() -> String {
        "u32".into()
    }
}

impl Wgsl for f32 {
    fn wgsl() -> String {
        "f32".into()
    }
}

impl Wgsl for f64 {
    fn wgsl() -> String {
        "f64".into()
    }
}

impl<T: Wgsl, const N: usize> Wgsl for [T; N] {
    fn wgsl() -> String {
        format!("array<{}, {N}>", T::wgsl())
    }
}

/// A float32 pair, WGSL `Pair { hi, lo }`: a double-float `hi + lo` (SOC and the thresholds
/// compared with it) or a compensated sum `(sum, compensation)`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable)]
pub struct F32x2(pub [f32; 2]);

/// The float64 kernel's `Pair`: `hi` carries the value, `lo` stays 0 (that kernel adds and
/// compares in plain float64, as the reference does).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, Pod, Zeroable)]
pub struct F64x2(pub [f64; 2]);

impl Wgsl for F32x2 {
    fn wgsl() -> String {
        "Pair".into()
    }
}

impl Wgsl for F64x2 {
    fn wgsl() -> String {
        "Pair".into()
    }
}

impl F32x2 {
    /// Splits a float64 into a normalised float32 pair with `hi + lo ≈ x` to ~48 bits.
    pub fn split(x: f64) -> F32x2 {
        let hi = x as f32;
        let lo = (x - hi as f64) as f32;
        F32x2([hi, lo])
    }

    /// `hi + lo` (or `sum + compensation`) in float64.
    pub fn value(self) -> f64 {
        self.0[0] as f64 + self.0[1] as f64
    }
}

impl F64x2 {
    /// `x` as a pair (`lo` = 0).
    pub fn of(x: f64) -> F64x2 {
        F64x2([x, 0.0])
    }

    /// `hi + lo`.
    pub fn value(self) -> f64 {
        self.0[0] + self.0[1]
    }
}

/// A float64 GPU record and its float32 twin: `narrow` makes the float32 kernel's record
/// (each float rounded, each pair split into a double-float), `widen` brings the float32
/// kernel's record back (each pair summed).
pub trait Narrow: Sized {
    type Single;
    fn narrow(&self) -> Self::Single;
    fn widen(s: &Self::Single) -> Self;
}

impl Narrow for f64 {
    type Single = f32;
    fn narrow(&self) -> f32 {
        *self as f32
    }
    fn widen(s: &f32) -> f64 {
        *s as f64
    }
}

impl Narrow for f32 {
    type Single = f32;
    fn narrow(&self) -> f32 {
        *self
    }
    fn widen(s: &f32) -> f32 {
        *s
    }
}

impl Narrow for u32 {
    type Single = u32;
    fn narrow(&self) -> u32 {
        *self
    }
    fn widen(s: &u32) -> u32 {
        *s
    }
}

impl Narrow for F64x2 {
    type Single = F32x2;
    fn narrow(&self) -> F32x2 {
        F32x2::split(self.value())
    }
    fn widen(s: &F32x2) -> F64x2 {
        F64x2::of(s.value())
    }
}

impl<T: Narrow + Copy, const N: usize> Narrow for [T; N]
where
    T::Single: Copy,
{
    type Single = [T::Single; N];
    fn narrow(&self) -> [T::Single; N] {
        self.map(|x| x.narrow())
    }
    fn widen(s: &[T::Single; N]) -> [T; N] {
        s.map(|x| T::widen(&x))
    }
}

/// One field of a mirrored struct.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: &'static str,
    /// WGSL type.
    pub wgsl: String,
    /// Byte offset in the Rust struct.
    pub offset: usize,
    pub doc: Vec<&'static str>,
}

/// A struct defined by `gpu_structs!`: its name, size and fields.
#[derive(Debug, Clone, PartialEq)]
pub struct StructInfo {
    pub name: &'static str,
    pub size: usize,
    pub doc: Vec<&'static str>,
    pub fields: Vec<Field>,
}

impl StructInfo {
    /// The WGSL declaration, doc comments included, for the kernel whose float type is
    /// `real`: fields of that type (and arrays of it) are declared with the alias `real`,
    /// so that they are the very type the kernel's functions take (naga tells a named
    /// alias's arrays from the unnamed type's).
    pub fn wgsl(&self, real: &str) -> String {
        let mut s = String::new();
        for d in &self.doc {
            s += &format!("//{d}\n");
        }
        s += &format!("struct {} {{\n", self.name);
        let array = format!("array<{real}, ");
        for f in &self.fields {
            for d in &f.doc {
                s += &format!("    //{d}\n");
            }
            let ty = if f.wgsl == real {
                "real".to_string()
            } else if let Some(rest) = f.wgsl.strip_prefix(&array) {
                format!("array<real, {rest}")
            } else {
                f.wgsl.clone()
            };
            s += &format!("    {}: {ty},\n", f.name);
        }
        s += "}\n";
        s
    }
}

/// The struct definitions of one precision (used by `gpu_structs!`).
macro_rules! gpu_structs_in {
    ($(
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident {
            $( $(#[doc = $fdoc:literal])* pub $field:ident : $ty:ty ),* $(,)?
        }
    )*) => {
        $(
            $(#[doc = $sdoc])*
            #[repr(C)]
            #[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
            pub struct $name {
                $( $(#[doc = $fdoc])* pub $field: $ty, )*
            }

            impl $crate::eval::gpu::mirror::Wgsl for $name {
                fn wgsl() -> String {
                    stringify!($name).into()
                }
            }

            impl $name {
                /// Name, size and fields (Rust offsets, WGSL types) of this struct.
                pub fn info() -> $crate::eval::gpu::mirror::StructInfo {
                    $crate::eval::gpu::mirror::StructInfo {
                        name: stringify!($name),
                        size: std::mem::size_of::<$name>(),
                        doc: vec![$($sdoc),*],
                        fields: vec![$(
                            $crate::eval::gpu::mirror::Field {
                                name: stringify!($field),
                                wgsl: <$ty as $crate::eval::gpu::mirror::Wgsl>::wgsl(),
                                offset: std::mem::offset_of!($name, $field),
                                doc: vec![$($fdoc),*],
                            }
                        ),*],
                    }
                }
            }
        )*

        /// Every struct of this `gpu_structs!` invocation, in order.
        pub fn all_structs() -> Vec<$crate::eval::gpu::mirror::StructInfo> {
            vec![$($name::info()),*]
        }
    };
}
pub(crate) use gpu_structs_in;

/// Defines GPU structs and their WGSL twins in two modules, `single` (float32 kernel) and
/// `double` (float64 kernel), where field types `Real` and `Pair` name that precision's
/// float and pair. Each struct gets `#[repr(C)]` and the Pod derives, an `impl Wgsl` (its
/// WGSL name is its Rust name) and `fn info() -> StructInfo`; each module gets
/// `fn all_structs() -> Vec<StructInfo>`, and every `double` struct an `impl Narrow` to
/// its `single` twin. Only doc comments are accepted as attributes (they become WGSL
/// comments).
macro_rules! gpu_structs {
    ($(
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident {
            $( $(#[doc = $fdoc:literal])* pub $field:ident : $ty:ty ),* $(,)?
        }
    )*) => {
        /// The float32 kernel's records (`Real = f32`, `Pair` a double-float).
        pub mod single {
            #![allow(unused_imports)]
            use super::*;
            /// The float type of this precision.
            pub type Real = f32;
            /// The pair type of this precision.
            pub type Pair = $crate::eval::gpu::mirror::F32x2;
            $crate::eval::gpu::mirror::gpu_structs_in! {
                $( $(#[doc = $sdoc])* pub struct $name { $( $(#[doc = $fdoc])* pub $field: $ty ),* } )*
            }
        }

        /// The float64 kernel's records (`Real = f64`, `Pair` with `lo` = 0); the host builds
        /// these and narrows them for the float32 kernel.
        pub mod double {
            #![allow(unused_imports)]
            use super::*;
            /// The float type of this precision.
            pub type Real = f64;
            /// The pair type of this precision.
            pub type Pair = $crate::eval::gpu::mirror::F64x2;
            $crate::eval::gpu::mirror::gpu_structs_in! {
                $( $(#[doc = $sdoc])* pub struct $name { $( $(#[doc = $fdoc])* pub $field: $ty ),* } )*
            }
        }

        $(
            impl $crate::eval::gpu::mirror::Narrow for double::$name {
                type Single = single::$name;
                fn narrow(&self) -> single::$name {
                    single::$name {
                        $( $field: $crate::eval::gpu::mirror::Narrow::narrow(&self.$field), )*
                    }
                }
                fn widen(s: &single::$name) -> double::$name {
                    double::$name {
                        $( $field: $crate::eval::gpu::mirror::Narrow::widen(&s.$field), )*
                    }
                }
            }
        )*
    };
}
pub(crate) use gpu_structs;

/// Defines `pub const NAME: u32` constants shared with the kernel and
/// `SHARED_CONSTS: &[(&str, u32)]`, every one of them in order.
macro_rules! shared_consts {
    ($( $(#[doc = $d:literal])* pub const $name:ident : u32 = $val:expr; )*) => {
        $( $(#[doc = $d])* pub const $name: u32 = $val; )*

        /// Every constant shared with the kernel, `(name, value)`, in order.
        pub const SHARED_CONSTS: &[(&str, u32)] = &[$((stringify!($name), $name)),*];
    };
}
pub(crate) use shared_consts;

/// The generated WGSL prelude for the kernel whose float type is `real` (`"f32"` or
/// `"f64"`): the alias `real`, the switch `COMPENSATED` (double-float SOC and compensated
/// sums in float32; plain float64 arithmetic, as the reference's, in float64), the `Pair`
/// struct, the shared constants, then every struct.
pub fn prelude(real: &str, consts: &[(&str, u32)], structs: &[StructInfo]) -> String {
    let compensated = real == "f32";
    let mut s = String::from(
        "// ---- generated from src/eval/gpu/layout.rs (gpu_structs!, shared_consts!) ----\n\
         // Every struct below is the twin of the Rust struct of the same name (module\n\
         // layout::single for the float32 kernel, layout::double for float64); do not edit\n\
         // here, change layout.rs.\n\n",
    );
    s += &format!("alias real = {real};\n");
    s += &format!("const COMPENSATED: bool = {compensated};\n");
    s += "\n// mirror::F32x2 / mirror::F64x2: a double-float or compensated sum (float32), or a\n\
          // float64 value with lo = 0.\n\
          struct Pair {\n    hi: real,\n    lo: real,\n}\n\n";
    for (name, v) in consts {
        s += &format!("const {name}: u32 = {v}u;\n");
    }
    for st in structs {
        s += "\n";
        s += &st.wgsl(real);
    }
    s += "\n// ---- end of the generated prelude ----\n\n";
    s
}
