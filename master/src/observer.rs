//! Read-only views of a run, and the result writers built on them.
//!
//! The algorithm calls an [`Observer`] at start, after every accepted or
//! rejected macro step, and at the end; it passes a [`View`] that observers
//! can only read. [`CsvWriter`] streams `results.csv` (buffered in large
//! blocks), [`Stats`] collects what `summary.json` reports (power-loss
//! means, error-estimate statistics), [`Progress`] draws a bar on a terminal.
//!
//! Architecture invariant: observers never steer the algorithm; the algorithm
//! never writes files.

use std::io::Write;
use std::path::Path;

/// What observers see at a communication point.
pub struct View<'a> {
    /// Simulation time of the point, s.
    pub time: f64,
    /// Step that led here (0 at the initial point).
    pub step: f64,
    /// Current outputs of every unit (`System::units[i].outputs` order; Integers
    /// and Enumerations as exact integers, Booleans 0/1, 64-bit integers
    /// rounded to the nearest `f64`, Strings and Binaries 0 here).
    pub outputs: &'a [Vec<f64>],
    /// The outputs an `f64` does not carry, exactly (Strings, 64-bit integers,
    /// bytes), by unit and output index.
    pub exact: &'a [crate::algorithm::Exact],
    /// Recorded columns: (unit, output index).
    pub columns: &'a [(usize, usize)],
    /// The type of each recorded column.
    pub column_types: &'a [crate::fmi::VarType],
    /// Whether this point is on the output grid (or every point when there is no grid).
    pub sample: bool,
    /// Whether recording has started (after settling cycles).
    pub recording: bool,
    /// Progress 0..1, when known.
    pub progress: Option<f64>,
}

impl View<'_> {
    /// The recorded values, in column order (a String column is 0).
    pub fn recorded(&self) -> impl Iterator<Item = f64> + '_ {
        self.columns.iter().map(|&(u, o)| self.outputs[u][o])
    }

    /// The text of recorded column `k` if it is a String column.
    pub fn text(&self, k: usize) -> Option<&str> {
        let (u, o) = self.columns[k];
        (self.column_types.get(k) == Some(&crate::fmi::VarType::String)).then(|| self.exact[u].strings[o].as_str())
    }

    /// Append recorded column `k` exactly if its values are kept beside their
    /// `f64` (a String quoted, an Int64/UInt64 in decimal, a Binary in hex);
    /// `false`: it is a column of `f64` values ([`View::recorded`]).
    pub fn write_exact(&self, k: usize, line: &mut String) -> bool {
        let (u, o) = self.columns[k];
        self.column_types.get(k).is_some_and(|&t| self.exact[u].write(t, o, line))
    }
}

/// Appends `x` in the shortest form that reads back to the same `f64`: an
/// integer value below 1e15 in magnitude without a fraction ("3", "-1", "0",
/// "-0"), other finite values by `ryu` ("1.5", "1.2345e-5", and integers from
/// 1e15 on as `ryu` writes them: "1000000000000000.0", "1e300"), else
/// "NaN", "inf", "-inf". `ryu` rather than
/// `Display`: formatting the E6 run's 136 columns by `Display` took 160-220 ns
/// a value, 10 % of the run's wall time, `ryu` 44-86 ns (measured on the
/// recorded values of a shipped run, the machine loaded).
pub fn push_real(line: &mut String, x: f64) {
    use std::fmt::Write as _;
    if x.is_finite() && x == x.trunc() && x.abs() < 1e15 {
        if x == 0.0 && x.is_sign_negative() {
            line.push_str("-0");
        } else {
            let _ = write!(line, "{}", x as i64);
        }
    } else if x.is_finite() {
        line.push_str(ryu::Buffer::new().format_finite(x));
    } else if x.is_nan() {
        line.push_str("NaN");
    } else {
        line.push_str(if x > 0.0 { "inf" } else { "-inf" });
    }
}

/// `s` as an RFC 4180 field: in double quotes, each `"` doubled.
pub fn csv_quoted(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// A header name as an RFC 4180 field: as it is, unless it holds a comma, a
/// double quote or a line break (then quoted).
fn csv_name(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        csv_quoted(s).into()
    } else {
        s.into()
    }
}

