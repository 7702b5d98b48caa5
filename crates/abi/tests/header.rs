//! The C header and the Rust types are one ABI: compile the header with the system C
//! compiler and compare every `sizeof` and `offsetof` with the Rust side; the copy of
//! the 1.0 header (`tests/fixtures/tmpnav_plugin_1_0.h`, taken before 1.1 was written)
//! with the frozen 1.0 table `ffi::v1_0`, whose fields are the first fields of 1.1's; and
//! the copy of the 1.1 header (`tests/fixtures/tmpnav_plugin_1_1.h`, taken before 1.2 was
//! written) with the frozen 1.1 table `ffi::v1_1`, whose fields are the first of 1.2's;
//! and the copy of the 1.2 header (`tests/fixtures/tmpnav_plugin_1_2.h`, taken before 1.3
//! was written) with the frozen 1.2 table `ffi::v1_2`, whose fields are the first of
//! 1.3's; and the copy of the 1.3 header (`tests/fixtures/tmpnav_plugin_1_3.h`, taken
//! before 1.4 was written) with the frozen 1.3 table `ffi::v1_3`, whose fields are the
//! first of 1.4's.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::mem::{offset_of, size_of};
use std::path::{Path, PathBuf};
use std::process::Command;
use tmpnav_abi::ffi;

fn include_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("include")
}

/// A directory holding the 1.0 header under the name `tmpnav_plugin.h`.
fn include_dir_1_0(scratch: &Path) -> PathBuf {
    include_dir_old(scratch, "1_0")
}

/// A directory holding the header fixture `tmpnav_plugin_<version>.h` under the name
/// `tmpnav_plugin.h`.
fn include_dir_old(scratch: &Path, version: &str) -> PathBuf {
    let dir = scratch.join(format!("include-{version}"));
    std::fs::create_dir_all(&dir).unwrap();
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("tests/fixtures/tmpnav_plugin_{version}.h"));
    std::fs::copy(fixture, dir.join("tmpnav_plugin.h")).unwrap();
    dir
}

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tmpnav-abi-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Compile `source` with `cc` against the current header, returning the compiler's
/// output on failure.
fn compile(source: &str, out: &Path, extra: &[&str]) -> Result<(), String> {
    compile_with(&include_dir(), source, out, extra)
}

/// Compile `source` with `cc` against the header in `include`.
fn compile_with(include: &Path, source: &str, out: &Path, extra: &[&str]) -> Result<(), String> {
    let dir = out.parent().unwrap();
    let c_file = dir.join("probe.c");
    std::fs::write(&c_file, source).unwrap();
    let output = Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"])
        .args(extra)
        .arg("-I")
        .arg(include)
        .arg(&c_file)
        .arg("-o")
        .arg(out)
        .output()
        .expect("a C compiler `cc` on PATH");
    if output.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&output.stderr).into_owned())
    }
}

