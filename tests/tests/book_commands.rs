//! The book's shell commands, run as written.
//!
//! Every fenced shell block of `README.md` and of the book (```` ```sh ````, `bash`, `shell`,
//! `console`) carries a marker on the line before it:
//!
//! - `<!-- book-test: run -->`: the block runs as a bash script (`set -euo
//!   pipefail`) in a scratch folder holding a copy of `scenarios/` (so `dist/`,
//!   `out/` and the rest land there, never in the clone), with `.venv/bin/python`
//!   the project's Python (`COSIM_PYTHON`) and `cargo` a shell function that runs
//!   the real `cargo` with `--manifest-path` of this workspace, so that `cargo run
//!   --release -p cosim -- ...` is exactly what a reader types; it must exit 0,
//!   and every `... run SCENARIO --out DIR` in it must leave `DIR/summary.json`
//!   with `status = "completed"` (and every key of that summary named on
//!   `reference/outputs.md`);
//! - `<!-- book-test: check -->`: a long run: each `cosim run SCENARIO ...` and
//!   `cosim sweep SCENARIO ...` in it becomes `cosim check SCENARIO` (with its
//!   `--set`s), which makes every check the run makes before its first step;
//! - `<!-- book-test: skip (REASON) -->`: not run (say why).
//!
//! A shell block without a marker fails the test. The blocks run in the order of
//! the README and then `SUMMARY.md`, all in one scratch folder: a later page uses the FMUs the
//! tutorial's first command exported.
//!
//! Architecture invariant: writes only into its scratch folder (under the
//! system's temporary folder) and the build directory.

use e2e_tests::{cache_dir, python, workspace};
use std::path::Path;
use std::process::Command;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Run,
    Check,
    Skip,
}

#[derive(Debug)]
struct Block {
    page: String,
    line: usize,
    mode: Mode,
    script: String,
}

/// `README.md`, then the pages of the book in `SUMMARY.md` order (paths from
/// the workspace root).
fn pages() -> Vec<String> {
    let summary = std::fs::read_to_string(workspace().join("book/src/SUMMARY.md")).expect("book/src/SUMMARY.md");
    let book = summary.lines().filter_map(|l| {
        let a = l.find("](")? + 2;
        let b = a + l[a..].find(')')?;
        Some(format!("book/src/{}", &l[a..b]))
    });
    std::iter::once("README.md".to_string()).chain(book).collect()
}

/// The shell blocks of one page, with their markers. Errors name page and line.
fn blocks(page: &str, text: &str) -> Result<Vec<Block>, String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let l = lines[i];
        if let Some(info) = l.strip_prefix("```") {
            let info = info.trim();
            let shell = matches!(info, "sh" | "bash" | "shell" | "console");
            let start = i;
            i += 1;
            let mut body = Vec::new();
            while i < lines.len() && !lines[i].starts_with("```") {
                body.push(lines[i]);
                i += 1;
            }
            if shell {
                let marker = lines[..start].iter().rev().find(|l| !l.trim().is_empty()).map(|l| l.trim()).unwrap_or("");
                let mode = if marker == "<!-- book-test: run -->" {
                    Mode::Run
                } else if marker == "<!-- book-test: check -->" {
                    Mode::Check
                } else if marker.starts_with("<!-- book-test: skip (") && marker.ends_with(") -->") {
                    Mode::Skip
                } else {
                    return Err(format!("{page}:{}: a shell block without a `<!-- book-test: run|check|skip (why) -->` marker before it", start + 1));
                };
                out.push(Block { page: page.to_string(), line: start + 1, mode, script: body.join("\n") });
            }
        }
        i += 1;
    }
    Ok(out)
}

