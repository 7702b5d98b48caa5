//! PDDL 2.1 reader for tmpnav.
//!
//! Owns: the S-expression reader (a byte span on every node), the domain, problem and
//! plan-file ASTs, the checks that run after parsing, and the diagnostics they produce.
//! It knows nothing of grounding or search (that is `tmpnav-task`).
//!
//! ```
//! let domain = tmpnav_pddl::parse_domain(
//!     "(define (domain d) (:predicates (p)) (:action a :effect (p)))",
//!     "d.pddl",
//! )
//! .unwrap();
//! assert_eq!(domain.actions[0].name.as_str(), "a");
//! assert!(!tmpnav_pddl::check_domain(&domain).has_errors());
//! ```
//!
//! The AST is described in [`ast`]; diagnostics in [`diagnostic`].

pub mod ast;
pub mod check;
pub mod diagnostic;
mod parse;
pub mod plan;
pub mod sexpr;
pub mod source;

pub use ast::*;
pub use check::{check_domain, check_problem};
pub use diagnostic::{Diagnostic, DiagnosticRecord, Diagnostics, Severity};
pub use parse::{parse_domain, parse_domain_file, parse_problem, parse_problem_file};
pub use plan::{Plan, PlanFormat, PlanStep, parse_plan, parse_plan_file};
pub use source::{LineColumn, SourceFile, Span};
