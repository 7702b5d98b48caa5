//! The c-euclid example plugin is written in C (`c_euclid.c`); this package exists so that
//! `cargo build --workspace` compiles it (see `build.rs`). It holds no Rust code besides
//! the path of the library it built, for tests.

/// Where `build.rs` put `libc_euclid.so`.
pub const LIBRARY_PATH: &str = env!("TMPNAV_C_EUCLID_SO");

/// The C source, for tests that compile it themselves (e.g. with `-Werror`).
pub const SOURCE_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/c_euclid.c");
