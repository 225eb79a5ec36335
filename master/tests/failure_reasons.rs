//! Every failure says why (issue #31): a library that cannot be loaded names
//! the loader's reason and a missing dependency; an FMU that integrates to an
//! announced stop time on its first step (as OpenModelica 1.13's do) runs
//! right with `stop_time_defined = false`; a run that stops inside its
//! settling cycles warns and says so in `summary.json`; `cosim --help` names
//! what the master imports.
//!
//! The C fixture `tests/data/stop_time_fmu` is compiled here with `cc`.

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// The fixture `tests/data/stop_time_fmu` as an unpacked FMU folder `dir/name`,
/// its library built with the extra compiler `args`.
fn stop_time_fmu(dir: &Path, name: &str, args: &[&str]) -> PathBuf {
    c_fmu(dir, "stop_time_fmu", name, args)
}

/// Zip the unpacked FMU `folder` into the archive `out`.
fn zip_folder(folder: &Path, out: &Path) {
    fn add(z: &mut zip::ZipWriter<std::fs::File>, root: &Path, dir: &Path) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            let name = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                add(z, root, &p);
            } else {
                z.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
                std::io::Write::write_all(z, &std::fs::read(&p).unwrap()).unwrap();
            }
        }
    }
    let mut z = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    add(&mut z, folder, folder);
    z.finish().unwrap();
}

/// The FMU's library needs `libcosim_test_dependency.so` (linked with an
/// rpath to its folder): with it there `cosim check` passes; once it is
/// removed, `check` and `run` are exit 2 with the loader's message (glibc's
/// `dlerror`), naming the missing library and `ldd`.
#[test]
fn a_library_whose_dependency_is_missing_is_exit_2_naming_the_dependency() {
    let d = tempfile::tempdir().unwrap();
    let dep_dir = d.path().join("deps");
    std::fs::create_dir_all(&dep_dir).unwrap();
    let dep_c = d.path().join("dependency.c");
    std::fs::write(&dep_c, "double cosim_test_dependency(void) { return 1.0; }\n").unwrap();
    let dep = dep_dir.join("libcosim_test_dependency.so");
    cc(&dep, &[dep_c], &[]);
    let l = format!("-L{}", dep_dir.display());
    let rpath = format!("-Wl,-rpath,{}", dep_dir.display());
    let fmu = stop_time_fmu(d.path(), "needs_dep", &["-DWITH_DEPENDENCY", &l, &rpath, "-lcosim_test_dependency"]);
    let s = write(
        d.path(),
        "s.toml",
        &format!("[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 0.1\n[[unit]]\nname = \"u\"\nfmu = \"{}\"\n", fmu.display()),
    );
    let (code, _, err) = cli(&["check", &s]);
    assert_eq!(code, 0, "with its dependency the FMU loads: {err}");
    std::fs::remove_file(&dep).unwrap();
    for cmd in ["check", "run"] {
        let out = d.path().join("out");
        let (code, _, err) = cli(&[cmd, &s, "--out", out.to_str().unwrap()][..if cmd == "check" { 2 } else { 4 }]);
        assert_eq!(code, 2, "{cmd}: {err}");
        for needle in [
            "stop_time_fmu.so",
            "libcosim_test_dependency.so: cannot open shared object file",
            "it needs the shared library `libcosim_test_dependency.so`",
            "`ldd ",
        ] {
            assert!(err.contains(needle), "{cmd}: stderr lacks `{needle}`: {err}");
        }
        assert!(!err.contains("dlopen failed"), "{cmd}: {err}");
    }
}

