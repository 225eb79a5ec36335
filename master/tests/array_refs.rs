//! FMI 3.0 arrays through the import layer's references (`VarRef`: the FMU's
//! own value reference and an element's offset, issue #36): `cosim inspect`
//! shows only value references the FMU declares; an output connected into one
//! element of an array input drives the model as its closed form says; an
//! isolated run writes the same `results.csv` as the in-process run.
//!
//! The FMUs: the C fixture `tests/data/array_me` (FMI 3.0 model exchange,
//! x' = A x + u, y = x + u, arrays of 2, A = [[-1, 1], [0, -2]], x(0) = (1, 1))
//! and the Reference FMUs Feedthrough (FMI 2.0, `COSIM_REFERENCE_FMUS`: its
//! `Float64_continuous_output` is its `Float64_continuous_input`) and
//! StateSpace (FMI 3.0, `COSIM_REFERENCE_FMUS3`).

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// The fixture array_me as an FMU folder in `dir`.
fn array_me(dir: &Path) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/array_me");
    let fmu = dir.join("array_me");
    let (platform, ext) = cosim::fmi::import::platform3();
    let bin = fmu.join("binaries").join(platform);
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::copy(src.join("modelDescription.xml"), fmu.join("modelDescription.xml")).unwrap();
    cc(&bin.join(format!("array_me.{ext}")), &[src.join("array_me.c")], &[]);
    fmu
}

/// The `valueReference`s a `modelDescription.xml` declares (read here as
/// text, independently of the master's reader).
fn declared_value_references(xml: &str) -> Vec<u32> {
    xml.split("valueReference=\"").skip(1).map(|s| s[..s.find('"').unwrap()].parse().unwrap()).collect()
}

/// `cosim inspect`'s variable lines: (name, the reference column's value
/// reference, its element offset if any).
fn inspected_references(out: &str) -> Vec<(String, u32, Option<u32>)> {
    let mut rows = Vec::new();
    for line in out.lines().skip_while(|l| !l.starts_with("name ")).skip(1) {
        let words: Vec<&str> = line.split_whitespace().collect();
        let at = words.iter().position(|&w| w == "vr").unwrap_or_else(|| panic!("no reference in `{line}`"));
        let vr = words[at + 1].parse().unwrap();
        let element = words.get(at + 2).and_then(|w| w.strip_prefix('[')).and_then(|w| w.strip_suffix(']')).map(|k| k.parse().unwrap());
        rows.push((words[0].to_string(), vr, element));
    }
    rows
}

#[test]
fn inspect_of_array_fmus_shows_only_their_declared_value_references() {
    let d = tempfile::tempdir().unwrap();
    let me = array_me(d.path());
    let mut fmus = vec![(me.clone(), std::fs::read_to_string(me.join("modelDescription.xml")).unwrap())];
    let ss = reference_fmu_in("COSIM_REFERENCE_FMUS3", "StateSpace");
    let ss_xml = {
        use std::io::Read;
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&ss).unwrap()).unwrap();
        let mut text = String::new();
        zip.by_name("modelDescription.xml").unwrap().read_to_string(&mut text).unwrap();
        text
    };
    fmus.push((ss, ss_xml));
    for (fmu, xml) in &fmus {
        let (code, out, err) = cli(&["inspect", fmu.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let declared = declared_value_references(xml);
        let rows = inspected_references(&out);
        assert!(rows.len() > declared.len() / 2, "{out}");
        for (name, vr, _) in &rows {
            assert!(declared.contains(vr), "{}: `{name}` shown with vr {vr}, which the FMU does not declare:\n{out}", fmu.display());
        }
    }
    // array_me by hand from its description: x is vr 2, u vr 4; x[2] is
    // offset 1 of x, A[2,1] offset 2 (row-major) of A (vr 1); time a scalar.
    let rows = inspected_references(&cli(&["inspect", me.to_str().unwrap()]).1);
    let row = |n: &str| rows.iter().find(|r| r.0 == n).cloned().unwrap_or_else(|| panic!("{n} not listed"));
    assert_eq!(row("x[2]"), ("x[2]".into(), 2, Some(1)));
    assert_eq!(row("u[1]"), ("u[1]".into(), 4, Some(0)));
    assert_eq!(row("A[2,1]"), ("A[2,1]".into(), 1, Some(2)));
    assert_eq!(row("time"), ("time".into(), 0, None));
}

/// Feedthrough (FMI 2.0 co-simulation, its input held at `c`) feeding its
/// output into array_me's `u[2]`, every unit isolated or not (`extra`: more
/// `cosim run` arguments): the results.csv text.
fn run_feedthrough_into_element(d: &Path, name: &str, c: f64, extra: &[&str]) -> String {
    let me = array_me(d);
    let ft = reference_fmu_in("COSIM_REFERENCE_FMUS", "Feedthrough");
    let text = format!(
        "[simulation]\nstop_time = 2.0\n[algorithm]\nstep = 0.05\n\
         [[unit]]\nname = \"ft\"\nfmu = \"{}\"\n[unit.parameters]\nFloat64_continuous_input = {c:?}\n\
         [[unit]]\nname = \"a\"\nfmu = \"{}\"\nrtol = 1e-9\natol = 1e-11\n\
         [[connection]]\nfrom = \"ft.Float64_continuous_output\"\nto = \"a.u[2]\"\n\
         [output]\nrecord = [\"a.x[1]\", \"a.x[2]\", \"a.y[2]\", \"a.u[1]\", \"a.u[2]\"]\n",
        ft.display(),
        me.display()
    );
    let scenario = write(d, &format!("{name}.toml"), &text);
    let out = d.join(format!("{name}_out"));
    let mut args = vec!["run", scenario.as_str(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (code, stdout, err) = cli(&args);
    assert_eq!(code, 0, "{stdout}{err}");
    std::fs::read_to_string(out.join("results.csv")).unwrap()
}

/// The columns `names` of a results.csv text, with its time column.
fn columns(csv: &str, names: &[&str]) -> Vec<(f64, Vec<f64>)> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at: Vec<usize> = names.iter().map(|n| header.iter().position(|h| h == n).unwrap_or_else(|| panic!("no column {n} in {header:?}"))).collect();
    lines
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (f[0], at.iter().map(|&i| f[i]).collect())
        })
        .collect()
}

