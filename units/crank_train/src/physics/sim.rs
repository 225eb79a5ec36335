//! The crank train as a stepped simulation: state, macro step, outputs.
//!
//! Architecture invariant: everything needed to continue bit-identically
//! (coordinates, velocities, integrator step-size history, tolerances,
//! linearisation, load table) lives in [`CrankTrain`], which is plain
//! serialisable data.

use super::integrator::{Eval, MechSystem, StepError, Tolerances, TrBdf2, advance_quadratures};
use super::jet::N;
use super::linalg::Vec7;
use super::model::*;
use serde::{Deserialize, Serialize};

/// Largest distance of the crank pin from the big-end eye centre a floating big end
/// may reach, m: 1 mm, thirty times the E6's assumed clearance and far beyond any
/// big end's (tens of um); beyond it [`CrankTrain::big_end_escaped`] says why.
pub const BIG_END_ESCAPE: f64 = 1e-3;

/// State of the crank train.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CrankTrain {
    pub params: Params,
    /// All `N` coordinates (locked ones hold their prescription).
    pub q: Vec7,
    pub v: Vec7,
    pub integrator: TrBdf2,
    pub tol: Tolerances,
    /// Linearised coupling forces for the next macro step (interface-Jacobian coupling; empty by default).
    pub lin: Linearisation,
    /// Work done on the crank train since instantiation by each force group ([`W_GAS`] ..,
    /// [`WORK_NAMES`]), J: quadratures of the powers [`Assembled::power`] integrated with
    /// the integrator's own stages and weights (see [`MechSystem::step_accepted`]).
    pub work: [f64; N_WORK],
}

/// Everything the unit reports (SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outputs {
    pub theta: f64,
    pub omega: f64,
    pub piston_y: f64,
    pub piston_s: f64,
    pub piston_v: f64,
    pub piston_a: f64,
    pub piston_x: f64,
    pub piston_e_top: f64,
    pub piston_e_bot: f64,
    pub piston_de_top: f64,
    pub piston_de_bot: f64,
    pub piston_tilt: f64,
    /// `[mb1, mb2]` journal centre `[x, y]`, and velocities.
    pub mb: [[f64; 2]; 2],
    pub mb_v: [[f64; 2]; 2],
    /// Big end: the crank-pin centre relative to the eye in the rod frame `[x, y]`, the
    /// rates of those components, and the pin's angular speed relative to the rod
    /// `w3 - phi'` (the big-end bearing's `x, y, vx, vy, omega`; docs/model.md section 4.7).
    pub be: [f64; 2],
    pub be_v: [f64; 2],
    pub be_omega: f64,
    /// Big-end force on the crank pin from inputs and linearisation, rod frame (0 ideal).
    pub be_force: [f64; 2],
    pub flywheel: [f64; 2],
    /// Flywheel spin rate about its axis (`omega + twist'` when flexible), rad/s.
    pub flywheel_omega: f64,
    /// Flywheel twist against the crank throw (0 when rigid), rad.
    pub flywheel_twist: f64,
    /// Crankshaft bending coordinates `[B1, B2]`: elastic crank-pin deflection along
    /// body `y` (throw) and body `x` in the two modes, m (0 unless bending is active).
    pub crank_bending: [f64; 2],
    /// Connecting-rod bending coordinate [`RB`]: elastic mid-span deflection relative to
    /// the chord of the end centres, in the swing plane, m (0 unless active).
    pub conrod_bending: f64,
    pub crank_tilt: [f64; 2],
    pub conrod_angle: f64,
    pub kinetic_energy: f64,
    pub potential_energy: f64,
    pub load_torque: f64,
    /// Cumulative work by force group since instantiation ([`WORK_NAMES`]), J.
    pub work: [f64; N_WORK],
    pub reactions: Reactions,
    /// Loop-closure residual `|P - B| - L_c` (exact kinematics: rounding only; `L_c` the
    /// chord of the deflected rod, `= L` unless the rod bends).
    pub closure_residual: f64,
}

