//! Point-load test (ISRM 1985) on a block between two rounded-tip loaders.
//!
//! Two rigid loaders with a 5 mm tip radius and 30-degree flanks (the ISRM 60-degree cone) bear
//! on the top and bottom faces at mid-width and close at a constant speed after a ramp. P is the
//! peak loader force (N, for the slab thickness t). ISRM: `Is = P/De^2` with `De^2 = 4 W D/pi`
//! for a block, D the initial distance between the loading points and W the smallest width of
//! the section through them (for a 2D slab: min(t, in-plane width)); `Is50 = (De/50 mm)^0.45 Is`.
//! A test is valid only if the fracture passes through both loading points: after the test the
//! bonded network must have split into at least two large fragments that both meet near each
//! loading point.
//!
//! P is the failure load (ISRM): the highest loader force up to the moment the fracture first
//! runs through both loading points (checked whenever bonds break). Once split, the fragments
//! have no lateral support in a 2D test without gravity; the load they still carry is held by
//! their inertia, so it rises with the loading speed and is no strength. (A block with a
//! lamina through its loading axis splits at a small force and, loaded on, "peaked" 12.9% and
//! 8.1% lower per halving of the speed from 0.02 m/s, 12 seeds; unlaminated blocks +0.2%.)

use super::cracks::{principal_direction, CrackCounts};
use super::{horizontal_extent, vertical_extent, Drive, Pause};
use crate::dem::{SimError, Wall, WallShape, World};
use serde::{Deserialize, Serialize};

/// Point-load settings (SI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointLoadParams {
    /// Loader tip radius (m), 5 mm in the ISRM method.
    pub tip_radius: f64,
    /// Cone half-angle (rad), 30 degrees in the ISRM method.
    pub half_angle: f64,
    /// Closing speed of the two loaders together (m/s).
    pub speed: f64,
    pub ramp_steps: u64,
    pub record_every: u64,
    /// Stop once past the peak and below this fraction of it.
    pub stop_drop: f64,
    /// ... once the strain (closure) is at least (1 + this) times that at the peak...
    pub post_peak_margin: f64,
    /// ... and at least this much (m) past it.
    pub post_peak_closure: f64,
    /// Stop at this closure (m) regardless.
    pub max_closure: f64,
    pub loader_emod: f64,
    pub loader_friction: f64,
    /// Stepped loading as in the UCS test (`None`: continuous).
    pub equilibrium_ratio: Option<f64>,
    pub max_relax_steps: u64,
    /// Crack-paced loading (`None`: continuous).
    #[serde(default)]
    pub pause: Option<Pause>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointLoadResult {
    /// Peak force P (N).
    pub peak_force: f64,
    /// D and W of the ISRM formula (m).
    pub d: f64,
    pub w: f64,
    /// De^2 (m^2), Is and Is50 (Pa).
    pub de2: f64,
    pub is: f64,
    pub is50: f64,
    /// ISRM validity: the fracture runs through both loading points.
    pub valid: bool,
    /// Fragments of at least 5% of the discs after the test.
    pub large_fragments: usize,
    /// (closure m, force N) samples.
    pub curve: Vec<[f64; 2]>,
    pub cracks: CrackCounts,
    /// Angle (deg from the x axis, in [0, 180)) of the crack cloud's principal axis and its
    /// elongation (0 round .. 1 a line).
    pub crack_angle_deg: Option<f64>,
    pub crack_elongation: Option<f64>,
    pub steps: u64,
    pub dt: f64,
    pub stopped_by: String,
    /// Loader closure (m) at which the fracture first ran through both loading points; the
    /// failure force is the peak up to it. `None`: it never did (the peak of the whole test).
    #[serde(default)]
    pub failure_closure: Option<f64>,
    /// The largest sideways displacement (m) of the block's material at a loading point, from
    /// its rigid-body motion ([`BlockMotion`]), up to the failure (or the end of the test).
    #[serde(default)]
    pub slip: f64,
    /// Steps (of `steps`) with the loaders paused while bonds broke (crack-paced loading).
    #[serde(default)]
    pub paused_steps: u64,
}

