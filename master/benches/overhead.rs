//! Master overhead per macro step (a bench binary, not a test).
//!
//! Two trivial FMUs (`test_faulty`: `y += h (1 + u)`), coupled both ways
//! (`a.y -> b.u`, `b.y -> a.u`), fixed step, no observers:
//! - `master`: `Master::run`, time per macro step;
//! - `direct`: the minimal FMI call sequence a master has to make per step
//!   (SetReal, DoStep, GetReal per unit) through the same safe wrapper, in a plain loop;
//! - overhead = master - direct: the master's own cost per macro step;
//! - `rust`: the same unit code (`test_faulty::Faulty`) called directly in Rust
//!   through `fmu_export::testing::Harness`, no FMI at all.
//!
//! Run: `cargo bench -p cosim --bench overhead`.

#[path = "../tests/common/mod.rs"]
mod common;

use cosim::algorithm::Master;
use cosim::fmi::{Fmu, Instance};
use std::time::Instant;

fn scenario(steps: u64, kind: &str, ctrl: &str) -> String {
    let f = common::fmu("test_faulty");
    format!(
        "[simulation]\nstop_time = {}\n[algorithm]\nkind = \"{kind}\"\nstep = 1e-3\n{ctrl}\n[[unit]]\nname = \"a\"\nfmu = \"{f}\"\n[[unit]]\nname = \"b\"\nfmu = \"{f}\"\n[[connection]]\nfrom = \"a.y\"\nto = \"b.u\"\n[[connection]]\nfrom = \"b.y\"\nto = \"a.u\"\n[output]\nrecord = [\"a.y\", \"b.y\"]\n",
        steps as f64 * 1e-3
    )
}

fn master(steps: u64, kind: &str, ctrl: &str) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let sys = common::system(dir.path(), &scenario(steps, kind, ctrl));
    let mode = cosim::run::scenario_mode(&sys);
    let mut m = Master::new(&sys, mode, false).unwrap();
    let t = Instant::now();
    let o = m.run(&mut []);
    let dt = t.elapsed().as_secs_f64();
    assert!(
        matches!(o.status, cosim::algorithm::Status::Completed),
        "{:?}",
        o.status
    );
    dt / o.macro_steps as f64
}

fn direct(steps: u64) -> f64 {
    let fmu = Fmu::load(std::path::Path::new(&common::fmu("test_faulty"))).unwrap();
    let vr = |n: &str| fmu.md.find(n).unwrap().var_ref();
    let (u, y) = ([vr("u")], [vr("y")]);
    let mut a = Instance::new(fmu.clone(), "a", false).unwrap();
    let mut b = Instance::new(fmu.clone(), "b", false).unwrap();
    for i in [&mut a, &mut b] {
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
    }
    let (mut ya, mut yb) = ([0.0], [0.0]);
    let h = 1e-3;
    let t0 = Instant::now();
    for k in 0..steps {
        let t = k as f64 * h;
        a.set_real(&u, &yb).unwrap();
        b.set_real(&u, &ya).unwrap();
        a.do_step(t, h).unwrap();
        b.do_step(t, h).unwrap();
        a.get_real(&y, &mut ya).unwrap();
        b.get_real(&y, &mut yb).unwrap();
    }
    t0.elapsed().as_secs_f64() / steps as f64
}

fn rust(steps: u64) -> f64 {
    use fmu_export::testing::Harness;
    let mut a = Harness::<test_faulty::Faulty>::new(|_| {}).unwrap();
    let mut b = Harness::<test_faulty::Faulty>::new(|_| {}).unwrap();
    let h = 1e-3;
    let t0 = Instant::now();
    for _ in 0..steps {
        let (ya, yb) = (a.store.real(test_faulty::Y), b.store.real(test_faulty::Y));
        a.store.set_real(test_faulty::U, yb);
        b.store.set_real(test_faulty::U, ya);
        a.step(h).unwrap();
        b.step(h).unwrap();
    }
    std::hint::black_box((a.store.real(test_faulty::Y), b.store.real(test_faulty::Y)));
    t0.elapsed().as_secs_f64() / steps as f64
}

fn main() {
    // Cargo passes `--bench`; ignore arguments. The machine is shared: each figure is
    // the minimum over interleaved repetitions.
    let steps = 100_000;
    let _ = master(1000, "jacobi", ""); // warm up (extraction cache, page faults)
    let mut best = [f64::INFINITY; 5];
    for _ in 0..7 {
        let m = [
            rust(steps),
            direct(steps),
            master(steps, "jacobi", ""),
            master(steps, "gauss-seidel", ""),
            master(steps, "jacobi", "rtol = 1e-3\natol = 1e-3\nmax_step = 1e-3"),
        ];
        for (b, x) in best.iter_mut().zip(m) {
            *b = b.min(x);
        }
    }
    let [r, d, mj, mg, mc] = best;
    println!("two trivial FMUs, {steps} macro steps, best of 7:");
    println!(
        "  same unit code called directly in Rust (no FMI):        {:8.3} us/step",
        r * 1e6
    );
    println!(
        "  direct FMI call loop (SetReal+DoStep+GetReal per unit): {:8.3} us/step",
        d * 1e6
    );
    println!("  master, Jacobi, fixed step:                             {:8.3} us/step (overhead {:.3} us)", mj * 1e6, (mj - d) * 1e6);
    println!("  master, Gauss-Seidel, fixed step:                       {:8.3} us/step (overhead {:.3} us)", mg * 1e6, (mg - d) * 1e6);
    println!("  master, Jacobi, error control (+ state save per step):  {:8.3} us/step (overhead {:.3} us)", mc * 1e6, (mc - d) * 1e6);
}