/// The evaluation a step starts with: the accelerations of all coordinates (`M^-1 f`
/// on the free ones, 0 on the locked ones) and the powers of the work groups.
#[derive(Clone, Debug, PartialEq)]
pub struct StartEval {
    pub acc: Vec7,
    pub power: [f64; N_WORK],
}

struct Sys<'a> {
    p: &'a Params,
    idx: [usize; N],
    n: usize,
    q0: Vec7,
    v0: Vec7,
    path: &'a LoadPath,
    lin: &'a Linearisation,
    /// Powers at the last evaluation, at the three stages of the current attempt, and
    /// the work accumulated over the accepted internal steps of this macro step.
    power_last: [f64; N_WORK],
    power_stage: [[f64; N_WORK]; 3],
    work: [f64; N_WORK],
}

impl Sys<'_> {
    fn full(&self, tau: f64, qf: &Vec7, vf: &Vec7) -> (Vec7, Vec7) {
        let mut q = [0.0; N];
        let mut v = self.v0;
        for i in 0..N {
            q[i] = self.q0[i] + self.v0[i] * tau;
        }
        for r in 0..self.n {
            q[self.idx[r]] = qf[r];
            v[self.idx[r]] = vf[r];
        }
        (q, v)
    }
}

impl MechSystem for Sys<'_> {
    fn n(&self) -> usize {
        self.n
    }
    fn eval(&mut self, tau: f64, qf: &Vec7, vf: &Vec7, jacobian: bool, out: &mut Eval) -> Result<(), String> {
        let (q, v) = self.full(tau, qf, vf);
        let kin = kinematics(self.p, &q, &v)?;
        let a = assemble_active(self.p, &kin, &v, &self.path.at(tau), self.lin, jacobian);
        self.power_last = a.power;
        if self.p.prescribed_speed {
            // the speed control's torque is the reaction on the locked theta row
            let (_, res) = solve_accelerations(&self.p.free(), &a)?;
            self.power_last[W_DRIVE] = res[TH] * v[TH];
        }
        for r in 0..self.n {
            let i = self.idx[r];
            out.f[r] = a.q[i] - a.h[i];
            for c in 0..self.n {
                let j = self.idx[c];
                out.m[r][c] = a.m[i][j];
                if jacobian {
                    out.k[r][c] = a.k[i][j];
                    out.c[r][c] = a.c[i][j];
                }
            }
        }
        Ok(())
    }
    fn stage_done(&mut self, stage: usize) {
        self.power_stage[stage] = self.power_last;
    }
    fn step_accepted(&mut self, h: f64) {
        advance_quadratures(&mut self.work, &mut self.power_stage, h);
    }
}

/// Interface Jacobians of the incoming forces with respect to the crank
/// train's own outgoing kinematics, as the master passes them.
///
/// - `mb[j][a][b]`: journal `j` (`mb1`, `mb2`), force axis `a` (`fx`, `fy`),
///   with respect to `b` in `[x, y, vx, vy]` of the same journal.
/// - `skirt[f][b]`: skirt force `f` in `[tt, ta, bt, ba]` with respect to `b`
///   in `[e_top, e_bot, de_top, de_bot]`.
/// - `be[a][b]`: big-end force axis `a` (`be_fx`, `be_fy`, rod frame) with respect to
///   `b` in `[be_x, be_y, be_vx, be_vy]`.
///
/// All zero (the default) means no linearisation.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct InterfacePartials {
    pub mb: [[[f64; 4]; 2]; 2],
    pub skirt: [[f64; 4]; 4],
    pub be: [[f64; 4]; 2],
}

