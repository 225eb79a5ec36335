//! The `fmu-export` binary's failures: unknown unit, unwritable output
//! directory and a unit that does not build all exit with code 2, say why,
//! and leave no `.fmu` (whole or partial) behind.

use std::process::Command;

fn fmu_export() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fmu-export"))
}

#[test]
fn unknown_unit_is_exit_2_naming_it_and_the_known_ones() {
    let out_dir = tempfile::tempdir().unwrap();
    let out = fmu_export().args(["no_such_unit", "--out"]).arg(out_dir.path()).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown unit `no_such_unit`") && err.contains("combustion"), "{err}");
    assert_eq!(std::fs::read_dir(out_dir.path()).unwrap().count(), 0);
}

#[test]
fn unwritable_output_directory_is_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    // A path below a regular file can never be created.
    let out = fmu_export().args(["combustion", "--out"]).arg(file.join("sub")).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("output directory"));
}

#[test]
fn build_failure_is_exit_2_and_leaves_no_fmu() {
    let ws = tempfile::tempdir().unwrap();
    std::fs::write(ws.path().join("Cargo.toml"), "[workspace]\nmembers = [\"units/*/fmu\"]\nresolver = \"2\"\n").unwrap();
    // The FMU crate of unit `broken` (the layout the packer finds units by).
    let unit = ws.path().join("units/broken/fmu");
    std::fs::create_dir_all(unit.join("src")).unwrap();
    std::fs::write(unit.join("Cargo.toml"), "[package]\nname = \"broken_fmu\"\nversion = \"0.1.0\"\nedition = \"2021\"\n[lib]\ncrate-type = [\"cdylib\"]\n").unwrap();
    std::fs::write(unit.join("src/lib.rs"), "this is not rust").unwrap();
    let out_dir = ws.path().join("dist");
    let out = fmu_export()
        .args(["broken", "--out"])
        .arg(&out_dir)
        .arg("--workspace")
        .arg(ws.path())
        .arg("--target-dir")
        .arg(ws.path().join("target"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("building `broken` failed"));
    let left: Vec<_> = std::fs::read_dir(&out_dir).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn list_names_the_units() {
    let out = fmu_export().arg("--list").output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).lines().any(|l| l == "combustion"));
}

#[test]
fn an_unknown_fmi_version_is_exit_2() {
    let out = fmu_export().args(["combustion", "--fmi", "4"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`4` is not an FMI version this exporter writes (2 or 3)"));
}

/// `--fmi 3` packs the same library as `--fmi 2`, with the FMI 3.0 description
/// and the FMI 3.0 platform folder; both archives are `<unit>.fmu`.
#[test]
fn fmi3_archives_hold_the_same_library_under_the_fmi3_platform_folder() {
    let dir = tempfile::tempdir().unwrap();
    let mut entries = Vec::new();
    for (fmi, sub) in [("2", "v2"), ("3", "v3")] {
        let out = fmu_export().args(["test_osc_mass1", "--fmi", fmi, "--out"]).arg(dir.path().join(sub)).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let file = std::fs::File::open(dir.path().join(sub).join("test_osc_mass1.fmu")).unwrap();
        let mut zip = zip::ZipArchive::new(file).unwrap();
        let mut read = |name: &str| {
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut zip.by_name(name).unwrap_or_else(|e| panic!("{name}: {e}")), &mut bytes).unwrap();
            bytes
        };
        let xml = String::from_utf8(read("modelDescription.xml")).unwrap();
        let lib = read(if fmi == "2" { "binaries/linux64/test_osc_mass1.so" } else { "binaries/x86_64-linux/test_osc_mass1.so" });
        entries.push((xml, lib));
    }
    assert!(entries[0].0.contains(r#"fmiVersion="2.0""#) && entries[1].0.contains(r#"fmiVersion="3.0""#));
    assert!(fmi_schema::fmi3::read(&entries[1].0).is_ok());
    assert!(entries[0].1 == entries[1].1, "the two archives hold different libraries");
}
