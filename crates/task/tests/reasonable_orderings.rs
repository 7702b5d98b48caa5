//! h² mutexes and reasonable orderings, checked by brute force over the whole reachable
//! state space of small tasks under the real semantics (middle states of durative actions
//! included), which shares no code with the h² exploration: no reachable state holds a
//! pair reported mutex, and after every happening that makes a landmark `a` true, a goal
//! `b` with `a →r b` is false. The stages of the goal agenda follow the orderings (a
//! depots stack is built from the bottom up).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::corpus;

use std::collections::{HashSet, VecDeque};
use tmpnav_task::heuristic::landmarks::LandmarkGraph;
use tmpnav_task::heuristic::mutexes::Mutexes;
use tmpnav_task::task::{State, Task};

fn ground(domain: &str, problem: &str) -> Task {
    let (d, p) = common::parse_checked(domain, problem);
    tmpnav_task::ground::ground(&d, &p, None).unwrap()
}

fn depots_small() -> Task {
    ground(
        &corpus("ipc-2002/depots-time-automatic/domain.pddl"),
        common::DEPOTS_SMALL,
    )
}

/// Every happening of the real task from every reachable state: (state before, state
/// after), for starts (state → middle state) and ends (middle state → end state).
fn happenings(task: &Task) -> Vec<(State, State)> {
    let mut out = Vec::new();
    let mut seen = HashSet::from([task.init.clone()]);
    let mut queue = VecDeque::from([task.init.clone()]);
    while let Some(s) = queue.pop_front() {
        for op in &task.operators {
            let Ok((mid, duration, _)) = task.apply_start(op, &s) else {
                continue;
            };
            let Ok((end, _)) = task.apply_end(op, mid.clone(), duration, None) else {
                continue;
            };
            out.push((s.clone(), mid.clone()));
            out.push((mid, end.clone()));
            if seen.insert(end.clone()) {
                queue.push_back(end);
            }
        }
        assert!(seen.len() < 100_000, "state space too large for the oracle");
    }
    out
}

/// Checks every mutex pair and reasonable ordering of `task`; returns the numbers of
/// mutex pairs and of reasonable orderings checked.
fn check(name: &str, task: &Task) -> (usize, usize) {
    let hs = happenings(task);
    let mutexes = Mutexes::new(task);
    let n = task.facts.len();
    let mut pairs = 0;
    for p in 0..n {
        for q in p + 1..n {
            if !mutexes.are_mutex(p, q) {
                continue;
            }
            pairs += 1;
            let both = |s: &State| s.has(p) && s.has(q);
            assert!(
                !both(&task.init) && hs.iter().all(|(_, after)| !both(after)),
                "{name}: {} and {} reported mutex, but a reachable state holds both",
                task.facts[p],
                task.facts[q]
            );
        }
    }
    let graph = LandmarkGraph::new(task);
    let mut orderings = 0;
    for l in &graph.landmarks {
        if !l.reasonable.is_empty() {
            assert!(l.is_goal, "{name}: a reasonable ordering into a non-goal");
        }
        for &r in &l.reasonable {
            orderings += 1;
            let (a, b) = (graph.landmarks[r].fact, l.fact);
            for (before, after) in &hs {
                assert!(
                    !(after.has(a) && !before.has(a) && after.has(b)),
                    "{name}: {} ordered reasonably before {}, but a happening makes it true \
                     and leaves {} true",
                    task.facts[a],
                    task.facts[b],
                    task.facts[b]
                );
            }
        }
    }
    (pairs, orderings)
}

#[test]
fn mutexes_and_reasonable_orderings_hold_by_brute_force() {
    let depots = depots_small();
    let (pairs, orderings) = check("depots-small", &depots);
    assert!(pairs > 0 && orderings >= 2, "{pairs} {orderings}");
    // The mutexes the orderings need: a crate is not clear, nor lifted, under another.
    let m = Mutexes::new(&depots);
    let f = |s: &str| depots.facts.iter().position(|x| x == s).unwrap();
    assert!(m.are_mutex(f("(clear crate0)"), f("(on crate1 crate0)")));
    assert!(m.are_mutex(f("(lifting hoist0 crate0)"), f("(on crate1 crate0)")));
    for problem in ["p01", "p02"] {
        let task = ground(
            &corpus("blocks/domain.pddl"),
            &corpus(&format!("blocks/{problem}.pddl")),
        );
        let (pairs, _) = check(problem, &task);
        assert!(pairs > 0, "blocks {problem}");
    }
    let gripper = ground(&corpus("gripper/domain.pddl"), &corpus("gripper/p02.pddl"));
    check("gripper p02", &gripper);
    let temporal = ground(
        &corpus("temporal/domain.pddl"),
        &corpus("temporal/p02.pddl"),
    );
    check("temporal p02", &temporal);
}

#[test]
fn the_goal_agenda_builds_a_depots_stack_from_the_bottom_up() {
    let task = depots_small();
    let graph = LandmarkGraph::new(&task);
    let stages = tmpnav_task::goal_agenda::goal_stages(&graph);
    let names: Vec<Vec<&str>> = stages
        .iter()
        .map(|s| s.iter().map(|&f| task.facts[f].as_str()).collect())
        .collect();
    assert_eq!(
        names,
        [
            vec!["(on crate1 pallet0)"],
            vec!["(on crate0 crate1)"],
            vec!["(on crate2 crate0)"]
        ]
    );
}