impl InterfacePartials {
    /// The partials as [`Linearisation`] blocks about the reference kinematics
    /// `journal`, `journal_v` (`[mb1, mb2]` x `[x, y]`), `edges = [e_top, e_bot]`,
    /// `edges_v = [de_top, de_bot]`; an interface whose partials are all zero
    /// gets `None` (then the step is bit-identical to the unlinearised one).
    ///
    /// The skirt inputs are four normal forces; the model applies the net
    /// lateral forces `[f_ta - f_tt, f_ba - f_bt]` at `[e_top, e_bot]` (see
    /// [`assemble_with`]), so the 2 x 2 blocks are
    /// `K[0][b] = d f_ta/d e_b - d f_tt/d e_b`, `K[1][b] = d f_ba/d e_b - d f_bt/d e_b`
    /// (and `C` likewise with the edge velocities). The blocks then enter the
    /// coordinates through the edge Jacobians, exactly as the skirt forces do.
    /// The big-end block (`be`, about `big_end`, `big_end_v` in the rod frame) follows
    /// the journals' layout.
    pub fn linearisation(&self, journal: [[f64; 2]; 2], journal_v: [[f64; 2]; 2], edges: [f64; 2], edges_v: [f64; 2], big_end: [f64; 2], big_end_v: [f64; 2]) -> Linearisation {
        let nonzero = |rows: &[[f64; 4]]| rows.iter().flatten().any(|&x| x != 0.0);
        let bearing = |d: &[[f64; 4]; 2], x_ref: [f64; 2], v_ref: [f64; 2]| {
            nonzero(d).then(|| Linear2 { k: [[d[0][0], d[0][1]], [d[1][0], d[1][1]]], c: [[d[0][2], d[0][3]], [d[1][2], d[1][3]]], x_ref, v_ref })
        };
        let mb = [0, 1].map(|j| bearing(&self.mb[j], journal[j], journal_v[j]));
        let be = bearing(&self.be, big_end, big_end_v);
        let s = &self.skirt;
        let (tt, ta, bt, ba) = (&s[0], &s[1], &s[2], &s[3]);
        let skirt = nonzero(s).then(|| Linear2 {
            k: [[ta[0] - tt[0], ta[1] - tt[1]], [ba[0] - bt[0], ba[1] - bt[1]]],
            c: [[ta[2] - tt[2], ta[3] - tt[3]], [ba[2] - bt[2], ba[3] - bt[3]]],
            x_ref: edges,
            v_ref: edges_v,
        });
        Linearisation { mb, skirt, be }
    }
}

impl CrankTrain {
    /// Set the coupling linearisation for the coming macro step from the
    /// interface partials, about the current (step start) kinematics: the
    /// incoming forces become `F_in(t) + dF/dk (k(t) - k(t0))`.
    pub fn set_linearisation(&mut self, partials: &InterfacePartials) -> Result<(), String> {
        let kin = kinematics(&self.params, &self.q, &self.v)?;
        self.set_linearisation_from(&kin, partials);
        Ok(())
    }

    /// [`CrankTrain::set_linearisation`] with the kinematics at the current state
    /// already computed (`kin` must be `kinematics(&self.params, &self.q, &self.v)`).
    pub fn set_linearisation_from(&mut self, kin: &Kinematics, partials: &InterfacePartials) {
        let journal = kin.journal.map(|j| [j[0].v, j[1].v]);
        let journal_v = kin.journal.map(|j| [j[0].d, j[1].d]);
        let big_end = kin.big_end.map(|e| e.v);
        let big_end_v = kin.big_end.map(|e| e.d);
        self.lin = partials.linearisation(journal, journal_v, [kin.e_top.v, kin.e_bot.v], [kin.e_top.d, kin.e_bot.d], big_end, big_end_v);
    }

    /// Initial state: `theta_initial`, `speed_initial`, everything else centred and at rest.
    pub fn new(params: Params, tol: Tolerances) -> Result<CrankTrain, String> {
        params.validate().map_err(|e| format!("parameter `{}` = {}: {}", e.parameter, e.value, e.reason))?;
        let mut q = [0.0; N];
        let mut v = [0.0; N];
        q[TH] = params.theta_initial;
        v[TH] = params.speed_initial;
        if !params.ideal_bearings {
            let pose = params.initial_crank_pose();
            for (k, x) in [X0, Y0, AX, AY].into_iter().zip(pose) {
                q[k] = x;
            }
        }
        kinematics(&params, &q, &v)?;
        Ok(CrankTrain { params, q, v, integrator: TrBdf2::new(0.0), tol, lin: Linearisation::default(), work: [0.0; N_WORK] })
    }

