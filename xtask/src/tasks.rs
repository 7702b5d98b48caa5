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

    // One compilation serves clippy and the tests: `cargo build` with clippy's driver as
    // the workspace's rustc wrapper (what `cargo clippy` does for `cargo check`) lints
    // every workspace target while it compiles it, so the crates are not compiled once to
    // check and once to test (dependencies are built by plain rustc either way). Plugins
    // are cdylibs that tests load at run time, so they must exist before the tests;
    // `--all-targets` builds them with every test target and the features `cargo test`
    // uses, and the test step, with the same wrapper, builds nothing again.
    let lint = ClippyWrapper::find()?;
    let mut build = cargo();
    build.args(["build", "--workspace", "--all-targets"]);
    lint.apply(&mut build);
    timed(
        "cargo build --workspace --all-targets, linted by clippy -D warnings (plugins included)",
        build,
    )?;

    let mut tests = cargo();
    tests.args(["test", "--workspace"]);
    lint.apply(&mut tests);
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

/// Clippy's driver as `RUSTC_WORKSPACE_WRAPPER`, with `-D warnings`.
struct ClippyWrapper {
    driver: PathBuf,
}

impl ClippyWrapper {
    /// The `clippy-driver` of the active toolchain (in its sysroot's `bin`).
    fn find() -> Result<Self> {
        let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".to_owned());
        let out = Command::new(&rustc)
            .args(["--print", "sysroot"])
            .output()
            .with_context(|| format!("could not run `{rustc} --print sysroot`"))?;
        let sysroot = String::from_utf8(out.stdout).context("sysroot path is not UTF-8")?;
        let driver = Path::new(sysroot.trim())
            .join("bin")
            .join(format!("clippy-driver{}", std::env::consts::EXE_SUFFIX));
        if !driver.is_file() {
            bail!(
                "clippy is not installed for this toolchain ({} missing): `rustup component add clippy`",
                driver.display()
            );
        }
        Ok(Self { driver })
    }

    /// Makes `cmd`'s compilations of workspace crates go through clippy, failing on any
    /// warning (clippy's driver reads its own arguments from `CLIPPY_ARGS`, separated as
    /// `cargo clippy` separates them).
    fn apply(&self, cmd: &mut Command) {
        cmd.env("RUSTC_WORKSPACE_WRAPPER", &self.driver).env(
            "CLIPPY_ARGS",
            "-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__",
        );
    }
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
