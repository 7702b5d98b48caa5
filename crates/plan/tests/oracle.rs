//! Oracle for config4's task plans (issue 12, point 5): on seeded small office roadmaps,
//! the cost of the plan A* finds with the real pipeline (the `config4` cdylib loaded
//! through `tmpnav-host`, the task planner of `tmpnav plan`) equals the least cost an
//! independent brute force finds.
//!
//! The scenario is `tests/data/small_office_lit.json`: a 16 × 10 m office (start, three
//! cubicles, the lift, a desk block) with five landmarks seen from everywhere and a precise
//! sensor, radius connection, d = 0.3 (about 53 nodes, 600 directed edges). Where the
//! belief at a node depends strongly on the route there, neither side finishes in time:
//! on `scenarios/office.json` at d ≤ 0.5 the doors connect only with k ≈ 20 (d = 0.3:
//! 27 of seeds 1..30 with k = 20, none with k = 6), and one exact query at ε = 0 from S to
//! c3 takes 63 s (seed 1, debug); on the same small office with two landmarks, range 4 m
//! and the office's sensor, the exact search at ε = 0 reaches its 200,000-label cap on
//! A*'s first query and the brute force needs more than 2·10⁶ EKF propagations on seed 1
//! (its floors, below, are the beliefs of walks that loop past a landmark first, so they
//! are 3 to 50 times below what a plan from the start reaches).
//!
//! The pipeline runs with `search=exact`, `epsilon=0` and navigation answered edge by
//! edge (`alternatives=steps`, the default; one check also with `alternatives=pareto`,
//! `pareto_ceiling=1.2`: each navigation action offers its Pareto front of walks up to 1.2
//! times its cheapest), and `collision_probability=1`: the collision budget is switched off, so a leg is feasible
//! iff trace(Σ_goal) ≤ η, as in the paper's configuration 4; default task search (A*,
//! LM-cut, the plugin's sound belief dominance on).
//!
//! The brute force shares no search code with the plugin or the task planner. It takes
//! the roadmap as input (`Roadmap::build` on the same scenario and parameters, as the
//! plugin's `Engine::new` does) and nothing else of `tmpnav-prm`: it tries every visiting
//! order of the cubicles, then the lift, and for each leg every walk on the roadmap from the
//! current node to any instantiation of the target region, chaining the belief edge by
//! edge through the step-by-step EKF (`tmpnav_ekf::StepEkf`, maximum-likelihood readings,
//! the turn onto each edge included), not the edge transfer the plugin propagates with. A
//! leg costs c_Σ + c_Σg (trace(Σ) summed over the walk's nodes after its start, goal
//! included, plus trace(Σ) at the goal; DESIGN.md §4, `tmpnav_prm::cost::Uncertainty`) and
//! is feasible iff trace(Σ_goal) ≤ η; a plan adds 4 per `collect_document` (the domain's
//! metric). Visiting other regions on the way, or self-moves, never pays: a walk through an
//! intermediate region as one leg costs its two legs minus the intermediate terminal term
//! and has one feasibility check fewer, so the orders of the required regions suffice.
//!
//! Walk length. No fixed cap: the search is branch and bound on cost, exhaustive below the
//! incumbent. Every edge e adds trace(Σ) on arrival, and that is at least `floor[e] > 0`
//! ([`edge_floors`]: EKF prediction and the Joseph-form update with the optimal gain are
//! monotone in the Loewner order when the readings are maximum likelihood, since the means
//! then follow the nominal path, and the turn only adds noise). So a walk below a bound U
//! has fewer than U / min(floor) edges: the set of walks it enumerates is finite, and every
//! walk cheaper than U is in it. U starts at the collects plus 1.1 times the lower bound of
//! the motions, and its motion part grows by 10% until a plan is found below it (then that
//! plan is the optimum: every cheaper one was enumerated). Each arrival checks its trace
//! against its floor, so a wrong floor fails the test. (On these roadmaps the optimal
//! plans' walks have 2 to 5 edges.)
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BinaryHeap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::{Matrix3, Vector3};
use tmpnav_ekf::{Belief, Estimator, Observations, StepEkf};
use tmpnav_plan::{Session, load_problem};
use tmpnav_prm::{Roadmap, scenario as prm_scenario};
use tmpnav_task::search::Options;
use tmpnav_world::{Connection, Scenario};

/// Roadmap seeds (the plugin parameter `seed`).
const SEEDS: std::ops::RangeInclusive<u64> = 1..=30;
/// Samples per m² of free space.
const DENSITY: f64 = 0.3;
/// Connection radius (m).
const RADIUS: f64 = 4.0;
/// Instantiations per region.
const INSTANTIATIONS: usize = 2;
/// `collect_document`'s cost in domains/office.pddl's metric.
const COLLECT_COST: f64 = 4.0;
/// Sweeps of the floor computation (each keeps the floors valid; more tighten them).
const FLOOR_SWEEPS: usize = 20;
/// EKF propagations the brute force may spend on one problem before it gives up (so a
/// roadmap it cannot handle fails the test instead of hanging it).
const PROPAGATION_BUDGET: u64 = 2_000_000;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The plugin's `pareto_ceiling`: each action offers its non-dominated walks up to 1.2
/// times its cheapest one. ε = 0's fronts grow fast with the ceiling (the default 2 runs
/// into the label cap here); A* is then proven optimal among plans whose walks keep within
/// the ceiling, and the brute force, over every walk, checks that this loses nothing on
/// these seeds.
const PARETO_CEILING: f64 = 1.2;

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/small_office_lit.json")
}

