//! A tmpnav motion-cost plugin in Rust, meant to be copied.
//!
//! The cost of a motion is the Manhattan distance between the centres (area centroids)
//! of the region the robot is in and the target region, times an optional `scale`. The
//! attachment state is the name of the region the robot is in (UTF-8 bytes); it starts
//! in the region of kind `start` (or `start=NAME`). Indirect fluents: `external` (the
//! cost) and `bound` (0: no uncertainty in this model). Trigger fluent: `triggered`.
//!
//! With `pace=1` it shows what ABI 1.1 adds, alternatives: every motion has two outcomes,
//! *fast* (cost `d · (1 + 0.2 f)`, fatigue `f` + 2) and *slow* (cost `d · (1.3 + 0.2 f)`,
//! fatigue unchanged), the fatigue carried in the state (`region|f`). The planner makes
//! both successors and finds the best pace for every trip: fast is cheaper now, slow keeps
//! the later trips cheap ([`MotionCostPlugin::evaluate_alternatives`]).
//!
//! Everything a plugin needs is in [`tmpnav_abi::MotionCostPlugin`]; the last line,
//! `export_plugin!`, makes this crate's `cdylib` a plugin. No `unsafe` anywhere: the SDK
//! checks the host's pointers, and turns `Err` and panics into error returns.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::ffi::CStr;
use tmpnav_abi::{
    Alternative, Alternatives, Answer, Call, MotionCostPlugin, MotionPlan, Request, Waypoint,
};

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
    /// `pace=1`: two alternatives per motion (see the crate docs).
    pace: bool,
}

