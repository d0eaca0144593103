//! PFC-style specimen genesis: discs in a walled vessel, radius expansion to a target porosity,
//! a small installed isotropic stress, floater elimination.
//!
//! After Potyondy & Cundall (2004), section 3.1: (1) compact an initial assembly of discs with a
//! uniform size distribution inside a vessel of frictionless walls, (2) install a small isotropic
//! stress, (3) eliminate floaters (discs with fewer than 3 contacts), then bond (done by
//! `lamination::bond`) and remove the vessel.

use crate::dem::models::LinearParams;
use crate::dem::{NewContactRule, SimError, SimParams, Wall, WallShape, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// What the vessel is filled with. Lengths in m, stress in Pa.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenesisParams {
    pub width: f64,
    pub height: f64,
    pub thickness: f64,
    /// Smallest disc radius (m); the largest is `rmin * radius_ratio`.
    pub rmin: f64,
    pub radius_ratio: f64,
    /// Target 2D porosity (void area fraction).
    pub porosity: f64,
    /// Disc density (kg/m^3).
    pub density: f64,
    /// Contact modulus during packing (Pa) and its stiffness ratio (frictionless packing).
    pub emod: f64,
    pub kratio: f64,
    /// Isotropic stress installed before bonding (Pa, compression positive).
    pub isotropic_stress: f64,
    /// Pairs closer than this fraction of the mean radius will be bonded; a disc with fewer
    /// than 3 such neighbours is a floater.
    pub bond_gap_ratio: f64,
    pub seed: u64,
}

/// What genesis achieved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GenesisReport {
    pub particles: usize,
    /// Porosity as PFC measures it: 1 - (sum of disc areas) / vessel area.
    pub porosity: f64,
    /// Porosity of the union of the discs in the vessel (overlaps counted once): higher than
    /// `porosity` by the overlap area.
    pub porosity_union: f64,
    /// Mean neighbours per disc within the bonding gap (the bonds to come).
    pub coordination: f64,
    /// Isotropic stress on the vessel walls at the end (Pa): the installed stress, changed by
    /// floater removal and the final growth back to the target porosity.
    pub wall_stress: f64,
    /// Floaters grown into contact and floaters removed.
    pub floaters_grown: usize,
    pub floaters_removed: usize,
    pub steps: u64,
}

fn wall_stress(w: &World, width: f64, height: f64) -> f64 {
    let t = w.thickness;
    let f = &w.walls;
    let sx = (f[0].force[0].abs() + f[1].force[0].abs()) / (2.0 * height * t);
    let sy = (f[2].force[1].abs() + f[3].force[1].abs()) / (2.0 * width * t);
    0.5 * (sx + sy)
}

/// Cycles until the mean force ratio drops below `ratio` (at most `max_steps`).
pub fn settle(w: &mut World, ratio: f64, max_steps: u64) -> Result<u64, SimError> {
    let mut done = 0;
    while done < max_steps {
        w.run(100)?;
        done += 100;
        if w.unbalanced_force_ratio() < ratio {
            break;
        }
    }
    Ok(done)
}

