//! The xtask commands themselves.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace root (xtask lives one level below it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned()));
    cmd.current_dir(workspace_root());
    cmd
}

/// Run a command, echoing it first, and fail with its exit status.
pub fn run_step(what: &str, mut cmd: Command) -> Result<()> {
    eprintln!("xtask: {what}");
    let status = cmd
        .status()
        .with_context(|| format!("could not start `{what}`"))?;
    if !status.success() {
        bail!("`{what}` failed ({status})");
    }
    Ok(())
}

/// `cargo xtask test`: every check CI runs. Each step prints its wall-clock time.
pub fn test(args: &[String]) -> Result<()> {
    if let Some(extra) = args.first() {
        bail!("`cargo xtask test` takes no arguments (got `{extra}`)");
    }
    let clock = std::time::Instant::now();
    let mut fmt = cargo();
    fmt.args(["fmt", "--all", "--check"]);
    timed("cargo fmt --all --check", fmt)?;

    check_test_suites(&workspace_root())?;

    // VAL checks the planner's plans; it must be there (CI=true or not) unless the user
    // opts out outside CI with TMPNAV_SKIP_VAL=1 (the VAL tests then say they skipped).
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let skip = std::env::var("TMPNAV_SKIP_VAL").is_ok_and(|v| v == "1");
    let val_bin = match crate::val::ensure(&workspace_root()) {
        Ok(dir) => Some(dir),
        Err(err) if skip && !ci => {
            eprintln!("xtask: VAL unavailable ({err:#}); VAL tests skipped (TMPNAV_SKIP_VAL=1)");
            None
        }
        Err(err) => {
            return Err(
                err.context("VAL is required (set TMPNAV_SKIP_VAL=1 to skip its tests outside CI)")
            );
        }
    };

    let mut clippy = cargo();
    clippy.args([
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ]);
    timed(
        "cargo clippy --workspace --all-targets -- -D warnings",
        clippy,
    )?;

    // Plugins are cdylibs that tests load at run time, so they must exist before the
    // tests. `--all-targets` builds them together with every test target, with the same
    // features (dev-dependencies included) that `cargo test` uses, so the test step
    // below builds nothing again.
    let mut build = cargo();
    build.args(["build", "--workspace", "--all-targets"]);
    timed(
        "cargo build --workspace --all-targets (plugins included)",
        build,
    )?;

    let mut tests = cargo();
    tests.args(["test", "--workspace"]);
    if let Some(dir) = &val_bin {
        tests.env("VAL_BIN", dir);
    }
    timed("cargo test --workspace", tests)?;
    eprintln!(
        "xtask: every check passed in {:.0} s",
        clock.elapsed().as_secs_f64()
    );
    Ok(())
}

/// [`run_step`], then the step's wall-clock time.
fn timed(what: &str, cmd: Command) -> Result<()> {
    let clock = std::time::Instant::now();
    run_step(what, cmd)?;
    eprintln!("xtask: {what}: {:.0} s", clock.elapsed().as_secs_f64());
    Ok(())
}

/// A crate whose `Cargo.toml` says `autotests = false` runs its integration tests as one
/// binary, `tests/suite.rs`, which must name every other `tests/*.rs` (a file added and
/// not named there would silently never run).
pub fn check_test_suites(root: &Path) -> Result<()> {
    let mut manifests = vec![root.join("tests/Cargo.toml")];
    for group in ["crates", "plugins", "plugins/examples"] {
        if let Ok(entries) = std::fs::read_dir(root.join(group)) {
            manifests.extend(entries.flatten().map(|e| e.path().join("Cargo.toml")));
        }
    }
    let mut missing = Vec::new();
    for manifest in manifests.into_iter().filter(|m| m.is_file()) {
        let text = std::fs::read_to_string(&manifest)
            .with_context(|| format!("cannot read {}", manifest.display()))?;
        if !text.lines().any(|l| l.trim() == "autotests = false") {
            continue;
        }
        let dir = manifest
            .parent()
            .map(|p| p.join("tests"))
            .unwrap_or_default();
        let suite = std::fs::read_to_string(dir.join("suite.rs")).with_context(|| {
            format!(
                "{}: autotests = false needs tests/suite.rs",
                manifest.display()
            )
        })?;
        for entry in std::fs::read_dir(&dir)?.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.ends_with(".rs")
                && name != "suite.rs"
                && !suite.contains(&format!("#[path = \"{name}\"]"))
            {
                missing.push(dir.join(name).display().to_string());
            }
        }
    }
    if !missing.is_empty() {
        bail!(
            "these test files are not named in their crate's tests/suite.rs, so they would never run: {}",
            missing.join(", ")
        );
    }
    Ok(())
}
