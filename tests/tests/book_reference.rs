//! The book's reference pages against the code, so that they cannot drift:
//!
//! - `book/src/reference/cli.md` holds the `--help` of `cosim`, of every one of
//!   its (visible) subcommands and of `fmu-export`, as the binaries print it; every
//!   flag clap declares is checked in its command's section, then the whole text;
//! - `book/src/reference/scenario.md` names every key the scenario parser accepts,
//!   in its table's section: the keys come from the parser itself (`cosim check`
//!   of a scenario with a deliberately unknown key in each table answers exit 2
//!   with serde's "unknown field ..., expected one of ..." list);
//! - `book/src/reference/units.md` lists every variable of every unit
//!   (`fmu_export::pack::list_units`), read from the exported FMU's
//!   `modelDescription.xml`: name, causality, variability, type and unit.
//!
//! The generated parts sit between `<!-- generated: NAME ... -->` and
//! `<!-- end generated: NAME -->`; `COSIM_BOOK_BLESS=1` rewrites them from the
//! code instead of checking them (then review the diff and commit it).
//!
//! Architecture invariant: reads the book and runs the binaries; writes the book
//! only with `COSIM_BOOK_BLESS=1`, and otherwise only into temporary folders.

use e2e_tests::{cosim, workspace};
use std::path::{Path, PathBuf};
use std::process::Command;

fn page(rel: &str) -> PathBuf {
    workspace().join("book/src").join(rel)
}

fn bless() -> bool {
    std::env::var_os("COSIM_BOOK_BLESS").is_some_and(|v| v == "1")
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// The text between the markers of generated part `name` in `text`, with the
/// offsets of its start and end.
fn generated(text: &str, name: &str) -> (usize, usize) {
    let begin = format!("<!-- generated: {name} ");
    let end = format!("<!-- end generated: {name} -->");
    let b = text.find(&begin).unwrap_or_else(|| panic!("no `{begin}...-->` marker"));
    let b = b + text[b..].find("-->\n").expect("marker closes") + 4;
    let e = text.find(&end).unwrap_or_else(|| panic!("no `{end}` marker"));
    assert!(b <= e, "markers of `{name}` out of order");
    (b, e)
}

/// Check (or with `COSIM_BOOK_BLESS=1` write) the generated part `name` of `path`.
fn check_or_bless(path: &Path, name: &str, want: &str) {
    let text = read(path);
    let (b, e) = generated(&text, name);
    if bless() {
        let new = format!("{}{}{}", &text[..b], want, &text[e..]);
        std::fs::write(path, new).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
        return;
    }
    if &text[b..e] != want {
        let got: Vec<&str> = text[b..e].lines().collect();
        let first = want.lines().zip(got.iter()).position(|(w, g)| w != *g).unwrap_or(got.len().min(want.lines().count()));
        panic!(
            "{} (`{name}`) differs from the code from its line {} of the generated part: the code gives {:?}, the book has {:?}; \
             run `COSIM_BOOK_BLESS=1 cargo test --release -p e2e-tests --test book_reference` and review the diff",
            path.display(),
            first + 1,
            want.lines().nth(first),
            got.get(first)
        );
    }
}

/// The section of `text` under the heading line `heading` (to the next heading of
/// the same or a higher level).
fn section<'a>(text: &'a str, heading: &str) -> &'a str {
    let level = heading.chars().take_while(|c| *c == '#').count();
    let start = text
        .lines()
        .scan(0usize, |off, l| {
            let here = *off;
            *off += l.len() + 1;
            Some((here, l))
        })
        .find(|(_, l)| l.trim_end() == heading)
        .map(|(o, l)| o + l.len() + 1)
        .unwrap_or_else(|| panic!("no heading `{heading}`"));
    let rest = &text[start.min(text.len())..];
    let mut end = rest.len();
    let mut off = 0;
    let mut in_fence = false;
    for l in rest.lines() {
        if l.starts_with("```") {
            in_fence = !in_fence;
        }
        let hashes = l.chars().take_while(|c| *c == '#').count();
        if !in_fence && hashes > 0 && hashes <= level && l[hashes..].starts_with(' ') {
            end = off;
            break;
        }
        off += l.len() + 1;
    }
    &rest[..end]
}

// ---------------------------------------------------------------- the CLI

