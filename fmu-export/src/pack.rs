//! Building unit crates and packing them into `.fmu` archives.
//!
//! A unit `<name>` is the library `units/<name>/` (an rlib any crate may
//! link) with its FMU crate `units/<name>/fmu/`: a `cdylib` named
//! `<name>_fmu` whose only content is `export_fmu!`. Packing: `cargo build
//! --release -p <name>_fmu`, load the built library, read its
//! `modelDescription.xml` from the `fmuExportModelDescription` symbol (FMI
//! 2.0) or `fmuExportModelDescription3` (FMI 3.0), so the XML always matches
//! the binary, and zip `modelDescription.xml` +
//! `binaries/<platform>/<modelIdentifier>.<ext>` into `<out>/<name>.fmu`,
//! written to a temporary file first and renamed, so no half-written `.fmu` is
//! ever left behind.
//!
//! The FMI 2.0 and the FMI 3.0 archive of a unit hold the same library (it
//! exports both function sets); they differ in the model description and the
//! platform folder (`linux64` against `x86_64-linux`, FMI 3.0 section 2.5.1).
//! Both are named `<name>.fmu`, so the two versions go to different `--out`
//! folders.
//!
//! Architecture invariant: the only module that runs cargo or writes archives.

use std::ffi::{c_char, CStr};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A failure of the packer, with what it concerned.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    /// A unit was asked for that `units/` does not hold.
    #[error("unknown unit `{name}`; known units: {known}")]
    UnknownUnit {
        /// The name asked for.
        name: String,
        /// The units found, comma-separated.
        known: String,
    },
    /// `cargo build` of the FMU crates ended with an error.
    #[error("building `{unit}` failed (cargo exit status {status}); the compiler output is above")]
    BuildFailed {
        /// The units of that build, comma-separated.
        unit: String,
        /// Cargo's exit status.
        status: String,
    },
    /// Cargo could not be started (the message of the operating system).
    #[error("cannot run cargo: {0}")]
    Cargo(String),
    /// The output folder cannot be created or written.
    #[error("output directory `{dir}`: {reason}")]
    OutputDir {
        /// The folder.
        dir: PathBuf,
        /// The I/O error.
        reason: String,
    },
    /// A built library cannot be read or loaded, or gives no model description.
    #[error("`{unit}`: {reason}")]
    Library {
        /// The unit whose library it is.
        unit: String,
        /// What failed.
        reason: String,
    },
    /// The `.fmu` archive cannot be written.
    #[error("writing `{file}`: {reason}")]
    Write {
        /// The archive being written.
        file: PathBuf,
        /// The I/O or zip error.
        reason: String,
    },
}

/// Which FMI version's model description and layout an archive gets.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Default)]
pub enum FmiVersion {
    /// FMI 2.0 (the default).
    #[default]
    Fmi2,
    /// FMI 3.0.
    Fmi3,
}

impl FmiVersion {
    /// The version from the command line's `--fmi` value: `2`, `2.0`, `3` or `3.0`.
    pub fn parse(s: &str) -> Result<FmiVersion, String> {
        match s {
            "2" | "2.0" => Ok(FmiVersion::Fmi2),
            "3" | "3.0" => Ok(FmiVersion::Fmi3),
            _ => Err(format!("`{s}` is not an FMI version this exporter writes (2 or 3)")),
        }
    }

    /// The symbol of the unit library that returns this version's model description.
    fn description_symbol(self) -> &'static [u8] {
        match self {
            FmiVersion::Fmi2 => b"fmuExportModelDescription\0",
            FmiVersion::Fmi3 => b"fmuExportModelDescription3\0",
        }
    }

    /// The platform folder name under `binaries/` (FMI 2.0: `linux64`; FMI 3.0: the platform tuple `x86_64-linux`).
    pub fn platform_folder(self) -> &'static str {
        let (fmi2, fmi3) = if cfg!(target_os = "windows") {
            ("win64", "x86_64-windows")
        } else if cfg!(target_os = "macos") {
            ("darwin64", if cfg!(target_arch = "aarch64") { "aarch64-darwin" } else { "x86_64-darwin" })
        } else {
            ("linux64", if cfg!(target_arch = "aarch64") { "aarch64-linux" } else { "x86_64-linux" })
        };
        match self {
            FmiVersion::Fmi2 => fmi2,
            FmiVersion::Fmi3 => fmi3,
        }
    }
}

