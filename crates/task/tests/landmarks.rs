//! Landmarks and LAMA's alternation. Every landmark and greedy-necessary ordering the
//! generator reports on small tasks is checked by brute force over the task's whole
//! reachable state space under the real semantics (middle states of durative actions
//! included), which shares no code with the generator's relaxed exploration; the
//! landmark count is shown not admissible, reaches 0 at the end of plans, and LAMA's
//! searches find plans the lifted validator accepts.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::corpus;

use std::collections::{HashSet, VecDeque};
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::heuristic::landmark_count::LandmarkCount;
use tmpnav_task::heuristic::landmarks::LandmarkGraph;
use tmpnav_task::plan_output::format_plan;
use tmpnav_task::search::{Options, Outcome, SearchError, SearchKind};
use tmpnav_task::task::{State, Task};

/// A durative, numeric domain with a conditional effect and negative preconditions: a
/// robot drives (fuel 1 a leg, `busy` while driving), refuels at a station, picks a key up
/// (which opens the door at once when the light is on) or unlocks with it.
const KEYS_DOMAIN: &str = "
(define (domain keys)
  (:requirements :typing :durative-actions :fluents :conditional-effects
                 :negative-preconditions)
  (:types loc)
  (:predicates (at ?l - loc) (road ?a ?b - loc) (station ?l - loc) (key-at ?l - loc)
               (has-key) (open) (lit) (busy))
  (:functions (fuel))
  (:durative-action drive
    :parameters (?a ?b - loc)
    :duration (= ?duration 2)
    :condition (and (at start (at ?a)) (at start (road ?a ?b)) (at start (>= (fuel) 1))
                    (at start (not (busy))))
    :effect (and (at start (not (at ?a))) (at start (busy)) (at start (decrease (fuel) 1))
                 (at end (not (busy))) (at end (at ?b))))
  (:durative-action refuel
    :parameters (?l - loc)
    :duration (= ?duration 1)
    :condition (and (at start (at ?l)) (at start (station ?l)))
    :effect (at end (assign (fuel) 2)))
  (:action pick
    :parameters (?l - loc)
    :precondition (and (at ?l) (key-at ?l))
    :effect (and (has-key) (not (key-at ?l)) (when (lit) (open))))
  (:action unlock
    :parameters (?l - loc)
    :precondition (and (at ?l) (has-key))
    :effect (open))
  (:action light
    :parameters ()
    :precondition (not (lit))
    :effect (lit)))";

const KEYS_PROBLEM: &str = "
(define (problem keys-1)
  (:domain keys)
  (:objects l1 l2 l3 l4 - loc)
  (:init (at l1) (road l1 l2) (road l2 l1) (road l2 l3) (road l3 l2) (road l3 l4)
         (road l4 l3) (station l2) (key-at l3) (= (fuel) 1))
  (:goal (and (open) (at l4))))";

/// Two goal facts that one action of cost 1 adds.
const TWO_GOALS_DOMAIN: &str = "
(define (domain two)
  (:requirements :strips)
  (:predicates (p) (q))
  (:action both :parameters () :precondition () :effect (and (p) (q))))";

const TWO_GOALS_PROBLEM: &str = "
(define (problem two-1) (:domain two) (:init) (:goal (and (p) (q))))";

/// A goal true initially that the way to the other goal deletes.
const SWAP_DOMAIN: &str = "
(define (domain swap)
  (:requirements :strips)
  (:predicates (p) (q))
  (:action make-q :parameters () :precondition (p) :effect (and (q) (not (p))))
  (:action make-p :parameters () :precondition () :effect (p)))";

const SWAP_PROBLEM: &str = "
(define (problem swap-1) (:domain swap) (:init (p)) (:goal (and (p) (q))))";

fn ground(domain: &str, problem: &str) -> Task {
    let (d, p) = common::parse_checked(domain, problem);
    tmpnav_task::ground::ground(&d, &p, None).unwrap()
}

