//! Per-motor values of an airframe with any motor count, without a heap allocation per tick.
use std::fmt;
use std::ops::{Deref, DerefMut};

use serde::de::{Error as _, SeqAccess, Visitor};
use serde::ser::SerializeSeq;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The most motors an airframe may have (a coaxial hexacopter); the fixed capacity of [`MotorValues`].
pub const MAX_MOTORS: usize = 12;

/// One value per motor (simulator numbering), `len` of them in a fixed-capacity array.
///
/// It reads as a slice (`values[i]`, `.iter()`, `.len()`) and serializes as a JSON array of exactly the active
/// values, so an eight-motor output serializes byte for byte as the former `[f64; 8]`.
#[derive(Clone, Copy, PartialEq)]
pub struct MotorValues {
    values: [f64; MAX_MOTORS],
    len: usize,
}

impl MotorValues {
    /// `len` zeros. Panics if `len > MAX_MOTORS`: the airframe's validation keeps counts within it.
    #[inline]
    pub fn zeros(len: usize) -> Self {
        assert!(len <= MAX_MOTORS, "{len} motors exceed MAX_MOTORS = {MAX_MOTORS}");
        Self {
            values: [0.0; MAX_MOTORS],
            len,
        }
    }

    /// The first `MAX_MOTORS` values of `values` (all of them for any valid airframe).
    #[inline]
    pub fn from_slice(values: &[f64]) -> Self {
        let len = values.len().min(MAX_MOTORS);
        let mut out = Self::zeros(len);
        out.copy_from_slice(&values[..len]);
        out
    }

    #[inline]
    pub fn map(&self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = *self;
        out.iter_mut().for_each(|v| *v = f(*v));
        out
    }
}

impl Default for MotorValues {
    fn default() -> Self {
        Self::zeros(0)
    }
}

// `#[inline]` on these small accessors: the FMU crate reads motor values every tick, and without it they are
// out-of-line calls across the crate boundary (callgrind: ≈ 2 calls a tick).
impl Deref for MotorValues {
    type Target = [f64];
    #[inline]
    fn deref(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

impl DerefMut for MotorValues {
    #[inline]
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.values[..self.len]
    }
}

impl fmt::Debug for MotorValues {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl Serialize for MotorValues {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut seq = serializer.serialize_seq(Some(self.len))?;
        for v in self.iter() {
            seq.serialize_element(v)?;
        }
        seq.end()
    }
}

impl<'de> Deserialize<'de> for MotorValues {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Values;
        impl<'de> Visitor<'de> for Values {
            type Value = MotorValues;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of at most {MAX_MOTORS} numbers")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<MotorValues, A::Error> {
                let mut out = MotorValues::zeros(0);
                while let Some(v) = seq.next_element::<f64>()? {
                    if out.len == MAX_MOTORS {
                        return Err(A::Error::custom(format!("more than {MAX_MOTORS} motor values")));
                    }
                    out.values[out.len] = v;
                    out.len += 1;
                }
                Ok(out)
            }
        }
        deserializer.deserialize_seq(Values)
    }
}