/// The plugin parameters of a run at `seed`.
fn params(seed: u64, extra: &[(&str, &str)]) -> Vec<(String, String)> {
    let mut p: Vec<(String, String)> = [
        ("density", DENSITY.to_string()),
        ("radius", RADIUS.to_string()),
        ("instantiations", INSTANTIATIONS.to_string()),
        ("seed", seed.to_string()),
        ("search", "exact".to_owned()),
        ("epsilon", "0".to_owned()),
        ("pareto_ceiling", PARETO_CEILING.to_string()),
        ("collision_probability", "1".to_owned()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v))
    .collect();
    for (k, v) in extra {
        match p.iter_mut().find(|(key, _)| key == k) {
            Some(slot) => slot.1 = (*v).to_owned(),
            None => p.push(((*k).to_owned(), (*v).to_owned())),
        }
    }
    p
}

/// The roadmap the plugin builds for these parameters (construction is deterministic).
fn roadmap(seed: u64) -> (Scenario, Roadmap) {
    let mut scenario = Scenario::load(&scenario_path()).unwrap();
    scenario.planner.density = DENSITY;
    scenario.planner.connection = Connection::Radius(RADIUS);
    scenario.planner.instantiations = INSTANTIATIONS;
    scenario.planner.seed = seed;
    scenario.planner.collision_probability = Some(1.0);
    scenario.planner.validate().unwrap();
    let map = Roadmap::build(
        &scenario,
        &prm_scenario::roadmap_config(&scenario),
        prm_scenario::start_position(&scenario),
    )
    .unwrap();
    (scenario, map)
}

/// An office problem: the cubicles whose document is requested, and its PDDL file.
struct Problem {
    name: &'static str,
    cubicles: Vec<&'static str>,
    path: PathBuf,
}

/// The small office's problem that requests the documents of `cubicles`, written to a
/// temp dir (every `triggered` pair is initialised, as the office problems do).
fn problem(name: &'static str, cubicles: &[&'static str]) -> Problem {
    let regions = ["s", "c1", "c2", "c3", "l"];
    let mut init = String::from("(robot_in r s)\n");
    for r in regions {
        let get = u8::from(cubicles.contains(&r));
        writeln!(init, "  (= (get {r}) {get})").unwrap();
    }
    init.push_str(
        "  (= (act-cost) 0) (= (goal-trace) 0) (= (external) 0) (= (bound) 0) (= (prepared) 0)\n",
    );
    for a in regions {
        for b in regions {
            write!(init, " (= (triggered {a} {b}) 0)").unwrap();
        }
    }
    let text = format!(
        "(define (problem small-office-{name})\n (:domain office)\n (:objects r - robot {} - region)\n (:init {init})\n (:goal (reached l))\n (:metric minimize (act-cost)))\n",
        regions.join(" ")
    );
    let dir = std::env::temp_dir().join(format!("tmpnav-oracle-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.pddl"));
    std::fs::write(&path, text).unwrap();
    Problem {
        name,
        cubicles: cubicles.to_vec(),
        path,
    }
}

/// The brute force's best plan.
#[derive(Debug, Clone, Default)]
struct Best {
    cost: f64,
    /// Region names in visiting order, the lift last.
    order: Vec<String>,
    /// Edges of each leg's walk.
    walk_edges: Vec<usize>,
    /// Motion cost of each leg (c_Σ + c_Σg).
    leg_costs: Vec<f64>,
}

/// Exhaustive branch and bound over visiting orders and walks (see the module docs).
struct BruteForce<'a> {
    map: &'a Roadmap,
    ekf: StepEkf,
    eta: f64,
    /// `floor[e]`: a lower bound of trace(Σ) on arrival over edge e, from any belief.
    floor: Vec<f64>,
    /// `to_go[r][v]`: a lower bound of a leg from v to region r of at least one edge
    /// (the floors of its edges plus the last one's again, for the terminal term).
    to_go: Vec<Vec<f64>>,
    /// `target[r][v]`: whether v is an instantiation of region r.
    target: Vec<Vec<bool>>,
    propagations: u64,
    best: Best,
    bound: f64,
}

impl<'a> BruteForce<'a> {
    fn new(scenario: &Scenario, map: &'a Roadmap) -> Self {
        let ekf = StepEkf::new(
            prm_scenario::models(scenario),
            Observations::MaximumLikelihood,
        )
        .unwrap();
        let floor = edge_floors(&ekf, map, &prm_scenario::start_belief(scenario));
        let n = map.nodes.len();
        let mut target = vec![vec![false; n]; map.instances.len()];
        for (r, nodes) in map.instances.iter().enumerate() {
            for &v in nodes {
                target[r][v] = true;
            }
        }
        let mut incoming = vec![Vec::new(); n];
        for (id, e) in map.edges.iter().enumerate() {
            incoming[e.to].push(id);
        }
        // Backward Dijkstra on the floors, seeded with the last edges into the region.
        let to_go = target
            .iter()
            .map(|is_goal| {
                let mut dist = vec![f64::INFINITY; n];
                for (id, e) in map.edges.iter().enumerate() {
                    if is_goal[e.to] {
                        dist[e.from] = dist[e.from].min(2.0 * floor[id]);
                    }
                }
                let mut heap: BinaryHeap<(std::cmp::Reverse<u64>, usize)> = (0..n)
                    .filter(|&v| dist[v].is_finite())
                    .map(|v| (std::cmp::Reverse(dist[v].to_bits()), v))
                    .collect();
                let mut done = vec![false; n];
                while let Some((_, u)) = heap.pop() {
                    if std::mem::replace(&mut done[u], true) {
                        continue;
                    }
                    for &id in &incoming[u] {
                        let w = map.edges[id].from;
                        let d = dist[u] + floor[id];
                        if d < dist[w] {
                            dist[w] = d;
                            heap.push((std::cmp::Reverse(d.to_bits()), w));
                        }
                    }
                }
                dist
            })
            .collect();
        BruteForce {
            map,
            ekf,
            eta: scenario.planner.eta,
            floor,
            to_go,
            target,
            propagations: 0,
            best: Best::default(),
            bound: f64::INFINITY,
        }
    }

