//! A scenario value given once for every unit or as an array of n, one per unit.

use serde::de::{DeserializeOwned, Error as _};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;

/// `x` (the same for every unit) or `[x_1, …, x_n]` in a scenario file.
#[derive(Clone, Debug, PartialEq)]
pub enum PerUnit<T> {
    /// One value for every unit.
    All(T),
    /// One value per unit, unit 1 first.
    Each(Vec<T>),
}

impl<T> PerUnit<T> {
    /// The value of unit `i` (0-based). For [`PerUnit::Each`], `i` must be below its length
    /// (checked by [`PerUnit::check_len`]).
    pub fn get(&self, i: usize) -> &T {
        match self {
            Self::All(v) => v,
            Self::Each(v) => &v[i],
        }
    }

    /// Every value given, with its JSON path (`field` or `field[i]`).
    pub fn entries<'a>(&'a self, field: &'a str) -> impl Iterator<Item = (String, &'a T)> + 'a {
        let (all, each) = match self {
            Self::All(v) => (Some(v), &[][..]),
            Self::Each(v) => (None, &v[..]),
        };
        all.into_iter().map(move |v| (field.to_string(), v)).chain(
            each.iter()
                .enumerate()
                .map(move |(i, v)| (format!("{field}[{i}]"), v)),
        )
    }

    /// An array must have exactly `n` entries.
    pub fn check_len(
        &self,
        field: &str,
        n: usize,
    ) -> Result<(), crate::base::error::ScenarioError> {
        match self {
            Self::Each(v) if v.len() != n => Err(crate::base::error::ScenarioError::invalid(
                field,
                format!("an array of {}", v.len()),
                format!("one value for every unit or an array of n = {n}"),
            )),
            _ => Ok(()),
        }
    }
}

impl<T: Serialize> Serialize for PerUnit<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::All(v) => v.serialize(s),
            Self::Each(v) => v.serialize(s),
        }
    }
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for PerUnit<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // An array is always "one per unit" (no T of ours is itself an array).
        match Value::deserialize(d)? {
            Value::Array(a) => a
                .into_iter()
                .enumerate()
                .map(|(i, v)| {
                    serde_json::from_value(v).map_err(|e| D::Error::custom(format!("[{i}]: {e}")))
                })
                .collect::<Result<_, _>>()
                .map(Self::Each),
            v => serde_json::from_value(v)
                .map(Self::All)
                .map_err(D::Error::custom),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_or_n() {
        let a: PerUnit<f64> = serde_json::from_str("2.5").unwrap();
        assert_eq!(*a.get(7), 2.5);
        let b: PerUnit<f64> = serde_json::from_str("[1, 2, 3]").unwrap();
        assert_eq!(*b.get(1), 2.0);
        assert!(b.check_len("f", 3).is_ok());
        let e = b.check_len("f", 2).unwrap_err().to_string();
        assert!(e.contains("f = an array of 3"), "{e}");
        let paths: Vec<String> = b.entries("x").map(|(p, _)| p).collect();
        assert_eq!(paths, ["x[0]", "x[1]", "x[2]"]);
        assert_eq!(serde_json::to_string(&b).unwrap(), "[1.0,2.0,3.0]");
        assert!(serde_json::from_str::<PerUnit<f64>>("\"x\"").is_err());
    }
}