/// `(C expression, Rust value)` for every size and offset of the ABI.
fn layout_facts() -> Vec<(String, usize)> {
    let mut facts = Vec::new();
    macro_rules! sized {
        ($c:literal, $rust:ty, [$($field:ident),* $(,)?]) => {
            facts.push((format!("sizeof({})", $c), size_of::<$rust>()));
            $(facts.push((
                format!("offsetof({}, {})", $c, stringify!($field)),
                offset_of!($rust, $field),
            ));)*
        };
    }
    sized!("tmpnav_param", ffi::Param, [key, value]);
    sized!("tmpnav_buffer", ffi::Buffer, [data, len]);
    sized!(
        "tmpnav_fluents",
        ffi::Fluents,
        [indirect, n_indirect, trigger]
    );
    sized!(
        "tmpnav_call",
        ffi::Call,
        [
            action,
            args,
            n_args,
            trigger_args,
            n_trigger_args,
            state,
            state_len,
            is_heuristic
        ]
    );
    sized!(
        "tmpnav_answer",
        ffi::Answer,
        [values, n_values, state, feasible]
    );
    sized!("tmpnav_waypoint", ffi::Waypoint, [pose, covariance, node]);
    sized!(
        "tmpnav_motion_plan",
        ffi::MotionPlan,
        [instantiation, waypoints, n_waypoints]
    );
    sized!(
        "tmpnav_plugin_table",
        ffi::PluginTable,
        [
            abi_major,
            abi_minor,
            size_of_table,
            size_of_param,
            size_of_buffer,
            size_of_fluents,
            size_of_call,
            size_of_answer,
            size_of_waypoint,
            size_of_motion_plan,
            flags,
            reserved,
            name,
            version,
            description,
            create,
            destroy,
            fluents,
            initial_state,
            evaluate,
            lower_bound,
            dominates,
            state_key,
            motion_plan,
            free_buffer,
            free_error,
            free_motion_plan,
            size_of_request,
            size_of_alternative,
            size_of_answer_set,
            reserved_1_1,
            evaluate_alternatives,
            free_answer_set,
            dominance_key,
            size_of_step,
            size_of_step_set,
            evaluate_steps,
            free_step_set,
            size_of_bound,
            reserved_1_3,
            dominance_bounds,
            size_of_step_family,
            reserved_1_4,
            evaluate_step_family,
            free_step_family
        ]
    );
    sized!(
        "tmpnav_request",
        ffi::Request,
        [cost_weights, n_weights, floor, ceiling, want_motion_plans]
    );
    sized!(
        "tmpnav_alternative",
        ffi::Alternative,
        [values, n_values, state, motion_plan, feasible]
    );
    sized!(
        "tmpnav_answer_set",
        ffi::AnswerSet,
        [
            alternatives,
            n_alternatives,
            omitted_bound,
            complete,
            plugin_data
        ]
    );
    sized!(
        "tmpnav_step",
        ffi::Step,
        [outcome, remaining_bound, finished]
    );
    sized!(
        "tmpnav_step_set",
        ffi::StepSet,
        [steps, n_steps, stepwise, plugin_data]
    );
    sized!(
        "tmpnav_step_family",
        ffi::StepFamily,
        [
            walks,
            n_walks,
            bounds,
            n_bounds,
            finished,
            n_finished,
            finished_counts,
            n_counts,
            stepwise,
            plugin_data
        ]
    );
    facts
}

/// The facts of [`layout_facts`] about the structs named in `names` (not the table).
fn struct_facts(names: &[&str]) -> Vec<(String, usize)> {
    layout_facts()
        .into_iter()
        .filter(|(expr, _)| {
            let struct_name = expr
                .trim_start_matches("sizeof(")
                .trim_start_matches("offsetof(")
                .split([',', ')'])
                .next()
                .unwrap_or_default();
            names.contains(&struct_name)
        })
        .collect()
}

/// The structs of ABI 1.0 besides the table.
const STRUCTS_1_0: [&str; 7] = [
    "tmpnav_param",
    "tmpnav_buffer",
    "tmpnav_fluents",
    "tmpnav_call",
    "tmpnav_answer",
    "tmpnav_waypoint",
    "tmpnav_motion_plan",
];

/// `(C expression, Rust value)` for every size and offset of the 1.3 table, and of the
/// structs 1.3 declares (unchanged in 1.4, so compared with the current Rust types).
fn layout_facts_1_3() -> Vec<(String, usize)> {
    let mut facts = Vec::new();
    macro_rules! table {
        ([$($field:ident),* $(,)?]) => {
            facts.push((
                "sizeof(tmpnav_plugin_table)".to_owned(),
                size_of::<ffi::v1_3::PluginTable>(),
            ));
            $(facts.push((
                format!("offsetof(tmpnav_plugin_table, {})", stringify!($field)),
                offset_of!(ffi::v1_3::PluginTable, $field),
            ));)*
        };
    }
    table!([
        abi_major,
        abi_minor,
        size_of_table,
        size_of_param,
        size_of_buffer,
        size_of_fluents,
        size_of_call,
        size_of_answer,
        size_of_waypoint,
        size_of_motion_plan,
        flags,
        reserved,
        name,
        version,
        description,
        create,
        destroy,
        fluents,
        initial_state,
        evaluate,
        lower_bound,
        dominates,
        state_key,
        motion_plan,
        free_buffer,
        free_error,
        free_motion_plan,
        size_of_request,
        size_of_alternative,
        size_of_answer_set,
        reserved_1_1,
        evaluate_alternatives,
        free_answer_set,
        dominance_key,
        size_of_step,
        size_of_step_set,
        evaluate_steps,
        free_step_set,
        size_of_bound,
        reserved_1_3,
        dominance_bounds
    ]);
    let mut structs = STRUCTS_1_0.to_vec();
    structs.extend([
        "tmpnav_request",
        "tmpnav_alternative",
        "tmpnav_answer_set",
        "tmpnav_step",
        "tmpnav_step_set",
    ]);
    facts.extend(struct_facts(&structs));
    facts
}

