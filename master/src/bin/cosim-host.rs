//! `cosim-host`: the child process that hosts one isolated unit for `cosim`
//! (`isolate = true` on a `[[unit]]`, or `--isolate-all`). Started by the
//! master, never by hand; all of it is [`cosim::fmi::host`].
#![deny(unsafe_code)]

fn main() -> std::process::ExitCode {
    cosim::fmi::host::main()
}
