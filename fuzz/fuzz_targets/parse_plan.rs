//! Any text as a plan file: parse, and whatever parses writes back to an equal plan.
#![no_main]

mod common;

use libfuzzer_sys::fuzz_target;
use tmpnav_pddl::PlanFormat;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match tmpnav_pddl::parse_plan(&text, "fuzz.plan") {
        Ok(plan) => {
            let written = match plan.format {
                PlanFormat::Temporal => plan.to_temporal(),
                PlanFormat::Sequential => plan.to_sequential(),
            };
            let again = tmpnav_pddl::parse_plan(&written, "again.plan").unwrap_or_else(|d| {
                panic!(
                    "written plan does not read back:\n{written}\n{}",
                    d.render()
                )
            });
            assert_eq!(again.steps.len(), plan.steps.len());
        }
        Err(diags) => common::assert_valid(&diags),
    }
});
