//! Oracle of the mission search's collision budget and of its apex bound, on seeded small
//! office roadmaps (`crates/plan/tests/data/small_office_lit.json`: 16 × 10 m, a desk
//! block, five landmarks; its sensor noise scaled by [`NOISE`] so that covariances, and so
//! risks, depend on the route; radius connection, d = [`DENSITY`]).
//!
//! 1. At ε = 0 with a budget the mission search equals a brute force over visiting orders
//!    and walks (branch and bound on cost, as `crates/plan/tests/oracle.rs` does) whose
//!    covariances and risks are computed here, step by step. **What is shared** with the
//!    search: the roadmap (nodes, edges, their `EdgeDrive`s: step positions and the
//!    landmarks seen at each step), the EKF primitives of `tmpnav_ekf::filter`
//!    (`predict`, `update_stacked`, with maximum-likelihood readings from
//!    `tmpnav_ekf::models::observe`), the wall segments (`Space::wall_segments`) and the
//!    normal tail `tmpnav_prm::risk::normal_tail`. **Not shared**: the search's edge
//!    transfers (`TransferEstimator` factors), its risk code (`RiskModel`: nearest
//!    points, per-step priors from transfer factors, the far-wall term), its dominance
//!    and merging. The brute force's per-step bound is the model's formula
//!    (`crate::risk` module docs) written again: per wall within 1.5 m of margin
//!    `max(Q(margin/σ_n), 1e-15)` (1e-15 beyond z = 8, 1 for an overlapping disc), and one
//!    term `max(exp(−c²/2λ_max), 2.4e-16)` for the farther walls.
//! 2. At the shipped default ε, and at 0.5, the returned mission is within the theorem's
//!    bound of `mission.rs` against the ε = 0 search of the comparison class: missions
//!    whose leg ends keep η/(1+ε) and whose risk with every covariance inflated by 1+ε
//!    keeps the budget (the ε = 0 search with η/(1+ε) and the risk model inflated by
//!    1+ε finds its optimum, the brute force of 1. being the check of that search).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BinaryHeap;
use std::path::Path;
use std::sync::Arc;

use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
use tmpnav_ekf::filter::{predict, update_stacked};
use tmpnav_ekf::models::observe;
use tmpnav_ekf::{Belief, EdgeDrive, Models, TransferEstimator};
use tmpnav_prm::risk::{Segment, normal_tail};
use tmpnav_prm::{
    MissionOptions, MissionQuery, MissionResult, Prepared, Roadmap, Space, Uncertainty, mission,
    scenario,
};
use tmpnav_world::{Connection, Scenario};

/// Samples per m² of free space.
const DENSITY: f64 = 0.2;
/// Connection radius (m).
const RADIUS: f64 = 4.0;
/// The factor on the scenario's sensor standard deviations.
const NOISE: f64 = 2.0;
/// Propagations the brute force may spend on one problem.
const PROPAGATION_BUDGET: u64 = 3_000_000;

fn small_office(seed: u64) -> (Scenario, Roadmap) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../plan/tests/data/small_office_lit.json");
    let mut sc = Scenario::load(&path).unwrap();
    sc.planner.density = DENSITY;
    sc.planner.connection = Connection::Radius(RADIUS);
    sc.planner.instantiations = 2;
    sc.planner.seed = seed;
    sc.planner.risk_inflation = 1.0;
    sc.sensor.sigma_range *= NOISE;
    sc.sensor.sigma_bearing *= NOISE;
    sc.planner.validate().unwrap();
    let map = Roadmap::build(
        &sc,
        &scenario::roadmap_config(&sc),
        scenario::start_position(&sc),
    )
    .unwrap();
    (sc, map)
}

fn prepared(sc: &Scenario, map: &Roadmap, inflation: f64) -> Prepared<TransferEstimator> {
    let risk = scenario::risk_model(sc, map).with_inflation(inflation);
    Prepared::new(TransferEstimator::new(scenario::models(sc)).unwrap(), map)
        .unwrap()
        .with_risk(Arc::new(risk))
}

/// The brute force's own step-by-step EKF and risk bound.
struct Model {
    models: Models,
    walls: Vec<Segment>,
    radius: f64,
}

impl Model {
    fn nearest(s: &Segment, p: &Point2<f64>) -> Point2<f64> {
        let ab = s[1] - s[0];
        let len2 = ab.norm_squared();
        if len2 <= 0.0 {
            return s[0];
        }
        s[0] + ab * ((p - s[0]).dot(&ab) / len2).clamp(0.0, 1.0)
    }