/// `(C expression, Rust value)` for every size and offset of the 1.2 table, and of the
/// structs 1.2 declares (unchanged in 1.3, so compared with the current Rust types).
fn layout_facts_1_2() -> Vec<(String, usize)> {
    let mut facts = Vec::new();
    macro_rules! table {
        ([$($field:ident),* $(,)?]) => {
            facts.push((
                "sizeof(tmpnav_plugin_table)".to_owned(),
                size_of::<ffi::v1_2::PluginTable>(),
            ));
            $(facts.push((
                format!("offsetof(tmpnav_plugin_table, {})", stringify!($field)),
                offset_of!(ffi::v1_2::PluginTable, $field),
            ));)*
        };
    }
    table!([
        abi_major,
        abi_minor,
        size_of_table,
        size_of_param,
        size_of_buffer,
        size_of_fluents,
        size_of_call,
        size_of_answer,
        size_of_waypoint,
        size_of_motion_plan,
        flags,
        reserved,
        name,
        version,
        description,
        create,
        destroy,
        fluents,
        initial_state,
        evaluate,
        lower_bound,
        dominates,
        state_key,
        motion_plan,
        free_buffer,
        free_error,
        free_motion_plan,
        size_of_request,
        size_of_alternative,
        size_of_answer_set,
        reserved_1_1,
        evaluate_alternatives,
        free_answer_set,
        dominance_key,
        size_of_step,
        size_of_step_set,
        evaluate_steps,
        free_step_set
    ]);
    let mut structs = STRUCTS_1_0.to_vec();
    structs.extend([
        "tmpnav_request",
        "tmpnav_alternative",
        "tmpnav_answer_set",
        "tmpnav_step",
        "tmpnav_step_set",
    ]);
    facts.extend(struct_facts(&structs));
    facts
}

/// `(C expression, Rust value)` for every size and offset of the 1.1 table, and of the
/// structs 1.1 declares (unchanged in 1.2, so compared with the current Rust types).
fn layout_facts_1_1() -> Vec<(String, usize)> {
    let mut facts = Vec::new();
    macro_rules! table {
        ([$($field:ident),* $(,)?]) => {
            facts.push((
                "sizeof(tmpnav_plugin_table)".to_owned(),
                size_of::<ffi::v1_1::PluginTable>(),
            ));
            $(facts.push((
                format!("offsetof(tmpnav_plugin_table, {})", stringify!($field)),
                offset_of!(ffi::v1_1::PluginTable, $field),
            ));)*
        };
    }
    table!([
        abi_major,
        abi_minor,
        size_of_table,
        size_of_param,
        size_of_buffer,
        size_of_fluents,
        size_of_call,
        size_of_answer,
        size_of_waypoint,
        size_of_motion_plan,
        flags,
        reserved,
        name,
        version,
        description,
        create,
        destroy,
        fluents,
        initial_state,
        evaluate,
        lower_bound,
        dominates,
        state_key,
        motion_plan,
        free_buffer,
        free_error,
        free_motion_plan,
        size_of_request,
        size_of_alternative,
        size_of_answer_set,
        reserved_1_1,
        evaluate_alternatives,
        free_answer_set,
        dominance_key
    ]);
    let mut structs = STRUCTS_1_0.to_vec();
    structs.extend(["tmpnav_request", "tmpnav_alternative", "tmpnav_answer_set"]);
    facts.extend(struct_facts(&structs));
    facts
}

