//! The plugin's `key=value` parameters, over the scenario's `planner` section.
//!
//! Every key is optional: a missing key keeps the scenario's value, so a scenario file
//! alone reproduces a run. An unknown key is an error that names it (a typo must not be
//! silently ignored and leave the default in force).

use tmpnav_world::{Connection, Observations, Planner, UpdateAt};

/// Which roadmap search answers the motion requests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchMode {
    /// The paper's breadth-first search (the baseline).
    Bfs,
    /// The exact label-correcting search over non-dominated (cost, Σ) labels.
    Exact,
}

impl SearchMode {
    /// The name used in parameters and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            SearchMode::Bfs => "bfs",
            SearchMode::Exact => "exact",
        }
    }
}

/// What a navigation action answers the task planner (ABI 1.1 alternatives).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlternativesMode {
    /// One outcome: the cheapest feasible walk (`bfs`: the paper's walk).
    Cheapest,
    /// Every feasible walk to the target region that no other dominates (`exact` only):
    /// with them the task search's belief dominance is sound (see the crate docs).
    Pareto,
    /// No walk at all: the action is answered one roadmap edge at a time (ABI 1.2 steps,
    /// `exact` only), so the task search runs the motion search itself, with one open
    /// list, duplicate detection and dominance across every action (the crate docs,
    /// "Steps"). The default of `search=exact`; a host older than ABI 1.2 does not ask
    /// for steps and gets the Pareto alternatives instead.
    Steps,
}

/// The parameters a plugin instance runs with, after defaults were applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// The scenario's planner section, with the overrides applied.
    pub planner: Planner,
    /// The motion search.
    pub search: SearchMode,
    /// Directory that relative paths inside the scenario (an occupancy map) resolve
    /// against; the host passes the scenario's text, not its file.
    pub scenario_dir: String,
    /// Print a one-line roadmap summary on stderr at create time.
    pub log: bool,
    /// config3/config4: offer the task search belief dominance (`dominance=1`, the
    /// default) or none (`dominance=0`). Sound with Pareto alternatives; with one
    /// alternative per action only for the next action (a heuristic, see the crate docs).
    pub dominance: bool,
    /// config3/config4: one alternative per navigation action, the Pareto set, or steps
    /// (`alternatives=cheapest|pareto|steps`; default: `steps` with `search=exact`, else
    /// `cheapest`).
    pub alternatives: AlternativesMode,
    /// `alternatives=pareto`: the walks offered cost at most this many times the
    /// action's cheapest walk (`pareto_ceiling`, ≥ 1, `inf` for no limit).
    pub pareto_ceiling: f64,
    /// `exact`: the relative pruning slack ε (`tmpnav_prm::ExactOptions::epsilon`).
    pub epsilon: f64,
    /// `exact`: stop a search after this many labels (answers are then not proven optimal).
    pub label_cap: usize,
    /// `alternatives=pareto`: answer a call by one label search for every region from
    /// the call's belief (`shared_fronts=1`), cached for the calls that follow from that
    /// belief, or by one for the called region alone (`0`, the default: the task search
    /// defers its calls, so few regions are asked from each belief).
    pub shared_fronts: bool,
    /// The cost slack the host's task search grants walks in progress and accounts for
    /// (reserved `tmpnav.step_slack`; 0 when the host passes none): the walks' covariance
    /// comparison relaxes by at most as much (`alternatives=steps`).
    pub host_step_slack: f64,
    /// `alternatives=steps` under a collision budget, when the walks compare within a
    /// factor (ε > 0 and a host slack): how far the risk so far of a dominating walk may
    /// exceed the dominated one's (`risk_slack`, ≥ 0). Risks of walks through open space
    /// differ in the 12th digit, which otherwise keeps them all apart; what it costs is
    /// stated in the crate docs ("Steps").
    pub risk_slack: f64,
}