    fn step_risk(&self, p: &Point2<f64>, cov: &Matrix2<f64>) -> f64 {
        let mut far = f64::INFINITY;
        let mut sum = 0.0;
        for s in &self.walls {
            let delta = Self::nearest(s, p) - p;
            let d = delta.norm();
            let margin = d - self.radius;
            if margin > 1.5 {
                far = far.min(margin);
                continue;
            }
            let n = if d > 0.0 {
                delta / d
            } else {
                Vector2::new(1.0, 0.0)
            };
            let var = n.dot(&(cov * n)).max(0.0);
            sum += if var > 0.0 {
                if margin * margin > 64.0 * var {
                    1e-15
                } else {
                    normal_tail(margin / var.sqrt()).max(1e-15)
                }
            } else if margin <= 0.0 {
                1.0
            } else {
                0.0
            };
        }
        if far.is_finite() {
            let lambda = cov.symmetric_eigenvalues().max().max(0.0);
            if lambda > 0.0 {
                let e = far * far / (2.0 * lambda);
                sum += if e > 36.0 {
                    2.4e-16
                } else {
                    (-e).exp().max(2.4e-16)
                };
            }
        }
        sum
    }

    /// Drives `drive` from `belief`: the belief at its end and the edge's risk bound.
    fn drive(&self, belief: &Belief, drive: &EdgeDrive) -> (Belief, f64) {
        let mut b = *belief;
        if let Some(turn) = drive.turn_from(b.mean.z) {
            b = predict(&b, &turn, &self.models.motion);
        }
        let straight = drive.straight_control();
        let mut risk = 0.0;
        for (i, landmarks) in drive.observed.iter().enumerate() {
            b = predict(&b, &straight, &self.models.motion);
            let prior_xy = b.cov.fixed_view::<2, 2>(0, 0).into_owned();
            risk += self.step_risk(&drive.step_position(i), &prior_xy);
            if !landmarks.is_empty() {
                let readings: Vec<_> = landmarks
                    .iter()
                    .map(|l| (*l, observe(&b.mean, l)))
                    .collect();
                b = update_stacked(&b, &readings, &self.models.sensor);
            }
        }
        (b, risk)
    }
}

/// A lower bound of two covariances (as in `crates/plan/tests/oracle.rs`).
fn meet(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    let eig = a.symmetric_eigen();
    if eig.eigenvalues.min() <= 0.0 {
        return Matrix3::zeros();
    }
    let v = eig.eigenvectors;
    let root = v * Matrix3::from_diagonal(&eig.eigenvalues.map(f64::sqrt)) * v.transpose();
    let inv = v * Matrix3::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l.sqrt())) * v.transpose();
    let w = inv * b * inv;
    let w = ((w + w.transpose()) * 0.5).symmetric_eigen();
    let c = w.eigenvectors
        * Matrix3::from_diagonal(&w.eigenvalues.map(|l| l.min(1.0)))
        * w.eigenvectors.transpose();
    let m = root * c * root;
    (m + m.transpose()) * 0.5
}

/// The best mission of the brute force: cost, risk, walks (node sequences).
#[derive(Debug, Clone, Default)]
struct Best {
    cost: f64,
    risk: f64,
    #[allow(dead_code)] // read by the Debug of failure reports
    walks: Vec<Vec<usize>>,
}

struct BruteForce<'a> {
    map: &'a Roadmap,
    model: Model,
    eta: f64,
    budget: f64,
    /// A lower bound of trace(Σ) on arrival over each edge.
    floor: Vec<f64>,
    /// `to_go[r][v]`: a lower bound of a leg from v to region r.
    to_go: Vec<Vec<f64>>,
    target: Vec<Vec<bool>>,
    propagations: u64,
    best: Option<Best>,
    bound: f64,
}

