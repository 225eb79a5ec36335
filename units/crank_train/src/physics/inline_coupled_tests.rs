//! Tests of the coupled torsion of the inline crank train (docs/model.md section 4.9):
//! each against a value found without the model's equations of motion (a conservation
//! law, a Holzer table, the statics of springs in series, the rigid crank's run).

use super::*;
use crate::physics::table::LoadTorque;

fn i4() -> Inline {
    Inline::e6(4, &e6_data::inline::I4_THROWS_DEG, &e6_data::inline::I4_FIRING_ORDER)
}

fn coupled(mut e: Inline) -> Inline {
    e.torsion.coupling = TorsionCoupling::Coupled;
    e
}

/// The E6 inline engine of `n` cylinders firing in order, its pistons on ideal guides.
pub(super) fn firing_in_order(n: usize) -> Inline {
    super::big_end_tests::firing_in_order(n)
}

/// The chain's springs (Carter's formula; checked by hand in `torsion_tests`), front to flywheel.
fn springs(e: &Inline) -> Vec<f64> {
    let t = e.torsion_model().unwrap();
    (0..e.cylinders).map(|i| -t.k[i][i + 1]).collect()
}

/// Holzer's table of a free-free chain (Den Hartog, Mechanical Vibrations, sec. 5.5): the
/// amplitudes of every inertia swinging at `w` with 1 at the first, and the residual torque
/// beyond the last (zero at a natural frequency).
fn holzer(j: &[f64], k: &[f64], w: f64) -> (Vec<f64>, f64) {
    let (mut theta, mut torque) = (1.0, 0.0);
    let mut amp = Vec::new();
    for i in 0..j.len() {
        amp.push(theta);
        torque += j[i] * w * w * theta;
        if i < k.len() {
            theta -= torque / k[i];
        }
    }
    (amp, torque)
}

/// The natural frequencies (rad/s) below `w_max` of the chain: the torsion tests' scan of
/// the same Holzer residual.
use super::torsion_tests::holzer_frequencies;

/// At rest on ideal bearings and guides, no gravity, no load, no offset, no damping.
fn at_rest(mut e: Inline) -> Inline {
    e.base.ideal_bearings = true;
    e.base.ideal_piston_guide = true;
    e.base.gravity = 0.0;
    e.base.crank_offset = 0.0;
    e.base.load = LoadTorque::Constant(0.0);
    e.base.speed_initial = 0.0;
    e.base.theta_initial = 0.0;
    e.torsion.damping_ratio = 0.0;
    e
}

#[test]
fn free_torsional_vibration_at_dead_centre_runs_at_the_holzer_frequencies() {
    // The inline-4 at rest with throws 1 and 4 at TDC (2 and 3 at BDC), released from each
    // mode's shape: the twist of throw 1 swings at that mode's frequency. The independent
    // value: Holzer's table of the free-free chain whose throw inertia is, by hand at a dead
    // centre, the segment's polar inertia, the rod's translation (its centre moves sideways
    // at (1 - a / L) r phi') and rotation (at r phi' / L); the piston stands still (its
    // (dx/dtheta)^2 is 0 there), and the flywheel's 2.4546 kg m^2.
    let e = coupled(at_rest(i4()));
    let p = &e.base;
    let (r, l, a) = (p.crank_radius, p.conrod_length, p.conrod_com_from_big_end);
    let segment = p.crankshaft_inertia[2] + p.crankshaft_mass * (p.crankshaft_com[0].powi(2) + p.crankshaft_com[1].powi(2));
    let throw = segment + p.conrod_mass * ((1.0 - a / l) * r).powi(2) + p.conrod_inertia * (r / l).powi(2);
    let mut j = vec![throw; 4];
    j.push(p.flywheel_inertia[2]);
    let k = springs(&e);
    let modes = holzer_frequencies(&j, &k, 2.0 * std::f64::consts::PI * 1500.0);
    assert_eq!(modes.len(), 4, "{modes:?}");
    for (m, &w) in modes.iter().enumerate() {
        let (amp, _) = holzer(&j, &k, w);
        let tol = Tolerances { rtol: 1e-10, atol_q: 1e-14, atol_v: 1e-10, max_steps: 1_000_000 };
        let mut t = InlineTrain::new(e.clone(), tol).unwrap();
        // the mode's shape relative to the flywheel (theta = the flywheel's angle, at 0),
        // 1e-5 rad at throw 1
        let eps = 1e-5 / (amp[0] - amp[4]);
        for c in 0..4 {
            t.q[tw(c)] = eps * (amp[c] - amp[4]);
        }
        let period = 2.0 * std::f64::consts::PI / w;
        let dt = period / 64.0;
        let path = InlinePath::held([0.0; N_INPUTS]);
        let mut crossings = Vec::new();
        let mut prev = (0.0, t.q[tw(0)]);
        for s in 1..=64 * 12 {
            t.step(dt, &path).unwrap();
            let x = t.q[tw(0)];
            if x.signum() != prev.1.signum() {
                crossings.push(prev.0 + dt * prev.1 / (prev.1 - x));
            }
            prev = (s as f64 * dt, x);
        }
        let n = crossings.len();
        let measured = std::f64::consts::PI * (n - 1) as f64 / (crossings[n - 1] - crossings[0]);
        eprintln!("mode {}: Holzer {:.3} Hz, coupled run {:.3} Hz ({:+.2e}), {n} zero crossings", m + 1, w / (2.0 * std::f64::consts::PI), measured / (2.0 * std::f64::consts::PI), measured / w - 1.0);
        // measured: -7.5e-7 (mode 1) to -2.6e-7 (mode 4) at 199.86, 561.98, 855.70, 1044.83
        // Hz (the dead centre's inertia, not the mean's 193.5 Hz): bound 2.2e-6
        assert!((measured / w - 1.0).abs() < 2.2e-6, "mode {}: {measured} vs Holzer {w}", m + 1);
    }
}

