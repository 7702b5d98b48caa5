//! Actions planned stepwise (ABI 1.2 steps): a hand-written "lantern" attachment answers
//! every trip one graph edge at a time. Walking tires the robot (each edge costs its length
//! times `1 + 0.25·fatigue`, and adds one unit of fatigue, up to a cap), and lanterns at
//! some nodes reset the fatigue, so the cheapest walk of a trip depends on the fatigue the
//! robot carries in, and may detour by a lantern: the same structure as a belief (a
//! covariance that grows with every edge and shrinks at landmarks). The search must find
//! the optimum over visiting orders × walks, which a Dijkstra over (collected cubicles,
//! node, fatigue) written here, sharing no code with the search, computes.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Office, Rng, domain_path};
use std::collections::{BinaryHeap, HashMap};
use std::sync::Arc;
use tmpnav_task::attachment::{
    Answer, Attachment, AttachmentError, AttachmentState, Call, DominanceBounds, FamilySteps,
    Request, Step, StepFamily,
};
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::search::{Options, Outcome, Plan, SearchKind};
use tmpnav_task::task::Task;

/// Fatigue never exceeds this.
const MAX_FATIGUE: u32 = 6;
/// Extra cost per unit of fatigue, per metre.
const PER_FATIGUE: f64 = 0.25;
/// Edges join nodes closer than this (m).
const REACH: f64 = 11.0;

/// The graph the lantern attachment walks: the office's regions (node `i` is region `i`)
/// and extra nodes, some with lanterns.
struct Graph {
    lantern: Vec<bool>,
    /// `out[v]`: (head, length), in a fixed order.
    out: Vec<Vec<(usize, f64)>>,
}

impl Graph {
    fn new(office: &Office, seed: u64) -> Graph {
        let mut rng = Rng::new(seed ^ 0x5eed);
        let mut points = office.coords.clone();
        let regions = points.len();
        for _ in 0..10 {
            points.push((rng.unit() * 36.0, rng.unit() * 25.0));
        }
        let lantern = (0..points.len())
            .map(|v| v >= regions && v % 3 == 0)
            .collect();
        let dist = |a: usize, b: usize| {
            let ((x1, y1), (x2, y2)) = (points[a], points[b]);
            (((x1 - x2).powi(2) + (y1 - y2).powi(2)).sqrt() * 1000.0).round() / 1000.0
        };
        let n = points.len();
        let mut out = vec![Vec::new(); n];
        for a in 0..n {
            // Each node's 3 nearest, and every node within reach: connected in practice,
            // and checked below.
            let mut by_distance: Vec<usize> = (0..n).filter(|&b| b != a).collect();
            by_distance.sort_by(|&x, &y| dist(a, x).total_cmp(&dist(a, y)));
            for (i, &b) in by_distance.iter().enumerate() {
                if i < 3 || dist(a, b) < REACH {
                    for (u, v) in [(a, b), (b, a)] {
                        if !out[u].iter().any(|&(w, _)| w == v) {
                            out[u].push((v, dist(u, v)));
                        }
                    }
                }
            }
        }
        for list in &mut out {
            list.sort_by_key(|&(v, _)| v);
        }
        Graph { lantern, out }
    }

    /// The cost of an edge of `length` at `fatigue`, and the fatigue on arrival at `to`.
    fn drive(&self, length: f64, fatigue: u32, to: usize) -> (f64, u32) {
        let cost = length * (1.0 + PER_FATIGUE * fatigue as f64);
        let after = if self.lantern[to] {
            0
        } else {
            (fatigue + 1).min(MAX_FATIGUE)
        };
        (cost, after)
    }
}

/// A state: the node and the fatigue (8 bytes) when between actions; in progress, also the
/// cost so far (16 bytes).
fn encode(node: usize, fatigue: u32, so_far: Option<f64>) -> AttachmentState {
    let mut bytes = (node as u32).to_le_bytes().to_vec();
    bytes.extend_from_slice(&fatigue.to_le_bytes());
    if let Some(c) = so_far {
        bytes.extend_from_slice(&c.to_le_bytes());
    }
    Arc::from(bytes)
}