/// Packs the vessel. The returned world holds the discs inside four frictionless walls (walls
/// 0-1 left/right, 2-3 bottom/top), unbonded, in equilibrium under the installed stress, with
/// particles numbered in a space-filling (Morton) order for memory locality.
pub fn pack(g: &GenesisParams, sim: SimParams) -> Result<(World, GenesisReport), SimError> {
    validate(g)?;
    let mut rng = ChaCha8Rng::seed_from_u64(g.seed);
    let lin = LinearParams {
        emod: g.emod,
        kratio: g.kratio,
        friction: 0.0,
    };
    let mut w = World::new(g.thickness, sim, NewContactRule::linear_only(lin));
    let (wd, ht) = (g.width, g.height);
    let plane = |point: [f64; 2], normal: [f64; 2]| {
        Wall::new(WallShape::Plane { point, normal }, g.emod, g.kratio, 0.0)
    };
    w.add_wall(plane([0.0, 0.0], [1.0, 0.0]));
    w.add_wall(plane([wd, 0.0], [-1.0, 0.0]));
    w.add_wall(plane([0.0, 0.0], [0.0, 1.0]));
    w.add_wall(plane([0.0, ht], [0.0, -1.0]));

    // Radii: uniform in [rmin, rmax] until the solid area (1 - n)*W*H is reached, then scaled
    // by a common factor (within 1/N of 1) so that the nominal porosity is exact.
    let rmax = g.rmin * g.radius_ratio;
    let solid = (1.0 - g.porosity) * wd * ht;
    let mut radii = Vec::new();
    let mut area = 0.0;
    while area < solid {
        let r = g.rmin + (rmax - g.rmin) * rng.random::<f64>();
        area += std::f64::consts::PI * r * r;
        radii.push(r);
    }
    let scale = (solid / area).sqrt();
    // Placed at half size at random without overlap (area fraction ~0.21, so rejection
    // sampling succeeds quickly), then expanded in stages.
    let start = 0.5;
    let cell = 2.0 * rmax * scale * start;
    let (ncx, ncy) = (
        (wd / cell).ceil() as usize + 1,
        (ht / cell).ceil() as usize + 1,
    );
    let mut grid: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); ncx * ncy];
    for &r in &radii {
        let r0 = r * scale * start;
        let mut pos = (0.0, 0.0);
        for attempt in 0..1000 {
            let x = r0 + (wd - 2.0 * r0) * rng.random::<f64>();
            let y = r0 + (ht - 2.0 * r0) * rng.random::<f64>();
            pos = (x, y);
            let (cx, cy) = ((x / cell) as isize, (y / cell) as isize);
            let free = (-1..=1).all(|dy| {
                (-1..=1).all(|dx| {
                    let (xx, yy) = (cx + dx, cy + dy);
                    if xx < 0 || yy < 0 || xx >= ncx as isize || yy >= ncy as isize {
                        return true;
                    }
                    grid[yy as usize * ncx + xx as usize]
                        .iter()
                        .all(|&(px, py, pr)| {
                            (px - x).powi(2) + (py - y).powi(2) >= (pr + r0).powi(2)
                        })
                })
            });
            if free || attempt == 999 {
                break;
            }
        }
        let (cx, cy) = ((pos.0 / cell) as usize, (pos.1 / cell) as usize);
        grid[cy.min(ncy - 1) * ncx + cx.min(ncx - 1)].push((pos.0, pos.1, r0));
        w.add_particle(pos.0, pos.1, r0, g.density);
    }
    // Continuous radius expansion: 40 increments with a short relaxation after each.
    let mut steps = 0;
    let increments = 40;
    let growth = (1.0 / start).powf(1.0 / increments as f64);
    for _ in 0..increments {
        for q in 0..w.particles.len() {
            let r = w.particles.radius[q] * growth;
            w.particles.set_radius(q, r);
        }
        w.invalidate();
        w.run(100)?;
        steps += 100;
    }
    steps += settle(&mut w, 1e-2, 3_000)?;

    // Floaters: discs with fewer than 3 neighbours within the bonding gap would not be held by
    // 3 bonds. Grow them (stress and floaters interact, so the stress is re-installed after),
    // then remove the few that remain.
    let gap = g.bond_gap_ratio * mean_radius(&w);
    steps += install_stress(&mut w, g, 40)?;
    let mut grown = std::collections::BTreeSet::new();
    let vessel = [wd, ht];
    steps += grow_floaters(&mut w, rmax * scale * 1.25, gap, vessel, &mut grown)?;
    steps += install_stress(&mut w, g, 40)?;
    // Remove the floaters that growth could not fix (removing one can leave a neighbour with
    // fewer than 3, hence the loop), grow all discs back to the target porosity (nominal: sum
    // of disc areas) and relax. Relaxing a frictionless packing always frees a few per cent of
    // discs again (rattlers), so the last step is geometric and moves nothing: each remaining
    // floater is grown until its third-nearest neighbour is within the bonding gap, or removed
    // if that needs more than 40% growth.
    let mut removed = remove_floaters(&mut w, gap, vessel);
    let factor = (solid / solid_area(&w)).sqrt();
    steps += regrow(&mut w, factor)?;
    steps += settle(&mut w, 1e-3, 5000)?;
    flush_with_vessel(&mut w, wd, ht, 0.25 * gap);
    let (fixed, dropped) = fix_floaters_in_place(&mut w, gap, vessel, 0.4);
    removed += dropped;
    for q in fixed {
        grown.insert(q);
    }
    // Dropped discs took area away again: a last uniform growth back towards the target
    // porosity, capped at 0.5% of the radius so that the overlaps it creates (the locked-in
    // stress reported below) stay small. Uniform growth only brings neighbours closer, so no
    // floater can appear.
    let solid_now = solid_area(&w);
    // Never shrink: that would reopen gaps and make floaters again.
    w.scale_radii((solid / solid_now).sqrt().clamp(1.0, 1.005));
    w.invalidate();
    w.compute_forces();
    flush_with_vessel(&mut w, wd, ht, 0.0);
    morton_sort(&mut w);
    w.rebuild();
    calm(&mut w);
    let report = GenesisReport {
        particles: w.particles.len(),
        porosity: 1.0 - solid_area(&w) / (wd * ht),
        porosity_union: w.porosity(0.0, wd, 0.0, ht, 600),
        coordination: {
            let c = w.neighbour_counts(gap);
            c.iter().map(|&k| k as f64).sum::<f64>() / c.len().max(1) as f64
        },
        wall_stress: wall_stress(&w, wd, ht),
        floaters_grown: grown.len(),
        floaters_removed: removed,
        steps,
    };
    Ok((w, report))
}