#[test]
fn a_steady_torque_on_the_front_throw_twists_the_coupled_shaft_by_its_compliance() {
    // Statics of springs in series: the flywheel held (prescribed speed 0), a friction
    // torque T on the front main bearing (which acts wholly on throw 1): once the swing has
    // died out, throw c is twisted by T times the compliances between it and the flywheel,
    // T (sum_{i >= c} 1 / k_i).
    let mut e = coupled(at_rest(i4()));
    e.base.prescribed_speed = true;
    e.base.theta_initial = std::f64::consts::FRAC_PI_2;
    e.torsion.damping_ratio = 0.5;
    let k = springs(&e);
    let tol = Tolerances { rtol: 1e-9, atol_q: 1e-14, atol_v: 1e-9, max_steps: 1_000_000 };
    let mut t = InlineTrain::new(e, tol).unwrap();
    let torque = 100.0;
    let mut loads = [0.0; N_INPUTS];
    loads[7 * MAX_CYLINDERS + 2] = torque;
    let path = InlinePath::held(loads);
    for _ in 0..300 {
        t.step(1e-4, &path).unwrap();
    }
    let o = t.outputs(&path.at(0.0), &InlineLin::default()).unwrap();
    for c in 0..4 {
        let hand: f64 = torque * k[c..].iter().map(|k| 1.0 / k).sum::<f64>();
        eprintln!("throw {}: twist {:e} rad, statics {hand:e} ({:+.1e})", c + 1, o.throw_twist[c], o.throw_twist[c] / hand - 1.0);
        // measured: -8.7e-9 (throw 1) to -1.2e-8 (throw 4): bound 3.6e-8
        assert!((o.throw_twist[c] / hand - 1.0).abs() < 3.6e-8, "throw {}: {} vs {hand}", c + 1, o.throw_twist[c]);
    }
    assert_eq!(o.twist, o.throw_twist[0]);
}

/// The engine `e` (coupled) on undamped linear main films (2e8 N/m), driven by a held gas
/// force of 5 kN on cylinder 1 and a friction torque of -3 N m on every main bearing, over
/// `steps` steps of `h` from 1800 rpm: the energy drift `|T + U - sum work - (T0 + U0)| / T0`,
/// the outputs of every step, and the integral by the trapezoidal rule over the steps'
/// ends of `dissipation(v)` (a power of the state's rates).
fn driven(e: Inline, h: f64, steps: usize, dissipation: impl Fn(&VecI) -> f64) -> (f64, Vec<InlineOutputs>, f64) {
    let tol = Tolerances { rtol: 1e-8, atol_q: 1e-12, atol_v: 1e-8, max_steps: 1_000_000 };
    let mut t = InlineTrain::new(e, tol).unwrap();
    t.lin.mb = [Some(Linear2::spring(2e8, 0.0)); MAX_BEARINGS];
    let mut loads = [0.0; N_INPUTS];
    loads[0] = 5e3;
    for j in 0..MAX_BEARINGS {
        loads[7 * MAX_CYLINDERS + 3 * j + 2] = -3.0;
    }
    let path = InlinePath::held(loads);
    let mut out = vec![t.outputs(&path.at(0.0), &t.lin).unwrap()];
    let mut dissipated = 0.0;
    let mut p0 = dissipation(&t.v);
    for _ in 0..steps {
        t.step(h, &path).unwrap();
        out.push(t.outputs(&path.at(0.0), &t.lin).unwrap());
        let p1 = dissipation(&t.v);
        dissipated += 0.5 * h * (p0 + p1);
        p0 = p1;
    }
    let (o0, o1) = (&out[0], &out[steps]);
    let drift = (o1.kinetic_energy + o1.potential_energy - o1.work.iter().sum::<f64>() - o0.kinetic_energy - o0.potential_energy).abs() / o0.kinetic_energy;
    (drift, out, dissipated)
}

