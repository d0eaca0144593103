//! Named benchmark scenes: a bonded specimen stepped under platen compression.
//!
//! The figure of merit is wall time per contact-step and per particle-step of `World::step`
//! alone (genesis and bonding are timed separately). Scenes are seeded and deterministic.

use crate::dem::{SimParams, Wall, WallShape, World};
use crate::specimen::build::packing;
use crate::specimen::lamination::{paper_flat_joint, parallel_bond_like};
use crate::specimen::{bond, BondSpec, GenesisParams, MatrixModel};
use serde::Serialize;
use std::time::Instant;

/// The warm-up gives up after this many steps.
const MAX_WARMUP_STEPS: u64 = 20_000;

/// One benchmark run, printed as a JSON line.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    pub scene: String,
    pub model: String,
    pub particles: usize,
    /// Mean active (bonded or touching) contacts over the timed steps.
    pub contacts: usize,
    /// Contacts in the neighbour list (active plus near neighbours).
    pub listed_contacts: usize,
    pub steps: u64,
    pub threads: usize,
    /// What the step was compiled for ([`World::instruction_set`]).
    pub instruction_set: String,
    pub wall_s: f64,
    pub ns_per_contact_step: f64,
    pub ns_per_particle_step: f64,
    pub rebuilds: u64,
    pub dt_s: f64,
    pub genesis_s: f64,
    /// Steps before the timed window: until every disc moves with a normal (not subnormal)
    /// velocity, so the loading front has crossed the specimen.
    pub warmup_steps: u64,
    /// Cost of those steps (the transient the front is), per particle-step.
    pub warmup_ns_per_particle_step: f64,
    /// Whether the packing came from the cache (then `genesis_s` is bonding and settling only).
    pub packing_cached: bool,
    pub seed: u64,
}

/// Genesis parameters for a box holding about `particles` discs of the shipped size range in
/// the UCS aspect ratio (54 x 125).
pub fn scene_genesis(particles: usize, seed: u64) -> GenesisParams {
    let (rmin, ratio, porosity) = (0.4e-3, 1.66, 0.18);
    // E[r^2] for r uniform in [rmin, ratio*rmin].
    let r2 = rmin * rmin * (1.0 + ratio + ratio * ratio) / 3.0;
    let area = particles as f64 * std::f64::consts::PI * r2 / (1.0 - porosity);
    let aspect = 125.0 / 54.0;
    let width = (area / aspect).sqrt();
    GenesisParams {
        width,
        height: width * aspect,
        thickness: 0.02,
        rmin,
        radius_ratio: ratio,
        porosity,
        density: 2330.0,
        emod: 0.6e9,
        kratio: 1.5,
        isotropic_stress: 0.05e6,
        bond_gap_ratio: 0.1,
        seed,
    }
}

/// Builds the scene and times `steps` steps on `threads` threads, with the baseline
/// instruction set if `portable` ([`World::portable`]).
pub fn run(
    model_name: &str,
    particles: usize,
    steps: u64,
    threads: usize,
    portable: bool,
    seed: u64,
    cache_dir: Option<&std::path::Path>,
) -> anyhow::Result<BenchResult> {
    let fj = paper_flat_joint();
    // Stiffness ratio 1.5 (Table 6's 0.1 is audited elsewhere); strengths high enough that the
    // timed window stays mostly elastic, as the pre-peak part of a test does.
    let mut fj = fj;
    fj.kratio = 1.5;
    fj.tensile = 5e6;
    fj.cohesion = 10e6;
    let matrix = match model_name {
        "flat_joint" => MatrixModel::FlatJoint(fj),
        "parallel_bond" => MatrixModel::ParallelBond(parallel_bond_like(&fj)),
        other => anyhow::bail!("unknown model '{other}' (flat_joint or parallel_bond)"),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| {
        let t0 = Instant::now();
        let g = scene_genesis(particles, seed);
        let sim = SimParams {
            parallel: threads > 1,
            ..SimParams::default()
        };
        // The packing is cached by content hash (50,000 discs take minutes to pack); a cached
        // one gives the same discs as a fresh one.
        let (mut w, _, _, from_cache) = packing(&g, sim, cache_dir)?;
        bond(
            &mut w,
            &BondSpec {
                matrix,
                alternate: None,
                lamination: None,
                gap_ratio: g.bond_gap_ratio,
                fabric: [1.0, 1.0],
            },
        );
        // Relax after vessel removal, as a test specimen is (specimen::build does the same).
        crate::specimen::genesis::settle(&mut w, 1e-3, 5000)?;
        add_platens(&mut w, fj.emod, 0.05);
        w.portable = portable;
        let genesis_s = t0.elapsed().as_secs_f64();
        // Warm up until the loading front has crossed the specimen, then time. Ahead of the
        // front the explicit scheme carries a precursor that decays by orders of magnitude per
        // contact layer, so a band of discs ahead of it has subnormal velocities and forces,
        // and x86 computes on subnormals in microcode, tens of times slower. The band takes a
        // number of steps proportional to the specimen height to cross (150 at 5,000 discs,
        // 650-1,100 at 50,000), so timing from the start measures a transient that is a
        // larger share of a short window the larger the specimen. It is timed on its own.
        let tw = Instant::now();
        let mut warmup_steps = 0u64;
        let crossed = |w: &World| w.particles.vy.iter().all(|v| v.abs() >= f64::MIN_POSITIVE);
        while warmup_steps < 50 || !crossed(&w) {
            if warmup_steps >= MAX_WARMUP_STEPS {
                anyhow::bail!(
                    "bench: the loading front has not crossed the specimen in {MAX_WARMUP_STEPS} \
                     steps (some disc still has a zero or subnormal velocity)"
                );
            }
            w.run(50)?;
            warmup_steps += 50;
        }
        let warmup_s = tw.elapsed().as_secs_f64();
        let (mut active_sum, r0) = (0usize, w.rebuilds);
        let t1 = Instant::now();
        for _ in 0..steps {
            w.step()?;
            active_sum += w.active_contacts;
        }
        let wall_s = t1.elapsed().as_secs_f64();
        let contacts = active_sum / steps.max(1) as usize;
        let n = w.particles.len();
        Ok(BenchResult {
            scene: format!("ucs-compression-{particles}"),
            model: model_name.to_string(),
            particles: n,
            contacts,
            listed_contacts: w.contacts.len(),
            steps,
            threads,
            instruction_set: w.instruction_set().to_string(),
            wall_s,
            ns_per_contact_step: wall_s * 1e9 / (contacts.max(1) as f64 * steps as f64),
            ns_per_particle_step: wall_s * 1e9 / (n as f64 * steps as f64),
            rebuilds: w.rebuilds - r0,
            dt_s: w.dt(),
            genesis_s,
            warmup_steps,
            warmup_ns_per_particle_step: warmup_s * 1e9 / (n as f64 * warmup_steps as f64),
            packing_cached: from_cache,
            seed,
        })
    })
}

/// Rigid top and bottom platens touching the specimen's lowest and highest discs; the top one
/// moves down at `speed`.
pub fn add_platens(w: &mut World, emod: f64, speed: f64) {
    let (y0, y1) = crate::lab::vertical_extent(w);
    let mut top = Wall::new(
        WallShape::Plane {
            point: [0.0, y1],
            normal: [0.0, -1.0],
        },
        emod,
        1.5,
        0.0,
    );
    top.velocity = [0.0, -speed];
    w.add_wall(Wall::new(
        WallShape::Plane {
            point: [0.0, y0],
            normal: [0.0, 1.0],
        },
        emod,
        1.5,
        0.0,
    ));
    w.add_wall(top);
}