fn decode(state: &[u8]) -> (usize, u32, Option<f64>) {
    let word = |i: usize| u32::from_le_bytes(state[4 * i..4 * i + 4].try_into().unwrap());
    let so_far = (state.len() == 16).then(|| f64::from_le_bytes(state[8..16].try_into().unwrap()));
    (word(0) as usize, word(1), so_far)
}

struct Lantern {
    office: Office,
    graph: Graph,
    indirect: Vec<String>,
    dominance: bool,
    /// Whether `evaluate` was asked.
    evaluated: std::sync::atomic::AtomicBool,
    /// Whether `dominance_bounds` answers (the fatigue, lo = hi).
    bounds: bool,
    /// The state and target of every `evaluate_steps` call, in order: the expansions of
    /// a serial search.
    log: std::sync::Mutex<Vec<(Vec<u8>, String)>>,
    /// The least edge length, for the remaining bound (one more edge at least, unless at
    /// the target).
    shortest: f64,
    /// Whether `evaluate_step_family` answers shared families (ABI 1.4), written here from
    /// the graph, not from `evaluate_steps`; else the trait's default (per call).
    family: bool,
    /// A fault the shared family answers carry (0: none; see [`Lantern::break_family`]).
    family_fault: u8,
}

impl Lantern {
    fn new(seed: u64, k: usize) -> Lantern {
        let office = Office::random(seed, k);
        let graph = Graph::new(&office, seed);
        let shortest = graph
            .out
            .iter()
            .flatten()
            .map(|&(_, l)| l)
            .fold(f64::INFINITY, f64::min);
        Lantern {
            office,
            graph,
            indirect: vec!["external".to_owned(), "bound".to_owned()],
            dominance: true,
            evaluated: std::sync::atomic::AtomicBool::new(false),
            bounds: false,
            log: std::sync::Mutex::new(Vec::new()),
            shortest,
            family: false,
            family_fault: 0,
        }
    }

    /// Spoil a shared family answer by `fault`: 1 one finished count too few, 2 a NaN
    /// remaining bound for the last call, 3 an infinite value on a walk, 4 a walk marked
    /// finished.
    fn break_family(family: &mut StepFamily, fault: u8) {
        match fault {
            1 => {
                family.finished_counts.pop();
            }
            2 => {
                if let Some(last) = family.bounds.last_mut() {
                    *last = f64::NAN;
                }
            }
            3 => family.walks[0].values[0] = f64::INFINITY,
            4 => family.walks[0].finished = true,
            _ => {}
        }
    }

    fn region(&self, name: &str) -> usize {
        self.office.names.iter().position(|n| n == name).unwrap()
    }
}

