//! The motion planner behind every configuration: one roadmap, one prepared estimator,
//! and a cache of searches keyed by the start belief.

use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use nalgebra::Point2;
use tmpnav_ekf::{
    Belief, EdgeDrive, Estimator, LandmarkVisibility, Observations, StepEkf, TransferEstimator,
};
use tmpnav_prm::{
    BfsTree, CostFloors, ExactOptions, MotionCost, NodeId, NodeKind, PathLength, Prepared, Query,
    RegionOutcome, Roadmap, SearchResult, Space, Uncertainty, UncertaintyAndDistance,
    scenario as prm_scenario,
};
use tmpnav_world::{Observations as ObservationMode, RegionKind, Scenario};

use crate::CostKind;
use crate::params::{Params, SearchMode};
use crate::state::{BeliefState, InProgress};

/// The estimator the searches propagate beliefs with: the Belief Roadmap's edge transfer
/// for maximum-likelihood observations (one product per edge), the step-by-step EKF for
/// sampled ones (the transfer cannot carry a noisy mean).
pub enum Propagator {
    /// Edge transfer matrices.
    Transfer(Prepared<TransferEstimator>),
    /// Step-by-step EKF.
    Step(Prepared<StepEkf>),
}

/// One motion plan: what a call answers and what `motion_plan` shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Region reached.
    pub region: usize,
    /// Chosen instantiation (a roadmap node).
    pub goal: NodeId,
    /// The value of `external`.
    pub cost: f64,
    /// `c_Σg`, the value of `bound`.
    pub goal_trace: f64,
    /// Nodes driven through, start first.
    pub path: Vec<NodeId>,
    /// Belief at each node of `path`.
    pub beliefs: Vec<Belief>,
    /// The collision-risk bound of the motion (`tmpnav_prm::risk`; 0 when the
    /// configuration runs without a collision budget).
    pub risk: f64,
}

/// Why a region has no motion plan from a state.
#[derive(Debug, Clone, PartialEq)]
pub enum NoMotion {
    /// Instantiations were reached but none with `c_Σg ≤ η`.
    Eta {
        /// The least `c_Σg` any reached instantiation had.
        best_goal_trace: f64,
    },
    /// Instantiations were reached within η, but only by motions whose collision-risk
    /// bound exceeds `planner.collision_probability`.
    TooRisky {
        /// The least risk bound of such a motion.
        least_risk: f64,
    },
    /// No instantiation can be reached.
    Unreachable,
}

/// The answers of one search from a start belief, per region.
pub type Answers = Vec<Result<Motion, NoMotion>>;

/// The non-dominated motions to one region from a start belief (`alternatives=pareto`).
#[derive(Debug, Clone, PartialEq)]
pub struct Front {
    /// Every feasible motion found that no other dominates (same goal node, no costlier,
    /// covariance no larger after every turn), cheapest first; empty when none.
    pub motions: Vec<Motion>,
    /// The cheapest motion, or why there is none.
    pub cheapest: Result<Motion, NoMotion>,
    /// Whether `motions` holds every non-dominated motion up to the ceiling asked for (the
    /// label cap was not reached). A front cut by a finite ceiling is complete up to it.
    pub complete: bool,
}

type Slot = Arc<OnceLock<Result<Arc<Answers>, String>>>;
type FrontSlot = Arc<OnceLock<Result<Arc<FrontSet>, String>>>;

/// The fronts one Pareto search found, per region (`None` for the regions it was not for).
#[derive(Debug)]
struct FrontSet {
    fronts: Vec<Option<Arc<Front>>>,
}

/// Counters the engine keeps, for reports and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EngineStats {
    /// Searches run (cache misses).
    pub searches: u64,
    /// Requests answered from the cache.
    pub cache_hits: u64,
    /// Total wall-clock time inside searches.
    pub search_time: Duration,
    /// Exact searches the label cap stopped (their answers are the best found, never
    /// above bfs, but not proven optimal).
    pub capped_searches: u64,
}

/// A search's outcome for one region as the engine reports it.
fn motion_of(outcome: RegionOutcome) -> Result<Motion, NoMotion> {
    match outcome {
        RegionOutcome::Feasible(a) => Ok(Motion {
            region: a.region,
            goal: a.goal,
            cost: a.cost,
            goal_trace: a.goal_trace,
            path: a.path,
            beliefs: a.beliefs,
            risk: a.risk,
        }),
        RegionOutcome::Infeasible { best_goal_trace } => Err(NoMotion::Eta { best_goal_trace }),
        RegionOutcome::TooRisky { least_risk } => Err(NoMotion::TooRisky { least_risk }),
        RegionOutcome::Unreached => Err(NoMotion::Unreachable),
    }
}