/// One transition of the real task: the operator, its middle state and its end state.
fn transitions(task: &Task, state: &State) -> Vec<(usize, State, State)> {
    let mut out = Vec::new();
    for (o, op) in task.operators.iter().enumerate() {
        let Ok((mid, duration, _)) = task.apply_start(op, state) else {
            continue;
        };
        if let Ok((end, _)) = task.apply_end(op, mid.clone(), duration, None) {
            out.push((o, mid, end));
        }
    }
    out
}

/// Whether a goal state is reachable from the initial state through states and middle
/// states that all make `fact` false (breadth-first over the real state space).
fn goal_reachable_avoiding(task: &Task, fact: usize) -> bool {
    if task.init.has(fact) {
        return false;
    }
    let mut seen = HashSet::from([task.init.clone()]);
    let mut queue = VecDeque::from([task.init.clone()]);
    while let Some(s) = queue.pop_front() {
        if task.is_goal(&s) {
            return true;
        }
        for (_, mid, end) in transitions(task, &s) {
            if !mid.has(fact) && !end.has(fact) && seen.insert(end.clone()) {
                queue.push_back(end);
            }
        }
        assert!(seen.len() < 200_000, "state space too large for the oracle");
    }
    false
}

/// Over every path on which `b` has not yet held: the operators that make `b` true (in
/// their middle or end state), each with whether `a` held in the state before it.
fn first_achievements(task: &Task, b: usize, a: usize) -> Vec<(usize, bool)> {
    let mut out = Vec::new();
    if task.init.has(b) {
        return out;
    }
    let mut seen = HashSet::from([task.init.clone()]);
    let mut queue = VecDeque::from([task.init.clone()]);
    while let Some(s) = queue.pop_front() {
        for (o, mid, end) in transitions(task, &s) {
            if mid.has(b) || end.has(b) {
                out.push((o, s.has(a)));
            } else if seen.insert(end.clone()) {
                queue.push_back(end);
            }
        }
    }
    out
}

/// Whether, on every path, `a` has held in some state or middle state strictly before
/// the transition that first makes `b` true (breadth-first over the states where `b` has
/// not held, each with whether `a` has).
fn held_before_first(task: &Task, b: usize, a: usize) -> bool {
    if task.init.has(b) {
        return true;
    }
    let start = (task.init.clone(), task.init.has(a));
    let mut seen = HashSet::from([start.clone()]);
    let mut queue = VecDeque::from([start]);
    while let Some((s, a_seen)) = queue.pop_front() {
        for (_, mid, end) in transitions(task, &s) {
            if mid.has(b) || end.has(b) {
                if !a_seen {
                    return false;
                }
            } else {
                let next = (end.clone(), a_seen || mid.has(a) || end.has(a));
                if seen.insert(next.clone()) {
                    queue.push_back(next);
                }
            }
        }
    }
    true
}

/// Checks every landmark and ordering of `task` against the oracle; returns the numbers
/// of non-goal landmarks, of greedy-necessary and of natural orderings, so that a caller
/// can insist on some.
fn check_against_brute_force(name: &str, task: &Task) -> (usize, usize, usize) {
    let graph = LandmarkGraph::new(task);
    assert!(!graph.landmarks.is_empty(), "{name}: no landmarks");
    let (mut orderings, mut natural) = (0, 0);
    for l in &graph.landmarks {
        let fact = &task.facts[l.fact];
        assert!(
            !goal_reachable_avoiding(task, l.fact),
            "{name}: {fact} is reported a landmark but a plan avoids it"
        );
        assert_eq!(l.in_init, task.init.has(l.fact), "{name}: {fact}");
        for &p in &l.greedy_necessary {
            orderings += 1;
            let before = &task.facts[graph.landmarks[p].fact];
            let firsts = first_achievements(task, l.fact, graph.landmarks[p].fact);
            assert!(!firsts.is_empty(), "{name}: {fact} is never achieved");
            for (o, held) in firsts {
                let op = task.operators[o].display_name();
                assert!(
                    held,
                    "{name}: {before} ordered greedy-necessarily before {fact}, but {op} first achieves {fact} without it"
                );
                assert!(
                    l.first_achievers.contains(&o),
                    "{name}: {op} first achieves {fact} but is not among its first achievers"
                );
            }
        }
        for &p in &l.natural {
            natural += 1;
            let before = &task.facts[graph.landmarks[p].fact];
            assert!(
                held_before_first(task, l.fact, graph.landmarks[p].fact),
                "{name}: {before} ordered naturally before {fact}, but a path reaches {fact} first"
            );
        }
    }
    let non_goal = graph.landmarks.iter().filter(|l| !l.is_goal).count();
    (non_goal, orderings, natural)
}

