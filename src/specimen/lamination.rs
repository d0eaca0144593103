//! Bonding and lamination: every contact within a small gap is bonded; contacts whose branch
//! segment crosses a lamination plane get a bonded smooth joint, the rest the matrix model
//! (flat joint by default, parallel bond selectable), optionally alternating between two matrix
//! materials from one lamina to the next (the thin sections' mudstone and siltstone).

use crate::dem::models::{
    FlatJoint, FlatJointParams, JointPlanes, LinearParams, ParallelBond, ParallelBondParams,
    SmoothJoint, SmoothJointParams,
};
use crate::dem::{Law, Materials, NewContactRule, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The ChaCha stream of a specimen's seed that places its lamination (the genesis uses 0).
const OFFSET_STREAM: u64 = 0x1a;

/// The bonded model of the rock between laminae.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum MatrixModel {
    FlatJoint(FlatJointParams),
    ParallelBond(ParallelBondParams),
}

impl MatrixModel {
    /// The same model with its tensile strength and cohesion times `s`.
    pub fn with_strengths_scaled(self, s: f64) -> MatrixModel {
        match self {
            MatrixModel::FlatJoint(mut f) => {
                f.tensile *= s;
                f.cohesion *= s;
                MatrixModel::FlatJoint(f)
            }
            MatrixModel::ParallelBond(mut p) => {
                p.tensile *= s;
                p.cohesion *= s;
                MatrixModel::ParallelBond(p)
            }
        }
    }

    /// The linear law given to contacts that form later between unbonded discs.
    pub fn linear(&self) -> LinearParams {
        match self {
            MatrixModel::FlatJoint(f) => LinearParams {
                emod: f.emod,
                kratio: f.kratio,
                friction: f.friction,
            },
            MatrixModel::ParallelBond(p) => p.linear,
        }
    }

    fn install(&self, m: &mut Materials, ri: f64, rj: f64, t: f64, u0: f64, th0: f64) -> Law {
        match self {
            MatrixModel::FlatJoint(f) => {
                Law::FlatJoint(FlatJoint::install(m, f, ri, rj, t, u0, th0))
            }
            MatrixModel::ParallelBond(p) => {
                Law::ParallelBond(ParallelBond::install(m, p, ri, rj, t, u0, th0))
            }
        }
    }
}

/// A family of lamination planes relative to the loading axis (the y axis of every test).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lamination {
    /// Spacing between planes (m).
    pub spacing: f64,
    /// Angle between the planes and the loading axis (rad): 0 = loading parallel to the
    /// lamination, pi/2 = perpendicular.
    pub angle_to_load: f64,
    /// Position of one plane along the plane normal, measured from the origin (m).
    pub offset: f64,
    /// Each specimen's planes at their own position: `offset` is replaced by a uniform draw
    /// in [0, spacing) from the specimen's seed ([`Lamination::for_specimen`]), as a lab
    /// lump's laminae lie anywhere relative to the loading points.
    #[serde(default)]
    pub random_offset: bool,
    pub joint: SmoothJointParams,
}

impl Lamination {
    /// The lamination of one specimen: the planes at `angle_deg` to the loading axis and, with
    /// `random_offset`, at the position drawn from the specimen's `seed` (its own stream of the
    /// seed, so the packing's draws are untouched).
    pub fn for_specimen(mut self, angle_deg: f64, seed: u64) -> Lamination {
        self.angle_to_load = angle_deg.to_radians();
        if self.random_offset {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(OFFSET_STREAM);
            self.offset = self.spacing * rng.random::<f64>();
        }
        self
    }

    pub fn planes(&self) -> JointPlanes {
        JointPlanes::at_angle(
            std::f64::consts::FRAC_PI_2 - self.angle_to_load,
            self.spacing,
            self.offset,
        )
    }
}