    /// A lower bound of a leg from any instantiation of `from` (or from `start`) to `to`.
    fn leg_floor(&self, from: Option<usize>, start: usize, to: usize) -> f64 {
        match from {
            None => self.to_go[to][start],
            Some(r) => self.map.instances[r]
                .iter()
                .map(|&v| self.to_go[to][v])
                .fold(f64::INFINITY, f64::min),
        }
    }

    /// The least cost over every visiting order of `cubicles` then `lift`.
    fn solve(&mut self, start: &Belief, cubicles: &[usize], lift: usize) -> Best {
        let mut orders = Vec::new();
        permutations(&mut cubicles.to_vec(), 0, &mut orders);
        let fixed = COLLECT_COST * cubicles.len() as f64;
        let plans: Vec<(Vec<usize>, Vec<f64>)> = orders
            .into_iter()
            .map(|mut legs| {
                legs.push(lift);
                // rest[i]: lower bound of legs i.. plus the fixed costs.
                let mut rest = vec![fixed; legs.len() + 1];
                for i in (0..legs.len()).rev() {
                    let from = (i > 0).then(|| legs[i - 1]);
                    rest[i] = rest[i + 1] + self.leg_floor(from, self.map.start, legs[i]);
                }
                (legs, rest)
            })
            .collect();
        let lower = plans
            .iter()
            .map(|(_, rest)| rest[0])
            .fold(f64::INFINITY, f64::min);
        assert!(lower.is_finite(), "some region is unreachable");
        // Raise the motion part of the bound (the collects are fixed) until a plan is found.
        let mut motion = (lower - fixed).max(1e-9) * 1.1;
        loop {
            let bound = fixed + motion;
            self.bound = bound;
            for (legs, rest) in &plans {
                let mut edges = Vec::with_capacity(legs.len());
                self.walk(legs, rest, 0, self.map.start, start, 0.0, 0, &mut edges);
            }
            if self.bound < bound {
                return self.best.clone();
            }
            motion *= 1.1;
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn walk(
        &mut self,
        legs: &[usize],
        rest: &[f64],
        leg: usize,
        node: usize,
        belief: &Belief,
        g: f64,
        depth: usize,
        edges: &mut Vec<(usize, f64)>,
    ) {
        let map = self.map;
        let to = legs[leg];
        for &id in &map.outgoing[node] {
            let e = &map.edges[id];
            self.propagations += 1;
            assert!(
                self.propagations <= PROPAGATION_BUDGET,
                "brute force over budget ({PROPAGATION_BUDGET} propagations)"
            );
            let b = self.ekf.propagate_unprepared(belief, &e.drive);
            let t = b.trace();
            assert!(
                t >= self.floor[id] * (1.0 - 1e-9),
                "edge {id}: trace {t} below its floor {}",
                self.floor[id]
            );
            let arrived = g + t;
            if self.target[to][e.to] && t <= self.eta {
                let total = arrived + t;
                edges.push((depth + 1, total));
                if leg + 1 == legs.len() {
                    let cost = total + rest[leg + 1];
                    if cost < self.bound {
                        self.bound = cost;
                        self.best = Best {
                            cost,
                            order: legs.iter().map(|&r| map.region_names[r].clone()).collect(),
                            walk_edges: edges.iter().map(|&(n, _)| n).collect(),
                            leg_costs: edges
                                .iter()
                                .scan(0.0, |before, &(_, at)| {
                                    let leg = at - *before;
                                    *before = at;
                                    Some(leg)
                                })
                                .collect(),
                        };
                    }
                } else if total + rest[leg + 1] < self.bound {
                    self.walk(legs, rest, leg + 1, e.to, &b, total, 0, edges);
                }
                edges.pop();
            }
            if arrived + self.to_go[to][e.to] + rest[leg + 1] < self.bound {
                self.walk(legs, rest, leg, e.to, &b, arrived, depth + 1, edges);
            }
        }
    }
}

/// Drives `edge` from its tail with covariance `cov`, already turned onto it.
fn drive_straight(ekf: &StepEkf, edge: &tmpnav_prm::Edge, cov: &Matrix3<f64>) -> Matrix3<f64> {
    let d = &edge.drive;
    let belief = Belief {
        mean: Vector3::new(d.from.x, d.from.y, d.heading),
        cov: *cov,
    };
    ekf.propagate_unprepared(&belief, d).cov
}

/// A lower bound of two covariances in the Loewner order: with A = S², S⁻¹ B S⁻¹ = U D Uᵀ,
/// `S U min(I, D) Uᵀ S` is below A (min(I, D) ⪯ I) and below B (min(I, D) ⪯ D).
fn meet(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    let eig = a.symmetric_eigen();
    if eig.eigenvalues.min() <= 0.0 {
        return Matrix3::zeros();
    }
    let root = eig.eigenvectors
        * Matrix3::from_diagonal(&eig.eigenvalues.map(f64::sqrt))
        * eig.eigenvectors.transpose();
    let inv_root = eig.eigenvectors
        * Matrix3::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l.sqrt()))
        * eig.eigenvectors.transpose();
    let whitened = inv_root * b * inv_root;
    let w = ((whitened + whitened.transpose()) * 0.5).symmetric_eigen();
    let clipped = w.eigenvectors
        * Matrix3::from_diagonal(&w.eigenvalues.map(|l| l.min(1.0)))
        * w.eigenvectors.transpose();
    let m = root * clipped * root;
    (m + m.transpose()) * 0.5
}