/// The FMI 2.0 platform folder name under `binaries/` and the library file name pattern.
pub fn platform() -> (&'static str, &'static str, &'static str) {
    let plat = FmiVersion::Fmi2.platform_folder();
    if cfg!(target_os = "windows") {
        (plat, "", "dll")
    } else if cfg!(target_os = "macos") {
        (plat, "lib", "dylib")
    } else {
        (plat, "lib", "so")
    }
}

/// The workspace root this packer was built from (overridable with `--workspace`).
pub fn default_workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."))
}

/// The package that builds the FMU library of `unit`.
pub fn fmu_package(unit: &str) -> String {
    format!("{unit}_fmu")
}

/// Units under `<workspace>/units`: directories `units/<name>/` whose FMU
/// crate `fmu/Cargo.toml` declares a cdylib named `<name>_fmu`.
pub fn list_units(workspace: &Path) -> Vec<String> {
    let mut units = Vec::new();
    if let Ok(entries) = std::fs::read_dir(workspace.join("units")) {
        for e in entries.flatten() {
            let manifest = e.path().join("fmu").join("Cargo.toml");
            let Ok(text) = std::fs::read_to_string(&manifest) else { continue };
            let Ok(value) = text.parse::<toml::Table>() else { continue };
            let is_cdylib = value
                .get("lib")
                .and_then(|l| l.get("crate-type"))
                .and_then(|c| c.as_array())
                .is_some_and(|a| a.iter().any(|x| x.as_str() == Some("cdylib")));
            let name = value.get("package").and_then(|p| p.get("name")).and_then(|n| n.as_str());
            if let (true, Some(unit)) = (is_cdylib, name.and_then(|n| n.strip_suffix("_fmu"))) {
                units.push(unit.to_string());
            }
        }
    }
    units.sort();
    units
}

/// Options of one packing run.
pub struct PackOptions {
    /// The workspace whose `units/` are built (usually [`default_workspace`]).
    pub workspace: PathBuf,
    /// Where the `.fmu` files are written.
    pub out_dir: PathBuf,
    /// Cargo target directory (default: `<workspace>/target`, or `CARGO_TARGET_DIR`).
    pub target_dir: Option<PathBuf>,
    /// Build with `--release` (the profile folder under the target directory follows).
    pub release: bool,
    /// The FMI version of the archives.
    pub fmi: FmiVersion,
}

impl PackOptions {
    fn target_dir(&self) -> PathBuf {
        self.target_dir
            .clone()
            .or_else(|| std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from))
            .unwrap_or_else(|| self.workspace.join("target"))
    }
}

/// Check the names, prepare the output directory, build all units in one
/// cargo call, and write one `.fmu` per unit. Returns the written files.
pub fn pack(units: &[String], opts: &PackOptions) -> Result<Vec<PathBuf>, PackError> {
    let known = list_units(&opts.workspace);
    for u in units {
        if !known.contains(u) {
            return Err(PackError::UnknownUnit { name: u.clone(), known: known.join(", ") });
        }
    }
    prepare_out_dir(&opts.out_dir)?;
    build(units, opts)?;
    let profile = if opts.release { "release" } else { "debug" };
    let lib_dir = opts.target_dir().join(profile);
    units
        .iter()
        .map(|u| {
            let (_, prefix, ext) = platform();
            let lib = lib_dir.join(format!("{prefix}{}.{ext}", fmu_package(u)));
            write_fmu_version(u, &lib, &opts.out_dir, opts.fmi)
        })
        .collect()
}

fn prepare_out_dir(dir: &Path) -> Result<(), PackError> {
    std::fs::create_dir_all(dir).map_err(|e| PackError::OutputDir { dir: dir.to_path_buf(), reason: e.to_string() })?;
    // Probe that we can create files there before spending minutes building.
    let probe = dir.join(".fmu-export-probe");
    std::fs::write(&probe, b"").map_err(|e| PackError::OutputDir { dir: dir.to_path_buf(), reason: format!("not writable: {e}") })?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

fn build(units: &[String], opts: &PackOptions) -> Result<(), PackError> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.arg("build").arg("--lib").current_dir(&opts.workspace);
    if opts.release {
        cmd.arg("--release");
    }
    for u in units {
        cmd.arg("-p").arg(fmu_package(u));
    }
    cmd.arg("--target-dir").arg(opts.target_dir());
    let status = cmd.status().map_err(|e| PackError::Cargo(e.to_string()))?;
    if !status.success() {
        return Err(PackError::BuildFailed { unit: units.join(", "), status: status.to_string() });
    }
    Ok(())
}

