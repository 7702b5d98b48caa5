//! The validator's state: ground atoms that hold and the values of ground fluents, keyed
//! by name and arguments as written in the problem (lower case).

use std::collections::{HashMap, HashSet};
use std::fmt;
use tmpnav_pddl as pddl;

/// `(predicate arg ...)` or `(function arg ...)` with object arguments, lower case.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GroundAtom {
    /// Predicate or function name.
    pub name: String,
    /// Object names.
    pub args: Vec<String>,
}

impl GroundAtom {
    /// An atom of the problem (its arguments are objects, never variables).
    pub fn of(atom: &pddl::Atom) -> GroundAtom {
        GroundAtom {
            name: atom.predicate.text.clone(),
            args: atom.args.iter().map(|t| t.name().text.clone()).collect(),
        }
    }
}

impl fmt::Display for GroundAtom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.name)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        f.write_str(")")
    }
}

/// What holds at one point of a plan.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LiftedState {
    /// The atoms that hold (closed world: every other atom is false).
    pub facts: HashSet<GroundAtom>,
    /// Defined fluents and their values (a fluent not in the map is undefined).
    pub values: HashMap<GroundAtom, f64>,
}

impl LiftedState {
    /// The problem's initial state (timed initial literals are happenings, not part of it).
    pub fn from_problem(problem: &pddl::Problem) -> LiftedState {
        let mut state = LiftedState::default();
        for element in &problem.init {
            match &element.kind {
                pddl::InitKind::Fact(atom) => {
                    state.facts.insert(GroundAtom::of(atom));
                }
                pddl::InitKind::Value(fluent, value) => {
                    state.values.insert(
                        GroundAtom {
                            name: fluent.function.text.clone(),
                            args: fluent.args.iter().map(|t| t.name().text.clone()).collect(),
                        },
                        *value,
                    );
                }
                pddl::InitKind::Timed { .. } => {}
            }
        }
        state
    }
}
