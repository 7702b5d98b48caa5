//! Checks after parsing: names, arities, scopes, duplicates, requirements.

use crate::ast::{Domain, Problem};
use crate::diagnostic::Diagnostics;

/// Check a parsed domain on its own. Errors make the domain unusable; warnings do not.
pub fn check_domain(domain: &Domain) -> Diagnostics {
    let _ = domain;
    Diagnostics::new()
}

/// Check a parsed problem against its (checked) domain.
pub fn check_problem(domain: &Domain, problem: &Problem) -> Diagnostics {
    let _ = (domain, problem);
    Diagnostics::new()
}
