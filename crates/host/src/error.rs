//! Why a plugin was refused. Every message names the file and the reason.

use std::path::PathBuf;
use tmpnav_abi::ffi;

/// A plugin could not be found, loaded, checked or started.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoadError {
    /// No `lib<name>.so` in any search directory.
    #[error(
        "plugin `{name}` not found: looked for {} in {}",
        file_names.join(" or "),
        display_dirs(searched)
    )]
    NotFound {
        /// The name asked for.
        name: String,
        /// File names tried in each directory.
        file_names: Vec<String>,
        /// Directories searched, in order.
        searched: Vec<PathBuf>,
    },
    /// The file could not be read.
    #[error("{}: cannot read the plugin: {message}", path.display())]
    Unreadable {
        /// The plugin file.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The file is not an ELF shared object.
    #[error("{}: not a shared object ({reason})", path.display())]
    NotSharedObject {
        /// The plugin file.
        path: PathBuf,
        /// What was found instead.
        reason: String,
    },
    /// The dynamic loader refused the file (e.g. a missing dependency).
    #[error("{}: the dynamic loader refused it: {message}", path.display())]
    Open {
        /// The plugin file.
        path: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// The library does not export the entry symbol.
    #[error("{}: missing entry symbol `{}`: {}", path.display(), ffi::ENTRY_SYMBOL, missing_entry_reason(*other_major))]
    MissingEntrySymbol {
        /// The plugin file.
        path: PathBuf,
        /// The major version of another `tmpnav_plugin_v<N>` symbol it exports, if any.
        other_major: Option<u32>,
    },
    /// The entry function returned a null table.
    #[error("{}: `{}` returned a null table", path.display(), ffi::ENTRY_SYMBOL)]
    NullTable {
        /// The plugin file.
        path: PathBuf,
    },
    /// The plugin was built for an ABI older than this host supports.
    #[error(
        "{}: ABI version {}.{} is too old: this tmpnav supports ABI {}.0 to {}.{} \
         (rebuild the plugin against the current tmpnav_plugin.h)",
        path.display(), found.0, found.1, ffi::ABI_MAJOR, ffi::ABI_MAJOR, ffi::ABI_MINOR
    )]
    AbiTooOld {
        /// The plugin file.
        path: PathBuf,
        /// `(major, minor)` the plugin declares.
        found: (u32, u32),
    },
    /// The plugin was built for an ABI newer than this host supports.
    #[error(
        "{}: ABI version {}.{} is too new: this tmpnav supports ABI {}.0 to {}.{} \
         (upgrade tmpnav, or build the plugin against ABI {}.{})",
        path.display(), found.0, found.1, ffi::ABI_MAJOR, ffi::ABI_MAJOR, ffi::ABI_MINOR,
        ffi::ABI_MAJOR, ffi::ABI_MINOR
    )]
    AbiTooNew {
        /// The plugin file.
        path: PathBuf,
        /// `(major, minor)` the plugin declares.
        found: (u32, u32),
    },
    /// A struct has another size in the plugin than in the host.
    #[error(
        "{}: struct size mismatch: sizeof({type_name}) is {found} in the plugin but {expected} \
         in tmpnav (the plugin was compiled against a different tmpnav_plugin.h)",
        path.display()
    )]
    SizeMismatch {
        /// The plugin file.
        path: PathBuf,
        /// C name of the struct.
        type_name: String,
        /// Size the plugin declares.
        found: u32,
        /// Size the host expects.
        expected: u32,
    },
    /// The table's size is not the size of a table of the minor version it declares.
    #[error(
        "{}: struct size mismatch: sizeof(tmpnav_plugin_table) is {found} in the plugin, but \
         a table of ABI {}.{minor}, as it declares, is {expected} bytes (the plugin was compiled \
         against a different tmpnav_plugin.h, or its version fields are wrong)",
        path.display(), ffi::ABI_MAJOR
    )]
    TableSizeMismatch {
        /// The plugin file.
        path: PathBuf,
        /// The minor version the table declares.
        minor: u32,
        /// Size the plugin declares.
        found: u32,
        /// Size of a table of that minor version.
        expected: u32,
    },
    /// A table declares a minor version but leaves that version's size fields at 0 (a
    /// C plugin recompiled against a newer header without filling the new sizes).
    #[error(
        "{}: the table declares ABI {}.{} but its size field for {type_name} is 0: {}",
        path.display(), ffi::ABI_MAJOR, minor, missing_sizes_hint(type_name)
    )]
    MissingSizes {
        /// The plugin file.
        path: PathBuf,
        /// The minor version the table declares.
        minor: u32,
        /// C name of the first struct whose size is missing.
        type_name: String,
    },
    /// A Rust plugin's view of the SDK types differs from the host's (abi_stable).
    #[error(
        "{}: layout mismatch: the plugin was built against a different layout of the \
         tmpnav-abi types; abi_stable says:\n{explanation}",
        path.display()
    )]
    LayoutMismatch {
        /// The plugin file.
        path: PathBuf,
        /// abi_stable's explanation.
        explanation: String,
    },
    /// The table is malformed (a required entry point is null, a name is not UTF-8, …).
    #[error("{}: invalid plugin table: {reason}", path.display())]
    InvalidTable {
        /// The plugin file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A parameter or the scenario cannot be passed to C (an interior NUL byte).
    #[error("{}: cannot pass {what} to the plugin: it contains a NUL byte", path.display())]
    Unpassable {
        /// The plugin file.
        path: PathBuf,
        /// Which input.
        what: String,
    },
    /// The plugin's `create` failed.
    #[error("{}: plugin `{plugin}` failed to start: {call}() failed: {message}", path.display())]
    Create {
        /// The plugin file.
        path: PathBuf,
        /// The plugin's name.
        plugin: String,
        /// `create` or `fluents`.
        call: String,
        /// The plugin's own message.
        message: String,
    },
}

fn display_dirs(dirs: &[PathBuf]) -> String {
    if dirs.is_empty() {
        return "no directories (set TMPNAV_PLUGIN_PATH)".to_owned();
    }
    dirs.iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

fn missing_entry_reason(other_major: Option<u32>) -> String {
    match other_major {
        None => "not a tmpnav plugin, or the symbol is not exported".to_owned(),
        Some(major) => format!(
            "it exports `tmpnav_plugin_v{major}`, built for ABI {major}, which is too {} for \
             this tmpnav (ABI {}.{})",
            if major < ffi::ABI_MAJOR { "old" } else { "new" },
            ffi::ABI_MAJOR,
            ffi::ABI_MINOR
        ),
    }
}

/// Which macro fills the size word of `type_name`, and where it goes in the table.
fn missing_sizes_hint(type_name: &str) -> &'static str {
    match type_name {
        "tmpnav_step" | "tmpnav_step_set" => {
            "fill the 1.2 sizes with TMPNAV_PLUGIN_TABLE_SIZES_1_2 right after dominance_key"
        }
        "double" => {
            "fill the 1.3 sizes with TMPNAV_PLUGIN_TABLE_SIZES_1_3 right after free_step_set"
        }
        "tmpnav_step_family" => {
            "fill the 1.4 sizes with TMPNAV_PLUGIN_TABLE_SIZES_1_4 right after dominance_bounds"
        }
        _ => "fill the 1.1 sizes with TMPNAV_PLUGIN_TABLE_SIZES_1_1 right after free_motion_plan",
    }
}