/// Brings the mean wall stress to within 10% of the target with a proportional servo on all
/// radii, applied every 200 steps while the packing keeps cycling (PFC practice). Settling
/// between corrections would let an unloaded packing drift, which makes the stress a
/// history-dependent function of the radii and defeats a bracketing search.
fn install_stress(w: &mut World, g: &GenesisParams, windows: usize) -> Result<u64, SimError> {
    let target = g.isotropic_stress;
    // Secant stiffness of a dense 2D packing against radial strain is of the order of E*.
    let k = 0.75 * g.emod;
    let mut steps = 0;
    for _ in 0..windows {
        w.run(200)?;
        steps += 200;
        let s = wall_stress(w, g.width, g.height);
        let err = target - s;
        if err.abs() < 0.1 * target {
            break;
        }
        // Far below the target the packing has lost its contacts: close the gap quickly.
        let d = if s < 0.2 * target {
            5e-4
        } else {
            (0.3 * err / k).clamp(-1e-4, 1e-4)
        };
        w.scale_radii(1.0 + d);
    }
    Ok(steps)
}

/// Grows every radius by `factor` (the growth back to the target porosity after floaters were
/// removed): at once when it is at most 10%, otherwise in increments of at most 1% with 100
/// steps of relaxation after each, as the expansion does. Grown at once, every packing seen
/// up to 7.8% was stable: the shipped specimens need 0.998 to 1.023 (seeds 1-8, UCS and point
/// load), the 20 mm blocks of tests/calibration.rs 1.058 and 1.078. A 16 mm block that lost 27
/// of its 76 discs to the floater cascade needed 23%: grown at once, its discs overlapped so
/// far that the first step blew it apart ("would move 3.0e-4 m in one step"), which failed a
/// calibration. Incremental growth is not the better rule below that: with 5% as the limit,
/// the 20 mm block at 1.078 ended at porosity 0.258 (target 0.19) instead, and the recovery
/// test on it failed (matrix modulus 50.7 against 30 GPa). With 5% increments the 16 mm block
/// packed at porosity 0.29; with 1% increments at 0.183.
fn regrow(w: &mut World, factor: f64) -> Result<u64, SimError> {
    const AT_ONCE: f64 = 1.10;
    const INCREMENT: f64 = 1.01;
    if factor <= AT_ONCE {
        w.scale_radii(factor);
        w.invalidate();
        return Ok(0);
    }
    let increments = (factor.ln() / INCREMENT.ln()).ceil();
    let growth = factor.powf(1.0 / increments);
    for _ in 0..increments as usize {
        w.scale_radii(growth);
        w.invalidate();
        w.run(100)?;
    }
    Ok(100 * increments as u64)
}

fn mean_radius(w: &World) -> f64 {
    let r = &w.particles.radius;
    r.iter().sum::<f64>() / r.len().max(1) as f64
}