/// `floor[e]`: a lower bound of trace(Σ) on arrival over edge e in any plan from `start`.
///
/// `low[v]` is a covariance below every belief the robot can have at v (arrived there,
/// or the start belief at the start node). Driving an edge is monotone in the Loewner
/// order under maximum-likelihood readings, and turning onto it only adds noise, so every
/// arrival over u → v is above `drive(low[u])`, and `low[v]` may be raised to a lower
/// bound of those. Starting from zero, every sweep keeps the bounds valid (by induction
/// over the walk), so the number of sweeps only decides how tight they are.
fn edge_floors(ekf: &StepEkf, map: &Roadmap, start: &Belief) -> Vec<f64> {
    let n = map.nodes.len();
    let mut incoming = vec![Vec::new(); n];
    for (id, e) in map.edges.iter().enumerate() {
        incoming[e.to].push(id);
    }
    // Nodes the start cannot reach have no belief; their floors may grow without end.
    let reachable = map.reachable_from(map.start);
    let mut low = vec![Matrix3::zeros(); n];
    low[map.start] = start.cov;
    for _sweep in 0..FLOOR_SWEEPS {
        let mut change: f64 = 0.0;
        for v in 0..n {
            let mut bound: Option<Matrix3<f64>> = (v == map.start).then_some(start.cov);
            for &id in &incoming[v] {
                let arrival = drive_straight(ekf, &map.edges[id], &low[map.edges[id].from]);
                bound = Some(match bound {
                    None => arrival,
                    Some(b) => meet(&b, &arrival),
                });
            }
            if let Some(b) = bound {
                if reachable[v] {
                    change = change.max((b.trace() - low[v].trace()) / b.trace().max(1e-300));
                }
                low[v] = b;
            }
        }
        if change < 1e-6 {
            break;
        }
    }
    map.edges
        .iter()
        .map(|e| drive_straight(ekf, e, &low[e.from]).trace() * (1.0 - 1e-9))
        .collect()
}

/// Every permutation of `items[k..]` after `items[..k]`.
fn permutations(items: &mut Vec<usize>, k: usize, out: &mut Vec<Vec<usize>>) {
    if k == items.len() {
        out.push(items.clone());
        return;
    }
    for i in k..items.len() {
        items.swap(k, i);
        permutations(items, k + 1, out);
        items.swap(k, i);
    }
}

impl BruteForce<'_> {
    /// The cost of a plan given as node sequences, one per leg, re-evaluated with the
    /// brute force's own model (to tell a model difference from a search difference).
    fn evaluate(&self, start: &Belief, legs: &[Vec<usize>]) -> Option<f64> {
        let mut belief = *start;
        let mut cost = 0.0;
        for nodes in legs {
            let mut t = None;
            for pair in nodes.windows(2) {
                let id = self.map.edge_between(pair[0], pair[1])?;
                belief = self
                    .ekf
                    .propagate_unprepared(&belief, &self.map.edges[id].drive);
                let trace = belief.trace();
                cost += trace;
                t = Some(trace);
            }
            cost += t?;
        }
        Some(cost)
    }
}

/// One seed's numbers.
struct Row {
    seed: u64,
    nodes: usize,
    edges: usize,
    brute: Best,
    astar: f64,
    astar_reevaluated: Option<f64>,
    astar_order: Vec<String>,
    propagations: u64,
    brute_secs: f64,
    astar_secs: f64,
}

/// Equal within a relative 1e-6 (the motion costs here are of order 1e-3, so no
/// absolute slack beyond rounding).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()) + 1e-15
}

/// A* with config4 on `problem` at `seed` (plugin parameters [`params`] with `extra`
/// over them): its metric, the regions it drove to with each motion's cost, and its walks
/// as node sequences.
/// A plan's cost, its navigation targets with their costs, and its walks (roadmap nodes).
type Planned = (f64, Vec<String>, Vec<Vec<usize>>);

fn astar(problem: &Problem, seed: u64, extra: &[(&str, &str)]) -> Planned {
    try_astar(problem, seed, extra)
        .unwrap_or_else(|e| panic!("{} seed {seed} {extra:?}: {e}", problem.name))
}

