//! The `gaitlab` binary: the command line of [`gaitlab`] (its library holds
//! every subcommand; see `src/lib.rs`).

#![forbid(unsafe_code)]

fn main() -> std::process::ExitCode {
    gaitlab::main()
}
