//! Every load-time refusal, with a deliberately broken plugin and the exact message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{c_fixture, rust_fixture, scratch};
use std::path::Path;
use tmpnav_host::{LoadError, Plugin};

fn refusal(path: &Path) -> String {
    Plugin::load_path(path).unwrap_err().to_string()
}

#[test]
fn a_file_that_is_not_a_shared_object_is_refused() {
    let dir = scratch("not-so");
    let text = dir.join("libtext.so");
    std::fs::write(&text, "this is not a library\n").unwrap();
    assert_eq!(
        refusal(&text),
        format!("{}: not a shared object (no ELF header)", text.display())
    );

    let empty = dir.join("libempty.so");
    std::fs::write(&empty, "").unwrap();
    assert_eq!(
        refusal(&empty),
        format!(
            "{}: not a shared object (the file is empty)",
            empty.display()
        )
    );

    // An object file compiled but not linked with -shared.
    let object = dir.join("libobject.so");
    let status = std::process::Command::new("cc")
        .args(["-c", "-x", "c", "-", "-o"])
        .arg(&object)
        .stdin(std::process::Stdio::piped())
        .spawn()
        .and_then(|mut child| {
            use std::io::Write;
            child.stdin.take().unwrap().write_all(b"int x;\n")?;
            child.wait()
        })
        .unwrap();
    assert!(status.success());
    assert_eq!(
        refusal(&object),
        format!(
            "{}: not a shared object (an ELF relocatable object (.o), not linked with -shared)",
            object.display()
        )
    );

    let missing = dir.join("libmissing.so");
    let message = refusal(&missing);
    assert_eq!(
        message,
        format!(
            "{}: cannot read the plugin: No such file or directory (os error 2)",
            missing.display()
        )
    );
}

#[test]
fn a_library_without_the_entry_symbol_is_refused() {
    let dir = scratch("no-entry");
    let path = c_fixture(&dir, "noentry", &["FAULT_NO_ENTRY"]);
    assert_eq!(
        refusal(&path),
        format!(
            "{}: missing entry symbol `tmpnav_plugin_v1`: not a tmpnav plugin, or the symbol is not exported",
            path.display()
        )
    );
    let v2 = c_fixture(&dir, "v2", &["FAULT_V2_ENTRY"]);
    assert_eq!(
        refusal(&v2),
        format!(
            "{}: missing entry symbol `tmpnav_plugin_v1`: it exports `tmpnav_plugin_v2`, built for \
             ABI 2, which is too new for this tmpnav (ABI 1.4)",
            v2.display()
        )
    );
}

#[test]
fn a_null_table_is_refused() {
    let dir = scratch("null-table");
    let path = c_fixture(&dir, "nulltable", &["FAULT_NULL_TABLE"]);
    assert_eq!(
        refusal(&path),
        format!(
            "{}: `tmpnav_plugin_v1` returned a null table",
            path.display()
        )
    );
}

#[test]
fn an_abi_version_too_old_or_too_new_is_refused() {
    let dir = scratch("versions");
    let old = c_fixture(&dir, "old", &["FAULT_OLD_MAJOR"]);
    assert_eq!(
        refusal(&old),
        format!(
            "{}: ABI version 0.9 is too old: this tmpnav supports ABI 1.0 to 1.4 (rebuild the \
             plugin against the current tmpnav_plugin.h)",
            old.display()
        )
    );
    let new_major = c_fixture(&dir, "newmajor", &["FAULT_NEW_MAJOR"]);
    assert_eq!(
        refusal(&new_major),
        format!(
            "{}: ABI version 2.0 is too new: this tmpnav supports ABI 1.0 to 1.4 (upgrade tmpnav, \
             or build the plugin against ABI 1.4)",
            new_major.display()
        )
    );
    let new_minor = c_fixture(&dir, "newminor", &["FAULT_NEW_MINOR"]);
    assert_eq!(
        refusal(&new_minor),
        format!(
            "{}: ABI version 1.5 is too new: this tmpnav supports ABI 1.0 to 1.4 (upgrade tmpnav, \
             or build the plugin against ABI 1.4)",
            new_minor.display()
        )
    );
    assert!(matches!(
        Plugin::load_path(&new_minor),
        Err(LoadError::AbiTooNew { found: (1, 5), .. })
    ));
}