/// The shell functions a block runs under: `cargo` is the real one with this
/// workspace's manifest; in check mode a run or sweep becomes `cosim check`.
const PRELUDE: &str = r#"
set -euo pipefail
: "${USER:=book}"
book_cosim_args() {
  # check mode: `run|sweep SCENARIO ...` -> `check SCENARIO` with the --set arguments
  if [ "$BOOK_MODE" = check ] && { [ "$1" = run ] || [ "$1" = sweep ]; }; then
    local scen="$2"; shift 2; BOOK_ARGS=(check "$scen")
    while [ $# -gt 0 ]; do
      case "$1" in
        --set) BOOK_ARGS+=(--set "$2"); shift 2 ;;
        --set=*) BOOK_ARGS+=("$1"); shift ;;
        --isolate-all) BOOK_ARGS+=("$1"); shift ;;
        --*=*) shift ;;
        --wait) shift ;;
        --*) shift 2 ;;
        *) shift ;;
      esac
    done
  else
    BOOK_ARGS=("$@")
  fi
}
cargo() {
  if [ "$1" != run ]; then echo "book test: only \`cargo run\` is run from the book, not \`cargo $*\`" >&2; return 97; fi
  shift
  local pre=()
  while [ $# -gt 0 ] && [ "$1" != -- ]; do pre+=("$1"); shift; done
  [ $# -gt 0 ] && shift
  if [ "${pre[*]}" = "--release -p cosim" ] || [ "${pre[*]}" = "--release --bin cosim" ]; then
    book_cosim_args "$@"; set -- "${BOOK_ARGS[@]}"
  fi
  "$BOOK_CARGO" run -q --manifest-path "$BOOK_WORKSPACE/Cargo.toml" "${pre[@]}" -- "$@"
}
cosim() { book_cosim_args "$@"; "$BOOK_COSIM" "${BOOK_ARGS[@]}"; }
"#;

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for e in std::fs::read_dir(from).expect("read_dir").flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).expect("copy");
        }
    }
}

/// The `--out DIR` of every `run SCENARIO` command of a script.
fn run_outputs(script: &str) -> Vec<String> {
    let mut out = Vec::new();
    for cmd in script.split("&&").flat_map(|c| c.split('\n')) {
        let words: Vec<&str> = cmd.split_whitespace().collect();
        // `cargo run ... -- run SCENARIO` or `cosim run SCENARIO`: the `run` after `--` or `cosim`.
        let run = (1..words.len()).find(|&r| words[r] == "run" && (words[r - 1] == "--" || words[r - 1] == "cosim"));
        if let Some(r) = run {
            if let Some(o) = words[r..].iter().position(|w| *w == "--out") {
                if let Some(d) = words.get(r + o + 1) {
                    out.push(d.to_string());
                }
            }
        }
    }
    out
}

/// Every top-level key of a `summary.json` and every key of its instances is
/// named (as `` `key` ``) on the outputs reference page.
fn summary_keys_documented(summary: &serde_json::Value) -> Vec<String> {
    let page = std::fs::read_to_string(workspace().join("book/src/reference/outputs.md")).expect("outputs.md");
    let named = |k: &str| page.contains(&format!("`{k}`"));
    let mut missing = Vec::new();
    for (k, v) in summary.as_object().expect("summary.json is an object") {
        if !named(k) {
            missing.push(k.clone());
        }
        if k == "instances" {
            for inst in v.as_object().expect("instances is an object").values() {
                for ik in inst.as_object().expect("an instance is an object").keys() {
                    if !named(ik) {
                        missing.push(format!("instances.NAME.{ik}"));
                    }
                }
            }
        }
    }
    missing.sort();
    missing.dedup();
    missing
}

