//! `cosim`: the command line, [`cosim::cli`], run with this process's
//! environment: its own path for sweep points, the default isolation host
//! lookup, and SIGINT / SIGTERM handlers installed by the commands that can be
//! interrupted (the library never installs them).
#![deny(unsafe_code)]

fn main() -> std::process::ExitCode {
    let code = cosim::cli::main(std::env::args_os().collect(), &cosim::cli::Env::process());
    std::process::ExitCode::from(code.0)
}