/// The collision budget of a configuration's searches: `planner.collision_probability`
/// when given (1 switches it off), else none (`tmpnav_world::Planner`'s field docs say
/// why). With `bfs` a budget can only refuse the one tree's walks, never find safer ones.
/// Configuration 2 plans no motion and has none.
pub fn collision_budget(kind: CostKind, params: &Params) -> f64 {
    let budget = match (kind, params.planner.collision_probability) {
        (CostKind::StraightLine, _) => None,
        (_, p) => p,
    };
    match budget {
        Some(p) if p < 1.0 => p,
        _ => f64::INFINITY,
    }
}

/// Landmark visibility of the scenario (range and line of sight), for straight drives
/// that are not roadmap edges (configuration 2).
struct ScenarioVisibility<'a>(&'a Scenario);

impl LandmarkVisibility for ScenarioVisibility<'_> {
    fn visible_from(&self, position: &Point2<f64>, out: &mut Vec<Point2<f64>>) {
        Space::visible_landmarks(self.0, position, out);
    }
}

/// The roadmap, the estimator, the lower bounds and the search cache of one plugin
/// instance. Shared by every call; safe to call from several threads.
pub struct Engine {
    /// The scenario with the parameters applied to its planner section.
    pub scenario: Scenario,
    /// The parameters.
    pub params: Params,
    /// Which configuration.
    pub kind: CostKind,
    /// The roadmap, built once.
    pub roadmap: Roadmap,
    propagator: Propagator,
    /// Time to build the roadmap and prepare its edges.
    pub build_time: Duration,
    /// `lower[from][to]`: a lower bound of `external` for a motion between the regions.
    lower: Vec<Vec<f64>>,
    /// Start-independent lower bounds of the cost to go of configurations 3 and 4 with
    /// maximum-likelihood observations, shared by every exact search and by `lower`.
    floors: Option<CostFloors>,
    /// The paper's breadth-first tree per start node: it depends on the roadmap alone,
    /// so every `bfs` search from a node (whatever the belief) reuses it.
    trees: Mutex<HashMap<NodeId, Arc<BfsTree>>>,
    cache: Mutex<HashMap<Vec<u8>, Slot>>,
    fronts: Mutex<HashMap<Vec<u8>, FrontSlot>>,
    stats: Mutex<EngineStats>,
    /// Threads of the engine's own parallel work (roadmap build, edge preparation, cost
    /// floors): the host's `tmpnav.threads`, else every core. Results do not depend on it.
    threads: usize,
    /// Unique in the process: keys the steps' per-thread cache ([`crate::steps`]).
    id: u64,
}

/// The next [`Engine`]'s id.
static NEXT_ENGINE_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

impl Engine {
    /// Parses the scenario, applies the parameters, builds the roadmap and its estimator
    /// data and the lower bounds.
    pub fn new(
        kind: CostKind,
        pairs: &[(&str, &str)],
        scenario_text: &str,
    ) -> Result<Self, String> {
        // `scenario_dir` given by the user wins over the host's `tmpnav.scenario_dir`.
        let value = |key: &str| pairs.iter().find(|(k, _)| *k == key).map(|(_, v)| *v);
        let dir = value("scenario_dir")
            .or_else(|| value("tmpnav.scenario_dir"))
            .unwrap_or(".");
        let mut scenario = Scenario::from_json_str(scenario_text, Path::new(dir), "scenario")
            .map_err(|e| format!("scenario: {e}"))?;
        let params = Params::parse(pairs, &scenario.planner)?;
        scenario.planner = params.planner;
        let covariance_cost = matches!(
            kind,
            CostKind::DistanceAndUncertainty | CostKind::Uncertainty
        );
        if covariance_cost
            && params.search == SearchMode::Exact
            && params.planner.observations != ObservationMode::Ml
        {
            return Err(format!(
                "not supported: `search=exact` with `observations=sampled` ({}): the exact search prunes labels by comparing covariances, which is sound only when the means follow the nominal walk; with sampled readings the mean depends on Σ through the Kalman gain, so pruning could lose the optimum. Use `search=bfs`, or `observations=ml`",
                kind.name()
            ));
        }
        // The host's `--threads` (reserved `tmpnav.threads`) bounds the build's threads.
        let threads = match value("tmpnav.threads") {
            Some(v) => v.parse::<usize>().ok().filter(|&n| n >= 1).ok_or_else(|| {
                format!(
                    "parameter `tmpnav.threads`: expected a whole number of at least 1, got `{v}`"
                )
            })?,
            None => tmpnav_prm::roadmap::default_threads(),
        };
        let clock = Instant::now();
        let roadmap = Roadmap::build_with_threads(
            &scenario,
            &prm_scenario::roadmap_config(&scenario),
            prm_scenario::start_position(&scenario),
            threads,
        )
        .map_err(|e| format!("roadmap: {e}"))?;
        let models = prm_scenario::models(&scenario);
        let budget = collision_budget(kind, &params);
        let risk = budget
            .is_finite()
            .then(|| Arc::new(prm_scenario::risk_model(&scenario, &roadmap)));
        let with_risk = |p: Prepared<_>| match &risk {
            Some(r) => p.with_risk(Arc::clone(r)),
            None => p,
        };
        let propagator = match prm_scenario::observations(&scenario) {
            Observations::MaximumLikelihood => Propagator::Transfer(with_risk(
                Prepared::new(
                    TransferEstimator::new(models).map_err(|e| e.to_string())?,
                    &roadmap,
                )
                .map_err(|e| e.to_string())?,
            )),
            sampled @ Observations::Sampled { .. } => Propagator::Step(
                Prepared::new(
                    StepEkf::new(models, sampled).map_err(|e| e.to_string())?,
                    &roadmap,
                )
                .map_err(|e| e.to_string())?,
            ),
        };
        let propagator = match propagator {
            Propagator::Step(p) => Propagator::Step(match &risk {
                Some(r) => p.with_risk(Arc::clone(r)),
                None => p,
            }),
            other => other,
        };
        let build_time = clock.elapsed();
        let mut engine = Engine {
            scenario,
            params,
            kind,
            roadmap,
            propagator,
            build_time,
            lower: Vec::new(),
            floors: None,
            trees: Mutex::new(HashMap::new()),
            cache: Mutex::new(HashMap::new()),
            fronts: Mutex::new(HashMap::new()),
            stats: Mutex::new(EngineStats::default()),
            threads,
            id: NEXT_ENGINE_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        };
        engine.floors = engine.cost_floors()?;
        engine.lower = engine.lower_bounds();
        if engine.params.log {
            eprintln!(
                "{}: roadmap {} nodes, {} directed edges ({} connections), free area {:.1} m², built in {:.3} s",
                kind.name(),
                engine.roadmap.nodes.len(),
                engine.roadmap.edges.len(),
                engine.roadmap.connection_count(),
                engine.roadmap.free_area,
                build_time.as_secs_f64()
            );
        }
        Ok(engine)
    }