#[test]
fn a_table_whose_size_is_not_its_minors_is_refused() {
    let dir = scratch("minor-sizes");
    let size_1_0 = std::mem::size_of::<tmpnav_abi::ffi::v1_0::PluginTable>();
    let size_1_1 = std::mem::size_of::<tmpnav_abi::ffi::v1_1::PluginTable>();
    let size_1_2 = std::mem::size_of::<tmpnav_abi::ffi::v1_2::PluginTable>();
    let size_1_3 = std::mem::size_of::<tmpnav_abi::ffi::v1_3::PluginTable>();
    let size_1_4 = std::mem::size_of::<tmpnav_abi::ffi::PluginTable>();
    // A 1.4 table that says 1.0 to 1.3: refused on its size, not read as the older one.
    let as_1_0 = c_fixture(&dir, "as10", &["FAULT_AS_1_0"]);
    assert_eq!(
        refusal(&as_1_0),
        format!(
            "{}: struct size mismatch: sizeof(tmpnav_plugin_table) is {size_1_4} in the plugin, \
             but a table of ABI 1.0, as it declares, is {size_1_0} bytes (the plugin was compiled \
             against a different tmpnav_plugin.h, or its version fields are wrong)",
            as_1_0.display()
        )
    );
    let as_1_1 = c_fixture(&dir, "as11", &["FAULT_AS_1_1"]);
    assert_eq!(
        refusal(&as_1_1),
        format!(
            "{}: struct size mismatch: sizeof(tmpnav_plugin_table) is {size_1_4} in the plugin, \
             but a table of ABI 1.1, as it declares, is {size_1_1} bytes (the plugin was compiled \
             against a different tmpnav_plugin.h, or its version fields are wrong)",
            as_1_1.display()
        )
    );
    let as_1_2 = c_fixture(&dir, "as12", &["FAULT_AS_1_2"]);
    assert_eq!(
        refusal(&as_1_2),
        format!(
            "{}: struct size mismatch: sizeof(tmpnav_plugin_table) is {size_1_4} in the plugin, \
             but a table of ABI 1.2, as it declares, is {size_1_2} bytes (the plugin was compiled \
             against a different tmpnav_plugin.h, or its version fields are wrong)",
            as_1_2.display()
        )
    );
    let as_1_3 = c_fixture(&dir, "as13", &["FAULT_AS_1_3"]);
    assert_eq!(
        refusal(&as_1_3),
        format!(
            "{}: struct size mismatch: sizeof(tmpnav_plugin_table) is {size_1_4} in the plugin, \
             but a table of ABI 1.3, as it declares, is {size_1_3} bytes (the plugin was compiled \
             against a different tmpnav_plugin.h, or its version fields are wrong)",
            as_1_3.display()
        )
    );
    // A 1.4 table that leaves the 1.1 sizes at 0 (a 1.0 source recompiled as is).
    let zero = c_fixture(&dir, "zerosizes", &["FAULT_ZERO_SIZES_1_1"]);
    assert_eq!(
        refusal(&zero),
        format!(
            "{}: the table declares ABI 1.4 but its size field for tmpnav_request is 0: fill the \
             1.1 sizes with TMPNAV_PLUGIN_TABLE_SIZES_1_1 right after free_motion_plan",
            zero.display()
        )
    );
    // A 1.4 table that leaves the 1.2 sizes at 0 (a 1.1 source recompiled as is).
    let zero_1_2 = c_fixture(&dir, "zerosizes12", &["FAULT_ZERO_SIZES_1_2"]);
    assert_eq!(
        refusal(&zero_1_2),
        format!(
            "{}: the table declares ABI 1.4 but its size field for tmpnav_step is 0: fill the \
             1.2 sizes with TMPNAV_PLUGIN_TABLE_SIZES_1_2 right after dominance_key",
            zero_1_2.display()
        )
    );
    // A 1.4 table that leaves the 1.3 size words at 0 (a 1.2 source recompiled as is).
    let zero_1_3 = c_fixture(&dir, "zerosizes13", &["FAULT_ZERO_SIZES_1_3"]);
    assert_eq!(
        refusal(&zero_1_3),
        format!(
            "{}: the table declares ABI 1.4 but its size field for double is 0: fill the \
             1.3 sizes with TMPNAV_PLUGIN_TABLE_SIZES_1_3 right after free_step_set",
            zero_1_3.display()
        )
    );
    // A 1.4 table that leaves the 1.4 size words at 0 (a 1.3 source recompiled as is).
    let zero_1_4 = c_fixture(&dir, "zerosizes14", &["FAULT_ZERO_SIZES_1_4"]);
    assert_eq!(
        refusal(&zero_1_4),
        format!(
            "{}: the table declares ABI 1.4 but its size field for tmpnav_step_family is 0: \
             fill the 1.4 sizes with TMPNAV_PLUGIN_TABLE_SIZES_1_4 right after dominance_bounds",
            zero_1_4.display()
        )
    );
    // evaluate_step_family without free_step_family.
    let no_free_family = c_fixture(&dir, "nofreefamily", &["FAULT_NO_FREE_STEP_FAMILY"]);
    assert_eq!(
        refusal(&no_free_family),
        format!(
            "{}: invalid plugin table: the required entry point `free_step_family (required \
             with evaluate_step_family)` is null",
            no_free_family.display()
        )
    );
    // evaluate_steps without free_step_set.
    let no_free_steps = c_fixture(&dir, "nofreesteps", &["STEPS", "FAULT_NO_FREE_STEP_SET"]);
    assert_eq!(
        refusal(&no_free_steps),
        format!(
            "{}: invalid plugin table: the required entry point `free_step_set (required with \
             evaluate_steps)` is null",
            no_free_steps.display()
        )
    );
    // evaluate_alternatives without free_answer_set.
    let no_free = c_fixture(
        &dir,
        "nofree",
        &["ALTERNATIVES", "FAULT_NO_FREE_ANSWER_SET"],
    );
    assert_eq!(
        refusal(&no_free),
        format!(
            "{}: invalid plugin table: the required entry point `free_answer_set (required with \
             evaluate_alternatives)` is null",
            no_free.display()
        )
    );
    // The same source built against the 1.0 header is a 1.0 table and loads.
    let old = common::c_fixture_1_0(&dir, "old10", &["FAULT_AS_1_0"]);
    assert_eq!(Plugin::load_path(&old).unwrap().info().abi_version, (1, 0));
    // And against the 1.1 header, a 1.1 table, which loads.
    let old = common::c_fixture_1_1(&dir, "old11", &["FAULT_AS_1_1"]);
    assert_eq!(Plugin::load_path(&old).unwrap().info().abi_version, (1, 1));
    // And against the 1.2 header, a 1.2 table, which loads.
    let old = common::c_fixture_1_2(&dir, "old12", &["FAULT_AS_1_2"]);
    assert_eq!(Plugin::load_path(&old).unwrap().info().abi_version, (1, 2));
}

