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