fn help(bin: &Path, args: &[&str]) -> String {
    let out = Command::new(bin).args(args).arg("--help").output().expect("run --help");
    assert!(out.status.success(), "{} {args:?} --help: {}", bin.display(), String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("help is UTF-8")
}

/// The subcommands a clap help text lists under `Commands:` (without `help`).
fn subcommands(help: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut inside = false;
    for l in help.lines() {
        if l == "Commands:" {
            inside = true;
            continue;
        }
        if inside {
            if !l.starts_with("  ") {
                break;
            }
            let name = l.split_whitespace().next().unwrap_or_default();
            if name != "help" && !name.is_empty() {
                out.push(name.to_string());
            }
        }
    }
    out
}

/// The long flags (`--out`) and short ones (`-h`) a clap help text declares
/// under `Options:`.
fn flags(help: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut inside = false;
    for l in help.lines() {
        if l == "Options:" {
            inside = true;
            continue;
        }
        if inside && !l.starts_with(' ') {
            inside = false;
        }
        let t = l.trim_start();
        if inside && t.starts_with('-') {
            for word in t.split_whitespace() {
                let w = word.trim_end_matches(',');
                if w.starts_with('-') && w.len() > 1 {
                    out.push(w.split('=').next().unwrap_or(w).to_string());
                } else {
                    break;
                }
            }
        }
    }
    out
}

#[test]
fn the_cli_page_holds_every_command_and_flag_the_binaries_declare() {
    let cosim_bin = e2e_tests::cosim_bin();
    let fmu_export = e2e_tests::release_bin("fmu-export", "fmu-export");
    // Every command path, found from the top-level help down.
    let mut commands: Vec<(PathBuf, &str, Vec<String>)> = Vec::new();
    let mut queue: Vec<Vec<String>> = vec![vec![]];
    while let Some(path) = queue.pop() {
        let args: Vec<&str> = path.iter().map(String::as_str).collect();
        let text = help(&cosim_bin, &args);
        for s in subcommands(&text).into_iter().rev() {
            let mut p = path.clone();
            p.push(s);
            queue.push(p);
        }
        commands.push((cosim_bin.clone(), "cosim", path));
    }
    commands.sort_by(|a, b| a.2.cmp(&b.2));
    commands.push((fmu_export, "fmu-export", vec![]));
    assert!(commands.len() >= 8, "found only {} commands: {:?}", commands.len(), commands.iter().map(|c| &c.2).collect::<Vec<_>>());

    let mut want = String::new();
    let mut declared = Vec::new();
    for (bin, name, path) in &commands {
        let args: Vec<&str> = path.iter().map(String::as_str).collect();
        let text = help(bin, &args);
        let title = std::iter::once(*name).chain(args.iter().copied()).collect::<Vec<_>>().join(" ");
        let heading = format!("## `{title}`");
        // Trailing blanks of clap's columns cut, so an editor that strips them changes nothing.
        let lines: Vec<&str> = text.trim_end().lines().map(str::trim_end).collect();
        want.push_str(&format!("{heading}\n\n```text\n{}\n```\n\n", lines.join("\n")));
        declared.push((heading, flags(&text)));
    }
    let cli = page("reference/cli.md");
    if !bless() {
        let text = read(&cli);
        let mut missing = Vec::new();
        for (heading, fl) in &declared {
            if !text.lines().any(|l| l.trim_end() == heading) {
                missing.push(format!("the section `{heading}`"));
                continue;
            }
            let body = section(&text, heading);
            for f in fl {
                let found = body.split(|c: char| c.is_whitespace() || c == ',' || c == '=' || c == '[' || c == ']').any(|w| w == f);
                if !found {
                    missing.push(format!("{f} of {heading}"));
                }
            }
        }
        assert!(missing.is_empty(), "{} misses what the binaries declare: {missing:?} (COSIM_BOOK_BLESS=1 regenerates the page)", cli.display());
    }
    check_or_bless(&cli, "cli", &want);
}

// ------------------------------------------------------- the scenario keys

/// The keys the parser offers for one table, from its error on an unknown key.
fn accepted_keys(dir: &Path, label: &str, toml: &str) -> Vec<String> {
    let file = dir.join(format!("{}.toml", label.replace(['[', ']', '.'], "_")));
    std::fs::write(&file, toml).expect("write scenario");
    let out = cosim().arg("check").arg(&file).output().expect("run cosim check");
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    // Bad input: exit 2, naming the file, the line and the key.
    assert_eq!(out.status.code(), Some(2), "{label}: cosim check of an unknown key: {err}");
    let bad_line = toml.lines().position(|l| l.starts_with("zz_not_a_key")).expect("the snippet has the key") + 1;
    assert!(err.contains(&format!("{}:{bad_line}:", file.display())), "{label}: the error names the file and line {bad_line}: {err}");
    let tail = err
        .split("unknown field `zz_not_a_key`, expected ")
        .nth(1)
        .unwrap_or_else(|| panic!("{label}: no serde unknown-field message: {err}"));
    let tail = tail.lines().next().unwrap_or_default();
    let keys: Vec<String> = tail.split('`').skip(1).step_by(2).map(str::to_string).collect();
    assert!(!keys.is_empty(), "{label}: no keys in {tail:?}");
    keys
}

#[test]
fn the_scenario_page_names_every_key_the_parser_accepts() {
    let dir = tempfile::tempdir().expect("temp dir");
    const SIM: &str = "[simulation]\nstop_time = 1\n";
    // (section heading of reference/scenario.md, scenario with an unknown key in that table)
    let tables: Vec<(&str, String)> = vec![
        ("## Top level", format!("zz_not_a_key = 1\n{SIM}")),
        ("## `[simulation]`", format!("{SIM}zz_not_a_key = 1\n")),
        ("## `[algorithm]`", format!("{SIM}[algorithm]\nzz_not_a_key = 1\n")),
        ("## `[[unit]]`", format!("{SIM}[[unit]]\nname = \"a\"\nfmu = \"a.fmu\"\nzz_not_a_key = 1\n")),
        ("## `[[connection]]`", format!("{SIM}[[connection]]\nfrom = \"a.y\"\nto = \"b.u\"\nzz_not_a_key = 1\n")),
        ("## `[output]`", format!("{SIM}[output]\nzz_not_a_key = 1\n")),
        ("## `[[coupling]]`", format!("{SIM}[[coupling]]\nforce = \"a\"\nmotion = \"b\"\nzz_not_a_key = 1\n")),
        ("## `[engine]`", format!("{SIM}[engine]\nzz_not_a_key = 1\n")),
        ("## `[sweep]`", format!("{SIM}[sweep]\nzz_not_a_key = 1\n")),
        ("## `[sweep.slurm]`", format!("{SIM}[sweep.slurm]\nzz_not_a_key = 1\n")),
    ];
    let path = page("reference/scenario.md");
    let text = read(&path);
    let mut missing = Vec::new();
    let mut total = 0;
    for (heading, toml) in &tables {
        let keys = accepted_keys(dir.path(), heading, toml);
        total += keys.len();
        let body = section(&text, heading);
        for k in keys {
            if !body.contains(&format!("| `{k}` |")) {
                missing.push(format!("`{k}` under {heading}"));
            }
        }
    }
    // What the parser accepted on 2026-12-24: 8 top-level, 11 simulation, 19
    // algorithm, 9 unit, 2 connection, 2 output, 2 coupling, 2 engine, 1 sweep, 6 slurm keys.
    assert!(total >= 62, "only {total} keys found: the unknown-key messages changed form?");
    assert!(missing.is_empty(), "{} does not name these keys the parser accepts: {missing:?}", path.display());
}

// ------------------------------------------------------------- the units

/// One `ScalarVariable` of a model description.
struct Var {
    name: String,
    causality: String,
    variability: String,
    ty: String,
    unit: String,
    start: String,
    description: String,
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", "\"").replace("&apos;", "'").replace("&#10;", " ").replace("&amp;", "&")
}