/// Supports of each disc within `gap` (surface to surface): its neighbours (as
/// [`World::neighbour_counts`]) and the walls of the vessel `[0, w] x [0, h]` it bears on. A
/// disc on a face, pressed onto the vessel by two neighbours, is held by three contacts and is
/// no floater: PFC counts ball-wall contacts too. Counting only neighbours made the faces'
/// discs floaters, and removing them (and the neighbours their removal left with fewer than
/// 3) pitted the faces: in 49 point-load blocks of 0.495 mm discs, 1% to 50% of a face lay
/// over a gap deeper than 1 mm, and a loader seated on the flank of a 3 mm pit pushed the
/// block out sideways.
pub fn support_counts(w: &World, gap: f64, vessel: [f64; 2]) -> Vec<u32> {
    let mut n = w.neighbour_counts(gap);
    let p = &w.particles;
    for (q, c) in n.iter_mut().enumerate() {
        for d in wall_gaps(p.x[q], p.y[q], p.radius[q], vessel) {
            if d < gap {
                *c += 1;
            }
        }
    }
    n
}

/// Surface distances (m) from a disc at (x, y) of radius r to the four walls of the vessel.
fn wall_gaps(x: f64, y: f64, r: f64, vessel: [f64; 2]) -> [f64; 4] {
    [x - r, vessel[0] - x - r, y - r, vessel[1] - y - r]
}

/// Grows discs with fewer than 3 supports within `gap` by 6% per round (at most 10 rounds,
/// to at most 1.6 times their size and `r_cap`).
fn grow_floaters(
    w: &mut World,
    r_cap: f64,
    gap: f64,
    vessel: [f64; 2],
    grown: &mut std::collections::BTreeSet<usize>,
) -> Result<u64, SimError> {
    let mut steps = 0;
    let original = w.particles.radius.clone();
    for _ in 0..10 {
        let counts = support_counts(w, gap, vessel);
        let floaters: Vec<usize> = (0..counts.len()).filter(|&q| counts[q] < 3).collect();
        if floaters.is_empty() {
            break;
        }
        for &q in &floaters {
            grown.insert(q);
            let r = w.particles.radius[q];
            w.particles
                .set_radius(q, (r * 1.06).min(r_cap).min(1.6 * original[q]).max(r));
        }
        w.invalidate();
        w.run(200)?;
        steps += 200;
    }
    Ok(steps)
}

/// Removes discs with fewer than 3 supports within `gap`, repeatedly. Returns the count.
fn remove_floaters(w: &mut World, gap: f64, vessel: [f64; 2]) -> usize {
    let mut removed = 0;
    for _ in 0..20 {
        let counts = support_counts(w, gap, vessel);
        let keep: Vec<bool> = counts.iter().map(|&c| c >= 3).collect();
        let k = keep.iter().filter(|k| !**k).count();
        if k == 0 {
            break;
        }
        removed += k;
        w.contacts.clear();
        w.wall_contacts.clear();
        w.particles.retain(&keep);
        w.invalidate();
        w.rebuild();
    }
    removed
}

/// Grows each floater (fewer than 3 supports within `gap`) just enough for its third-nearest
/// support (neighbour or vessel wall) to come within `gap / 2`, if that is at most
/// `max_growth` of its radius; removes the others. Nothing moves. Returns (ids grown, number
/// removed); ids are before removal.
fn fix_floaters_in_place(
    w: &mut World,
    gap: f64,
    vessel: [f64; 2],
    max_growth: f64,
) -> (Vec<usize>, usize) {
    let mut grown = Vec::new();
    let mut removed = 0;
    for _ in 0..100 {
        w.rebuild();
        let counts = support_counts(w, gap, vessel);
        let floaters: Vec<usize> = (0..counts.len()).filter(|&q| counts[q] < 3).collect();
        if floaters.is_empty() {
            break;
        }
        let p = &w.particles;
        let reach = max_growth * p.max_radius() + gap;
        let mut pairs = Vec::new();
        crate::dem::grid::CellGrid::default().pairs(&p.x, &p.y, &p.radius, reach, &mut pairs);
        let mut near: Vec<Vec<f64>> = vec![Vec::new(); p.len()];
        for &(i, j) in &pairs {
            let (i, j) = (i as usize, j as usize);
            let d = ((p.x[i] - p.x[j]).powi(2) + (p.y[i] - p.y[j]).powi(2)).sqrt();
            let surface = d - p.radius[i] - p.radius[j];
            near[i].push(surface);
            near[j].push(surface);
        }
        let mut keep = vec![true; p.len()];
        let mut new_radius = Vec::new();
        for &q in &floaters {
            let mut s = near[q].clone();
            s.extend(wall_gaps(p.x[q], p.y[q], p.radius[q], vessel));
            s.sort_by(|a, b| a.total_cmp(b));
            let need = s.get(2).map(|&s3| s3 - 0.5 * gap);
            match need {
                Some(dr) if dr <= max_growth * p.radius[q] => {
                    new_radius.push((q, p.radius[q] + dr.max(0.0)));
                }
                _ => keep[q] = false,
            }
        }
        for (q, r) in new_radius {
            w.particles.set_radius(q, r);
            grown.push(q);
        }
        let k = keep.iter().filter(|k| !**k).count();
        if k > 0 {
            removed += k;
            w.contacts.clear();
            w.wall_contacts.clear();
            w.particles.retain(&keep);
        }
        w.invalidate();
    }
    w.rebuild();
    (grown, removed)
}