/// [`astar`], or why no plan was found (an infeasible problem: no walk within η and the
/// collision budget).
fn try_astar(problem: &Problem, seed: u64, extra: &[(&str, &str)]) -> Result<Planned, String> {
    let (d, p) = load_problem(&root().join("domains/office.pddl"), &problem.path).unwrap();
    let session = Session::start("config4", &scenario_path(), &params(seed, extra), false)
        .unwrap_or_else(|e| {
            panic!("{e}\n(build the plugin first: cargo build -p tmpnav-plugin-config4)")
        });
    let run = session
        .plan(&d, &p, &Options::default())
        .map_err(|e| e.to_string())?;
    let walks = run
        .navigation()
        .map(|(_, step)| {
            step.waypoints
                .iter()
                .map(|w| w.node.map(|n| n as usize))
                .collect::<Option<Vec<usize>>>()
                .expect("config4 waypoints name their roadmap nodes")
        })
        .collect();
    let order = run
        .navigation()
        .map(|(_, step)| format!("{} {:.9}", step.to, step.external.unwrap_or(f64::NAN)))
        .collect();
    Ok((run.plan.metric, order, walks))
}

fn run_seed(problem: &Problem, seed: u64, answers: Answers) -> Row {
    let (scenario, map) = roadmap(seed);
    let region = |name: &str| map.region_index(name).unwrap();
    let cubicles: Vec<usize> = problem.cubicles.iter().map(|c| region(c)).collect();
    let start = prm_scenario::start_belief(&scenario);

    let clock = Instant::now();
    let mut brute = BruteForce::new(&scenario, &map);
    let best = brute.solve(&start, &cubicles, region("l"));
    let brute_secs = clock.elapsed().as_secs_f64();
    eprintln!(
        "{} seed {seed}: brute force {:.9} in {brute_secs:.2} s ({} propagations)",
        problem.name, best.cost, brute.propagations
    );

    let clock = Instant::now();
    let extra: &[(&str, &str)] = match answers {
        Answers::Steps => &[],
        Answers::Pareto => &[("alternatives", "pareto")],
    };
    let (cost, astar_order, walks) = astar(problem, seed, extra);
    let astar_secs = clock.elapsed().as_secs_f64();
    let astar_reevaluated = brute
        .evaluate(&start, &walks)
        .map(|c| c + COLLECT_COST * cubicles.len() as f64);
    Row {
        seed,
        nodes: map.nodes.len(),
        edges: map.edges.len(),
        brute: best,
        astar: cost,
        astar_reevaluated,
        astar_order,
        propagations: brute.propagations,
        brute_secs,
        astar_secs,
    }
}

/// Seeds of the two-cubicle problem whose optimum takes a walk beyond the Pareto
/// alternatives' ceiling (measured): seed 24's first leg costs 0.000872660, 1.37 times the
/// cheapest walk from s to c3 (0.000635731), above `pareto_ceiling` = 1.2. There A* over
/// Pareto alternatives is optimal among the plans it compares and above the brute force,
/// which the check requires of them; steps have no ceiling and must agree.
const BEYOND_CEILING: &[(&str, u64)] = &[("c2c3", 24)];

/// The plugin's navigation answers a check runs with.
#[derive(Clone, Copy, PartialEq)]
enum Answers {
    /// `alternatives=steps` (the default of `search=exact`): edge by edge.
    Steps,
    /// `alternatives=pareto`: each action's Pareto front up to `pareto_ceiling`.
    Pareto,
}

fn check(problem: &Problem, seeds: impl IntoIterator<Item = u64>, answers: Answers) {
    let mut table = String::new();
    let mut failures = 0;
    for seed in seeds {
        let row = run_seed(problem, seed, answers);
        // The motion parts (the collects are the same in every plan), so that the relative
        // 1e-6 is not diluted by the collects' 4 each.
        let fixed = COLLECT_COST * problem.cubicles.len() as f64;
        let agree = close(row.brute.cost - fixed, row.astar - fixed);
        // A plan is a real plan, so A* is never below the brute force; above it only
        // where the optimum lies beyond the ceiling.
        let beyond = answers == Answers::Pareto
            && BEYOND_CEILING.contains(&(problem.name, seed))
            && row.astar > row.brute.cost;
        failures += usize::from(!agree && !beyond);
        writeln!(
            table,
            "{} seed {:2}: {} nodes {} edges | brute {:.9} {:?} legs {:.9?} walk edges {:?} ({} props, {:.2} s) | A* {:.9} {:?} re-evaluated {:?} ({:.2} s) | {}",
            problem.name,
            row.seed,
            row.nodes,
            row.edges,
            row.brute.cost,
            row.brute.order,
            row.brute.leg_costs,
            row.brute.walk_edges,
            row.propagations,
            row.brute_secs,
            row.astar,
            row.astar_order,
            row.astar_reevaluated,
            row.astar_secs,
            if agree {
                "agree"
            } else if beyond {
                "above: optimum beyond the ceiling"
            } else {
                "DIFFER"
            }
        )
        .unwrap();
    }
    eprintln!("{table}");
    assert_eq!(failures, 0, "A* differs from the brute force:\n{table}");
}

/// A* (config4, exact, ε = 0, navigation answered edge by edge: `alternatives=steps`)
/// equals the brute force on 30 seeds, two cubicles, seed 24 included. With one answer per
/// navigation action (the cheapest walk for its start belief, `alternatives=cheapest`) A*
/// was above the brute force on 9 of the 30 seeds (17 of 30 with three cubicles): there
/// the optimum takes a costlier leg whose goal belief makes a later leg cheaper.
#[test]
fn config4_astar_equals_brute_force_with_two_cubicles() {
    check(&problem("c2c3", &["c2", "c3"]), SEEDS, Answers::Steps);
}