/// `(C expression, Rust value)` for every size and offset of the 1.0 table.
fn layout_facts_1_0() -> Vec<(String, usize)> {
    let mut facts = Vec::new();
    macro_rules! table {
        ([$($field:ident),* $(,)?]) => {
            facts.push((
                "sizeof(tmpnav_plugin_table)".to_owned(),
                size_of::<ffi::v1_0::PluginTable>(),
            ));
            $(facts.push((
                format!("offsetof(tmpnav_plugin_table, {})", stringify!($field)),
                offset_of!(ffi::v1_0::PluginTable, $field),
            ));)*
        };
    }
    table!([
        abi_major,
        abi_minor,
        size_of_table,
        size_of_param,
        size_of_buffer,
        size_of_fluents,
        size_of_call,
        size_of_answer,
        size_of_waypoint,
        size_of_motion_plan,
        flags,
        reserved,
        name,
        version,
        description,
        create,
        destroy,
        fluents,
        initial_state,
        evaluate,
        lower_bound,
        dominates,
        state_key,
        motion_plan,
        free_buffer,
        free_error,
        free_motion_plan
    ]);
    // The structs 1.0 declares did not change in 1.1 or 1.2: the 1.0 header must agree
    // with the current Rust types on every one of them.
    facts.extend(struct_facts(&STRUCTS_1_0));
    facts
}

/// Compile a probe printing every fact's C value against the header in `include`, and
/// list the facts whose C and Rust values differ.
fn mismatches(include: &Path, facts: &[(String, usize)], name: &str) -> Vec<String> {
    let mut source = String::from(
        "#include <stddef.h>\n#include <stdio.h>\n#include \"tmpnav_plugin.h\"\nint main(void) {\n",
    );
    for (expr, _) in facts {
        source.push_str(&format!("    printf(\"%zu\\n\", (size_t){expr});\n"));
    }
    source.push_str("    return 0;\n}\n");
    let dir = scratch_dir(name);
    let exe = dir.join("probe");
    compile_with(include, &source, &exe, &[]).unwrap();
    let output = Command::new(&exe).output().unwrap();
    assert!(output.status.success());
    let c_values: Vec<usize> = String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .map(|line| line.parse().unwrap())
        .collect();
    assert_eq!(c_values.len(), facts.len());
    std::fs::remove_dir_all(dir).ok();
    facts
        .iter()
        .zip(&c_values)
        .filter(|((_, rust), c)| rust != *c)
        .map(|((expr, rust), c)| format!("{expr}: C {c}, Rust {rust}"))
        .collect()
}

#[test]
fn the_1_0_header_matches_the_frozen_1_0_table_and_the_unchanged_structs() {
    let scratch = scratch_dir("layout-1.0");
    let include = include_dir_1_0(&scratch);
    let facts = layout_facts_1_0();
    // The table and all seven 1.0 structs, each with its size and every field.
    assert_eq!(facts.len(), 28 + 3 + 3 + 4 + 9 + 5 + 4 + 4);
    let wrong = mismatches(&include, &facts, "probe-1.0");
    assert!(wrong.is_empty(), "1.0 layout mismatches:\n{wrong:#?}");
    std::fs::remove_dir_all(scratch).ok();
}

#[test]
fn the_1_1_header_matches_the_frozen_1_1_table_and_the_unchanged_structs() {
    let scratch = scratch_dir("layout-1.1");
    let include = include_dir_old(&scratch, "1_1");
    let facts = layout_facts_1_1();
    // The table (34 fields) and all ten 1.1 structs, each with its size and every field.
    assert_eq!(facts.len(), 35 + 3 + 3 + 4 + 9 + 5 + 4 + 4 + 6 + 6 + 6);
    let wrong = mismatches(&include, &facts, "probe-1.1");
    assert!(wrong.is_empty(), "1.1 layout mismatches:\n{wrong:#?}");
    std::fs::remove_dir_all(scratch).ok();
}

