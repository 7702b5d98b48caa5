//! Any text as a domain: parse, check, never panic, diagnostics inside the file.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match tmpnav_pddl::parse_domain(&text, "fuzz.pddl") {
        Ok(domain) => common::assert_valid(&tmpnav_pddl::check_domain(&domain)),
        Err(diags) => common::assert_valid(&diags),
    }
});
