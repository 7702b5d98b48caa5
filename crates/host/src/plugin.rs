//! Loading a plugin library and checking its table before anything in it is called
//! (other than the entry function itself).

use crate::crash::CallReport;
use crate::error::LoadError;
use crate::guarded;
use crate::instance::PluginAttachment;
use crate::limits;
use crate::watchdog::{Late, run_limited};
use abi_stable::StableAbi;
use abi_stable::abi_stability::abi_checking::check_layout_compatibility;
use abi_stable::library::AbiHeader;
use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
use std::ffi::{CString, c_char, c_void};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use tmpnav_abi::ffi;

/// What a plugin says about itself, plus where it was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PluginInfo {
    /// The plugin's name (from its table).
    pub name: String,
    /// The plugin's version string.
    pub version: String,
    /// One-line description.
    pub description: String,
    /// ABI `(major, minor)` the plugin was built for.
    pub abi_version: (u32, u32),
    /// The file it was loaded from.
    pub path: PathBuf,
    /// Whether calls may run concurrently.
    pub thread_safe: bool,
    /// True for a Rust SDK plugin whose type layouts abi_stable checked; false for a
    /// plugin guarded by version and sizes only (C).
    pub layout_checked: bool,
}

/// How a started plugin is called.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PluginOptions {
    /// Longest one call into the plugin may take (`create`, `initial_state`, `evaluate`,
    /// `evaluate_alternatives`, `evaluate_steps`, `lower_bound`, `dominates`, `state_key`,
    /// `dominance_key`, `motion_plan`); `None` waits forever.
    /// A call that exceeds it fails with an error naming the plugin and the call. The
    /// call cannot be stopped, only abandoned: it keeps running on its worker thread, the
    /// plugin is not called again, and its context and library are leaked until the
    /// process exits. With a limit, each call costs a thread start (tens of µs).
    pub call_timeout: Option<Duration>,
    /// The most threads the plugin's own work should use, passed as the reserved
    /// parameter `tmpnav.threads` by the callers that start sessions; `None`: not said.
    pub threads: Option<usize>,
}

/// A loaded, checked plugin library. Cheap to clone; the library stays loaded while a
/// `Plugin` or any attachment created from it is alive, and is unloaded after the last.
#[derive(Clone)]
pub struct Plugin {
    pub(crate) loaded: Arc<Loaded>,
}

impl std::fmt::Debug for Plugin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Plugin")
            .field("info", &self.loaded.info)
            .finish()
    }
}

/// The library and a copy of its table. Field order matters: the table's function
/// pointers point into `library`, which is dropped (unloaded) last.
pub(crate) struct Loaded {
    pub(crate) table: ffi::PluginTable,
    pub(crate) info: PluginInfo,
    _library: Library,
}

// SAFETY: `Loaded` is immutable after loading: a copy of a static table (function
// pointers and pointers to static strings) and a library handle, which dlclose may
// release from any thread.
unsafe impl Send for Loaded {}
// SAFETY: as above; shared references only read.
unsafe impl Sync for Loaded {}

impl Plugin {
    /// Load a plugin given as a path (anything with a `/` or ending in `.so`) or a name
    /// (looked up with [`crate::find_plugin`]).
    pub fn load(name_or_path: &str) -> Result<Plugin, LoadError> {
        let path = crate::search::resolve(name_or_path)?;
        Plugin::load_path(&path)
    }

    /// Load the plugin at `path` and check its table.
    pub fn load_path(path: &Path) -> Result<Plugin, LoadError> {
        check_elf(path)?;
        let flags = RTLD_NOW | RTLD_LOCAL;
        // SAFETY: loading runs the library's initialisers; that is the one thing a
        // plugin can do before it is checked, as with any shared library.
        let report = CallReport::new(&path.display().to_string(), "dlopen");
        let library = report
            .during(|| unsafe { Library::open(Some(path), flags) })
            .map_err(|e| LoadError::Open {
                path: path.to_owned(),
                message: strip_path(&e.to_string(), path),
            })?;
        let table = read_table(path, &library)?;
        let layout_checked = check_rust_layout(path, &library, table.abi_minor)?;
        let info = PluginInfo {
            name: static_str(path, table.name, "name")?,
            version: static_str(path, table.version, "version")?,
            description: static_str(path, table.description, "description")?,
            abi_version: (table.abi_major, table.abi_minor),
            path: path.to_owned(),
            thread_safe: table.flags & ffi::FLAG_THREAD_SAFE != 0,
            layout_checked,
        };
        check_entry_points(path, &table)?;
        Ok(Plugin {
            loaded: Arc::new(Loaded {
                table,
                info,
                _library: library,
            }),
        })
    }