impl Attachment for Lantern {
    fn name(&self) -> &str {
        "lantern"
    }
    fn indirect_fluents(&self) -> &[String] {
        &self.indirect
    }
    fn trigger_fluent(&self) -> &str {
        "triggered"
    }
    fn initial_state(&self) -> Result<AttachmentState, AttachmentError> {
        Ok(encode(0, 0, None))
    }
    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, AttachmentError> {
        // Only where the planner may not take steps (the values enter the state): no
        // single answer is offered, so such a plan is infeasible.
        self.evaluated
            .store(true, std::sync::atomic::Ordering::Relaxed);
        Ok(Answer {
            feasible: false,
            values: vec![0.0, 0.0],
            state: Arc::from(call.state),
        })
    }
    fn evaluate_steps(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Option<Vec<Step>>, AttachmentError> {
        assert_eq!(request.cost_weights, [1.0, 0.0]);
        self.log
            .lock()
            .unwrap()
            .push((call.state.to_vec(), call.trigger_args[1].to_owned()));
        let to = self.region(call.trigger_args[1]);
        let (node, fatigue, so_far) = decode(call.state);
        let cost = so_far.unwrap_or(0.0);
        let mut steps = Vec::new();
        if so_far.is_some() && node == to {
            steps.push(Step {
                feasible: true,
                values: vec![cost, fatigue as f64],
                state: encode(node, fatigue, None),
                motion_plan: None,
                remaining_bound: 0.0,
                finished: true,
            });
        }
        for &(v, length) in &self.graph.out[node] {
            let (c, after) = self.graph.drive(length, fatigue, v);
            steps.push(Step {
                feasible: true,
                values: vec![cost + c, 0.0],
                state: encode(v, after, Some(cost + c)),
                motion_plan: None,
                remaining_bound: if v == to { 0.0 } else { self.shortest },
                finished: false,
            });
        }
        Ok(Some(steps))
    }
    fn evaluate_step_family(
        &self,
        calls: &[Call<'_>],
        requests: &[Request],
    ) -> Result<FamilySteps, AttachmentError> {
        if !self.family {
            // The trait's default: each call's `evaluate_steps`.
            return calls
                .iter()
                .zip(requests)
                .map(|(call, request)| self.evaluate_steps(call, request))
                .collect::<Result<Vec<_>, _>>()
                .map(FamilySteps::PerCall);
        }
        let state = calls[0].state;
        let mut log = self.log.lock().unwrap();
        for (call, request) in calls.iter().zip(requests) {
            assert_eq!(request.cost_weights, [1.0, 0.0]);
            assert_eq!(call.state, state, "a family shares one state");
            log.push((call.state.to_vec(), call.trigger_args[1].to_owned()));
        }
        drop(log);
        let (node, fatigue, so_far) = decode(state);
        let cost = so_far.unwrap_or(0.0);
        let targets: Vec<usize> = calls
            .iter()
            .map(|c| self.region(c.trigger_args[1]))
            .collect();
        let walks: Vec<Step> = self.graph.out[node]
            .iter()
            .map(|&(v, length)| {
                let (c, after) = self.graph.drive(length, fatigue, v);
                Step {
                    feasible: true,
                    values: vec![cost + c, 0.0],
                    state: encode(v, after, Some(cost + c)),
                    motion_plan: None,
                    remaining_bound: f64::NAN, // not read: `bounds` has one per call
                    finished: false,
                }
            })
            .collect();
        let mut family = StepFamily::default();
        for &to in &targets {
            for &(v, _) in &self.graph.out[node] {
                family
                    .bounds
                    .push(if v == to { 0.0 } else { self.shortest });
            }
            let ends = so_far.is_some() && node == to;
            family.finished_counts.push(usize::from(ends));
            if ends {
                family.finished.push(Step {
                    feasible: true,
                    values: vec![cost, fatigue as f64],
                    state: encode(node, fatigue, None),
                    motion_plan: None,
                    remaining_bound: 0.0,
                    finished: true,
                });
            }
        }
        family.walks = walks;
        Lantern::break_family(&mut family, self.family_fault);
        Ok(FamilySteps::Shared(family))
    }
    fn lower_bound(
        &self,
        _action: &str,
        _args: &[&str],
        _trigger_args: &[&str],
    ) -> Result<Option<Vec<f64>>, AttachmentError> {
        // Every trip drives at least one edge.
        Ok(Some(vec![self.shortest, 0.0]))
    }
    fn state_key(&self, state: &[u8]) -> Result<Vec<u8>, AttachmentError> {
        // The cost so far is the planner's g, not part of what the future depends on.
        Ok(state[..8]
            .iter()
            .copied()
            .chain([state.len() as u8])
            .collect())
    }
    fn dominance_key(&self, state: &[u8]) -> Result<Vec<u8>, AttachmentError> {
        Ok(state[..4]
            .iter()
            .copied()
            .chain([state.len() as u8])
            .collect())
    }
    fn dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, AttachmentError> {
        // Less fatigue at the same node makes every continuation no dearer.
        let ((na, fa, _), (nb, fb, _)) = (decode(a), decode(b));
        Ok(self.dominance.then_some(na == nb && fa <= fb))
    }
    fn dominance_bounds(&self, state: &[u8]) -> Result<Option<DominanceBounds>, AttachmentError> {
        // At one node (the dominance key), `dominates(a, b)` is `fa <= fb`: exactly
        // `lo_a <= hi_b` with lo = hi = the fatigue, and no wherever that fails.
        let (_, fatigue, _) = decode(state);
        Ok((self.bounds && self.dominance).then(|| DominanceBounds {
            lo: vec![f64::from(fatigue)],
            hi: vec![f64::from(fatigue)],
        }))
    }
}

/// The optimum by Dijkstra over (collected cubicles, node, fatigue, moved since the last
/// stop): a trip drives at least one edge and ends at its region's node; each requested
/// cubicle costs 4 to collect; the plan ends at the lift.
fn brute_force(att: &Lantern) -> f64 {
    #[derive(PartialEq)]
    struct Entry(f64, (u32, usize, u32, bool));
    impl Eq for Entry {}
    impl PartialOrd for Entry {
        fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(other))
        }
    }
    impl Ord for Entry {
        fn cmp(&self, other: &Self) -> std::cmp::Ordering {
            other.0.total_cmp(&self.0)
        }
    }
    let requested = &att.office.requested;
    let all = (1u32 << requested.len()) - 1;
    let lift = att.office.lift();
    let mut best: HashMap<(u32, usize, u32, bool), f64> = HashMap::new();
    let mut heap = BinaryHeap::new();
    heap.push(Entry(0.0, (0, 0, 0, false)));
    while let Some(Entry(cost, key)) = heap.pop() {
        if best.contains_key(&key) {
            continue;
        }
        best.insert(key, cost);
        let (mask, node, fatigue, moved) = key;
        if moved && mask == all && node == lift {
            return cost;
        }
        if moved {
            for (i, &c) in requested.iter().enumerate() {
                if c == node && mask & (1 << i) == 0 {
                    heap.push(Entry(cost + 4.0, (mask | (1 << i), node, fatigue, false)));
                }
            }
        }
        for &(v, length) in &att.graph.out[node] {
            let (c, after) = att.graph.drive(length, fatigue, v);
            heap.push(Entry(cost + c, (mask, v, after, true)));
        }
    }
    f64::INFINITY
}