/// As [`config4_astar_equals_brute_force_with_two_cubicles`], with three cubicles, on all
/// 30 seeds.
#[test]
fn config4_astar_equals_brute_force_with_three_cubicles() {
    check(
        &problem("c1c2c3", &["c1", "c2", "c3"]),
        SEEDS,
        Answers::Steps,
    );
}

/// A* over the Pareto alternatives (`alternatives=pareto`, ε = 0, `pareto_ceiling` 1.2)
/// equals the brute force except where the optimum lies beyond the ceiling
/// ([`BEYOND_CEILING`]), on the first ten seeds and seed 24.
#[test]
fn config4_astar_over_pareto_alternatives_equals_brute_force_below_the_ceiling() {
    check(
        &problem("c2c3", &["c2", "c3"]),
        (1..=10).chain([24]),
        Answers::Pareto,
    );
}

/// The model half of the oracle, which runs today: on every seed, the cost of A*'s plan
/// (config4, `search=bfs`, whose searches finish, and η = 10 so that every seed has a
/// plan; η does not enter the cost) equals the cost the brute force's own
/// model gives its walks (the step-by-step EKF edge by edge, c_Σ + c_Σg per leg, the
/// collects), so the plugin's transfer estimator, cost and the task planner's metric
/// agree with the independent model the brute force minimises.
#[test]
fn config4_plan_costs_are_the_step_ekf_costs_of_their_walks() {
    let problem = problem("c2c3-model", &["c2", "c3"]);
    let mut table = String::new();
    let mut failures = 0;
    for seed in SEEDS {
        let (scenario, map) = roadmap(seed);
        let brute = BruteForce::new(&scenario, &map);
        let (cost, order, walks) = astar(&problem, seed, &[("search", "bfs"), ("eta", "10")]);
        let model = brute
            .evaluate(&prm_scenario::start_belief(&scenario), &walks)
            .map(|c| c + COLLECT_COST * problem.cubicles.len() as f64);
        let fixed = COLLECT_COST * problem.cubicles.len() as f64;
        let agree = model.is_some_and(|m| close(m - fixed, cost - fixed));
        failures += usize::from(!agree);
        writeln!(
            table,
            "seed {seed:2}: A* {cost:.9} {order:?}, step EKF {model:?}: {}",
            if agree { "agree" } else { "DIFFER" }
        )
        .unwrap();
    }
    assert_eq!(
        failures, 0,
        "plan costs differ from the step-by-step EKF's:\n{table}"
    );
}

/// Issue 12's plan-level checks on the same roadmaps and parameters (exact, ε = 0), with
/// two cubicles: A* over `search=exact` is never above A* over `search=bfs`, and A* with
/// the task-level dominance off (`dominance=off`) costs the same as with the default.
#[test]
fn config4_exact_is_never_above_bfs_and_dominance_loses_nothing() {
    let problem = problem("c2c3-exact", &["c2", "c3"]);
    let mut table = String::new();
    let mut failures = 0;
    // Ten seeds: each runs A* three times (30 took over a minute of the test run).
    for seed in 1..=10u64 {
        let clock = Instant::now();
        let (exact, _, _) = astar(&problem, seed, &[]);
        let (bfs, _, _) = astar(&problem, seed, &[("search", "bfs")]);
        let (off, _, _) = astar(&problem, seed, &[("dominance", "off")]);
        let fixed = COLLECT_COST * problem.cubicles.len() as f64;
        let ok = exact - fixed <= (bfs - fixed) * (1.0 + 1e-9) && close(exact - fixed, off - fixed);
        failures += usize::from(!ok);
        writeln!(
            table,
            "seed {seed:2}: exact {exact:.9}, bfs {bfs:.9}, exact with dominance off {off:.9} ({:.2} s): {}",
            clock.elapsed().as_secs_f64(),
            if ok { "ok" } else { "FAIL" }
        )
        .unwrap();
        eprintln!("{}", table.lines().last().unwrap_or_default());
    }
    assert_eq!(failures, 0, "{table}");
}