    /// The counters so far.
    pub fn stats(&self) -> EngineStats {
        self.stats.lock().map(|s| *s).unwrap_or_default()
    }

    /// The belief of the initial search node: the scenario's start, at the start node.
    pub fn initial_state(&self) -> BeliefState {
        BeliefState {
            node: self.roadmap.start,
            belief: prm_scenario::start_belief(&self.scenario),
        }
    }

    /// Index of the region called `name`, or an error naming it.
    pub fn region(&self, name: &str) -> Result<usize, String> {
        self.roadmap.region_index(name).ok_or_else(|| {
            format!(
                "region `{name}` is not in the scenario (regions: {})",
                self.roadmap.region_names.join(", ")
            )
        })
    }

    /// Nodes a motion from region `r` can start at: its instantiations, and the start
    /// node when `r` is a start region or contains the start pose (the initial
    /// `robot_in` of a problem names such a region).
    fn sources(&self, r: usize) -> Vec<NodeId> {
        let mut nodes = self.roadmap.instances[r].clone();
        let start = self.roadmap.start;
        let is_start_region = self
            .scenario
            .regions
            .get(r)
            .is_some_and(|region| region.kind == RegionKind::Start);
        if is_start_region && !nodes.contains(&start) {
            nodes.push(start);
        }
        nodes
    }

    fn lower_bounds(&self) -> Vec<Vec<f64>> {
        let regions = self.roadmap.instances.len();
        let nodes = &self.roadmap.nodes;
        (0..regions)
            .map(|from| {
                let sources = self.sources(from);
                match self.kind {
                    CostKind::PathLength => {
                        let dist = self.multi_source_lengths(&sources);
                        (0..regions)
                            .map(|to| {
                                self.roadmap.instances[to]
                                    .iter()
                                    .map(|&g| dist[g])
                                    .fold(f64::INFINITY, f64::min)
                            })
                            .collect()
                    }
                    CostKind::StraightLine | CostKind::DistanceAndUncertainty => (0..regions)
                        .map(|to| {
                            let mut best = f64::INFINITY;
                            for &s in &sources {
                                for &g in &self.roadmap.instances[to] {
                                    best = best.min((nodes[g].position - nodes[s].position).norm());
                                }
                            }
                            best + self.floor_from(&sources, to)
                        })
                        .collect(),
                    CostKind::Uncertainty => (0..regions)
                        .map(|to| self.floor_from(&sources, to))
                        .collect(),
                }
            })
            .collect()
    }