impl<'a> BruteForce<'a> {
    fn new(sc: &Scenario, map: &'a Roadmap, budget: f64) -> Self {
        let model = Model {
            models: scenario::models(sc),
            walls: sc.wall_segments(),
            radius: sc.robot.radius,
        };
        let n = map.nodes.len();
        // Covariance floors per node by sweeps of meets (each sweep keeps them valid).
        let start = scenario::start_belief(sc);
        let mut incoming = vec![Vec::new(); n];
        for (id, e) in map.edges.iter().enumerate() {
            incoming[e.to].push(id);
        }
        let straight = |e: &tmpnav_prm::Edge, cov: &Matrix3<f64>| {
            let d = &e.drive;
            let b = Belief::new(Vector3::new(d.from.x, d.from.y, d.heading), *cov);
            model.drive(&b, d).0.cov
        };
        let mut low = vec![Matrix3::zeros(); n];
        low[map.start] = start.cov;
        for _ in 0..20 {
            for v in 0..n {
                let mut bound: Option<Matrix3<f64>> = (v == map.start).then_some(start.cov);
                for &id in &incoming[v] {
                    let a = straight(&map.edges[id], &low[map.edges[id].from]);
                    bound = Some(bound.map_or(a, |b| meet(&b, &a)));
                }
                if let Some(b) = bound {
                    low[v] = b;
                }
            }
        }
        let floor: Vec<f64> = map
            .edges
            .iter()
            .map(|e| straight(e, &low[e.from]).trace() * (1.0 - 1e-9))
            .collect();
        let mut target = vec![vec![false; n]; map.instances.len()];
        for (r, nodes) in map.instances.iter().enumerate() {
            for &v in nodes {
                target[r][v] = true;
            }
        }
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
            model,
            eta: sc.planner.eta,
            budget,
            floor,
            to_go,
            target,
            propagations: 0,
            best: None,
            bound: f64::INFINITY,
        }
    }

    /// The least cost over visiting orders of `targets` then `last` with every walk,
    /// below `ceiling` (`None`: no mission of cost below it keeps η and the budget).
    fn solve(
        &mut self,
        start: &Belief,
        targets: &[usize],
        last: usize,
        ceiling: f64,
    ) -> Option<Best> {
        let mut orders = Vec::new();
        permutations(&mut targets.to_vec(), 0, &mut orders);
        let plans: Vec<(Vec<usize>, Vec<f64>)> = orders
            .into_iter()
            .map(|mut legs| {
                legs.push(last);
                let mut rest = vec![0.0; legs.len() + 1];
                for i in (0..legs.len()).rev() {
                    let floor = if i == 0 {
                        self.to_go[legs[i]][self.map.start]
                    } else {
                        self.map.instances[legs[i - 1]]
                            .iter()
                            .map(|&v| self.to_go[legs[i]][v])
                            .fold(f64::INFINITY, f64::min)
                    };
                    rest[i] = rest[i + 1] + floor;
                }
                (legs, rest)
            })
            .collect();
        let lower = plans.iter().map(|p| p.1[0]).fold(f64::INFINITY, f64::min);
        let mut bound = lower.max(1e-9) * 1.1;
        loop {
            let capped = bound.min(ceiling);
            self.bound = capped;
            for (legs, rest) in &plans {
                let mut walks = vec![vec![self.map.start]];
                self.walk(legs, rest, 0, self.map.start, start, 0.0, 0.0, &mut walks);
            }
            if self.best.is_some() || capped >= ceiling {
                return self.best.clone();
            }
            bound *= 1.1;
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
        risk: f64,
        walks: &mut Vec<Vec<usize>>,
    ) {
        let map = self.map;
        let to = legs[leg];
        for &id in &map.outgoing[node] {
            let e = &map.edges[id];
            self.propagations += 1;
            assert!(
                self.propagations <= PROPAGATION_BUDGET,
                "brute force over budget"
            );
            let (b, r) = self.model.drive(belief, &e.drive);
            let risk = risk + r;
            if risk > self.budget {
                continue;
            }
            let t = b.trace();
            assert!(
                t >= self.floor[id] * (1.0 - 1e-9),
                "edge {id}: trace below its floor"
            );
            let arrived = g + t;
            walks.last_mut().unwrap().push(e.to);
            if self.target[to][e.to] && t <= self.eta {
                let total = arrived + t;
                if leg + 1 == legs.len() {
                    if total < self.bound {
                        self.bound = total;
                        self.best = Some(Best {
                            cost: total,
                            risk,
                            walks: walks.clone(),
                        });
                    }
                } else if total + rest[leg + 1] < self.bound {
                    walks.push(vec![e.to]);
                    self.walk(legs, rest, leg + 1, e.to, &b, total, risk, walks);
                    walks.pop();
                }
            }
            if arrived + self.to_go[to][e.to] + rest[leg + 1] < self.bound {
                self.walk(legs, rest, leg, e.to, &b, arrived, risk, walks);
            }
            walks.last_mut().unwrap().pop();
        }
    }

    /// Cost and risk of a mission given as walks, with the brute force's own model.
    fn evaluate(&self, start: &Belief, walks: &[Vec<usize>]) -> Option<(f64, f64)> {
        let (mut b, mut cost, mut risk) = (*start, 0.0, 0.0);
        for walk in walks {
            let mut t = None;
            for pair in walk.windows(2) {
                let id = self.map.edge_between(pair[0], pair[1])?;
                let (next, r) = self.model.drive(&b, &self.map.edges[id].drive);
                b = next;
                risk += r;
                cost += b.trace();
                t = Some(b.trace());
            }
            cost += t?;
        }
        Some((cost, risk))
    }
}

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

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()) + 1e-15
}

