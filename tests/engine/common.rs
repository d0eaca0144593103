//! Scenes shared by the engine tests.

use shale_dem::dem::models::ParallelBond;
use shale_dem::dem::models::{LinearParams, ParallelBondParams};
use shale_dem::dem::{fix, Law, NewContactRule, SimParams, World};

pub const T: f64 = 0.02;
pub const RHO: f64 = 2650.0;

pub fn linear(emod: f64) -> LinearParams {
    LinearParams {
        emod,
        kratio: 1.5,
        friction: 0.5,
    }
}

pub fn pb(emod: f64, kratio: f64) -> ParallelBondParams {
    ParallelBondParams {
        emod,
        kratio,
        radius_mult: 1.0,
        tensile: 5e6,
        cohesion: 10e6,
        friction_angle: 30f64.to_radians(),
        linear: linear(emod),
    }
}

/// Two discs of radius `r` touching along x, both fully fixed (their motion is prescribed).
pub fn two_discs(r: f64, params: SimParams) -> World {
    let mut w = World::new(T, params, NewContactRule::linear_only(linear(1e9)));
    w.add_particle(0.0, 0.0, r, RHO);
    w.add_particle(2.0 * r, 0.0, r, RHO);
    w.particles.fixity[0] = fix::ALL;
    w.particles.fixity[1] = fix::ALL;
    w
}

/// A hexagonal lattice of equal discs (radius `r`, touching) in `cols` vertical columns of
/// `rows` discs; odd columns are shifted up by `r`. Bonds every touching pair with `bond`.
pub fn hex_lattice(
    cols: usize,
    rows: usize,
    r: f64,
    params: SimParams,
    bond: &ParallelBondParams,
) -> World {
    let a = 2.0 * r;
    let mut w = World::new(T, params, NewContactRule::linear_only(bond.linear));
    for c in 0..cols {
        for k in 0..rows {
            let x = c as f64 * a * 3f64.sqrt() / 2.0;
            let y = k as f64 * a + if c % 2 == 1 { r } else { 0.0 };
            w.add_particle(x, y, r, RHO);
        }
    }
    bond_touching(&mut w, bond, 1e-9 * r);
    w
}

/// Bonds every pair closer than touching plus `gap`.
pub fn bond_touching(w: &mut World, bond: &ParallelBondParams, gap: f64) {
    let n = w.particles.len();
    for i in 0..n {
        for j in i + 1..n {
            let (_, _, overlap, th) = w.pair_geometry(i, j);
            if overlap > -gap {
                let p = &w.particles;
                let law = Law::ParallelBond(ParallelBond::install(
                    &mut w.materials,
                    bond,
                    p.radius[i],
                    p.radius[j],
                    w.thickness,
                    overlap,
                    th,
                ));
                w.add_contact(i as u32, j as u32, law, 0);
            }
        }
    }
}

/// Small deterministic pseudo-random numbers in [0, 1) for test set-ups.
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}
