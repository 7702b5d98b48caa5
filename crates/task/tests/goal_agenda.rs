//! The goal agenda of the greedy searches: its plans pass the lifted validator, and when a
//! stage's greedy plan leads to a dead end, `solve` still finds a plan (by the ordinary
//! search from the initial state).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::corpus;

use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::plan_output::format_plan;
use tmpnav_task::search::{Options, Outcome, SearchKind};

/// `y` deletes `x`, so `y` is ordered reasonably before `x` and the agenda reaches `y`
/// first. The one-step way to `y` uses up the fuel that `x` needs; the two-step way keeps it.
const TRAP_DOMAIN: &str = "
(define (domain trap)
  (:requirements :strips)
  (:predicates (x) (y) (fuel) (ready))
  (:action make-x :parameters () :precondition (fuel) :effect (x))
  (:action quick-y :parameters () :precondition (fuel)
    :effect (and (y) (not (fuel)) (not (x))))
  (:action prepare :parameters () :precondition () :effect (ready))
  (:action slow-y :parameters () :precondition (ready) :effect (and (y) (not (x)))))";

const TRAP_PROBLEM: &str = "
(define (problem trap-1) (:domain trap) (:init (fuel)) (:goal (and (x) (y))))";

fn greedy(search: SearchKind) -> Options {
    Options {
        search,
        heuristic: HeuristicKind::Lama,
        ..Options::default()
    }
}

#[test]
fn agenda_plans_pass_the_lifted_validator() {
    let cases = [
        (
            corpus("ipc-2002/depots-time-automatic/domain.pddl"),
            common::DEPOTS_SMALL.to_owned(),
        ),
        (corpus("blocks/domain.pddl"), corpus("blocks/p02.pddl")),
    ];
    for (dt, pt) in &cases {
        let (domain, problem) = common::parse_checked(dt, pt);
        let task = tmpnav_task::ground::ground(&domain, &problem, None).unwrap();
        for search in [SearchKind::Greedy, SearchKind::LazyGreedy] {
            // The agenda itself solves these (no fallback).
            let (agenda, _) =
                tmpnav_task::goal_agenda::search(&task, &greedy(search), None).unwrap();
            let agenda = agenda.expect("the agenda finds a plan");
            let Outcome::Solved { plan, optimal } = agenda.outcome else {
                panic!("not solved")
            };
            assert!(!optimal);
            let text = format_plan(&task, &plan);
            let v = common::validate_lifted(&domain, &problem, &text)
                .unwrap_or_else(|e| panic!("{search:?}: agenda plan rejected: {e}\n{text}"));
            assert!((v.metric - plan.metric).abs() < 1e-6);
            // And through `solve` (redundant actions dropped after).
            let (task, result) =
                tmpnav_task::solve(&domain, &problem, None, &greedy(search)).unwrap();
            let Outcome::Solved { plan, .. } = result.outcome else {
                panic!("not solved")
            };
            let text = format_plan(&task, &plan);
            common::validate_lifted(&domain, &problem, &text)
                .unwrap_or_else(|e| panic!("{search:?}: plan rejected: {e}\n{text}"));
        }
    }
}

#[test]
fn a_dead_end_of_the_agenda_falls_back_to_the_ordinary_search() {
    let (domain, problem) = common::parse_checked(TRAP_DOMAIN, TRAP_PROBLEM);
    let task = tmpnav_task::ground::ground(&domain, &problem, None).unwrap();
    let stages = tmpnav_task::goal_agenda::goal_stages(
        &tmpnav_task::heuristic::landmarks::LandmarkGraph::new(&task),
    );
    let y = task.facts.iter().position(|f| f == "(y)").unwrap();
    let x = task.facts.iter().position(|f| f == "(x)").unwrap();
    assert_eq!(stages, vec![vec![y], vec![x]]);
    for search in [SearchKind::Greedy, SearchKind::LazyGreedy] {
        let (agenda, spent) =
            tmpnav_task::goal_agenda::search(&task, &greedy(search), None).unwrap();
        assert!(
            agenda.is_none(),
            "{search:?}: the agenda should hit the dead end"
        );
        assert!(spent.expanded > 0);
        let (task, result) = tmpnav_task::solve(&domain, &problem, None, &greedy(search)).unwrap();
        let Outcome::Solved { plan, .. } = result.outcome else {
            panic!("{search:?}: not solved: {:?}", result.outcome)
        };
        let text = format_plan(&task, &plan);
        common::validate_texts(TRAP_DOMAIN, TRAP_PROBLEM, &text)
            .unwrap_or_else(|e| panic!("{search:?}: plan rejected: {e}\n{text}"));
        assert!(result.stats.expanded > spent.expanded);
    }
}

#[test]
fn the_node_limit_holds_for_the_agenda_and_its_fallback_together() {
    let (domain, problem) = common::parse_checked(TRAP_DOMAIN, TRAP_PROBLEM);
    let unlimited = tmpnav_task::solve(&domain, &problem, None, &greedy(SearchKind::Greedy))
        .unwrap()
        .1
        .stats
        .expanded;
    for max in 1..unlimited {
        let options = Options {
            limits: tmpnav_task::search::Limits {
                max_nodes: Some(max),
                ..Default::default()
            },
            ..greedy(SearchKind::Greedy)
        };
        let (_, result) = tmpnav_task::solve(&domain, &problem, None, &options).unwrap();
        assert!(
            result.stats.expanded <= max,
            "{} expanded with a limit of {max}",
            result.stats.expanded
        );
    }
}