/// A macro step and its outcome.
#[derive(Clone, Copy, Debug)]
pub struct StepEvent {
    /// Start of the step, s.
    pub time: f64,
    /// Step size, s.
    pub step: f64,
    /// Weighted error estimate (`None` with fixed steps and no estimate).
    pub error: Option<f64>,
    /// Accepted (the run moved on), or rejected and rolled back.
    pub accepted: bool,
    /// The accepted step carried a jump of a coupling signal (`on_jump = "restart"`).
    pub jump: bool,
}

/// Something that watches a run; every method has an empty default. Called by the
/// execution loop in this order: `start` once, then per attempt `step` (and, for an
/// accepted step, `point` at its end), then `finish` once, also after a failure.
/// `Send`: with `threads > 1` the run's loop, observers included, runs on a
/// thread of the run's worker pool (`crate::algorithm::Master::run`).
pub trait Observer: Send {
    /// After initialization, with the names of the recorded columns and the initial point.
    fn start(&mut self, _column_names: &[String], _view: &View) {}
    /// At every accepted communication point (after its `step`).
    fn point(&mut self, _view: &View) {}
    /// After every step attempt, accepted or rejected.
    fn step(&mut self, _event: &StepEvent) {}
    /// At the end of the run, with the last accepted point.
    fn finish(&mut self, _view: &View) {}
    /// Whether this observer reads, at points that are not recorded
    /// ([`View::recording`] false), outputs that feed nothing: no connection,
    /// not the cycle variable, a settling or energy signal, a `power_loss`
    /// or a coupling's kinematics. The master reads those only at recorded
    /// points (and the initial one) unless an observer says yes here: then at
    /// every attempt, as before. Elsewhere they keep their last values. Yes
    /// unless an observer says no (the standard observers do).
    fn reads_every_output(&self) -> bool {
        true
    }
}

/// Streams `results.csv`: `time`, then one column per recorded variable,
/// written at the sampled points in 1 MiB blocks, and flushed after a row at
/// least once a second of wall time (a hard kill loses at most that). Reals
/// in the shortest form that reads back to the same `f64`, Integers and
/// Enumerations as integers (FMI 3.0 `Int64`, `UInt32` and `UInt64` exactly,
/// in decimal), Booleans as 0/1, Strings quoted per RFC 4180 (`"a ""b"""`),
/// Binaries in lower-case hex (`0a1b`). The first I/O error is kept and reported by [`CsvWriter::close`].
pub struct CsvWriter {
    out: Option<std::io::BufWriter<std::fs::File>>,
    last_flush: std::time::Instant,
    error: Option<std::io::Error>,
    line: String,
    /// Data rows written so far (the header not counted).
    pub rows: u64,
}

