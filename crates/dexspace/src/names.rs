//! The names of the enums a user types: one spelling each, shared by `FromStr`,
//! `Display`, help texts and error messages ([`named_enum!`]), for the CLI and Python
//! alike. The lowest layer (std only), so every module can name its enums.

/// A name that is not one of an enum's spellings.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}`: expected {}", one_of(.accepted))]
pub struct UnknownName {
    /// What was being named, e.g. `task`.
    pub what: &'static str,
    /// The text given.
    pub text: String,
    /// Every accepted spelling.
    pub accepted: &'static [&'static str],
}

/// `a, b or c`.
pub(crate) fn one_of(names: &[&str]) -> String {
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => names.join(""),
    }
}

/// An enum a user types by name: its spellings, in the order of its variants
/// (for help texts and error messages).
pub trait Named: Sized + Copy + std::str::FromStr<Err = UnknownName> + std::fmt::Display + 'static {
    /// Every spelling.
    const NAMES: &'static [&'static str];
}

/// `FromStr`, `Display` and the list of spellings (`NAMES`) of an enum a user types,
/// from one table of `variant => "name"`: the spelling of the CLI and of Python.
macro_rules! named_enum {
    ($ty:ty, $what:literal, { $($variant:path => $name:literal),+ $(,)? }) => {
        impl $crate::names::Named for $ty {
            const NAMES: &'static [&'static str] = &[$($name),+];
        }

        impl $ty {
            /// The spelling of the CLI and of Python.
            pub fn name(self) -> &'static str {
                match self {
                    $($variant => $name),+
                }
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $ty {
            type Err = $crate::names::UnknownName;
            fn from_str(text: &str) -> Result<Self, Self::Err> {
                match text.trim() {
                    $($name => Ok($variant),)+
                    _ => Err($crate::names::UnknownName {
                        what: $what,
                        text: text.to_string(),
                        accepted: <Self as $crate::names::Named>::NAMES,
                    }),
                }
            }
        }
    };
}

pub(crate) use named_enum;