/// ε = 0.1 (`s = 1 + ε`) stays within its stated bound, with η and collision budgets
/// that bind (at the shipped default ε, 0.5, the references below would end within
/// `η / 1.5^H`, below every goal trace of these roadmaps: see the next test). The theorem (plugins/belief, "Steps") bounds A* at ε by `s^H'` times the
/// cost of any plan `P*` whose walks end within `η / s^H'` and, under a collision budget,
/// keep it when the risk model's covariances are inflated by `s^H'`, `H'` that plan's
/// roadmap edges.
/// - Without a budget: where η does not bind (the ε = 0 plan at `η / s^(2H)`, `H` the
///   ε = 0 plan's edges, costs the same as at η, so the tightened optimum is the plan
///   itself and `H' = H`), that is `s^H` times the ε = 0 cost, which is asserted (on the
///   whole cost, as proven: the cost slack multiplies g, collects included).
/// - Under a budget `B` of 0.2 (the default until there was none) and a tight one (0.02): `P*` is the ε = 0
///   plan with `planner.risk_inflation = s^H`, η / s^H and the budget `B − H·δ` (δ the
///   default `risk_slack`), `H` the edges of the ε = 0 plan under `B`; when its own edges
///   `H'` are at most `H` it is a valid reference (it keeps `B − H'·δ` at the smaller
///   inflation `s^H'` and ends within the larger `η / s^H'`), and
///   `cost ≤ s^H' · cost(P*)` is asserted.
/// - Never below the ε = 0 cost (both are real plans, and ε = 0 is optimal) on every seed
///   and budget.
#[test]
fn config4_epsilon_stays_within_its_bound_under_eta_and_budgets() {
    /// The belief plugins' default `risk_slack`.
    const RISK_SLACK: f64 = 1e-4;
    let epsilon: f64 = 0.1;
    let eps = format!("{epsilon}");
    let s = 1.0 + epsilon;
    let problem = problem("c2c3-eps", &["c2", "c3"]);
    let fixed = COLLECT_COST * problem.cubicles.len() as f64;
    let eta = Scenario::load(&scenario_path()).unwrap().planner.eta;
    let edges_of =
        |walks: &[Vec<usize>]| -> usize { walks.iter().map(|w| w.len().saturating_sub(1)).sum() };
    let mut table = String::new();
    let mut failures = 0;
    let mut bounded = 0;
    // Per budget: seeds with a valid reference, and seeds where the budget binds (its
    // ε = 0 optimum costs more than the unbudgeted one).
    let budgets = ["0.2", "0.02"];
    let mut referenced = [0usize; 2];
    let mut binds = [0usize; 2];
    for seed in 1..=10u64 {
        let (exact, _, walks) = astar(&problem, seed, &[]);
        let edges = edges_of(&walks);
        let tight = format!("{}", eta / s.powi(2 * edges as i32));
        let (tightened, _, _) = astar(&problem, seed, &[("eta", &tight)]);
        let (relaxed, _, _) = astar(&problem, seed, &[("epsilon", &eps)]);
        // The theorem bounds the whole cost (the cost slack multiplies g, collects
        // included).
        let bound = exact * s.powi(edges as i32);
        let eta_free = close(tightened - fixed, exact - fixed);
        bounded += usize::from(eta_free);
        let mut ok = relaxed - fixed >= (exact - fixed) * (1.0 - 1e-9)
            && (!eta_free || relaxed <= bound * (1.0 + 1e-9));
        let mut line = format!(
            "seed {seed:2}: eps 0 {exact:.9} ({edges} edges, eta binds: {}), eps {eps} {relaxed:.9} (bound {:.9})",
            !eta_free, bound
        );
        for (b, budget) in budgets.iter().enumerate() {
            let cp = ("collision_probability", *budget);
            let Ok((b_exact, _, b_walks)) = try_astar(&problem, seed, &[cp]) else {
                // Infeasible at ε = 0 is infeasible at every ε (the same walks exist).
                let relaxed_too = try_astar(&problem, seed, &[cp, ("epsilon", &eps)]).is_err();
                ok &= relaxed_too;
                line += &format!("; budget {budget}: infeasible");
                continue;
            };
            binds[b] += usize::from(!close(b_exact, exact));
            let (b_relaxed, _, _) = astar(&problem, seed, &[cp, ("epsilon", &eps)]);
            ok &= b_relaxed >= b_exact * (1.0 - 1e-9);
            let h = edges_of(&b_walks);
            let inflation = format!("{}", s.powi(h as i32));
            let reference_eta = format!("{}", eta / s.powi(h as i32));
            // The budget less H·risk_slack (the default 1e-4 per pruning).
            let reference_budget =
                format!("{}", budget.parse::<f64>().unwrap() - h as f64 * RISK_SLACK);
            let reference = try_astar(
                &problem,
                seed,
                &[
                    ("collision_probability", &reference_budget),
                    ("risk_inflation", &inflation),
                    ("eta", &reference_eta),
                ],
            );
            line += &format!("; budget {budget}: eps 0 {b_exact:.9}, eps {eps} {b_relaxed:.9}");
            match reference {
                Ok((r, _, r_walks)) if edges_of(&r_walks) <= h => {
                    let h_ref = edges_of(&r_walks);
                    let limit = r * s.powi(h_ref as i32);
                    referenced[b] += 1;
                    ok &= b_relaxed <= limit * (1.0 + 1e-9);
                    line += &format!(" (reference {r:.9}, {h_ref} edges, bound {limit:.9})");
                }
                Ok((r, _, r_walks)) => {
                    line += &format!(
                        " (reference {r:.9} of {} edges > {h}: not a reference)",
                        edges_of(&r_walks)
                    );
                }
                Err(_) => line += " (no reference: infeasible inflated)",
            }
        }
        failures += usize::from(!ok);
        writeln!(table, "{line}: {}", if ok { "ok" } else { "FAIL" }).unwrap();
        eprintln!("{}", table.lines().last().unwrap_or_default());
    }
    eprintln!("{table}");
    assert_eq!(failures, 0, "{table}");
    assert!(
        bounded >= 5,
        "eta binds on too many seeds to test the bound:\n{table}"
    );
    for (b, budget) in budgets.iter().enumerate() {
        assert!(
            referenced[b] >= 5,
            "budget {budget}: a valid reference on {} seeds only:\n{table}",
            referenced[b]
        );
    }
    eprintln!("the budget binds (0.2, 0.02): {binds:?} of 10 seeds");
}