fn query(sc: &Scenario, map: &Roadmap, targets: &[&str], budget: f64) -> MissionQuery {
    MissionQuery {
        start: map.start,
        belief: scenario::start_belief(sc),
        eta: sc.planner.eta,
        targets: targets
            .iter()
            .map(|t| map.region_index(t).unwrap())
            .collect(),
        last: map.region_index("l").unwrap(),
        collision_budget: budget,
    }
}

/// Seeds of the small roadmaps.
const SEEDS: [u64; 4] = [1, 2, 3, 4];

/// The mission c2, c3, then l at ε = 0 without a budget: the reference both tests scale
/// their budgets from.
fn unbudgeted_optimum(
    sc: &Scenario,
    map: &Roadmap,
    prepared: &Prepared<TransferEstimator>,
) -> MissionResult {
    mission(
        map,
        prepared,
        &Uncertainty,
        &query(sc, map, &["c2", "c3"], f64::INFINITY),
        &MissionOptions {
            epsilon: 0.0,
            ..MissionOptions::default()
        },
    )
    .unwrap()
}

/// ε = 0 with a budget equals the brute force (see the module docs), for budgets of 1
/// (just above), 1/2 and 1/4 of the unbudgeted optimum's risk; the search's mission re-priced by the
/// brute force's model costs what it says and keeps the budget.
#[test]
fn budgeted_mission_at_epsilon_zero_equals_brute_force() {
    let mut table = String::new();
    let mut failures = 0;
    let mut binding = 0;
    for seed in SEEDS {
        let (sc, map) = small_office(seed);
        let prepared = prepared(&sc, &map, 1.0);
        let start = scenario::start_belief(&sc);
        let free = unbudgeted_optimum(&sc, &map, &prepared);
        let free_cost = free.cost.expect("a mission without a budget");
        let free_risk = BruteForce::new(&sc, &map, f64::INFINITY)
            .evaluate(
                &start,
                &free.legs.iter().map(|l| l.path.clone()).collect::<Vec<_>>(),
            )
            .unwrap()
            .1;
        // Just above the unbudgeted mission's risk (a budget equal to it would put that
        // mission on the boundary, where the two risk codes' rounding decides), and below.
        for share in [1.0 + 1e-9, 0.5, 0.25] {
            let budget = free_risk * share;
            let q = query(&sc, &map, &["c2", "c3"], budget);
            let found = mission(
                &map,
                &prepared,
                &Uncertainty,
                &q,
                &MissionOptions {
                    epsilon: 0.0,
                    ..MissionOptions::default()
                },
            )
            .unwrap();
            assert!(!found.stats.cap_reached, "seed {seed}: label cap");
            eprintln!(
                "seed {seed} share {share}: mission {:?}, {} labels, {:.3} s",
                found.cost,
                found.stats.labels,
                found.stats.elapsed.as_secs_f64()
            );
            let mut brute = BruteForce::new(&sc, &map, budget);
            let ceiling = 3.0 * free_cost;
            let best = brute.solve(&start, &q.targets, q.last, ceiling);
            let walks: Vec<Vec<usize>> = found.legs.iter().map(|l| l.path.clone()).collect();
            let repriced = found.cost.and_then(|_| brute.evaluate(&start, &walks));
            let agree = match (&best, found.cost) {
                (Some(b), Some(c)) => {
                    close(b.cost, c)
                        && repriced.is_some_and(|(rc, rr)| {
                            close(rc, c) && rr <= budget * (1.0 + 1e-9) && close(rr, found.risk)
                        })
                }
                (None, None) => true,
                (None, Some(c)) => c >= ceiling,
                (Some(_), None) => false,
            };
            if best
                .as_ref()
                .is_some_and(|b| b.cost > free_cost * (1.0 + 1e-9))
            {
                binding += 1;
            }
            failures += usize::from(!agree);
            table += &format!(
                "seed {seed} budget {budget:.3e} ({share} of {free_risk:.3e}): brute {:?} | mission {:?} risk {:.3e} re-priced {repriced:?}, {} labels, {} propagations | {}\n",
                best.as_ref().map(|b| (b.cost, b.risk)),
                found.cost,
                found.risk,
                found.stats.labels,
                brute.propagations,
                if agree { "agree" } else { "DIFFER" }
            );
        }
    }
    eprintln!("{table}");
    assert_eq!(failures, 0, "{table}");
    // The oracle must see budgets that change the answer.
    assert!(binding >= 2, "only {binding} budgets bind:\n{table}");
}