impl CsvWriter {
    /// Create (or truncate) the file at `path`; the header follows at [`Observer::start`].
    pub fn create(path: &Path) -> std::io::Result<CsvWriter> {
        let f = std::fs::File::create(path)?;
        Ok(CsvWriter {
            out: Some(std::io::BufWriter::with_capacity(1 << 20, f)),
            last_flush: std::time::Instant::now(),
            error: None,
            line: String::new(),
            rows: 0,
        })
    }
    fn write(&mut self, s: &str) {
        if let (Some(o), None) = (&mut self.out, &self.error) {
            if let Err(e) = o.write_all(s.as_bytes()) {
                self.error = Some(e);
            }
        }
    }
    fn row(&mut self, view: &View) {
        self.line.clear();
        push_real(&mut self.line, view.time);
        for (k, x) in view.recorded().enumerate() {
            self.line.push(',');
            if !view.write_exact(k, &mut self.line) {
                push_real(&mut self.line, x);
            }
        }
        self.line.push('\n');
        let line = std::mem::take(&mut self.line);
        self.write(&line);
        self.line = line;
        self.rows += 1;
        if self.last_flush.elapsed() >= std::time::Duration::from_secs(1) {
            self.last_flush = std::time::Instant::now();
            if let (Some(o), None) = (&mut self.out, &self.error) {
                if let Err(e) = o.flush() {
                    self.error = Some(e);
                }
            }
        }
    }
    /// Flush and close; the first error seen, if any.
    pub fn close(&mut self) -> std::io::Result<()> {
        if let Some(mut o) = self.out.take() {
            if let Err(e) = o.flush() {
                self.error.get_or_insert(e);
            }
        }
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl Observer for CsvWriter {
    /// Reads the recorded columns at recorded points only.
    fn reads_every_output(&self) -> bool {
        false
    }
    fn start(&mut self, names: &[String], view: &View) {
        let mut header = String::from("time");
        for n in names {
            header.push(',');
            header.push_str(&csv_name(n));
        }
        header.push('\n');
        self.write(&header);
        if view.recording {
            self.row(view);
        }
    }
    fn point(&mut self, view: &View) {
        if view.sample && view.recording {
            self.row(view);
        }
    }
    fn finish(&mut self, view: &View) {
        // The last point is always written (stop time, failure or stop request),
        // unless it was just written as a sample.
        if view.recording && !view.sample {
            self.row(view);
        }
        let _ = self.out.as_mut().map(|o| o.flush());
    }
}

/// Error-estimate statistics over all attempted steps (`count`, `mean`, `max`).
#[derive(Default, Debug, Clone, serde::Serialize)]
pub struct ErrorStats {
    /// Attempts with an error estimate.
    pub count: u64,
    /// Mean weighted error estimate.
    pub mean: f64,
    /// Largest weighted error estimate (rejected attempts included).
    pub max: f64,
    /// Largest error estimate of an accepted step (<= 1 under error control).
    pub accepted_max: f64,
    /// Smallest accepted macro step (s).
    pub min_step: f64,
    /// Largest accepted macro step (s).
    pub max_step: f64,
}

/// Collects power-loss time averages (trapezoid rule over recorded time) and
/// error-estimate statistics.
pub struct Stats {
    /// (unit index, output index) of each `power_loss`, with the unit name.
    power: Vec<(usize, usize, String)>,
    integral: Vec<f64>,
    last: Option<(f64, Vec<f64>)>,
    t_first: Option<f64>,
    /// Error-estimate statistics so far.
    pub errors: ErrorStats,
    sum_error: f64,
}

impl Stats {
    /// Statistics averaging the given `(unit index, output index, unit name)` power-loss outputs.
    pub fn new(power: Vec<(usize, usize, String)>) -> Stats {
        let n = power.len();
        Stats {
            power,
            integral: vec![0.0; n],
            last: None,
            t_first: None,
            errors: ErrorStats {
                min_step: f64::INFINITY,
                ..Default::default()
            },
            sum_error: 0.0,
        }
    }
    /// Mean power loss per unit name over the recorded time.
    pub fn power_loss_means(&self) -> Vec<(String, f64)> {
        let span = match (self.t_first, &self.last) {
            (Some(a), Some((b, _))) if *b > a => b - a,
            _ => {
                return self
                    .power
                    .iter()
                    .zip(&self.last.as_ref().map(|l| l.1.clone()).unwrap_or_default())
                    .map(|(p, &v)| (p.2.clone(), v))
                    .collect()
            }
        };
        self.power
            .iter()
            .zip(&self.integral)
            .map(|(p, i)| (p.2.clone(), i / span))
            .collect()
    }
    fn take(&mut self, view: &View) {
        if !view.recording {
            return;
        }
        let now = |&(u, o, _): &(usize, usize, String)| view.outputs[u][o];
        match &mut self.last {
            Some((t0, prev)) => {
                // The last point's values are overwritten in place (no allocation per point).
                let dt = view.time - *t0;
                for (i, (a, p)) in prev.iter_mut().zip(&self.power).enumerate() {
                    let b = now(p);
                    self.integral[i] += 0.5 * dt * (*a + b);
                    *a = b;
                }
                *t0 = view.time;
            }
            None => {
                self.t_first = Some(view.time);
                self.last = Some((view.time, self.power.iter().map(now).collect()));
            }
        }
    }
}

impl Observer for Stats {
    /// Reads the `power_loss` outputs (read at every point) while recording.
    fn reads_every_output(&self) -> bool {
        false
    }
    fn start(&mut self, _names: &[String], view: &View) {
        self.take(view);
    }
    fn point(&mut self, view: &View) {
        self.take(view);
    }
    fn step(&mut self, e: &StepEvent) {
        if let Some(err) = e.error {
            self.errors.count += 1;
            self.sum_error += err;
            self.errors.mean = self.sum_error / self.errors.count as f64;
            self.errors.max = self.errors.max.max(err);
            if e.accepted {
                self.errors.accepted_max = self.errors.accepted_max.max(err);
            }
        }
        if e.accepted {
            self.errors.min_step = self.errors.min_step.min(e.step);
            self.errors.max_step = self.errors.max_step.max(e.step);
        }
    }
}

/// A progress bar on stderr when it is a terminal; silent otherwise.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    last: std::time::Instant,
    started: std::time::Instant,
    points: u64,
    every: std::time::Duration,
}

/// Wall time between two progress lines when stderr is not a terminal (a
/// pipe, a CI log): 10 s, or `COSIM_PROGRESS_SECONDS`.
fn line_every() -> std::time::Duration {
    let s = std::env::var("COSIM_PROGRESS_SECONDS").ok().and_then(|v| v.parse::<f64>().ok()).filter(|s| s.is_finite() && *s >= 0.0);
    std::time::Duration::from_secs_f64(s.unwrap_or(10.0))
}

impl Progress {
    /// A bar when stderr is a terminal, else a line every 10 s of wall time
    /// (time, macro steps, share done and time left).
    pub fn new() -> Progress {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(1000);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% t = {msg} [{elapsed_precise}, eta {eta}]",
            ) {
                b.set_style(style);
            }
            b
        });
        Progress::with_bar(bar, line_every())
    }

    /// A display drawing on `bar` (`None`: progress lines every `every`).
    fn with_bar(bar: Option<indicatif::ProgressBar>, every: std::time::Duration) -> Progress {
        Progress { bar, last: std::time::Instant::now(), started: std::time::Instant::now(), points: 0, every }
    }

    /// Seconds left at the rate so far: `elapsed (1 - p) / p` after `elapsed`
    /// with a share `p` done (a share past 1 leaves 0); `None` while nothing
    /// is done (`p <= 0`), when the rate is unknown.
    fn time_left(elapsed: std::time::Duration, done: f64) -> Option<f64> {
        (done > 0.0).then(|| elapsed.as_secs_f64() * (1.0 - done.min(1.0)) / done)
    }

    /// The progress line printed on a pipe: time, macro steps so far, and,
    /// when the share done is known and above 0, that share and the time
    /// left after `elapsed` of wall time.
    fn line(time: f64, points: u64, done: Option<f64>, elapsed: std::time::Duration) -> String {
        let mut line = format!("progress: t = {time:.6} s, {points} macro steps");
        if let Some((p, left)) = done.and_then(|p| Some((p, Progress::time_left(elapsed, p)?))) {
            line.push_str(&format!(", {:.0} % done, about {left:.0} s left", 100.0 * p));
        }
        line
    }

    /// The bar's position, in thousandths of the run, at a share `done`
    /// (clamped to 0..1).
    fn bar_position(done: f64) -> u64 {
        (done.clamp(0.0, 1.0) * 1000.0) as u64
    }

    /// Whether the bar is redrawn `since` its last redraw: at most every 100 ms.
    fn bar_due(since: std::time::Duration) -> bool {
        since >= std::time::Duration::from_millis(100)
    }
}

