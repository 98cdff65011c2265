//! Compile-time layout descriptions: every wire sample is padding-free (asserted when the crate
//! compiles) and carries a layout version, a hash of its field names, types and offsets and of
//! what its coded numbers mean (an enum's values, a bit set's bits), so two processes built
//! from different definitions refuse to talk instead of misreading bytes.

/// A type whose byte layout is described by a stable hash. Implemented only for plain numbers,
/// fixed arrays of them and the structs built by [`wire_sample!`], so an all-zero bit pattern is
/// always a valid value.
pub trait WireLayout: Copy + 'static {
    /// Hash of the layout: changes when a field is renamed, reordered, retyped or resized.
    const LAYOUT_HASH: u64;
}

/// A sample that crosses a process boundary.
pub trait WireSample: WireLayout + core::fmt::Debug + Default {
    /// Human-readable type name, also the iceoryx2 / MCAP type name.
    const TYPE_NAME: &'static str;
    /// The common header every sample starts with.
    fn header(&self) -> &crate::Header;
    /// Mutable access to the header, for the runtime to stamp it.
    fn header_mut(&mut self) -> &mut crate::Header;
    /// Every field: name, byte offset, size (for reports that name the field that differs).
    const FIELDS: &'static [(&'static str, usize, usize)];
    /// Hash of the fields alone (names, types, offsets): [`WireLayout::LAYOUT_HASH`] before
    /// the meanings of its coded fields are mixed in. What a schema without them describes.
    const FIELDS_HASH: u64;
    /// Zeroes every wall-clock field (the header's and any field named `*_wall_ns`): what
    /// remains is identical between two lockstep runs of the same graph and seed.
    fn clear_wall_times(&mut self);
}

/// FNV-1a, usable in `const` context.
pub const fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash = 0xcbf2_9ce4_8422_2325_u64;
    let mut i = 0;
    while i < bytes.len() {
        hash ^= bytes[i] as u64;
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    hash
}

