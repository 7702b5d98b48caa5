//! Compile `c_euclid.c` into a shared object with the C compiler the `cc` crate finds,
//! and put it where tmpnav looks for plugins by name: `target/<profile>/libc_euclid.so`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("set by cargo"));
    let source = manifest.join("c_euclid.c");
    let include = manifest.join("../../../crates/abi/include");
    println!("cargo:rerun-if-changed={}", source.display());
    println!(
        "cargo:rerun-if-changed={}",
        include.join("tmpnav_plugin.h").display()
    );

    // OUT_DIR is target/<profile>/build/<package>-<hash>/out: the profile directory is
    // three levels up. That is where `cargo build` puts the Rust plugins too.
    let profile_dir = out_dir
        .ancestors()
        .nth(3)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| out_dir.clone());
    let library = profile_dir.join("libc_euclid.so");

    let compiler = cc::Build::new()
        .pic(true)
        .opt_level(2)
        .warnings(true)
        .extra_warnings(true)
        .get_compiler();
    let mut command: Command = compiler.to_command();
    command
        .arg("-std=c99")
        .arg("-shared")
        .arg("-I")
        .arg(&include)
        .arg(&source)
        .arg("-o")
        .arg(&library)
        .arg("-lm");
    let status = command
        .status()
        .unwrap_or_else(|e| panic!("cannot run the C compiler {:?}: {e}", compiler.path()));
    if !status.success() {
        panic!("compiling {} failed ({status})", source.display());
    }
    println!("cargo:rustc-env=TMPNAV_C_EUCLID_SO={}", library.display());
}