#[test]
fn every_cylinder_count_with_the_coupled_twist_keeps_its_energy() {
    // Conservation law: without damping, on undamped films, T + U - sum(work) is constant
    // (U with the chain's strain energy) to the integrator's error, one to six cylinders
    for n in 1..=MAX_CYLINDERS {
        let mut e = coupled(firing_in_order(n));
        e.torsion.damping_ratio = 0.0;
        let (drift, out, _) = driven(e, 1e-4, 50, |_| 0.0);
        let peak = out.iter().map(|o| o.twist.abs()).fold(0.0, f64::max);
        let o = out.last().unwrap();
        eprintln!("{n} cylinders, coupled twist: energy drift {drift:e}, peak twist {peak:e} rad, strain energy {:e} J, work_torsion {:e}", o.torsion_energy, o.work[W_TORSION]);
        // measured: 8.4e-12 (five cylinders) to 6.5e-10 (four), peak twists 4.2e-4 to
        // 3.1e-3 rad: bound 2e-9
        assert!(drift < 2e-9 && peak > 1e-4 && o.work[W_TORSION] == 0.0, "{n} cylinders: {drift:e}, {peak:e}");
    }
}

#[test]
fn the_coupled_twists_damping_dissipates_what_work_torsion_says() {
    // With the stiffness-proportional damping (and a damper ring on its dashpot): the
    // balance closes with work_torsion in it, and -work_torsion is the dissipation
    // sum c_i (phi_i' - phi_{i+1}')^2 (+ c_d (psi' - phi_1')^2) integrated over the
    // twist rates at the steps' ends by the trapezoidal rule (the flywheel's phi' = 0;
    // c_i = beta k_i, beta = 2 zeta / omega_1; c_d Den Hartog's optimum)
    for damper in [false, true] {
        let mut e = coupled(firing_in_order(4));
        e.torsion.damping_ratio = 0.05;
        if damper {
            e.torsion.damper = Some(crate::physics::torsion::Damper { inertia: e6_data::inline::damper::INERTIA, stiffness: None, damping: None });
        }
        let mut bare = e.clone();
        bare.torsion.damper = None;
        let chain = bare.torsion_model().unwrap();
        let beta = 2.0 * 0.05 / chain.omega[0];
        let (j_modal, _) = chain.modal_inertia_at(0, 0);
        let (_, c_d) = crate::physics::torsion::den_hartog_optimum(j_modal, chain.omega[0], e6_data::inline::damper::INERTIA);
        let k = springs(&e);
        let power = |v: &VecI| {
            let mut p = 0.0;
            for c in 0..4 {
                let next = if c < 3 { v[tw(c + 1)] } else { 0.0 };
                p += beta * k[c] * (v[tw(c)] - next).powi(2);
            }
            if damper {
                p += c_d * (v[TW_RING] - v[tw(0)]).powi(2);
            }
            p
        };
        let (drift, out, dissipated) = driven(e, 1e-5, 500, power);
        let o = out.last().unwrap();
        eprintln!("damper {damper}: drift {drift:e}, work_torsion {:e} J, dissipation by hand {dissipated:e} J ({:+.2e})", o.work[W_TORSION], -o.work[W_TORSION] / dissipated - 1.0);
        // measured: drift 7.2e-10 and 7.3e-10; -work_torsion against the hand dissipation
        // (8.51e-3 J, 8.39e-3 J with the ring) -9.9e-7 and -1.5e-6: bounds 2.2e-9 and 4.5e-6
        assert!(drift < 2.2e-9, "{drift:e}");
        assert!((-o.work[W_TORSION] / dissipated - 1.0).abs() < 4.5e-6, "{} vs {dissipated}", o.work[W_TORSION]);
    }
}