/// Sum of the disc areas (m^2), overlaps counted twice (PFC's porosity convention).
fn solid_area(w: &World) -> f64 {
    w.particles
        .radius
        .iter()
        .map(|r| std::f64::consts::PI * r * r)
        .sum()
}

/// Moves every disc that overlaps a vessel wall, or whose surface lies within `snap` of it,
/// onto the wall (just touching it). The discs pressed into the walls would otherwise protrude
/// from the specimen's faces by their wall overlaps (tens of micrometres after the stress
/// installation), so that a platen placed on the outermost disc first loads a few protruding
/// discs and crushes them: the specimen's ends would be rough at the scale of its elastic
/// closure. Flush faces are the DEM counterpart of ground, parallel specimen ends. Geometric
/// only: the bonds installed afterwards are stress free, so the larger neighbour overlaps this
/// makes carry no force. `snap`: a packing that ends without stress on the vessel (its faces'
/// discs 1-5 micrometres off the walls in the 50 mm blocks) is flush only if the discs that
/// nearly touch a wall are moved onto it; a move away from a disc's inner neighbours can
/// leave it with fewer than 3 supports, so snapping comes before the last floater fix.
pub fn flush_with_vessel(w: &mut World, width: f64, height: f64, snap: f64) {
    // A coordinate within `snap` of either wall (its disc's rim `r` from it) moves onto it.
    let onto = |c: f64, r: f64, side: f64| {
        if c - r < snap {
            r
        } else if side - c - r < snap {
            side - r
        } else {
            c
        }
    };
    let p = &mut w.particles;
    for q in 0..p.len() {
        let r = p.radius[q];
        p.x[q] = onto(p.x[q], r, width);
        p.y[q] = onto(p.y[q], r, height);
    }
    w.invalidate();
}

/// Sets every velocity to zero (the packing is a static state).
pub fn calm(w: &mut World) {
    let p = &mut w.particles;
    for q in 0..p.len() {
        if p.fixity[q] == 0 {
            p.vx[q] = 0.0;
            p.vy[q] = 0.0;
            p.omega[q] = 0.0;
        }
    }
}

/// Renumbers the discs along a Morton (Z-order) curve of cells two radii wide, so that
/// neighbours in space are neighbours in memory. Only valid before bonding: contacts are
/// dropped and recreated by the world's rule.
pub fn morton_sort(w: &mut World) {
    assert!(
        w.contacts.iter().all(|c| !c.law.is_bonded()),
        "reordering is only done on unbonded packings"
    );
    let p = &w.particles;
    let n = p.len();
    let h = 2.0 * p.max_radius();
    let x0 = p.x.iter().copied().fold(f64::MAX, f64::min);
    let y0 = p.y.iter().copied().fold(f64::MAX, f64::min);
    let spread = |v: u32| -> u64 {
        let mut v = v as u64 & 0xffff_ffff;
        v = (v | (v << 16)) & 0x0000_ffff_0000_ffff;
        v = (v | (v << 8)) & 0x00ff_00ff_00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        (v | (v << 1)) & 0x5555_5555_5555_5555
    };
    let mut keyed: Vec<(u64, usize)> = (0..n)
        .map(|q| {
            let cx = ((p.x[q] - x0) / h) as u32;
            let cy = ((p.y[q] - y0) / h) as u32;
            (spread(cx) | (spread(cy) << 1), q)
        })
        .collect();
    keyed.sort_unstable();
    let order: Vec<usize> = keyed.into_iter().map(|(_, q)| q).collect();
    w.contacts.clear();
    w.wall_contacts.clear();
    w.particles.permute_by(|_| true, &order);
    w.invalidate();
}