impl Default for Progress {
    fn default() -> Self {
        Progress::new()
    }
}

impl Observer for Progress {
    /// Reads no output.
    fn reads_every_output(&self) -> bool {
        false
    }
    fn point(&mut self, view: &View) {
        self.points += 1;
        if self.bar.is_none() && self.last.elapsed() >= self.every {
            self.last = std::time::Instant::now();
            eprintln!("{}", Progress::line(view.time, self.points, view.progress, self.started.elapsed()));
        }
        if let Some(b) = &self.bar {
            if Progress::bar_due(self.last.elapsed()) {
                self.last = std::time::Instant::now();
                if let Some(p) = view.progress {
                    b.set_position(Progress::bar_position(p));
                }
                b.set_message(format!("{:.6} s", view.time));
            }
        }
    }
    fn finish(&mut self, _view: &View) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Keeps every sampled row in memory (for tests and library users).
#[derive(Default)]
pub struct Recorder {
    /// The recorded column names (the CSV header without `time`).
    pub names: Vec<String>,
    /// Time of each recorded row, s.
    pub times: Vec<f64>,
    /// Recorded values, one row per sampled point after settling, in column order.
    pub rows: Vec<Vec<f64>>,
    /// Every accepted macro step size, in order.
    pub steps: Vec<f64>,
    /// Indices into `steps` of the steps that carried a jump.
    pub jumps: Vec<usize>,
    /// Rejected attempts.
    pub rejected: u64,
}

impl Observer for Recorder {
    /// Reads the recorded columns at recorded points only.
    fn reads_every_output(&self) -> bool {
        false
    }
    fn start(&mut self, names: &[String], view: &View) {
        self.names = names.to_vec();
        if view.recording {
            self.times.push(view.time);
            self.rows.push(view.recorded().collect());
        }
    }
    fn point(&mut self, view: &View) {
        if view.sample && view.recording {
            self.times.push(view.time);
            self.rows.push(view.recorded().collect());
        }
    }
    fn step(&mut self, e: &StepEvent) {
        if e.accepted {
            if e.jump {
                self.jumps.push(self.steps.len());
            }
            self.steps.push(e.step);
        } else {
            self.rejected += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::Exact;
    use crate::fmi::VarType;

    fn text(x: f64) -> String {
        let mut s = String::new();
        push_real(&mut s, x);
        s
    }

    #[test]
    fn reals_read_back_bit_for_bit_and_integers_print_without_a_fraction() {
        // Expected: the CSV contract (integer-valued reals as integers, RFC-style NaN/inf
        // spellings that Rust, Python and numpy parse) and the round trip of every value.
        assert_eq!([text(3.0), text(-1.0), text(0.0), text(-0.0), text(1.5)], ["3", "-1", "0", "-0", "1.5"]);
        assert_eq!([text(f64::NAN), text(f64::INFINITY), text(f64::NEG_INFINITY)], ["NaN", "inf", "-inf"]);
        let mut values = vec![1e15, -1e15, 1e300, 5e-324, f64::MAX, f64::MIN_POSITIVE, 0.1, 2.0 / 3.0, -1.2345e-5, 188.49555921538757];
        let mut x = 0.7310585786300049_f64;
        for _ in 0..10_000 {
            // a deterministic spread over magnitudes (logistic map)
            x = 3.99 * x * (1.0 - x);
            values.push((x - 0.5) * 10f64.powi((x * 60.0) as i32 - 30));
        }
        for v in values {
            let s = text(v);
            let back: f64 = s.parse().unwrap_or_else(|e| panic!("{s}: {e}"));
            assert_eq!(back.to_bits(), v.to_bits(), "{v:e} printed as {s}");
        }
    }

    #[test]
    fn the_boundary_of_the_integer_form_is_1e15() {
        // Below 1e15 an integer value prints as an integer; from 1e15 on ryu's
        // form, which keeps a ".0" (seen: ryu 1.0 writes 1e15 as "1000000000000000.0").
        assert_eq!([text(999_999_999_999_999.0), text(1e15), text(-1e15)], ["999999999999999", "1000000000000000.0", "-1000000000000000.0"]);
    }

    /// Two units: unit 0 has Real outputs (1.5, -2) and unit 1 a String
    /// output `a "b"` beside a Real 7; recorded: (0, 1), (1, 0) as String, (0, 0).
    struct Fixture {
        outputs: Vec<Vec<f64>>,
        exact: Vec<Exact>,
        columns: Vec<(usize, usize)>,
        types: Vec<VarType>,
    }

    fn fixture() -> Fixture {
        let text = Exact { strings: vec!["a \"b\"".into(), String::new()], ..Default::default() };
        Fixture {
            outputs: vec![vec![1.5, -2.0], vec![0.0, 7.0]],
            exact: vec![Exact::default(), text],
            columns: vec![(0, 1), (1, 0), (0, 0)],
            types: vec![VarType::Real, VarType::String, VarType::Real],
        }
    }

    fn view(f: &Fixture, time: f64, sample: bool, recording: bool) -> View<'_> {
        View { time, step: 0.0, outputs: &f.outputs, exact: &f.exact, columns: &f.columns, column_types: &f.types, sample, recording, progress: None }
    }

    #[test]
    fn a_view_reads_the_recorded_columns_and_the_text_of_string_columns() {
        // Expected by hand from the fixture: column order (0,1), (1,0), (0,0).
        let f = fixture();
        let v = view(&f, 0.0, true, true);
        assert_eq!(v.recorded().collect::<Vec<_>>(), [-2.0, 0.0, 1.5]);
        assert_eq!([v.text(0), v.text(1), v.text(2)], [None, Some("a \"b\""), None]);
        let mut line = String::new();
        assert!(!v.write_exact(0, &mut line) && line.is_empty(), "a Real column is written from its f64");
        assert!(v.write_exact(1, &mut line));
        assert_eq!(line, "\"a \"\"b\"\"\"", "RFC 4180: in quotes, each quote doubled");
    }

    #[test]
    fn the_csv_writer_writes_the_header_the_sampled_rows_and_the_last_point_once() {
        // Expected: the CSV contract written out by hand. Header names with a comma
        // or a quote are quoted; rows only while recording, at samples, plus the last
        // point at the finish unless it was a sample.
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("r.csv");
        let f = fixture();
        let mut w = CsvWriter::create(&path).unwrap();
        let names = ["u.x".to_string(), "a,b".into(), "q\"".into()];
        w.start(&names, &view(&f, 0.0, true, false)); // settling: no row
        w.point(&view(&f, 0.5, true, false)); // settling: no row
        w.point(&view(&f, 1.0, true, true)); // row
        w.point(&view(&f, 1.25, false, true)); // not on the grid: no row
        w.finish(&view(&f, 1.25, false, true)); // the last point: a row
        assert_eq!(w.rows, 2);
        w.close().unwrap();
        let body = "-2,\"a \"\"b\"\"\",1.5";
        assert_eq!(std::fs::read_to_string(&path).unwrap(), format!("time,u.x,\"a,b\",\"q\"\"\"\n1,{body}\n1.25,{body}\n"));

        // Recording from the start, ending on a sample: the initial row, and the
        // last row not written twice.
        let mut w = CsvWriter::create(&path).unwrap();
        w.start(&names[..1], &view(&f, 0.0, true, true));
        w.point(&view(&f, 2.0, true, true));
        w.finish(&view(&f, 2.0, true, true));
        w.close().unwrap();
        assert_eq!(w.rows, 2);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), format!("time,u.x\n0,{body}\n2,{body}\n"));

