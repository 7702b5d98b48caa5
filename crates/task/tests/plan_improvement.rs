//! Greedy action elimination (`plan_improvement`): redundant actions go, the metric never
//! grows, and what is left still reaches the goal when replayed by the task's own rules.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use tmpnav_task::plan_improvement::eliminate_redundant_actions;
use tmpnav_task::search::{Plan, PlanStep};
use tmpnav_task::task::Task;

const DOMAIN: &str = "(define (domain shuttle) (:requirements :strips :action-costs)
  (:predicates (at-a) (at-b) (have) (done))
  (:functions (total-cost))
  (:action go-b :precondition (at-a) :effect (and (at-b) (not (at-a)) (increase (total-cost) 2)))
  (:action go-a :precondition (at-b) :effect (and (at-a) (not (at-b)) (increase (total-cost) 2)))
  (:action take :precondition (at-b) :effect (and (have) (increase (total-cost) 1)))
  (:action finish :precondition (and (have) (at-a)) :effect (and (done) (increase (total-cost) 1))))";
const PROBLEM: &str = "(define (problem p) (:domain shuttle) (:init (at-a) (= (total-cost) 0))
  (:goal (done)) (:metric minimize (total-cost)))";

fn task() -> Task {
    let d = tmpnav_pddl::parse_domain(DOMAIN, "d.pddl").unwrap();
    let p = tmpnav_pddl::parse_problem(PROBLEM, "p.pddl").unwrap();
    tmpnav_task::ground::ground(&d, &p, None).unwrap()
}

fn plan_of(task: &Task, names: &[&str]) -> Plan {
    let steps = names
        .iter()
        .enumerate()
        .map(|(i, n)| PlanStep {
            op: task.operators.iter().position(|o| o.name == *n).unwrap(),
            start: i as f64 * 0.001,
            duration: 0.0,
            attachment_state: None,
            indirect_values: None,
            alternative: None,
            steps: Vec::new(),
        })
        .collect();
    Plan {
        steps,
        metric: f64::NAN,
        makespan: 0.0,
    }
}

fn names(task: &Task, plan: &Plan) -> Vec<String> {
    plan.steps
        .iter()
        .map(|s| task.operators[s.op].name.clone())
        .collect()
}

#[test]
fn a_round_trip_and_a_repeated_action_are_removed() {
    let task = task();
    // go-b go-a go-b take take go-a finish: the first round trip and the second take are
    // not needed; 2+2+2+1+1+2+1 = 11 becomes go-b take go-a finish = 6.
    let plan = plan_of(
        &task,
        &["go-b", "go-a", "go-b", "take", "take", "go-a", "finish"],
    );
    let (shorter, removed) = eliminate_redundant_actions(&task, &plan);
    assert_eq!(names(&task, &shorter), ["go-b", "take", "go-a", "finish"]);
    assert_eq!(removed, 3);
    assert_eq!(shorter.metric, 6.0);
}

#[test]
fn a_plan_without_redundant_actions_is_kept() {
    let task = task();
    let plan = plan_of(&task, &["go-b", "take", "go-a", "finish"]);
    let (same, removed) = eliminate_redundant_actions(&task, &plan);
    assert_eq!(removed, 0);
    assert_eq!(names(&task, &same), names(&task, &plan));
}
