//! The successor generator: which operators' start conditions hold in a state.

use crate::task::{OpId, State, Task};

/// Finds the operators whose start conditions hold without testing every operator: each
/// operator is filed under one fact its start condition needs (a conjunct), and only the
/// operators filed under facts of the state, and those needing no fact, are tested.
pub(super) struct SuccessorGenerator {
    by_fact: Vec<Vec<OpId>>,
    always: Vec<OpId>,
}

impl SuccessorGenerator {
    pub(super) fn new(task: &Task) -> Self {
        let mut by_fact = vec![Vec::new(); task.facts.len()];
        let mut always = Vec::new();
        for (id, op) in task.operators.iter().enumerate() {
            let mut needed = Vec::new();
            op.pre_start.relaxed_facts(&mut needed);
            match needed.first() {
                Some(&f) => by_fact[f].push(id),
                None => always.push(id),
            }
        }
        SuccessorGenerator { by_fact, always }
    }

    pub(super) fn applicable(&self, task: &Task, state: &State, out: &mut Vec<OpId>) {
        out.clear();
        out.extend_from_slice(&self.always);
        for f in state.facts() {
            out.extend_from_slice(&self.by_fact[f]);
        }
        // Operator order decides ties between equal successors: keep it the task's order.
        out.sort_unstable();
        out.retain(|&o| task.operators[o].pre_start.holds(state, 0.0));
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    /// The generator against testing every operator, on the states of random walks through
    /// IPC-2002 tasks (numeric and temporal: comparisons, negative conditions).
    #[test]
    fn the_generator_finds_exactly_the_operators_whose_start_condition_holds() {
        for (dir, instance) in [
            ("ipc-2002/depots-numeric-automatic", "instance-4"),
            ("ipc-2002/satellite-time-automatic", "instance-5"),
            ("ipc-2002/rovers-numeric-automatic", "instance-4"),
            ("ipc-2002/zenotravel-time-automatic", "instance-4"),
        ] {
            let task = crate::corpus_tasks::grounded(dir, instance);
            let generator = SuccessorGenerator::new(&task);
            let states = crate::corpus_tasks::walk_states(&task, 0x9e37_79b9_7f4a_7c15, 20, 30);
            let mut out = Vec::new();
            for state in &states {
                let all: Vec<OpId> = (0..task.operators.len())
                    .filter(|&o| task.operators[o].pre_start.holds(state, 0.0))
                    .collect();
                generator.applicable(&task, state, &mut out);
                assert_eq!(out, all, "{dir} {instance}");
            }
            let checked = states.len();
            assert!(checked > 100, "{dir}: only {checked} states");
        }
    }
}
