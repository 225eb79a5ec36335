//! SSP export and import of the values SSP 1.0 has no type for: 64-bit
//! integers beyond `ssv:Integer`'s 32 bits (written as `ssv:String` decimal
//! text, `master/src/ssp.rs`) and `Binary` (`ssv:Binary`, hex) survive
//! `cosim export-ssp` and the archive's run exactly, as a `--set` (and a
//! start value in the FMU's description, packed unchanged). The FMI 3.0 Reference FMU Feedthrough (BSD-2, from
//! `COSIM_REFERENCE_FMUS3`; without it this test fails, saying so) passes
//! each input to its output, so `results.csv` shows what reached the FMU.

mod common;

use std::io::Read;
use std::path::Path;

/// 2^62 + 1: no f64 holds it (the nearest is 2^62), nor an i32.
const INT64: &str = "4611686018427387905";
/// 2^64 - 1, beyond i64 (and TOML's integers).
const UINT64: &str = "18446744073709551615";

/// Feedthrough with the start value of `Int64_input` changed to 2^62 + 1 in its description, at `out`.
fn feedthrough_with_wide_start(fmu: &Path, out: &Path) {
    common::fmu_with_description(fmu, out, |text| {
        let from = r#"<Int64 name="Int64_input" valueReference="23" causality="input" start="0"/>"#;
        assert!(text.contains(from), "Feedthrough's description changed: no `{from}`");
        text.replace(from, &from.replace(r#"start="0""#, &format!(r#"start="{INT64}""#)))
    });
}

/// The text of `entry` in the archive `ssp`.
fn entry(ssp: &Path, entry: &str) -> String {
    let mut archive = zip::ZipArchive::new(std::fs::File::open(ssp).unwrap()).unwrap();
    let mut text = String::new();
    archive.by_name(entry).unwrap().read_to_string(&mut text).unwrap();
    text
}

/// The last row of `results.csv` in `dir`, by column name.
fn last_row(dir: &Path) -> std::collections::HashMap<String, String> {
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let last: Vec<&str> = lines.last().unwrap().split(',').collect();
    header.iter().zip(last).map(|(h, v)| (h.to_string(), v.to_string())).collect()
}

#[test]
fn sixty_four_bit_and_binary_settings_survive_the_ssp_archive_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fmu = common::reference_fmu_in("COSIM_REFERENCE_FMUS3", "Feedthrough");
    let wide = d.join("Feedthrough_wide_start.fmu");
    feedthrough_with_wide_start(&fmu, &wide);
    let record = ["Int64_output", "UInt64_output", "UInt32_output", "Binary_output"];
    let rec: Vec<String> = ["start", "set"].iter().flat_map(|u| record.iter().map(move |v| format!("\"{u}.{v}\""))).collect();
    let scenario = common::write(
        d,
        "wide.toml",
        &format!(
            "[simulation]\nstop_time = 0.2\n\n[algorithm]\nstep = 0.1\n\n[[unit]]\nname = \"start\"\nfmu = \"{}\"\n\n[[unit]]\nname = \"set\"\nfmu = \"{}\"\n\n[output]\nrecord = [{}]\n",
            wide.display(),
            fmu.display(),
            rec.join(", ")
        ),
    );
    let sets = [
        format!("--set=set.Int64_input={INT64}"),
        format!("--set=set.UInt64_input={UINT64}"),
        "--set=set.UInt32_input=7".to_string(),
        "--set=set.Binary_input=00ff10ab".to_string(),
    ];
    let ssp = d.join("wide.ssp");
    let mut args = vec!["export-ssp", scenario.as_str(), "--out", ssp.to_str().unwrap()];
    args.extend(sets.iter().map(String::as_str));
    let (code, out, err) = common::cli(&args);
    assert_eq!(code, 0, "export-ssp: {out}{err}");

    // Beyond 32 bits as decimal text; within them an ssv:Integer; bytes as ssv:Binary.
    let ssv = entry(&ssp, "resources/set.ssv");
    for p in [
        format!(r#"<ssv:Parameter name="Int64_input"><ssv:String value="{INT64}"/></ssv:Parameter>"#),
        format!(r#"<ssv:Parameter name="UInt64_input"><ssv:String value="{UINT64}"/></ssv:Parameter>"#),
        r#"<ssv:Parameter name="UInt32_input"><ssv:Integer value="7"/></ssv:Parameter>"#.to_string(),
        r#"<ssv:Parameter name="Binary_input"><ssv:Binary value="00ff10ab"/></ssv:Parameter>"#.to_string(),
    ] {
        assert!(ssv.contains(&p), "no `{p}` in\n{ssv}");
    }

    // Read back: the settings as `--set` gave them.
    let loaded = cosim::ssp::load(&ssp, None).unwrap();
    let set = loaded.units.iter().find(|u| u.name == "set").unwrap();
    let value = |v: &str| set.settings.iter().find(|s| s.variable == v).map(|s| s.value.clone());
    assert_eq!(value("Int64_input"), Some(toml::Value::String(INT64.into())));
    assert_eq!(value("UInt64_input"), Some(toml::Value::String(UINT64.into())));
    assert_eq!(value("UInt32_input"), Some(toml::Value::Integer(7)));
    assert_eq!(value("Binary_input"), Some(toml::Value::String("00ff10ab".into())));
    // A start value is the FMU's: packed unchanged, read back exactly. (Only
    // the description says it: Feedthrough's C code starts at 0 whatever its
    // description says, so results.csv cannot show it.)
    let start = loaded.units.iter().find(|u| u.name == "start").unwrap();
    let (_, md) = cosim::fmi::import::read_model_description(&start.fmu).unwrap();
    assert_eq!(md.find("Int64_input").unwrap().start, Some(cosim::fmi::md::StartValue::Int64((1 << 62) + 1)));

    // Another tool's UInt64 beyond i64 in an ssv:Integer (outside xs:int, but
    // written by some): read as the same decimal text.
    let other = d.join("other_tool.ssp");
    common::rewrite_entry(&ssp, &other, "resources/set.ssv", |t| t.replace(&format!(r#"<ssv:String value="{UINT64}"/>"#), &format!(r#"<ssv:Integer value="{UINT64}"/>"#)));
    let loaded = cosim::ssp::load(&other, None).unwrap();
    let set = loaded.units.iter().find(|u| u.name == "set").unwrap();
    assert_eq!(set.settings.iter().find(|s| s.variable == "UInt64_input").map(|s| s.value.clone()), Some(toml::Value::String(UINT64.into())));

    // The archive's run and the scenario's give the same results.csv, the values digit for digit.
    let (a, b) = (d.join("from_toml"), d.join("from_ssp"));
    let mut run = vec!["run", scenario.as_str(), "--out", a.to_str().unwrap()];
    run.extend(sets.iter().map(String::as_str));
    let (code, out, err) = common::cli(&run);
    assert_eq!(code, 0, "run: {out}{err}");
    let (code, out, err) = common::cli(&["run", ssp.to_str().unwrap(), "--out", b.to_str().unwrap()]);
    assert_eq!(code, 0, "run of the archive: {out}{err}");
    let row = last_row(&b);
    for (col, want) in [
        ("set.Int64_output", INT64),
        ("set.UInt64_output", UINT64),
        ("set.UInt32_output", "7"),
        ("set.Binary_output", "00ff10ab"),
    ] {
        assert_eq!(row.get(col).map(String::as_str), Some(want), "{col} in the archive's results.csv");
    }
    assert_eq!(std::fs::read_to_string(a.join("results.csv")).unwrap(), std::fs::read_to_string(b.join("results.csv")).unwrap());
}