#[test]
fn the_1_1_header_says_minor_1_and_fills_the_1_1_sizes() {
    let scratch = scratch_dir("macro-1.1");
    let include = include_dir_old(&scratch, "1_1");
    let exe = scratch.join("probe");
    let source = "#include <stdio.h>\n#include \"tmpnav_plugin.h\"\n\
        static const tmpnav_plugin_table table = { TMPNAV_PLUGIN_TABLE_HEADER, 0u, 0u,\n\
        \"probe\", \"0\", \"probe\", NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL,\n\
        NULL, NULL, NULL, TMPNAV_PLUGIN_TABLE_SIZES_1_1, NULL, NULL, NULL };\n\
        int main(void) {\n\
        printf(\"%u %u %u %u %u %u %u %u %u %u %u %u %u\\n\", table.abi_minor,\n\
        table.size_of_table, table.size_of_param,\n\
        table.size_of_buffer, table.size_of_fluents, table.size_of_call,\n\
        table.size_of_answer, table.size_of_waypoint, table.size_of_motion_plan,\n\
        table.size_of_request, table.size_of_alternative, table.size_of_answer_set,\n\
        table.reserved_1_1);\n\
        return 0;\n}\n";
    compile_with(&include, source, &exe, &[]).unwrap();
    let output = String::from_utf8(Command::new(&exe).output().unwrap().stdout).unwrap();
    let mut expected = vec![ffi::v1_1::ABI_MINOR.to_string()];
    expected.extend(
        ffi::v1_1::PluginTable::expected_sizes()
            .iter()
            .map(|(_, size)| size.to_string()),
    );
    expected.push("0".to_owned());
    assert_eq!(output.trim(), expected.join(" "));
    std::fs::remove_dir_all(scratch).ok();
}

#[test]
fn the_1_2_header_matches_the_frozen_1_2_table_and_the_unchanged_structs() {
    let scratch = scratch_dir("layout-1.2");
    let include = include_dir_old(&scratch, "1_2");
    let facts = layout_facts_1_2();
    // The table (38 fields) and all twelve 1.2 structs, each with its size and every field.
    assert_eq!(
        facts.len(),
        39 + 3 + 3 + 4 + 9 + 5 + 4 + 4 + 6 + 6 + 6 + 4 + 5
    );
    let wrong = mismatches(&include, &facts, "probe-1.2");
    assert!(wrong.is_empty(), "1.2 layout mismatches:\n{wrong:#?}");
    std::fs::remove_dir_all(scratch).ok();
}

#[test]
fn the_1_2_header_says_minor_2_and_fills_the_1_2_sizes() {
    let scratch = scratch_dir("macro-1.2");
    let include = include_dir_old(&scratch, "1_2");
    let exe = scratch.join("probe");
    let source = "#include <stdio.h>\n#include \"tmpnav_plugin.h\"\n\
        static const tmpnav_plugin_table table = { TMPNAV_PLUGIN_TABLE_HEADER, 0u, 0u,\n\
        \"probe\", \"0\", \"probe\", NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL,\n\
        NULL, NULL, NULL, TMPNAV_PLUGIN_TABLE_SIZES_1_1, NULL, NULL, NULL,\n\
        TMPNAV_PLUGIN_TABLE_SIZES_1_2, NULL, NULL };\n\
        int main(void) {\n\
        printf(\"%u %u %u %u %u %u %u %u %u %u %u %u %u %u\\n\", table.abi_minor,\n\
        table.size_of_table, table.size_of_param,\n\
        table.size_of_buffer, table.size_of_fluents, table.size_of_call,\n\
        table.size_of_answer, table.size_of_waypoint, table.size_of_motion_plan,\n\
        table.size_of_request, table.size_of_alternative, table.size_of_answer_set,\n\
        table.size_of_step, table.size_of_step_set);\n\
        return 0;\n}\n";
    compile_with(&include, source, &exe, &[]).unwrap();
    let output = String::from_utf8(Command::new(&exe).output().unwrap().stdout).unwrap();
    let mut expected = vec![ffi::v1_2::ABI_MINOR.to_string()];
    expected.extend(
        ffi::v1_2::PluginTable::expected_sizes()
            .iter()
            .map(|(_, size)| size.to_string()),
    );
    assert_eq!(output.trim(), expected.join(" "));
    std::fs::remove_dir_all(scratch).ok();
}