fn validate(g: &GenesisParams) -> Result<(), SimError> {
    let bad = |what: &str| Err(SimError::Setup(what.to_string()));
    if !(g.width > 0.0 && g.height > 0.0 && g.thickness > 0.0) {
        return bad("specimen width, height and thickness must be positive");
    }
    if !(g.rmin > 0.0 && g.radius_ratio >= 1.0) {
        return bad("rmin must be positive and radius_ratio >= 1");
    }
    if !(g.porosity > 0.05 && g.porosity < 0.5) {
        return bad("2D porosity must be between 0.05 and 0.5");
    }
    if g.rmin * g.radius_ratio * 6.0 > g.width.min(g.height) {
        return bad("discs are too large for the vessel (need at least 3 across)");
    }
    if !(g.density > 0.0 && g.emod > 0.0 && g.kratio > 0.0 && g.isotropic_stress > 0.0) {
        return bad("density, emod, kratio and isotropic stress must be positive");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 5 x 5 square lattice of 1 mm discs, 2.2 mm apart, the first at (1 mm, 1 mm).
    fn lattice() -> World {
        let lin = LinearParams {
            emod: 0.6e9,
            kratio: 1.5,
            friction: 0.0,
        };
        let mut w = World::new(0.02, SimParams::default(), NewContactRule::linear_only(lin));
        for i in 0..5 {
            for j in 0..5 {
                w.add_particle(
                    1e-3 + 2.2e-3 * i as f64,
                    1e-3 + 2.2e-3 * j as f64,
                    1e-3,
                    2330.0,
                );
            }
        }
        w
    }

    /// Up to 10% the radii grow at once, with no cycling; beyond, in equal increments of at
    /// most 1% with 100 steps each (23%: ceil(ln 1.23 / ln 1.01) = 21 increments), which a
    /// lattice whose discs end overlapping by a fifth of a radius survives. Either way every
    /// radius ends at exactly `factor` times its start.
    #[test]
    fn regrowth_is_at_once_up_to_ten_percent_and_stepped_beyond() {
        let mut w = lattice();
        assert_eq!(regrow(&mut w, 1.05).unwrap(), 0);
        assert!(w
            .particles
            .radius
            .iter()
            .all(|r| (r / 1.05e-3 - 1.0).abs() < 1e-12));
        let mut w = lattice();
        assert_eq!(regrow(&mut w, 1.23).unwrap(), 2100);
        assert!(w
            .particles
            .radius
            .iter()
            .all(|r| (r / 1.23e-3 - 1.0).abs() < 1e-9));
        assert!(w
            .particles
            .x
            .iter()
            .chain(&w.particles.y)
            .all(|v| v.is_finite()));
    }

    /// A disc's supports: its neighbours within the gap and every vessel wall within it.
    #[test]
    fn a_disc_on_a_face_counts_the_wall_as_a_support() {
        let mut w = lattice();
        w.rebuild();
        let vessel = [8.8e-3 + 2e-3 + 5e-6, 8.8e-3 + 2e-3 + 5e-6];
        // 0.3 mm gap: lattice neighbours (0.2 mm apart) count, diagonal ones do not; the
        // walls are 0 (left, bottom) or 5 micrometres (right, top) from the outer discs.
        let n = support_counts(&w, 0.3e-3, vessel);
        let id = |i: usize, j: usize| i * 5 + j;
        assert_eq!(n[id(2, 2)], 4, "interior");
        assert_eq!(n[id(0, 2)], 3 + 1, "left face");
        assert_eq!(n[id(4, 2)], 3 + 1, "right face");
        assert_eq!(n[id(0, 0)], 2 + 2, "corner");
        assert_eq!(w.neighbour_counts(0.3e-3)[id(0, 0)], 2);
    }
}