        // Never recording (stopped while settling): the header alone.
        let mut w = CsvWriter::create(&path).unwrap();
        w.start(&names[..1], &view(&f, 0.0, true, false));
        w.finish(&view(&f, 3.0, false, false));
        w.close().unwrap();
        assert_eq!((w.rows, std::fs::read_to_string(&path).unwrap()), (0, "time,u.x\n".to_string()));
    }

    #[test]
    fn the_csv_writer_flushes_a_row_only_after_a_second() {
        // The contract: rows stay in the 1 MiB buffer, and the first row written a
        // second or more after the last flush is flushed to the file.
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("r.csv");
        let f = fixture();
        let mut w = CsvWriter::create(&path).unwrap();
        w.start(&["u.x".to_string(), "s".into(), "v".into()], &view(&f, 0.0, true, true));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "", "flushed before a second had passed");
        std::thread::sleep(std::time::Duration::from_millis(1100));
        w.point(&view(&f, 1.0, true, true));
        let on_disk = std::fs::read_to_string(&path).unwrap();
        assert_eq!(on_disk.lines().count(), 3, "not flushed a second later: {on_disk:?}");
        w.point(&view(&f, 2.0, true, true));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), on_disk, "flushed again at once");
        w.close().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap().lines().count(), 4);
    }

    #[test]
    fn a_write_error_is_kept_and_reported_by_close() {
        // /dev/full accepts the open and refuses every write with ENOSPC.
        let f = fixture();
        let mut w = CsvWriter::create(Path::new("/dev/full")).unwrap();
        w.start(&["u.x".to_string()], &view(&f, 0.0, true, true));
        w.finish(&view(&f, 1.0, false, true));
        let e = w.close().expect_err("a full device, yet close reports no error");
        assert_eq!(e.raw_os_error(), Some(28), "ENOSPC expected: {e}");
    }

    /// The power-loss unit 0 output 0 at `(time, value)` points through `Stats`.
    fn power_view(outputs: &[Vec<f64>], time: f64, recording: bool) -> View<'_> {
        View { time, step: 0.0, outputs, exact: &[], columns: &[], column_types: &[], sample: true, recording, progress: None }
    }

    #[test]
    fn power_loss_means_are_trapezoid_time_averages_over_the_recorded_span() {
        // p(t) = 3 t^2 recorded at t = 1, 1.5, 3 (uneven), settling before at t = 0,
        // 0.5 (p = 100, not recorded). Trapezoids by hand: 0.5 (3 + 6.75) 0.5 =
        // 2.4375 and 0.5 (6.75 + 27) 1.5 = 25.3125, sum 27.75 over the span 2:
        // mean 13.875 (the exact mean of 3 t^2 over [1, 3] is 13, the trapezoid
        // overestimates a convex function). Unit 1's output 1 is 5 - t: linear, so
        // the trapezoids are exact, mean 5 - 2 = 3 over [1, 3].
        let mut s = Stats::new(vec![(0, 0, "a".into()), (1, 1, "b".into())]);
        let at = |t: f64, rec: bool| {
            let p = if rec { 3.0 * t * t } else { 100.0 };
            vec![vec![p], vec![0.0, 5.0 - t]]
        };
        let o = at(0.0, false);
        s.start(&[], &power_view(&o, 0.0, false));
        let o = at(0.5, false);
        s.point(&power_view(&o, 0.5, false));
        for t in [1.0, 1.5, 3.0] {
            let o = at(t, true);
            s.point(&power_view(&o, t, true));
        }
        let m = s.power_loss_means();
        assert_eq!(m.len(), 2);
        assert_eq!((m[0].0.as_str(), m[1].0.as_str()), ("a", "b"));
        assert!((m[0].1 - 13.875).abs() < 1e-14, "{m:?}");
        assert!((m[1].1 - 3.0).abs() < 1e-15, "{m:?}");
    }

    #[test]
    fn a_single_recorded_point_gives_its_value_as_the_mean() {
        // No span to average over: the mean is the one value (not 0 / 0).
        let mut s = Stats::new(vec![(0, 0, "a".into())]);
        let o = vec![vec![42.0]];
        s.start(&[], &power_view(&o, 2.0, true));
        assert_eq!(s.power_loss_means(), [("a".to_string(), 42.0)]);
        // Nothing recorded: no means.
        assert!(Stats::new(vec![(0, 0, "a".into())]).power_loss_means().is_empty());
    }

    #[test]
    fn error_statistics_count_every_estimate_and_the_steps_accepted() {
        // Hand values: errors 0.5 (accepted, h 0.1), 4 (rejected, h 0.2), 1
        // (accepted, h 0.05), none (accepted, h 0.3): count 3, mean 5.5 / 3, max 4,
        // accepted max 1, steps 0.05..0.3 (the rejected 0.2 not among them).
        let mut s = Stats::new(vec![]);
        let e = |step: f64, error: Option<f64>, accepted: bool| StepEvent { time: 0.0, step, error, accepted, jump: false };
        for ev in [e(0.1, Some(0.5), true), e(0.2, Some(4.0), false), e(0.05, Some(1.0), true), e(0.3, None, true)] {
            s.step(&ev);
        }
        let r = &s.errors;
        assert_eq!((r.count, r.max, r.accepted_max, r.min_step, r.max_step), (3, 4.0, 1.0, 0.05, 0.3));
        assert!((r.mean - 5.5 / 3.0).abs() < 1e-15, "{r:?}");
    }

    #[test]
    fn the_recorder_keeps_the_sampled_rows_the_steps_and_the_jumps() {
        // By hand: the initial point while settling is not kept, a point off the
        // grid is not kept; steps in order, the jump at index 1, one rejection.
        let f = fixture();
        let mut r = Recorder::default();
        r.start(&["x".to_string()], &view(&f, 0.0, true, false));
        r.point(&view(&f, 0.5, true, false));
        r.point(&view(&f, 1.0, true, true));
        r.point(&view(&f, 1.5, false, true));
        let e = |step: f64, accepted: bool, jump: bool| StepEvent { time: 0.0, step, error: None, accepted, jump };
        for ev in [e(0.5, true, false), e(0.25, false, false), e(0.125, true, true), e(0.5, true, false)] {
            r.step(&ev);
        }
        assert_eq!(r.names, ["x"]);
        assert_eq!(r.times, [1.0]);
        assert_eq!(r.rows, [vec![-2.0, 0.0, 1.5]]);
        assert_eq!((r.steps.as_slice(), r.jumps.as_slice(), r.rejected), (&[0.5, 0.125, 0.5][..], &[1][..], 1));
        let mut r = Recorder::default();
        r.start(&[], &view(&f, 0.0, false, true));
        assert_eq!(r.times, [0.0], "the initial point is kept when recording from the start");
    }
}

