//! The commands (`omis render`, `info`, `merge`, `bench`, `stress`,
//! `compare`, `view`): the top layer. Only `main.rs` uses it; each command
//! takes its options struct, calls the library and prints. The library below
//! never prints.

/// `println!` that returns the write's error (a closed pipe ends the
/// command: `main` exits quietly on it) instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($t)*)?
    }};
}

/// `print!` likewise.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout(), $($t)*)?
    }};
}

pub mod bench;
pub mod cli;
pub mod common;
pub mod compare;
pub mod gen_assets;
pub mod gen_scene;
pub mod info;
pub mod merge;
pub mod render;
pub mod stress;
pub mod viewer;