/// The rigid-body part of the block's motion since it was seated: the mass-weighted
/// least-squares translation and (small) rotation of the discs' displacements. A block
/// compressed symmetrically between the loaders has none; one squeezed out sideways, like a
/// seed between two fingers, moves as a whole.
pub struct BlockMotion {
    x0: Vec<f64>,
    y0: Vec<f64>,
    centre: [f64; 2],
}

impl BlockMotion {
    pub fn new(w: &World) -> Self {
        let p = &w.particles;
        let m: f64 = p.mass.iter().sum();
        let cx = (0..p.len()).map(|q| p.mass[q] * p.x[q]).sum::<f64>() / m;
        let cy = (0..p.len()).map(|q| p.mass[q] * p.y[q]).sum::<f64>() / m;
        BlockMotion {
            x0: p.x.clone(),
            y0: p.y.clone(),
            centre: [cx, cy],
        }
    }

    /// (translation [m; 2], rotation rad) best fitting the displacements since `new`.
    pub fn fit(&self, w: &World) -> ([f64; 2], f64) {
        let p = &w.particles;
        let n = p.len().min(self.x0.len());
        let (mut m, mut tx, mut ty) = (0.0, 0.0, 0.0);
        for q in 0..n {
            m += p.mass[q];
            tx += p.mass[q] * (p.x[q] - self.x0[q]);
            ty += p.mass[q] * (p.y[q] - self.y0[q]);
        }
        let t = [tx / m, ty / m];
        let (mut cross, mut moment) = (0.0, 0.0);
        for q in 0..n {
            let (dx, dy) = (self.x0[q] - self.centre[0], self.y0[q] - self.centre[1]);
            let (ux, uy) = (p.x[q] - self.x0[q] - t[0], p.y[q] - self.y0[q] - t[1]);
            cross += p.mass[q] * (dx * uy - dy * ux);
            moment += p.mass[q] * (dx * dx + dy * dy);
        }
        (t, cross / moment)
    }

    /// The largest sideways (x) displacement of the block's rigid motion at these points
    /// (positions at the start, m).
    pub fn slip(&self, w: &World, points: &[[f64; 2]]) -> f64 {
        let (t, theta) = self.fit(w);
        points
            .iter()
            .map(|p| (t[0] - theta * (p[1] - self.centre[1])).abs())
            .fold(0.0, f64::max)
    }
}

/// ISRM size correction: `(De/50 mm)^0.45 * Is`. `de2` in m^2.
pub fn is50(is: f64, de2: f64) -> f64 {
    (de2.sqrt() / 0.05).powf(0.45) * is
}