/// At the shipped default ε and at 0.5 the returned mission keeps η and the budget and
/// costs at most (1 + ε) times the ε = 0 optimum of the comparison class (η/(1+ε), risk
/// priced with covariances inflated by 1+ε within the budget), with and without a budget.
#[test]
fn epsilon_mission_is_within_one_factor_of_the_inflated_optimum() {
    let mut table = String::new();
    let mut failures = 0;
    for seed in SEEDS {
        let (sc, map) = small_office(seed);
        let plain = prepared(&sc, &map, 1.0);
        let start = scenario::start_belief(&sc);
        let free = unbudgeted_optimum(&sc, &map, &plain);
        let free_risk = free.risk_or_priced(&map, &plain, &start);
        for epsilon in [MissionOptions::default().epsilon, 0.5] {
            let s = 1.0 + epsilon;
            let inflated = prepared(&sc, &map, s);
            for budget in [f64::INFINITY, free_risk, 0.5 * free_risk] {
                let q = query(&sc, &map, &["c2", "c3"], budget);
                let reference = mission(
                    &map,
                    &inflated,
                    &Uncertainty,
                    &MissionQuery {
                        eta: q.eta / s,
                        ..q.clone()
                    },
                    &MissionOptions {
                        epsilon: 0.0,
                        ..MissionOptions::default()
                    },
                )
                .unwrap();
                // Same-edge merging (the default) and merging across arrival edges.
                for across in [false, true] {
                    let found = mission(
                        &map,
                        &plain,
                        &Uncertainty,
                        &q,
                        &MissionOptions {
                            epsilon,
                            merge_across_arrivals: across,
                            ..MissionOptions::default()
                        },
                    )
                    .unwrap();
                    assert!(!found.stats.cap_reached && !reference.stats.cap_reached);
                    let ok = match (found.cost, reference.cost) {
                        (Some(c), Some(r)) => {
                            c <= s * r * (1.0 + 1e-9)
                                && found.risk <= budget
                                && found.legs.iter().all(|l| l.goal_trace <= q.eta)
                        }
                        (Some(_), None) => true,
                        (None, r) => r.is_none(),
                    };
                    failures += usize::from(!ok);
                    table += &format!(
                        "seed {seed} eps {epsilon} across {across} budget {budget:.3e}: found {:?} (risk {:.3e}, {} labels, {} merged) vs eps-0 inflated {:?} ({} labels); ratio {:?} | {}\n",
                        found.cost,
                        found.risk,
                        found.stats.labels,
                        found.merged,
                        reference.cost,
                        reference.stats.labels,
                        found.cost.zip(reference.cost).map(|(c, r)| c / r),
                        if ok { "ok" } else { "FAIL" }
                    );
                }
            }
        }
    }
    eprintln!("{table}");
    assert_eq!(failures, 0, "{table}");
}

trait PricedRisk {
    fn risk_or_priced(
        &self,
        map: &Roadmap,
        prepared: &Prepared<TransferEstimator>,
        start: &Belief,
    ) -> f64;
}

impl PricedRisk for tmpnav_prm::MissionResult {
    /// The mission's risk by the search's own model (a search without a budget does not
    /// price it).
    fn risk_or_priced(
        &self,
        map: &Roadmap,
        prepared: &Prepared<TransferEstimator>,
        start: &Belief,
    ) -> f64 {
        let mut b = *start;
        let mut risk = 0.0;
        for leg in &self.legs {
            for pair in leg.path.windows(2) {
                let id = map.edge_between(pair[0], pair[1]).unwrap();
                risk += prepared.risk(map, &b, id);
                b = prepared.propagate(map, &b, id);
            }
        }
        risk
    }
}