    /// Advance by `big_h` with the inputs following `path`.
    pub fn step(&mut self, big_h: f64, path: &LoadPath) -> Result<(), StepError> {
        self.step_from(big_h, path, None)
    }

    /// [`CrankTrain::step`], with the evaluation at the step start already done: `start`
    /// from [`CrankTrain::outputs_and_start`] at the current state with the inputs
    /// `path.at(0.0)`, and the linearisation [`CrankTrain::lin`] set about the current
    /// state (its forces are then exactly 0 at the start, as without it). The step is
    /// the same as without `start`, one evaluation and one factorisation fewer.
    pub fn step_from(&mut self, big_h: f64, path: &LoadPath, start: Option<&StartEval>) -> Result<(), StepError> {
        let free = self.params.free();
        let mut idx = [0usize; N];
        let mut n = 0;
        for i in 0..N {
            if free[i] {
                idx[n] = i;
                n += 1;
            }
        }
        let mut qf = [0.0; N];
        let mut vf = [0.0; N];
        for r in 0..n {
            qf[r] = self.q[idx[r]];
            vf[r] = self.v[idx[r]];
        }
        let mut sys = Sys {
            p: &self.params,
            idx,
            n,
            q0: self.q,
            v0: self.v,
            path,
            lin: &self.lin,
            power_last: [0.0; N_WORK],
            power_stage: [[0.0; N_WORK]; 3],
            work: self.work,
        };
        let a0 = start.map(|st| {
            // the start evaluation's integrand of the work quadratures (stage 0)
            sys.power_last = st.power;
            let mut a0 = [0.0; N];
            for r in 0..n {
                a0[r] = st.acc[idx[r]];
            }
            a0
        });
        self.integrator.advance_from(&mut sys, &mut qf, &mut vf, a0.as_ref(), big_h, &self.tol)?;
        if n == 0 && big_h > 0.0 {
            // every coordinate prescribed (the integrator has nothing to do): the work of
            // the prescribed motion by 3-point Gauss-Legendre quadrature (exact for
            // polynomials of degree 5) on pieces of at most 1 deg of crank angle
            let pieces = ((big_h * self.v[TH].abs()).to_degrees().ceil() as usize).clamp(1, 100_000);
            let hp = big_h / pieces as f64;
            let (x, wts) = ([-(0.6f64).sqrt(), 0.0, (0.6f64).sqrt()], [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0]);
            let mut ev = Eval::default();
            for i in 0..pieces {
                for (xk, wk) in x.iter().zip(wts) {
                    let tau = hp * (i as f64 + 0.5 * (1.0 + xk));
                    sys.eval(tau, &qf, &vf, false, &mut ev).map_err(StepError::System)?;
                    for k in 0..N_WORK {
                        sys.work[k] += 0.5 * hp * wk * sys.power_last[k];
                    }
                }
            }
        }
        let (q, v) = sys.full(big_h, &qf, &vf);
        // a failed step (returned above) leaves the work untouched, like q and v
        self.work = sys.work;
        self.q = q;
        self.v = v;
        Ok(())
    }

    /// With the floating big end: why the state is no longer a crank pin in a bearing,
    /// when the pin is farther than [`BIG_END_ESCAPE`] from the eye centre (no big-end
    /// bearing connected, or one that cannot hold the load); `None` otherwise.
    pub fn big_end_escaped(&self) -> Option<String> {
        if self.params.ideal_big_end {
            return None;
        }
        let e = self.q[BX].hypot(self.q[BY]);
        (!(e <= BIG_END_ESCAPE)).then(|| {
            format!(
                "the crank pin is {:.3e} m from the big-end eye centre (more than {BIG_END_ESCAPE:e} m, far beyond any big-end clearance): with ideal_big_end = false a big-end bearing must be connected to be_fx, be_fy, be_torque",
                e
            )
        })
    }

