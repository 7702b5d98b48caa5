//! Indirect fluents: values that no action of the domain writes but something outside the
//! plan supplies per step (a semantic attachment, e.g. a motion-cost plugin's `external`
//! and `bound`).
//!
//! The caller answers, for each step, with `(fluent name, value)` pairs. They hold during
//! that step's end happening (the happening itself for an instantaneous action): its
//! `at end` conditions and end effects read them. After the happening the fluents get back
//! the values they had before it, so no other happening sees them. This is how the task
//! planner treats indirect fluents (`tmpnav_task::task::Task::apply_end`), restated on the
//! lifted state; nothing of the planner is used.

use crate::state::{GroundAtom, LiftedState};
use tmpnav_pddl as pddl;

/// The step whose end happening is about to be executed, as handed to an
/// [`IndirectValues`] hook.
#[derive(Debug, Clone, Copy)]
pub struct StepEnd<'a> {
    /// Index of the step in `plan.steps`.
    pub step: usize,
    /// The action's name, lower case as the domain declares it.
    pub action: &'a str,
    /// The step's arguments (object names, lower case), in parameter order.
    pub args: &'a [String],
    /// The time of the happening.
    pub time: f64,
}

/// Supplies the indirect fluents' values of one step: called once per step, at its end
/// happening, in time order. It returns `(fluent name, value)` pairs (empty to leave every
/// fluent as it is), or why it cannot (the plan is then reported invalid at that step).
pub type IndirectValues<'a> = dyn FnMut(&StepEnd<'_>) -> Result<Vec<(String, f64)>, String> + 'a;

/// The hook that supplies nothing: every fluent keeps its own value.
pub fn none(_: &StepEnd<'_>) -> Result<Vec<(String, f64)>, String> {
    Ok(Vec::new())
}

/// What an overlay replaced, to put back after the happening.
pub(crate) struct Saved(Vec<(GroundAtom, Option<f64>)>);

/// Writes `values` into `state`, each name checked to be a function of `domain` without
/// parameters and each value finite; returns what they replaced.
pub(crate) fn overlay(
    domain: &pddl::Domain,
    state: &mut LiftedState,
    values: Vec<(String, f64)>,
) -> Result<Saved, String> {
    let mut saved = Vec::with_capacity(values.len());
    for (name, value) in values {
        let name = name.to_lowercase();
        if !domain
            .functions
            .iter()
            .any(|f| f.name.text == name && f.parameters.is_empty())
        {
            return Err(format!(
                "the indirect fluent `{name}` is not a function without parameters of the domain"
            ));
        }
        if !value.is_finite() {
            return Err(format!(
                "the indirect fluent `{name}` is given the value {value}"
            ));
        }
        let atom = GroundAtom {
            name,
            args: Vec::new(),
        };
        if saved.iter().any(|(a, _)| *a == atom) {
            return Err(format!("the indirect fluent {atom} is given twice"));
        }
        let old = state.values.insert(atom.clone(), value);
        saved.push((atom, old));
    }
    Ok(Saved(saved))
}

/// Puts back what [`overlay`] replaced (an undefined fluent becomes undefined again).
pub(crate) fn restore(state: &mut LiftedState, saved: Saved) {
    for (atom, old) in saved.0 {
        match old {
            Some(v) => state.values.insert(atom, v),
            None => state.values.remove(&atom),
        };
    }
}

#[cfg(test)]
mod tests {
    use crate::{PlanError, validate_with_indirect};

    const DOMAIN: &str = "(define (domain d) (:requirements :durative-actions :fluents)
      (:predicates (at ?p))
      (:functions (cost) (seen) (external))
      (:durative-action move :parameters (?a ?b) :duration (= ?duration 1)
        :condition (and (at start (at ?a)) (at end (> (external) 0)))
        :effect (and (at start (not (at ?a))) (at end (at ?b))
                     (at end (increase (cost) (external)))))
      (:action peek :parameters () :effect (increase (seen) (external))))";
    const PROBLEM: &str = "(define (problem q) (:domain d) (:objects a b)
      (:init (at a) (= (cost) 0) (= (seen) 0) (= (external) 0))
      (:goal (at a)) (:metric minimize (+ (cost) (* 100 (seen)))))";
    const PLAN: &str = "0.000: (move a b) [1.000]\n2.000: (move b a) [1.000]\n4.000: (peek)\n";

    type Calls = Vec<(usize, String, Vec<String>, f64)>;

    /// Validates [`PLAN`] with `answer` giving each step's values; returns the calls made.
    fn run(
        answer: &mut dyn FnMut(usize) -> Result<Vec<(String, f64)>, String>,
    ) -> (Result<crate::Validation, PlanError>, Calls) {
        let domain = tmpnav_pddl::parse_domain(DOMAIN, "d.pddl").unwrap();
        let problem = tmpnav_pddl::parse_problem(PROBLEM, "q.pddl").unwrap();
        let plan = tmpnav_pddl::parse_plan(PLAN, "p.plan").unwrap();
        let mut calls = Vec::new();
        let result = validate_with_indirect(&domain, &problem, &plan, "p.plan", None, &mut |s| {
            calls.push((s.step, s.action.to_owned(), s.args.to_vec(), s.time));
            answer(s.step)
        });
        (result, calls)
    }

    #[test]
    fn values_hold_during_their_steps_end_only() {
        let (result, calls) = run(&mut |step| {
            Ok(match step {
                0 => vec![("external".to_owned(), 3.0)],
                1 => vec![("EXTERNAL".to_owned(), 5.0)],
                _ => Vec::new(),
            })
        });
        // 3 + 5 from the two ends; `peek` reads `external` back at its :init value, 0
        // (had it kept 5, the metric would be 508).
        assert_eq!(result.unwrap().metric, 8.0);
        let strings = |v: &[&str]| v.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
        assert_eq!(
            calls,
            vec![
                (0, "move".to_owned(), strings(&["a", "b"]), 1.0),
                (1, "move".to_owned(), strings(&["b", "a"]), 3.0),
                (2, "peek".to_owned(), Vec::new(), 4.0),
            ]
        );
    }

    #[test]
    fn without_values_the_init_values_are_read() {
        // `(> (external) 0)` at end fails with external at its :init value.
        let (result, _) = run(&mut |_| Ok(Vec::new()));
        let e = result.unwrap_err();
        assert_eq!(e.location, "p.plan: step 1");
        assert!(
            e.message.contains("a condition at end does not hold"),
            "{e}"
        );
    }

    #[test]
    fn a_refusing_hook_or_a_bad_value_makes_the_step_fail() {
        let (result, _) = run(&mut |step| match step {
            1 => Err("the plugin says no".to_owned()),
            _ => Ok(vec![("external".to_owned(), 1.0)]),
        });
        let e = result.unwrap_err();
        assert_eq!(e.location, "p.plan: step 2");
        assert!(e.message.contains("(move b a): the plugin says no"), "{e}");
        for (name, value, message) in [
            (
                "extrnal",
                1.0,
                "`extrnal` is not a function without parameters",
            ),
            ("at", 1.0, "`at` is not a function without parameters"),
            ("external", f64::NAN, "given the value NaN"),
        ] {
            let (result, _) = run(&mut |_| Ok(vec![(name.to_owned(), value)]));
            let e = result.unwrap_err();
            assert!(e.message.contains(message), "{name}: {e}");
        }
        let (result, _) = run(&mut |_| {
            Ok(vec![
                ("external".to_owned(), 1.0),
                ("external".to_owned(), 2.0),
            ])
        });
        assert!(result.unwrap_err().message.contains("given twice"));
    }
}