#[test]
fn a_stiff_shaft_coupled_moves_the_journals_as_the_rigid_crank() {
    // The limit: with the chain's springs stiffened by a factor s (the shear modulus times
    // s) the twist falls as 1 / s, and with it its effect on the bearings; the rigid crank
    // (the superposed torsion, which never acts back) is the limit. The inline-4 at 1800 rpm
    // on undamped linear main films (2e8 N/m: the film force is the journal's displacement
    // times the stiffness), a held gas force of 5 kN on cylinder 1, over 10 ms
    let run = |e: Inline| {
        let tol = Tolerances { rtol: 1e-8, atol_q: 1e-12, atol_v: 1e-8, max_steps: 1_000_000 };
        let mut t = InlineTrain::new(e, tol).unwrap();
        t.lin.mb = [Some(Linear2::spring(2e8, 0.0)); MAX_BEARINGS];
        let mut loads = [0.0; N_INPUTS];
        loads[0] = 5e3;
        let path = InlinePath::held(loads);
        let mut journals = Vec::new();
        for _ in 0..100 {
            t.step(1e-4, &path).unwrap();
            journals.push(t.outputs(&path.at(0.0), &t.lin).unwrap().mb);
        }
        journals
    };
    let mut rigid = i4();
    rigid.base.ideal_piston_guide = true;
    let reference = run(rigid.clone());
    let peak = reference.iter().flatten().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut last = f64::INFINITY;
    let mut gaps = Vec::new();
    for s in [1.0, 10.0, 100.0, 1000.0] {
        let mut e = coupled(rigid.clone());
        e.torsion.shear_modulus *= s;
        let journals = run(e);
        let gap = journals.iter().zip(&reference).flat_map(|(a, b)| a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| (x - y).abs())).fold(0.0f64, f64::max) / peak;
        eprintln!("springs x {s}: the journals' largest departure from the rigid crank's {gap:e} of their peak {peak:e} m");
        assert!(gap < last, "x {s}: {gap:e} vs {last:e}");
        last = gap;
        gaps.push(gap);
    }
    // measured: 1.33e-2, 3.81e-3, 7.09e-5, 1.64e-5 of the journals' peak displacement (2.2e-5 m)
    // for s = 1, 10, 100, 1000: 814 times less over the three decades (about 1 / s, not
    // evenly: the first mode's beat with the held force); bounds 3x: the stiffest within
    // 4.9e-5, the fall at least 270-fold, and the soft shaft's departure visible (> 4.4e-3)
    assert!(gaps[3] < 4.9e-5 && gaps[0] / gaps[3] > 270.0 && gaps[0] > 4.4e-3, "{gaps:?}");
}

#[test]
fn the_coupled_twist_with_bending_tilt_and_floating_big_ends_keeps_its_energy() {
    // Conservation law with every kind of coordinate at once: the coupled twist (no
    // damping), the crankshaft's bending with the flywheel's tilt, floating big ends on
    // undamped linear films (2e8 N/m, main and big end): T + U - sum(work) constant to the
    // integrator's error, each bent segment at its twisted centre
    for n in [2, 4, 6] {
        let mut e = coupled(firing_in_order(n));
        e.torsion.damping_ratio = 0.0;
        e.base.ideal_big_end = false;
        e.bending = Some(crate::physics::crank_beam::BendingData::e6());
        let tol = Tolerances { rtol: 1e-8, atol_q: 1e-12, atol_v: 1e-8, max_steps: 1_000_000 };
        let mut t = InlineTrain::new(e, tol).unwrap();
        t.lin.mb = [Some(Linear2::spring(2e8, 0.0)); MAX_BEARINGS];
        t.lin.be = [Some(Linear2::spring(2e8, 0.0)); MAX_CYLINDERS];
        let (drift, o1) = super::big_end_tests::held_gas_force_energy_drift(&mut t);
        eprintln!("{n} cylinders, coupled twist, bending, tilt, floating big ends: energy drift {drift:e}, strain energies: twist {:e} J, bending {:e} J", o1.torsion_energy, o1.bending_energy);
        // measured: 6.4e-11 (two cylinders), 1.7e-11 (four), 3.9e-11 (six): bound 1.9e-10
        assert!(drift < 1.9e-10 && o1.torsion_energy > 0.0 && o1.bending_energy > 0.0, "{n} cylinders: {drift:e}");
    }
}
