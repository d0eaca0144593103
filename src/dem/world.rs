//! The world and its explicit stepper: detect -> forces -> integrate.
//!
//! Integration is PFC's central-difference (leapfrog) scheme: contact forces at time `t` are
//! computed from positions `x(t)` and displacement increments `v(t - dt/2)*dt`; then
//! `v(t + dt/2) = v(t - dt/2) + (F + F_d)/m*dt` and `x(t + dt) = x(t) + v(t + dt/2)*dt`, and the
//! same for rotation. `F_d = -alpha*|F|*sign(v)` is local non-viscous damping per degree of
//! freedom (Potyondy & Cundall 2004, eq. 8), applied with the velocity known at time `t`.
//!
//! Determinism: in serial mode forces are scattered to particles in contact order; in parallel
//! mode each contact writes its own slot and every particle gathers its slots in contact order
//! (a CSR adjacency). Both perform the same floating-point additions in the same order, so the
//! results are bit-identical at any thread count.

use super::contact::{Contact, Law, NewContactRule};
use super::error::SimError;
use super::grid::CellGrid;
use super::models::{BreakList, BreakMode, ContactForce, Kinematics, Materials, ModelKind};
use super::particles::{fix, Particles};
use super::wall::{wall_contact_force, Wall, WallContact, WallShape};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Integration and detection parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimParams {
    /// Local damping coefficient alpha (dimensionless). Default 0.7.
    pub damping: f64,
    /// Fraction of the critical timestep `2/omega_max` used. Default 0.7: with local damping
    /// 0.7 the damping stops working near 0.85 (measured on a bonded lattice), so 0.7 keeps
    /// a margin.
    pub dt_safety: f64,
    /// Verlet skin as a fraction of the smallest radius. Default 0.3.
    pub skin_ratio: f64,
    /// Use this timestep (s) instead of the automatic one.
    pub fixed_dt: Option<f64>,
    /// Density scaling factor applied to inertia only (1 = none). Larger values allow a larger
    /// timestep; only valid for quasi-static runs, and reported by the runs that use it.
    pub density_scale: f64,
    /// Compute contacts and integrate with rayon inside each step.
    pub parallel: bool,
    /// A particle moving more than this fraction of its radius in one step is an instability.
    pub max_step_fraction: f64,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            damping: 0.7,
            dt_safety: 0.7,
            skin_ratio: 0.3,
            fixed_dt: None,
            density_scale: 1.0,
            parallel: false,
            max_step_fraction: 0.25,
        }
    }
}

/// One bond (or flat-joint element) failure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BreakEvent {
    pub step: u64,
    /// Contact point at failure (m).
    pub x: f64,
    pub y: f64,
    pub mode: BreakMode,
    pub model: ModelKind,
    pub i: u32,
    pub j: u32,
    /// Flat-joint element index (0 for other models).
    pub element: u8,
    /// The contact's user tag.
    pub tag: u16,
}

impl BreakEvent {
    /// True for a break on a lamination plane (smooth joint), false for the matrix.
    pub fn is_joint(&self) -> bool {
        self.model.is_joint()
    }
}

/// Everything a simulation needs. State (particles, contacts, walls) is public; the stepper's
/// scratch memory is private.
#[derive(Clone, Debug)]
pub struct World {
    pub particles: Particles,
    pub contacts: Vec<Contact>,
    /// The constants of the contacts' laws, indexed by each law's `material`.
    pub materials: Materials,
    pub walls: Vec<Wall>,
    pub wall_contacts: Vec<WallContact>,
    pub params: SimParams,
    pub rule: NewContactRule,
    /// Out-of-plane thickness of every disc (m).
    pub thickness: f64,
    pub time: f64,
    pub step: u64,
    pub breaks: Vec<BreakEvent>,
    /// Contacts that were bonded or carrying load in the last step.
    pub active_contacts: usize,
    /// Number of neighbour-list rebuilds so far.
    pub rebuilds: u64,
    /// Sum over contacts of |F_x| + |F_y| in the last step (N).
    pub contact_force_sum: f64,
    /// Step with the baseline instruction set even on a CPU with a wider one ([`World::step`]).
    /// The results are the same to the bit either way (tests/engine/determinism.rs).
    pub portable: bool,
    dt: f64,
    dt_auto: f64,
    dirty: bool,
    x_ref: Vec<f64>,
    y_ref: Vec<f64>,
    wall_ref: Vec<[f64; 2]>,
    grid: CellGrid,
    pairs: Vec<(u32, u32)>,
    slots: Vec<ContactForce>,
    csr_start: Vec<u32>,
    csr_items: Vec<u32>,
    /// Warm start of the highest-frequency mode for the timestep estimate.
    mode: Vec<[f64; 3]>,
    /// Largest radius change since the last rebuild (m).
    radius_drift: f64,
}

/// Contacts per parallel work unit (also the unit of the force-sum reduction).
const CHUNK: usize = 2048;

/// Contacts whose kinematics are computed together before their laws are evaluated: the
/// square roots and divisions of a batch overlap instead of each waiting for the previous
/// contact's law.
const BATCH: usize = 16;

/// Read-only views of the particle arrays, all of one length, so that one range check per
/// contact covers every access.
struct View<'a> {
    n: usize,
    x: &'a [f64],
    y: &'a [f64],
    vx: &'a [f64],
    vy: &'a [f64],
    omega: &'a [f64],
    theta: &'a [f64],
    radius: &'a [f64],
}

impl<'a> View<'a> {
    fn new(p: &'a Particles) -> Self {
        let n = p.len();
        View {
            n,
            x: &p.x[..n],
            y: &p.y[..n],
            vx: &p.vx[..n],
            vy: &p.vy[..n],
            omega: &p.omega[..n],
            theta: &p.theta[..n],
            radius: &p.radius[..n],
        }
    }