/// Fatigue a fast trip adds (`pace=1`).
const FAST_TIRES: u32 = 2;
/// Extra cost per unit of fatigue and per metre (`pace=1`).
const PER_FATIGUE: f64 = 0.2;
/// What the slow pace costs more per metre than the fast one (`pace=1`).
const SLOW_EXTRA: f64 = 0.3;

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

    /// The region the robot is in, from the state bytes (`region`, or `region|fatigue`
    /// with `pace=1`).
    fn current<'a>(&self, state: &'a [u8]) -> Result<&'a str, String> {
        Ok(self.position(state)?.0)
    }

    /// The region and the fatigue (0 without `pace=1`) of a state.
    fn position<'a>(&self, state: &'a [u8]) -> Result<(&'a str, u32), String> {
        let text = std::str::from_utf8(state).map_err(|_| "state is not a region name")?;
        let (region, fatigue) = match text.split_once('|') {
            Some((region, f)) if self.pace => (
                region,
                f.parse()
                    .map_err(|_| format!("state `{text}`: bad fatigue"))?,
            ),
            _ => (text, 0),
        };
        self.centre(region)?;
        Ok((region, fatigue))
    }

    fn state(&self, region: &str, fatigue: u32) -> Vec<u8> {
        if self.pace {
            format!("{region}|{fatigue}").into_bytes()
        } else {
            region.as_bytes().to_vec()
        }
    }

    /// The L-shaped route from the state's region to `to`: along x first, then along y.
    fn route(&self, call: &Call<'_>, label: &str) -> Result<MotionPlan, String> {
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
        Ok(MotionPlan {
            instantiation: format!("{to}#{label}"),
            waypoints: vec![
                point(a[0], a[1], heading_x),
                point(b[0], a[1], heading_y),
                point(b[0], b[1], heading_y),
            ],
        })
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
        let mut pace = false;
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
                "pace" => {
                    pace = match value {
                        "0" => false,
                        "1" => true,
                        other => return Err(format!("parameter pace={other}: expected 0 or 1")),
                    }
                }
                // The host's own parameters (scenario path and directory): not needed here.
                reserved if reserved.starts_with("tmpnav.") => {}
                other => {
                    return Err(format!(
                        "unknown parameter `{other}` (known: scale, start, pace)"
                    ));
                }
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
            pace,
        })
    }

    fn indirect_fluents(&self) -> Vec<String> {
        vec!["external".to_owned(), "bound".to_owned()]
    }

    fn trigger_fluent(&self) -> String {
        "triggered".to_owned()
    }

    fn initial_state(&self) -> Result<Vec<u8>, String> {
        Ok(self.state(&self.start, 0))
    }

    /// The one answer: with `pace=1` the fast pace (a host that asks only `evaluate` sees
    /// that one; tmpnav asks [`Self::evaluate_alternatives`]).
    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, String> {
        let (_, to) = endpoints(call)?;
        let (here, fatigue) = self.position(call.state)?;
        let d = self.distance(here, to)?;
        if !self.pace {
            return Ok(Answer {
                feasible: true,
                values: vec![d, 0.0],
                state: self.state(to, 0),
            });
        }
        Ok(Answer {
            feasible: true,
            values: vec![d * (1.0 + PER_FATIGUE * fatigue as f64), 0.0],
            state: self.state(to, fatigue + FAST_TIRES),
        })
    }

    /// ABI 1.1: with `pace=1`, fast and slow, each with its own cost, fatigue and route
    /// label; without it the one answer of `evaluate` (what the SDK's default does).
    fn evaluate_alternatives(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Alternatives, String> {
        if !self.pace {
            let plan = if request.want_motion_plans {
                self.motion_plan(call)?
            } else {
                None
            };
            return Ok(Alternatives::single(self.evaluate(call)?, plan));
        }
        let (_, to) = endpoints(call)?;
        let (here, fatigue) = self.position(call.state)?;
        let d = self.distance(here, to)?;
        let tired = 1.0 + PER_FATIGUE * fatigue as f64;
        let outcome = |cost: f64, after: u32, label: &str| -> Result<Alternative, String> {
            Ok(Alternative {
                feasible: true,
                values: vec![cost, 0.0],
                state: self.state(to, after),
                motion_plan: if request.want_motion_plans {
                    Some(self.route(call, label)?)
                } else {
                    None
                },
            })
        };
        // Both, always: this plugin never leaves one out, so the set is complete.
        Ok(Alternatives {
            items: vec![
                outcome(d * tired, fatigue + FAST_TIRES, "fast")?,
                outcome(d * (tired + SLOW_EXTRA), fatigue, "slow")?,
            ],
            omitted_bound: f64::INFINITY,
            complete: true,
        })
    }

    /// Exact without `pace` (the robot is always in the `from` region of the trigger);
    /// with it, the fast pace without fatigue, the cheapest either pace can be.
    fn lower_bound(&self, call: &Call<'_>) -> Result<Option<Vec<f64>>, String> {
        let (from, to) = endpoints(call)?;
        Ok(Some(vec![self.distance(from, to)?, 0.0]))
    }

    /// Equal regions with no more fatigue dominate (every later trip, at either pace,
    /// costs no more); different regions cannot be compared.
    fn dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, String> {
        let ((ra, fa), (rb, fb)) = (self.position(a)?, self.position(b)?);
        Ok((ra == rb).then_some(fa <= fb))
    }

    /// ABI 1.1: states of different regions never dominate one another, so tmpnav need
    /// only compare states of the same region.
    fn dominance_key(&self, state: &[u8]) -> Result<Vec<u8>, String> {
        Ok(self.current(state)?.as_bytes().to_vec())
    }

    /// The L-shaped route: along x first, then along y.
    fn motion_plan(&self, call: &Call<'_>) -> Result<Option<MotionPlan>, String> {
        Ok(Some(self.route(call, "centre")?))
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
        assert_eq!(err, "unknown parameter `speed` (known: scale, start, pace)");
        let err = ManhattanCost::create(&[("scale", "-1")], SCENARIO)
            .err()
            .unwrap();
        assert_eq!(err, "parameter scale=-1: expected a positive number");
    }

    #[test]
    fn with_pace_every_motion_has_a_fast_and_a_slow_outcome() {
        let plugin = ManhattanCost::create(&[("pace", "1")], SCENARIO).unwrap();
        let start = plugin.initial_state().unwrap();
        assert_eq!(start, b"s|0");
        let request = Request {
            cost_weights: vec![1.0, 0.0],
            floor: 0.0,
            ceiling: f64::INFINITY,
            want_motion_plans: true,
        };
        let set = plugin
            .evaluate_alternatives(&call(&["s", "a"], &start), &request)
            .unwrap();
        assert!(set.complete);
        let [fast, slow] = &set.items[..] else {
            panic!("{set:?}")
        };
        assert_eq!((fast.values[0], fast.state.as_slice()), (14.0, &b"a|2"[..]));
        assert_eq!(
            (slow.values[0], slow.state.as_slice()),
            (14.0 * 1.3, &b"a|0"[..])
        );
        assert_eq!(slow.motion_plan.as_ref().unwrap().instantiation, "a#slow");
        // From the tired state, fast costs 14 · 1.4 and slow 14 · 1.7.
        let tired = plugin
            .evaluate_alternatives(&call(&["a", "s"], &fast.state), &request)
            .unwrap();
        assert!((tired.items[0].values[0] - 14.0 * 1.4).abs() < 1e-12);
        assert!((tired.items[1].values[0] - 14.0 * 1.7).abs() < 1e-12);
        assert_eq!(plugin.dominates(b"a|0", b"a|2").unwrap(), Some(true));
        assert_eq!(plugin.dominates(b"a|2", b"a|0").unwrap(), Some(false));
        assert_eq!(plugin.dominance_key(b"a|2").unwrap(), b"a");
        let err = ManhattanCost::create(&[("pace", "2")], SCENARIO)
            .err()
            .unwrap();
        assert_eq!(err, "parameter pace=2: expected 0 or 1");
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
