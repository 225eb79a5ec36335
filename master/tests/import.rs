//! FMU import: extraction cache, folder FMUs, `cosim inspect`.

mod common;
use common::*;
use std::path::Path;

/// The extraction cache of this test binary, with a `%`, a space and a `#` in
/// its name (an FMU's resource URI must encode them). A folder that outlives
/// the tests: the variable is process-wide, and the tests of this binary (and
/// the `cosim` children they start) extract through it concurrently, so every
/// test sets the same value.
fn cache_dir() -> std::path::PathBuf {
    let dir = fmus().parent().unwrap().join("cosim-test-cache %41 #import");
    std::fs::create_dir_all(&dir).unwrap();
    std::env::set_var("COSIM_CACHE_DIR", &dir);
    dir
}

#[test]
fn archives_are_extracted_once_per_content_hash() {
    let cache_dir = cache_dir();
    let src = fmus().join("test_osc_mass1.fmu");
    let a = cosim::fmi::import::unpack(&src).unwrap();
    let marker = a.join("marker");
    std::fs::write(&marker, b"x").unwrap();
    // Same content: the same folder, not re-extracted (the marker survives).
    let copy = cache_dir.parent().unwrap().join("copy-for-cache-test.fmu");
    std::fs::copy(&src, &copy).unwrap();
    let b = cosim::fmi::import::unpack(&copy).unwrap();
    assert_eq!(a, b);
    assert!(marker.exists());
    // Different content: a different folder named by its SHA-256.
    let other = cosim::fmi::import::unpack(&fmus().join("test_osc_mass2.fmu")).unwrap();
    assert_ne!(a, other);
    assert_eq!(a.file_name().unwrap().len(), 64);
    // The folder itself loads as an FMU.
    let fmu = cosim::fmi::Fmu::load(&a).unwrap();
    assert_eq!(fmu.md.model_name, "test_osc_mass1");
    assert!(fmu.md.co_simulation.can_interpolate_inputs);
}

#[test]
fn the_resource_location_is_a_percent_encoded_file_uri() {
    let cache_dir = cache_dir().canonicalize().unwrap();
    let fmu = cosim::fmi::Fmu::load(Path::new(&fmu("test_osc_mass2"))).unwrap();
    let hash = fmu.dir.file_name().unwrap().to_str().unwrap().to_string();
    assert_eq!(fmu.dir.canonicalize().unwrap(), cache_dir.join(&hash));
    // Written out by hand (RFC 3986: space %20, `%` %25, `#` %23); the parent
    // is the target folder, whose name has none of these here.
    let parent = cache_dir.parent().unwrap().to_str().unwrap();
    assert!(!parent.contains([' ', '%', '#']), "{parent}");
    let expected = format!("file://{parent}/cosim-test-cache%20%2541%20%23import/{hash}/resources");
    assert_eq!(fmu.resource_uri(), expected);
    // The exporter's decoder (what our FMUs run on it) finds the folder again.
    let back = fmu_export::abi::file_uri_to_path(&expected).unwrap();
    assert!(back.is_dir(), "{}", back.display());
    // And instances of our FMUs initialize and step with it.
    let dir = tempfile::tempdir().unwrap();
    let sys = system(dir.path(), &oscillator(0.01, "step = 1e-3", "", "", ""));
    let (outcome, rec) = run(&sys, None);
    assert!(matches!(outcome.status, cosim::algorithm::Status::Completed), "{:?}", outcome.status);
    assert_eq!(rec.times.len(), 11);
}

#[test]
fn inspect_lists_variables_and_capabilities() {
    let (code, out, err) = cli(&["inspect", &fmu("test_osc_mass2")]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("providesDirectionalDerivative=true"), "{out}");
    let line = out
        .lines()
        .find(|l| l.starts_with("kc "))
        .expect("kc listed");
    for word in ["parameter", "fixed", "Real", "N/m", "1"] {
        assert!(line.contains(word), "{line}");
    }
    let f_c = out
        .lines()
        .find(|l| l.starts_with("f_c "))
        .expect("f_c listed");
    assert!(
        f_c.contains("output") && f_c.contains("continuous") && f_c.contains(" N "),
        "{f_c}"
    );
}
