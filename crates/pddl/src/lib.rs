//! PDDL 2.1 reader for tmpnav.
//!
//! Owns: the S-expression reader (a byte span on every node), the domain, problem and
//! plan-file ASTs, the checks that run after parsing, and the diagnostics they produce.
//! It knows nothing of grounding or search (that is `tmpnav-task`).