    /// All outputs at the current state with the given (current) inputs,
    /// the incoming forces including the linearised correction of [`CrankTrain::lin`]
    /// (the force model the last step integrated).
    pub fn outputs(&self, loads: &Loads) -> Result<Outputs, String> {
        self.outputs_with(loads, &self.lin)
    }

    /// All outputs with an explicit linearisation (`Linearisation::default()`:
    /// the inputs are the forces at the current kinematics, as after the
    /// master has set fresh inputs).
    pub fn outputs_with(&self, loads: &Loads, lin: &Linearisation) -> Result<Outputs, String> {
        let kin = kinematics(&self.params, &self.q, &self.v)?;
        self.outputs_from(&kin, loads, lin)
    }

    /// [`CrankTrain::outputs_with`] with the kinematics at the current state already
    /// computed (`kin` must be `kinematics(&self.params, &self.q, &self.v)`).
    pub fn outputs_from(&self, kin: &Kinematics, loads: &Loads, lin: &Linearisation) -> Result<Outputs, String> {
        Ok(self.outputs_and_start(kin, loads, lin)?.0)
    }

    /// [`CrankTrain::outputs_from`], and the evaluation a step from the current state
    /// with these inputs starts with (see [`CrankTrain::step_from`]).
    pub fn outputs_and_start(&self, kin: &Kinematics, loads: &Loads, lin: &Linearisation) -> Result<(Outputs, StartEval), String> {
        let p = &self.params;
        // the Newton matrices are not needed here, nor the rows of the coordinates locked at rest
        let asm = assemble_active(p, kin, &self.v, loads, lin, false);
        let (acc, res) = solve_accelerations(&p.free(), &asm)?;
        let mut power = asm.power;
        if p.prescribed_speed {
            // as in the system evaluation: the speed control's torque is the reaction on theta
            power[W_DRIVE] = res[TH] * self.v[TH];
        }
        let start = StartEval { acc, power };
        let reactions = reactions(p, kin, &asm, loads, &acc, &res);
        let d = [kin.pin[0].v - kin.big_end_eye[0].v, kin.pin[1].v - kin.big_end_eye[1].v];
        let o = Outputs {
            theta: self.q[TH],
            omega: self.v[TH],
            piston_y: kin.pin[1].v,
            piston_s: p.pin_y_tdc() - kin.pin[1].v,
            piston_v: kin.pin[1].d,
            piston_a: accel_of(&kin.pin[1], &acc),
            piston_x: self.q[XP],
            piston_e_top: kin.e_top.v,
            piston_e_bot: kin.e_bot.v,
            piston_de_top: kin.e_top.d,
            piston_de_bot: kin.e_bot.d,
            piston_tilt: self.q[GP],
            mb: kin.journal.map(|j| [j[0].v, j[1].v]),
            mb_v: kin.journal.map(|j| [j[0].d, j[1].d]),
            be: kin.big_end.map(|e| e.v),
            be_v: kin.big_end.map(|e| e.d),
            be_omega: kin.big_end_omega.w,
            be_force: asm.big_end_force,
            flywheel: [kin.flywheel[0].v, kin.flywheel[1].v],
            flywheel_omega: kin.flywheel_w3.w,
            flywheel_twist: kin.twist.v,
            crank_bending: [kin.bending[0].v, kin.bending[1].v],
            conrod_bending: kin.conrod_bending.v,
            crank_tilt: [self.q[AX], self.q[AY]],
            conrod_angle: kin.conrod_angle.v,
            kinetic_energy: kinetic_energy(&asm, &self.v),
            potential_energy: potential_energy(p, kin),
            load_torque: asm.load_torque,
            work: self.work,
            reactions,
            closure_residual: (d[0].hypot(d[1]) - kin.conrod_chord),
        };
        Ok((o, start))
    }
}
