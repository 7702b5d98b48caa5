//! Building the test plugins: C fixtures are compiled here with the system C compiler,
//! Rust fixtures are cargo examples of this package (built by `cargo test`).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn include_dir() -> PathBuf {
    workspace_root().join("crates/abi/include")
}

/// A fresh directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tmpnav-host-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A directory in `dir` holding the copy of the 1.0 header (the abi crate's test fixture)
/// under the name `tmpnav_plugin.h`, for building plugins as they were built under 1.0.
pub fn include_dir_1_0(dir: &Path) -> PathBuf {
    let include = dir.join("include-1.0");
    std::fs::create_dir_all(&include).unwrap();
    std::fs::copy(
        workspace_root().join("crates/abi/tests/fixtures/tmpnav_plugin_1_0.h"),
        include.join("tmpnav_plugin.h"),
    )
    .unwrap();
    include
}

/// A directory in `dir` holding the copy of the 1.1 header (the abi crate's test fixture)
/// under the name `tmpnav_plugin.h`, for building plugins as they were built under 1.1.
pub fn include_dir_1_1(dir: &Path) -> PathBuf {
    let include = dir.join("include-1.1");
    std::fs::create_dir_all(&include).unwrap();
    std::fs::copy(
        workspace_root().join("crates/abi/tests/fixtures/tmpnav_plugin_1_1.h"),
        include.join("tmpnav_plugin.h"),
    )
    .unwrap();
    include
}

/// Compile C `source` into `out` as a shared object (strict warnings).
pub fn compile_c(source: &Path, defines: &[&str], out: &Path) -> PathBuf {
    compile_c_with(&include_dir(), source, defines, out)
}

/// [`compile_c`] against the header in `include`.
pub fn compile_c_with(include: &Path, source: &Path, defines: &[&str], out: &Path) -> PathBuf {
    let mut command = Command::new("cc");
    command.args([
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-Wno-unused-function",
        "-Wno-unused-const-variable",
        "-Wno-unused-variable",
        "-shared",
        "-fPIC",
        "-O1",
    ]);
    command.arg("-I").arg(include);
    for define in defines {
        command.arg(format!("-D{define}"));
    }
    command.arg(source).arg("-o").arg(out).arg("-lm");
    let output = command.output().expect("a C compiler `cc` on PATH");
    assert!(
        output.status.success(),
        "cc failed for {}:\n{}",
        source.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    out.to_owned()
}

/// `tests/fixtures/broken.c` built with `-D<define>` (or intact), as `lib<stem>.so` in `dir`.
pub fn c_fixture(dir: &Path, stem: &str, defines: &[&str]) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/broken.c");
    compile_c(&source, defines, &dir.join(format!("lib{stem}.so")))
}

/// `tests/fixtures/broken.c` built against the 1.0 header (a 1.0 plugin).
pub fn c_fixture_1_0(dir: &Path, stem: &str, defines: &[&str]) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/broken.c");
    let include = include_dir_1_0(dir);
    compile_c_with(
        &include,
        &source,
        defines,
        &dir.join(format!("lib{stem}.so")),
    )
}

/// `tests/fixtures/broken.c` built against the 1.1 header (a 1.1 plugin).
pub fn c_fixture_1_1(dir: &Path, stem: &str, defines: &[&str]) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/broken.c");
    let include = include_dir_1_1(dir);
    compile_c_with(
        &include,
        &source,
        defines,
        &dir.join(format!("lib{stem}.so")),
    )
}

/// A directory in `dir` holding the copy of the 1.2 header (the abi crate's test fixture)
/// under the name `tmpnav_plugin.h`, for building plugins as they were built under 1.2.
pub fn include_dir_1_2(dir: &Path) -> PathBuf {
    let include = dir.join("include-1.2");
    std::fs::create_dir_all(&include).unwrap();
    std::fs::copy(
        workspace_root().join("crates/abi/tests/fixtures/tmpnav_plugin_1_2.h"),
        include.join("tmpnav_plugin.h"),
    )
    .unwrap();
    include
}

