//! Opening an FMU: a `.fmu` archive (extracted once into a cache keyed by the
//! SHA-256 of the archive) or an unpacked folder; parsing its model
//! description; loading `binaries/<platform>/<modelIdentifier>.<ext>` and
//! binding every FMI 2.0 co-simulation function (and the model-exchange functions
//! when the FMU has `<ModelExchange>`; an ME-only FMU needs no `fmi2DoStep`), or for an FMI 3.0 FMU
//! (`binaries/x86_64-linux/`) the FMI 3.0 co-simulation functions this
//! master calls ([`Fmi3Functions`]; with `<ModelExchange>` also the FMI 3.0
//! model-exchange ones, [`Fmi3MeFunctions`]; an ME-only FMU needs no
//! `fmi3InstantiateCoSimulation` or `fmi3DoStep`).
//!
//! Architecture invariant: every failure names the FMU and the cause
//! ([`ImportError`]); `unsafe` only where the library is loaded and symbols are bound.

use super::ffi;
use super::md::{self, ModelDescription};
use fmi_sys::fmi3;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Why an FMU cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// Reading the archive or folder, or writing the extraction cache, failed.
    #[error("{fmu}: {source}")]
    Io {
        /// The FMU as the scenario named it.
        fmu: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    #[error("{fmu}: corrupt FMU archive: {reason}")]
    /// The file is not a readable zip archive.
    CorruptArchive {
        /// The FMU.
        fmu: PathBuf,
        /// The zip reader's error.
        reason: String,
    },
    #[error("{fmu}: no modelDescription.xml in the FMU")]
    /// The archive or folder has no `modelDescription.xml` at its root.
    NoModelDescription {
        /// The FMU.
        fmu: PathBuf,
    },
    #[error("{fmu}: {source}")]
    /// `modelDescription.xml` is malformed or describes an FMU the master cannot run.
    ModelDescription {
        /// The FMU.
        fmu: PathBuf,
        /// What is wrong in the description.
        source: md::MdError,
    },
    #[error("{fmu}: no binary for this platform: expected {expected} (found: {found})")]
    /// No shared library for this platform under `binaries/`.
    MissingBinary {
        /// The FMU.
        fmu: PathBuf,
        /// The path looked for, `binaries/<platform>/<modelIdentifier>.<ext>`.
        expected: String,
        /// What `binaries/` holds instead.
        found: String,
    },
    #[error("{fmu}: cannot load {binary}: {reason}")]
    /// The shared library exists but cannot be loaded (wrong architecture,
    /// missing dependency): `reason` is the loader's message (`dlerror`), and
    /// for a missing dependency its name and the `ldd` hint.
    Load {
        /// The FMU.
        fmu: PathBuf,
        /// The library file.
        binary: PathBuf,
        /// The loader's error.
        reason: String,
    },
    #[error("{fmu}: the binary does not export `{symbol}` (required by the FMI interface it declares)")]
    /// A function FMI 2.0 or 3.0 co-simulation (or FMI 2.0 model exchange) requires is not exported.
    MissingSymbol {
        /// The FMU.
        fmu: PathBuf,
        /// The missing function, e.g. `fmi2DoStep`.
        symbol: String,
    },
}

/// The platform folder under `binaries/` for this build.
pub fn platform() -> (&'static str, &'static str) {
    if cfg!(target_os = "windows") {
        ("win64", "dll")
    } else if cfg!(target_os = "macos") {
        ("darwin64", "dylib")
    } else {
        ("linux64", "so")
    }
}

/// The platform folder under `binaries/` for FMI 3.0 (`<arch>-<os>`).
pub fn platform3() -> (&'static str, &'static str) {
    if cfg!(target_os = "windows") {
        ("x86_64-windows", "dll")
    } else if cfg!(target_os = "macos") {
        if cfg!(target_arch = "aarch64") {
            ("aarch64-darwin", "dylib")
        } else {
            ("x86_64-darwin", "dylib")
        }
    } else if cfg!(target_arch = "aarch64") {
        ("aarch64-linux", "so")
    } else {
        ("x86_64-linux", "so")
    }
}

/// The bound functions of an FMU's library, by FMI version.
pub enum Functions {
    /// An FMI 2.0 library.
    Fmi2(Box<Fmi2Functions>),
    /// An FMI 3.0 library.
    Fmi3(Box<Fmi3Functions>),
}

