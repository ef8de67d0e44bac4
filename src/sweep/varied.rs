//! What a sweep varies, key by key: `--vary KEY=VALUES`, a comma list or a range
//! `START:STOP:STEP`, and the values a range works out one at a time.

use serde::{Deserialize, Serialize};

use super::DEFAULT_MAX_ROWS;
use crate::error::{Error, Result};

/// One varied key and its values (TOML literals, as `--set` takes them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Varied {
    /// The scenario key.
    pub key: String,
    /// Its values, as given.
    pub values: Values,
}

/// A varied key's values: a list as given, or a range `START:STOP:STEP` whose values are worked
/// out one at a time, so a sweep of many rows holds none of them. Either is a list of strings
/// in documents (a range read back is a list of the same values, and equal to it).
#[derive(Debug, Clone)]
pub enum Values {
    /// The values as listed.
    List(Vec<String>),
    /// `count` values from `start`, `step` apart.
    Range {
        /// The first value.
        start: f64,
        /// The step between values.
        step: f64,
        /// How many values.
        count: usize,
    },
}

impl Values {
    /// How many values.
    pub fn len(&self) -> usize {
        match self {
            Values::List(values) => values.len(),
            Values::Range { count, .. } => *count,
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i`, if there is one.
    pub fn get(&self, i: usize) -> Option<std::borrow::Cow<'_, str>> {
        match self {
            Values::List(values) => values.get(i).map(|v| v.as_str().into()),
            Values::Range { start, step, count } => {
                (i < *count).then(|| format_number(start + i as f64 * step).into())
            }
        }
    }

    /// The values in order.
    pub fn iter(&self) -> impl Iterator<Item = std::borrow::Cow<'_, str>> + '_ {
        (0..self.len()).filter_map(|i| self.get(i))
    }

    /// Whether two values can be the same string (a range's never are: it climbs).
    pub fn may_repeat(&self) -> bool {
        matches!(self, Values::List(_))
    }

    /// The values as a list.
    pub fn to_vec(&self) -> Vec<String> {
        self.iter().map(|v| v.into_owned()).collect()
    }
}

impl PartialEq for Values {
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

impl Serialize for Values {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

impl<'de> Deserialize<'de> for Values {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        Vec::<String>::deserialize(d).map(Values::List)
    }
}

impl Varied {
    /// Parses `KEY=VALUES`: a comma list (`control.k_omega=1,2,5`,
    /// `control.follower=heading,stanley`) or a range `START:STOP:STEP`, STOP included when
    /// the steps land on it (`1:5:1` → 1, 2, 3, 4, 5).
    pub fn parse(text: &str) -> Result<Varied> {
        let usage = |why: &str| Error::Usage(format!("--vary {text:?}: {why}"));
        let (key, values) = text
            .split_once('=')
            .ok_or_else(|| usage("expected KEY=VALUES, e.g. control.k_omega=1,2,5 or 1:5:1"))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(usage("the key is empty"));
        }
        let values = values.trim();
        let parts: Vec<&str> = values.split(':').collect();
        let values = if parts.len() == 3 {
            let number = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| usage(&format!("{s:?} in the range is not a number")))
            };
            let (start, stop, step) = (number(parts[0])?, number(parts[1])?, number(parts[2])?);
            if step <= 0.0 {
                return Err(usage("the step must be greater than 0"));
            }
            if stop < start {
                return Err(usage("the range runs backwards: STOP is below START"));
            }
            let count = ((stop - start) / step + 1e-9).floor() as usize + 1;
            if count > DEFAULT_MAX_ROWS * 10 {
                return Err(usage(&format!("the range has {count} values")));
            }
            Values::Range { start, step, count }
        } else {
            let list: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
            if list.iter().any(String::is_empty) {
                return Err(usage("a value is empty"));
            }
            Values::List(list)
        };
        Ok(Varied {
            key: key.to_string(),
            values,
        })
    }
}

/// A number as a short TOML literal: integers without a fraction, others rounded to 12
/// significant digits (so 0.1 + 0.2 steps print as 0.3).
fn format_number(v: f64) -> String {
    let rounded = format!("{:.12e}", v).parse::<f64>().unwrap_or(v);
    if rounded.fract() == 0.0 && rounded.abs() < 1e15 {
        format!("{rounded:.0}")
    } else {
        format!("{rounded}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_lists_or_inclusive_ranges() {
        let v = Varied::parse("control.k_omega=1:5:1").unwrap();
        assert_eq!(v.values.to_vec(), ["1", "2", "3", "4", "5"]);
        let v = Varied::parse("control.r_switch_m=0.1:0.5:0.2").unwrap();
        assert_eq!(v.values.to_vec(), ["0.1", "0.3", "0.5"]);
        let v = Varied::parse("control.k_omega=1:4.5:2").unwrap();
        assert_eq!(v.values.to_vec(), ["1", "3"], "4.5 is not landed on");
        let v = Varied::parse("control.follower=heading, stanley").unwrap();
        assert_eq!(v.values.to_vec(), ["heading", "stanley"]);
        for bad in [
            "k",
            "=1",
            "control.k_omega=",
            "control.k_omega=5:1:1",
            "control.k_omega=1:5:0",
            "control.k_omega=1:x:1",
            "control.k_omega=1,,2",
        ] {
            assert!(Varied::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn numbers_print_short() {
        assert_eq!(format_number(3.0), "3");
        assert_eq!(format_number(0.1 + 0.2), "0.3");
        assert_eq!(format_number(-0.5), "-0.5");
    }
}