fn solve(att: &Lantern, search: SearchKind) -> (Task, Plan, bool) {
    solve_with(att, search, false)
}

fn solve_with(att: &Lantern, search: SearchKind, anytime: bool) -> (Task, Plan, bool) {
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let (domain, problem) = common::parse_checked(&domain_text, &att.office.problem(false));
    let options = Options {
        search,
        heuristic: HeuristicKind::LmCut,
        threads: 1,
        anytime,
        ..Options::default()
    };
    let (task, result) = tmpnav_task::solve(&domain, &problem, Some(att), &options).unwrap();
    assert!(
        result.stats.step_calls > 0,
        "the actions were planned stepwise"
    );
    assert!(!att.evaluated.load(std::sync::atomic::Ordering::Relaxed));
    match result.outcome {
        Outcome::Solved { plan, optimal } => (task, plan, optimal),
        other => panic!("not solved: {other:?}"),
    }
}

#[test]
fn a_star_over_steps_equals_the_dijkstra_over_walks() {
    let mut detoured = 0;
    for seed in 0..8u64 {
        let k = 2 + (seed as usize % 2);
        let mut att = Lantern::new(seed, k);
        let expected = brute_force(&att);
        assert!(expected.is_finite(), "seed {seed}: the graph is connected");
        for dominance in [true, false] {
            att.dominance = dominance;
            let (task, plan, optimal) = solve(&att, SearchKind::AStar);
            assert!(optimal);
            assert!(
                (plan.metric - expected).abs() < 1e-6,
                "seed {seed} k {k} dominance {dominance}: {} vs the Dijkstra's {expected}",
                plan.metric
            );
            detoured += check_walks(&att, &task, &plan);
        }
    }
    // The test is about walks: some optimal trips must leave the direct edge.
    assert!(detoured > 0, "no optimal trip took more than one edge");
}

