//! `fmu-export`: build units and write one FMI 2.0 (default) or FMI 3.0
//! co-simulation `.fmu` each.
//!
//! ```text
//! fmu-export --all --out dist
//! fmu-export --all --fmi 3 --out dist-fmi3
//! fmu-export combustion journal_bearing --out dist
//! fmu-export --list
//! ```
//! Both versions name the archive `<unit>.fmu`; give each its own `--out`.
//! Exit code 0 on success, 2 on bad input or failure (unknown unit, build
//! failure, unwritable output directory); no half-written `.fmu` is left.

use clap::Parser;
use fmu_export::pack::{default_workspace, list_units, pack, FmiVersion, PackOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "fmu-export", version, about = "Build co-simulation units and pack them as FMI 2.0 or FMI 3.0 FMUs")]
struct Args {
    /// Units to export (crate names under units/).
    units: Vec<String>,
    /// Export every unit.
    #[arg(long)]
    all: bool,
    /// Output directory for the .fmu files.
    #[arg(long, default_value = "dist")]
    out: PathBuf,
    /// Workspace root holding units/ (default: the one this tool was built from).
    #[arg(long)]
    workspace: Option<PathBuf>,
    /// Cargo target directory.
    #[arg(long)]
    target_dir: Option<PathBuf>,
    /// Build in debug mode instead of release.
    #[arg(long)]
    debug: bool,
    /// FMI version of the FMUs: 2 (default) or 3. Both are named <unit>.fmu: use a separate --out per version.
    #[arg(long, default_value = "2", value_parser = FmiVersion::parse)]
    fmi: FmiVersion,
    /// List the units that can be exported, and exit.
    #[arg(long)]
    list: bool,
}

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(a) => a,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    let workspace = args.workspace.clone().unwrap_or_else(default_workspace);
    let known = list_units(&workspace);
    if args.list {
        for u in &known {
            println!("{u}");
        }
        return ExitCode::SUCCESS;
    }
    let units = if args.all { known } else { args.units.clone() };
    if units.is_empty() {
        eprintln!("fmu-export: name the units to export, or pass --all (see --list)");
        return ExitCode::from(2);
    }
    let opts = PackOptions { workspace, out_dir: args.out.clone(), target_dir: args.target_dir.clone(), release: !args.debug, fmi: args.fmi };
    match pack(&units, &opts) {
        Ok(files) => {
            for f in files {
                println!("{}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fmu-export: {e}");
            ExitCode::from(2)
        }
    }
}