    /// What the plugin says about itself.
    pub fn info(&self) -> &PluginInfo {
        &self.loaded.info
    }

    /// Start the plugin: `create(params, scenario_text)`, then read its fluents. The
    /// result is the planner's attachment; dropping it calls `destroy`.
    pub fn create(
        &self,
        params: &[(String, String)],
        scenario_text: &str,
    ) -> Result<PluginAttachment, LoadError> {
        self.create_with(params, scenario_text, &PluginOptions::default())
    }

    /// [`Plugin::create`] with options: `create` and every later call on the context
    /// (except `fluents` and `destroy`) run under `options.call_timeout`.
    pub fn create_with(
        &self,
        params: &[(String, String)],
        scenario_text: &str,
        options: &PluginOptions,
    ) -> Result<PluginAttachment, LoadError> {
        let path = &self.loaded.info.path;
        let unpassable = |what: String| LoadError::Unpassable {
            path: path.clone(),
            what,
        };
        let mut owned = Vec::with_capacity(params.len());
        for (key, value) in params {
            let key_c =
                CString::new(key.as_str()).map_err(|_| unpassable(format!("parameter `{key}`")))?;
            let value_c = CString::new(value.as_str())
                .map_err(|_| unpassable(format!("the value of parameter `{key}`")))?;
            owned.push((key_c, value_c));
        }
        let raw_params: Vec<ffi::Param> = owned
            .iter()
            .map(|(key, value)| ffi::Param {
                key: key.as_ptr(),
                value: value.as_ptr(),
            })
            .collect();
        let scenario =
            CString::new(scenario_text).map_err(|_| unpassable("the scenario text".to_owned()))?;
        let create_failed = |call: &str, message: String| LoadError::Create {
            path: path.clone(),
            plugin: self.loaded.info.name.clone(),
            call: call.to_owned(),
            message,
        };
        let Some(create) = self.loaded.table.create else {
            return Err(create_failed("create", "no create entry point".to_owned()));
        };
        let scenario_len = scenario_text.len();
        // SAFETY: the body owns the parameters, the scenario and its out-pointers; on
        // time-out the library is leaked below, so its code outlives the call.
        let outcome = {
            let body = move || {
                let _keep = owned;
                let mut ctx: *mut c_void = std::ptr::null_mut();
                let mut error: *mut c_char = std::ptr::null_mut();
                // SAFETY: every pointer is valid for the call; the entry point was checked
                // non-null and comes from a table whose version and sizes match ours.
                let status = unsafe {
                    create(
                        raw_params.as_ptr(),
                        raw_params.len(),
                        scenario.as_ptr(),
                        scenario_len,
                        &mut ctx,
                        &mut error,
                    )
                };
                (status, ctx as usize, error as usize)
            };
            // SAFETY: see the comment above.
            let report = CallReport::new(&self.loaded.info.name, "create");
            unsafe { run_limited(options.call_timeout, report, body) }
        };
        let (status, ctx, error) = match outcome {
            Ok((status, ctx, error)) => (status, ctx as *mut c_void, error as *mut c_char),
            Err(Late::TimedOut) => {
                // The abandoned `create` may still be running the library's code, and
                // the context it may yet return can never be destroyed safely.
                std::mem::forget(self.clone());
                return Err(create_failed(
                    "create",
                    format!(
                        "did not return within the time limit of {} s; the call was \
                         abandoned (it may still be running)",
                        options.call_timeout.unwrap_or_default().as_secs_f64()
                    ),
                ));
            }
            Err(Late::Lost) => {
                return Err(create_failed(
                    "create",
                    "the thread running the call could not be started or died".to_owned(),
                ));
            }
        };
        if status != ffi::STATUS_OK {
            let message = self.take_error(error, status);
            return Err(create_failed("create", message));
        }
        if !error.is_null() {
            // A message with success means nothing; release it.
            let _ = self.take_error(error, status);
        }
        if ctx.is_null() {
            return Err(create_failed(
                "create",
                "returned success but a null context".to_owned(),
            ));
        }
        PluginAttachment::new(self.clone(), ctx, options.call_timeout)
            .map_err(|message| create_failed("fluents", message))
    }

