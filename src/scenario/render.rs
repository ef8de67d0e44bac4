//! `[render]`: how the comparison clip looks, where the scenario rather than the command line
//! says so.

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[render]`: the look of the comparison clip and its frames.
    RenderParams, RenderPatch, "render" {
        /// The sun's shadows of the robots and walls on the ground of the chase views. Default
        /// true.
        shadows: bool,
        /// MPPI runs: draw this many of the trajectories sampled at each control tick, and the
        /// optimal one, thin and translucent in the chase and map views (0: none). Default 0.
        mppi_samples: u32,
        /// Runs on AMCL (`sensing.source = "amcl"`): draw the last scan's returns as points in
        /// the chase and map views. Default true.
        lidar: bool,
        /// Runs on AMCL: draw the particle cloud of the filter's last update as dots in the
        /// chase and map views. Default true.
        particles: bool,
        /// What the map panel frames: `"auto"` (the map's known part and everything the runs
        /// use, path, traces, start and goal, with a margin), `"all"` (the whole map) or
        /// `[x0, y0, x1, y1]` in metres. Default auto.
        map_region: MapRegion,
    } optional {
        /// The chase views' scale: their cameras' distances, the trace's and path's widths and
        /// the flags are the Husky's times this (the map panel's lines take it too). Absent: by
        /// the first run's robot, its width over the wheels against the builtin Husky's (1 for
        /// the builtin Husky, about 0.24 for a TurtleBot3).
        scale: f64,
    }
}

/// What the map panel frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum MapRegion {
    /// `"auto"` or `"all"`.
    Named(RegionName),
    /// `[x0, y0, x1, y1]`: a rectangle in the map frame (m).
    Rect([f64; 4]),
}

/// The named map regions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RegionName {
    /// The known part of the map and what the runs use, with a margin.
    Auto,
    /// The whole map.
    All,
}

impl<'de> Deserialize<'de> for MapRegion {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Region;
        const EXPECTED: &str = "\"auto\", \"all\" or [x0, y0, x1, y1] in metres";
        impl<'de> serde::de::Visitor<'de> for Region {
            type Value = MapRegion;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(EXPECTED)
            }

            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<MapRegion, E> {
                match v {
                    "auto" => Ok(MapRegion::Named(RegionName::Auto)),
                    "all" => Ok(MapRegion::Named(RegionName::All)),
                    other => Err(E::custom(format!("{other:?}: expected {EXPECTED}"))),
                }
            }

            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<MapRegion, A::Error> {
                let mut rect = Vec::new();
                while let Some(v) = seq.next_element::<f64>()? {
                    rect.push(v);
                }
                <[f64; 4]>::try_from(rect.as_slice())
                    .map(MapRegion::Rect)
                    .map_err(|_| {
                        serde::de::Error::custom(format!(
                            "{} numbers: expected {EXPECTED}",
                            rect.len()
                        ))
                    })
            }
        }
        d.deserialize_any(Region)
    }
}