/// Bound FMI 3.0 co-simulation functions of one shared library (those this
/// master calls; the capability-dependent ones `None` when not declared).
#[derive(Clone, Copy)]
pub struct Fmi3Functions {
    /// `fmi3InstantiateCoSimulation` (`None` for a model-exchange-only FMU).
    pub instantiate: Option<fmi3::InstantiateCoSimulation>,
    /// `fmi3FreeInstance`.
    pub free_instance: fmi3::FreeInstance,
    /// `fmi3EnterInitializationMode`.
    pub enter_initialization_mode: fmi3::EnterInitializationMode,
    /// `fmi3ExitInitializationMode`.
    pub exit_initialization_mode: fmi3::InstanceFn,
    /// `fmi3Terminate`.
    pub terminate: fmi3::InstanceFn,
    /// `fmi3GetFloat64`.
    pub get_float64: fmi3::Get<f64>,
    /// `fmi3SetFloat64`.
    pub set_float64: fmi3::Set<f64>,
    /// `fmi3GetFloat32`.
    pub get_float32: fmi3::Get<f32>,
    /// `fmi3SetFloat32`.
    pub set_float32: fmi3::Set<f32>,
    /// `fmi3GetInt8`.
    pub get_int8: fmi3::Get<i8>,
    /// `fmi3SetInt8`.
    pub set_int8: fmi3::Set<i8>,
    /// `fmi3GetUInt8`.
    pub get_uint8: fmi3::Get<u8>,
    /// `fmi3SetUInt8`.
    pub set_uint8: fmi3::Set<u8>,
    /// `fmi3GetInt16`.
    pub get_int16: fmi3::Get<i16>,
    /// `fmi3SetInt16`.
    pub set_int16: fmi3::Set<i16>,
    /// `fmi3GetUInt16`.
    pub get_uint16: fmi3::Get<u16>,
    /// `fmi3SetUInt16`.
    pub set_uint16: fmi3::Set<u16>,
    /// `fmi3GetInt32`.
    pub get_int32: fmi3::Get<i32>,
    /// `fmi3SetInt32`.
    pub set_int32: fmi3::Set<i32>,
    /// `fmi3GetUInt32`.
    pub get_uint32: fmi3::Get<u32>,
    /// `fmi3SetUInt32`.
    pub set_uint32: fmi3::Set<u32>,
    /// `fmi3GetInt64` (Int64 and Enumerations).
    pub get_int64: fmi3::Get<i64>,
    /// `fmi3SetInt64` (Int64 and Enumerations).
    pub set_int64: fmi3::Set<i64>,
    /// `fmi3GetUInt64`.
    pub get_uint64: fmi3::Get<u64>,
    /// `fmi3SetUInt64`.
    pub set_uint64: fmi3::Set<u64>,
    /// `fmi3GetBinary`.
    pub get_binary: fmi3::GetBinary,
    /// `fmi3SetBinary`.
    pub set_binary: fmi3::SetBinary,
    /// `fmi3GetBoolean`, bound with `u8` values (C `bool` is one byte): the
    /// master reads the bytes and never trusts an FMU to write only 0 or 1.
    pub get_boolean: fmi3::Get<u8>,
    /// `fmi3SetBoolean`.
    pub set_boolean: fmi3::Set<bool>,
    /// `fmi3GetString`.
    pub get_string: fmi3::Get<fmi3::fmi3String>,
    /// `fmi3SetString`.
    pub set_string: fmi3::Set<fmi3::fmi3String>,
    /// `fmi3DoStep` (`None` for a model-exchange-only FMU).
    pub do_step: Option<fmi3::DoStep>,
    /// `fmi3GetFMUState` (when `canGetAndSetFMUState`).
    pub get_fmu_state: Option<fmi3::GetFMUState>,
    /// `fmi3SetFMUState` (when `canGetAndSetFMUState`).
    pub set_fmu_state: Option<fmi3::SetFMUState>,
    /// `fmi3FreeFMUState` (when `canGetAndSetFMUState`).
    pub free_fmu_state: Option<fmi3::FreeFMUState>,
    /// `fmi3GetDirectionalDerivative` (when `providesDirectionalDerivatives`).
    pub get_directional_derivative: Option<fmi3::GetDerivative>,
    /// The co-simulation event-mode functions (`fmi3EnterEventMode`,
    /// `fmi3UpdateDiscreteStates`, `fmi3EnterStepMode`), when all three are
    /// exported; asked for only by a unit run with `event_mode` (fmi/local3.rs).
    pub event_mode: Option<Fmi3EventFunctions>,
    /// The model-exchange functions, when the FMU has `<ModelExchange>` (all required then).
    pub me: Option<Fmi3MeFunctions>,
}

/// The functions of FMI 3.0 co-simulation's event mode (FMI 3.0.2 section 4.2.4).
#[derive(Clone, Copy)]
pub struct Fmi3EventFunctions {
    /// `fmi3EnterEventMode`.
    pub enter_event_mode: fmi3::InstanceFn,
    /// `fmi3UpdateDiscreteStates`.
    pub update_discrete_states: fmi3::UpdateDiscreteStates,
    /// `fmi3EnterStepMode`.
    pub enter_step_mode: fmi3::InstanceFn,
}

/// Bound FMI 3.0 model-exchange functions (FMI 3.0.2 section 3.2), the calls
/// the master's wrapper of a model-exchange unit makes ([`super::me3`]).
#[derive(Clone, Copy)]
pub struct Fmi3MeFunctions {
    /// `fmi3InstantiateModelExchange`.
    pub instantiate: fmi3::InstantiateModelExchange,
    /// `fmi3EnterEventMode`.
    pub enter_event_mode: fmi3::InstanceFn,
    /// `fmi3UpdateDiscreteStates`.
    pub update_discrete_states: fmi3::UpdateDiscreteStates,
    /// `fmi3EnterContinuousTimeMode`.
    pub enter_continuous_time_mode: fmi3::InstanceFn,
    /// `fmi3CompletedIntegratorStep`.
    pub completed_integrator_step: fmi3::CompletedIntegratorStep,
    /// `fmi3SetTime`.
    pub set_time: fmi3::SetTime,
    /// `fmi3SetContinuousStates`.
    pub set_continuous_states: fmi3::SetRealVector,
    /// `fmi3GetContinuousStateDerivatives`.
    pub get_continuous_state_derivatives: fmi3::GetRealVector,
    /// `fmi3GetEventIndicators`.
    pub get_event_indicators: fmi3::GetRealVector,
    /// `fmi3GetContinuousStates`.
    pub get_continuous_states: fmi3::GetRealVector,
    /// `fmi3GetNominalsOfContinuousStates`.
    pub get_nominals_of_continuous_states: fmi3::GetRealVector,
    /// `fmi3GetNumberOfEventIndicators`.
    pub get_number_of_event_indicators: fmi3::GetNumber,
    /// `fmi3GetNumberOfContinuousStates`.
    pub get_number_of_continuous_states: fmi3::GetNumber,
}