    /// Contact kinematics of pair (i, j) over a step of `dt`, one contact at a time: the
    /// reference [`View::kinematics_batch`] is tested against.
    #[cfg(test)]
    fn kinematics(&self, i: usize, j: usize, dt: f64) -> Kinematics {
        assert!(i < self.n && j < self.n);
        let dx = self.x[j] - self.x[i];
        let dy = self.y[j] - self.y[i];
        let d = (dx * dx + dy * dy).sqrt();
        let (nx, ny) = if d > 0.0 {
            let inv = 1.0 / d;
            (dx * inv, dy * inv)
        } else {
            (1.0, 0.0)
        };
        let overlap = self.radius[i] + self.radius[j] - d;
        let di = self.radius[i] - 0.5 * overlap;
        let dj = self.radius[j] - 0.5 * overlap;
        let (tx, ty) = (-ny, nx);
        let rot = self.omega[j] * dj + self.omega[i] * di;
        let dux = (self.vx[j] - self.vx[i] - rot * tx) * dt;
        let duy = (self.vy[j] - self.vy[i] - rot * ty) * dt;
        Kinematics {
            nx,
            ny,
            overlap,
            di,
            dj,
            dux,
            duy,
            dus: dux * tx + duy * ty,
            theta_rel: self.theta[j] - self.theta[i],
        }
    }

    /// Kinematics of each contact of `batch` (at most `BATCH` of them) into `out`: the
    /// particle differences gathered lane by lane, then the arithmetic over all lanes at once
    /// (a loop the compiler vectorizes; lanes past a short batch are computed and not read),
    /// each lane's operations in the order of the one-contact `kinematics` (tests).
    #[inline(always)]
    fn kinematics_batch(&self, batch: &[Contact], dt: f64, out: &mut KinBatch) {
        let Gathered {
            dx,
            dy,
            dvx,
            dvy,
            ri,
            rj,
            wi,
            wj,
        } = &mut out.gathered;
        for l in 0..batch.len().min(BATCH) {
            let (i, j) = (batch[l].i as usize, batch[l].j as usize);
            assert!(i < self.n && j < self.n);
            dx[l] = self.x[j] - self.x[i];
            dy[l] = self.y[j] - self.y[i];
            dvx[l] = self.vx[j] - self.vx[i];
            dvy[l] = self.vy[j] - self.vy[i];
            out.theta_rel[l] = self.theta[j] - self.theta[i];
            (ri[l], rj[l]) = (self.radius[i], self.radius[j]);
            (wi[l], wj[l]) = (self.omega[i], self.omega[j]);
        }
        for l in 0..BATCH {
            let d = (dx[l] * dx[l] + dy[l] * dy[l]).sqrt();
            let (nx, ny) = if d > 0.0 {
                let inv = 1.0 / d;
                (dx[l] * inv, dy[l] * inv)
            } else {
                (1.0, 0.0)
            };
            let overlap = ri[l] + rj[l] - d;
            let di = ri[l] - 0.5 * overlap;
            let dj = rj[l] - 0.5 * overlap;
            let (tx, ty) = (-ny, nx);
            let rot = wj[l] * dj + wi[l] * di;
            let dux = (dvx[l] - rot * tx) * dt;
            let duy = (dvy[l] - rot * ty) * dt;
            out.nx[l] = nx;
            out.ny[l] = ny;
            out.overlap[l] = overlap;
            out.di[l] = di;
            out.dj[l] = dj;
            out.dux[l] = dux;
            out.duy[l] = duy;
            out.dus[l] = dux * tx + duy * ty;
        }
    }
}

/// The particle differences and values a batch's kinematics are computed from, one array per
/// field. Kept from batch to batch: the lanes a short batch does not fill hold the previous
/// batch's values (or zeros), finite either way, and are not read.
#[derive(Clone, Copy, Default)]
struct Gathered {
    dx: [f64; BATCH],
    dy: [f64; BATCH],
    dvx: [f64; BATCH],
    dvy: [f64; BATCH],
    ri: [f64; BATCH],
    rj: [f64; BATCH],
    wi: [f64; BATCH],
    wj: [f64; BATCH],
}

/// The kinematics of a batch of contacts, one array per field (lane `l` is the batch's `l`-th
/// contact), so that computing them vectorizes.
#[derive(Clone, Copy, Default)]
struct KinBatch {
    gathered: Gathered,
    nx: [f64; BATCH],
    ny: [f64; BATCH],
    overlap: [f64; BATCH],
    di: [f64; BATCH],
    dj: [f64; BATCH],
    dux: [f64; BATCH],
    duy: [f64; BATCH],
    dus: [f64; BATCH],
    theta_rel: [f64; BATCH],
}

impl KinBatch {
    /// Lane `l`.
    #[inline(always)]
    fn get(&self, l: usize) -> Kinematics {
        Kinematics {
            nx: self.nx[l],
            ny: self.ny[l],
            overlap: self.overlap[l],
            di: self.di[l],
            dj: self.dj[l],
            dux: self.dux[l],
            duy: self.duy[l],
            dus: self.dus[l],
            theta_rel: self.theta_rel[l],
        }
    }
}

#[inline(always)]
fn record(
    out: &mut Vec<BreakEvent>,
    brk: &BreakList,
    c: &Contact,
    p: &View<'_>,
    k: &Kinematics,
    step: u64,
) {
    let i = c.i as usize;
    for (mode, element) in brk.iter() {
        out.push(BreakEvent {
            step,
            x: p.x[i] + k.di * k.nx,
            y: p.y[i] + k.di * k.ny,
            mode,
            model: c.law.kind(),
            i: c.i,
            j: c.j,
            element,
            tag: c.tag,
        });
    }
}