pub fn run_point_load(
    mut w: World,
    p: &PointLoadParams,
    progress: impl FnMut(f64),
) -> Result<(PointLoadResult, World), SimError> {
    if !(p.speed > 0.0 && p.tip_radius > 0.0 && p.stop_drop > 0.0 && p.stop_drop < 1.0) {
        return Err(SimError::Setup(
            "point load: speed and tip radius must be positive, stop_drop in (0, 1)".into(),
        ));
    }
    w.walls.clear();
    w.wall_contacts.clear();
    let (y0, y1) = vertical_extent(&w);
    let (x0, x1) = horizontal_extent(&w);
    let xc = 0.5 * (x0 + x1);
    let tip = |y: f64, axis: f64| {
        Wall::new(
            WallShape::Tip {
                centre: [xc, y],
                axis: [0.0, axis],
                half_angle: p.half_angle,
                radius: p.tip_radius,
            },
            p.loader_emod,
            1.5,
            p.loader_friction,
        )
    };
    let bottom = w.add_wall(tip(y0 - p.tip_radius, -1.0));
    let top = w.add_wall(tip(y1 + p.tip_radius, 1.0));
    // Seat both loaders on the specimen: a tip at the specimen's extreme height meets the
    // rough face a fraction of a disc lower, and closing that gap at the loading speed was
    // most of a test's steps (0.55 of 0.72 mm of closure at 0.02 m/s).
    let seat_gap = 1e-6 * w.particles.min_radius();
    seat(&mut w, bottom, seat_gap);
    seat(&mut w, top, seat_gap);
    let cap = |w: &World, k: usize| match w.walls[k].shape {
        WallShape::Tip {
            centre,
            axis,
            radius,
            ..
        } => [centre[0] - radius * axis[0], centre[1] - radius * axis[1]],
        WallShape::Plane { point, .. } => point,
    };
    let (cap0, cap1) = (cap(&w, bottom), cap(&w, top));
    let breaks0 = w.breaks.len();
    let drive = Drive {
        speed: p.speed,
        ramp_steps: p.ramp_steps,
        record_every: p.record_every,
        equilibrium_ratio: p.equilibrium_ratio,
        max_relax_steps: p.max_relax_steps,
        stop_drop: p.stop_drop,
        post_peak_margin: p.post_peak_margin,
        post_peak_min: p.post_peak_closure,
        max_x: p.max_closure,
        max_reason: "max closure",
        pause: p.pause,
    };
    let motion = BlockMotion::new(&w);
    let tip_radius = p.tip_radius;
    let through = |w: &World| fracture_through(w, [cap(w, bottom), cap(w, top)], tip_radius).1;
    let driven = super::drive(
        &mut w,
        bottom,
        top,
        &drive,
        |c| c,
        |f| f,
        |w| motion.slip(w, &[cap0, cap1]),
        through,
        progress,
    )?;
    let (curve, peak, steps, stopped_by) =
        (driven.curve, driven.peak, driven.steps, driven.stopped_by);
    // D: the distance between the loading points (the seated tips), as ISRM measures it.
    let d = cap1[1] - cap0[1];
    let width = w.thickness.min(x1 - x0);
    let de2 = 4.0 * width * d / std::f64::consts::PI;
    let is = peak / de2;
    let tips = [cap(&w, bottom), cap(&w, top)];
    let (large, valid) = fracture_through(&w, tips, p.tip_radius);
    // The slip up to the failure: once split, the halves part sideways as they should.
    let upto = match driven.split_x {
        Some(xs) => curve.iter().take_while(|c| c[0] <= xs).count(),
        None => curve.len(),
    };
    let slip = driven.gauge[..upto]
        .iter()
        .fold(0.0, |a: f64, g| a.max(g.abs()));
    let dir = principal_direction(&w.breaks[breaks0..]);
    let result = PointLoadResult {
        peak_force: peak,
        d,
        w: width,
        de2,
        is,
        is50: is50(is, de2),
        valid,
        large_fragments: large,
        curve,
        cracks: CrackCounts::from_breaks(&w.breaks[breaks0..]),
        crack_angle_deg: dir.map(|d| d.0.to_degrees()),
        crack_elongation: dir.map(|d| d.1),
        steps,
        dt: w.dt(),
        stopped_by: stopped_by.to_string(),
        failure_closure: driven.split_x,
        slip,
        paused_steps: driven.paused_steps,
    };
    Ok((result, w))
}

/// Moves a tip loader along its axis, towards the specimen, until its nearest disc is within
/// `gap` of it (set-up, not loading displacement). Each move is the smallest disc-to-tip
/// surface distance, which no disc can be overtaken by (a translation by s changes every
/// distance by at most s), so the tip never enters a disc; a few moves converge.
pub fn seat(w: &mut World, wall: usize, gap: f64) {
    let axis = match w.walls[wall].shape {
        WallShape::Tip { axis, .. } => axis,
        WallShape::Plane { normal, .. } => [-normal[0], -normal[1]],
    };
    for _ in 0..200 {
        let p = &w.particles;
        let wl = &w.walls[wall];
        let nearest = (0..p.len())
            .map(|q| wl.distance([p.x[q], p.y[q]]).0 - p.radius[q])
            .fold(f64::INFINITY, f64::min);
        if !(nearest > gap) {
            break;
        }
        let s = nearest - 0.5 * gap;
        w.walls[wall].place([-axis[0] * s, -axis[1] * s]);
    }
    w.invalidate();
}