/// Bound FMI 2.0 CS functions of one shared library.
#[derive(Clone, Copy)]
pub struct Fmi2Functions {
    /// `fmi2GetTypesPlatform`.
    pub get_types_platform: ffi::GetTypesPlatform,
    /// `fmi2GetVersion`.
    pub get_version: ffi::GetVersion,
    /// `fmi2SetDebugLogging`.
    pub set_debug_logging: ffi::SetDebugLogging,
    /// `fmi2Instantiate`.
    pub instantiate: ffi::Instantiate,
    /// `fmi2FreeInstance`.
    pub free_instance: ffi::FreeInstance,
    /// `fmi2SetupExperiment`.
    pub setup_experiment: ffi::SetupExperiment,
    /// `fmi2EnterInitializationMode`.
    pub enter_initialization_mode: ffi::ComponentFn,
    /// `fmi2ExitInitializationMode`.
    pub exit_initialization_mode: ffi::ComponentFn,
    /// `fmi2Terminate`.
    pub terminate: ffi::ComponentFn,
    /// `fmi2Reset`.
    pub reset: ffi::ComponentFn,
    /// `fmi2GetReal`.
    pub get_real: ffi::GetReal,
    /// `fmi2GetInteger`.
    pub get_integer: ffi::GetInteger,
    /// `fmi2GetBoolean`.
    pub get_boolean: ffi::GetBoolean,
    /// `fmi2GetString`.
    pub get_string: ffi::GetString,
    /// `fmi2SetReal`.
    pub set_real: ffi::SetReal,
    /// `fmi2SetInteger`.
    pub set_integer: ffi::SetInteger,
    /// `fmi2SetBoolean`.
    pub set_boolean: ffi::SetBoolean,
    /// `fmi2SetString`.
    pub set_string: ffi::SetString,
    /// `fmi2DoStep`.
    pub do_step: Option<ffi::DoStep>,
    /// `fmi2CancelStep`.
    pub cancel_step: Option<ffi::ComponentFn>,
    /// `fmi2GetStatus`.
    pub get_status: Option<ffi::GetStatus>,
    /// `fmi2GetRealStatus`.
    pub get_real_status: Option<ffi::GetRealStatus>,
    /// `fmi2GetBooleanStatus`.
    pub get_boolean_status: Option<ffi::GetBooleanStatus>,
    // Capability-dependent functions (every FMI 2.0 binary exports them, but
    // only the declared capabilities are relied on).
    /// `fmi2GetFMUstate` (`None` when the library does not export it; used only when the capability is declared).
    pub get_fmu_state: Option<ffi::GetFMUstate>,
    /// `fmi2SetFMUstate` (`None` when the library does not export it; used only when the capability is declared).
    pub set_fmu_state: Option<ffi::SetFMUstate>,
    /// `fmi2FreeFMUstate` (`None` when the library does not export it; used only when the capability is declared).
    pub free_fmu_state: Option<ffi::FreeFMUstate>,
    /// `fmi2SerializedFMUstateSize` (`None` when the library does not export it; used only when the capability is declared).
    pub serialized_fmu_state_size: Option<ffi::SerializedFMUstateSize>,
    /// `fmi2SerializeFMUstate` (`None` when the library does not export it; used only when the capability is declared).
    pub serialize_fmu_state: Option<ffi::SerializeFMUstate>,
    /// `fmi2DeSerializeFMUstate` (`None` when the library does not export it; used only when the capability is declared).
    pub de_serialize_fmu_state: Option<ffi::DeSerializeFMUstate>,
    /// `fmi2GetDirectionalDerivative` (`None` when the library does not export it; used only when the capability is declared).
    pub get_directional_derivative: Option<ffi::GetDirectionalDerivative>,
    /// `fmi2SetRealInputDerivatives` (`None` when the library does not export it; used only when the capability is declared).
    pub set_real_input_derivatives: Option<ffi::RealDerivatives>,
    /// `fmi2GetRealOutputDerivatives` (`None` when the library does not export it; used only when the capability is declared).
    pub get_real_output_derivatives: Option<ffi::GetRealOutputDerivatives>,
    /// The model-exchange functions, when the FMU has `<ModelExchange>` (all required then).
    pub me: Option<Fmi2MeFunctions>,
}

/// Bound FMI 2.0 model-exchange functions (FMI 2.0.4 section 3.2.1), the calls
/// the master's wrapper of a model-exchange unit makes ([`super::me`]).
#[derive(Clone, Copy)]
pub struct Fmi2MeFunctions {
    /// `fmi2EnterEventMode`.
    pub enter_event_mode: ffi::ComponentFn,
    /// `fmi2NewDiscreteStates`.
    pub new_discrete_states: ffi::NewDiscreteStates,
    /// `fmi2EnterContinuousTimeMode`.
    pub enter_continuous_time_mode: ffi::ComponentFn,
    /// `fmi2CompletedIntegratorStep`.
    pub completed_integrator_step: ffi::CompletedIntegratorStep,
    /// `fmi2SetTime`.
    pub set_time: ffi::SetTime,
    /// `fmi2SetContinuousStates`.
    pub set_continuous_states: ffi::SetContinuousStates,
    /// `fmi2GetDerivatives`.
    pub get_derivatives: ffi::GetRealVector,
    /// `fmi2GetEventIndicators`.
    pub get_event_indicators: ffi::GetRealVector,
    /// `fmi2GetContinuousStates`.
    pub get_continuous_states: ffi::GetRealVector,
    /// `fmi2GetNominalsOfContinuousStates`.
    pub get_nominals_of_continuous_states: ffi::GetRealVector,
}