#[test]
fn every_landmark_and_ordering_holds_by_brute_force() {
    let keys = ground(KEYS_DOMAIN, KEYS_PROBLEM);
    let (non_goal, orderings, mut natural) = check_against_brute_force("keys", &keys);
    // (at l3) and (at l2) are found (the door and l4 are reached through l3 only).
    let graph = LandmarkGraph::new(&keys);
    for fact in ["(at l3)", "(at l2)"] {
        let f = keys.facts.iter().position(|x| x == fact).unwrap();
        assert!(graph.landmark_of(f).is_some(), "keys: {fact} not found");
    }
    assert!(non_goal >= 2 && orderings >= 2);
    for problem in ["p01", "p02"] {
        let task = ground(
            &corpus("blocks/domain.pddl"),
            &corpus(&format!("blocks/{problem}.pddl")),
        );
        let (non_goal, orderings, more) = check_against_brute_force(problem, &task);
        assert!(non_goal > 0 && orderings > 0, "blocks {problem}");
        natural += more;
    }
    let gripper = ground(&corpus("gripper/domain.pddl"), &corpus("gripper/p02.pddl"));
    natural += check_against_brute_force("gripper p02", &gripper).2;
    assert!(natural > 0, "no natural orderings to check");
}

#[test]
fn landmark_count_is_not_admissible() {
    let task = ground(TWO_GOALS_DOMAIN, TWO_GOALS_PROBLEM);
    let mut lm = LandmarkCount::new(&task);
    lm.start(0, &task.init);
    // One action reaches the goal, and the count says two.
    assert_eq!(lm.evaluate(0, &task.init), 2.0);
    let (_, _, end) = transitions(&task, &task.init).pop().unwrap();
    assert!(task.is_goal(&end));
}

/// Replaying any plan from a fresh table, every landmark is accepted by its end, so the
/// count is 0 there; and it counts a deleted goal as required again.
#[test]
fn landmark_count_reaches_zero_at_the_end_of_plans_and_counts_goals_again() {
    let task = ground(&corpus("blocks/domain.pddl"), &corpus("blocks/p02.pddl"));
    for search in [SearchKind::Greedy, SearchKind::LazyGreedy] {
        let options = Options {
            search,
            heuristic: HeuristicKind::Lama,
            ..Options::default()
        };
        let result = tmpnav_task::search::search(&task, None, &options).unwrap();
        let Outcome::Solved { plan, .. } = result.outcome else {
            panic!("blocks p02 not solved by {search:?}");
        };
        let mut lm = LandmarkCount::new(&task);
        lm.start(0, &task.init);
        let h0 = lm.evaluate(0, &task.init);
        assert!(h0 >= lm.graph().landmarks.len() as f64 / 2.0);
        let mut state = task.init.clone();
        for (i, step) in plan.steps.iter().enumerate() {
            state = task
                .apply(&task.operators[step.op], &state, None)
                .unwrap()
                .state;
            lm.transition(i, step.op, i + 1, &state);
        }
        assert!(task.is_goal(&state));
        assert_eq!(lm.evaluate(plan.steps.len(), &state), 0.0, "{search:?}");
    }
    // A goal true initially is accepted at once, and required again once deleted.
    let task = ground(SWAP_DOMAIN, SWAP_PROBLEM);
    let mut lm = LandmarkCount::new(&task);
    lm.start(0, &task.init);
    assert_eq!(lm.evaluate(0, &task.init), 1.0);
    let (o, _, end) = transitions(&task, &task.init)
        .into_iter()
        .find(|(o, _, _)| task.operators[*o].name == "make-q")
        .unwrap();
    lm.transition(0, o, 1, &end);
    // (q) accepted, (p) deleted: required again.
    assert_eq!(lm.evaluate(1, &end), 1.0);
    // Landmarks true initially are accepted at the start, the others are counted.
    let keys = ground(KEYS_DOMAIN, KEYS_PROBLEM);
    let mut lm = LandmarkCount::new(&keys);
    lm.start(0, &keys.init);
    let h_init = lm.evaluate(0, &keys.init);
    let not_accepted_init = lm.graph().landmarks.iter().filter(|l| !l.in_init).count();
    assert_eq!(h_init, not_accepted_init as f64);
    // Driving away from l1 deletes (at l1), a landmark (l2 is reached from l1 only)
    // needed again only while (at l2) is not accepted: it is accepted by the same step.
    let (o, _, end) = transitions(&keys, &keys.init)
        .into_iter()
        .find(|(o, _, _)| keys.operators[*o].display_name() == "(drive l1 l2)")
        .unwrap();
    lm.transition(0, o, 1, &end);
    assert_eq!(lm.evaluate(1, &end), h_init - 1.0);
}

