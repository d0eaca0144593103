//! A complete specimen from the study: packing (cached by content hash), bonding with the
//! lamination at the requested angle, vessel removal and relaxation.

use super::genesis::{pack, settle, GenesisParams, GenesisReport};
use super::lamination::{bond, BondReport, BondSpec};
use crate::config::Study;
use crate::dem::{Particles, SimParams, World};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Bump when genesis changes what it produces, so that old cache entries are not reused (5: the
/// vessel walls count as supports and the faces are snapped flush, session 17).
pub const GENESIS_VERSION: u32 = 5;

/// What was built and how it came out.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SpecimenReport {
    pub genesis: GenesisReport,
    pub bonds: BondReport,
    /// Average stress in the central 80% of the specimen after vessel removal and relaxation
    /// (Pa, compression positive): [s_xx, s_yy, s_xy].
    pub locked_in_stress: [f64; 3],
    pub particles: usize,
    pub packing_hash: String,
    pub from_cache: bool,
    pub seed: u64,
    pub angle_to_load_deg: f64,
    pub laminated: bool,
    pub width: f64,
    pub height: f64,
    /// Position of one lamination plane along the planes' normal from the origin (m), when
    /// laminated: the configured offset, or the specimen's own draw (`random_offset`).
    #[serde(default)]
    pub lamination_offset: Option<f64>,
}

#[derive(Serialize, Deserialize)]
struct CachedPacking {
    version: u32,
    genesis: GenesisParams,
    report: GenesisReport,
    particles: Particles,
}

/// The content hash of a packing: everything that defines it.
pub fn packing_hash(g: &GenesisParams, sim: &SimParams) -> String {
    let key = serde_json::json!({
        "version": GENESIS_VERSION,
        "genesis": g,
        "damping": sim.damping,
        "dt_safety": sim.dt_safety,
        "skin_ratio": sim.skin_ratio,
        "density_scale": sim.density_scale,
    });
    format!("{:x}", Sha256::digest(key.to_string().as_bytes()))[..16].to_string()
}

fn cache_path(dir: &Path, hash: &str) -> PathBuf {
    dir.join(format!("packing-{hash}.json"))
}

/// A world holding only the packed discs (no walls, contacts or history).
fn packed_world(g: &GenesisParams, sim: SimParams, particles: Particles) -> World {
    let mut w = World::new(
        g.thickness,
        sim,
        crate::dem::NewContactRule::linear_only(crate::dem::models::LinearParams {
            emod: g.emod,
            kratio: g.kratio,
            friction: 0.0,
        }),
    );
    w.particles = particles;
    w
}

/// Packs (or loads from `cache_dir`) the vessel for `g`.
pub fn packing(
    g: &GenesisParams,
    sim: SimParams,
    cache_dir: Option<&Path>,
) -> anyhow::Result<(World, GenesisReport, String, bool)> {
    let hash = packing_hash(g, &sim);
    if let Some(dir) = cache_dir {
        let path = cache_path(dir, &hash);
        if let Ok(text) = std::fs::read_to_string(&path) {
            if let Ok(c) = serde_json::from_str::<CachedPacking>(&text) {
                if c.version == GENESIS_VERSION && c.genesis == *g {
                    return Ok((packed_world(g, sim, c.particles), c.report, hash, true));
                }
            }
        }
    }
    let (packed, report) = pack(g, sim)?;
    // Only the discs are kept, fresh or cached: the genesis world's contact histories and
    // timestep warm start are dropped in both cases, so both give the same specimen.
    let w = packed_world(g, sim, packed.particles);
    if let Some(dir) = cache_dir {
        std::fs::create_dir_all(dir)?;
        let c = CachedPacking {
            version: GENESIS_VERSION,
            genesis: *g,
            report,
            particles: w.particles.clone(),
        };
        crate::simulate::write_atomic(
            &cache_path(dir, &hash),
            serde_json::to_string(&c)?.as_bytes(),
        )?;
    }
    Ok((w, report, hash, false))
}

/// Builds a bonded specimen of `size` (m) for the study: lamination planes at `angle_deg` to
/// the loading (y) axis when `laminated` and the study has lamination.
pub fn build(
    study: &Study,
    size: [f64; 2],
    angle_deg: f64,
    laminated: bool,
    seed: u64,
    use_cache: bool,
) -> anyhow::Result<(World, SpecimenReport)> {
    let g = study.genesis(size, seed);
    let cache = if use_cache {
        Some(study.cache_dir.as_path())
    } else {
        None
    };
    let (mut w, genesis, hash, from_cache) = packing(&g, study.sim, cache)?;
    let lamination = if laminated {
        study.lamination.map(|l| l.for_specimen(angle_deg, seed))
    } else {
        None
    };
    let (matrix, alternate) = study.matrices_at(study.rmin);
    let spec = BondSpec {
        matrix,
        alternate,
        lamination,
        gap_ratio: study.bond_gap_ratio,
        fabric: study.fabric,
    };
    let bonds = bond(&mut w, &spec);
    settle(&mut w, 1e-3, 5000)?;
    crate::specimen::genesis::calm(&mut w);
    let (x0, x1) = (0.1 * size[0], 0.9 * size[0]);
    let (y0, y1) = (0.1 * size[1], 0.9 * size[1]);
    let locked_in_stress = w.average_stress(x0, x1, y0, y1);
    let report = SpecimenReport {
        genesis,
        bonds,
        locked_in_stress,
        particles: w.particles.len(),
        packing_hash: hash,
        from_cache,
        seed,
        angle_to_load_deg: angle_deg,
        laminated: lamination.is_some(),
        width: size[0],
        height: size[1],
        lamination_offset: lamination.map(|l| l.offset),
    };
    Ok((w, report))
}