/// x' = -x from x(0) = 1 to t = 1 s in steps of 0.1 s; the exact solution is
/// x(t) = exp(-t) (closed form), which the fixture's exact step x <- x exp(-h)
/// reproduces to rounding. Told the stop time, the fixture integrates to it on
/// its first step (OpenModelica 1.13's behaviour): x(0.1) = exp(-1), garbage.
/// With `stop_time_defined = false` it is set up without one and follows
/// exp(-t), in-process and isolated.
#[test]
fn stop_time_defined_false_sets_up_a_unit_without_a_stop_time() {
    let d = tempfile::tempdir().unwrap();
    let fmu = stop_time_fmu(d.path(), "om", &[]);
    let scenario = |extra: &str| {
        format!("[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 0.1\n[[unit]]\nname = \"u\"\nfmu = \"{}\"\n{extra}\n", fmu.display())
    };
    let run = |name: &str, extra: &str| -> Vec<(f64, f64)> {
        let s = write(d.path(), &format!("{name}.toml"), &scenario(extra));
        let out = d.path().join(name);
        let (code, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{name}: {err}");
        let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
        csv.lines().skip(1).map(|l| {
            let (t, x) = l.split_once(',').unwrap();
            (t.parse().unwrap(), x.parse().unwrap())
        }).collect()
    };
    let max_dev = |rows: &[(f64, f64)]| rows.iter().map(|(t, x)| (x - (-t).exp()).abs()).fold(0.0, f64::max);
    // Told the stop time: x(0.1) is x(1) = exp(-1) = 0.368 instead of exp(-0.1) = 0.905.
    let told = run("told", "");
    assert_eq!(told.len(), 11, "{told:?}");
    assert!((told[1].1 - (-1f64).exp()).abs() < 1e-15, "the fixture did not misbehave: {told:?}");
    assert!(max_dev(&told) > 0.5, "{told:?}");
    for (name, extra) in [("untold", "stop_time_defined = false"), ("untold_isolated", "stop_time_defined = false\nisolate = true")] {
        let rows = run(name, extra);
        assert_eq!(rows.len(), 11, "{name}: {rows:?}");
        // Measured: 2.2e-16 (rounding of ten products with exp(-0.1)).
        let e = max_dev(&rows);
        eprintln!("{name}: max |x - exp(-t)| = {e:e}");
        assert!(e < 4e-16, "{name}: max |x - exp(-t)| = {e:e}: {rows:?}");
    }
    // Through an SSP archive: the option is a component annotation of ours
    // and comes back on import (the FMU zipped: export packs archives).
    let fmu_zip = d.path().join("om.fmu");
    zip_folder(&fmu, &fmu_zip);
    for (name, extra, exact) in [("ssp_untold", "stop_time_defined = false", true), ("ssp_told", "", false)] {
        let s = write(d.path(), &format!("{name}.toml"), &scenario(extra).replace(&fmu.display().to_string(), &fmu_zip.display().to_string()));
        let ssp = d.path().join(format!("{name}.ssp"));
        let (code, _, err) = cli(&["export-ssp", &s, "--out", ssp.to_str().unwrap()]);
        assert_eq!(code, 0, "{name}: {err}");
        let out = d.path().join(format!("{name}_out"));
        let (code, _, err) = cli(&["run", ssp.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{name}: {err}");
        let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
        let rows: Vec<(f64, f64)> = csv.lines().skip(1).map(|l| {
            let (t, x) = l.split_once(',').unwrap();
            (t.parse().unwrap(), x.parse().unwrap())
        }).collect();
        assert_eq!(rows.len(), 11, "{name}: {rows:?}");
        let e = max_dev(&rows);
        assert_eq!(e < 4e-16, exact, "{name}: max |x - exp(-t)| = {e:e}");
    }
    // Only a Boolean is accepted.
    let s = write(d.path(), "bad.toml", &scenario("stop_time_defined = \"no\""));
    let (code, _, err) = cli(&["check", &s]);
    assert_eq!(code, 2, "{err}");
    // The line of the key (the unit table starts at line 5).
    assert!(err.contains("bad.toml:8:") && err.contains("expected a boolean"), "{err}");
}

/// `test_faulty`'s output y = t (closed form: it integrates 1 + u with u = 0)
/// as the cycle angle: a settling cycle is 4 pi s. Stopped at 5 s, inside the
/// first settling cycle, a run writes no rows, warns that the stop came
/// before recording began, and `summary.json` says so with the settling done:
/// 5 s, 5 / (4 pi) = 0.398 cycles. A run that gets past settling says when
/// recording began: after one settling cycle, t = 4 pi.
#[test]
fn a_run_stopped_inside_its_settling_warns_that_nothing_was_recorded() {
    let d = tempfile::tempdir().unwrap();
    let pi4 = 4.0 * std::f64::consts::PI;
    for (name, settle) in [
        ("fixed", "settle_cycles = 1"),
        ("adaptive", "settle_cycles = 1\nsettle_tolerance = 1e-3\nmax_settle_cycles = 3\nsettle_signals = [\"f.y\"]"),
    ] {
        let text = format!(
            "[simulation]\ncycles = 1\ncycle_variable = \"f.y\"\ncycle_period = \"4pi\"\n{settle}\n[algorithm]\nstep = 0.01\n[[unit]]\nname = \"f\"\nfmu = \"{}\"\n",
            fmu("test_faulty")
        );
        let s = write(d.path(), &format!("{name}.toml"), &text);
        let out = d.path().join(name);
        let (code, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap(), "--stop", "5"]);
        assert_eq!(code, 0, "{name}: {err}");
        assert!(err.contains("warning: the run stopped at t = 5 s before recording began: it was still settling"), "{name}: {err}");
        let sum = summary(&out);
        assert_eq!(sum["results"]["rows"], 0, "{name}: {sum}");
        let rec = &sum["recording"];
        assert_eq!(rec["began"], false, "{name}: {rec}");
        assert!((rec["settling_time_s"].as_f64().unwrap() - 5.0).abs() < 1e-9, "{name}: {rec}");
        assert!((rec["settling_cycles"].as_f64().unwrap() - 5.0 / pi4).abs() < 1e-9, "{name}: {rec}");
        assert!(sum["warnings"].to_string().contains("before recording began"), "{name}: {sum}");
        // Without --stop the run records after its settling: one cycle (fixed), three (adaptive, never periodic).
        let (code, _, err) = cli(&["run", &s, "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{name}: {err}");
        assert!(!err.contains("before recording began"), "{name}: {err}");
        let rec = summary(&out)["recording"].clone();
        let cycles = if name == "fixed" { 1.0 } else { 3.0 };
        assert_eq!(rec["began"], true, "{name}: {rec}");
        // The first point at or past the settling end, on the 0.01 s step grid.
        let t = rec["settling_time_s"].as_f64().unwrap();
        assert!((cycles * pi4..cycles * pi4 + 0.011).contains(&t), "{name}: {rec}");
    }
}

/// `cosim --help` says what the master imports: FMI 2.0 and 3.0,
/// co-simulation and model exchange (it said "FMI 2.0 co-simulation master").
#[test]
fn help_names_both_fmi_versions_and_both_interfaces() {
    let (code, out, err) = cli(&["--help"]);
    assert_eq!(code, 0, "{err}");
    let first = out.lines().next().unwrap_or_default();
    assert!(first.contains("FMI 2.0 and 3.0") && first.contains("co-simulation and model exchange"), "{out}");
}
