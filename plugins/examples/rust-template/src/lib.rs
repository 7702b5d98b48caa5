//! A tmpnav motion-cost plugin in Rust, meant to be copied.
//!
//! The cost of a motion is the Manhattan distance between the centres (area centroids)
//! of the region the robot is in and the target region, times an optional `scale`. The
//! attachment state is the name of the region the robot is in (UTF-8 bytes); it starts
//! in the region of kind `start` (or `start=NAME`). Indirect fluents: `external` (the
//! cost) and `bound` (0: no uncertainty in this model). Trigger fluent: `triggered`.
//!
//! Everything a plugin needs is in [`tmpnav_abi::MotionCostPlugin`]; the last line,
//! `export_plugin!`, makes this crate's `cdylib` a plugin. No `unsafe` anywhere: the SDK
//! checks the host's pointers, and turns `Err` and panics into error returns.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::ffi::CStr;
use tmpnav_abi::{Answer, Call, MotionCostPlugin, MotionPlan, Waypoint};

/// The part of a scenario file this plugin reads; other fields are ignored.
#[derive(Deserialize)]
struct Scenario {
    regions: Vec<RegionSpec>,
}

#[derive(Deserialize)]
struct RegionSpec {
    name: String,
    #[serde(default)]
    kind: String,
    polygon: Vec<[f64; 2]>,
}

/// The plugin's context: region centres by name.
pub struct ManhattanCost {
    centres: BTreeMap<String, [f64; 2]>,
    start: String,
    scale: f64,
}

/// Area centroid of a simple polygon (vertex mean when it is degenerate).
fn centroid(polygon: &[[f64; 2]]) -> [f64; 2] {
    let n = polygon.len();
    let (mut area2, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let [x0, y0] = polygon[i];
        let [x1, y1] = polygon[(i + 1) % n];
        let cross = x0 * y1 - x1 * y0;
        area2 += cross;
        sx += (x0 + x1) * cross;
        sy += (y0 + y1) * cross;
    }
    if area2.abs() > 1e-12 {
        [sx / (3.0 * area2), sy / (3.0 * area2)]
    } else {
        let mean = |k: usize| polygon.iter().map(|p| p[k]).sum::<f64>() / n as f64;
        [mean(0), mean(1)]
    }
}

impl ManhattanCost {
    fn centre(&self, region: &str) -> Result<[f64; 2], String> {
        self.centres
            .get(region)
            .copied()
            .ok_or_else(|| format!("region `{region}` is not in the scenario"))
    }

    fn distance(&self, from: &str, to: &str) -> Result<f64, String> {
        let (a, b) = (self.centre(from)?, self.centre(to)?);
        Ok(self.scale * ((a[0] - b[0]).abs() + (a[1] - b[1]).abs()))
    }

    /// The region the robot is in, from the state bytes.
    fn current<'a>(&self, state: &'a [u8]) -> Result<&'a str, String> {
        let region = std::str::from_utf8(state).map_err(|_| "state is not a region name")?;
        self.centre(region)?;
        Ok(region)
    }
}

/// `(from, to)` of a `(triggered ?from ?to)` call.
fn endpoints<'a>(call: &Call<'a>) -> Result<(&'a str, &'a str), String> {
    match call.trigger_args {
        [from, to] => Ok((from, to)),
        other => Err(format!(
            "expected (triggered ?from ?to), got {} arguments",
            other.len()
        )),
    }
}

impl MotionCostPlugin for ManhattanCost {
    const NAME: &'static CStr = c"rust-template";
    const VERSION: &'static CStr = c"0.1.0";
    const DESCRIPTION: &'static CStr = c"Manhattan distance between region centres (Rust template)";

    fn create(params: &[(&str, &str)], scenario: &str) -> Result<Self, String> {
        let mut scale = 1.0;
        let mut start = None;
        for &(key, value) in params {
            match key {
                "scale" => {
                    scale = value
                        .parse::<f64>()
                        .ok()
                        .filter(|s| s.is_finite() && *s > 0.0)
                        .ok_or_else(|| {
                            format!("parameter scale={value}: expected a positive number")
                        })?;
                }
                "start" => start = Some(value.to_owned()),
                // The host's own parameters (scenario path and directory): not needed here.
                reserved if reserved.starts_with("tmpnav.") => {}
                other => return Err(format!("unknown parameter `{other}` (known: scale, start)")),
            }
        }
        let scenario: Scenario =
            serde_json::from_str(scenario).map_err(|e| format!("scenario JSON: {e}"))?;
        let mut centres = BTreeMap::new();
        for (i, region) in scenario.regions.iter().enumerate() {
            if region.polygon.len() < 3 {
                return Err(format!("regions[{i}].polygon: needs at least three points"));
            }
            centres.insert(region.name.clone(), centroid(&region.polygon));
        }
        let start = match start {
            Some(name) if centres.contains_key(&name) => name,
            Some(name) => return Err(format!("parameter start={name}: no such region")),
            None => scenario
                .regions
                .iter()
                .find(|r| r.kind == "start")
                .map(|r| r.name.clone())
                .ok_or("no region of kind \"start\" (give start=NAME)")?,
        };
        Ok(ManhattanCost {
            centres,
            start,
            scale,
        })
    }