/// Everything that decides which law each contact gets.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BondSpec {
    pub matrix: MatrixModel,
    /// Matrix of every other lamina (odd layer index), if the laminae alternate.
    pub alternate: Option<MatrixModel>,
    pub lamination: Option<Lamination>,
    /// Pairs closer than `gap_ratio * mean radius` (gap) are bonded.
    pub gap_ratio: f64,
    /// The strength fabric of `matrix` and of `alternate`: the across-laminae strength ratio
    /// of [`fabric_factor`] (1 = isotropic). Without a lamination the matrix is isotropic.
    pub fabric: [f64; 2],
}

/// The factor on a matrix bond's tensile strength and cohesion under a strength fabric:
/// `1 - (1 - ratio) cos^2 theta`, where theta is the angle between the bond's normal (the
/// branch vector) and the laminae's normal, taken to the nearest whole degree. So `ratio`
/// across the laminae (theta = 0: the bonds a parting along a lamina opens), 1 along them,
/// and at most 91 strength classes per matrix material. Exactly 1 when `ratio` is 1.
///
/// A transversely isotropic strength in every bond, where the smooth joints put the weakness
/// in a few planes, so its share of a specimen's strength should not depend on how many discs
/// lie between the planes (measured from 0.495 to 0.35 mm discs: docs/NOTEBOOK.md, "The
/// strength fabric (session 42)").
pub fn fabric_factor(ratio: f64, branch: [f64; 2], plane_normal: [f64; 2]) -> f64 {
    let len = branch[0].hypot(branch[1]);
    let c = ((branch[0] * plane_normal[0] + branch[1] * plane_normal[1]) / len).abs();
    let theta = c.min(1.0).acos().to_degrees().round().to_radians();
    let c2 = theta.cos().powi(2);
    1.0 - (1.0 - ratio) * c2
}