/// Splits the bonded network into fragments (union-find over intact bonds) and checks that at
/// least two large fragments (>= 5% of the discs) are present within reach of each loading point
/// (`tip` positions are the loaders' surface points on the specimen). Returns (number of large
/// fragments, valid).
pub fn fracture_through(w: &World, tips: [[f64; 2]; 2], tip_radius: f64) -> (usize, bool) {
    let n = w.particles.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    for c in &w.contacts {
        if c.law.is_bonded() {
            let (a, b) = (
                find(&mut parent, c.i as usize),
                find(&mut parent, c.j as usize),
            );
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut size = vec![0usize; n];
    let roots: Vec<usize> = (0..n).map(|q| find(&mut parent, q)).collect();
    for &r in &roots {
        size[r] += 1;
    }
    let large_min = (n / 20).max(1);
    let large = size.iter().filter(|&&s| s >= large_min).count();
    let reach = tip_radius + 4.0 * w.particles.max_radius();
    let p = &w.particles;
    let valid = large >= 2
        && tips.iter().all(|t| {
            let mut seen: Vec<usize> = (0..n)
                .filter(|&q| {
                    size[roots[q]] >= large_min
                        && (p.x[q] - t[0]).powi(2) + (p.y[q] - t[1]).powi(2) < reach * reach
                })
                .map(|q| roots[q])
                .collect();
            seen.sort_unstable();
            seen.dedup();
            seen.len() >= 2
        });
    (large, valid)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::models::LinearParams;
    use crate::dem::{NewContactRule, SimParams};

    /// Discs on a 6 x 6 grid 10 mm wide, of unequal sizes (the mass weights matter) or equal.
    fn block(equal: bool) -> World {
        let lin = LinearParams {
            emod: 1e9,
            kratio: 1.5,
            friction: 0.0,
        };
        let mut w = World::new(0.02, SimParams::default(), NewContactRule::linear_only(lin));
        for i in 0..6 {
            for j in 0..6 {
                let r = if equal {
                    0.5e-3
                } else {
                    0.5e-3 + 0.1e-3 * ((i * 7 + j * 3) % 5) as f64
                };
                w.add_particle(2e-3 * i as f64, 2e-3 * j as f64, r, 2330.0);
            }
        }
        w
    }

    /// A rigid motion (translation and a small rotation about any point) is recovered exactly
    /// to first order in the angle, and its sideways displacement at a point on the axis is
    /// t_x - theta (y - y_c). A block symmetric about both axes, compressed symmetrically
    /// (squeezed between the loaders, bulging sideways), has none. (A strain of an asymmetric
    /// block has a least-squares rotation (e_yy - e_xx) sum(m dx dy) / sum(m r^2).)
    #[test]
    fn the_block_motion_is_its_rigid_part() {
        let mut w = block(false);
        let m = BlockMotion::new(&w);
        let (t, theta, pivot): ([f64; 2], f64, [f64; 2]) = ([3e-6, -2e-6], 1e-4, [1e-3, 7e-3]);
        for q in 0..w.particles.len() {
            let (dx, dy) = (w.particles.x[q] - pivot[0], w.particles.y[q] - pivot[1]);
            let (c, s) = (theta.cos(), theta.sin());
            w.particles.x[q] = pivot[0] + c * dx - s * dy + t[0];
            w.particles.y[q] = pivot[1] + s * dx + c * dy + t[1];
        }
        let (ft, fth) = m.fit(&w);
        assert!((fth - theta).abs() < 1e-4 * theta, "{fth}");
        // The centroid moves by t plus the rotation of the centroid about the pivot.
        let cx = m.centre;
        let expect = [
            t[0] - theta * (cx[1] - pivot[1]),
            t[1] + theta * (cx[0] - pivot[0]),
        ];
        for k in 0..2 {
            assert!((ft[k] - expect[k]).abs() < 1e-10, "{ft:?} {expect:?}");
        }
        let p = [[cx[0], cx[1] + 6e-3]];
        let slip = m.slip(&w, &p);
        assert!(
            (slip - (expect[0] - theta * 6e-3).abs()).abs() < 1e-10,
            "{slip}"
        );

        let mut w = block(true);
        let m = BlockMotion::new(&w);
        let c = m.centre;
        for q in 0..w.particles.len() {
            w.particles.x[q] += 2e-3 * (w.particles.x[q] - c[0]);
            w.particles.y[q] -= 5e-3 * (w.particles.y[q] - c[1]);
        }
        let (ft, fth) = m.fit(&w);
        assert!(ft[0].abs() < 1e-15 && ft[1].abs() < 1e-15 && fth.abs() < 1e-15);
        assert!(m.slip(&w, &[[c[0], c[1] + 5e-3], [c[0], c[1] - 5e-3]]) < 1e-15);
    }
}