/// Read the FMI 2.0 model description embedded in a built unit library.
pub fn model_description_of(lib: &Path) -> Result<String, String> {
    model_description_version(lib, FmiVersion::Fmi2)
}

/// Read the model description of version `fmi` embedded in a built unit library.
pub fn model_description_version(lib: &Path, fmi: FmiVersion) -> Result<String, String> {
    // SAFETY: loading a unit library runs no code but Rust's own static
    // initialisers (units have no constructors); the library is one this
    // workspace just built.
    let library = unsafe { libloading::Library::new(lib) }.map_err(|e| format!("cannot load `{}`: {e}", lib.display()))?;
    // SAFETY: the symbol is generated by `export_fmu!` with exactly this signature.
    let symbol = fmi.description_symbol();
    let name = String::from_utf8_lossy(&symbol[..symbol.len() - 1]).into_owned();
    let f: libloading::Symbol<unsafe extern "C" fn() -> *const c_char> = unsafe { library.get(symbol) }
        .map_err(|e| format!("`{}` has no {name} (is `export_fmu!` invoked?): {e}", lib.display()))?;
    // SAFETY: the function returns a pointer to a static NUL-terminated string that lives as long as the library.
    let xml = unsafe { CStr::from_ptr(f()) }.to_string_lossy().into_owned();
    if xml.starts_with("<!-- invalid") {
        return Err(xml);
    }
    Ok(xml)
}

fn model_identifier(xml: &str) -> Option<String> {
    let at = xml.find("modelIdentifier=\"")? + "modelIdentifier=\"".len();
    let end = xml[at..].find('"')?;
    Some(xml[at..at + end].to_string())
}

/// Zip one built library into the FMI 2.0 `<out>/<unit>.fmu` (temporary file, then rename).
pub fn write_fmu(unit: &str, lib: &Path, out_dir: &Path) -> Result<PathBuf, PackError> {
    write_fmu_version(unit, lib, out_dir, FmiVersion::Fmi2)
}

/// Zip one built library into `<out>/<unit>.fmu` of version `fmi` (temporary file, then rename).
pub fn write_fmu_version(unit: &str, lib: &Path, out_dir: &Path, fmi: FmiVersion) -> Result<PathBuf, PackError> {
    let err = |reason: String| PackError::Library { unit: unit.to_string(), reason };
    let xml = model_description_version(lib, fmi).map_err(err)?;
    let id = model_identifier(&xml).ok_or_else(|| PackError::Library { unit: unit.into(), reason: "no modelIdentifier in the XML".into() })?;
    let binary = std::fs::read(lib).map_err(|e| PackError::Library { unit: unit.into(), reason: e.to_string() })?;
    let (_, _, ext) = platform();
    let plat = fmi.platform_folder();
    let dest = out_dir.join(format!("{unit}.fmu"));
    let tmp = out_dir.join(format!(".{unit}.fmu.partial"));
    let write = || -> Result<(), String> {
        let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
        let mut zip = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        zip.start_file("modelDescription.xml", opts).map_err(|e| e.to_string())?;
        zip.write_all(xml.as_bytes()).map_err(|e| e.to_string())?;
        zip.add_directory("resources/", opts).map_err(|e| e.to_string())?;
        zip.start_file(format!("binaries/{plat}/{id}.{ext}"), opts).map_err(|e| e.to_string())?;
        zip.write_all(&binary).map_err(|e| e.to_string())?;
        zip.finish().map_err(|e| e.to_string())?;
        Ok(())
    };
    if let Err(reason) = write() {
        let _ = std::fs::remove_file(&tmp);
        return Err(PackError::Write { file: dest, reason });
    }
    std::fs::rename(&tmp, &dest).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        PackError::Write { file: dest.clone(), reason: e.to_string() }
    })?;
    Ok(dest)
}