#[test]
fn the_1_3_header_matches_the_frozen_1_3_table_and_the_unchanged_structs() {
    let scratch = scratch_dir("layout-1.3");
    let include = include_dir_old(&scratch, "1_3");
    let facts = layout_facts_1_3();
    // The table (41 fields) and all twelve 1.3 structs, each with its size and every field.
    assert_eq!(
        facts.len(),
        42 + 3 + 3 + 4 + 9 + 5 + 4 + 4 + 6 + 6 + 6 + 4 + 5
    );
    let wrong = mismatches(&include, &facts, "probe-1.3");
    assert!(wrong.is_empty(), "1.3 layout mismatches:\n{wrong:#?}");
    std::fs::remove_dir_all(scratch).ok();
}

#[test]
fn the_1_3_header_says_minor_3_and_fills_the_1_3_sizes() {
    let scratch = scratch_dir("macro-1.3");
    let include = include_dir_old(&scratch, "1_3");
    let exe = scratch.join("probe");
    let source = "#include <stdio.h>\n#include \"tmpnav_plugin.h\"\n\
        static const tmpnav_plugin_table table = { TMPNAV_PLUGIN_TABLE_HEADER, 0u, 0u,\n\
        \"probe\", \"0\", \"probe\", NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL,\n\
        NULL, NULL, NULL, TMPNAV_PLUGIN_TABLE_SIZES_1_1, NULL, NULL, NULL,\n\
        TMPNAV_PLUGIN_TABLE_SIZES_1_2, NULL, NULL, TMPNAV_PLUGIN_TABLE_SIZES_1_3, NULL };\n\
        int main(void) {\n\
        printf(\"%u %u %u %u %u %u %u %u %u %u %u %u %u %u %u\\n\", table.abi_minor,\n\
        table.size_of_table, table.size_of_param,\n\
        table.size_of_buffer, table.size_of_fluents, table.size_of_call,\n\
        table.size_of_answer, table.size_of_waypoint, table.size_of_motion_plan,\n\
        table.size_of_request, table.size_of_alternative, table.size_of_answer_set,\n\
        table.size_of_step, table.size_of_step_set, table.size_of_bound);\n\
        return 0;\n}\n";
    compile_with(&include, source, &exe, &[]).unwrap();
    let output = String::from_utf8(Command::new(&exe).output().unwrap().stdout).unwrap();
    let mut expected = vec![ffi::v1_3::ABI_MINOR.to_string()];
    expected.extend(
        ffi::v1_3::PluginTable::expected_sizes()
            .iter()
            .map(|(_, size)| size.to_string()),
    );
    assert_eq!(output.trim(), expected.join(" "));
    std::fs::remove_dir_all(scratch).ok();
}

#[test]
fn the_1_4_table_starts_with_the_1_3_table() {
    use ffi::PluginTable as New;
    use ffi::v1_3::PluginTable as Old;
    assert!(size_of::<New>() > size_of::<Old>());
    assert_eq!(offset_of!(New, size_of_step_family), size_of::<Old>());
    for (old, new) in [
        (offset_of!(Old, abi_major), offset_of!(New, abi_major)),
        (
            offset_of!(Old, size_of_table),
            offset_of!(New, size_of_table),
        ),
        (offset_of!(Old, evaluate), offset_of!(New, evaluate)),
        (
            offset_of!(Old, evaluate_steps),
            offset_of!(New, evaluate_steps),
        ),
        (
            offset_of!(Old, size_of_bound),
            offset_of!(New, size_of_bound),
        ),
        (
            offset_of!(Old, dominance_bounds),
            offset_of!(New, dominance_bounds),
        ),
    ] {
        assert_eq!(old, new);
    }
    let sizes_1_3 = Old::expected_sizes();
    let sizes_1_4 = New::expected_sizes();
    assert_eq!(sizes_1_3[1..], sizes_1_4[1..14]);
    assert_ne!(sizes_1_3[0], sizes_1_4[0]);
}