    /// The cost floors of configurations 3 and 4 when they are sound: with
    /// maximum-likelihood observations (the transfer estimator), whose covariances do not
    /// depend on sampled readings.
    fn cost_floors(&self) -> Result<Option<CostFloors>, String> {
        let Propagator::Transfer(prepared) = &self.propagator else {
            return Ok(None);
        };
        let priced_length = self.kind == CostKind::PathLength
            && self.params.search == SearchMode::Exact
            && collision_budget(self.kind, &self.params).is_finite();
        if self.kind == CostKind::StraightLine
            || (self.kind == CostKind::PathLength && !priced_length)
        {
            return Ok(None);
        }
        // The floors propagate over every edge: prepare them all first, on every core
        // (config1 and config2 touch few edges and keep the lazy preparation).
        prepared
            .prepare_all_with_threads(&self.roadmap, self.threads)
            .map_err(|e| format!("roadmap: {e}"))?;
        Ok(match self.kind {
            CostKind::DistanceAndUncertainty => Some(CostFloors::new(
                &self.roadmap,
                prepared,
                &UncertaintyAndDistance,
            )),
            CostKind::Uncertainty => Some(CostFloors::new(&self.roadmap, prepared, &Uncertainty)),
            CostKind::PathLength => Some(CostFloors::new(&self.roadmap, prepared, &PathLength)),
            CostKind::StraightLine => None,
        }
        .map(|floors| match self.params.search {
            // The exact search also prunes with the floors that know a walk's last edge.
            SearchMode::Exact => {
                let floors = floors.with_turns(&self.roadmap, prepared);
                let threads = self.threads;
                match self.kind {
                    CostKind::DistanceAndUncertainty => floors.with_history(
                        &self.roadmap,
                        prepared,
                        &UncertaintyAndDistance,
                        threads,
                    ),
                    CostKind::Uncertainty => {
                        floors.with_history(&self.roadmap, prepared, &Uncertainty, threads)
                    }
                    CostKind::PathLength | CostKind::StraightLine => floors,
                }
            }
            SearchMode::Bfs => floors,
        }))
    }

    /// The uncertainty part of a lower bound from `sources` to region `to`: the floors'
    /// bound when there are floors, else 0 (a trace is non-negative). Infinite values
    /// (no walk) are kept: the region cannot be reached at all.
    fn floor_from(&self, sources: &[NodeId], to: usize) -> f64 {
        match (&self.floors, self.kind) {
            (Some(floors), CostKind::DistanceAndUncertainty | CostKind::Uncertainty) => {
                floors.from_sources_after(&self.roadmap, sources, to, self.roadmap.start)
            }
            _ => 0.0,
        }
    }