/// Each navigation step records its walk; asked again, every step of it is answered the
/// same way, the last finishes with the step's values, and the walk's edges add up to its
/// cost. Returns how many trips drove more than one edge.
fn check_walks(att: &Lantern, task: &Task, plan: &Plan) -> usize {
    let mut longer = 0;
    for step in &plan.steps {
        let op = &task.operators[step.op];
        let Some(values) = &step.indirect_values else {
            assert!(step.steps.is_empty());
            continue;
        };
        assert!(!step.steps.is_empty(), "{}: a walk", op.display_name());
        assert_eq!(
            step.attachment_state.as_deref(),
            Some(&*step.steps[0].state),
            "the walk starts from the step's state"
        );
        let (args, trigger_args) = task.call_arguments(op);
        let request = Request::everything(vec![1.0, 0.0]);
        for (i, taken) in step.steps.iter().enumerate() {
            let call = Call {
                action: &op.name,
                args: &args,
                trigger_args: &trigger_args,
                state: &taken.state,
                is_heuristic: false,
            };
            let steps = att.evaluate_steps(&call, &request).unwrap().unwrap();
            let last = i + 1 == step.steps.len();
            // Positions count among the steps of their kind.
            let answer = steps
                .iter()
                .filter(|s| s.finished == last)
                .nth(taken.index)
                .unwrap();
            assert_eq!(answer.finished, last);
            if last {
                assert_eq!(&answer.values, values);
            } else {
                assert_eq!(answer.state, step.steps[i + 1].state);
            }
        }
        if step.steps.len() > 2 {
            longer += 1;
        }
    }
    longer
}

#[test]
fn weighted_a_star_over_steps_stays_within_its_weight() {
    for seed in 0..4u64 {
        let att = Lantern::new(seed, 2);
        let expected = brute_force(&att);
        let (_, plan, _) = solve(&att, SearchKind::WeightedAStar);
        assert!(
            plan.metric <= 2.0 * expected + 1e-6 && plan.metric >= expected - 1e-6,
            "seed {seed}: {} against the optimum {expected}",
            plan.metric
        );
    }
}

/// The greedy and anytime searches, which reach a node again more cheaply after a walk
/// through it has ended: every plan's recorded walks still replay step by step and add up
/// to its values (the walk is kept when the action ends, not re-read from nodes that a
/// cheaper path rewrote since); anytime A*-like searches still end at the optimum.
#[test]
fn greedy_and_anytime_searches_over_steps_record_the_walks_they_took() {
    for seed in 0..11u64 {
        let att = Lantern::new(seed, 2 + (seed as usize % 2));
        let expected = brute_force(&att);
        for (search, anytime) in [
            (SearchKind::Greedy, false),
            (SearchKind::Greedy, true),
            (SearchKind::LazyGreedy, false),
            (SearchKind::LazyGreedy, true),
            (SearchKind::WeightedAStar, true),
        ] {
            let (task, plan, optimal) = solve_with(&att, search, anytime);
            check_walks(&att, &task, &plan);
            assert!(
                plan.metric >= expected - 1e-6,
                "seed {seed}: below the optimum"
            );
            if anytime {
                assert!(
                    optimal,
                    "seed {seed} {search:?}: an anytime search ends proven"
                );
                assert!(
                    (plan.metric - expected).abs() < 1e-6,
                    "seed {seed} {search:?} anytime: {} vs {expected}",
                    plan.metric
                );
            }
        }
    }
}

/// An operator whose values enter the state (here a kept fluent `spent` that the goal
/// reads, increased by `external`) is never planned stepwise, even by an attachment that
/// offers steps: a walk's values would then decide its end state, which in-progress nodes
/// do not know. The planner asks for the action's outcomes instead.
#[test]
fn values_that_enter_the_state_are_not_planned_stepwise() {
    let att = Lantern::new(0, 2);
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl"))
        .unwrap()
        .replace("(:functions (act-cost)", "(:functions (spent) (act-cost)")
        .replace(
            "(at end (increase (act-cost) (external)))",
            "(at end (increase (act-cost) (external))) (at end (increase (spent) (external)))",
        );
    assert!(
        domain_text.contains("(spent) (external)"),
        "the domain changed"
    );
    let problem = att
        .office
        .problem(false)
        .replace("(= (act-cost) 0)", "(= (act-cost) 0) (= (spent) 0)")
        .replace(
            "(:goal (and (reached l)",
            "(:goal (and (reached l) (<= (spent) 1000000)",
        );
    let (domain, problem) = common::parse_checked(&domain_text, &problem);
    let options = Options {
        threads: 1,
        ..Options::default()
    };
    let (_, result) = tmpnav_task::solve(&domain, &problem, Some(&att), &options).unwrap();
    assert_eq!(result.stats.step_calls, 0);
    assert!(att.evaluated.load(std::sync::atomic::Ordering::Relaxed));
}