#[test]
fn a_struct_size_mismatch_is_refused() {
    let dir = scratch("sizes");
    let call = c_fixture(&dir, "callsize", &["FAULT_CALL_SIZE"]);
    let expected = std::mem::size_of::<tmpnav_abi::ffi::Call>();
    assert_eq!(
        refusal(&call),
        format!(
            "{}: struct size mismatch: sizeof(tmpnav_call) is {} in the plugin but {expected} in \
             tmpnav (the plugin was compiled against a different tmpnav_plugin.h)",
            call.display(),
            expected - 8
        )
    );
    let table = c_fixture(&dir, "tablesize", &["FAULT_TABLE_SIZE"]);
    let expected = std::mem::size_of::<tmpnav_abi::ffi::PluginTable>();
    assert_eq!(
        refusal(&table),
        format!(
            "{}: struct size mismatch: sizeof(tmpnav_plugin_table) is {} in the plugin, but a \
             table of ABI 1.4, as it declares, is {expected} bytes (the plugin was compiled \
             against a different tmpnav_plugin.h, or its version fields are wrong)",
            table.display(),
            expected + 8
        )
    );
}

#[test]
fn a_null_required_entry_point_is_refused() {
    let dir = scratch("null-entry");
    let path = c_fixture(&dir, "noevaluate", &["FAULT_NULL_EVALUATE"]);
    assert_eq!(
        refusal(&path),
        format!(
            "{}: invalid plugin table: the required entry point `evaluate` is null",
            path.display()
        )
    );
}

