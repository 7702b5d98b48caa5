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
