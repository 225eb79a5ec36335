//! SSP 1.0 both ways: `cosim export-ssp` writes archives that validate
//! against the SSP 1.0 schemas shipped in `master/ssp-schema/` and that fmpy
//! and libcosim read; `cosim run` of the archive equals the run of the
//! scenario it came from; a nested system flattens through its connectors;
//! what SSP has and cosim does not support is refused by name.

use e2e_tests::{fmpy_tool, fmu, python, workspace, Table};
use std::path::{Path, PathBuf};

fn cosim(args: &[&str]) -> (i32, String) {
    let o = e2e_tests::cosim().args(args).output().unwrap();
    (o.status.code().unwrap_or(-1), format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)))
}

fn ok(args: &[&str]) -> String {
    let (code, log) = cosim(args);
    assert_eq!(code, 0, "cosim {args:?}: {log}");
    log
}

/// The two-mass oscillator (m2 feeds its coupling force through) at a fixed step `h` to 1 s.
fn oscillator(dir: &Path, h: f64) -> PathBuf {
    let text = format!(
        "[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = {h}\n\n[[unit]]\nname = \"m1\"\nfmu = \"{}\"\n[unit.parameters]\nx0 = 1.0\nk = 2.0\n\n[[unit]]\nname = \"m2\"\nfmu = \"{}\"\n[unit.parameters]\nx0 = 0.0\n\n[[connection]]\nfrom = \"m1.x1\"\nto = \"m2.x1\"\n[[connection]]\nfrom = \"m1.v1\"\nto = \"m2.v1\"\n[[connection]]\nfrom = \"m2.f_c\"\nto = \"m1.f_c\"\n\n[output]\nrecord = [\"m1.x1\", \"m2.x2\"]\n",
        fmu("test_osc_mass1").display(),
        fmu("test_osc_mass2").display()
    );
    let p = dir.join(format!("osc_{h}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn export(scenario: &Path, out: &Path) {
    ok(&["export-ssp", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()]);
}

fn schemas() -> String {
    workspace().join("master/ssp-schema").display().to_string()
}

#[test]
fn exported_archive_is_valid_ssp_read_by_fmpy_and_runs_bit_identically() {
    let d = tempfile::tempdir().unwrap();
    let toml = oscillator(d.path(), 0.01);
    let ssp = d.path().join("osc.ssp");
    export(&toml, &ssp);
    let report = fmpy_tool(&python(), &["ssp-validate", ssp.to_str().unwrap(), "--schemas", &schemas()]);
    assert!(report.contains("VALID"), "{report}");
    // fmpy reads the parameter values from the .ssv bindings.
    assert!(report.contains("component m1 resources/test_osc_mass1.fmu [('k', '2.0'), ('x0', '1.0')]"), "{report}");
    assert!(report.contains("connections 3"), "{report}");
    let (a, b) = (d.path().join("toml"), d.path().join("ssp"));
    ok(&["run", toml.to_str().unwrap(), "--out", a.to_str().unwrap()]);
    ok(&["run", ssp.to_str().unwrap(), "--out", b.to_str().unwrap()]);
    let (ra, rb) = (std::fs::read_to_string(a.join("results.csv")).unwrap(), std::fs::read_to_string(b.join("results.csv")).unwrap());
    assert!(ra.lines().count() == 102 && ra == rb, "results differ:\n{ra}\n---\n{rb}");
    // check and inspect take the archive as well.
    ok(&["check", ssp.to_str().unwrap()]);
    let inspect = ok(&["inspect", ssp.to_str().unwrap()]);
    assert!(inspect.contains("connection m2.f_c -> m1.f_c") && inspect.contains("x0 = 1.0"), "{inspect}");
}

/// libcosim (libcosimpy) runs the archive with its fixed-step algorithm.
/// Its first step equals ours exactly (same parameters, same inputs at t = 0);
/// afterwards libcosim passes m2's feedthrough force from m2's last step
/// (one step late) where cosim re-reads it after setting m2's inputs: both
/// first-order in h, so the difference of the two must halve with the step
/// (ratio 2 within 10 %), which it can only do if both run the same system.
#[test]
fn libcosim_runs_our_archive_and_agrees_to_first_order_in_the_step() {
    let d = tempfile::tempdir().unwrap();
    let py = python();
    let mut diffs = Vec::new();
    for h in [0.01, 0.005] {
        let ssp = d.path().join(format!("osc_{h}.ssp"));
        export(&oscillator(d.path(), h), &ssp);
        let lc = d.path().join(format!("libcosim_{h}.csv"));
        let steps = (1.0 / h).round() as usize;
        fmpy_tool(&py, &["libcosim-ssp", ssp.to_str().unwrap(), "--step", &h.to_string(), "--steps", &steps.to_string(), "--out", lc.to_str().unwrap(), "--record", "m1.x1", "--record", "m2.x2"]);
        let out = d.path().join(format!("cosim_{h}"));
        ok(&["run", ssp.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let (l, c) = (Table::read(&lc), Table::read(&out.join("results.csv")));
        assert_eq!(l.rows.len(), c.rows.len());
        assert_eq!((l.col("m1.x1")[1], l.col("m2.x2")[1]), (c.col("m1.x1")[1], c.col("m2.x2")[1]), "first step");
        diffs.push((1..c.rows.len()).map(|k| (l.col("m1.x1")[k] - c.col("m1.x1")[k]).abs()).fold(0.0, f64::max));
    }
    let ratio = diffs[0] / diffs[1];
    assert!(diffs[0] > 0.0 && (ratio - 2.0).abs() < 0.2, "differences {diffs:?}, ratio {ratio}");
}

/// A hand-written SSD folder: m2 inside a subsystem `sub`, reached through
/// the subsystem's connectors, with parameter values inline at the root
/// (`m1.x0`, `m1.k` through the system binding) and in the subsystem. It runs
/// exactly as the flat scenario (the flattened instance is `sub_m2`).
#[test]
fn a_nested_system_flattens_through_its_connectors() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("nested");
    std::fs::create_dir_all(dir.join("resources")).unwrap();
    for u in ["test_osc_mass1", "test_osc_mass2"] {
        std::fs::copy(fmu(u), dir.join(format!("resources/{u}.fmu"))).unwrap();
    }
    let ssd = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="nested">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="m1" source="resources/test_osc_mass1.fmu"/>
      <ssd:System name="sub">
        <ssd:Connectors>
          <ssd:Connector name="x_in" kind="input"/>
          <ssd:Connector name="v_in" kind="input"/>
          <ssd:Connector name="f_out" kind="output"/>
        </ssd:Connectors>
        <ssd:Elements>
          <ssd:Component name="m2" source="resources/test_osc_mass2.fmu"/>
        </ssd:Elements>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="sub"><ssv:Parameters>
            <ssv:Parameter name="m2.x0"><ssv:Real value="0.0" unit="m"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
        <ssd:Connections>
          <ssd:Connection startConnector="x_in" endElement="m2" endConnector="x1"/>
          <ssd:Connection startConnector="v_in" endElement="m2" endConnector="v1"/>
          <ssd:Connection startElement="m2" startConnector="f_c" endConnector="f_out"/>
        </ssd:Connections>
      </ssd:System>
    </ssd:Elements>
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="root"><ssv:Parameters>
        <ssv:Parameter name="m1.x0"><ssv:Real value="1.0"/></ssv:Parameter>
        <ssv:Parameter name="m1.k"><ssv:Real value="2.0"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssd:Connections>
      <ssd:Connection startElement="m1" startConnector="x1" endElement="sub" endConnector="x_in"/>
      <ssd:Connection startElement="m1" startConnector="v1" endElement="sub" endConnector="v_in"/>
      <ssd:Connection startElement="sub" startConnector="f_out" endElement="m1" endConnector="f_c"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>
"#;
    std::fs::write(dir.join("SystemStructure.ssd"), ssd).unwrap();
    let side = d.path().join("side.toml");
    std::fs::write(&side, "[algorithm]\nstep = 0.01\n[output]\nrecord = [\"m1.x1\", \"sub_m2.x2\"]\n").unwrap();
    let (a, b) = (d.path().join("flat"), d.path().join("nested_out"));
    ok(&["run", oscillator(d.path(), 0.01).to_str().unwrap(), "--out", a.to_str().unwrap()]);
    ok(&["run", dir.to_str().unwrap(), "--algorithm", side.to_str().unwrap(), "--out", b.to_str().unwrap()]);
    let (ta, tb) = (Table::read(&a.join("results.csv")), Table::read(&b.join("results.csv")));
    assert_eq!(ta.col("m1.x1"), tb.col("m1.x1"));
    assert_eq!(ta.col("m2.x2"), tb.col("sub_m2.x2"));
}

/// Malformed systems (broken XML, a connection to a connector the FMU does
/// not have, a missing FMU) and what cosim does not support are refused by
/// name (exit 2) with the file and line of the element, by `check` as by `run`.
#[test]
fn unsupported_ssp_features_are_refused_by_name() {
    let d = tempfile::tempdir().unwrap();
    let ssp = d.path().join("osc.ssp");
    export(&oscillator(d.path(), 0.01), &ssp);
    let unpacked = d.path().join("unpacked");
    let mut z = zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap();
    z.extract(&unpacked).unwrap();
    let original = std::fs::read_to_string(unpacked.join("SystemStructure.ssd")).unwrap();
    let m1_ssv = std::fs::read_to_string(unpacked.join("resources/m1.ssv")).unwrap();
    let connection = r#"<ssd:Connection startElement="m1" startConnector="x1" endElement="m2" endConnector="x1"/>"#;
    let cases: [(&str, String, Option<String>, &str); 8] = [
        ("xml", original[..original.len() / 2].to_string(), None, "not well-formed XML"),
        ("connector", original.replace(connection, &connection.replace(r#"endConnector="x1""#, r#"endConnector="nope""#)), None, "component `m2` has no connector `nope`"),
        ("transformation", original.replace(connection, r#"<ssd:Connection startElement="m1" startConnector="x1" endElement="m2" endConnector="x1"><ssc:LinearTransformation factor="2"/></ssd:Connection>"#), None, "connection transformations (`LinearTransformation`) are not supported"),
        ("dictionary", original.replace("  </ssd:System>", "    <ssd:SignalDictionaries><ssd:SignalDictionary name=\"d\"/></ssd:SignalDictionaries>\n  </ssd:System>"), None, "signal dictionaries are not supported"),
        ("mapping", original.replace(r#"<ssd:ParameterBinding source="resources/m1.ssv"/>"#, r#"<ssd:ParameterBinding source="resources/m1.ssv"><ssd:ParameterMapping source="m.ssm"/></ssd:ParameterBinding>"#), None, "parameter mappings are not supported"),
        ("unit", original.clone(), Some(m1_ssv.replace(r#"<ssv:Real value="1.0"/>"#, r#"<ssv:Real value="1000.0" unit="mm"/>"#)), "is given in `mm`, the FMU declares `m`"),
        ("type", original.replacen("type=\"application/x-fmu-sharedlibrary\"", "type=\"application/x-ssp-definition\"", 1), None, "only FMUs (application/x-fmu-sharedlibrary) are supported"),
        ("source", original.replace("resources/test_osc_mass2.fmu", "resources/missing.fmu"), None, "source `resources/missing.fmu` not found"),
    ];
    for (name, ssd, ssv, needle) in cases {
        let dir = d.path().join(name);
        let _ = std::fs::remove_dir_all(&dir);
        copy_dir(&unpacked, &dir);
        std::fs::write(dir.join("SystemStructure.ssd"), ssd).unwrap();
        if let Some(ssv) = ssv {
            std::fs::write(dir.join("resources/m1.ssv"), ssv).unwrap();
        }
        for cmd in ["check", "run"] {
            let out = d.path().join(format!("out_{name}"));
            let (code, log) = cosim(&[cmd, dir.to_str().unwrap(), "--out", out.to_str().unwrap()][..if cmd == "check" { 2 } else { 4 }]);
            assert_eq!(code, 2, "{cmd} {name}: {log}");
            assert!(log.contains(needle), "{cmd} {name} lacks `{needle}`: {log}");
        }
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

/// The shipped E6 coupled scenario as an archive: schema-valid, its load
/// table packed into the crank train FMU's resources/ (bound by its bare
/// name), and a short run of the archive bit-identical to the same run of the
/// scenario.
#[test]
fn the_e6_engine_exports_and_runs_from_its_archive() {
    let d = tempfile::tempdir().unwrap();
    for u in ["combustion", "crank_train", "journal_bearing", "piston_skirt", "ring_pack"] {
        fmu(u);
    }
    let text = std::fs::read_to_string(workspace().join("scenarios/e6_1800rpm_coupled.toml")).unwrap();
    let toml = d.path().join("e6.toml");
    // Recorded from the start (no settling), so that a short run has rows.
    let text: Vec<String> = text
        .lines()
        .filter(|l| !["settle_tolerance", "settle_signals", "settle_energy", "max_settle_cycles"].iter().any(|k| l.starts_with(k)))
        .map(|l| l.replace("settle_cycles = 1", "settle_cycles = 0"))
        .collect();
    std::fs::write(&toml, text.join("\n").replace("\"../dist/", &format!("\"{}/", e2e_tests::fmu_dir().display()))).unwrap();
    std::fs::copy(workspace().join("scenarios/e6_dyno_load.csv"), d.path().join("e6_dyno_load.csv")).unwrap();
    let ssp = d.path().join("e6.ssp");
    export(&toml, &ssp);
    let report = fmpy_tool(&python(), &["ssp-validate", ssp.to_str().unwrap(), "--schemas", &schemas()]);
    assert!(report.contains("VALID") && report.contains("('load_table_file', 'e6_dyno_load.csv')"), "{report}");
    let mut z = zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap();
    let mut crank = Vec::new();
    std::io::Read::read_to_end(&mut z.by_name("resources/crank_train.fmu").unwrap(), &mut crank).unwrap();
    let mut crank = zip::ZipArchive::new(std::io::Cursor::new(crank)).unwrap();
    let mut table = String::new();
    std::io::Read::read_to_string(&mut crank.by_name("resources/e6_dyno_load.csv").unwrap(), &mut table).unwrap();
    assert_eq!(table, std::fs::read_to_string(workspace().join("scenarios/e6_dyno_load.csv")).unwrap());
    let (a, b) = (d.path().join("toml"), d.path().join("ssp"));
    ok(&["run", toml.to_str().unwrap(), "--stop", "0.004", "--out", a.to_str().unwrap()]);
    ok(&["run", ssp.to_str().unwrap(), "--stop", "0.004", "--out", b.to_str().unwrap()]);
    let (ra, rb) = (std::fs::read_to_string(a.join("results.csv")).unwrap(), std::fs::read_to_string(b.join("results.csv")).unwrap());
    assert!(ra.lines().count() > 2 && ra == rb, "results of the archive differ from the scenario's");
}

/// The E6 engine as an archive in libcosim, at a fixed 2 us step for 1 ms
/// (500 steps, the explicit coupling libcosim has: the sidecar drops the
/// interface-Jacobian coupling for cosim too). The two masters differ only in
/// when a feedthrough output (the bearing and skirt forces) reaches its
/// consumer: libcosim passes it one step later. That changes a force by at
/// most its rate times h (the bearing force changes by about 0.2 N per 2 us
/// step here), hence 1 N on the bearing force, and the crank speed and angle
/// only through those forces integrated over 1 ms: 1e-6 relative and 1e-9 rad.
/// The archive is exported as is (the load table a relative file parameter,
/// packed into the crank train FMU's resources/) and libcosim runs it from an
/// unrelated working directory: the unit finds the table through its
/// fmuResourceLocation.
#[test]
fn the_e6_archive_runs_in_libcosim_as_in_cosim() {
    let d = tempfile::tempdir().unwrap();
    for u in ["combustion", "crank_train", "journal_bearing", "piston_skirt", "ring_pack"] {
        fmu(u);
    }
    let text = std::fs::read_to_string(workspace().join("scenarios/e6_1800rpm_coupled.toml")).unwrap();
    let toml = d.path().join("e6.toml");
    std::fs::write(&toml, text.replace("\"../dist/", &format!("\"{}/", e2e_tests::fmu_dir().display()))).unwrap();
    std::fs::copy(workspace().join("scenarios/e6_dyno_load.csv"), d.path().join("e6_dyno_load.csv")).unwrap();
    let ssp = d.path().join("e6.ssp");
    export(&toml, &ssp);
    let side = d.path().join("side.toml");
    std::fs::write(&side, "coupling = []\n[simulation]\nstop_time = 0.001\n[algorithm]\nstep = 2e-6\n[output]\nrecord = [\"crank.omega\", \"crank.theta\", \"bearing_front.fx\"]\n").unwrap();
    let out = d.path().join("cosim");
    ok(&["run", ssp.to_str().unwrap(), "--algorithm", side.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let lc = d.path().join("libcosim.csv");
    let elsewhere = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(python())
        .current_dir(elsewhere.path())
        .arg(workspace().join("tests/fmpy_tool.py"))
        .args(["libcosim-ssp", ssp.to_str().unwrap(), "--step", "2e-6", "--steps", "500", "--out", lc.to_str().unwrap(), "--record", "crank.omega", "--record", "crank.theta", "--record", "bearing_front.fx"])
        .output()
        .unwrap();
    assert!(o.status.success(), "libcosim in {}: {}{}", elsewhere.path().display(), String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let (c, l) = (Table::read(&out.join("results.csv")), Table::read(&lc));
    assert_eq!(c.rows.len(), 501);
    assert_eq!(l.rows.len(), 501);
    for k in 1..501 {
        let w = c.col("crank.omega")[k];
        assert!((l.col("crank.omega")[k] - w).abs() <= 1e-6 * w, "omega at step {k}");
        assert!((l.col("crank.theta")[k] - c.col("crank.theta")[k]).abs() <= 1e-9, "theta at step {k}");
        assert!((l.col("bearing_front.fx")[k] - c.col("bearing_front.fx")[k]).abs() <= 1.0, "bearing force at step {k}");
    }
}

/// An error inside an archive names the archive and the entry
/// (`bad.ssp: SystemStructure.ssd:LINE`, `bad.ssp: resources/m1.ssv:LINE`),
/// never the extraction cache it was unpacked into.
#[test]
fn errors_inside_an_archive_name_the_archive_and_the_entry() {
    let d = tempfile::tempdir().unwrap();
    let ssp = d.path().join("osc.ssp");
    export(&oscillator(d.path(), 0.01), &ssp);
    let cache = d.path().join("cache");
    let connection = r#"<ssd:Connection startElement="m1" startConnector="x1" endElement="m2" endConnector="x1"/>"#;
    let cases: [(&str, &str, String, String, &str); 3] = [
        ("connector", "SystemStructure.ssd", connection.into(), connection.replace(r#"endConnector="x1""#, r#"endConnector="nope""#), "bad_connector.ssp: SystemStructure.ssd:"),
        ("ssv", "resources/m1.ssv", r#"<ssv:Real value="1.0"/>"#.into(), r#"<ssv:Real value="oops"/>"#.into(), "bad_ssv.ssp: resources/m1.ssv:"),
        ("variable", "resources/m1.ssv", r#"name="x0""#.into(), r#"name="nope""#.into(), "bad_variable.ssp: resources/m1.ssv:"),
    ];
    for (name, entry, from, to, needle) in cases {
        let bad = d.path().join(format!("bad_{name}.ssp"));
        rewrite_entry(&ssp, &bad, entry, &from, &to);
        for cmd in ["check", "run"] {
            let out = d.path().join(format!("out_{name}"));
            let o = e2e_tests::cosim().env("COSIM_CACHE_DIR", &cache).current_dir(d.path()).args([cmd, bad.file_name().unwrap().to_str().unwrap(), "--out", out.to_str().unwrap()].iter().take(if cmd == "check" { 2 } else { 4 })).output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{cmd} {name}: {err}");
            assert!(err.contains(needle), "{cmd} {name} lacks `{needle}`: {err}");
            assert!(!err.contains(cache.to_str().unwrap()), "{cmd} {name} names the extraction cache: {err}");
        }
    }
}

/// `archive` with `from` replaced by `to` in its entry `entry`, written to `out`.
fn rewrite_entry(archive: &Path, out: &Path, entry: &str, from: &str, to: &str) {
    let mut z = zip::ZipArchive::new(std::fs::File::open(archive).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(out).unwrap());
    for i in 0..z.len() {
        let mut f = z.by_index(i).unwrap();
        let name = f.name().unwrap().into_owned();
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut bytes).unwrap();
        if name == entry {
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.contains(from), "{entry} lacks {from}");
            bytes = text.replace(from, to).into_bytes();
        }
        w.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
        std::io::Write::write_all(&mut w, &bytes).unwrap();
    }
    w.finish().unwrap();
}

/// The same system without `[algorithm]` runs with the same defaults from its
/// TOML, from its exported archive and from a plain SSD with only a
/// DefaultExperiment (no annotation of ours): the fixed step 1e-3 s of the
/// scenario defaults (book/src/how-to/ssp.md), every step recorded, so 5 s
/// give 5 / 1e-3 + 1 = 5,001 rows, bit-identical. (Before, the SSP runs took
/// 1/1000 of the experiment's span: 1,001 rows.)
#[test]
fn toml_and_ssp_defaults_agree() {
    let d = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(oscillator(d.path(), 0.01)).unwrap().replace("stop_time = 1.0\n\n[algorithm]\nstep = 0.01\n", "stop_time = 5.0\n");
    assert!(!text.contains("[algorithm]"), "{text}");
    let toml = d.path().join("plain.toml");
    std::fs::write(&toml, &text).unwrap();
    let ssp = d.path().join("plain.ssp");
    export(&toml, &ssp);
    let bare = d.path().join("bare");
    let mut z = zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap();
    z.extract(&bare).unwrap();
    let ssd = std::fs::read_to_string(bare.join("SystemStructure.ssd")).unwrap();
    let (head, tail) = ssd.split_once("  <ssd:Annotations>").unwrap();
    let tail = tail.split_once("  </ssd:Annotations>\n").unwrap().1;
    std::fs::write(bare.join("SystemStructure.ssd"), format!("{head}{tail}")).unwrap();
    let mut results = Vec::new();
    for (name, input) in [("toml", toml.clone()), ("ssp", ssp.clone()), ("bare", bare.clone())] {
        let out = d.path().join(format!("out_{name}"));
        ok(&["run", input.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let t = Table::read(&out.join("results.csv"));
        assert_eq!(t.rows.len(), 5001, "{name}");
        results.push((t.col("time"), t.col("m1.x1"), t.col("m2.x2")));
    }
    // The bare SSD has no [output] either, so it records every output; the shared columns agree.
    assert!(results[0] == results[1] && results[1] == results[2], "the runs differ");
}

/// The `[[unit]]` options SSP 1.0 has no element for travel in our component
/// annotation (`org.cosim.unit`) and come back on import: a model-exchange
/// Reference Dahlquist with its solver and tolerances, an isolated unit with
/// a timeout. The archive's run equals the scenario's bit for bit, and
/// `summary.json` shows the same isolation and solver; x = exp(-t) (the
/// Dahlquist closed form) at the tolerance asked, so the solver settings did
/// arrive (the default solver at its default tolerance is 3e-7 off; rk45 at
/// rtol 1e-10 measured 1.3e-11).
#[test]
fn unit_options_survive_the_archive() {
    let Some(dq) = std::env::var_os("COSIM_REFERENCE_FMUS").map(|d| PathBuf::from(d).join("Dahlquist.fmu")) else {
        panic!("COSIM_REFERENCE_FMUS is not set: this test needs the FMI 2.0 Reference FMUs (.ci/run builds them)");
    };
    assert!(dq.is_file(), "{} is missing", dq.display());
    let d = tempfile::tempdir().unwrap();
    let text = format!(
        "[simulation]\nstop_time = 1.0\n\n[algorithm]\nstep = 0.1\n\n[[unit]]\nname = \"me\"\nfmu = \"{dq}\"\nkind = \"model-exchange\"\nsolver = \"rk45\"\nrtol = 1e-10\natol = 1e-12\n\n[[unit]]\nname = \"cs\"\nfmu = \"{dq}\"\ntimeout_s = 30.0\n\n[output]\nrecord = [\"me.x\", \"cs.x\"]\n",
        dq = dq.display()
    );
    let scenario = d.path().join("options.toml");
    std::fs::write(&scenario, text).unwrap();
    let ssp = d.path().join("options.ssp");
    export(&scenario, &ssp);
    let mut z = zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap();
    let mut ssd = String::new();
    std::io::Read::read_to_string(&mut z.by_name("SystemStructure.ssd").unwrap(), &mut ssd).unwrap();
    assert!(ssd.contains(r#"kind="model-exchange" solver="rk45" rtol="1e-10" atol="1e-12""#), "{ssd}");
    assert!(ssd.contains(r#"timeout_s="30.0""#), "{ssd}");
    let (a, b) = (d.path().join("from_toml"), d.path().join("from_ssp"));
    ok(&["run", scenario.to_str().unwrap(), "--out", a.to_str().unwrap()]);
    ok(&["run", ssp.to_str().unwrap(), "--out", b.to_str().unwrap()]);
    let (ta, tb) = (Table::read(&a.join("results.csv")), Table::read(&b.join("results.csv")));
    assert_eq!(ta.col("me.x"), tb.col("me.x"));
    assert_eq!(ta.col("cs.x"), tb.col("cs.x"));
    for (t, x) in tb.col("time").iter().zip(tb.col("me.x")) {
        // rk45 at rtol 1e-10: measured 1.3e-11 at most; the default bdf at rtol 1e-6 is far above the bound.
        assert!((x - (-t).exp()).abs() < 4e-11, "me.x({t}) = {x}, exp(-t) = {}", (-t).exp());
    }
    let summary = |dir: &Path| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap() };
    let (sa, sb) = (summary(&a), summary(&b));
    for unit in ["me", "cs"] {
        for key in ["isolated", "model_exchange"] {
            assert_eq!(sa["instances"][unit][key], sb["instances"][unit][key], "{unit}.{key}: {sa} / {sb}");
        }
    }
    assert_eq!(sb["instances"]["cs"]["isolated"], serde_json::Value::Bool(true), "{sb}");
    assert_eq!(sb["instances"]["me"]["model_exchange"]["solver"], "rk45", "{sb}");
}