#[test]
fn the_1_3_table_starts_with_the_1_2_table() {
    use ffi::v1_2::PluginTable as Old;
    use ffi::v1_3::PluginTable as New;
    assert!(size_of::<New>() > size_of::<Old>());
    assert_eq!(offset_of!(New, size_of_bound), size_of::<Old>());
    for (old, new) in [
        (offset_of!(Old, abi_major), offset_of!(New, abi_major)),
        (
            offset_of!(Old, size_of_table),
            offset_of!(New, size_of_table),
        ),
        (offset_of!(Old, evaluate), offset_of!(New, evaluate)),
        (
            offset_of!(Old, dominance_key),
            offset_of!(New, dominance_key),
        ),
        (offset_of!(Old, size_of_step), offset_of!(New, size_of_step)),
        (
            offset_of!(Old, evaluate_steps),
            offset_of!(New, evaluate_steps),
        ),
        (
            offset_of!(Old, free_step_set),
            offset_of!(New, free_step_set),
        ),
    ] {
        assert_eq!(old, new);
    }
    let sizes_1_2 = Old::expected_sizes();
    let sizes_1_3 = New::expected_sizes();
    assert_eq!(sizes_1_2[1..], sizes_1_3[1..13]);
    assert_ne!(sizes_1_2[0], sizes_1_3[0]);
}

#[test]
fn the_1_2_table_starts_with_the_1_1_table() {
    use ffi::v1_1::PluginTable as Old;
    use ffi::v1_2::PluginTable as New;
    assert!(size_of::<New>() > size_of::<Old>());
    assert_eq!(offset_of!(New, size_of_step), size_of::<Old>());
    for (old, new) in [
        (offset_of!(Old, abi_major), offset_of!(New, abi_major)),
        (
            offset_of!(Old, size_of_table),
            offset_of!(New, size_of_table),
        ),
        (offset_of!(Old, evaluate), offset_of!(New, evaluate)),
        (
            offset_of!(Old, free_motion_plan),
            offset_of!(New, free_motion_plan),
        ),
        (
            offset_of!(Old, size_of_request),
            offset_of!(New, size_of_request),
        ),
        (
            offset_of!(Old, evaluate_alternatives),
            offset_of!(New, evaluate_alternatives),
        ),
        (
            offset_of!(Old, dominance_key),
            offset_of!(New, dominance_key),
        ),
    ] {
        assert_eq!(old, new);
    }
    let sizes_1_1 = Old::expected_sizes();
    let sizes_1_2 = New::expected_sizes();
    assert_eq!(sizes_1_1[1..], sizes_1_2[1..11]);
    assert_ne!(sizes_1_1[0], sizes_1_2[0]);
}

#[test]
fn the_1_1_table_starts_with_the_1_0_table() {
    use ffi::v1_0::PluginTable as Old;
    use ffi::v1_1::PluginTable as New;
    assert!(size_of::<New>() > size_of::<Old>());
    assert_eq!(offset_of!(New, size_of_request), size_of::<Old>());
    for (old, new) in [
        (offset_of!(Old, abi_major), offset_of!(New, abi_major)),
        (
            offset_of!(Old, size_of_table),
            offset_of!(New, size_of_table),
        ),
        (offset_of!(Old, evaluate), offset_of!(New, evaluate)),
        (offset_of!(Old, motion_plan), offset_of!(New, motion_plan)),
        (
            offset_of!(Old, free_motion_plan),
            offset_of!(New, free_motion_plan),
        ),
    ] {
        assert_eq!(old, new);
    }
    let sizes_1_0 = Old::expected_sizes();
    let sizes_1_1 = New::expected_sizes();
    assert_eq!(sizes_1_0[1..], sizes_1_1[1..8]);
    assert_ne!(sizes_1_0[0], sizes_1_1[0]);
}