/// Mutable views of one range of particles for the integrator.
struct IntegrateChunk<'a> {
    start: usize,
    x: &'a mut [f64],
    y: &'a mut [f64],
    theta: &'a mut [f64],
    vx: &'a mut [f64],
    vy: &'a mut [f64],
    omega: &'a mut [f64],
}

/// Read-only per-particle inputs of the integrator.
struct IntegrateInputs<'a> {
    fx: &'a [f64],
    fy: &'a [f64],
    mz: &'a [f64],
    mass: &'a [f64],
    inertia: &'a [f64],
    radius: &'a [f64],
    fixity: &'a [u8],
    x_ref: &'a [f64],
    y_ref: &'a [f64],
    dt: f64,
    alpha: f64,
    inv_scale: f64,
    max_frac2: f64,
    half_skin2: f64,
}

/// `sign(v)` as a select (0 for 0 and NaN), so that loops over it vectorize.
#[inline(always)]
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// One damped velocity update `v + (f - alpha*|f|*sign(v)) * scale * dt`, or `v` where the
/// degree of freedom is fixed: the same arithmetic for every element, so the loop vectorizes.
#[inline(always)]
fn damped(v: f64, f: f64, alpha: f64, scale: f64, dt: f64, free: bool) -> f64 {
    let nv = v + (f - alpha * f.abs() * sign(v)) * scale * dt;
    if free {
        nv
    } else {
        v
    }
}

/// Integrates one chunk. Returns (first unstable particle, whether any moved past half the skin).
/// Velocities first, then the stability check, then positions: each pass a branch-free loop
/// over the chunk's arrays. A chunk with an unstable particle moves none of its particles (the
/// step fails and the world is not stepped on).
#[inline(always)]
fn integrate_chunk(c: IntegrateChunk<'_>, inp: &IntegrateInputs<'_>) -> (Option<usize>, bool) {
    let dt = inp.dt;
    let n = c.x.len();
    let r = c.start..c.start + n;
    let (fx, fy, mz) = (&inp.fx[r.clone()], &inp.fy[r.clone()], &inp.mz[r.clone()]);
    let (mass, inertia) = (&inp.mass[r.clone()], &inp.inertia[r.clone()]);
    let (radius, fixity) = (&inp.radius[r.clone()], &inp.fixity[r.clone()]);
    let (x_ref, y_ref) = (&inp.x_ref[r.clone()], &inp.y_ref[r]);
    let (vx, vy, omega) = (&mut c.vx[..n], &mut c.vy[..n], &mut c.omega[..n]);
    let (alpha, inv_scale) = (inp.alpha, inp.inv_scale);
    for k in 0..n {
        let inv_m = inv_scale / mass[k];
        let fix = fixity[k];
        vx[k] = damped(vx[k], fx[k], alpha, inv_m, dt, fix & fix::X == 0);
        vy[k] = damped(vy[k], fy[k], alpha, inv_m, dt, fix & fix::Y == 0);
        // (m - alpha*|m|*sign(w)) * inv_scale / inertia * dt, in that order.
        let w = omega[k];
        let nw = w + (mz[k] - alpha * mz[k].abs() * sign(w)) * inv_scale / inertia[k] * dt;
        omega[k] = if fix & fix::ROT == 0 { nw } else { w };
    }
    // Written so that NaN fails the test.
    let unstable = |k: usize| {
        let step2 = (vx[k] * vx[k] + vy[k] * vy[k]) * dt * dt;
        !(step2 <= inp.max_frac2 * radius[k] * radius[k]) | !omega[k].is_finite()
    };
    // One pass without an early exit, then, only if needed, the search for the first.
    if (0..n).fold(false, |bad, k| bad | unstable(k)) {
        return ((0..n).find(|&k| unstable(k)).map(|k| c.start + k), false);
    }
    let (x, y, theta) = (&mut c.x[..n], &mut c.y[..n], &mut c.theta[..n]);
    let mut far = false;
    for k in 0..n {
        x[k] += vx[k] * dt;
        y[k] += vy[k] * dt;
        theta[k] += omega[k] * dt;
        let ddx = x[k] - x_ref[k];
        let ddy = y[k] - y_ref[k];
        far |= ddx * ddx + ddy * ddy > inp.half_skin2;
    }
    (None, far)
}

fn wall_anchor(w: &Wall) -> [f64; 2] {
    match w.shape {
        WallShape::Plane { point, .. } => point,
        WallShape::Tip { centre, .. } => centre,
    }
}

impl World {
    pub fn new(thickness: f64, params: SimParams, rule: NewContactRule) -> Self {
        World {
            particles: Particles::default(),
            contacts: Vec::new(),
            materials: Materials::default(),
            walls: Vec::new(),
            wall_contacts: Vec::new(),
            params,
            rule,
            thickness,
            time: 0.0,
            step: 0,
            breaks: Vec::new(),
            active_contacts: 0,
            rebuilds: 0,
            contact_force_sum: 0.0,
            portable: false,
            dt: 0.0,
            dt_auto: 0.0,
            dirty: true,
            x_ref: Vec::new(),
            y_ref: Vec::new(),
            wall_ref: Vec::new(),
            grid: CellGrid::default(),
            pairs: Vec::new(),
            slots: Vec::new(),
            csr_start: Vec::new(),
            csr_items: Vec::new(),
            mode: Vec::new(),
            radius_drift: 0.0,
        }
    }

    /// Adds a disc at rest; returns its id.
    pub fn add_particle(&mut self, x: f64, y: f64, radius: f64, density: f64) -> u32 {
        self.dirty = true;
        self.particles.push(x, y, radius, density, self.thickness)
    }

