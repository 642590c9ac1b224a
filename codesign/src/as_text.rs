//! Outcome values serialised as their documented text.
//!
//! The result document records outcomes (a violation, a failure reason, a search method, a
//! skip reason) as short strings (`"min_decay_rate"`, `"trial failed: diverged"`,
//! `"brent (converged, 8 evaluations)"`); in the library they are enums that code matches on.
//! [`serde_as_text!`] ties the two: `Serialize` writes the value's `Display`, `Deserialize`
//! reads it back through its `FromStr` (which says what of the value the text records).

/// Implements `Serialize` as `Display` and `Deserialize` through `FromStr` for a type.
macro_rules! serde_as_text {
    ($t:ty) => {
        impl serde::Serialize for $t {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.collect_str(self)
            }
        }

        impl<'de> serde::Deserialize<'de> for $t {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let text = <String as serde::Deserialize>::deserialize(d)?;
                text.parse().map_err(serde::de::Error::custom)
            }
        }
    };
}

pub(crate) use serde_as_text;
