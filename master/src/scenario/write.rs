//! A scenario back to TOML ([`Scenario::to_toml`]): the keys that read back
//! to an equal scenario, defaults left out, FMU paths relative to the
//! scenario's folder where they lie under it. The SSP export writes its
//! settings tables ([`Scenario::settings_tables`]) into its annotation.
//!
//! Must never: write a key the reader would refuse, or touch an FMU.

use super::{AlgorithmConfig, Hosting, Interface, Kind, Norm, OnJump, Scenario, StepLaw, Stop, UnitDecl};
use toml::{Table, Value};

/// The tables that say how a scenario runs (not what it couples): what an
/// SSP archive carries in our annotation and a sidecar may replace.
pub const SETTINGS_TABLES: [&str; 5] = ["simulation", "algorithm", "output", "engine", "coupling"];

fn name(pair: &(String, String)) -> Value {
    Value::String(format!("{}.{}", pair.0, pair.1))
}

fn names<'a>(pairs: impl IntoIterator<Item = &'a (String, String)>) -> Value {
    Value::Array(pairs.into_iter().map(name).collect())
}

fn strings(list: &[String]) -> Value {
    Value::Array(list.iter().cloned().map(Value::String).collect())
}

/// `k pi` as `"<k>pi"`: `k = period / pi` in the shortest form that reads
/// back to the same double, whose product with pi (the reader's) is `period`
/// again bit for bit (correctly rounded division then multiplication by the
/// same number; the test tries many periods).
fn pi_multiple(period: f64) -> String {
    format!("{}pi", period / std::f64::consts::PI)
}

impl Scenario {
    /// The scenario as TOML text, in the scenario's folder's terms: read back
    /// with [`Scenario::parse`] at the same path it gives an equal scenario.
    pub fn to_toml(&self) -> String {
        self.to_table().to_string()
    }

    /// The settings tables ([`SETTINGS_TABLES`]) of [`Scenario::to_toml`].
    pub fn settings_tables(&self) -> Table {
        let mut all = self.to_table();
        all.retain(|k, _| SETTINGS_TABLES.contains(&k));
        all
    }

    fn to_table(&self) -> Table {
        let mut doc = Table::new();
        doc.insert("simulation".into(), Value::Table(self.simulation_table()));
        let algorithm = algorithm_table(&self.algorithm);
        if !algorithm.is_empty() {
            doc.insert("algorithm".into(), Value::Table(algorithm));
        }
        let units = self.units.iter().map(|u| {
            let mut t = Table::new();
            t.insert("name".into(), Value::String(u.name.clone()));
            let fmu = u.fmu.strip_prefix(&self.dir).unwrap_or(&u.fmu);
            t.insert("fmu".into(), Value::String(fmu.display().to_string()));
            t.extend(unit_options(u).into_iter().map(|(k, v)| (k.to_string(), v)));
            if !u.settings.is_empty() {
                let parameters = u.settings.iter().map(|s| (s.variable.clone(), s.value.clone())).collect();
                t.insert("parameters".into(), Value::Table(parameters));
            }
            Value::Table(t)
        });
        doc.insert("unit".into(), Value::Array(units.collect()));
        if !self.connections.is_empty() {
            let connections = self.connections.iter().map(|c| Value::Table(Table::from_iter([("from".to_string(), name(&c.from)), ("to".to_string(), name(&c.to))])));
            doc.insert("connection".into(), Value::Array(connections.collect()));
        }
        let mut output = Table::new();
        if let Some(r) = &self.record {
            output.insert("record".into(), strings(r));
        }
        if let Some(i) = self.interval {
            output.insert("interval".into(), Value::Float(i));
        }
        if !output.is_empty() {
            doc.insert("output".into(), Value::Table(output));
        }
        if !self.couplings.is_empty() {
            let couplings = self.couplings.iter().map(|c| Value::Table(Table::from_iter([("force".to_string(), Value::String(c.force.clone())), ("motion".to_string(), Value::String(c.motion.clone()))])));
            doc.insert("coupling".into(), Value::Array(couplings.collect()));
        }
        if let Some(e) = &self.engine {
            let mut t = Table::new();
            if let Some(c) = &e.crank {
                t.insert("crank".into(), Value::String(c.clone()));
            }
            if !e.power_loss.is_empty() {
                t.insert("power_loss".into(), strings(&e.power_loss));
            }
            doc.insert("engine".into(), Value::Table(t));
        }
        if self.sweep_slurm != Default::default() {
            if let Ok(slurm) = Value::try_from(&self.sweep_slurm) {
                doc.insert("sweep".into(), Value::Table(Table::from_iter([("slurm".to_string(), slurm)])));
            }
        }
        doc
    }

