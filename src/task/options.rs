//! The option values every task kind shares, each with one text form (`FromStr`, what the
//! command line parses) and one JSON form (`Deserialize`, what an HTTP body or Python's
//! keywords give): closure, boxes, lists, descriptor names, design bounds, timing, method.

use std::fmt;
use std::str::FromStr;

use clap::Args;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::{echo, Error, Result};
use crate::mechanism::bounds::DesignBounds;
use crate::shape::descriptor::DescriptorKind;
use crate::synth::Timing;

/// `--open` / `--closed`: overrides the detection of whether a task closes. In JSON,
/// `"closed": false` means open as `"open": true` does.
#[derive(Args, Clone, Copy, Debug, Default, Deserialize, Serialize)]
#[serde(default)]
pub struct ClosureFlags {
    /// Treat the task as open (a portion to follow; a B-spline motion not periodic),
    /// overriding detection.
    #[arg(
        long,
        num_args = 0,
        default_missing_value = "true",
        conflicts_with = "closed"
    )]
    pub open: Option<bool>,
    /// Treat the task as closed (periodic), overriding detection.
    #[arg(long, num_args = 0, default_missing_value = "true")]
    pub closed: Option<bool>,
}

impl ClosureFlags {
    /// `Some(true)` closed, `Some(false)` open, `None` to detect it.
    pub fn closed(&self) -> Result<Option<bool>> {
        match (self.closed, self.open) {
            (Some(c), Some(o)) if c == o => Err(Error::InvalidOption(
                "`open` and `closed` contradict each other".into(),
            )),
            (Some(c), _) => Ok(Some(c)),
            (None, Some(o)) => Ok(Some(!o)),
            (None, None) => Ok(None),
        }
    }
}

/// A comma-separated list (`3,5,8`, `crank-rocker,double-crank`); in JSON a list or the
/// same comma-separated text.
#[derive(Clone, Debug, PartialEq)]
pub struct List<T>(pub Vec<T>);

impl<T: FromStr> FromStr for List<T>
where
    T::Err: fmt::Display,
{
    type Err = String;
    fn from_str(text: &str) -> std::result::Result<Self, String> {
        text.split(',')
            .map(|item| {
                let item = item.trim();
                item.parse()
                    .map_err(|e| format!("`{}` in `{}`: {e}", echo(item), echo(text)))
            })
            .collect::<std::result::Result<_, _>>()
            .map(List)
    }
}

impl<T: fmt::Display> fmt::Display for List<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let items: Vec<String> = self.0.iter().map(|t| t.to_string()).collect();
        f.write_str(&items.join(","))
    }
}

impl<'de, T: Deserialize<'de> + FromStr> Deserialize<'de> for List<T>
where
    T::Err: fmt::Display,
{
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Given<T> {
            Text(String),
            Items(Vec<T>),
        }
        match Given::<T>::deserialize(d).map_err(|_| {
            serde::de::Error::custom("must be a list, or its items separated by commas")
        })? {
            Given::Text(text) => text.parse().map_err(serde::de::Error::custom),
            Given::Items(items) => Ok(List(items)),
        }
    }
}

impl<T: Serialize> Serialize for List<T> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

/// An axis-aligned box `X0,Y0,X1,Y1`; in JSON `[x0, y0, x1, y1]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Corners(pub [f64; 4]);

impl FromStr for Corners {
    type Err = String;
    fn from_str(text: &str) -> std::result::Result<Self, String> {
        let List(values) = text.parse::<List<f64>>()?;
        Corners::of(&values)
    }
}

impl Corners {
    fn of(values: &[f64]) -> std::result::Result<Corners, String> {
        match *values {
            [x0, y0, x1, y1] => Ok(Corners([x0, y0, x1, y1])),
            _ => Err(format!(
                "takes four numbers X0,Y0,X1,Y1, got {}",
                values.len()
            )),
        }
    }
}

impl<'de> Deserialize<'de> for Corners {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let List(values) = List::<f64>::deserialize(d)?;
        Corners::of(&values).map_err(serde::de::Error::custom)
    }
}

/// The choices of a text option, for messages: "must be one of a, b, got `x`".
pub(crate) fn one_of(names: &[&str], got: &str) -> String {
    format!("must be one of {}, got `{}`", names.join(", "), echo(got))
}

/// Text forms of an option's enum: `FromStr`, `Display`, `Serialize` and `Deserialize` by
/// the same names.
macro_rules! text_option {
    ($type:ty { $($variant:path => $name:literal),+ $(,)? }) => {
        impl std::str::FromStr for $type {
            type Err = String;
            fn from_str(text: &str) -> std::result::Result<Self, String> {
                match text {
                    $($name => Ok($variant),)+
                    other => Err($crate::task::options::one_of(&[$($name),+], other)),
                }
            }
        }
        impl std::fmt::Display for $type {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(match self { $($variant => $name,)+ })
            }
        }
        text_option!(@serde $type);
    };
    (@serde $type:ty) => {
        impl<'de> serde::Deserialize<'de> for $type {
            fn deserialize<D: serde::Deserializer<'de>>(
                d: D,
            ) -> std::result::Result<Self, D::Error> {
                let text = <String as serde::Deserialize>::deserialize(d)?;
                text.parse().map_err(serde::de::Error::custom)
            }
        }
    };
}
pub(crate) use text_option;