#[test]
fn a_rust_plugin_with_another_layout_is_refused_with_abi_stables_explanation() {
    let path = rust_fixture("fixture_rust_skewed");
    let message = refusal(&path);
    let head = format!(
        "{}: layout mismatch: the plugin was built against a different layout of the \
         tmpnav-abi types; abi_stable says:\n",
        path.display()
    );
    assert!(message.starts_with(&head), "{message}");
    // abi_stable names the first field that differs: `dominates` where `lower_bound` was
    // expected.
    let explanation = &message[head.len()..];
    assert!(explanation.starts_with("2 error(s).\n"), "{explanation}");
    assert!(
        explanation.contains("Error:unexpected field\nExpected:\n    field_name:lower_bound"),
        "{explanation}"
    );
    assert!(
        explanation.contains("Found:\n    field_name:dominates"),
        "{explanation}"
    );

    // The same plugin exported with the SDK's own layout loads, and says it was checked.
    let good = Plugin::load_path(&rust_fixture("fixture_rust_ok")).unwrap();
    assert!(good.info().layout_checked);
    assert_eq!(good.info().name, "fixture-rust");
}

#[test]
fn a_failing_create_is_refused_with_the_plugins_own_message() {
    let dir = scratch("create");
    let path = c_fixture(&dir, "createfails", &["FAULT_CREATE"]);
    let plugin = Plugin::load_path(&path).unwrap();
    assert!(
        !plugin.info().layout_checked,
        "a C plugin has no layout to check"
    );
    let message = plugin.create(&[], "{}").unwrap_err().to_string();
    assert_eq!(
        message,
        format!(
            "{}: plugin `broken` failed to start: create() failed: cannot open the roadmap \
             cache: permission denied",
            path.display()
        )
    );
}

#[test]
fn a_panic_in_create_is_refused_not_propagated() {
    let path = rust_fixture("fixture_rust_ok");
    let plugin = Plugin::load_path(&path).unwrap();
    let params = [("panic_in".to_owned(), "create".to_owned())];
    assert_eq!(
        plugin.create(&params, "").unwrap_err().to_string(),
        format!(
            "{}: plugin `fixture-rust` failed to start: create() failed: panicked: asked to \
             panic in create",
            path.display()
        )
    );
    let unknown = [("speed".to_owned(), "2".to_owned())];
    assert_eq!(
        plugin.create(&unknown, "").unwrap_err().to_string(),
        format!(
            "{}: plugin `fixture-rust` failed to start: create() failed: unknown parameter `speed`",
            path.display()
        )
    );
}

#[test]
fn a_name_that_is_nowhere_in_the_search_path_is_reported_with_the_path() {
    let dir = scratch("not-found");
    let err = tmpnav_host::find_plugin_in("config9", std::slice::from_ref(&dir)).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "plugin `config9` not found: looked for libconfig9.so in {}",
            dir.display()
        )
    );
    let err = tmpnav_host::find_plugin_in("my-plugin", &[]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "plugin `my-plugin` not found: looked for libmy-plugin.so or libmy_plugin.so in no \
         directories (set TMPNAV_PLUGIN_PATH)"
    );
}