    fn simulation_table(&self) -> Table {
        let mut t = Table::new();
        if self.start_time != 0.0 {
            t.insert("start_time".into(), Value::Float(self.start_time));
        }
        match &self.stop {
            Stop::Time(s) => {
                t.insert("stop_time".into(), Value::Float(*s));
            }
            Stop::Cycles { cycles, settle, max_time, adaptive } => {
                t.insert("cycles".into(), Value::Float(*cycles));
                if *settle != 0.0 {
                    t.insert("settle_cycles".into(), Value::Float(*settle));
                }
                if let Some(m) = max_time {
                    t.insert("stop_time".into(), Value::Float(*m));
                }
                if let Some(a) = adaptive {
                    t.insert("settle_tolerance".into(), Value::Float(a.tolerance));
                    t.insert("max_settle_cycles".into(), Value::Integer(a.max_cycles.into()));
                    t.insert("settle_signals".into(), names(&a.signals));
                    if let Some(e) = &a.energy {
                        t.insert("settle_energy".into(), names([&e.kinetic, &e.work]));
                        t.insert("settle_energy_tolerance".into(), Value::Float(e.tolerance));
                    }
                }
            }
        }
        if let Some(c) = &self.cycle {
            t.insert("cycle_variable".into(), name(&c.variable));
            let period = if c.angle { Value::String(pi_multiple(c.period)) } else { Value::Float(c.period) };
            t.insert("cycle_period".into(), period);
        }
        t
    }
}

/// The `[algorithm]` keys of `a` that differ from the defaults (all of error
/// control's, when it is on).
fn algorithm_table(a: &AlgorithmConfig) -> Table {
    let d = AlgorithmConfig::default();
    let mut t = Table::new();
    if a.kind == Kind::GaussSeidel {
        t.insert("kind".into(), Value::String("gauss-seidel".into()));
    }
    if a.extrapolation != d.extrapolation {
        t.insert("extrapolation".into(), Value::Integer(a.extrapolation.into()));
    }
    if a.step != d.step {
        t.insert("step".into(), Value::Float(a.step));
    }
    if a.min_step != d.min_step {
        t.insert("min_step".into(), Value::Float(a.min_step));
    }
    if a.max_step != d.max_step {
        t.insert("max_step".into(), Value::Float(a.max_step));
    }
    if a.threads != d.threads {
        t.insert("threads".into(), Value::Integer(a.threads as i64));
    }
    if a.init_tolerance != d.init_tolerance {
        t.insert("init_tolerance".into(), Value::Float(a.init_tolerance));
    }
    if a.init_max_iterations != d.init_max_iterations {
        t.insert("init_max_iterations".into(), Value::Integer(a.init_max_iterations.into()));
    }
    if let Some(c) = &a.control {
        t.insert("rtol".into(), Value::Float(c.rtol));
        t.insert("atol".into(), Value::Float(c.atol));
        if c.norm == Norm::Max {
            t.insert("norm".into(), Value::String("max".into()));
        }
        t.insert("safety".into(), Value::Float(c.safety));
        t.insert("max_growth".into(), Value::Float(c.max_growth));
        t.insert("max_shrink".into(), Value::Float(c.max_shrink));
        t.insert("max_rejections".into(), Value::Integer(c.max_rejections.into()));
        if !c.accept_at_min_step {
            t.insert("on_min_step".into(), Value::String("fail".into()));
        }
        if c.on_jump == OnJump::MinStep {
            t.insert("on_jump".into(), Value::String("min_step".into()));
        }
        t.insert("jump_resolution".into(), Value::Float(c.jump_resolution));
        if c.step_law == StepLaw::Integral {
            t.insert("step_law".into(), Value::String("integral".into()));
        }
        if !c.atol_for.is_empty() {
            t.insert("atol_for".into(), Value::Table(c.atol_for.iter().map(|(k, v)| (k.clone(), Value::Float(*v))).collect()));
        }
    }
    t
}

