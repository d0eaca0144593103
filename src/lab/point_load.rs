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

use super::cracks::{principal_direction, CrackCounts};
use super::{horizontal_extent, vertical_extent, Drive};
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
    /// ... once the strain (closure) is at least (1 + this) times that at the peak.
    pub post_peak_margin: f64,
    /// Stop at this closure (m) regardless.
    pub max_closure: f64,
    pub loader_emod: f64,
    pub loader_friction: f64,
    /// Stepped loading as in the UCS test (`None`: continuous).
    pub equilibrium_ratio: Option<f64>,
    pub max_relax_steps: u64,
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
    let breaks0 = w.breaks.len();
    let drive = Drive {
        speed: p.speed,
        ramp_steps: p.ramp_steps,
        record_every: p.record_every,
        equilibrium_ratio: p.equilibrium_ratio,
        max_relax_steps: p.max_relax_steps,
        stop_drop: p.stop_drop,
        post_peak_margin: p.post_peak_margin,
        max_x: p.max_closure,
        max_reason: "max closure",
    };
    let driven = super::drive(&mut w, bottom, top, &drive, |c| c, |f| f, |_| 0.0, progress)?;
    let (curve, peak, steps, stopped_by) =
        (driven.curve, driven.peak, driven.steps, driven.stopped_by);
    let d = y1 - y0;
    let width = w.thickness.min(x1 - x0);
    let de2 = 4.0 * width * d / std::f64::consts::PI;
    let is = peak / de2;
    let tips = [
        [xc, y0 + w.walls[bottom].displacement[1]],
        [xc, y1 + w.walls[top].displacement[1]],
    ];
    let (large, valid) = fracture_through(&w, tips, p.tip_radius);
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
    };
    Ok((result, w))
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
