//! Flat `#[repr(C)]` structs shared byte-for-byte with the WGSL shaders.
//!
//! `flat_struct!` declares such a struct and records each member's name, offset, size, type and
//! doc in `FIELDS`: the WGSL struct is generated from them (src/gpu/vocabulary.rs), and a test
//! holds the Rust layout against naga's reflection of the WGSL one.

/// One member of a flat struct as laid out in memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldLayout {
    pub name: &'static str,
    pub offset: usize,
    pub size: usize,
    /// The Rust type as written (`u32`, `[f32; CURVE_POINTS]`): the WGSL twin is generated
    /// from it (src/gpu/vocabulary.rs).
    pub ty: &'static str,
    /// The member's doc comment, `doc = "..."` attributes as written.
    pub doc: &'static str,
}

#[macro_export]
#[doc(hidden)]
macro_rules! flat_struct {
    (
        $(#[$m:meta])*
        pub struct $name:ident {
            $( $(#[$fm:meta])* pub $f:ident : $t:ty ),* $(,)?
        }
    ) => {
        $(#[$m])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            $( $(#[$fm])* pub $f: $t ),*
        }

        impl $name {
            /// Every member in declaration order, with its byte offset and size.
            pub const FIELDS: &'static [$crate::model::layout::FieldLayout] = &[
                $( $crate::model::layout::FieldLayout {
                    name: stringify!($f),
                    offset: core::mem::offset_of!($name, $f),
                    size: core::mem::size_of::<$t>(),
                    ty: stringify!($t),
                    doc: concat!($( stringify!($fm), "\n", )*),
                } ),*
            ];
        }
    };
}

/// `u32` constants the WGSL twin shares, and their list by name: each constant is declared
/// once, and src/gpu/vocabulary.rs generates its WGSL twin from the list.
#[macro_export]
#[doc(hidden)]
macro_rules! shared_consts {
    (
        $(#[$m:meta])*
        pub $list:ident { $( $(#[$cm:meta])* $name:ident = $v:expr ),* $(,)? }
    ) => {
        $( $(#[$cm])* pub const $name: u32 = $v; )*
        $(#[$m])*
        pub const $list: &[(&str, u32)] = &[ $( (stringify!($name), $v) ),* ];
    };
}
