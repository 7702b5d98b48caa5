//! Unit tests' access to the IPC-2002 instances of `crates/pddl/tests/corpus`, grounded.

use crate::task::Task;

/// Instance `instance` (e.g. `instance-4`) of the corpus domain directory `dir` (e.g.
/// `ipc-2002/rovers-numeric-automatic`), parsed and grounded; panics on a missing or
/// broken file (a test fixture, not user data).
pub(crate) fn grounded(dir: &str, instance: &str) -> Task {
    let corpus = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../pddl/tests/corpus");
    let read = |file: &str| {
        std::fs::read_to_string(corpus.join(dir).join(file))
            .unwrap_or_else(|e| panic!("{dir}/{file}: {e}"))
    };
    let domain = tmpnav_pddl::parse_domain(&read("domain.pddl"), "domain.pddl")
        .unwrap_or_else(|e| panic!("{dir}: {e:?}"));
    let problem = tmpnav_pddl::parse_problem(&read(&format!("{instance}.pddl")), "problem.pddl")
        .unwrap_or_else(|e| panic!("{dir}/{instance}: {e:?}"));
    crate::ground::ground(&domain, &problem, None).unwrap_or_else(|e| panic!("{dir}: {e}"))
}

/// The states of `walks` seeded random walks of up to `length` steps from `task`'s initial
/// state (each state before its step; a walk stops where no operator applies), in order.
/// The walks step by [`Task::apply`]; the next operator is drawn by xorshift from `seed`.
pub(crate) fn random_walk_states(
    task: &Task,
    walks: usize,
    length: usize,
    seed: u64,
) -> Vec<crate::task::State> {
    let mut seed = seed;
    let mut states = Vec::new();
    for _walk in 0..walks {
        let mut state = task.init.clone();
        for _step in 0..length {
            states.push(state.clone());
            let mut next: Vec<crate::task::State> = task
                .operators
                .iter()
                .filter_map(|op| task.apply(op, &state, None).ok())
                .map(|t| t.state)
                .collect();
            if next.is_empty() {
                break;
            }
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            state = next.swap_remove((seed % next.len() as u64) as usize);
        }
    }
    states
}