#[cfg(test)]
mod progress_tests {
    //! The progress display's figures by hand, without a terminal or the
    //! wall time: the pure functions the display calls, and the bar drawn
    //! on a hidden target.
    use super::*;
    use std::time::{Duration, Instant};

    #[test]
    fn the_time_left_is_the_time_so_far_scaled_by_the_share_still_to_do() {
        // At a constant rate, a share p done in `e` leaves e (1 - p) / p:
        // a quarter in 30 s leaves 90 s, 80 % in 8 s leaves 2 s.
        assert_eq!(Progress::time_left(Duration::from_secs(30), 0.25), Some(90.0));
        assert_eq!(Progress::time_left(Duration::from_secs(8), 0.8).map(|s| (s * 1e12).round() / 1e12), Some(2.0));
        assert_eq!(Progress::time_left(Duration::from_millis(1500), 0.5), Some(1.5));
        // Done (or past the end, by rounding): nothing left.
        assert_eq!(Progress::time_left(Duration::from_secs(30), 1.0), Some(0.0));
        assert_eq!(Progress::time_left(Duration::from_secs(30), 1.5), Some(0.0));
        // Nothing done yet: no rate, no estimate (not an infinite one).
        assert_eq!(Progress::time_left(Duration::from_secs(30), 0.0), None);
        assert_eq!(Progress::time_left(Duration::from_secs(30), -0.1), None);
        assert_eq!(Progress::time_left(Duration::from_secs(30), f64::NAN), None);
    }

