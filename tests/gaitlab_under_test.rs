//! The `gaitlab` command line, built for the end-to-end tests: the same
//! `gaitlab::main()` as the `gaitlab` binary.

#![forbid(unsafe_code)]

fn main() -> std::process::ExitCode {
    gaitlab::main()
}