/// The `[[unit]]` keys of `u` besides `name`, `fmu` and `parameters` that differ
/// from their defaults, in the order SSP export writes them as attributes of its
/// unit annotation (`crate::ssp`): the stop time, the step options, the hosting,
/// the interface and its solver settings. The one list of a unit's options.
pub(crate) fn unit_options(u: &UnitDecl) -> Vec<(&'static str, Value)> {
    let mut o = Vec::new();
    if !u.stop_time_defined {
        o.push(("stop_time_defined", Value::Boolean(false)));
    }
    if u.step_options.event_mode {
        o.push(("event_mode", Value::Boolean(true)));
    }
    if u.step_options.early_return {
        o.push(("early_return", Value::Boolean(true)));
    }
    match u.hosting {
        Hosting::InProcess => {}
        Hosting::Isolated { timeout_s: None } => o.push(("isolate", Value::Boolean(true))),
        Hosting::Isolated { timeout_s: Some(s) } => o.push(("timeout_s", Value::Float(s))),
    }
    match u.interface {
        Interface::FmuDefault(_) => {}
        Interface::CoSimulation => o.push(("kind", Value::String("co-simulation".into()))),
        Interface::ModelExchange(_) => o.push(("kind", Value::String("model-exchange".into()))),
    }
    if let Some(m) = u.interface.me_options() {
        if let Some(solver) = m.solver {
            o.push(("solver", Value::String(solver.name().into())));
        }
        for (key, v) in [("rtol", m.rtol), ("atol", m.atol)] {
            if let Some(x) = v {
                o.push((key, Value::Float(x)));
            }
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{AlgorithmKeys, CyclePeriod, UnitDecl};
    use std::path::Path;

    /// Every shipped scenario, written back and read again at its own path,
    /// is the scenario read from the file.
    #[test]
    fn every_shipped_scenario_reads_back_from_its_toml() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|e| e == "toml")).collect();
        files.sort();
        assert!(files.len() >= 9, "{} scenarios in {}", files.len(), dir.display());
        for f in files {
            let read = Scenario::load(&f).unwrap_or_else(|e| panic!("{e}"));
            let text = read.to_toml();
            let back = Scenario::parse(&text, &f).unwrap_or_else(|e| panic!("{}: {e}\n{text}", f.display()));
            assert_eq!(back, read, "{}:\n{text}", f.display());
        }
    }

    /// The loop iteration's tolerance and limit, off their defaults (1e-10,
    /// 100), are written and read back as given.
    #[test]
    fn the_loop_iterations_settings_read_back() {
        let text = "[simulation]\nstop_time = 1.0\n[algorithm]\nstep = 1e-3\ninit_tolerance = 1e-12\ninit_max_iterations = 7\n[[unit]]\nname = \"a\"\nfmu = \"a.fmu\"\n";
        let path = Path::new("dir/s.toml");
        let read = Scenario::parse(text, path).unwrap();
        assert_eq!((read.algorithm.init_tolerance, read.algorithm.init_max_iterations), (1e-12, 7));
        let back = Scenario::parse(&read.to_toml(), path).unwrap();
        assert_eq!(back, read, "{}", read.to_toml());
    }

    /// A period in pi reads back bit for bit, for the E6's 4 pi and 10,000
    /// multiples spread over (0, 100).
    #[test]
    fn a_period_in_pi_reads_back_bit_for_bit() {
        let ks = (1..=10_000).map(|i| i as f64 * 0.009_999_7).chain([4.0, 2.0, 1.0 / 3.0]);
        for k in ks {
            let period = CyclePeriod::Pi(k).value();
            let text = pi_multiple(period);
            let k_back: f64 = text.strip_suffix("pi").unwrap().parse().unwrap();
            assert_eq!(CyclePeriod::Pi(k_back).value().to_bits(), period.to_bits(), "{k}: {text}");
        }
        assert_eq!(pi_multiple(4.0 * std::f64::consts::PI), "4pi");
    }

    /// A scenario built in code equals the same scenario read from TOML (keys
    /// as written in the file, defaults filled in the same way), and its TOML
    /// reads back to it.
    #[test]
    fn a_scenario_built_in_code_equals_its_file_and_reads_back() {
        let text = "[simulation]\nstop_time = 2.0\n[algorithm]\nstep = 1e-3\nrtol = 1e-4\n[algorithm.atol_for]\n\"a.*\" = 1e-2\n[[unit]]\nname = \"a\"\nfmu = \"../a.fmu\"\ntimeout_s = 3.0\n[unit.parameters]\nk = 2.0\nname = \"table.csv\"\n[[connection]]\nfrom = \"a.y\"\nto = \"a.u\"\n[output]\nrecord = [\"a.y\"]\n";
        let path = Path::new("dir/s.toml");
        let read = Scenario::parse(text, path).unwrap();
        let unit = UnitDecl { hosting: crate::scenario::Hosting::Isolated { timeout_s: Some(3.0) }, ..UnitDecl::new("a", "../a.fmu").set("name", "table.csv").set("k", 2.0) };
        let built = Scenario::builder("dir")
            .file(path)
            .stop_time(2.0)
            .algorithm(AlgorithmKeys { step: Some(1e-3), rtol: Some(1e-4), atol_for: [("a.*".to_string(), 1e-2)].into(), ..Default::default() })
            .unit(unit)
            .connect("a.y", "a.u")
            .record(["a.y"])
            .build()
            .unwrap();
        assert_eq!(built, read);
        // The defaults filled in as the module docs give them: atol = 1e-3 rtol, jump_resolution = step / 10.
        let c = built.algorithm.control.as_ref().unwrap();
        assert_eq!((c.atol, c.jump_resolution, c.safety), (1e-4 * 1e-3, 1e-3 * 0.1, 0.9));
        assert_eq!(Scenario::parse(&built.to_toml(), path).unwrap(), built);
        assert_eq!(built.units[0].fmu, Path::new("dir/../a.fmu"));
        assert!(built.to_toml().contains("fmu = \"../a.fmu\""), "{}", built.to_toml());
    }

    /// Every per-unit option off its default survives `to_toml` (the unit table
    /// is written back key by key, so a key missing there would be lost).
    #[test]
    fn every_unit_option_reads_back_from_its_toml() {
        let text = "[simulation]\nstop_time = 1.0\n[[unit]]\nname = \"a\"\nfmu = \"a.fmu\"\nisolate = true\nstop_time_defined = false\nevent_mode = true\nearly_return = true\n[[unit]]\nname = \"b\"\nfmu = \"b.fmu\"\ntimeout_s = 5.0\nkind = \"model-exchange\"\nsolver = \"rk45\"\nrtol = 1e-7\natol = 1e-9\n";
        let path = Path::new("dir/s.toml");
        let read = Scenario::parse(text, path).unwrap();
        assert_eq!(read.units[0].step_options, crate::fmi::unit::StepOptions { event_mode: true, early_return: true });
        assert!(!read.units[0].stop_time_defined);
        let back = Scenario::parse(&read.to_toml(), path).unwrap();
        assert_eq!(back, read, "{}", read.to_toml());
    }
}