/// A descriptor kind by its stable name (`--descriptor`).
impl<'de> Deserialize<'de> for DescriptorKind {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        DescriptorKind::from_name(&text).ok_or_else(|| {
            let names: Vec<_> = DescriptorKind::ALL.iter().map(|k| k.name()).collect();
            serde::de::Error::custom(one_of(&names, &text))
        })
    }
}

impl Serialize for DescriptorKind {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

text_option!(Timing {
    Timing::InputAngle => "input-angle",
    Timing::ArcLength => "arc-length",
});

/// Where the four-bar synthesis starts its search (`--method`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Simulated annealing over the design space.
    #[default]
    Anneal,
    /// The direct grid search.
    Grid,
    /// The library's best path candidates.
    Library,
}

text_option!(Method {
    Method::Anneal => "anneal",
    Method::Grid => "grid",
    Method::Library => "library",
});

/// The design constraints of the queries (`--max-link-ratio`, ...); a list is
/// comma-separated text or, in JSON, a list of names.
#[derive(Args, Clone, Debug, Default, Deserialize, Serialize)]
#[command(next_help_heading = "Design constraints")]
#[serde(default)]
pub struct DesignRequest {
    /// Longest link over shortest at most K (four-bars; trammels: a/b).
    #[arg(long, value_name = "K")]
    pub max_link_ratio: Option<f64>,
    /// Every fixed pivot inside this box, task coordinates.
    #[arg(long, value_name = "X0,Y0,X1,Y1", allow_hyphen_values = true)]
    pub pivots_in: Option<Corners>,
    /// Grashof classes allowed (four-bars): crank-rocker, double-crank, double-rocker,
    /// rocker-crank, triple-rocker, change-point.
    #[arg(long, value_name = "CLASS[,CLASS]")]
    pub grashof: Option<List<String>>,
    /// Transmission angle kept within [DEG, 180 - DEG] over the task (four-bars).
    #[arg(long, value_name = "DEG")]
    pub min_transmission: Option<f64>,
    /// Mechanism types wanted, e.g. four-bar,crank.
    #[arg(long, value_name = "TYPE[,TYPE]")]
    pub types: Option<List<String>>,
}

impl DesignRequest {
    /// The bounds, checked; `types` lists the type names the task answers with.
    pub fn bounds(&self, types: &[&str]) -> Result<DesignBounds> {
        let bounds = DesignBounds {
            max_link_ratio: self.max_link_ratio,
            pivots_in: self.pivots_in.map(|c| c.0),
            grashof: match &self.grashof {
                Some(list) => DesignBounds::parse_grashof(&list.to_string())?,
                None => Vec::new(),
            },
            min_transmission_deg: self.min_transmission,
            types: match &self.types {
                Some(list) => DesignBounds::parse_types(&list.to_string(), types)?,
                None => Vec::new(),
            },
        };
        bounds.validate()?;
        Ok(bounds)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_and_json_forms_agree() {
        let text: List<f64> = "3, 5,8".parse().unwrap();
        let json: List<f64> = serde_json::from_str("[3, 5, 8]").unwrap();
        let json_text: List<f64> = serde_json::from_str("\"3,5,8\"").unwrap();
        assert_eq!(text, json);
        assert_eq!(text, json_text);
        assert!("3,x".parse::<List<f64>>().unwrap_err().contains("`x`"));
        let c: Corners = "-6,-3,6,3".parse().unwrap();
        assert_eq!(c, serde_json::from_str("[-6, -3, 6, 3]").unwrap());
        assert!("1,2,3".parse::<Corners>().unwrap_err().contains("got 3"));
        assert_eq!("arc-length".parse::<Timing>().unwrap(), Timing::ArcLength);
        let e = serde_json::from_str::<Method>("\"walk\"")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("must be one of anneal, grid, library, got `walk`"),
            "{e}"
        );
        assert_eq!(Method::Library.to_string(), "library");
    }

    #[test]
    fn closure_reads_either_key() {
        let c = |open, closed| ClosureFlags { open, closed }.closed();
        assert_eq!(c(None, None).unwrap(), None);
        assert_eq!(c(Some(true), None).unwrap(), Some(false));
        assert_eq!(c(None, Some(false)).unwrap(), Some(false));
        assert!(c(Some(true), Some(true)).is_err());
    }
}
