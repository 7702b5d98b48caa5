//! `tmpnav plugins`: list the motion-cost plugins tmpnav can find, or check given ones.

use crate::exit::Outcome;
use std::path::Path;
use tmpnav_host::{LoadError, PluginAttachment, PluginInfo};

/// Start the plugin `--plugin`, `--param` and `--scenario` ask for (none without
/// `--plugin`), printing the reason and giving the exit outcome when it cannot be started.
/// `options` sets the per-call time limit.
pub fn attachment_from_args(
    plugin: Option<&str>,
    params: &[(String, String)],
    scenario: Option<&Path>,
    options: &tmpnav_host::PluginOptions,
) -> Result<Option<PluginAttachment>, Outcome> {
    let Some(plugin) = plugin else {
        if scenario.is_some() || !params.is_empty() {
            eprintln!("error: --scenario and --param are for a plugin: give --plugin too");
            return Err(Outcome::Usage);
        }
        return Ok(None);
    };
    let scenario_text = match scenario {
        Some(path) => std::fs::read_to_string(path).map_err(|e| {
            eprintln!("error: cannot read {}: {e}", path.display());
            Outcome::InvalidInput
        })?,
        None => String::new(),
    };
    let params = tmpnav_host::reserved::with_reserved(params, scenario).map_err(|e| {
        eprintln!("error: {e}");
        Outcome::Usage
    })?;
    tmpnav_host::start_with(plugin, &params, &scenario_text, options)
        .map(Some)
        .map_err(|e| {
            eprintln!("error: {e}");
            Outcome::InvalidInput
        })
}

/// Arguments of `tmpnav plugins`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Plugins to load and check (names looked up like `--plugin`: `NAME` loads
    /// `libNAME.so`; or paths). Without any, every `lib*.so` in the search path that
    /// exports the tmpnav entry symbol.
    pub plugins: Vec<String>,
    /// Print the result as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Run `tmpnav plugins`. Exit 1 when any plugin is refused.
pub fn run(args: Args) -> Outcome {
    let listings: Vec<Result<PluginInfo, LoadError>> = if args.plugins.is_empty() {
        tmpnav_host::list_plugins()
    } else {
        args.plugins
            .iter()
            .map(|spec| tmpnav_host::Plugin::load(spec).map(|plugin| plugin.info().clone()))
            .collect()
    };
    let refused = listings.iter().filter(|l| l.is_err()).count();
    if args.json {
        print_json(&listings);
    } else {
        print_text(&listings, args.plugins.is_empty());
    }
    if refused > 0 {
        Outcome::InvalidInput
    } else {
        Outcome::Success
    }
}

fn checks(info: &PluginInfo) -> &'static str {
    if info.layout_checked {
        "Rust, layout checked"
    } else {
        "C, version and sizes checked"
    }
}

/// How the plugin is selected: `--plugin` goes by file name, the table name is what the
/// plugin calls itself (the one rule, documented at [`tmpnav_host::selector`]).
fn selection(info: &PluginInfo) -> String {
    let file = info
        .path
        .file_name()
        .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
    match tmpnav_host::selector(&info.path) {
        Some(select) => format!(
            "--plugin {select} (file {file}; the plugin's table names it `{}`)",
            info.name
        ),
        None => format!(
            "--plugin {} (by path only: the file name is not lib<name>.so; the plugin's table names it `{}`)",
            info.path.display(),
            info.name
        ),
    }
}

fn print_text(listings: &[Result<PluginInfo, LoadError>], searched: bool) {
    let found: Vec<&PluginInfo> = listings.iter().filter_map(|l| l.as_ref().ok()).collect();
    let name_width = found.iter().map(|i| i.name.len()).max().unwrap_or(0);
    let version_width = found.iter().map(|i| i.version.len()).max().unwrap_or(0);
    for info in &found {
        println!(
            "{:name_width$}  {:version_width$}  ABI {}.{}  {}  ({}{})",
            info.name,
            info.version,
            info.abi_version.0,
            info.abi_version.1,
            info.path.display(),
            checks(info),
            if info.thread_safe {
                ", thread-safe"
            } else {
                ""
            },
        );
        println!("{:name_width$}  {}", "", info.description);
        println!("{:name_width$}  {}", "", selection(info));
    }
    for refusal in listings.iter().filter_map(|l| l.as_ref().err()) {
        eprintln!("error: {refusal}");
    }
    if searched && listings.is_empty() {
        let dirs: Vec<String> = tmpnav_host::search_dirs()
            .iter()
            .map(|d| d.display().to_string())
            .collect();
        eprintln!(
            "no plugins found in {} (add directories with {})",
            if dirs.is_empty() {
                "any directory".to_owned()
            } else {
                dirs.join(", ")
            },
            tmpnav_host::PLUGIN_PATH_VAR
        );
    }
}

fn print_json(listings: &[Result<PluginInfo, LoadError>]) {
    let entries: Vec<serde_json::Value> = listings
        .iter()
        .map(|listing| match listing {
            Ok(info) => serde_json::json!({
                "name": info.name,
                "version": info.version,
                "abi_version": format!("{}.{}", info.abi_version.0, info.abi_version.1),
                "description": info.description,
                "path": info.path.display().to_string(),
                "file_name": info.path.file_name().map(|f| f.to_string_lossy().into_owned()),
                "select_as": tmpnav_host::selector(&info.path),
                "thread_safe": info.thread_safe,
                "layout_checked": info.layout_checked,
            }),
            Err(err) => serde_json::json!({ "error": err.to_string() }),
        })
        .collect();
    println!("{:#}", serde_json::Value::Array(entries));
}