/// Default `risk_slack`: 1e-4 per pruning, so a plan of `H` edges is compared with plans
/// that keep the budget less `H`·1e-4 (0.2 less 0.002 for 20 edges).
pub const DEFAULT_RISK_SLACK: f64 = 1e-4;

/// Default `shared_fronts`: one search per called region.
pub const DEFAULT_SHARED_FRONTS: bool = false;

/// Default `search`: the paper's BFS. The exact search is opt-in (`search=exact`): on the
/// office roadmap one can take minutes (README: what the searches cost), and a task plan
/// makes one per belief and target it expands.
pub const DEFAULT_SEARCH: SearchMode = SearchMode::Bfs;
/// Default `epsilon` of the exact search: 0.5, so a returned cost is within `1.5^h` of the
/// optimum over walks of `h` edges ending within `η / 1.5^h` (`tmpnav_prm`'s search docs;
/// with steps, the crate docs' "Steps" theorem). A loose bound, chosen for what it costs:
/// `tmpnav plan` on office c = 2 at d = 0.5 (config4, A*, stepwise, no collision budget)
/// takes 5.6 s at 0.5 against 219 s at 0.1 (cost 10.836597 against 10.676153, 1.5 % more;
/// README). `epsilon=0` is exact, and any ε in between can be asked for.
pub const DEFAULT_EPSILON: f64 = 0.5;
/// Default `label_cap` of the exact search: about what one office search from S to every
/// region creates at ε = 0.1 (213k at d = 1); a capped search warns and answers with the
/// best walk found, never above bfs.
pub const DEFAULT_LABEL_CAP: usize = 200_000;

/// Default `dominance` of config3/config4: on. With `alternatives=pareto` (the default of
/// `search=exact`) it is sound; with one alternative per action (`search=bfs`) it is the
/// next-action rule, a heuristic that makes A* over the office problems fast (c = 4,
/// d = 1.5: about 10⁴ states expanded against more than 3.5·10⁵ without it in 100 s) at
/// the price of the optimality proof, and `tmpnav plan` then reports `solved`, not
/// `optimal` (crates/plan knows these defaults, and a test checks that they agree).
pub const DEFAULT_DOMINANCE: &str = "1";

/// Default `pareto_ceiling`: a navigation action offers the non-dominated walks that cost
/// at most twice its cheapest one. Without a ceiling a front search explores every walk
/// whose covariance keeps improving (office, d = 0.5, ε = 0.1: no answer from the start
/// within 60 s); with it, what A* proves is stated relative to it (crates/plan).
pub const DEFAULT_PARETO_CEILING: f64 = 2.0;

/// The keys [`Params::parse`] accepts, for messages and documentation.
pub const KEYS: &[&str] = &[
    "density",
    "instantiations",
    "k",
    "radius",
    "step_length",
    "eta",
    "collision_probability",
    "risk_inflation",
    "passage_width",
    "search",
    "update_at",
    "observations",
    "seed",
    "epsilon",
    "risk_slack",
    "label_cap",
    "dominance",
    "alternatives",
    "pareto_ceiling",
    "shared_fronts",
    "scenario_dir",
    "log",
];

fn number<T: std::str::FromStr>(key: &str, value: &str, what: &str) -> Result<T, String> {
    value
        .trim()
        .parse()
        .map_err(|_| format!("parameter `{key}`: expected {what}, got `{value}`"))
}

fn flag(key: &str, value: &str) -> Result<bool, String> {
    match value {
        "1" | "true" => Ok(true),
        "0" | "false" => Ok(false),
        other => Err(format!("parameter `{key}`: expected 0 or 1, got `{other}`")),
    }
}

fn positive(key: &str, value: &str) -> Result<f64, String> {
    let v: f64 = number(key, value, "a number")?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "parameter `{key}`: must be finite and > 0, got `{value}`"
        ))
    }
}