#[test]
fn an_output_connected_to_an_array_element_input_drives_that_element() {
    let d = tempfile::tempdir().unwrap();
    let c = 3.0;
    let csv = run_feedthrough_into_element(d.path(), "element", c, &[]);
    let rows = columns(&csv, &["a.x[1]", "a.x[2]", "a.y[2]", "a.u[1]", "a.u[2]"]);
    assert!(rows.len() > 30, "{csv}");
    // By hand, u = (0, c) held: x2' = -2 x2 + c from x2(0) = 1 gives
    // x2 = c/2 + (1 - c/2) e^-2t; x1' = -x1 + x2 from x1(0) = 1 gives
    // x1 = c/2 + (2 - c) e^-t + (c/2 - 1) e^-2t (for c = 3:
    // 1.5 - e^-t + 0.5 e^-2t; check: x1' = e^-t - e^-2t = -x1 + x2). y2 = x2 + u2.
    let mut err: f64 = 0.0;
    for (t, v) in &rows {
        let e1 = (-t).exp();
        let e2 = (-2.0 * t).exp();
        let x1 = c / 2.0 + (2.0 - c) * e1 + (c / 2.0 - 1.0) * e2;
        let x2 = c / 2.0 + (1.0 - c / 2.0) * e2;
        assert_eq!((v[3], v[4]), (0.0, c), "t = {t}: u = ({}, {}), the input set is u[2] only", v[3], v[4]);
        err = err.max((v[0] - x1).abs()).max((v[1] - x2).abs()).max((v[2] - (x2 + c)).abs());
    }
    eprintln!("array element input: largest error {err:e} against the closed form");
    // Measured 3.5e-9 (states of order 1; the unit's rtol 1e-9, atol 1e-11).
    assert!(err < 8e-9, "error {err:e} against the closed form");
}