/// The default ε (what `--motion-search exact` ships, `s = 1 + ε`) stays within its
/// proven bound where η cannot bind: with η far above every goal trace (and no collision
/// budget) the reference of the theorem (plugins/belief, "Steps") is the ε = 0 plan
/// itself, so A* at ε costs at most `s^H` times it, `H` its roadmap edges, and never less.
/// At the shipped ε the upper bound is loose (`1.5^H` ≥ 11 for the `H` ≥ 6 of these
/// plans), so what has teeth here is that ε finds a plan on every seed and never one
/// below the ε = 0 optimum; the measured ratios are printed (1.000000 on all ten seeds
/// when this was written). Where η binds, the theorem's reference needs η / s^H, which no
/// goal trace meets at this ε: the ε = 0.1 test above
/// (`config4_epsilon_stays_within_its_bound_under_eta_and_budgets`) checks that case.
#[test]
fn config4_default_epsilon_stays_within_its_bound() {
    let epsilon = tmpnav_plan::belief_defaults::EPSILON;
    let eps = format!("{epsilon}");
    let s = 1.0 + epsilon;
    let problem = problem("c2c3-default-eps", &["c2", "c3"]);
    let loose = ("eta", "1e6");
    let fixed = COLLECT_COST * problem.cubicles.len() as f64;
    let edges_of =
        |walks: &[Vec<usize>]| -> usize { walks.iter().map(|w| w.len().saturating_sub(1)).sum() };
    let mut table = String::new();
    let mut failures = 0;
    let mut worst: f64 = 1.0;
    for seed in 1..=10u64 {
        let (exact, _, walks) = astar(&problem, seed, &[loose]);
        let edges = edges_of(&walks);
        let (relaxed, _, _) = astar(&problem, seed, &[loose, ("epsilon", &eps)]);
        let bound = exact * s.powi(edges as i32);
        let ok =
            relaxed - fixed >= (exact - fixed) * (1.0 - 1e-9) && relaxed <= bound * (1.0 + 1e-9);
        // The motion costs alone (the collects are the same in every plan).
        let motion_ratio = (relaxed - fixed) / (exact - fixed);
        worst = worst.max(motion_ratio);
        failures += usize::from(!ok);
        writeln!(
            table,
            "seed {seed:2}: eps 0 {exact:.9} ({edges} edges), eps {eps} {relaxed:.9} (motion ratio {motion_ratio:.6}, bound {bound:.9}): {}",
            if ok { "ok" } else { "FAIL" }
        )
        .unwrap();
        eprintln!("{}", table.lines().last().unwrap_or_default());
    }
    assert_eq!(failures, 0, "{table}");
    eprintln!("worst motion-cost ratio at eps {eps}: {worst:.6}");
}

/// The mission search (`tmpnav_prm::mission`, one label search over visited cubicles,
/// node, arrival edge and Σ) at ε = 0 equals the brute force, and its walks re-priced by
/// the brute force's step-by-step EKF cost what it says: two cubicles on seeds 1 to 12 and
/// 24 (whose optimum lies beyond the task search's Pareto ceiling; the mission search has
/// none), three on seeds 1 and 2. (All 30 and 10 seeds agreed when run: 116 s in release,
/// up to 28 s for one three-cubicle seed, too long for every `cargo xtask test`.)
#[test]
fn mission_search_equals_brute_force() {
    let two: Vec<u64> = (1..=12).chain([24]).collect();
    for (name, cubicles, seeds) in [
        ("c2c3", vec!["c2", "c3"], two),
        ("c1c2c3", vec!["c1", "c2", "c3"], vec![1, 2]),
    ] {
        let mut table = String::new();
        let mut failures = 0;
        for seed in seeds {
            let (scenario, map) = roadmap(seed);
            let region = |name: &str| map.region_index(name).unwrap();
            let targets: Vec<usize> = cubicles.iter().map(|c| region(c)).collect();
            let start = prm_scenario::start_belief(&scenario);
            let mut brute = BruteForce::new(&scenario, &map);
            let best = brute.solve(&start, &targets, region("l"));
            let prepared = tmpnav_prm::Prepared::new(
                tmpnav_ekf::TransferEstimator::new(prm_scenario::models(&scenario)).unwrap(),
                &map,
            )
            .unwrap();
            let query = tmpnav_prm::MissionQuery {
                start: map.start,
                belief: start,
                eta: scenario.planner.eta,
                targets,
                last: region("l"),
                collision_budget: f64::INFINITY,
            };
            let options = tmpnav_prm::MissionOptions {
                epsilon: 0.0,
                ..tmpnav_prm::MissionOptions::default()
            };
            let found =
                tmpnav_prm::mission(&map, &prepared, &tmpnav_prm::Uncertainty, &query, &options)
                    .unwrap();
            assert!(!found.stats.cap_reached, "{name} seed {seed}: label cap");
            let fixed = COLLECT_COST * cubicles.len() as f64;
            let motion = found.cost.expect("a feasible mission");
            let walks: Vec<Vec<usize>> = found.legs.iter().map(|l| l.path.clone()).collect();
            let repriced = brute.evaluate(&start, &walks);
            let agree =
                close(best.cost - fixed, motion) && repriced.is_some_and(|r| close(r, motion));
            failures += usize::from(!agree);
            writeln!(
                table,
                "{name} seed {seed:2}: brute {:.9} {:?} | mission {:.9} re-priced {:?}, {} labels, {:.3} s | {}",
                best.cost - fixed,
                best.order,
                motion,
                repriced,
                found.stats.labels,
                found.stats.elapsed.as_secs_f64(),
                if agree { "agree" } else { "DIFFER" }
            )
            .unwrap();
        }
        eprintln!("{table}");
        assert_eq!(
            failures, 0,
            "the mission search differs from the brute force:\n{table}"
        );
    }
}