/// The host-side prefilter changes nothing but the number of `dominates` calls: with the
/// attachment's bounds used and ignored (`Options::dominance_bounds`), and with an
/// attachment that has none, every search asks the same steps of the same states in the
/// same order (the same expansions), generates, prunes and supersedes as many nodes, and
/// returns the same plan; with the bounds it rules pairs out and asks fewer.
#[test]
fn dominance_bounds_change_no_expansion_only_the_dominates_calls() {
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let (mut ruled_out, mut saved) = (0, 0);
    for seed in 0..6u64 {
        let mut att = Lantern::new(seed, 2 + (seed as usize % 2));
        let (domain, problem) = common::parse_checked(&domain_text, &att.office.problem(false));
        for search in [
            SearchKind::AStar,
            SearchKind::WeightedAStar,
            SearchKind::Greedy,
        ] {
            let mut run = |has_bounds: bool, use_bounds: bool| {
                att.bounds = has_bounds;
                att.log.lock().unwrap().clear();
                let options = Options {
                    search,
                    heuristic: HeuristicKind::LmCut,
                    threads: 1,
                    dominance_bounds: use_bounds,
                    ..Options::default()
                };
                let (_, result) =
                    tmpnav_task::solve(&domain, &problem, Some(&att), &options).unwrap();
                let Outcome::Solved { plan, .. } = result.outcome else {
                    panic!("seed {seed} {search:?}: not solved");
                };
                let log = std::mem::take(&mut *att.log.lock().unwrap());
                (plan, result.stats, log)
            };
            let (plan, with, log) = run(true, true);
            for (plan_b, without, log_b) in [run(true, false), run(false, true)] {
                let what = format!("seed {seed} {search:?}");
                let first = log.iter().zip(&log_b).position(|(a, b)| a != b);
                assert!(
                    log == log_b,
                    "{what}: the expansions differ ({} and {} steps asked, first at {first:?})",
                    log.len(),
                    log_b.len()
                );
                assert_eq!(
                    (with.expanded, with.generated, with.pruned_dominated),
                    (
                        without.expanded,
                        without.generated,
                        without.pruned_dominated
                    ),
                    "{what}"
                );
                assert_eq!(
                    (with.superseded, with.in_progress_nodes),
                    (without.superseded, without.in_progress_nodes),
                    "{what}"
                );
                // A family answer offers each member what its own call would have.
                assert_eq!(with.steps_per_answer, without.steps_per_answer, "{what}");
                assert_eq!(
                    with.steps_per_answer.iter().sum::<u64>(),
                    with.step_calls,
                    "{what}: one histogram entry per stepwise answer"
                );
                assert_eq!(plan.metric.to_bits(), plan_b.metric.to_bits(), "{what}");
                let ops = |p: &Plan| p.steps.iter().map(|s| s.op).collect::<Vec<_>>();
                assert_eq!(ops(&plan), ops(&plan_b), "{what}");
                assert_eq!(without.ruled_out_by_bounds, 0, "{what}");
                // A pair ruled out is one `dominates` call fewer, unless the pair would
                // not have been asked anyway (a stored node reopened below the new g).
                assert!(
                    with.dominates_calls + with.ruled_out_by_bounds >= without.dominates_calls
                        && with.dominates_calls <= without.dominates_calls,
                    "{what}: {} calls and {} ruled out against {} calls",
                    with.dominates_calls,
                    with.ruled_out_by_bounds,
                    without.dominates_calls
                );
                saved += without.dominates_calls - with.dominates_calls;
            }
            ruled_out += with.ruled_out_by_bounds;
        }
    }
    assert!(
        ruled_out > 1000 && saved > 1000,
        "{ruled_out} ruled out, {saved} calls saved"
    );
}

/// The office problem with every trigger `(triggered a b)` initialised to 0: then the
/// walks of one start towards every target share one family (an undefined trigger makes
/// each operator a family of its own, `stepwise.rs`' `shared_mid`).
fn with_triggers(office: &Office) -> String {
    let mut inits = String::new();
    for a in &office.names {
        for b in &office.names {
            inits.push_str(&format!("    (= (triggered {a} {b}) 0)\n"));
        }
    }
    office
        .problem(false)
        .replacen("(:init ", &format!("(:init\n{inits}    "), 1)
}