/// An opened FMU: its folder, description and, when loaded in this process,
/// its bound library ([`Fmu::load`]; an isolated unit's FMU is only opened,
/// [`Fmu::open`], and its library loaded in the host). Shared (`Arc`) by all
/// instances of the FMU.
pub struct Fmu {
    /// The path the user gave (archive or folder), for messages.
    pub source: PathBuf,
    /// The unpacked folder.
    pub dir: PathBuf,
    /// Its model description.
    pub md: ModelDescription,
    /// The bound functions of its library (used by the in-process units), and
    /// the library, kept loaded as long as the function pointers are used.
    /// `None`: not loaded in this process.
    loaded: Option<(Functions, libloading::Library)>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("source", &self.source)
            .field("model", &self.md.model_name)
            .finish()
    }
}

/// Where extracted archives are cached: `$COSIM_CACHE_DIR`, else
/// `$XDG_CACHE_HOME/cosim`, else `~/.cache/cosim`, else the system temp dir.
pub fn cache_root() -> PathBuf {
    if let Some(d) = std::env::var_os("COSIM_CACHE_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("cosim");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".cache").join("cosim");
    }
    std::env::temp_dir().join("cosim-cache")
}

/// Read only the model description of an FMU (archive or folder), without loading its binary.
pub fn read_model_description(path: &Path) -> Result<(PathBuf, ModelDescription), ImportError> {
    let dir = unpack(path)?;
    let xml_path = dir.join("modelDescription.xml");
    let xml = std::fs::read_to_string(&xml_path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => ImportError::NoModelDescription {
            fmu: path.to_path_buf(),
        },
        _ => ImportError::Io {
            fmu: path.to_path_buf(),
            source: e,
        },
    })?;
    let md = md::parse(&xml).map_err(|source| ImportError::ModelDescription {
        fmu: path.to_path_buf(),
        source,
    })?;
    Ok((dir, md))
}