    fn indirect_fluents(&self) -> Vec<String> {
        vec!["external".to_owned(), "bound".to_owned()]
    }

    fn trigger_fluent(&self) -> String {
        "triggered".to_owned()
    }

    fn initial_state(&self) -> Result<Vec<u8>, String> {
        Ok(self.start.as_bytes().to_vec())
    }

    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, String> {
        let (_, to) = endpoints(call)?;
        let here = self.current(call.state)?;
        Ok(Answer {
            feasible: true,
            values: vec![self.distance(here, to)?, 0.0],
            state: to.as_bytes().to_vec(),
        })
    }

    /// Exact: the robot is always in the `from` region of the trigger.
    fn lower_bound(&self, call: &Call<'_>) -> Result<Option<Vec<f64>>, String> {
        let (from, to) = endpoints(call)?;
        Ok(Some(vec![self.distance(from, to)?, 0.0]))
    }

    /// Equal regions are equal states; different regions cannot be compared.
    fn dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, String> {
        Ok((a == b).then_some(true))
    }

    /// The L-shaped route: along x first, then along y.
    fn motion_plan(&self, call: &Call<'_>) -> Result<Option<MotionPlan>, String> {
        let (_, to) = endpoints(call)?;
        let a = self.centre(self.current(call.state)?)?;
        let b = self.centre(to)?;
        let point = |x: f64, y: f64, heading: f64| Waypoint {
            pose: [x, y, heading],
            covariance: [0.0; 9],
            node: None,
        };
        let heading_x = if b[0] < a[0] {
            std::f64::consts::PI
        } else {
            0.0
        };
        let heading_y = (b[1] - a[1]).signum() * std::f64::consts::FRAC_PI_2;
        Ok(Some(MotionPlan {
            instantiation: format!("{to}#centre"),
            waypoints: vec![
                point(a[0], a[1], heading_x),
                point(b[0], a[1], heading_y),
                point(b[0], b[1], heading_y),
            ],
        }))
    }
}

tmpnav_abi::export_plugin!(ManhattanCost);

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const SCENARIO: &str = r#"{"regions": [
        {"name": "s", "kind": "start", "polygon": [[0, 0], [2, 0], [2, 2], [0, 2]]},
        {"name": "a", "kind": "cubicle", "polygon": [[10, 4], [12, 4], [12, 6], [10, 6]]},
        {"name": "t", "kind": "goal", "polygon": [[0, 0], [3, 0], [0, 3]]}
    ], "landmarks": []}"#;

    fn call<'a>(trigger: &'a [&'a str], state: &'a [u8]) -> Call<'a> {
        Call {
            action: "goto_region",
            args: trigger,
            trigger_args: trigger,
            state,
            is_heuristic: false,
        }
    }

    #[test]
    fn costs_are_manhattan_distances_between_centroids() {
        let plugin = ManhattanCost::create(&[], SCENARIO).unwrap();
        let start = plugin.initial_state().unwrap();
        assert_eq!(start, b"s");
        // Centres (1, 1) and (11, 5): |10| + |4| = 14.
        let answer = plugin.evaluate(&call(&["s", "a"], &start)).unwrap();
        assert_eq!(answer.values, vec![14.0, 0.0]);
        assert_eq!(answer.state, b"a");
        // The triangle's centroid is (1, 1): the same centre as `s`.
        let back = plugin.evaluate(&call(&["a", "t"], &answer.state)).unwrap();
        assert!((back.values[0] - 14.0).abs() < 1e-12);
    }

    #[test]
    fn parameters_are_checked() {
        let scaled = ManhattanCost::create(&[("scale", "0.5")], SCENARIO).unwrap();
        let answer = scaled.evaluate(&call(&["s", "a"], b"s")).unwrap();
        assert_eq!(answer.values[0], 7.0);
        let err = ManhattanCost::create(&[("speed", "1")], SCENARIO)
            .err()
            .unwrap();
        assert_eq!(err, "unknown parameter `speed` (known: scale, start)");
        let err = ManhattanCost::create(&[("scale", "-1")], SCENARIO)
            .err()
            .unwrap();
        assert_eq!(err, "parameter scale=-1: expected a positive number");
    }

    #[test]
    fn the_motion_plan_is_l_shaped_and_as_long_as_the_cost() {
        let plugin = ManhattanCost::create(&[], SCENARIO).unwrap();
        let plan = plugin
            .motion_plan(&call(&["s", "a"], b"s"))
            .unwrap()
            .unwrap();
        let length: f64 = plan
            .waypoints
            .windows(2)
            .map(|w| (w[1].pose[0] - w[0].pose[0]).abs() + (w[1].pose[1] - w[0].pose[1]).abs())
            .sum();
        assert_eq!(length, 14.0);
        assert_eq!(plan.instantiation, "a#centre");
    }
}