/// Mixes `value` into `hash` (FNV-1a over its little-endian bytes).
pub const fn mix(hash: u64, value: u64) -> u64 {
    let bytes = value.to_le_bytes();
    let mut h = hash;
    let mut i = 0;
    while i < 8 {
        h ^= bytes[i] as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    h
}

/// Hash of named values that a coded field's numbers mean, from the values themselves:
/// `meanings_hash!(MOTION_VELOCITY, MOTION_GAIT_PERIOD)`, `meanings_hash!(Self::Ready, ...)`.
/// A renamed or renumbered value changes it.
#[macro_export]
#[doc(hidden)]
macro_rules! meanings_hash {
    ($($value:expr),* $(,)?) => {{
        let mut h = $crate::fnv1a(b"meanings");
        $(
            h = $crate::layout::mix(h, $crate::fnv1a(stringify!($value).as_bytes()));
            h = $crate::layout::mix(h, ($value) as u64);
        )*
        h
    }};
}

/// Defines a `#[repr(u32)]` enum carried on the wire as a `u32`, with `from_wire` and
/// `MEANINGS` (its variants' names and values, for the layout hash of the sample that
/// carries it), both from the one list of variants.
#[macro_export]
#[doc(hidden)]
macro_rules! wire_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident {
            $( $(#[$variant_meta:meta])* $variant:ident = $value:literal ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(u32)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum $name {
            $( $(#[$variant_meta])* $variant = $value ),*
        }

        impl $name {
            /// The variants' names and values (see [`crate::meanings_hash`]).
            pub const MEANINGS: u64 = $crate::meanings_hash!($(Self::$variant),*);

            /// Decodes a wire value.
            pub fn from_wire(value: u32) -> Option<Self> {
                match value {
                    $( $value => Some(Self::$variant), )*
                    _ => None,
                }
            }
        }
    };
}

macro_rules! primitive_layout {
    ($($t:ty),*) => { $(
        impl WireLayout for $t {
            const LAYOUT_HASH: u64 = fnv1a(stringify!($t).as_bytes());
        }
    )* };
}
primitive_layout!(u8, u16, u32, u64, i8, i16, i32, i64, f32, f64);

impl<T: WireLayout, const N: usize> WireLayout for [T; N] {
    const LAYOUT_HASH: u64 = mix(mix(fnv1a(b"array"), T::LAYOUT_HASH), N as u64);
}

/// Defines a `#[repr(C)]`, `ZeroCopySend`, padding-free struct with its layout hash.
#[macro_export]
#[doc(hidden)]
macro_rules! wire_struct {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$field_meta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
        $(meanings = [$($meaning:expr),* $(,)?];)?
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
        #[repr(C)]
        pub struct $name {
            $( $(#[$field_meta])* pub $field: $ty ),*
        }

        // Padding-free: the struct is exactly the sum of its fields.
        const _: () = assert!(
            core::mem::size_of::<$name>() == 0 $(+ core::mem::size_of::<$ty>())*,
            concat!(stringify!($name), " has padding; reorder or add explicit reserved fields"),
        );

        impl $name {
            /// Hash of the fields alone (see `WireSample::FIELDS_HASH`).
            const FIELDS_ONLY_HASH: u64 = {
                let mut h = $crate::fnv1a(stringify!($name).as_bytes());
                $(
                    h = $crate::layout::mix(h, $crate::fnv1a(stringify!($field).as_bytes()));
                    h = $crate::layout::mix(h, <$ty as $crate::WireLayout>::LAYOUT_HASH);
                    h = $crate::layout::mix(h, core::mem::offset_of!($name, $field) as u64);
                )*
                $crate::layout::mix(h, core::mem::size_of::<$name>() as u64)
            };
        }

        impl $crate::WireLayout for $name {
            const LAYOUT_HASH: u64 = {
                #[allow(unused_mut)]
                let mut h = Self::FIELDS_ONLY_HASH;
                $($( h = $crate::layout::mix(h, $meaning); )*)?
                h
            };
        }

        impl Default for $name {
            fn default() -> Self {
                // SAFETY: every field is a number or a fixed array of numbers (enforced by the
                // `WireLayout` bound above), for which all-zero bytes are a valid value.
                unsafe { core::mem::zeroed() }
            }
        }
    };
}

/// Defines a wire sample: a [`wire_struct!`] whose first field is `header: Header`.
#[macro_export]
#[doc(hidden)]
macro_rules! wire_sample {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$field_meta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
        $(meanings = [$($meaning:expr),* $(,)?];)?
    ) => {
        $crate::wire_struct! {
            $(#[$meta])*
            pub struct $name {
                /// Sequence, tick and timing of this sample.
                pub header: $crate::Header,
                $( $(#[$field_meta])* pub $field: $ty ),*
            }
            $(meanings = [$($meaning),*];)?
        }

        impl $crate::WireSample for $name {
            const TYPE_NAME: &'static str = concat!("kennel::", stringify!($name));
            const FIELDS_HASH: u64 = Self::FIELDS_ONLY_HASH;
            const FIELDS: &'static [(&'static str, usize, usize)] = &[
                ("header", 0, core::mem::size_of::<$crate::Header>()),
                $((
                    stringify!($field),
                    core::mem::offset_of!($name, $field),
                    core::mem::size_of::<$ty>(),
                )),*
            ];
            fn header(&self) -> &$crate::Header {
                &self.header
            }
            fn header_mut(&mut self) -> &mut $crate::Header {
                &mut self.header
            }
            fn clear_wall_times(&mut self) {
                self.header.publish_wall_ns = 0;
                self.header.origin_wall_ns = 0;
                $(
                    if stringify!($field).ends_with("_wall_ns") {
                        self.$field = Default::default();
                    }
                )*
            }
        }
    };
}