    pub fn add_wall(&mut self, wall: Wall) -> usize {
        self.dirty = true;
        self.walls.push(wall);
        self.walls.len() - 1
    }

    /// Adds a contact with an explicit law (for bonds), built against this world's `materials`.
    /// `i < j`; the law must have been built for that order.
    pub fn add_contact(&mut self, i: u32, j: u32, law: Law, tag: u16) {
        debug_assert!(i < j, "contacts are stored with i < j");
        self.dirty = true;
        self.contacts.push(Contact { i, j, tag, law });
    }

    /// Scales every radius by `factor` (masses and inertias follow at constant density) without
    /// a full rebuild: contacts keep their history and the neighbour list stays valid until the
    /// accumulated growth uses a quarter of the skin.
    pub fn scale_radii(&mut self, factor: f64) {
        let p = &mut self.particles;
        let mut grow = 0.0f64;
        for q in 0..p.len() {
            let r = p.radius[q] * factor;
            grow = grow.max(r - p.radius[q]);
            p.set_radius(q, r);
        }
        self.radius_drift += grow.abs();
        if self.radius_drift > 0.25 * self.skin() {
            self.dirty = true;
        }
    }

    /// Forces the neighbour lists, the timestep and the contact order to be rebuilt before the
    /// next step (call after moving or resizing particles by hand).
    pub fn invalidate(&mut self) {
        self.dirty = true;
    }

    /// The timestep that the next step will use (s). Rebuilds if needed.
    pub fn dt(&mut self) -> f64 {
        if self.dirty {
            self.rebuild();
        }
        self.dt
    }

    /// The automatic stable timestep estimate (s), whether or not it is used.
    pub fn dt_auto(&mut self) -> f64 {
        if self.dirty {
            self.rebuild();
        }
        self.dt_auto
    }

    /// Geometry of a pair: (centre distance, unit normal i->j, overlap, relative rotation).
    pub fn pair_geometry(&self, i: usize, j: usize) -> (f64, [f64; 2], f64, f64) {
        let p = &self.particles;
        let dx = p.x[j] - p.x[i];
        let dy = p.y[j] - p.y[i];
        let d = (dx * dx + dy * dy).sqrt();
        let n = if d > 0.0 {
            [dx / d, dy / d]
        } else {
            [1.0, 0.0]
        };
        (d, n, p.radius[i] + p.radius[j] - d, p.theta[j] - p.theta[i])
    }

    /// Advances the world by one timestep.
    ///
    /// On an x86-64 CPU with AVX2 a serial step is compiled for it (unless `portable` is set):
    /// the same operations in the same order, each rounded as IEEE 754 prescribes whatever the
    /// encoding (no fused multiply-adds: Rust never contracts), so the bits are those of the
    /// baseline build, and a real test runs about 10% faster (8-17% in the notebook's A/B runs,
    /// "Benchmark"). A parallel step runs its contacts in rayon's workers, compiled for the
    /// baseline.
    pub fn step(&mut self) -> Result<(), SimError> {
        #[cfg(target_arch = "x86_64")]
        if self.wide() {
            // SAFETY: this CPU has AVX2 (`wide` checked it).
            return unsafe { self.step_avx2() };
        }
        self.step_inline()
    }

    /// Whether [`World::step`] takes the AVX2 build of the step.
    fn wide(&self) -> bool {
        #[cfg(target_arch = "x86_64")]
        if !self.portable && !self.params.parallel {
            return std::arch::is_x86_feature_detected!("avx2");
        }
        false
    }