impl Params {
    /// Applies `pairs` over the scenario's `planner` section.
    pub fn parse(pairs: &[(&str, &str)], scenario: &Planner) -> Result<Params, String> {
        let mut planner = *scenario;
        let mut search = DEFAULT_SEARCH;
        let mut scenario_dir = ".".to_owned();
        let mut log = false;
        let mut dominance = DEFAULT_DOMINANCE == "1";
        let mut shared_fronts = DEFAULT_SHARED_FRONTS;
        let mut alternatives = None;
        let mut risk_slack = DEFAULT_RISK_SLACK;
        let mut pareto_ceiling = DEFAULT_PARETO_CEILING;
        let mut epsilon = DEFAULT_EPSILON;
        let mut host_step_slack = 0.0;
        let mut label_cap = DEFAULT_LABEL_CAP;
        let mut seen: Vec<&str> = Vec::new();
        for &(key, value) in pairs {
            if seen.contains(&key) {
                return Err(format!("parameter `{key}` given twice"));
            }
            seen.push(key);
            match key {
                "density" => planner.density = positive(key, value)?,
                "instantiations" => {
                    let n: usize = number(key, value, "a whole number")?;
                    if n == 0 {
                        return Err("parameter `instantiations`: must be at least 1".to_owned());
                    }
                    planner.instantiations = n;
                }
                "k" => {
                    let k: usize = number(key, value, "a whole number")?;
                    if k == 0 {
                        return Err("parameter `k`: must be at least 1".to_owned());
                    }
                    planner.connection = Connection::Nearest(k);
                }
                "radius" => planner.connection = Connection::Radius(positive(key, value)?),
                "step_length" => planner.step_length = positive(key, value)?,
                "eta" => planner.eta = positive(key, value)?,
                // Any number: the range (0, 1] is the world's check, below.
                "collision_probability" => {
                    planner.collision_probability = Some(number(key, value, "a number")?)
                }
                // Any number: the range is the world's check, below.
                "risk_inflation" => planner.risk_inflation = number(key, value, "a number")?,
                // Any number: the range is the world's check, below.
                "passage_width" => planner.passage_width = number(key, value, "a number")?,
                "search" => {
                    search = match value {
                        "bfs" => SearchMode::Bfs,
                        "exact" => SearchMode::Exact,
                        other => {
                            return Err(format!(
                                "parameter `search`: expected `bfs` or `exact`, got `{other}`"
                            ));
                        }
                    }
                }
                "update_at" => {
                    planner.update_at = match value {
                        "nodes" => UpdateAt::Nodes,
                        "steps" => UpdateAt::Steps,
                        other => {
                            return Err(format!(
                                "parameter `update_at`: expected `nodes` or `steps`, got `{other}`"
                            ));
                        }
                    }
                }
                "observations" => {
                    planner.observations = match value {
                        "ml" => Observations::Ml,
                        "sampled" => Observations::Sampled,
                        other => {
                            return Err(format!(
                                "parameter `observations`: expected `ml` or `sampled`, got `{other}`"
                            ));
                        }
                    }
                }
                "seed" => planner.seed = number(key, value, "a whole number")?,
                "risk_slack" => {
                    let r: f64 = number(key, value, "a number")?;
                    if !(r.is_finite() && r >= 0.0) {
                        return Err(format!(
                            "parameter `risk_slack`: must be a finite number >= 0, got `{value}`"
                        ));
                    }
                    risk_slack = r;
                }
                "epsilon" => {
                    let e: f64 = number(key, value, "a number")?;
                    if !(e.is_finite() && e >= 0.0) {
                        return Err(format!(
                            "parameter `epsilon`: must be a finite number >= 0, got `{value}`"
                        ));
                    }
                    epsilon = e;
                }
                "tolerance" => {
                    return Err(format!(
                        "parameter `tolerance` was removed: its absolute slack (m² and rad² mixed) had no error bound; use `epsilon` (relative, default {DEFAULT_EPSILON}; a cost within (1 + epsilon)^h of the optimum, see tmpnav_prm's search docs), got `{value}`"
                    ));
                }
                "label_cap" => {
                    label_cap = number(key, value, "a whole number")?;
                    if label_cap == 0 {
                        return Err("parameter `label_cap`: must be at least 1".to_owned());
                    }
                }
                "scenario_dir" => scenario_dir = value.to_owned(),
                "log" => log = flag(key, value)?,
                "shared_fronts" => shared_fronts = flag(key, value)?,
                "dominance" => {
                    dominance = match value {
                        "1" | "on" | "true" | "next-action" => true,
                        "0" | "off" | "false" => false,
                        other => {
                            return Err(format!(
                                "parameter `dominance`: expected 1 (on) or 0 (off), got `{other}`"
                            ));
                        }
                    }
                }
                "pareto_ceiling" => {
                    let c: f64 = if value.trim() == "inf" {
                        f64::INFINITY
                    } else {
                        number(key, value, "a number or `inf`")?
                    };
                    if c.is_nan() || c < 1.0 {
                        return Err(format!(
                            "parameter `pareto_ceiling`: must be >= 1 (a multiple of the cheapest walk) or `inf`, got `{value}`"
                        ));
                    }
                    pareto_ceiling = c;
                }
                "alternatives" => {
                    alternatives = Some(match value {
                        "cheapest" => AlternativesMode::Cheapest,
                        "pareto" => AlternativesMode::Pareto,
                        "steps" => AlternativesMode::Steps,
                        other => {
                            return Err(format!(
                                "parameter `alternatives`: expected `cheapest`, `pareto` or `steps`, got `{other}`"
                            ));
                        }
                    })
                }
                // Passed by the host to every plugin (tmpnav_plugin.h); the directory is
                // read by the engine before the scenario is parsed.
                "tmpnav.step_slack" => {
                    let slack: f64 = number(key, value, "a number >= 0")?;
                    if !(slack.is_finite() && slack >= 0.0) {
                        return Err(format!(
                            "parameter `tmpnav.step_slack`: must be a finite number >= 0, got `{value}`"
                        ));
                    }
                    host_step_slack = slack;
                }
                reserved if reserved.starts_with("tmpnav.") => {}
                other => {
                    return Err(format!(
                        "unknown parameter `{other}` (known: {})",
                        KEYS.join(", ")
                    ));
                }
            }
        }
        let alternatives = match (alternatives, search) {
            (Some(AlternativesMode::Pareto), SearchMode::Bfs) => {
                return Err("parameter `alternatives`: not supported: `pareto` with `search=bfs` (the paper's search finds one walk per region); use `search=exact`".to_owned());
            }
            (Some(AlternativesMode::Steps), SearchMode::Bfs) => {
                return Err("parameter `alternatives`: not supported: `steps` with `search=bfs` (the paper's breadth-first walk is not a search the task planner can run edge by edge); use `search=exact`".to_owned());
            }
            (Some(mode), _) => mode,
            (None, SearchMode::Exact) => AlternativesMode::Steps,
            (None, SearchMode::Bfs) => AlternativesMode::Cheapest,
        };
        if seen.contains(&"k") && seen.contains(&"radius") {
            return Err("parameters `k` and `radius` exclude each other".to_owned());
        }
        // The limits of crates/world, the same the scenario reader applies.
        planner.validate().map_err(|e| match e {
            tmpnav_world::ScenarioError::Invalid { field, message } => {
                let key = field.strip_prefix("planner.").unwrap_or(&field);
                format!("parameter `{key}`: {message}")
            }
            other => other.to_string(),
        })?;
        Ok(Params {
            planner,
            search,
            scenario_dir,
            log,
            dominance,
            alternatives,
            pareto_ceiling,
            epsilon,
            label_cap,
            shared_fronts,
            host_step_slack,
            risk_slack,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planner() -> Planner {
        Planner {
            density: 1.0,
            instantiations: 3,
            connection: Connection::Nearest(8),
            step_length: 0.5,
            eta: 1.0,
            update_at: UpdateAt::Nodes,
            observations: Observations::Ml,
            seed: 7,
            collision_probability: None,
            risk_inflation: 1.0,
            passage_width: 0.0,
        }
    }

    #[test]
    fn missing_keys_keep_the_scenario_values() {
        let p = Params::parse(&[], &planner()).unwrap();
        assert_eq!(p.planner, planner());
        assert_eq!(p.search, DEFAULT_SEARCH);
    }

    #[test]
    fn overrides_apply() {
        let p = Params::parse(
            &[
                ("density", "1.5"),
                ("eta", "0.4"),
                ("search", "bfs"),
                ("k", "12"),
                ("seed", "3"),
                ("update_at", "steps"),
                ("observations", "sampled"),
                ("collision_probability", "0.02"),
            ],
            &planner(),
        )
        .unwrap();
        assert_eq!(p.planner.collision_probability, Some(0.02));
        assert_eq!(p.planner.density, 1.5);
        assert_eq!(p.planner.eta, 0.4);
        assert_eq!(p.planner.connection, Connection::Nearest(12));
        assert_eq!(p.planner.seed, 3);
        assert_eq!(p.planner.update_at, UpdateAt::Steps);
        assert_eq!(p.planner.observations, Observations::Sampled);
        assert_eq!(p.search, SearchMode::Bfs);
    }

    #[test]
    fn unknown_and_bad_keys_are_named() {
        let e = Params::parse(&[("densty", "1")], &planner()).unwrap_err();
        assert!(e.contains("unknown parameter `densty`"), "{e}");
        let e = Params::parse(&[("eta", "-1")], &planner()).unwrap_err();
        assert!(e.contains("`eta`"), "{e}");
        let e = Params::parse(&[("search", "dfs")], &planner()).unwrap_err();
        assert!(e.contains("`search`"), "{e}");
        let e = Params::parse(&[("k", "4"), ("radius", "2")], &planner()).unwrap_err();
        assert!(e.contains("exclude"), "{e}");
    }

    #[test]
    fn the_world_limits_hold_through_param() {
        // The same limits as the scenario reader (tmpnav_world::Planner::validate).
        for (key, value, message) in [
            (
                "density",
                "1e12",
                "parameter `density`: 1000000000000 samples per m² is beyond the limit of 50",
            ),
            ("density", "51", "beyond the limit of 50"),
            (
                "step_length",
                "1e-300",
                "parameter `step_length`: 1e-300 m is below the limit of 0.01 m",
            ),
            (
                "instantiations",
                "1001",
                "parameter `instantiations`: must be in 1..=1000",
            ),
            ("k", "201", "parameter `k`: must be in 1..=200"),
            (
                "radius",
                "1000",
                "parameter `radius`: 1000 m is beyond the limit of 100 m",
            ),
            ("eta", "0", "parameter `eta`"),
            (
                "collision_probability",
                "0",
                "parameter `collision_probability`: must be in (0, 1] (got 0)",
            ),
            (
                "collision_probability",
                "1.5",
                "parameter `collision_probability`: must be in (0, 1] (got 1.5)",
            ),
            (
                "collision_probability",
                "NaN",
                "parameter `collision_probability`: must be in (0, 1] (got NaN)",
            ),
            (
                "risk_inflation",
                "0.9",
                "parameter `risk_inflation`: must be in [1, 1000] (got 0.9)",
            ),
            (
                "risk_inflation",
                "inf",
                "parameter `risk_inflation`: must be in [1, 1000] (got inf)",
            ),
            (
                "passage_width",
                "-1",
                "parameter `passage_width`: must not be negative",
            ),
            (
                "passage_width",
                "11",
                "parameter `passage_width`: 11 m is beyond the limit of 10 m",
            ),
            (
                "passage_width",
                "wide",
                "parameter `passage_width`: expected a number, got `wide`",
            ),
        ] {
            let err = Params::parse(&[(key, value)], &planner()).unwrap_err();
            assert!(err.contains(message), "{key}={value}: {err}");
        }
    }
}