    /// Read and release an error message the plugin handed out.
    pub(crate) fn take_error(&self, error: *mut c_char, status: i32) -> String {
        if error.is_null() {
            return if status == ffi::STATUS_ERROR {
                "failed without a message".to_owned()
            } else {
                format!("returned the unknown status {status}")
            };
        }
        // A NUL-terminated string the plugin handed out; read guarded, at most the cap.
        let report = CallReport::new(&self.loaded.info.name, "reading an error message");
        let text = guarded::read_cstr(&report, error, limits::MAX_MESSAGE_BYTES);
        if let Some(free_error) = self.loaded.table.free_error {
            // SAFETY: handed out by this plugin, released exactly once.
            let report = CallReport::new(&self.loaded.info.name, "free_error");
            report.during(|| unsafe { free_error(error) });
        }
        match text {
            Some(text) => text,
            None => format!(
                "(its error message is longer than {} bytes or not terminated)",
                limits::MAX_MESSAGE_BYTES
            ),
        }
    }
}

fn check_elf(path: &Path) -> Result<(), LoadError> {
    let unreadable = |e: std::io::Error| LoadError::Unreadable {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let mut file = std::fs::File::open(path).map_err(unreadable)?;
    let mut header = [0u8; 18];
    let mut read = 0;
    while read < header.len() {
        match file.read(&mut header[read..]).map_err(unreadable)? {
            0 => break,
            n => read += n,
        }
    }
    let not_so = |reason: String| LoadError::NotSharedObject {
        path: path.to_owned(),
        reason,
    };
    if read < 4 || header[..4] != *b"\x7fELF" {
        return Err(not_so(if read == 0 {
            "the file is empty".to_owned()
        } else {
            "no ELF header".to_owned()
        }));
    }
    if read < header.len() {
        return Err(not_so("truncated ELF header".to_owned()));
    }
    // e_type at offset 16, in the file's byte order (EI_DATA at offset 5).
    let e_type = if header[5] == 2 {
        u16::from_be_bytes([header[16], header[17]])
    } else {
        u16::from_le_bytes([header[16], header[17]])
    };
    match e_type {
        3 => Ok(()),
        1 => Err(not_so(
            "an ELF relocatable object (.o), not linked with -shared".to_owned(),
        )),
        2 => Err(not_so("an ELF executable".to_owned())),
        4 => Err(not_so("an ELF core dump".to_owned())),
        other => Err(not_so(format!("ELF file of type {other}"))),
    }
}

/// dlerror messages repeat the path; the error already names it.
fn strip_path(message: &str, path: &Path) -> String {
    let prefix = format!("{}: ", path.display());
    message
        .find(&prefix)
        .map(|at| message[at + prefix.len()..].to_owned())
        .unwrap_or_else(|| message.to_owned())
}

fn read_table(path: &Path, library: &Library) -> Result<ffi::PluginTable, LoadError> {
    type Entry = unsafe extern "C" fn() -> *const ffi::PluginTable;
    // SAFETY: the symbol is looked up, not called, here.
    let entry: Entry = match unsafe { library.get::<Entry>(ffi::ENTRY_SYMBOL) } {
        Ok(symbol) => *symbol,
        Err(_) => {
            return Err(LoadError::MissingEntrySymbol {
                path: path.to_owned(),
                other_major: other_major(library),
            });
        }
    };
    // SAFETY: the entry symbol of ABI 1 is `const tmpnav_plugin_table *(void)`.
    let report = CallReport::new(&path.display().to_string(), "tmpnav_plugin_v1");
    let table_ptr = report.during(|| unsafe { entry() });
    if table_ptr.is_null() {
        return Err(LoadError::NullTable {
            path: path.to_owned(),
        });
    }
    // Every version of the table starts with the two version words, so read only those
    // before the version is known to be ours. Every read of the table is guarded.
    let words =
        guarded::read_slice(&report, table_ptr.cast::<u32>(), 3, 3, "table").map_err(|reason| {
            LoadError::InvalidTable {
                path: path.to_owned(),
                reason,
            }
        })?;
    let (major, minor) = (words[0], words[1]);
    if major < ffi::ABI_MAJOR {
        return Err(LoadError::AbiTooOld {
            path: path.to_owned(),
            found: (major, minor),
        });
    }
    if major > ffi::ABI_MAJOR || minor > ffi::ABI_MINOR {
        return Err(LoadError::AbiTooNew {
            path: path.to_owned(),
            found: (major, minor),
        });
    }
    // The size of the table comes next: a table of minor m has exactly the size of minor
    // m's table (the entries later minors append are absent from it).
    let table_size = words[2];
    let expected: Vec<(&str, u32)> = match minor {
        ffi::v1_0::ABI_MINOR => ffi::v1_0::PluginTable::expected_sizes().to_vec(),
        ffi::v1_1::ABI_MINOR => ffi::v1_1::PluginTable::expected_sizes().to_vec(),
        ffi::v1_2::ABI_MINOR => ffi::v1_2::PluginTable::expected_sizes().to_vec(),
        ffi::v1_3::ABI_MINOR => ffi::v1_3::PluginTable::expected_sizes().to_vec(),
        _ => ffi::PluginTable::expected_sizes().to_vec(),
    };
    let minor_size = expected[0].1;
    if table_size != minor_size {
        return Err(LoadError::TableSizeMismatch {
            path: path.to_owned(),
            minor,
            found: table_size,
            expected: minor_size,
        });
    }
    // The version and the table size are those of a table we know, so the table has its
    // layout (for C plugins, as far as sizes can tell; Rust plugins are checked further
    // below). A table shorter than it says faults inside the guard; a misaligned one is
    // read unaligned.
    let table = match minor {
        ffi::v1_0::ABI_MINOR => {
            guarded::read_value(&report, table_ptr.cast::<ffi::v1_0::PluginTable>())
                .map(|old| ffi::PluginTable::from_v1_0(&old))
        }
        ffi::v1_1::ABI_MINOR => {
            guarded::read_value(&report, table_ptr.cast::<ffi::v1_1::PluginTable>())
                .map(|old| ffi::PluginTable::from_v1_1(&old))
        }
        ffi::v1_2::ABI_MINOR => {
            guarded::read_value(&report, table_ptr.cast::<ffi::v1_2::PluginTable>())
                .map(|old| ffi::PluginTable::from_v1_2(&old))
        }
        ffi::v1_3::ABI_MINOR => {
            guarded::read_value(&report, table_ptr.cast::<ffi::v1_3::PluginTable>())
                .map(|old| ffi::PluginTable::from_v1_3(&old))
        }
        _ => guarded::read_value(&report, table_ptr),
    };
    let Some(table) = table else {
        return Err(LoadError::NullTable {
            path: path.to_owned(),
        });
    };
    for ((type_name, expected), found) in expected.iter().zip(table.declared_sizes()) {
        if found != *expected {
            if found == 0 && minor > ffi::v1_0::ABI_MINOR {
                return Err(LoadError::MissingSizes {
                    path: path.to_owned(),
                    minor,
                    type_name: (*type_name).to_owned(),
                });
            }
            return Err(LoadError::SizeMismatch {
                path: path.to_owned(),
                type_name: (*type_name).to_owned(),
                found,
                expected: *expected,
            });
        }
    }
    Ok(table)
}

/// When `tmpnav_plugin_v1` is missing, an entry symbol of another major version says why.
fn other_major(library: &Library) -> Option<u32> {
    (0..=9u32)
        .filter(|&major| major != ffi::ABI_MAJOR)
        .find(|major| {
            let name = format!("tmpnav_plugin_v{major}");
            // SAFETY: looked up, never called.
            unsafe { library.get::<*const c_void>(name.as_str()) }.is_ok()
        })
}

/// For a Rust SDK plugin, compare its abi_stable layout of the table with ours.
/// Returns whether a layout was checked (false: a C plugin, no layout to check).
fn check_rust_layout(path: &Path, library: &Library, minor: u32) -> Result<bool, LoadError> {
    // SAFETY: a data symbol; only its address is taken here.
    let Ok(symbol) = (unsafe { library.get::<*const c_void>(ffi::RUST_LAYOUT_SYMBOL) }) else {
        return Ok(false);
    };
    let layout_ptr: *const c_void = *symbol;
    if layout_ptr.is_null() {
        return Err(LoadError::InvalidTable {
            path: path.to_owned(),
            reason: format!("`{}` is null", ffi::RUST_LAYOUT_SYMBOL),
        });
    }
    // abi_stable's version header is the first field and has a fixed layout across
    // abi_stable versions; only when it is compatible is the rest read. Every read of the
    // plugin's layout data, the checker's walk included, is guarded.
    let report = CallReport::new(&path.display().to_string(), "the layout check");
    let Some(header) = guarded::read_value(&report, layout_ptr.cast::<AbiHeader>()) else {
        return Err(LoadError::InvalidTable {
            path: path.to_owned(),
            reason: format!("`{}` is null", ffi::RUST_LAYOUT_SYMBOL),
        });
    };
    if !header.is_valid() || !header.is_compatible(&AbiHeader::VALUE) {
        return Err(LoadError::LayoutMismatch {
            path: path.to_owned(),
            explanation: format!(
                "the plugin was built with abi_stable ABI {}.{}, this tmpnav with {}.{}",
                header.abi_major,
                header.abi_minor,
                AbiHeader::VALUE.abi_major,
                AbiHeader::VALUE.abi_minor
            ),
        });
    }
    // A compatible abi_stable wrote a `RustLayout`.
    // SAFETY: only the field's address is computed (no read); `layout_ptr` is not null.
    let field = unsafe { &raw const (*layout_ptr.cast::<ffi::RustLayout>()).table_layout };
    let Some(plugin_layout) = guarded::read_value(&report, field) else {
        return Err(LoadError::InvalidTable {
            path: path.to_owned(),
            reason: format!("`{}` is null", ffi::RUST_LAYOUT_SYMBOL),
        });
    };
    // The checker wants `'static`; the layout lives as long as the library, which
    // outlives this call, and the error is formatted (inside the guard too: it reads the
    // plugin's layout) before returning.
    report
        .during(|| {
            let ours = match minor {
                ffi::v1_0::ABI_MINOR => <ffi::v1_0::PluginTable as StableAbi>::LAYOUT,
                ffi::v1_1::ABI_MINOR => <ffi::v1_1::PluginTable as StableAbi>::LAYOUT,
                ffi::v1_2::ABI_MINOR => <ffi::v1_2::PluginTable as StableAbi>::LAYOUT,
                ffi::v1_3::ABI_MINOR => <ffi::v1_3::PluginTable as StableAbi>::LAYOUT,
                _ => <ffi::PluginTable as StableAbi>::LAYOUT,
            };
            check_layout_compatibility(ours, plugin_layout)
                .map_err(|errors| explanation_only(&errors.to_string()))
        })
        .map_err(|explanation| LoadError::LayoutMismatch {
            path: path.to_owned(),
            explanation,
        })?;
    Ok(true)
}

/// abi_stable's report prints both layouts in full (hundreds of lines) before its list of
/// errors; keep the list, which is the explanation.
fn explanation_only(report: &str) -> String {
    let lines: Vec<&str> = report.lines().collect();
    let start = lines
        .iter()
        .position(|line| line.trim_end().ends_with("error(s)."))
        .unwrap_or(0);
    let mut kept: Vec<&str> = Vec::new();
    for line in &lines[start..] {
        if line.trim().is_empty() && kept.last().is_none_or(|last| last.trim().is_empty()) {
            continue;
        }
        kept.push(line.trim_end());
    }
    kept.join("\n").trim_end().to_owned()
}

fn static_str(path: &Path, ptr: *const c_char, what: &str) -> Result<String, LoadError> {
    let invalid = |reason: String| LoadError::InvalidTable {
        path: path.to_owned(),
        reason,
    };
    if ptr.is_null() {
        return Err(invalid(format!("the plugin {what} is null")));
    }
    let report = CallReport::new(&path.display().to_string(), "tmpnav_plugin_v1");
    let bytes = guarded::read_cstr(&report, ptr, limits::MAX_NAME_BYTES).ok_or_else(|| {
        invalid(format!(
            "the plugin {what} is longer than {} bytes",
            limits::MAX_NAME_BYTES
        ))
    })?;
    if bytes.contains('\u{fffd}') {
        return Err(invalid(format!("the plugin {what} is not UTF-8")));
    }
    if what == "name" && bytes.trim().is_empty() {
        return Err(invalid("the plugin name is empty".to_owned()));
    }
    Ok(bytes)
}

fn check_entry_points(path: &Path, table: &ffi::PluginTable) -> Result<(), LoadError> {
    let required = [
        ("create", table.create.is_some()),
        ("destroy", table.destroy.is_some()),
        ("fluents", table.fluents.is_some()),
        ("initial_state", table.initial_state.is_some()),
        ("evaluate", table.evaluate.is_some()),
        ("free_buffer", table.free_buffer.is_some()),
        ("free_error", table.free_error.is_some()),
        (
            "free_motion_plan (required with motion_plan)",
            table.motion_plan.is_none() || table.free_motion_plan.is_some(),
        ),
        (
            "free_answer_set (required with evaluate_alternatives)",
            table.evaluate_alternatives.is_none() || table.free_answer_set.is_some(),
        ),
        (
            "free_step_set (required with evaluate_steps)",
            table.evaluate_steps.is_none() || table.free_step_set.is_some(),
        ),
        (
            "free_step_family (required with evaluate_step_family)",
            table.evaluate_step_family.is_none() || table.free_step_family.is_some(),
        ),
    ];
    match required.iter().find(|(_, present)| !present) {
        Some((name, _)) => Err(LoadError::InvalidTable {
            path: path.to_owned(),
            reason: format!("the required entry point `{name}` is null"),
        }),
        None => Ok(()),
    }
}