/// The attributes of the element whose text starts at `s` (after its name), to its `>`.
fn attributes(s: &str) -> (Vec<(String, String)>, usize) {
    let mut attrs = Vec::new();
    let b = s.as_bytes();
    let mut i = 0;
    loop {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if i >= b.len() || b[i] == b'>' || b[i] == b'/' {
            break;
        }
        let k0 = i;
        while i < b.len() && b[i] != b'=' {
            i += 1;
        }
        let key = s[k0..i].trim().to_string();
        i += 1; // '='
        let quote = b[i];
        i += 1;
        let v0 = i;
        while i < b.len() && b[i] != quote {
            i += 1;
        }
        attrs.push((key, unescape(&s[v0..i])));
        i += 1;
    }
    (attrs, i)
}

fn attr(attrs: &[(String, String)], key: &str) -> String {
    attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone()).unwrap_or_default()
}

/// The model's description and its variables, in `modelDescription.xml` order.
fn variables(xml: &str) -> (String, Vec<Var>) {
    let md = xml.find("<fmiModelDescription").expect("an FMI 2.0 description");
    let (model, _) = attributes(&xml[md + "<fmiModelDescription".len()..]);
    let mut vars = Vec::new();
    let mut rest = xml;
    while let Some(p) = rest.find("<ScalarVariable") {
        rest = &rest[p + "<ScalarVariable".len()..];
        let (a, end) = attributes(rest);
        let after = &rest[end..];
        let t = after.find('<').expect("a type element");
        let ty: String = after[t + 1..].chars().take_while(|c| c.is_ascii_alphanumeric()).collect();
        let (ta, _) = attributes(&after[t + 1 + ty.len()..]);
        let causality = attr(&a, "causality");
        vars.push(Var {
            name: attr(&a, "name"),
            causality: if causality.is_empty() { "local".into() } else { causality },
            variability: {
                let v = attr(&a, "variability");
                if v.is_empty() { "continuous".into() } else { v }
            },
            unit: attr(&ta, "unit"),
            start: attr(&ta, "start"),
            description: attr(&a, "description"),
            ty,
        });
    }
    (attr(&model, "description"), vars)
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn row_key(v: &Var) -> String {
    format!("| `{}` | {} | {} | {} | {} |", cell(&v.name), v.causality, v.variability, v.ty, cell(&v.unit))
}

#[test]
fn the_units_page_lists_every_variable_of_every_unit() {
    let units = fmu_export::pack::list_units(&workspace());
    assert!(units.len() >= 7, "fmu-export lists only {units:?}");
    let mut want = String::new();
    let mut all = Vec::new();
    for u in &units {
        let fmu = e2e_tests::fmu(u);
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&fmu).expect("open FMU")).expect("FMU is a zip");
        let mut xml = String::new();
        std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").expect("modelDescription.xml"), &mut xml).expect("read");
        let (description, vars) = variables(&xml);
        assert!(!vars.is_empty(), "{u}: no variables read");
        want.push_str(&format!("## `{u}`\n\n{}\n\n", cell(&description)));
        want.push_str("| variable | causality | variability | type | unit | start | description |\n|---|---|---|---|---|---|---|\n");
        for v in &vars {
            want.push_str(&format!("{} {} | {} |\n", row_key(v), cell(&v.start), cell(&v.description)));
        }
        want.push('\n');
        all.push((u.clone(), vars));
    }
    let path = page("reference/units.md");
    if !bless() {
        let text = read(&path);
        let mut missing = Vec::new();
        for (u, vars) in &all {
            let heading = format!("## `{u}`");
            if !text.lines().any(|l| l == heading) {
                missing.push(format!("the unit `{u}`"));
                continue;
            }
            let body = section(&text, &heading);
            for v in vars {
                if !body.lines().any(|l| l.starts_with(&row_key(v))) {
                    missing.push(format!("{u}.{} ({} {} {} [{}])", v.name, v.causality, v.variability, v.ty, v.unit));
                }
            }
        }
        assert!(
            missing.is_empty(),
            "{} misses these variables (or has them with another causality, variability, type or unit): {missing:?}; \
             COSIM_BOOK_BLESS=1 cargo test --release -p e2e-tests --test book_reference regenerates it",
            path.display()
        );
    }
    // The start values and descriptions too, so the page is what the FMUs say.
    check_or_bless(&path, "units", &want);
}