#[test]
fn family_answers_change_no_expansion_only_the_calls() {
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    let mut shared_calls = 0;
    for seed in 0..6u64 {
        let mut att = Lantern::new(seed, 2 + (seed as usize % 2));
        let (domain, problem) = common::parse_checked(&domain_text, &with_triggers(&att.office));
        for search in [
            SearchKind::AStar,
            SearchKind::WeightedAStar,
            SearchKind::Greedy,
        ] {
            // (shared answers offered, family calls asked)
            let mut run = |family: bool, family_steps: bool| {
                att.family = family;
                att.log.lock().unwrap().clear();
                let options = Options {
                    search,
                    heuristic: HeuristicKind::LmCut,
                    threads: 1,
                    family_steps,
                    ..Options::default()
                };
                let (_, result) =
                    tmpnav_task::solve(&domain, &problem, Some(&att), &options).unwrap();
                let Outcome::Solved { plan, .. } = result.outcome else {
                    panic!("seed {seed} {search:?}: not solved");
                };
                let log = std::mem::take(&mut *att.log.lock().unwrap());
                (plan, result.stats, log)
            };
            let (plan, with, log) = run(true, true);
            assert!(
                with.family_calls > 0,
                "seed {seed} {search:?}: families asked"
            );
            assert!(
                with.family_answers > with.family_calls,
                "seed {seed} {search:?}: {} answers in {} families, of one target each",
                with.family_answers,
                with.family_calls
            );
            shared_calls += with.family_calls;
            for (plan_b, without, log_b) in [run(true, false), run(false, true)] {
                let what = format!("seed {seed} {search:?}");
                assert_eq!(without.family_calls, 0, "{what}");
                let first = log.iter().zip(&log_b).position(|(a, b)| a != b);
                assert!(
                    log == log_b,
                    "{what}: the steps asked differ ({} and {}, first at {first:?})",
                    log.len(),
                    log_b.len()
                );
                assert_eq!(
                    (with.expanded, with.generated, with.pruned_dominated),
                    (
                        without.expanded,
                        without.generated,
                        without.pruned_dominated
                    ),
                    "{what}"
                );
                assert_eq!(
                    (with.superseded, with.in_progress_nodes, with.step_calls),
                    (
                        without.superseded,
                        without.in_progress_nodes,
                        without.step_calls
                    ),
                    "{what}"
                );
                // A family answer offers each member what its own call would have.
                assert_eq!(with.steps_per_answer, without.steps_per_answer, "{what}");
                assert_eq!(
                    with.steps_per_answer.iter().sum::<u64>(),
                    with.step_calls,
                    "{what}: one histogram entry per stepwise answer"
                );
                assert_eq!(plan.metric.to_bits(), plan_b.metric.to_bits(), "{what}");
                let ops = |p: &Plan| p.steps.iter().map(|s| s.op).collect::<Vec<_>>();
                assert_eq!(ops(&plan), ops(&plan_b), "{what}");
                let walks = |p: &Plan| {
                    p.steps
                        .iter()
                        .map(|s| s.steps.iter().map(|t| t.index).collect::<Vec<_>>())
                        .collect::<Vec<_>>()
                };
                assert_eq!(walks(&plan), walks(&plan_b), "{what}");
            }
        }
    }
    assert!(shared_calls > 100, "{shared_calls} shared family answers");
}

#[test]
fn bad_family_answers_are_refused_naming_the_action() {
    let domain_text = std::fs::read_to_string(domain_path("office_attachment.pddl")).unwrap();
    for (fault, expected) in [
        (1, "finished counts for"),
        (2, "a remaining bound of NaN"),
        (3, "non-finite values"),
        (4, "is marked finished"),
    ] {
        let mut att = Lantern::new(1, 2);
        att.family = true;
        att.family_fault = fault;
        let (domain, problem) = common::parse_checked(&domain_text, &with_triggers(&att.office));
        let options = Options {
            threads: 1,
            ..Options::default()
        };
        let error = tmpnav_task::solve(&domain, &problem, Some(&att), &options)
            .err()
            .unwrap_or_else(|| panic!("fault {fault}: accepted"))
            .to_string();
        assert!(
            error.contains("lantern") && error.contains("goto_region") && error.contains(expected),
            "fault {fault}: {error}"
        );
    }
}
