//! The C header and the Rust types are one ABI: compile the header with the system C
//! compiler and compare every `sizeof` and `offsetof` with the Rust side.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::mem::{offset_of, size_of};
use std::path::{Path, PathBuf};
use std::process::Command;
use tmpnav_abi::ffi;

fn include_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("include")
}

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tmpnav-abi-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Compile `source` with `cc`, returning the compiler's output on failure.
fn compile(source: &str, out: &Path, extra: &[&str]) -> Result<(), String> {
    let dir = out.parent().unwrap();
    let c_file = dir.join("probe.c");
    std::fs::write(&c_file, source).unwrap();
    let output = Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"])
        .args(extra)
        .arg("-I")
        .arg(include_dir())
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
            free_motion_plan
        ]
    );
    facts
}

#[test]
fn every_size_and_offset_matches_the_c_compiler() {
    let facts = layout_facts();
    let mut source = String::from(
        "#include <stddef.h>\n#include <stdio.h>\n#include \"tmpnav_plugin.h\"\nint main(void) {\n",
    );
    for (expr, _) in &facts {
        source.push_str(&format!("    printf(\"%zu\\n\", (size_t){expr});\n"));
    }
    source.push_str("    return 0;\n}\n");
    let dir = scratch_dir("layout");
    let exe = dir.join("probe");
    compile(&source, &exe, &[]).unwrap();
    let output = Command::new(&exe).output().unwrap();
    assert!(output.status.success());
    let c_values: Vec<usize> = String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .map(|line| line.parse().unwrap())
        .collect();
    assert_eq!(c_values.len(), facts.len());
    let mismatches: Vec<String> = facts
        .iter()
        .zip(&c_values)
        .filter(|((_, rust), c)| rust != *c)
        .map(|((expr, rust), c)| format!("{expr}: C {c}, Rust {rust}"))
        .collect();
    assert!(mismatches.is_empty(), "layout mismatches:\n{mismatches:#?}");
    std::fs::remove_dir_all(dir).ok();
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
        NULL, NULL, NULL };\n\
        int main(void) {\n\
        printf(\"%u %u %u %u %u %u %u %u\\n\", table.size_of_table, table.size_of_param,\n\
        table.size_of_buffer, table.size_of_fluents, table.size_of_call,\n\
        table.size_of_answer, table.size_of_waypoint, table.size_of_motion_plan);\n\
        return 0;\n}\n";
    compile(source, &exe, &[]).unwrap();
    let output = String::from_utf8(Command::new(&exe).output().unwrap().stdout).unwrap();
    let expected: Vec<String> = ffi::PluginTable::expected_sizes()
        .iter()
        .map(|(_, size)| size.to_string())
        .collect();
    assert_eq!(output.trim(), expected.join(" "));
    std::fs::remove_dir_all(dir).ok();
}
