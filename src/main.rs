use std::process::ExitCode;

fn main() -> ExitCode {
    vislab::cli::main()
}
