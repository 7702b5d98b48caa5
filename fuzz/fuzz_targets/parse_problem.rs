//! Any text as a problem of the office domain: parse, check, never panic.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

static OFFICE: OnceLock<tmpnav_pddl::Domain> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let domain = OFFICE.get_or_init(|| {
        tmpnav_pddl::parse_domain(include_str!("../../domains/office.pddl"), "office.pddl")
            .unwrap_or_else(|d| panic!("the office domain must parse:\n{}", d.render()))
    });
    let text = String::from_utf8_lossy(data);
    match tmpnav_pddl::parse_problem(&text, "fuzz.pddl") {
        Ok(problem) => common::assert_valid(&tmpnav_pddl::check_problem(domain, &problem)),
        Err(diags) => common::assert_valid(&diags),
    }
});