#[test]
fn the_variable_reader_reads_a_description_with_entities_and_defaults() {
    // A hand-written description (the attribute defaults are FMI 2.0's: causality
    // "local", variability "continuous", fmi2 standard section 2.2.7).
    let xml = r#"<?xml version="1.0"?><fmiModelDescription fmiVersion="2.0" modelName="m" description="a &amp; b">
      <ModelVariables>
        <ScalarVariable name="x" valueReference="0" description="x &lt; 1 | y" causality="output"><Real unit="m" start="0.5"/></ScalarVariable>
        <ScalarVariable name='n' valueReference='1'><Integer/></ScalarVariable>
      </ModelVariables></fmiModelDescription>"#;
    let (d, v) = variables(xml);
    assert_eq!(d, "a & b");
    assert_eq!(v.len(), 2);
    assert_eq!((v[0].name.as_str(), v[0].causality.as_str(), v[0].unit.as_str(), v[0].start.as_str()), ("x", "output", "m", "0.5"));
    assert_eq!(v[0].description, "x < 1 | y");
    assert_eq!(row_key(&v[0]), "| `x` | output | continuous | Real | m |");
    assert_eq!((v[1].name.as_str(), v[1].causality.as_str(), v[1].variability.as_str(), v[1].ty.as_str()), ("n", "local", "continuous", "Integer"));
}