#[test]
fn every_size_and_offset_matches_the_c_compiler() {
    let wrong = mismatches(&include_dir(), &layout_facts(), "layout");
    assert!(wrong.is_empty(), "layout mismatches:\n{wrong:#?}");
}

#[test]
fn the_header_compiles_on_its_own_as_strict_c99() {
    let dir = scratch_dir("alone");
    let object = dir.join("alone.o");
    compile("#include \"tmpnav_plugin.h\"\n", &object, &["-c"]).unwrap();
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn the_header_constants_match_the_rust_constants() {
    let dir = scratch_dir("constants");
    let exe = dir.join("probe");
    let source = "#include <stdio.h>\n#include \"tmpnav_plugin.h\"\nint main(void) {\n\
        printf(\"%u %u %s %d %d %u %d %d %d\\n\", TMPNAV_ABI_MAJOR, TMPNAV_ABI_MINOR,\n\
        TMPNAV_PLUGIN_ENTRY_SYMBOL, TMPNAV_OK, TMPNAV_ERROR, TMPNAV_FLAG_THREAD_SAFE,\n\
        TMPNAV_VERDICT_NO, TMPNAV_VERDICT_YES, TMPNAV_VERDICT_UNKNOWN);\n\
        printf(\"%d\\n\", TMPNAV_NO_NODE == UINT64_MAX);\n\
        return 0;\n}\n";
    compile(source, &exe, &[]).unwrap();
    let output = String::from_utf8(Command::new(&exe).output().unwrap().stdout).unwrap();
    let expected = format!(
        "{} {} {} {} {} {} {} {} {}\n{}\n",
        ffi::ABI_MAJOR,
        ffi::ABI_MINOR,
        ffi::ENTRY_SYMBOL,
        ffi::STATUS_OK,
        ffi::STATUS_ERROR,
        ffi::FLAG_THREAD_SAFE,
        ffi::VERDICT_NO,
        ffi::VERDICT_YES,
        ffi::VERDICT_UNKNOWN,
        i32::from(ffi::NO_NODE == u64::MAX),
    );
    assert_eq!(output, expected);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn the_table_header_macro_fills_the_sizes_the_rust_side_expects() {
    let dir = scratch_dir("macro");
    let exe = dir.join("probe");
    let source = "#include <stdio.h>\n#include \"tmpnav_plugin.h\"\n\
        static const tmpnav_plugin_table table = { TMPNAV_PLUGIN_TABLE_HEADER, 0u, 0u,\n\
        \"probe\", \"0\", \"probe\", NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL,\n\
        NULL, NULL, NULL, TMPNAV_PLUGIN_TABLE_SIZES_1_1, NULL, NULL, NULL,\n\
        TMPNAV_PLUGIN_TABLE_SIZES_1_2, NULL, NULL, TMPNAV_PLUGIN_TABLE_SIZES_1_3, NULL,\n\
        TMPNAV_PLUGIN_TABLE_SIZES_1_4, NULL, NULL };\n\
        int main(void) {\n\
        printf(\"%u %u %u %u %u %u %u %u %u %u %u %u %u %u %u %u %u %u\\n\",\n\
        table.size_of_table, table.size_of_param,\n\
        table.size_of_buffer, table.size_of_fluents, table.size_of_call,\n\
        table.size_of_answer, table.size_of_waypoint, table.size_of_motion_plan,\n\
        table.size_of_request, table.size_of_alternative, table.size_of_answer_set,\n\
        table.size_of_step, table.size_of_step_set, table.size_of_bound,\n\
        table.size_of_step_family, table.reserved_1_1, table.reserved_1_3,\n\
        table.reserved_1_4);\n\
        return 0;\n}\n";
    compile(source, &exe, &[]).unwrap();
    let output = String::from_utf8(Command::new(&exe).output().unwrap().stdout).unwrap();
    let mut expected: Vec<String> = ffi::PluginTable::expected_sizes()
        .iter()
        .map(|(_, size)| size.to_string())
        .collect();
    expected.extend(["0", "0", "0"].map(str::to_owned));
    assert_eq!(output.trim(), expected.join(" "));
    std::fs::remove_dir_all(dir).ok();
}