#[test]
fn isolated_runs_of_array_fmus_write_the_same_results_csv() {
    // array_me (model exchange, an element input fed) in a host process.
    let d = tempfile::tempdir().unwrap();
    let local = run_feedthrough_into_element(d.path(), "local", 3.0, &[]);
    let isolated = run_feedthrough_into_element(d.path(), "isolated", 3.0, &["--isolate-all"]);
    assert!(local == isolated, "results.csv differ:\n{local}\n---\n{isolated}");
    // StateSpace (FMI 3.0 co-simulation): a whole array and one element
    // connected, an element set as a parameter, every element recorded.
    let ss = reference_fmu_in("COSIM_REFERENCE_FMUS3", "StateSpace");
    let unit = |n: &str| format!("[[unit]]\nname = \"{n}\"\nfmu = \"{}\"\n", ss.display());
    let text = format!(
        "[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 0.1\n{}[unit.parameters]\n\"A[1,2]\" = 0.5\n\"u[2]\" = -1.0\n{}{}\
         [[connection]]\nfrom = \"a.y\"\nto = \"b.u\"\n[[connection]]\nfrom = \"a.y[3]\"\nto = \"c.u[1]\"\n\
         [output]\nrecord = [\"a.y*\", \"b.y*\", \"c.y*\", \"b.u[1]\", \"b.u[2]\", \"b.u[3]\", \"c.u[1]\", \"c.u[2]\"]\n",
        unit("a"),
        unit("b"),
        unit("c")
    );
    let scenario = write(d.path(), "ss.toml", &text);
    let run = |name: &str, extra: &[&str]| {
        let out = d.path().join(name);
        let mut args = vec!["run", scenario.as_str(), "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let (code, stdout, err) = cli(&args);
        assert_eq!(code, 0, "{stdout}{err}");
        std::fs::read_to_string(out.join("results.csv")).unwrap()
    };
    let (local, isolated) = (run("ss_local", &[]), run("ss_isolated", &["--isolate-all"]));
    assert!(local.lines().count() == 12, "{local}");
    assert!(local == isolated, "results.csv differ:\n{local}\n---\n{isolated}");
}

/// The FMI 3.0 backend keeps the calls of each list of references it is
/// given (at most 64 lists, the oldest replaced): many distinct lists of
/// The FMI 3.0 Reference FMU `name`, loaded and instantiated in this process,
/// in initialization mode (start 0 s, stop 1 s).
fn initializing(name: &str) -> (std::sync::Arc<cosim::fmi::Fmu>, cosim::fmi::Instance) {
    let path = reference_fmu_in("COSIM_REFERENCE_FMUS3", name);
    std::env::set_var("COSIM_CACHE_DIR", cache_dir());
    let fmu = cosim::fmi::Fmu::load(&path).unwrap();
    let mut u = cosim::fmi::Instance::new_local(fmu.clone(), name, false, None).unwrap();
    u.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    u.enter_initialization_mode().unwrap();
    (fmu, u)
}

/// StateSpace's parameter elements (A, B, C, D: 4 arrays of 9), each set and
/// read back in another order, more lists than it keeps, then the first lists
/// again, give back exactly the values set (the expectation is the values
/// themselves; FMI 3.0 allows getting parameters in initialization mode).
#[test]
fn many_lists_of_array_elements_set_and_read_back_exactly() {
    use cosim::fmi::VarRef;
    let (fmu, mut u) = initializing("StateSpace");
    let elements: Vec<VarRef> = ["A", "B", "C", "D"]
        .iter()
        .flat_map(|m| (1..=3).flat_map(move |i| (1..=3).map(move |j| format!("{m}[{i},{j}]"))))
        .map(|n| fmu.md.find(&n).unwrap_or_else(|| panic!("{n}")).var_ref())
        .collect();
    assert_eq!(elements.len(), 36);
    let mut expected = vec![0.0; 36];
    let mut lists = 0;
    for round in 0..2 {
        for a in 0..36 {
            // Pairs (a, a + step), over two rounds 144 distinct lists, the
            // first rounds' again at the end.
            for step in [1, 5, 11, 17] {
                let b = (a + step + round) % 36;
                let value = [(a * 100 + b) as f64 + 0.25, -((b * 100 + a) as f64) - 0.5];
                u.set_real(&[elements[a], elements[b]], &value).unwrap();
                expected[a] = value[0];
                expected[b] = value[1];
                let mut back = [f64::NAN; 2];
                u.get_real(&[elements[b], elements[a]], &mut back).unwrap();
                assert_eq!(back, [expected[b], expected[a]], "list {lists}: elements {a}, {b}");
                lists += 1;
            }
        }
    }
    let mut all = vec![f64::NAN; 36];
    u.get_real(&elements, &mut all).unwrap();
    assert_eq!(all, expected);
    assert!(lists > 2 * 64, "{lists} lists");
}

/// A Boolean, String or Binary call of a reference that is not of that type,
/// or of no variable at all, is refused naming the reference and the types
/// (the FMI 3.0 backend's own check; the master's plan never makes such a
/// call, a caller of the `Instance` API could). Feedthrough (FMI 3.0) has
/// `Float64_continuous_input` and a `Boolean_input`.
#[test]
fn a_typed_call_of_a_reference_of_another_type_or_none_is_refused_naming_it() {
    use cosim::fmi::VarRef;
    let (fmu, mut u) = initializing("Feedthrough");
    let float = fmu.md.find("Float64_continuous_input").unwrap().var_ref();
    let boolean = fmu.md.find("Boolean_input").unwrap().var_ref();
    let mut b = [false; 2];
    u.get_boolean(&[boolean], &mut b[..1]).unwrap();
    let e = u.get_boolean(&[boolean, float], &mut b).unwrap_err().to_string();
    assert!(e.contains(&format!("{float} is Float64, not accessed as Boolean")), "{e}");
    let none = VarRef::scalar(9999);
    let e = u.set_string(&[none], &["x"]).unwrap_err().to_string();
    assert!(e.contains("vr 9999 is no variable of this FMU, not accessed as String"), "{e}");
    let e = u.get_binary(&[boolean], &mut [Vec::new()]).unwrap_err().to_string();
    assert!(e.contains(&format!("{boolean} is Boolean, not accessed as Binary")), "{e}");
}