    /// The instruction set [`World::step`] runs with on this CPU: "avx2" or "baseline".
    pub fn instruction_set(&self) -> &'static str {
        if self.wide() {
            "avx2"
        } else {
            "baseline"
        }
    }

    /// [`World::step_inline`] compiled for AVX2 (the contact loop and the integrator are
    /// inlined into it; the rebuild, rare, is not).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn step_avx2(&mut self) -> Result<(), SimError> {
        self.step_inline()
    }

    #[inline(always)]
    fn step_inline(&mut self) -> Result<(), SimError> {
        if self.dirty {
            self.rebuild();
        }
        self.compute_forces();
        self.integrate()
    }

    /// Runs `n` steps, stopping at the first error.
    pub fn run(&mut self, n: u64) -> Result<(), SimError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Contact and wall forces for the current state (also called by `step`). Bond breaks are
    /// recorded here.
    #[inline(always)]
    pub fn compute_forces(&mut self) {
        if self.dirty {
            self.rebuild();
        }
        let dt = self.dt;
        let step = self.step;
        let p = &mut self.particles;
        p.fx.iter_mut().for_each(|v| *v = 0.0);
        p.fy.iter_mut().for_each(|v| *v = 0.0);
        p.mz.iter_mut().for_each(|v| *v = 0.0);
        let mut active = 0usize;
        let mut fsum = 0.0;
        if !self.params.parallel {
            let Particles {
                x,
                y,
                vx,
                vy,
                theta,
                omega,
                radius,
                fx,
                fy,
                mz,
                ..
            } = p;
            let n = x.len();
            let view = View {
                n,
                x: &x[..n],
                y: &y[..n],
                vx: &vx[..n],
                vy: &vy[..n],
                omega: &omega[..n],
                theta: &theta[..n],
                radius: &radius[..n],
            };
            let (fx, fy, mz) = (&mut fx[..n], &mut fy[..n], &mut mz[..n]);
            let breaks = &mut self.breaks;
            let materials = &self.materials;
            let mut kin = KinBatch::default();
            for chunk in self.contacts.chunks_mut(CHUNK) {
                // Summed per chunk exactly as the parallel path does, for identical bits.
                let mut chunk_sum = 0.0;
                for batch in chunk.chunks_mut(BATCH) {
                    view.kinematics_batch(batch, dt, &mut kin);
                    for (l, c) in batch.iter_mut().enumerate() {
                        let k = &kin.get(l);
                        let (i, j) = (c.i as usize, c.j as usize);
                        let mut brk = BreakList::default();
                        let (f, act) = c.law.force(k, materials, &mut brk);
                        active += act as usize;
                        chunk_sum += f.fx.abs() + f.fy.abs();
                        fx[j] += f.fx;
                        fy[j] += f.fy;
                        fx[i] -= f.fx;
                        fy[i] -= f.fy;
                        mz[i] += f.mi;
                        mz[j] += f.mj;
                        if !brk.is_empty() {
                            record(breaks, &brk, c, &view, k, step);
                        }
                    }
                }
                fsum += chunk_sum;
            }
        } else {
            self.slots
                .resize(self.contacts.len(), ContactForce::default());
            let view = View::new(p);
            let materials = &self.materials;
            let results: Vec<(usize, f64, Vec<BreakEvent>)> = self
                .contacts
                .par_chunks_mut(CHUNK)
                .zip(self.slots.par_chunks_mut(CHUNK))
                .map(|(cs, slots)| {
                    let mut local = Vec::new();
                    let mut act = 0usize;
                    let mut fs = 0.0;
                    let mut kin = KinBatch::default();
                    for (batch, slots) in cs.chunks_mut(BATCH).zip(slots.chunks_mut(BATCH)) {
                        view.kinematics_batch(batch, dt, &mut kin);
                        for (l, (c, slot)) in batch.iter_mut().zip(slots).enumerate() {
                            let k = &kin.get(l);
                            let mut brk = BreakList::default();
                            let (f, a) = c.law.force(k, materials, &mut brk);
                            act += a as usize;
                            fs += f.fx.abs() + f.fy.abs();
                            *slot = f;
                            if !brk.is_empty() {
                                record(&mut local, &brk, c, &view, k, step);
                            }
                        }
                    }
                    (act, fs, local)
                })
                .collect();
            for (a, fs, local) in results {
                active += a;
                fsum += fs;
                self.breaks.extend(local);
            }
            let slots = &self.slots;
            let start = &self.csr_start;
            let items = &self.csr_items;
            p.fx.par_iter_mut()
                .zip(p.fy.par_iter_mut())
                .zip(p.mz.par_iter_mut())
                .enumerate()
                .for_each(|(q, ((fx, fy), mz))| {
                    let (mut ax, mut ay, mut am) = (0.0, 0.0, 0.0);
                    for &it in &items[start[q] as usize..start[q + 1] as usize] {
                        let f = &slots[(it >> 1) as usize];
                        if it & 1 == 1 {
                            ax += f.fx;
                            ay += f.fy;
                            am += f.mj;
                        } else {
                            ax -= f.fx;
                            ay -= f.fy;
                            am += f.mi;
                        }
                    }
                    *fx = ax;
                    *fy = ay;
                    *mz = am;
                });
        }
        self.active_contacts = active;
        self.contact_force_sum = fsum;
        // Walls: few contacts, serial and in a fixed order.
        for w in self.walls.iter_mut() {
            w.force = [0.0; 2];
        }
        let t = self.thickness;
        for wc in self.wall_contacts.iter_mut() {
            let q = wc.particle as usize;
            let wall = &self.walls[wc.wall as usize];
            let (dist, n) = wall.distance([p.x[q], p.y[q]]);
            let (fx, fy, m) = wall_contact_force(
                wc,
                wall,
                p.radius[q],
                t,
                dist,
                n,
                [p.vx[q], p.vy[q]],
                p.omega[q],
                dt,
            );
            p.fx[q] += fx;
            p.fy[q] += fy;
            p.mz[q] += m;
            let w = &mut self.walls[wc.wall as usize];
            w.force[0] -= fx;
            w.force[1] -= fy;
        }
    }

    #[inline(always)]
    fn integrate(&mut self) -> Result<(), SimError> {
        let dt = self.dt;
        let skin = self.skin();
        let n = self.particles.len();
        let p = &mut self.particles;
        let inp = IntegrateInputs {
            fx: &p.fx,
            fy: &p.fy,
            mz: &p.mz,
            mass: &p.mass,
            inertia: &p.inertia,
            radius: &p.radius,
            fixity: &p.fixity,
            x_ref: &self.x_ref,
            y_ref: &self.y_ref,
            dt,
            alpha: self.params.damping,
            inv_scale: 1.0 / self.params.density_scale,
            max_frac2: self.params.max_step_fraction * self.params.max_step_fraction,
            half_skin2: 0.25 * skin * skin,
        };
        let chunk = if self.params.parallel { 4096 } else { n.max(1) };
        let mut chunks = Vec::with_capacity(n / chunk + 1);
        {
            let mut xs = p.x.chunks_mut(chunk);
            let mut ys = p.y.chunks_mut(chunk);
            let mut ts = p.theta.chunks_mut(chunk);
            let mut vxs = p.vx.chunks_mut(chunk);
            let mut vys = p.vy.chunks_mut(chunk);
            let mut ws = p.omega.chunks_mut(chunk);
            let mut start = 0;
            while let (Some(x), Some(y), Some(theta), Some(vx), Some(vy), Some(omega)) = (
                xs.next(),
                ys.next(),
                ts.next(),
                vxs.next(),
                vys.next(),
                ws.next(),
            ) {
                let len = x.len();
                chunks.push(IntegrateChunk {
                    start,
                    x,
                    y,
                    theta,
                    vx,
                    vy,
                    omega,
                });
                start += len;
            }
        }
        let results: Vec<(Option<usize>, bool)> = if self.params.parallel {
            chunks
                .into_par_iter()
                .map(|c| integrate_chunk(c, &inp))
                .collect()
        } else {
            // A plain loop, not an iterator's `collect`: a generic adaptor is compiled apart
            // from its caller, so the chunk would not take the AVX2 build of the step.
            let mut out = Vec::with_capacity(chunks.len());
            for c in chunks {
                out.push(integrate_chunk(c, &inp));
            }
            out
        };
        let bad = results.iter().filter_map(|r| r.0).min();
        let far = results.iter().any(|r| r.1);
        if let Some(i) = bad {
            return Err(self.instability(i));
        }
        for w in self.walls.iter_mut() {
            w.advance(dt);
        }
        let wall_far = self.walls.iter().zip(&self.wall_ref).any(|(w, r)| {
            let a = wall_anchor(w);
            (a[0] - r[0]).powi(2) + (a[1] - r[1]).powi(2) > 0.25 * skin * skin
        });
        if far || wall_far {
            self.dirty = true;
        }
        self.step += 1;
        self.time += dt;
        Ok(())
    }

    fn instability(&self, i: usize) -> SimError {
        let p = &self.particles;
        let speed = (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]).sqrt();
        let what = if !speed.is_finite() || !p.omega[i].is_finite() {
            "reached a non-finite velocity".to_string()
        } else {
            format!(
                "would move {:.3e} m in one step, more than {:.0}% of its radius {:.3e} m",
                speed * self.dt,
                100.0 * self.params.max_step_fraction,
                p.radius[i]
            )
        };
        let cause = if self.dt > self.dt_auto * 1.000001 {
            format!(
                "the timestep {:.3e} s exceeds the stable estimate {:.3e} s ({:.2}x); use the automatic timestep",
                self.dt,
                self.dt_auto,
                self.dt / self.dt_auto
            )
        } else {
            format!(
                "the timestep {:.3e} s is within the stable estimate, so a stiffness or density \
                 input is inconsistent, discs overlap too much at creation, or a wall is driven \
                 too fast",
                self.dt
            )
        };
        SimError::Unstable {
            step: self.step,
            particle: i,
            x: p.x[i],
            y: p.y[i],
            what,
            cause,
        }
    }

    /// The skin distance (m).
    pub fn skin(&self) -> f64 {
        let rmin = self.particles.min_radius();
        if rmin.is_finite() {
            self.params.skin_ratio * rmin
        } else {
            0.0
        }
    }

    /// Rebuilds the neighbour lists, keeping every contact's history, and the timestep.
    pub fn rebuild(&mut self) {
        self.rebuilds += 1;
        let skin = self.skin();
        let p = &self.particles;
        self.grid
            .pairs(&p.x, &p.y, &p.radius, skin, &mut self.pairs);
        self.contacts.sort_by_key(|c| (c.i, c.j));
        let old = std::mem::take(&mut self.contacts);
        let mut merged = Vec::with_capacity(old.len().max(self.pairs.len()));
        let (mut a, mut b) = (0, 0);
        let t = self.thickness;
        let (rule, materials) = (&self.rule, &mut self.materials);
        let mut create = |i: u32, j: u32| -> Contact {
            let (iu, ju) = (i as usize, j as usize);
            Contact {
                i,
                j,
                tag: 0,
                law: rule.create(
                    materials,
                    [p.x[iu], p.y[iu]],
                    [p.x[ju], p.y[ju]],
                    p.radius[iu],
                    p.radius[ju],
                    t,
                ),
            }
        };
        while a < old.len() || b < self.pairs.len() {
            let ka = old.get(a).map(|c| (c.i, c.j));
            let kb = self.pairs.get(b).copied();
            match (ka, kb) {
                (Some(x), Some(y)) if x == y => {
                    merged.push(old[a]);
                    a += 1;
                    b += 1;
                }
                (Some(x), Some(y)) if x < y => {
                    if old[a].law.is_bonded() {
                        merged.push(old[a]);
                    }
                    a += 1;
                }
                (Some(_), None) => {
                    if old[a].law.is_bonded() {
                        merged.push(old[a]);
                    }
                    a += 1;
                }
                (_, Some(y)) => {
                    merged.push(create(y.0, y.1));
                    b += 1;
                }
                (None, None) => break,
            }
        }
        self.contacts = merged;

        // Wall contacts: every disc within the skin of a wall, history kept by (wall, disc).
        let mut wcs = Vec::new();
        for (w, wall) in self.walls.iter().enumerate() {
            for q in 0..p.len() {
                let (d, _) = wall.distance([p.x[q], p.y[q]]);
                if d < p.radius[q] + skin {
                    wcs.push(WallContact {
                        wall: w as u32,
                        particle: q as u32,
                        fs: 0.0,
                    });
                }
            }
        }
        let old_w = std::mem::take(&mut self.wall_contacts);
        let mut k = 0;
        for wc in wcs.iter_mut() {
            while k < old_w.len() && (old_w[k].wall, old_w[k].particle) < (wc.wall, wc.particle) {
                k += 1;
            }
            if k < old_w.len() && (old_w[k].wall, old_w[k].particle) == (wc.wall, wc.particle) {
                wc.fs = old_w[k].fs;
            }
        }
        self.wall_contacts = wcs;

        self.x_ref.clone_from(&p.x);
        self.y_ref.clone_from(&p.y);
        self.wall_ref = self.walls.iter().map(wall_anchor).collect();
        if self.params.parallel {
            self.build_csr();
        }
        self.radius_drift = 0.0;
        self.dt_auto = self.stable_dt();
        self.dt = self.params.fixed_dt.unwrap_or(self.dt_auto);
        self.dirty = false;
    }

    fn build_csr(&mut self) {
        let n = self.particles.len();
        self.csr_start.clear();
        self.csr_start.resize(n + 1, 0);
        for c in &self.contacts {
            self.csr_start[c.i as usize + 1] += 1;
            self.csr_start[c.j as usize + 1] += 1;
        }
        for q in 0..n {
            self.csr_start[q + 1] += self.csr_start[q];
        }
        self.csr_items.clear();
        self.csr_items.resize(2 * self.contacts.len(), 0);
        let mut fill = self.csr_start.clone();
        for (k, c) in self.contacts.iter().enumerate() {
            let k = k as u32;
            self.csr_items[fill[c.i as usize] as usize] = k << 1;
            fill[c.i as usize] += 1;
            self.csr_items[fill[c.j as usize] as usize] = (k << 1) | 1;
            fill[c.j as usize] += 1;
        }
    }

    /// The stable timestep `safety * 2/omega_max`, where `omega_max` is the highest natural
    /// frequency of the linearised system: masses (with density scaling) and the tangent
    /// stiffness of every contact, bonds included (normal, shear and bending terms with their
    /// lever arms, walls as fixed supports). It is found by power iteration on `M^-1 K`,
    /// warm-started from the previous rebuild's mode, so the step is the central-difference
    /// limit itself rather than a rule of thumb: `safety` < 1 is stable and twice a step with
    /// `safety` > 0.5 is not (without damping, which stabilises). Contacts listed but not yet
    /// touching are counted, so those that form before the next rebuild are covered. A free
    /// particle is bounded as if it had two linear contacts with a disc of its own size.
    pub fn stable_dt(&mut self) -> f64 {
        let n = self.particles.len();
        if n == 0 {
            return 0.0;
        }
        let iterations = if self.mode.len() == n { 12 } else { 100 };
        let omega2 = self
            .max_frequency_sq(iterations)
            .max(self.free_particle_frequency_sq());
        if omega2 > 0.0 && omega2.is_finite() {
            self.params.dt_safety * 2.0 / omega2.sqrt()
        } else {
            0.0
        }
    }

    fn free_particle_frequency_sq(&self) -> f64 {
        let p = &self.particles;
        let mut touched = vec![false; p.len()];
        for c in &self.contacts {
            touched[c.i as usize] = true;
            touched[c.j as usize] = true;
        }
        let lin = &self.rule.linear;
        let kn = lin.emod * self.thickness;
        let k = 2.0 * (kn + kn / lin.kratio);
        (0..p.len())
            .filter(|&q| !touched[q])
            .map(|q| 2.0 * k / (p.mass[q] * self.params.density_scale))
            .fold(0.0, f64::max)
    }

    /// Rayleigh-quotient estimate of the largest eigenvalue of `M^-1 K` (rad^2/s^2).
    pub fn max_frequency_sq(&mut self, iterations: usize) -> f64 {
        let n = self.particles.len();
        let mut u = std::mem::take(&mut self.mode);
        let fresh = u.len() != n;
        if fresh {
            // Deterministic start with energy in every degree of freedom.
            let mut s = 0x9e37_79b9_7f4a_7c15u64;
            u = (0..n)
                .map(|_| {
                    let mut v = [0.0; 3];
                    for c in v.iter_mut() {
                        s ^= s << 13;
                        s ^= s >> 7;
                        s ^= s << 17;
                        *c = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                    }
                    v
                })
                .collect();
        }
        let p = &self.particles;
        let scale = self.params.density_scale;
        let masses: Vec<[f64; 3]> = (0..n)
            .map(|q| {
                let f = p.fixity[q];
                let m = p.mass[q] * scale;
                let i = p.inertia[q] * scale;
                // Fixed degrees of freedom are removed by an infinite mass.
                [
                    if f & fix::X != 0 { f64::INFINITY } else { m },
                    if f & fix::Y != 0 { f64::INFINITY } else { m },
                    if f & fix::ROT != 0 { f64::INFINITY } else { i },
                ]
            })
            .collect();
        for q in 0..n {
            for d in 0..3 {
                if masses[q][d].is_infinite() {
                    u[q][d] = 0.0;
                }
            }
            if fresh {
                // Rotations scaled to lengths so the start vector is balanced.
                u[q][2] /= p.radius[q];
            }
        }
        let mut ku = vec![[0.0; 3]; n];
        let mut lambda = 0.0;
        for _ in 0..iterations {
            self.stiffness_times(&u, &mut ku);
            let (mut num, mut den) = (0.0, 0.0);
            for q in 0..n {
                for d in 0..3 {
                    if masses[q][d].is_finite() {
                        num += u[q][d] * ku[q][d];
                        den += u[q][d] * masses[q][d] * u[q][d];
                    }
                }
            }
            if den <= 0.0 || num <= 0.0 {
                lambda = 0.0;
                break;
            }
            lambda = num / den;
            // u <- M^-1 K u, normalised in the mass norm.
            let mut norm = 0.0;
            for q in 0..n {
                for d in 0..3 {
                    u[q][d] = if masses[q][d].is_finite() {
                        ku[q][d] / masses[q][d]
                    } else {
                        0.0
                    };
                    norm += u[q][d] * masses[q][d] * u[q][d];
                }
            }
            let norm = norm.sqrt();
            if norm == 0.0 || !norm.is_finite() {
                break;
            }
            for v in u.iter_mut() {
                for c in v.iter_mut() {
                    *c /= norm;
                }
            }
        }
        self.mode = u;
        lambda
    }

    /// `K u` for the tangent stiffness of all contacts and wall contacts: the contact laws'
    /// stiffnesses assembled with the same kinematics and lever arms as the force pass.
    fn stiffness_times(&self, u: &[[f64; 3]], out: &mut [[f64; 3]]) {
        let p = &self.particles;
        out.iter_mut().for_each(|v| *v = [0.0; 3]);
        let spring = |s: &super::models::Stiffness, n: [f64; 2], d: [f64; 2]| -> [f64; 2] {
            let m = s.frame.unwrap_or(n);
            let t = [-m[1], m[0]];
            let dn = d[0] * m[0] + d[1] * m[1];
            let dt = d[0] * t[0] + d[1] * t[1];
            [
                s.normal * dn * m[0] + s.shear * dt * t[0],
                s.normal * dn * m[1] + s.shear * dt * t[1],
            ]
        };
        for c in &self.contacts {
            let s = c.law.stiffness(&self.materials);
            let (i, j) = (c.i as usize, c.j as usize);
            let (_, n, overlap, _) = self.pair_geometry(i, j);
            let (di, dj) = (p.radius[i] - 0.5 * overlap, p.radius[j] - 0.5 * overlap);
            let t = [-n[1], n[0]];
            let rot = u[j][2] * dj + u[i][2] * di;
            let d = [
                u[j][0] - u[i][0] - rot * t[0],
                u[j][1] - u[i][1] - rot * t[1],
            ];
            // Restoring force on j is -K d; K u collects +K d.
            let f = spring(&s, n, d);
            let ncf = n[0] * f[1] - n[1] * f[0];
            let couple = s.bending * (u[j][2] - u[i][2]);
            out[j][0] += f[0];
            out[j][1] += f[1];
            out[i][0] -= f[0];
            out[i][1] -= f[1];
            out[i][2] += -di * ncf - couple;
            out[j][2] += -dj * ncf + couple;
        }
        for wc in &self.wall_contacts {
            let w = &self.walls[wc.wall as usize];
            let q = wc.particle as usize;
            let (dist, n) = w.distance([p.x[q], p.y[q]]);
            let kn = 2.0 * w.emod * self.thickness;
            let s = super::models::Stiffness {
                normal: kn,
                shear: kn / w.kratio,
                bending: 0.0,
                frame: None,
            };
            let arm = p.radius[q] - 0.5 * (p.radius[q] - dist).max(0.0);
            let t = [-n[1], n[0]];
            let d = [
                u[q][0] - arm * u[q][2] * t[0],
                u[q][1] - arm * u[q][2] * t[1],
            ];
            let f = spring(&s, n, d);
            out[q][0] += f[0];
            out[q][1] += f[1];
            out[q][2] += -arm * (t[0] * f[0] + t[1] * f[1]);
        }
    }

    /// Equilibrium measure (PFC's mean force ratio): the mean unbalanced force on particles
    /// free to move, divided by the mean force carried by active contacts in the last step.
    pub fn unbalanced_force_ratio(&self) -> f64 {
        let p = &self.particles;
        let (mut sum, mut count) = (0.0, 0usize);
        for q in 0..p.len() {
            if p.fixity[q] & (fix::X | fix::Y) != (fix::X | fix::Y) {
                sum += p.fx[q].abs() + p.fy[q].abs();
                count += 1;
            }
        }
        if count == 0 || self.active_contacts == 0 || self.contact_force_sum == 0.0 {
            return 0.0;
        }
        (sum / count as f64) / (self.contact_force_sum / self.active_contacts as f64)
    }

    /// Number of contacts that still hold a bond.
    pub fn bonded_contacts(&self) -> usize {
        self.contacts.iter().filter(|c| c.law.is_bonded()).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::models::{Linear, LinearParams};

    /// The batched kinematics are the one-contact formula to the bit, over full and partial
    /// batches, touching, apart and coincident centres.
    #[test]
    fn batched_kinematics_are_the_one_contact_kinematics_bit_for_bit() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut p = Particles::default();
        for k in 0..200 {
            let (x, y) = if k % 50 == 7 {
                // Coincident with the previous disc: d = 0.
                (p.x[k - 1], p.y[k - 1])
            } else {
                (0.02 * next(), 0.02 * next())
            };
            p.push(x, y, 1e-3 * (1.0 + next()), 2650.0, 0.02);
            p.vx[k] = next();
            p.vy[k] = next();
            p.omega[k] = 100.0 * next();
            p.theta[k] = next();
        }
        let mut materials = Materials::default();
        let law = LinearParams {
            emod: 1e9,
            kratio: 1.5,
            friction: 0.5,
        };
        let contacts: Vec<Contact> = (0..997u32)
            .map(|k| {
                let (i, j) = (k * 7 % 200, (k * 13 + 1) % 200);
                let (i, j) = if k % 50 == 7 { (6, 7) } else { (i, j) };
                Contact {
                    i,
                    j,
                    tag: 0,
                    law: Law::Linear(Linear::new(&mut materials, &law, 1e-3, 1e-3, 0.02)),
                }
            })
            .collect();
        let view = View::new(&p);
        let dt = 3.7e-7;
        let mut kin = KinBatch::default();
        let bits = |k: &Kinematics| {
            [
                k.nx,
                k.ny,
                k.overlap,
                k.di,
                k.dj,
                k.dux,
                k.duy,
                k.dus,
                k.theta_rel,
            ]
            .map(f64::to_bits)
        };
        let mut coincident = 0;
        for batch in contacts.chunks(BATCH) {
            view.kinematics_batch(batch, dt, &mut kin);
            for (l, c) in batch.iter().enumerate() {
                let k = &kin.get(l);
                let one = view.kinematics(c.i as usize, c.j as usize, dt);
                assert_eq!(bits(k), bits(&one), "contact ({}, {})", c.i, c.j);
                coincident += (p.x[c.i as usize] == p.x[c.j as usize]) as usize;
            }
        }
        assert!(
            coincident > 0,
            "no contact with coincident centres was checked"
        );
    }
}