/// The unpacked folder of an FMU: the folder itself, or the cache entry of an archive.
pub fn unpack(path: &Path) -> Result<PathBuf, ImportError> {
    let io = |e| ImportError::Io {
        fmu: path.to_path_buf(),
        source: e,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_dir() {
        return Ok(path.to_path_buf());
    }
    let bytes = std::fs::read(path).map_err(io)?;
    let hash = Sha256::digest(&bytes);
    let hex: String = hash.iter().map(|b| format!("{b:02x}")).collect();
    let root = cache_root();
    let target = root.join(&hex);
    if target.join(".complete").exists() {
        return Ok(target);
    }
    std::fs::create_dir_all(&root).map_err(io)?;
    // Extract into a private folder, then rename into place (another process, or
    // another thread of this one, may race us: the name has both).
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = root.join(format!(".{hex}.{}.{k}.tmp", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let corrupt = |reason: String| ImportError::CorruptArchive {
        fmu: path.to_path_buf(),
        reason,
    };
    let mut archive =
        zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(|e| corrupt(e.to_string()))?;
    archive.extract(&tmp).map_err(|e| {
        let _ = std::fs::remove_dir_all(&tmp);
        corrupt(e.to_string())
    })?;
    std::fs::write(tmp.join(".complete"), b"").map_err(io)?;
    match std::fs::rename(&tmp, &target) {
        Ok(()) => {}
        Err(_) if target.join(".complete").exists() => {
            let _ = std::fs::remove_dir_all(&tmp);
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(io(e));
        }
    }
    Ok(target)
}

/// The FMU's library for this platform (an error naming what is there when it is missing).
fn binary_of(path: &Path, dir: &Path, md: &ModelDescription) -> Result<PathBuf, ImportError> {
    let (plat, ext) = if md.is_fmi3() { platform3() } else { platform() };
    let id = &md.co_simulation.model_identifier;
    let binary = dir.join("binaries").join(plat).join(format!("{id}.{ext}"));
    if !binary.is_file() {
        let found: Vec<String> = walk_binaries(&dir.join("binaries"));
        return Err(ImportError::MissingBinary {
            fmu: path.to_path_buf(),
            expected: format!("binaries/{plat}/{id}.{ext}"),
            found: if found.is_empty() { "no binaries".into() } else { found.join(", ") },
        });
    }
    Ok(binary)
}

impl Fmu {
    /// Open and parse an FMU without loading its library (which must be there
    /// for this platform): what the master needs of an isolated unit, whose
    /// library only its host loads. Capabilities are then those declared (the
    /// host refuses a library that lacks a function its description declares).
    pub fn open(path: &Path) -> Result<Arc<Fmu>, ImportError> {
        let (dir, md) = read_model_description(path)?;
        binary_of(path, &dir, &md)?;
        Ok(Arc::new(Fmu { source: path.to_path_buf(), dir, md, loaded: None }))
    }

    /// Whether its library is loaded in this process ([`Fmu::load`]).
    pub fn is_loaded(&self) -> bool {
        self.loaded.is_some()
    }

    /// Open, parse and load an FMU.
    pub fn load(path: &Path) -> Result<Arc<Fmu>, ImportError> {
        let (dir, md) = read_model_description(path)?;
        let binary = binary_of(path, &dir, &md)?;
        let abs = binary.canonicalize().unwrap_or(binary.clone());
        // SAFETY: loading a shared library runs its initializers. An FMU binary
        // is code the user chose to run; there is no way to check it first.
        let lib = unsafe { libloading::Library::new(&abs) }.map_err(|e| ImportError::Load {
            fmu: path.to_path_buf(),
            binary: abs.clone(),
            reason: load_reason(&e, &abs),
        })?;
        let fns = if md.is_fmi3() {
            Functions::Fmi3(Box::new(bind3(&lib, path, &md)?))
        } else {
            Functions::Fmi2(Box::new(bind(&lib, path, &md)?))
        };
        Ok(Arc::new(Fmu {
            source: path.to_path_buf(),
            dir,
            md,
            loaded: Some((fns, lib)),
        }))
    }

    /// The FMI 2.0 functions (`None` for an FMI 3.0 FMU, or one not loaded here).
    pub(crate) fn fns2(&self) -> Option<&Fmi2Functions> {
        match &self.loaded {
            Some((Functions::Fmi2(f), _)) => Some(f),
            _ => None,
        }
    }

    /// The FMI 3.0 functions (`None` for an FMI 2.0 FMU, or one not loaded here).
    pub(crate) fn fns3(&self) -> Option<&Fmi3Functions> {
        match &self.loaded {
            Some((Functions::Fmi3(f), _)) => Some(f),
            _ => None,
        }
    }

    /// Whether the master may pass input derivatives (`canInterpolateInputs`
    /// and the function exported; for FMI 3.0, intermediate update of inputs
    /// declared `intermediateUpdate`, answered from the derivatives by `local3`).
    pub fn can_interpolate_inputs(&self) -> bool {
        self.md.co_simulation.can_interpolate_inputs
            && match &self.loaded {
                Some((Functions::Fmi2(f), _)) => f.set_real_input_derivatives.is_some(),
                // FMI 3.0: by intermediate update (fmi/local3.rs), declared in the description.
                Some((Functions::Fmi3(_), _)) => true,
                // Not loaded here: as declared (the host's binding requires the function).
                None => true,
            }
    }

    /// Whether the master may pass the derivatives of input `vr` over a step
    /// ([`Fmu::can_interpolate_inputs`]; for FMI 3.0 only an input that
    /// [`Fmu::interpolated_inputs`] lists: scalars, no array element).
    pub fn interpolates_input(&self, r: super::md::VarRef) -> bool {
        self.can_interpolate_inputs()
            && match &self.md.schema {
                super::md::Schema::Fmi3(_) => r.element.is_none() && self.interpolated_inputs().contains(&r.vr),
                _ => true,
            }
    }

    /// FMI 3.0: the inputs the FMU asks for by intermediate update: continuous
    /// scalar Float64 inputs declared `intermediateUpdate="true"` of an FMU that
    /// `providesIntermediateUpdate`. Empty for FMI 2.0.
    pub fn interpolated_inputs(&self) -> Vec<u32> {
        let super::md::Schema::Fmi3(schema) = &self.md.schema else { return Vec::new() };
        if !self.md.co_simulation.can_interpolate_inputs {
            return Vec::new();
        }
        schema
            .model_variables
            .iter()
            .filter(|v| {
                v.causality == fmi_schema::fmi3::Causality::Input
                    && v.var_type == fmi_schema::fmi3::VarType::Float64
                    && v.variability == super::md::Variability::Continuous
                    && v.dimensions.is_empty()
                    && v.intermediate_update == Some(true)
            })
            .map(|v| v.value_reference)
            .collect()
    }

    /// Whether the FMU can save and restore its state (declared and exported).
    pub fn can_roll_back(&self) -> bool {
        self.md.co_simulation.can_get_and_set_fmu_state
            && match &self.loaded {
                Some((Functions::Fmi2(f), _)) => f.get_fmu_state.is_some() && f.set_fmu_state.is_some(),
                Some((Functions::Fmi3(f), _)) => f.get_fmu_state.is_some() && f.set_fmu_state.is_some(),
                None => true,
            }
    }

    /// Whether a model-exchange instance can save and restore its state (declared in
    /// `<ModelExchange>` and exported).
    pub fn me_can_roll_back(&self) -> bool {
        self.md.model_exchange.as_ref().is_some_and(|m| m.caps.can_get_and_set_fmu_state)
            && match &self.loaded {
                Some((Functions::Fmi2(f), _)) => f.get_fmu_state.is_some() && f.set_fmu_state.is_some(),
                Some((Functions::Fmi3(f), _)) => f.get_fmu_state.is_some() && f.set_fmu_state.is_some(),
                None => true,
            }
    }

    /// Whether its model-exchange interface provides directional derivatives
    /// (declared in `<ModelExchange>` and exported).
    pub fn me_provides_directional_derivative(&self) -> bool {
        self.md.model_exchange.as_ref().is_some_and(|m| m.caps.provides_directional_derivative)
            && match &self.loaded {
                Some((Functions::Fmi2(f), _)) => f.get_directional_derivative.is_some(),
                Some((Functions::Fmi3(f), _)) => f.get_directional_derivative.is_some(),
                None => true,
            }
    }

    /// Whether the FMU provides directional derivatives (declared and exported).
    pub fn provides_directional_derivative(&self) -> bool {
        self.md.co_simulation.provides_directional_derivative
            && match &self.loaded {
                Some((Functions::Fmi2(f), _)) => f.get_directional_derivative.is_some(),
                Some((Functions::Fmi3(f), _)) => f.get_directional_derivative.is_some(),
                None => true,
            }
    }

    /// The absolute path of the resources folder with a trailing separator,
    /// passed to `fmi3InstantiateCoSimulation` as `resourcePath` (FMI 3.0: a
    /// path, not a URI).
    pub fn resource_path(&self) -> String {
        let dir = self.dir.join("resources");
        let abs = dir.canonicalize().or_else(|_| std::path::absolute(&dir)).unwrap_or(dir);
        let mut s = abs.to_string_lossy().into_owned();
        if !s.ends_with(std::path::MAIN_SEPARATOR) {
            s.push(std::path::MAIN_SEPARATOR);
        }
        s
    }

    /// The `file:///` URI of the resources folder, passed to `fmi2Instantiate`
    /// as `fmuResourceLocation`: the absolute path, percent-encoded per RFC 3986
    /// ([`fmi_schema::uri::path_to_file_uri`]; a cache folder named `cache%41 dir`
    /// is `cache%2541%20dir`).
    pub fn resource_uri(&self) -> String {
        let dir = self.dir.join("resources");
        let abs = dir.canonicalize().or_else(|_| std::path::absolute(&dir)).unwrap_or(dir);
        fmi_schema::uri::path_to_file_uri(&abs)
    }

    /// A short name for messages: the file stem.
    pub fn label(&self) -> String {
        self.source
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    }
}

/// Why a library did not load, in the loader's own words (`dlerror`, which
/// libloading keeps as the error's source; its own text is only "dlopen
/// failed"), and for a dependency the loader cannot find, its name and how to
/// see what else is missing (`ldd`).
fn load_reason(e: &libloading::Error, binary: &Path) -> String {
    let mut reason = e.to_string();
    let mut source = std::error::Error::source(e);
    while let Some(s) = source {
        reason = s.to_string();
        source = s.source();
    }
    match missing_dependency(&reason, binary) {
        Some(dep) => format!(
            "{reason} (it needs the shared library `{dep}`, which is not installed or not on the loader's search path: `ldd {}` lists what it needs and what is missing; install the package that provides `{dep}` or add its folder to LD_LIBRARY_PATH)",
            binary.display()
        ),
        None => reason,
    }
}

/// The dependency named in a loader message `<name>: cannot open shared
/// object file: ...` (glibc), when `<name>` is not the FMU's library itself.
fn missing_dependency(reason: &str, binary: &Path) -> Option<String> {
    let (name, _) = reason.split_once(": cannot open shared object file")?;
    let name = name.trim();
    let is_binary = Path::new(name) == binary || binary.file_name().is_some_and(|f| Path::new(name) == Path::new(f));
    (!name.is_empty() && !is_binary).then(|| name.to_string())
}

fn walk_binaries(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            if let Ok(inner) = std::fs::read_dir(e.path()) {
                for f in inner.flatten() {
                    out.push(format!(
                        "binaries/{}/{}",
                        e.file_name().to_string_lossy(),
                        f.file_name().to_string_lossy()
                    ));
                }
            }
        }
    }
    out.sort();
    out
}

fn bind(
    lib: &libloading::Library,
    fmu: &Path,
    md: &ModelDescription,
) -> Result<Fmi2Functions, ImportError> {
    macro_rules! req {
        ($name:literal, $ty:ty) => {{
            // SAFETY: the symbol is declared by the FMI 2.0 standard with exactly
            // this C signature (fmi2FunctionTypes.h); the pointer is copied out and
            // used only while `lib` (owned by the same `Fmu`) stays loaded.
            let sym: Result<libloading::Symbol<$ty>, _> =
                unsafe { lib.get(concat!($name, "\0").as_bytes()) };
            match sym {
                Ok(s) => *s,
                Err(_) => {
                    return Err(ImportError::MissingSymbol {
                        fmu: fmu.to_path_buf(),
                        symbol: $name.to_string(),
                    })
                }
            }
        }};
    }
    macro_rules! opt {
        ($name:literal, $ty:ty, $needed:expr) => {{
            // SAFETY: as for `req!`.
            let sym: Result<libloading::Symbol<$ty>, _> =
                unsafe { lib.get(concat!($name, "\0").as_bytes()) };
            match sym {
                Ok(s) => Some(*s),
                Err(_) if $needed => {
                    return Err(ImportError::MissingSymbol {
                        fmu: fmu.to_path_buf(),
                        symbol: $name.to_string(),
                    })
                }
                Err(_) => None,
            }
        }};
    }
    let cs = &md.co_simulation;
    let has_cs = md.has_co_simulation;
    macro_rules! cs_req {
        ($name:literal, $ty:ty) => {
            opt!($name, $ty, has_cs)
        };
    }
    let me = match md.model_exchange {
        Some(_) => Some(Fmi2MeFunctions {
            enter_event_mode: req!("fmi2EnterEventMode", ffi::ComponentFn),
            new_discrete_states: req!("fmi2NewDiscreteStates", ffi::NewDiscreteStates),
            enter_continuous_time_mode: req!("fmi2EnterContinuousTimeMode", ffi::ComponentFn),
            completed_integrator_step: req!("fmi2CompletedIntegratorStep", ffi::CompletedIntegratorStep),
            set_time: req!("fmi2SetTime", ffi::SetTime),
            set_continuous_states: req!("fmi2SetContinuousStates", ffi::SetContinuousStates),
            get_derivatives: req!("fmi2GetDerivatives", ffi::GetRealVector),
            get_event_indicators: req!("fmi2GetEventIndicators", ffi::GetRealVector),
            get_continuous_states: req!("fmi2GetContinuousStates", ffi::GetRealVector),
            get_nominals_of_continuous_states: req!("fmi2GetNominalsOfContinuousStates", ffi::GetRealVector),
        }),
        None => None,
    };
    Ok(Fmi2Functions {
        get_types_platform: req!("fmi2GetTypesPlatform", ffi::GetTypesPlatform),
        get_version: req!("fmi2GetVersion", ffi::GetVersion),
        set_debug_logging: req!("fmi2SetDebugLogging", ffi::SetDebugLogging),
        instantiate: req!("fmi2Instantiate", ffi::Instantiate),
        free_instance: req!("fmi2FreeInstance", ffi::FreeInstance),
        setup_experiment: req!("fmi2SetupExperiment", ffi::SetupExperiment),
        enter_initialization_mode: req!("fmi2EnterInitializationMode", ffi::ComponentFn),
        exit_initialization_mode: req!("fmi2ExitInitializationMode", ffi::ComponentFn),
        terminate: req!("fmi2Terminate", ffi::ComponentFn),
        reset: req!("fmi2Reset", ffi::ComponentFn),
        get_real: req!("fmi2GetReal", ffi::GetReal),
        get_integer: req!("fmi2GetInteger", ffi::GetInteger),
        get_boolean: req!("fmi2GetBoolean", ffi::GetBoolean),
        get_string: req!("fmi2GetString", ffi::GetString),
        set_real: req!("fmi2SetReal", ffi::SetReal),
        set_integer: req!("fmi2SetInteger", ffi::SetInteger),
        set_boolean: req!("fmi2SetBoolean", ffi::SetBoolean),
        set_string: req!("fmi2SetString", ffi::SetString),
        do_step: cs_req!("fmi2DoStep", ffi::DoStep),
        cancel_step: cs_req!("fmi2CancelStep", ffi::ComponentFn),
        get_status: cs_req!("fmi2GetStatus", ffi::GetStatus),
        get_real_status: cs_req!("fmi2GetRealStatus", ffi::GetRealStatus),
        get_boolean_status: cs_req!("fmi2GetBooleanStatus", ffi::GetBooleanStatus),
        get_fmu_state: opt!(
            "fmi2GetFMUstate",
            ffi::GetFMUstate,
            cs.can_get_and_set_fmu_state
        ),
        set_fmu_state: opt!(
            "fmi2SetFMUstate",
            ffi::SetFMUstate,
            cs.can_get_and_set_fmu_state
        ),
        free_fmu_state: opt!(
            "fmi2FreeFMUstate",
            ffi::FreeFMUstate,
            cs.can_get_and_set_fmu_state
        ),
        serialized_fmu_state_size: opt!(
            "fmi2SerializedFMUstateSize",
            ffi::SerializedFMUstateSize,
            cs.can_serialize_fmu_state
        ),
        serialize_fmu_state: opt!(
            "fmi2SerializeFMUstate",
            ffi::SerializeFMUstate,
            cs.can_serialize_fmu_state
        ),
        de_serialize_fmu_state: opt!(
            "fmi2DeSerializeFMUstate",
            ffi::DeSerializeFMUstate,
            cs.can_serialize_fmu_state
        ),
        get_directional_derivative: opt!(
            "fmi2GetDirectionalDerivative",
            ffi::GetDirectionalDerivative,
            cs.provides_directional_derivative
        ),
        set_real_input_derivatives: opt!(
            "fmi2SetRealInputDerivatives",
            ffi::RealDerivatives,
            // A model-exchange-only FMU's wrapper keeps the input derivatives itself.
            has_cs && cs.can_interpolate_inputs
        ),
        get_real_output_derivatives: opt!(
            "fmi2GetRealOutputDerivatives",
            ffi::GetRealOutputDerivatives,
            cs.max_output_derivative_order > 0
        ),
        me,
    })
}

fn bind3(lib: &libloading::Library, fmu: &Path, md: &ModelDescription) -> Result<Fmi3Functions, ImportError> {
    macro_rules! sym {
        ($name:literal, $ty:ty, $needed:expr) => {{
            // SAFETY: the symbol is declared by the FMI 3.0 standard with exactly
            // this C signature (fmi3FunctionTypes.h, mirrored in fmi-sys); the
            // pointer is copied out and used only while `lib` (owned by the same
            // `Fmu`) stays loaded.
            let sym: Result<libloading::Symbol<$ty>, _> = unsafe { lib.get(concat!($name, "\0").as_bytes()) };
            match sym {
                Ok(s) => Some(*s),
                Err(_) if $needed => {
                    return Err(ImportError::MissingSymbol {
                        fmu: fmu.to_path_buf(),
                        symbol: $name.to_string(),
                    })
                }
                Err(_) => None,
            }
        }};
    }
    macro_rules! req {
        ($name:literal, $ty:ty) => {{
            match sym!($name, $ty, true) {
                Some(f) => f,
                None => {
                    return Err(ImportError::MissingSymbol {
                        fmu: fmu.to_path_buf(),
                        symbol: $name.to_string(),
                    })
                }
            }
        }};
    }
    let cs = &md.co_simulation;
    let has_cs = md.has_co_simulation;
    // An FMU with both interfaces declares each capability per interface: a
    // function is required when either declares it.
    let me_caps = md.model_exchange.as_ref().map(|m| &m.caps);
    let states = cs.can_get_and_set_fmu_state || me_caps.is_some_and(|m| m.can_get_and_set_fmu_state);
    let directional = cs.provides_directional_derivative || me_caps.is_some_and(|m| m.provides_directional_derivative);
    let me = match md.model_exchange {
        Some(_) => Some(Fmi3MeFunctions {
            instantiate: req!("fmi3InstantiateModelExchange", fmi3::InstantiateModelExchange),
            enter_event_mode: req!("fmi3EnterEventMode", fmi3::InstanceFn),
            update_discrete_states: req!("fmi3UpdateDiscreteStates", fmi3::UpdateDiscreteStates),
            enter_continuous_time_mode: req!("fmi3EnterContinuousTimeMode", fmi3::InstanceFn),
            completed_integrator_step: req!("fmi3CompletedIntegratorStep", fmi3::CompletedIntegratorStep),
            set_time: req!("fmi3SetTime", fmi3::SetTime),
            set_continuous_states: req!("fmi3SetContinuousStates", fmi3::SetRealVector),
            get_continuous_state_derivatives: req!("fmi3GetContinuousStateDerivatives", fmi3::GetRealVector),
            get_event_indicators: req!("fmi3GetEventIndicators", fmi3::GetRealVector),
            get_continuous_states: req!("fmi3GetContinuousStates", fmi3::GetRealVector),
            get_nominals_of_continuous_states: req!("fmi3GetNominalsOfContinuousStates", fmi3::GetRealVector),
            get_number_of_event_indicators: req!("fmi3GetNumberOfEventIndicators", fmi3::GetNumber),
            get_number_of_continuous_states: req!("fmi3GetNumberOfContinuousStates", fmi3::GetNumber),
        }),
        None => None,
    };
    Ok(Fmi3Functions {
        instantiate: sym!("fmi3InstantiateCoSimulation", fmi3::InstantiateCoSimulation, has_cs),
        free_instance: req!("fmi3FreeInstance", fmi3::FreeInstance),
        enter_initialization_mode: req!("fmi3EnterInitializationMode", fmi3::EnterInitializationMode),
        exit_initialization_mode: req!("fmi3ExitInitializationMode", fmi3::InstanceFn),
        terminate: req!("fmi3Terminate", fmi3::InstanceFn),
        get_float64: req!("fmi3GetFloat64", fmi3::Get<f64>),
        set_float64: req!("fmi3SetFloat64", fmi3::Set<f64>),
        get_float32: req!("fmi3GetFloat32", fmi3::Get<f32>),
        set_float32: req!("fmi3SetFloat32", fmi3::Set<f32>),
        get_int8: req!("fmi3GetInt8", fmi3::Get<i8>),
        set_int8: req!("fmi3SetInt8", fmi3::Set<i8>),
        get_uint8: req!("fmi3GetUInt8", fmi3::Get<u8>),
        set_uint8: req!("fmi3SetUInt8", fmi3::Set<u8>),
        get_int16: req!("fmi3GetInt16", fmi3::Get<i16>),
        set_int16: req!("fmi3SetInt16", fmi3::Set<i16>),
        get_uint16: req!("fmi3GetUInt16", fmi3::Get<u16>),
        set_uint16: req!("fmi3SetUInt16", fmi3::Set<u16>),
        get_int32: req!("fmi3GetInt32", fmi3::Get<i32>),
        set_int32: req!("fmi3SetInt32", fmi3::Set<i32>),
        get_uint32: req!("fmi3GetUInt32", fmi3::Get<u32>),
        set_uint32: req!("fmi3SetUInt32", fmi3::Set<u32>),
        get_int64: req!("fmi3GetInt64", fmi3::Get<i64>),
        set_int64: req!("fmi3SetInt64", fmi3::Set<i64>),
        get_uint64: req!("fmi3GetUInt64", fmi3::Get<u64>),
        set_uint64: req!("fmi3SetUInt64", fmi3::Set<u64>),
        get_binary: req!("fmi3GetBinary", fmi3::GetBinary),
        set_binary: req!("fmi3SetBinary", fmi3::SetBinary),
        get_boolean: req!("fmi3GetBoolean", fmi3::Get<u8>),
        set_boolean: req!("fmi3SetBoolean", fmi3::Set<bool>),
        get_string: req!("fmi3GetString", fmi3::Get<fmi3::fmi3String>),
        set_string: req!("fmi3SetString", fmi3::Set<fmi3::fmi3String>),
        do_step: sym!("fmi3DoStep", fmi3::DoStep, has_cs),
        get_fmu_state: sym!("fmi3GetFMUState", fmi3::GetFMUState, states),
        set_fmu_state: sym!("fmi3SetFMUState", fmi3::SetFMUState, states),
        free_fmu_state: sym!("fmi3FreeFMUState", fmi3::FreeFMUState, states),
        get_directional_derivative: sym!(
            "fmi3GetDirectionalDerivative",
            fmi3::GetDerivative,
            directional
        ),
        event_mode: match (
            sym!("fmi3EnterEventMode", fmi3::InstanceFn, false),
            sym!("fmi3UpdateDiscreteStates", fmi3::UpdateDiscreteStates, false),
            sym!("fmi3EnterStepMode", fmi3::InstanceFn, false),
        ) {
            (Some(enter_event_mode), Some(update_discrete_states), Some(enter_step_mode)) => {
                Some(Fmi3EventFunctions { enter_event_mode, update_discrete_states, enter_step_mode })
            }
            _ => None,
        },
        me,
    })
}