/// Contact tags: which material a contact belongs to.
pub mod tag {
    pub const MATRIX: u16 = 0;
    pub const MATRIX_ALT: u16 = 1;
    pub const JOINT: u16 = 2;
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BondReport {
    pub matrix_bonds: usize,
    pub alternate_bonds: usize,
    pub joint_bonds: usize,
}

/// Bonds a packed world in place (walls are removed first). Unbonded neighbours get the rule's
/// law: linear, or an unbonded smooth joint across a plane.
pub fn bond(w: &mut World, spec: &BondSpec) -> BondReport {
    w.walls.clear();
    w.wall_contacts.clear();
    w.contacts.clear();
    let planes = spec.lamination.map(|l| l.planes());
    w.rule = NewContactRule {
        linear: spec.matrix.linear(),
        joints: spec.lamination.map(|l| (l.planes(), l.joint)),
    };
    w.rebuild();
    let p = &w.particles;
    let rmean = p.radius.iter().sum::<f64>() / p.len().max(1) as f64;
    let gap = spec.gap_ratio * rmean;
    let t = w.thickness;
    let mut report = BondReport::default();
    let mut updates = Vec::new();
    for (k, c) in w.contacts.iter().enumerate() {
        let (i, j) = (c.i as usize, c.j as usize);
        let (_, _, overlap, theta_rel) = w.pair_geometry(i, j);
        if overlap <= -gap {
            continue;
        }
        let m = &mut w.materials;
        let (pi, pj) = ([p.x[i], p.y[i]], [p.x[j], p.y[j]]);
        let (ri, rj) = (p.radius[i], p.radius[j]);
        let crossing = planes.filter(|pl| pl.crosses(pi, pj));
        let (law, tag) = if let (Some(pl), Some(l)) = (crossing, spec.lamination.as_ref()) {
            report.joint_bonds += 1;
            let branch = [pj[0] - pi[0], pj[1] - pi[1]];
            let sj = SmoothJoint::new(m, &l.joint, ri, rj, t, branch, [pl.nx, pl.ny], 0.0, true);
            (Law::SmoothJoint(sj), tag::JOINT)
        } else {
            let odd = planes.is_some_and(|pl| pl.layer(pi[0], pi[1]).rem_euclid(2) == 1);
            let (material, ratio, tag) = match (odd, spec.alternate) {
                (true, Some(alt)) => {
                    report.alternate_bonds += 1;
                    (alt, spec.fabric[1], tag::MATRIX_ALT)
                }
                _ => {
                    report.matrix_bonds += 1;
                    (spec.matrix, spec.fabric[0], tag::MATRIX)
                }
            };
            let material = match planes {
                Some(pl) if ratio != 1.0 => {
                    let branch = [pj[0] - pi[0], pj[1] - pi[1]];
                    material.with_strengths_scaled(fabric_factor(ratio, branch, [pl.nx, pl.ny]))
                }
                _ => material,
            };
            (material.install(m, ri, rj, t, overlap, theta_rel), tag)
        };
        updates.push((k, law, tag));
    }
    for (k, law, tag) in updates {
        w.contacts[k].law = law;
        w.contacts[k].tag = tag;
    }
    w.invalidate();
    report
}

/// Paper defaults (Tables 5 and 6), in SI, for reference and tests.
pub fn paper_flat_joint() -> FlatJointParams {
    FlatJointParams {
        emod: 0.6e9,
        kratio: 0.1,
        radius_mult: 1.0,
        elements: 2,
        tensile: 0.36e6,
        cohesion: 0.4e6,
        friction_angle: 25f64.to_radians(),
        friction: 0.7,
    }
}

pub fn paper_smooth_joint() -> SmoothJointParams {
    SmoothJointParams {
        kn: 20e9,
        ks: 6.86e9,
        radius_mult: 1.0,
        tensile: 0.018e6,
        cohesion: 0.10e6,
        friction_angle: 0.0,
        friction: 3.5,
        dilation: 0.0,
    }
}

/// A parallel-bond matrix with the flat joint's moduli and strengths, for comparisons.
pub fn parallel_bond_like(f: &FlatJointParams) -> ParallelBondParams {
    ParallelBondParams {
        emod: f.emod,
        kratio: f.kratio,
        radius_mult: f.radius_mult,
        tensile: f.tensile,
        cohesion: f.cohesion,
        friction_angle: f.friction_angle,
        linear: LinearParams {
            emod: f.emod,
            kratio: f.kratio,
            friction: f.friction,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn family(random_offset: bool) -> Lamination {
        Lamination {
            spacing: 7.5e-3,
            angle_to_load: 0.0,
            offset: 1e-3,
            random_offset,
            joint: paper_smooth_joint(),
        }
    }

    #[test]
    fn a_fixed_family_keeps_its_offset_and_takes_the_angle() {
        let l = family(false).for_specimen(90.0, 5);
        assert_eq!(l.offset, 1e-3);
        assert!((l.angle_to_load - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    /// The drawn positions are the seed's alone and uniform over one spacing: the
    /// Kolmogorov-Smirnov distance of 400 seeds' draws from the uniform law is below its 1%
    /// critical value, 1.63 / sqrt(400) = 0.0815.
    #[test]
    fn random_offsets_are_the_seeds_own_and_uniform_over_one_spacing() {
        let l = family(true);
        assert_eq!(
            l.for_specimen(0.0, 9).offset,
            l.for_specimen(90.0, 9).offset
        );
        let mut u: Vec<f64> = (0..400u64)
            .map(|seed| l.for_specimen(0.0, seed).offset / l.spacing)
            .collect();
        assert!(u.iter().all(|x| (0.0..1.0).contains(x)));
        u.sort_by(f64::total_cmp);
        let n = u.len() as f64;
        let ks = u
            .iter()
            .enumerate()
            .map(|(k, &x)| (x - k as f64 / n).max((k + 1) as f64 / n - x))
            .fold(0.0, f64::max);
        assert!(ks < 1.63 / n.sqrt(), "KS distance {ks}");
    }
}