#[test]
fn lama_searches_find_valid_plans() {
    let cases = [
        ("blocks/domain.pddl", "blocks/p02.pddl"),
        ("logistics/domain.pddl", "logistics/p01.pddl"),
        ("temporal/domain.pddl", "temporal/p02.pddl"),
        ("numeric/domain.pddl", "numeric/p01.pddl"),
    ];
    for (d, p) in cases {
        let (dt, pt) = (corpus(d), corpus(p));
        let (domain, problem) = common::parse_checked(&dt, &pt);
        for search in [SearchKind::Greedy, SearchKind::LazyGreedy] {
            let options = Options {
                search,
                heuristic: HeuristicKind::Lama,
                ..Options::default()
            };
            let (task, result) = tmpnav_task::solve(&domain, &problem, None, &options).unwrap();
            assert_eq!(result.heuristic, "lama");
            let Outcome::Solved { plan, optimal } = result.outcome else {
                panic!("{p}: not solved by {search:?}: {:?}", result.outcome);
            };
            assert!(!optimal);
            let text = format_plan(&task, &plan);
            let v = common::validate_lifted(&domain, &problem, &text)
                .unwrap_or_else(|e| panic!("{p} {search:?}: plan rejected: {e}\n{text}"));
            assert!((v.metric - plan.metric).abs() < 1e-6, "{p} {search:?}");
            common::dump(
                &format!("lama-{search:?}-{}", p.replace('/', "-")),
                &dt,
                &pt,
                &text,
            );
        }
    }
    // The keys task needs a refuel the landmarks do not see (numeric conditions ignored).
    let keys = ground(KEYS_DOMAIN, KEYS_PROBLEM);
    let options = Options {
        search: SearchKind::LazyGreedy,
        heuristic: HeuristicKind::Lama,
        ..Options::default()
    };
    let result = tmpnav_task::search::search(&keys, None, &options).unwrap();
    let Outcome::Solved { plan, .. } = result.outcome else {
        panic!("keys not solved");
    };
    let text = format_plan(&keys, &plan);
    common::validate_texts(KEYS_DOMAIN, KEYS_PROBLEM, &text)
        .unwrap_or_else(|e| panic!("keys: plan rejected: {e}\n{text}"));
}

#[test]
fn astar_and_weighted_astar_refuse_lama() {
    let task = ground(&corpus("blocks/domain.pddl"), &corpus("blocks/p01.pddl"));
    for search in [SearchKind::AStar, SearchKind::WeightedAStar] {
        let options = Options {
            search,
            heuristic: HeuristicKind::Lama,
            ..Options::default()
        };
        let err = tmpnav_task::search::search(&task, None, &options).unwrap_err();
        assert!(
            matches!(err, SearchError::GreedyOnlyHeuristic { heuristic: "lama" }),
            "{search:?}: {err}"
        );
        assert!(err.to_string().contains("greedy searches"), "{err}");
    }
}
