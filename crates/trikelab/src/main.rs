//! The `trike` binary: parses arguments and calls [`trikelab::cli::run`].

use clap::Parser;
use std::process::ExitCode;

/// mimalloc instead of the system allocator: the simulations allocate many
/// small short-lived vectors per evaluation, and glibc's malloc/free took
/// about a fifth of a study's CPU time (docs/decisions/0004-allocator.md).
/// The library crates leave the choice to the program that links them.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    let cli = match trikelab::cli::Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() {
                trikelab::cli::EXIT_USAGE
            } else {
                0
            };
            let _ = e.print();
            return ExitCode::from(code as u8);
        }
    };
    let stdout = std::io::stdout();
    let stderr = std::io::stderr();
    let code = trikelab::cli::run(cli, &mut stdout.lock(), &mut stderr.lock());
    ExitCode::from(u8::try_from(code).unwrap_or(1))
}
