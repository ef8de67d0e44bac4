//! The `section!` macro: each scenario section declared once, as its complete struct and as the
//! patch (every key optional) that TOML text deserialises into.

/// Declares a scenario section twice: the complete struct, and a private patch where every key is
/// optional. Patches are what TOML text deserialises into, so unknown keys and wrong types are
/// reported by the TOML parser with their line and column. Keys listed under `optional` may be
/// absent from the embedded default too (TOML has no null): absent means "not asked for". Keys
/// listed under `nested` are sub-tables (`[control.mppi]`), each a section of its own whose patch
/// is merged key by key.
macro_rules! section {
    ($(#[$meta:meta])* $name:ident, $patch:ident, $key:literal {
        $($(#[doc = $doc:literal])* $field:ident : $ty:ty),* $(,)?
    } $(optional {
        $($(#[doc = $opt_doc:literal])* $opt:ident : $opt_ty:ty),* $(,)?
    })? $(nested {
        $($(#[doc = $nest_doc:literal])* $nest:ident : $nest_ty:ty => $nest_patch:ty),* $(,)?
    })?) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Serialize)]
        #[allow(non_snake_case)] // MPPI's critics keep Nav2's names: `[control.mppi.CostCritic]`.
        pub struct $name {
            $($(#[doc = $doc])* pub $field: $ty,)*
            $($(
                $(#[doc = $opt_doc])*
                #[serde(skip_serializing_if = "Option::is_none")]
                pub $opt: Option<$opt_ty>,
            )*)?
            $($($(#[doc = $nest_doc])* pub $nest: $nest_ty,)*)?
        }

        impl $name {
            /// This section's keys as (`section.key`, its doc comment), in declaration order:
            /// the source of the key reference in docs/scenarios.md.
            pub const KEYS: &'static [(&'static str, &'static str)] = &[
                $((concat!($key, ".", stringify!($field)), concat!($($doc, "\n"),*)),)*
                $($((concat!($key, ".", stringify!($opt)), concat!($($opt_doc, "\n"),*)),)*)?
            ];
        }

        #[derive(Debug, Default, Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(non_snake_case)]
        pub(super) struct $patch {
            $(#[serde(default)] pub(super) $field: Option<$ty>,)*
            $($(#[serde(default)] pub(super) $opt: Option<$opt_ty>,)*)?
            $($(#[serde(default)] pub(super) $nest: Option<$nest_patch>,)*)?
        }

        impl $patch {
            pub(super) fn apply(self, to: &mut $name) {
                $(if let Some(value) = self.$field { to.$field = value; })*
                $($(if let Some(value) = self.$opt { to.$opt = Some(value); })*)?
                $($(if let Some(patch) = self.$nest { patch.apply(&mut to.$nest); })*)?
            }

            pub(super) fn complete(self) -> Result<$name> {
                Ok($name {
                    $($field: self.$field.ok_or_else(|| ScenarioError::new(
                        "embedded default scenario",
                        format!("missing key `{}.{}`", $key, stringify!($field)),
                    ))?,)*
                    $($($opt: self.$opt,)*)?
                    $($($nest: self.$nest.ok_or_else(|| ScenarioError::new(
                        "embedded default scenario",
                        format!("missing section [{}.{}]", $key, stringify!($nest)),
                    ))?.complete()?,)*)?
                })
            }
        }
    };
}
