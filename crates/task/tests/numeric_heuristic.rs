//! h_FF's numeric atoms (`heuristic::numeric`) against an exhaustive oracle: on a small
//! numeric task whose whole state space is enumerated, every state from which the goal
//! can be reached has a finite h_FF (a dead end it reports is real), and some dead end
//! that the numeric conditions cause is recognised (which the relaxation without atoms
//! cannot do). Also the repeated supporter: three recharges are counted as three.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::{HashMap, VecDeque};
use tmpnav_task::heuristic::{HeuristicKind, RelaxedTask};
use tmpnav_task::task::{State, Task};

fn ground(domain: &str, problem: &str) -> Task {
    let d = tmpnav_pddl::parse_domain(domain, "d.pddl").unwrap();
    let p = tmpnav_pddl::parse_problem(problem, "p.pddl").unwrap();
    tmpnav_task::ground::ground(&d, &p, None).unwrap()
}

/// A rover on a line a–b–c–d: moving costs 2 energy, recharging (+3, only at a, only
/// below 4) keeps the energy bounded; photographs use up a capacity that nothing restores.
const ROVER: &str = "(define (domain rover) (:requirements :typing :fluents)
  (:types loc)
  (:predicates (at ?l - loc) (road ?a ?b - loc) (photo ?l - loc) (station ?l - loc))
  (:functions (energy) (capacity) (need ?l - loc))
  (:action move :parameters (?a ?b - loc)
    :precondition (and (at ?a) (road ?a ?b) (>= (energy) 2))
    :effect (and (not (at ?a)) (at ?b) (decrease (energy) 2)))
  (:action recharge :parameters (?a - loc)
    :precondition (and (at ?a) (station ?a) (<= (energy) 3))
    :effect (increase (energy) 3))
  (:action shoot :parameters (?a - loc)
    :precondition (and (at ?a) (>= (capacity) (need ?a)))
    :effect (and (photo ?a) (decrease (capacity) (need ?a)))))";

fn rover_problem(energy: u32) -> String {
    format!(
        "(define (problem r) (:domain rover) (:objects a b c d - loc)
      (:init (at a) (station a) (road a b) (road b a) (road b c) (road c b) (road c d) (road d c)
             (= (energy) {energy}) (= (capacity) 5) (= (need a) 9) (= (need b) 2) (= (need c) 3) (= (need d) 2))
      (:goal (and (photo b) (photo d))))"
    )
}

/// Every state reachable from the initial one, and whether each can reach the goal
/// (breadth-first forwards, then backwards over the recorded edges).
fn solvable_states(task: &Task) -> Vec<(State, bool)> {
    let mut index: HashMap<State, usize> = HashMap::new();
    let mut states = vec![task.init.clone()];
    let mut edges: Vec<Vec<usize>> = vec![Vec::new()];
    index.insert(task.init.clone(), 0);
    let mut queue = VecDeque::from([0usize]);
    while let Some(i) = queue.pop_front() {
        for op in &task.operators {
            let Ok((mid, duration, _)) = task.apply_start(op, &states[i]) else {
                continue;
            };
            let Ok((next, _)) = task.apply_end(op, mid, duration, None) else {
                continue;
            };
            let j = *index.entry(next.clone()).or_insert_with(|| {
                states.push(next);
                edges.push(Vec::new());
                queue.push_back(states.len() - 1);
                states.len() - 1
            });
            edges[i].push(j);
        }
        assert!(
            states.len() < 100_000,
            "the test task's state space is not small"
        );
    }
    let mut solvable: Vec<bool> = states.iter().map(|s| task.is_goal(s)).collect();
    loop {
        let mut changed = false;
        for i in 0..states.len() {
            if !solvable[i] && edges[i].iter().any(|&j| solvable[j]) {
                solvable[i] = true;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    states.into_iter().zip(solvable).collect()
}

#[test]
fn numeric_dead_ends_are_real_and_some_are_found() {
    let task = ground(ROVER, &rover_problem(2));
    let costs = tmpnav_task::costs::lower_bounds(&task, None).unwrap();
    let mut numeric = HeuristicKind::Ff.build(RelaxedTask::with_numeric_conditions(&task, &costs));
    let mut plain = HeuristicKind::Ff.build(RelaxedTask::new(&task, &costs));
    let states = solvable_states(&task);
    let mut found = 0;
    for (state, solvable) in &states {
        let h = numeric.evaluate(state, None);
        if *solvable {
            assert!(h.is_some(), "a solvable state called a dead end: {state:?}");
        } else if h.is_none() && plain.evaluate(state, None).is_some() {
            found += 1;
        }
    }
    assert!(states.iter().any(|(_, s)| *s) && states.iter().any(|(_, s)| !*s));
    // E.g. c photographed first: capacity 2 cannot pay for both b and d.
    assert!(
        found > 0,
        "no dead end of the numeric conditions was recognised"
    );
}

#[test]
fn a_supporter_is_counted_as_often_as_the_gap_needs() {
    // From energy 0 the rover must recharge once before each of its moves to b, c, d
    // in the relaxation's eyes: energy 0 needs >= 2 and a recharge gives 3, so one
    // recharge per unmet atom, and the relaxed plan counts move a→b, b→c, c→d, shoot b,
    // shoot d, and recharge: six actions. With `(>= (energy) 8)` instead, three recharges.
    let task = ground(ROVER, &rover_problem(0));
    let costs = vec![1.0; task.operators.len()];
    let mut h = HeuristicKind::Ff.build(RelaxedTask::with_numeric_conditions(&task, &costs));
    assert_eq!(h.evaluate(&task.init, None), Some(6.0));
    let hungry = ROVER.replace("(>= (energy) 2))", "(>= (energy) 8))");
    let task = ground(&hungry, &rover_problem(0));
    let costs = vec![1.0; task.operators.len()];
    let mut h = HeuristicKind::Ff.build(RelaxedTask::with_numeric_conditions(&task, &costs));
    // Three recharges (0 → 9 ≥ 8) instead of one.
    assert_eq!(h.evaluate(&task.init, None), Some(8.0));
    let mut plain = HeuristicKind::Ff.build(RelaxedTask::new(&task, &costs));
    assert_eq!(plain.evaluate(&task.init, None), Some(5.0));
}
