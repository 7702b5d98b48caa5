//! Finding plugins by name, and listing every plugin in the search path.

use crate::error::LoadError;
use crate::plugin::{Plugin, PluginInfo};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Environment variable with extra plugin directories (`:`-separated, searched first).
pub const PLUGIN_PATH_VAR: &str = "TMPNAV_PLUGIN_PATH";

/// The directories searched for `lib<name>.so`, in order: each entry of
/// `TMPNAV_PLUGIN_PATH`, the directory of the running executable, then the workspace's
/// `target/debug` and `target/release` (the `CARGO_TARGET_DIR` of the environment if set,
/// else the `target/` of the tree this tmpnav was built from). Directories that do not
/// exist are skipped; duplicates are listed once.
pub fn search_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(paths) = std::env::var_os(PLUGIN_PATH_VAR) {
        dirs.extend(std::env::split_paths(&paths).filter(|p| !p.as_os_str().is_empty()));
    }
    if let Some(exe_dir) = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(Path::to_path_buf))
    {
        dirs.push(exe_dir);
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    dirs.push(target.join("debug"));
    dirs.push(target.join("release"));

    // Canonical, so that listings and messages show `/…/target/debug`, not
    // `crates/host/../../target/debug`, and a directory reached two ways is listed once.
    let mut seen = BTreeSet::new();
    dirs.into_iter()
        .filter(|d| d.is_dir())
        .map(|d| d.canonicalize().unwrap_or(d))
        .filter(|d| seen.insert(d.clone()))
        .collect()
}

/// The name `--plugin` selects a plugin file by: `lib<name>.so` without `lib` and `.so`
/// (`libc_euclid.so` → `c_euclid`); `None` for a file not named that way.
///
/// One rule picks a plugin: its file name. The `name` in the plugin's table is how the
/// plugin calls itself (in messages, plan.json and `tmpnav plugins`); it may differ, e.g.
/// `c-euclid` in `libc_euclid.so`, which `--plugin c-euclid` finds too because a `-` is
/// also tried as `_` ([`file_names`]).
pub fn selector(path: &Path) -> Option<String> {
    let file = path.file_name()?.to_str()?;
    let name = file.strip_prefix("lib")?.strip_suffix(".so")?;
    (!name.is_empty()).then(|| name.to_owned())
}

/// File names a plugin name may have: `lib<name>.so`, and with `-` as `_` (cargo names
/// the library of package `rust-template` `librust_template.so`).
pub fn file_names(name: &str) -> Vec<String> {
    let mut names = vec![format!("lib{name}.so")];
    let underscored = format!("lib{}.so", name.replace('-', "_"));
    if !names.contains(&underscored) {
        names.push(underscored);
    }
    names
}

/// Whether `spec` names a file rather than a plugin to look up.
pub fn is_path(spec: &str) -> bool {
    spec.contains('/') || spec.ends_with(".so")
}

/// Resolve `--plugin NAME|PATH` to a file, canonical when it exists (a path that does not
/// is kept as given, so that the error names what was asked for).
pub fn resolve(spec: &str) -> Result<PathBuf, LoadError> {
    let path = if is_path(spec) {
        PathBuf::from(spec)
    } else {
        find_plugin(spec)?
    };
    Ok(path.canonicalize().unwrap_or(path))
}

/// Find `lib<name>.so` in [`search_dirs`].
pub fn find_plugin(name: &str) -> Result<PathBuf, LoadError> {
    find_plugin_in(name, &search_dirs())
}

/// Find `lib<name>.so` in `dirs`, in order.
pub fn find_plugin_in(name: &str, dirs: &[PathBuf]) -> Result<PathBuf, LoadError> {
    let names = file_names(name);
    dirs.iter()
        .flat_map(|dir| names.iter().map(move |file| dir.join(file)))
        .find(|candidate| candidate.is_file())
        .ok_or_else(|| LoadError::NotFound {
            name: name.to_owned(),
            file_names: names.clone(),
            searched: dirs.to_vec(),
        })
}

/// One file found by [`list_plugins`]: the plugin's description, or why it was refused.
pub type Listing = Result<PluginInfo, LoadError>;

/// Every `lib*.so` in [`search_dirs`] that exports the tmpnav entry symbol, loaded and
/// checked (then unloaded again). Shared objects that are not tmpnav plugins at all (no
/// entry symbol, e.g. other libraries in the same directory) are skipped; plugins that
/// are refused are listed with the reason. A name found in an earlier directory shadows
/// the same file name later in the path, as the lookup does.
pub fn list_plugins() -> Vec<Listing> {
    list_plugins_in(&search_dirs())
}

/// [`list_plugins`] over the given directories.
pub fn list_plugins_in(dirs: &[PathBuf]) -> Vec<Listing> {
    let mut seen_names = BTreeSet::new();
    let mut listings = Vec::new();
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue;
        };
        let mut files: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| {
                p.is_file()
                    && p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("lib") && n.ends_with(".so"))
            })
            .collect();
        files.sort();
        for file in files {
            let file_name = file.file_name().map(|n| n.to_owned());
            if !seen_names.insert(file_name) {
                continue;
            }
            match Plugin::load_path(&file) {
                Ok(plugin) => listings.push(Ok(plugin.info().clone())),
                Err(LoadError::MissingEntrySymbol {
                    other_major: None, ..
                }) => {}
                Err(err) => listings.push(Err(err)),
            }
        }
    }
    listings
}