/// `tests/fixtures/broken.c` built against the 1.2 header (a 1.2 plugin).
pub fn c_fixture_1_2(dir: &Path, stem: &str, defines: &[&str]) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/broken.c");
    let include = include_dir_1_2(dir);
    compile_c_with(
        &include,
        &source,
        defines,
        &dir.join(format!("lib{stem}.so")),
    )
}

/// The frozen 1.2 source of c-euclid (`tests/fixtures/c_euclid_1_2.c`) built against the
/// 1.2 header, as a plugin author built it before ABI 1.3.
pub fn c_euclid_1_2(dir: &Path) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/c_euclid_1_2.c");
    let include = include_dir_1_2(dir);
    compile_c_with(&include, &source, &[], &dir.join("libc_euclid_1_2.so"))
}

/// A directory in `dir` holding the copy of the 1.3 header (the abi crate's test fixture)
/// under the name `tmpnav_plugin.h`, for building plugins as they were built under 1.3.
pub fn include_dir_1_3(dir: &Path) -> PathBuf {
    let include = dir.join("include-1.3");
    std::fs::create_dir_all(&include).unwrap();
    std::fs::copy(
        workspace_root().join("crates/abi/tests/fixtures/tmpnav_plugin_1_3.h"),
        include.join("tmpnav_plugin.h"),
    )
    .unwrap();
    include
}

/// The frozen 1.3 source of c-euclid (`tests/fixtures/c_euclid_1_3.c`) built against the
/// 1.3 header, as a plugin author built it before ABI 1.4.
pub fn c_euclid_1_3(dir: &Path) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/c_euclid_1_3.c");
    let include = include_dir_1_3(dir);
    compile_c_with(&include, &source, &[], &dir.join("libc_euclid_1_3.so"))
}

/// The frozen 1.1 source of c-euclid (`tests/fixtures/c_euclid_1_1.c`) built against the
/// 1.1 header, as a plugin author built it before ABI 1.2.
pub fn c_euclid_1_1(dir: &Path) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/c_euclid_1_1.c");
    let include = include_dir_1_1(dir);
    compile_c_with(&include, &source, &[], &dir.join("libc_euclid_1_1.so"))
}

/// The frozen 1.0 source of c-euclid (`tests/fixtures/c_euclid_1_0.c`) built against the
/// 1.0 header, as a plugin author built it before ABI 1.1.
pub fn c_euclid_1_0(dir: &Path) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/c_euclid_1_0.c");
    let include = include_dir_1_0(dir);
    compile_c_with(&include, &source, &[], &dir.join("libc_euclid_1_0.so"))
}

/// The c-euclid example compiled from its source (the same file cargo builds).
pub fn c_euclid(dir: &Path) -> PathBuf {
    let source = workspace_root().join("plugins/examples/c-euclid/c_euclid.c");
    compile_c(&source, &[], &dir.join("libc_euclid.so"))
}

/// A Rust fixture library built by cargo as an example of this package.
pub fn rust_fixture(name: &str) -> PathBuf {
    // The test binary is target/<profile>/deps/<test>-<hash>.
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().and_then(Path::parent).unwrap();
    let path = profile_dir.join("examples").join(format!("lib{name}.so"));
    assert!(
        path.is_file(),
        "{} is missing: `cargo test -p tmpnav-host` builds it",
        path.display()
    );
    path
}

/// Whether `path` is mapped into this process (i.e. the library is loaded).
pub fn is_mapped(path: &Path) -> bool {
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap();
    let canonical = path.canonicalize().unwrap();
    maps.lines()
        .any(|line| line.ends_with(canonical.to_str().unwrap()))
}

/// The office scenario of the repository (regions are what the example plugins read).
pub fn office_scenario() -> String {
    std::fs::read_to_string(workspace_root().join("scenarios/office.json")).unwrap()
}
