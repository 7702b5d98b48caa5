//! Parameters the host passes to every plugin's `create`, under the reserved prefix
//! `tmpnav.` (documented in the header and the README):
//!
//! - `tmpnav.scenario_path`: the scenario file as given on the command line (relative to
//!   the working directory, which the plugin shares);
//! - `tmpnav.scenario_dir`: its directory (`.` for a bare file name), against which a
//!   scenario's relative paths (an occupancy map) resolve;
//! - `tmpnav.threads`: the thread count the user gave (`--threads`), which a plugin's own
//!   work (a roadmap build) should not exceed; absent when the user gave none;
//! - `tmpnav.step_slack`: the relative cost slack the task search grants the dominance of
//!   walks in progress (`tmpnav_task::search::Options::step_slack`), passed by a host that
//!   accounts for it in what it claims (`tmpnav plan`), so that a plugin may relax its own
//!   comparison by as much; absent: the host compares exactly, and so must the plugin.
//!
//! The first two are absent when no `--scenario` is given (`create` then gets an empty scenario
//! text). A plugin must accept keys with the prefix that it does not know (later versions
//! may add some), and a user cannot pass them with `--param`.

use std::path::Path;

/// The prefix of the keys the host reserves.
pub const RESERVED_PREFIX: &str = "tmpnav.";
/// The scenario file, as given.
pub const SCENARIO_PATH: &str = "tmpnav.scenario_path";
/// The scenario file's directory.
pub const SCENARIO_DIR: &str = "tmpnav.scenario_dir";
/// The most threads the plugin's own work should use.
pub const THREADS: &str = "tmpnav.threads";

/// The task search's slack for walks in progress, when the host accounts for one.
pub const STEP_SLACK: &str = "tmpnav.step_slack";

/// The reserved parameter that passes the task search's slack for walks in progress.
pub fn step_slack_param(slack: f64) -> (String, String) {
    (STEP_SLACK.to_owned(), slack.to_string())
}

/// The reserved parameter that passes the user's thread count.
pub fn threads_param(threads: usize) -> (String, String) {
    (THREADS.to_owned(), threads.to_string())
}

/// The reserved parameters for a run on `scenario` (none without one).
pub fn scenario_params(scenario: Option<&Path>) -> Vec<(String, String)> {
    let Some(path) = scenario else {
        return Vec::new();
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    vec![
        (SCENARIO_PATH.to_owned(), path.display().to_string()),
        (SCENARIO_DIR.to_owned(), dir.display().to_string()),
    ]
}

/// Refuses user parameters that use the reserved prefix.
pub fn check_user_params(params: &[(String, String)]) -> Result<(), String> {
    match params.iter().find(|(k, _)| k.starts_with(RESERVED_PREFIX)) {
        Some((key, _)) => Err(format!(
            "parameter `{key}`: keys beginning with `{RESERVED_PREFIX}` are reserved for \
             what tmpnav itself passes to plugins ({SCENARIO_PATH}, {SCENARIO_DIR}, {THREADS})"
        )),
        None => Ok(()),
    }
}

/// The user's parameters followed by the reserved ones for `scenario`, after refusing
/// user keys with the reserved prefix.
pub fn with_reserved(
    params: &[(String, String)],
    scenario: Option<&Path>,
) -> Result<Vec<(String, String)>, String> {
    check_user_params(params)?;
    let mut all = params.to_vec();
    all.extend(scenario_params(scenario));
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scenario_reaches_plugins_by_path_and_directory() {
        let params = with_reserved(
            &[("eta".to_owned(), "1".to_owned())],
            Some(Path::new("scenarios/willow.json")),
        )
        .unwrap();
        assert_eq!(
            params,
            [
                ("eta".to_owned(), "1".to_owned()),
                (SCENARIO_PATH.to_owned(), "scenarios/willow.json".to_owned()),
                (SCENARIO_DIR.to_owned(), "scenarios".to_owned()),
            ]
        );
        let bare = scenario_params(Some(Path::new("willow.json")));
        assert_eq!(bare[1].1, ".");
        assert!(scenario_params(None).is_empty());
        let refused = with_reserved(&[(SCENARIO_DIR.to_owned(), "/x".to_owned())], None);
        assert!(refused.unwrap_err().contains("reserved"));
    }

    #[test]
    fn the_thread_count_is_reserved_and_passed_as_a_number() {
        assert_eq!(threads_param(3), (THREADS.to_owned(), "3".to_owned()));
        let refused = with_reserved(&[(THREADS.to_owned(), "8".to_owned())], None);
        assert!(refused.unwrap_err().contains(THREADS));
    }
}