/// Run one block; returns what it printed (stdout, then stderr).
fn run_block(dir: &Path, b: &Block) -> String {
    let script = format!("{PRELUDE}\n{}\n", b.script);
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let started = std::time::Instant::now();
    let out = Command::new("bash")
        .arg("-c")
        .arg(&script)
        .current_dir(dir)
        .env("BOOK_MODE", if b.mode == Mode::Check { "check" } else { "run" })
        .env("BOOK_CARGO", &cargo)
        .env("BOOK_WORKSPACE", workspace())
        .env("BOOK_COSIM", e2e_tests::cosim_bin())
        .env("COSIM_CACHE_DIR", cache_dir())
        .output()
        .expect("run bash");
    let what = format!("{}:{} ({:?})", b.page, b.line, b.mode);
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        b.script,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{what}: ok in {:.1} s", started.elapsed().as_secs_f64());
    if b.mode == Mode::Run {
        for d in run_outputs(&b.script) {
            let summary_path = dir.join(&d).join("summary.json");
            let text = std::fs::read_to_string(&summary_path).unwrap_or_else(|e| panic!("{what}: {}: {e}", summary_path.display()));
            let summary: serde_json::Value = serde_json::from_str(&text).expect("summary.json is JSON");
            assert_eq!(summary["status"], "completed", "{what}: {}", summary_path.display());
            assert!(dir.join(&d).join("results.csv").is_file(), "{what}: no {d}/results.csv");
            let missing = summary_keys_documented(&summary);
            assert!(missing.is_empty(), "{what}: book/src/reference/outputs.md does not name these summary.json keys: {missing:?}");
        }
    }
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

#[test]
fn every_shell_block_of_the_book_has_a_marker_and_the_marked_ones_run() {
    let mut all = Vec::new();
    for p in pages() {
        let text = std::fs::read_to_string(workspace().join(&p)).unwrap_or_else(|e| panic!("{p}: {e}"));
        all.extend(blocks(&p, &text).unwrap_or_else(|e| panic!("{e}")));
    }
    let runnable: Vec<&Block> = all.iter().filter(|b| b.mode != Mode::Skip).collect();
    // The tutorial's first command (export and the E6 run) is among them.
    assert!(
        runnable.iter().any(|b| b.page == "book/src/tutorial/first-run.md" && b.script.contains("fmu-export -- --all --out dist")),
        "the tutorial's first run is not a run block"
    );
    let dir = tempfile::tempdir().expect("scratch folder");
    copy_dir(&workspace().join("scenarios"), &dir.path().join("scenarios"));
    let venv = dir.path().join(".venv/bin");
    std::fs::create_dir_all(&venv).expect("mkdir .venv/bin");
    // A wrapper, not a symlink: a venv's python finds its packages from the path it was started by.
    let py = venv.join("python");
    std::fs::write(&py, format!("#!/bin/sh\nexec '{}' \"$@\"\n", python().display())).expect("write .venv/bin/python");
    std::fs::set_permissions(&py, std::os::unix::fs::PermissionsExt::from_mode(0o755)).expect("chmod");
    for b in runnable {
        let printed = run_block(dir.path(), b);
        // The README and the tutorial show the two lines the first run ends with.
        if b.mode == Mode::Run && b.script.lines().any(|l| l.trim_end().ends_with("run scenarios/e6_1800rpm_coupled.toml --out out/e6")) {
            for shown in ["completed: t = ", " macro steps (", "; results in out/e6", "\nstep limited by: "] {
                assert!(printed.contains(shown), "{}:{}: the first run did not print `{shown}`:\n{printed}", b.page, b.line);
            }
        }
    }
    // The tutorial says what the first run writes: check it is there.
    let e6 = dir.path().join("out/e6");
    for f in ["results.csv", "summary.json", "report.md", "plots/bearing_loads.png", "plots/bearing_loads.svg"] {
        assert!(e6.join(f).is_file(), "the tutorial's out/e6/{f} is missing");
    }
}

#[test]
fn a_shell_block_without_a_marker_is_refused_and_markers_are_read() {
    let page = "book/src/x.md";
    let text = "intro\n\n```sh\ncosim run a.toml\n```\n";
    let e = blocks(page, text).unwrap_err();
    assert!(e.contains("book/src/x.md:3"), "{e}");
    let text = "<!-- book-test: check -->\n```sh\ncosim run a.toml --out o\n```\n\n<!-- book-test: skip (needs Slurm) -->\n```console\nx\n```\n```toml\nnot = \"shell\"\n```\n";
    let b = blocks(page, text).expect("marked");
    assert_eq!(b.iter().map(|b| b.mode).collect::<Vec<_>>(), vec![Mode::Check, Mode::Skip]);
    assert_eq!(run_outputs("cargo run --release -p cosim -- run s.toml --out out/e6 && cosim run t.toml --out o2"), vec!["out/e6", "o2"]);
}

/// The relative links (`](path)`, `](path#anchor)`) of a Markdown text.
fn relative_links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(p) = rest.find("](") {
        rest = &rest[p + 2..];
        let Some(end) = rest.find(')') else { break };
        let target = rest[..end].split('#').next().unwrap_or_default().trim();
        let external = target.is_empty() || target.contains("://") || target.starts_with("mailto:");
        if !external && !target.contains(char::is_whitespace) {
            out.push(target.to_string());
        }
    }
    out
}

#[test]
fn every_relative_link_of_the_readme_and_the_book_resolves() {
    // mdbook's HTML renderer does not check links; this does (files only, not anchors).
    let ws = workspace();
    let mut pages = vec![ws.join("README.md")];
    let mut stack = vec![ws.join("book/src")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read_dir").flatten() {
            let p = e.path();
            // book/src/figures is a link to docs/, not pages of the book.
            if p.is_dir() && !p.ends_with("figures") {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                pages.push(p);
            }
        }
    }
    assert!(pages.len() > 20, "found only {} pages", pages.len());
    let mut broken = Vec::new();
    for page in &pages {
        let text = std::fs::read_to_string(page).expect("read page");
        for l in relative_links(&text) {
            if !page.parent().expect("a page has a folder").join(&l).exists() {
                broken.push(format!("{}: {l}", page.strip_prefix(&ws).unwrap_or(page).display()));
            }
        }
    }
    assert!(broken.is_empty(), "broken links: {broken:?}");
    assert_eq!(relative_links("[a](b.md#c) [d](https://x.org/y) ![f](../figures/g.png) [h](#i)"), vec!["b.md", "../figures/g.png"]);
}
