//! Unit tests' access to the IPC-2002 instances of `crates/pddl/tests/corpus`, grounded.

use crate::task::{State, Task};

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

/// The states of `walks` seeded random walks of at most `steps` steps each from `task`'s
/// initial state (the initial state included; a walk ends early where no operator
/// applies), each step to a uniformly drawn successor (xorshift from `seed`).
pub(crate) fn walk_states(task: &Task, seed: u64, walks: usize, steps: usize) -> Vec<State> {
    let mut seed = seed | 1;
    let mut states = Vec::new();
    for _walk in 0..walks {
        let mut state = task.init.clone();
        for _step in 0..steps {
            states.push(state.clone());
            let next: Vec<State> = task
                .operators
                .iter()
                .filter_map(|o| task.apply(o, &state, None).ok())
                .map(|t| t.state)
                .collect();
            if next.is_empty() {
                break;
            }
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            state = next[(seed % next.len() as u64) as usize].clone();
        }
    }
    states
}