    #[test]
    fn the_progress_line_reads_time_steps_share_and_time_left() {
        // Written out by hand: t to 1e-6 s, the share and the time left to whole
        // units (60 % done after 12 s: 8 s left).
        assert_eq!(
            Progress::line(1.5, 150_000, Some(0.6), Duration::from_secs(12)),
            "progress: t = 1.500000 s, 150000 macro steps, 60 % done, about 8 s left"
        );
        // No share known, or none done: time and steps only.
        assert_eq!(Progress::line(0.25, 7, None, Duration::from_secs(12)), "progress: t = 0.250000 s, 7 macro steps");
        assert_eq!(Progress::line(0.0, 0, Some(0.0), Duration::from_secs(12)), "progress: t = 0.000000 s, 0 macro steps");
    }

    #[test]
    fn the_bar_is_at_the_share_done_in_thousandths_and_redrawn_every_100_ms() {
        assert_eq!([0.0, 0.25, 0.5004, 1.0].map(Progress::bar_position), [0, 250, 500, 1000]);
        // Outside 0..1 (rounding at the ends): clamped.
        assert_eq!([-0.1, 1.7].map(Progress::bar_position), [0, 1000]);
        assert!(!Progress::bar_due(Duration::from_millis(99)));
        assert!(Progress::bar_due(Duration::from_millis(100)));
        assert!(Progress::bar_due(Duration::from_secs(3)));
    }

    #[test]
    fn a_bar_follows_the_points_and_is_cleared_at_the_finish() {
        // A bar drawn to a hidden target, its last redraw 200 ms ago (due):
        // the point sets its position (a quarter: 250 of 1000) and the time.
        let bar = indicatif::ProgressBar::with_draw_target(Some(1000), indicatif::ProgressDrawTarget::hidden());
        let mut p = Progress::with_bar(Some(bar.clone()), Duration::from_secs(10));
        p.last = Instant::now().checked_sub(Duration::from_millis(200)).unwrap();
        let view = View { time: 0.75, step: 0.0, outputs: &[], exact: &[], columns: &[], column_types: &[], sample: true, recording: true, progress: Some(0.25) };
        p.point(&view);
        assert_eq!((bar.position(), bar.message()), (250, "0.750000 s".to_string()));
        assert_eq!(p.points, 1);
        assert!(!bar.is_finished());
        p.finish(&view);
        assert!(bar.is_finished(), "the bar is cleared at the finish");
    }
}