    /// Dijkstra on edge length from several sources at once.
    fn multi_source_lengths(&self, sources: &[NodeId]) -> Vec<f64> {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        #[derive(PartialEq)]
        struct Key(f64, NodeId);
        impl Eq for Key {}
        impl PartialOrd for Key {
            fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
                Some(self.cmp(other))
            }
        }
        impl Ord for Key {
            fn cmp(&self, other: &Self) -> std::cmp::Ordering {
                self.0.total_cmp(&other.0).then(self.1.cmp(&other.1))
            }
        }
        let mut dist = vec![f64::INFINITY; self.roadmap.nodes.len()];
        let mut open = BinaryHeap::new();
        for &s in sources {
            dist[s] = 0.0;
            open.push(Reverse(Key(0.0, s)));
        }
        while let Some(Reverse(Key(d, u))) = open.pop() {
            if d > dist[u] {
                continue;
            }
            for &e in &self.roadmap.outgoing[u] {
                let edge = &self.roadmap.edges[e];
                let nd = d + edge.length();
                if nd < dist[edge.to] {
                    dist[edge.to] = nd;
                    open.push(Reverse(Key(nd, edge.to)));
                }
            }
        }
        dist
    }

    /// A lower bound of `external` for any motion from region `from` to region `to`
    /// (see the crate documentation for why each is sound). Non-negative; infinite when
    /// no instantiation of `to` can be reached at all.
    pub fn lower_bound(&self, from: usize, to: usize) -> f64 {
        self.lower
            .get(from)
            .and_then(|row| row.get(to))
            .copied()
            .unwrap_or(0.0)
    }

    /// The answers of every region from `start`, searched once and cached.
    pub fn answers(&self, start: &BeliefState) -> Result<Arc<Answers>, String> {
        self.cached(start, None)
    }

    /// The answer for region `to` from `start`. The breadth-first search and Dijkstra answer
    /// every region in one pass, so they search all at once; the exact search of a
    /// covariance cost searches for `to` alone, since one region with no walk within η
    /// (or a far one) keeps a search for all regions running long after the others are
    /// proven.
    pub fn answer(
        &self,
        start: &BeliefState,
        to: usize,
    ) -> Result<Result<Motion, NoMotion>, String> {
        let targeted = self.params.search == SearchMode::Exact
            && matches!(
                self.kind,
                CostKind::DistanceAndUncertainty | CostKind::Uncertainty
            );
        let answers = self.cached(start, targeted.then_some(to))?;
        answers
            .get(to)
            .cloned()
            .ok_or_else(|| format!("no answer for region {to}"))
    }

    /// The answers from `start` for `target` (every region when `None`), searched once
    /// and cached.
    fn cached(&self, start: &BeliefState, target: Option<usize>) -> Result<Arc<Answers>, String> {
        let mut key = start.encode();
        // A whole-roadmap search and a targeted one are different entries.
        key.extend_from_slice(&target.map_or(u64::MAX, |t| t as u64).to_le_bytes());
        let slot: Slot = {
            let mut cache = self
                .cache
                .lock()
                .map_err(|_| "search cache poisoned".to_owned())?;
            match cache.get(&key) {
                Some(slot) => {
                    if let Ok(mut stats) = self.stats.lock() {
                        stats.cache_hits += 1;
                    }
                    Arc::clone(slot)
                }
                None => {
                    let slot = Slot::default();
                    cache.insert(key, Arc::clone(&slot));
                    slot
                }
            }
        };
        // Searching outside the lock lets other start beliefs search concurrently; a
        // second caller of the same belief waits on the slot instead of searching again.
        slot.get_or_init(|| {
            let clock = Instant::now();
            let result = self.search(start, target).map(Arc::new);
            if let Ok(mut stats) = self.stats.lock() {
                stats.searches += 1;
                stats.search_time += clock.elapsed();
            }
            result
        })
        .clone()
    }

    fn search(&self, start: &BeliefState, target: Option<usize>) -> Result<Answers, String> {
        if self.kind == CostKind::StraightLine {
            return (0..self.roadmap.instances.len())
                .map(|r| self.straight_line(start, r))
                .collect();
        }
        let eta = match self.kind {
            CostKind::PathLength => f64::INFINITY,
            _ => self.params.planner.eta,
        };
        let query = Query {
            start: start.node,
            belief: start.belief,
            eta,
            targets: target.map(|t| vec![t]),
            collision_budget: collision_budget(self.kind, &self.params),
        };
        let result = match &self.propagator {
            Propagator::Transfer(p) => self.run(p, &query),
            Propagator::Step(p) => self.run(p, &query),
        }
        .map_err(|e| format!("motion search: {e}"))?;
        if result.stats.cap_reached {
            self.note_capped(start, result.stats.labels);
        }
        Ok(result.outcomes.into_iter().map(motion_of).collect())
    }

    /// The non-dominated motions from `start` to region `to` within `ceiling` (relative
    /// to the cheapest motion, which the same search finds, and absolute), searched once
    /// and cached. With `shared_fronts=1` and without an absolute ceiling, one search answers every region that has a
    /// breadth-first walk: a task state's expansion asks each region from the same belief,
    /// and a search for all of them costs little more than one for the farthest (office,
    /// d = 0.5, config4, from S, κ = 2: 98k labels and 5.2 s, against 573k and 33.8 s for
    /// the eleven regions searched one by one). A region without one (none within η, or
    /// unreachable) has no finite ceiling, which would keep a shared search running for
    /// it alone, so it is searched alone, as is every call with an absolute ceiling (the
    /// ceiling is the calling action's).
    /// Only for the exact search of configurations 3 and 4 with maximum-likelihood
    /// observations (the engine refuses `exact` otherwise for them).
    pub fn front(
        &self,
        start: &BeliefState,
        to: usize,
        ceiling: tmpnav_prm::FrontCeiling,
    ) -> Result<Arc<Front>, String> {
        if self.params.shared_fronts
            && ceiling.absolute.is_infinite()
            && let Some(front) = self
                .front_set(start, None, ceiling)?
                .fronts
                .get(to)
                .cloned()
                .flatten()
        {
            return Ok(front);
        }
        self.front_set(start, Some(to), ceiling)?
            .fronts
            .get(to)
            .cloned()
            .flatten()
            .ok_or_else(|| format!("no front for region {to}"))
    }

    /// The fronts from `start` to `target` (every region with a breadth-first walk when
    /// `None`), searched once per (belief, target, ceiling) and cached.
    fn front_set(
        &self,
        start: &BeliefState,
        target: Option<usize>,
        ceiling: tmpnav_prm::FrontCeiling,
    ) -> Result<Arc<FrontSet>, String> {
        let Propagator::Transfer(prepared) = &self.propagator else {
            return Err(
                "not supported: Pareto alternatives without maximum-likelihood observations"
                    .to_owned(),
            );
        };
        let Some(floors) = &self.floors else {
            return Err(format!(
                "not supported: Pareto alternatives for {} (no cost floors)",
                self.kind.name()
            ));
        };
        let mut key = start.encode();
        key.extend_from_slice(&target.map_or(u64::MAX, |t| t as u64).to_le_bytes());
        key.extend_from_slice(&ceiling.relative.to_bits().to_le_bytes());
        key.extend_from_slice(&ceiling.absolute.to_bits().to_le_bytes());
        let slot: FrontSlot = {
            let mut fronts = self
                .fronts
                .lock()
                .map_err(|_| "search cache poisoned".to_owned())?;
            match fronts.get(&key) {
                Some(slot) => {
                    if let Ok(mut stats) = self.stats.lock() {
                        stats.cache_hits += 1;
                    }
                    Arc::clone(slot)
                }
                None => {
                    let slot = FrontSlot::default();
                    fronts.insert(key, Arc::clone(&slot));
                    slot
                }
            }
        };
        slot.get_or_init(|| {
            let clock = Instant::now();
            let mut query = Query {
                start: start.node,
                belief: start.belief,
                eta: self.params.planner.eta,
                targets: target.map(|t| vec![t]),
                collision_budget: collision_budget(self.kind, &self.params),
            };
            if target.is_none() {
                let seed = match self.kind {
                    CostKind::DistanceAndUncertainty => {
                        tmpnav_prm::bfs(&self.roadmap, prepared, &UncertaintyAndDistance, &query)
                    }
                    _ => tmpnav_prm::bfs(&self.roadmap, prepared, &Uncertainty, &query),
                }
                .map_err(|e| format!("motion search: {e}"))?;
                let with_walks: Vec<usize> = seed
                    .outcomes
                    .iter()
                    .enumerate()
                    .filter(|(_, o)| {
                        matches!(
                            o,
                            RegionOutcome::Feasible(_) | RegionOutcome::TooRisky { .. }
                        )
                    })
                    .map(|(r, _)| r)
                    .collect();
                if with_walks.is_empty() {
                    return Ok(Arc::new(FrontSet {
                        fronts: vec![None; self.roadmap.instances.len()],
                    }));
                }
                query.targets = Some(with_walks);
            }
            let options = ExactOptions {
                epsilon: self.params.epsilon,
                label_cap: self.params.label_cap,
            };
            let result = match self.kind {
                CostKind::DistanceAndUncertainty => tmpnav_prm::pareto_with(
                    &self.roadmap,
                    prepared,
                    &UncertaintyAndDistance,
                    floors,
                    &query,
                    &options,
                    ceiling,
                ),
                CostKind::Uncertainty => tmpnav_prm::pareto_with(
                    &self.roadmap,
                    prepared,
                    &Uncertainty,
                    floors,
                    &query,
                    &options,
                    ceiling,
                ),
                other => {
                    return Err(format!(
                        "not supported: Pareto alternatives for {}",
                        other.name()
                    ));
                }
            }
            .map_err(|e| format!("motion search: {e}"));
            if let Ok(mut stats) = self.stats.lock() {
                stats.searches += 1;
                stats.search_time += clock.elapsed();
            }
            let result = result?;
            if result.stats.cap_reached {
                self.note_capped(start, result.stats.labels);
            }
            let complete = !result.stats.cap_reached;
            let regions = query.targets.unwrap_or_default();
            let mut fronts = result.fronts;
            let mut outcomes = result.outcomes;
            let mut set = vec![None; self.roadmap.instances.len()];
            for r in regions {
                let motions = fronts
                    .get_mut(r)
                    .map(std::mem::take)
                    .unwrap_or_default()
                    .into_iter()
                    .map(|a| motion_of(RegionOutcome::Feasible(a)))
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|_| "a front walk without an answer".to_owned())?;
                let cheapest = outcomes
                    .get_mut(r)
                    .map(|o| std::mem::replace(o, RegionOutcome::Unreached))
                    .map_or(Err(NoMotion::Unreachable), motion_of);
                if let Some(slot) = set.get_mut(r) {
                    *slot = Some(Arc::new(Front {
                        motions,
                        cheapest,
                        complete,
                    }));
                }
            }
            Ok(Arc::new(FrontSet { fronts: set }))
        })
        .clone()
    }

    /// Counts a search the label cap stopped, and says so on stderr the first time (a
    /// plan built on it is not proven optimal; `label_cap` or `epsilon` can change that).
    fn note_capped(&self, start: &BeliefState, labels: usize) {
        let Ok(mut stats) = self.stats.lock() else {
            return;
        };
        stats.capped_searches += 1;
        if stats.capped_searches == 1 {
            eprintln!(
                "warning: {}: the exact search from node {} stopped at the label cap ({labels} labels, `label_cap` = {}); its answers are the best found (never above bfs), not proven optimal. Further capped searches are counted, not reported",
                self.kind.name(),
                start.node,
                self.params.label_cap
            );
        }
    }

    /// The breadth-first tree from `start`, built on first use.
    fn tree(&self, start: NodeId) -> Arc<BfsTree> {
        let build = || Arc::new(BfsTree::new(&self.roadmap, start));
        match self.trees.lock() {
            Ok(mut trees) => Arc::clone(trees.entry(start).or_insert_with(build)),
            // A poisoned map only loses the sharing, not the answer.
            Err(_) => build(),
        }
    }

    fn run<E: Estimator + Sync>(
        &self,
        prepared: &Prepared<E>,
        query: &Query,
    ) -> Result<SearchResult, tmpnav_prm::PrmError> {
        let road = &self.roadmap;
        let options = ExactOptions {
            epsilon: self.params.epsilon,
            label_cap: self.params.label_cap,
        };
        match (self.kind, self.params.search) {
            // With a collision budget the shortest path may be refused where a longer,
            // safer one is not: the exact search over (length, Σ, risk) labels finds the
            // shortest walk within the budget.
            (CostKind::PathLength, SearchMode::Exact) if query.collision_budget.is_finite() => {
                self.search_with(prepared, &PathLength, query, &options)
            }
            (CostKind::PathLength, SearchMode::Exact) => {
                tmpnav_prm::shortest_length(road, prepared, query)
            }
            (CostKind::PathLength, SearchMode::Bfs) => {
                tmpnav_prm::bfs_on_tree(road, prepared, &PathLength, &self.tree(query.start), query)
            }
            (CostKind::DistanceAndUncertainty, _) => {
                self.search_with(prepared, &UncertaintyAndDistance, query, &options)
            }
            (CostKind::Uncertainty, _) => self.search_with(prepared, &Uncertainty, query, &options),
            (CostKind::StraightLine, _) => Err(tmpnav_prm::PrmError::InvalidQuery(
                "configuration 2 does not search the roadmap".to_owned(),
            )),
        }
    }

    /// A roadmap search of a covariance-dependent cost in the configured mode, with the
    /// shared breadth-first trees and cost floors.
    fn search_with<E: Estimator + Sync>(
        &self,
        prepared: &Prepared<E>,
        cost: &impl MotionCost,
        query: &Query,
        options: &ExactOptions,
    ) -> Result<SearchResult, tmpnav_prm::PrmError> {
        let road = &self.roadmap;
        match (self.params.search, &self.floors) {
            (SearchMode::Bfs, _) => {
                tmpnav_prm::bfs_on_tree(road, prepared, cost, &self.tree(query.start), query)
            }
            (SearchMode::Exact, Some(floors)) => {
                tmpnav_prm::exact_with(road, prepared, cost, floors, query, options)
            }
            (SearchMode::Exact, None) => tmpnav_prm::exact(road, prepared, cost, query, options),
        }
    }

    /// Configuration 2: no motion planning. The robot is taken straight (walls ignored,
    /// as the paper's config 2 ignores them) to the instantiation nearest its mean; the
    /// covariance is propagated along that straight line by the step-by-step EKF with the
    /// scenario's sensor (range and line of sight), so `bound` is an honest `c_Σg` of
    /// that straight drive.
    fn straight_line(
        &self,
        start: &BeliefState,
        r: usize,
    ) -> Result<Result<Motion, NoMotion>, String> {
        let from = start.belief.position();
        let Some(&goal) = self.roadmap.instances[r].iter().min_by(|&&a, &&b| {
            let da = (self.roadmap.nodes[a].position - from).norm();
            let db = (self.roadmap.nodes[b].position - from).norm();
            da.total_cmp(&db)
        }) else {
            return Ok(Err(NoMotion::Unreachable));
        };
        let to = self.roadmap.nodes[goal].position;
        let distance = (to - from).norm();
        let mut beliefs = vec![start.belief];
        if distance > 0.0 {
            let drive = EdgeDrive::new(
                from,
                to,
                self.params.planner.step_length,
                prm_scenario::roadmap_config(&self.scenario).update_at,
                &ScenarioVisibility(&self.scenario),
                u64::MAX - goal as u64,
            )
            .map_err(|e| e.to_string())?;
            let ekf = StepEkf::new(
                prm_scenario::models(&self.scenario),
                prm_scenario::observations(&self.scenario),
            )
            .map_err(|e| e.to_string())?;
            let mut end = ekf.propagate(&start.belief, &drive, &());
            if self.scenario.planner.observations == tmpnav_world::Observations::Ml {
                // With maximum-likelihood readings the mean is the nominal end point; the
                // filter's arithmetic leaves ~1e-15 of drift, which would make the next
                // call's distance from this node not exactly 0.
                end.mean.x = to.x;
                end.mean.y = to.y;
            }
            beliefs.push(end);
        }
        let goal_trace = beliefs.last().map_or(start.belief.trace(), Belief::trace);
        let mut path = vec![start.node];
        if distance > 0.0 {
            path.push(goal);
        }
        Ok(Ok(Motion {
            region: r,
            goal,
            cost: distance,
            goal_trace,
            path,
            beliefs,
            risk: 0.0,
        }))
    }

    /// What the steps need of this engine; `None` where steps do not apply (no transfer,
    /// as with sampled observations, or no cost floors).
    fn step_context(&self) -> Option<crate::steps::StepContext<'_, TransferEstimator>> {
        let (Propagator::Transfer(prepared), Some(floors)) = (&self.propagator, &self.floors)
        else {
            return None;
        };
        Some(crate::steps::StepContext {
            roadmap: &self.roadmap,
            prepared,
            floors,
            eta: self.params.planner.eta,
            budget: collision_budget(self.kind, &self.params),
            engine_id: self.id,
        })
    }

    /// The steps of a navigation call towards region `target` from attachment state
    /// `state` (`alternatives=steps`, [`crate::steps`]), weighed with the request's
    /// `weights`, with motion plans when `plans`; `None` where steps do not apply (a cost
    /// that does not depend on Σ, or sampled observations, which have no transfer).
    pub fn steps(
        &self,
        state: &[u8],
        target: usize,
        weights: &[f64],
        plans: bool,
    ) -> Result<Option<Vec<tmpnav_abi::Step>>, String> {
        let Some(context) = self.step_context() else {
            return Ok(None);
        };
        let label = |v: NodeId| self.node_label(v);
        match self.kind {
            CostKind::Uncertainty => {
                crate::steps::steps(&context, &Uncertainty, state, target, weights, plans, label)
                    .map(Some)
            }
            CostKind::DistanceAndUncertainty => crate::steps::steps(
                &context,
                &UncertaintyAndDistance,
                state,
                target,
                weights,
                plans,
                label,
            )
            .map(Some),
            CostKind::PathLength | CostKind::StraightLine => Ok(None),
        }
    }

    /// The steps from `state` towards every `(target, weights)` of `targets` in one
    /// answer (ABI 1.4's step family, [`crate::steps::family`]); `None` where
    /// [`Engine::steps`] is `None` (no stepwise answers).
    pub fn step_family(
        &self,
        state: &[u8],
        targets: &[(usize, &[f64])],
        plans: bool,
    ) -> Result<Option<tmpnav_abi::StepFamily>, String> {
        let Some(context) = self.step_context() else {
            return Ok(None);
        };
        let label = |v: NodeId| self.node_label(v);
        match self.kind {
            CostKind::Uncertainty => {
                crate::steps::family(&context, &Uncertainty, state, targets, plans, label).map(Some)
            }
            CostKind::DistanceAndUncertainty => crate::steps::family(
                &context,
                &UncertaintyAndDistance,
                state,
                targets,
                plans,
                label,
            )
            .map(Some),
            CostKind::PathLength | CostKind::StraightLine => Ok(None),
        }
    }

    /// Whether in-progress walk `a` dominates `b` at their common node within the factor
    /// `scale` by their covariances, through the turn onto every outgoing edge when they
    /// arrived over different edges ([`CostFloors::arrivals_dominate`]); no without the
    /// floors (steps do not run without them).
    pub fn walk_dominates(&self, a: &InProgress, b: &InProgress, scale: f64) -> bool {
        let Some(floors) = &self.floors else {
            return false;
        };
        // At an instantiation, a walk above η does not prune one within it that may end
        // here (the exact search's guard: the ε-bound's η caveat, closed where it costs
        // least).
        let eta = self.params.planner.eta;
        let ends_here = matches!(
            self.roadmap.nodes.get(b.at.node).map(|n| &n.kind),
            Some(NodeKind::Instance(_))
        ) && b.at.belief.trace() <= eta;
        if ends_here && a.at.belief.trace() > eta {
            return false;
        }
        a.at.node == b.at.node
            && floors.arrivals_dominate(
                &self.roadmap,
                a.at.node,
                (a.arrival, &a.at.belief.cov),
                (b.arrival, &b.at.belief.cov),
                scale,
            )
    }

    /// A label for a node: `c4#2` for the second instantiation of `c4`.
    pub fn node_label(&self, node: NodeId) -> String {
        match self.roadmap.nodes.get(node).map(|n| &n.kind) {
            Some(NodeKind::Instance(r)) => {
                let r = *r;
                let index = self.roadmap.instances[r]
                    .iter()
                    .position(|&n| n == node)
                    .map_or(0, |i| i + 1);
                format!("{}#{index}", self.roadmap.region_names[r])
            }
            Some(NodeKind::Start) => "start".to_owned(),
            Some(NodeKind::Sample) => format!("node{node}"),
            Some(NodeKind::Passage) => format!("passage{node}"),
            None => format!("node{node}?"),
        }
    }
}
