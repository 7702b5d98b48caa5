//! `tmpnav export`: a plan.json for a robot: the Nav2 YAML (`--nav2`) and the waypoint CSV
//! (`--csv`), formats in docs/nav2-export.md. `tmpnav plan --nav2/--csv` write the same.

use crate::exit::Outcome;
use std::path::{Path, PathBuf};
use tmpnav_plan::nav2::{PlanFile, nav2_yaml, waypoints_csv};

/// Arguments of `tmpnav export`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("output").required(true).multiple(true).args(["nav2", "csv"])))]
pub struct Args {
    /// The plan.json written by `tmpnav plan --out`.
    #[arg(long)]
    pub plan: PathBuf,
    /// Write the navigation actions as Nav2 NavigateThroughPoses goals (YAML) here.
    #[arg(long, value_name = "FILE")]
    pub nav2: Option<PathBuf>,
    /// Write every waypoint (action, x, y, θ, covariance) as CSV here.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// Writes the robot-facing files of `plan` that were asked for; the error names the file.
pub fn write_exports(
    plan: &PlanFile,
    nav2: Option<&Path>,
    csv: Option<&Path>,
    informs: bool,
) -> Result<(), String> {
    if let Some(path) = nav2 {
        let text = nav2_yaml(plan).map_err(|e| e.to_string())?;
        write(path, &text)?;
        if informs {
            eprintln!("wrote {}", path.display());
        }
    }
    if let Some(path) = csv {
        let text = waypoints_csv(plan).map_err(|e| e.to_string())?;
        write(path, &text)?;
        if informs {
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Run `tmpnav export`: exit 1 on an unreadable or malformed plan.json (file, field path,
/// line:column) or an unwritable output.
pub fn run(args: Args, verbosity: crate::output::Verbosity) -> Outcome {
    let name = args.plan.display().to_string();
    let text = match std::fs::read_to_string(&args.plan) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read {name}: {e}");
            return Outcome::InvalidInput;
        }
    };
    let plan = match PlanFile::from_json(&text, &name) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    match write_exports(
        &plan,
        args.nav2.as_deref(),
        args.csv.as_deref(),
        verbosity.informs(),
    ) {
        Ok(()) => Outcome::Success,
        Err(message) => {
            eprintln!("error: {message}");
            Outcome::InvalidInput
        }
    }
}
