//! Uniaxial compression between rigid platens.
//!
//! The platens start touching the specimen's top and bottom discs and close symmetrically at a
//! constant speed after a linear ramp. Axial stress = mean platen force / (W t), axial strain
//! = platen closure / H0. The test runs past the peak until the stress has dropped below
//! `stop_drop * peak` (or `max_strain` is reached). Young's modulus is the secant modulus at
//! 50% of the peak (ISRM suggested method's Es50: the stress at 50% of the peak over the strain
//! there), with the axial strain of a virtual gauge over the central half of the specimen (see
//! `Gauge`). The tangent modulus at 50% (least-squares slope between 40% and 60% of the peak,
//! ISRM's Et50) and the tangent against the platen strain are reported too, but not used: a
//! laminated specimen loaded across its laminae yields in steps long before a late peak, and
//! where the peak moves (it does, between packings and between nearby parameter values) the
//! 40-60% band moves onto the yielding part of the curve. On one 20 x 40 mm perpendicular
//! specimen a 1e-16 relative change of the parameters moved the peak from 37.3 to 31.1 MPa and
//! the tangent from 4.33 to 6.98 GPa, the secant from 7.26 to 7.44 GPa.
//!
//! Loading is continuous, or stepped: the platens move for `record_every` steps, stop, and the
//! specimen cycles to equilibrium before the point is recorded, so that the curve is a
//! sequence of equilibrium states. Continuous loading of a locally damped packing lags behind
//! equilibrium (the measured stress relaxes by tens of percent when the platens stop), which
//! makes the peak depend on the platen speed; stepped loading removes that lag.

use super::cracks::CrackCounts;
use super::{horizontal_extent, vertical_extent, Drive, Pause};
use crate::dem::{SimError, Wall, WallShape, World};
use serde::{Deserialize, Serialize};

/// UCS test settings (SI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UcsParams {
    /// Closing speed of the two platens together (m/s); each moves at half of it.
    pub platen_speed: f64,
    /// Steps of the linear velocity ramp.
    pub ramp_steps: u64,
    /// Record a curve point every this many steps.
    pub record_every: u64,
    /// Stop once past the peak and below this fraction of it.
    pub stop_drop: f64,
    /// ... once the strain (closure) is at least (1 + this) times that at the peak.
    pub post_peak_margin: f64,
    /// Stop at this axial strain regardless.
    pub max_strain: f64,
    /// Platen contact modulus (Pa) and friction coefficient.
    pub platen_emod: f64,
    pub platen_friction: f64,
    /// Stepped (quasi-static) loading: after every `record_every` moving steps the platens
    /// stop and the specimen cycles until the mean unbalanced force ratio is below this value
    /// (at most `max_relax_steps`), then the point is recorded. `None`: continuous loading.
    pub equilibrium_ratio: Option<f64>,
    pub max_relax_steps: u64,
    /// Crack-paced loading (`None`: continuous).
    #[serde(default)]
    pub pause: Option<Pause>,
}

/// What a UCS test measured. Stresses in Pa, strains dimensionless.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UcsResult {
    pub ucs: f64,
    pub strain_at_peak: f64,
    /// Tangent modulus at 50% of peak (Pa), against the gauge strain (not the reported
    /// modulus: see [`UcsResult::modulus`]).
    pub e_tangent: f64,
    /// Secant modulus at 50% of peak (Pa), against the gauge strain: the reported modulus.
    pub e_secant: f64,
    /// Tangent modulus at 50% of peak against the platen strain (Pa): includes the seating of
    /// the platens on the rough ends and any end damage, as a machine-stroke measurement does.
    #[serde(default)]
    pub e_tangent_platen: f64,
    /// (axial strain from platen closure, axial stress Pa) samples.
    pub curve: Vec<[f64; 2]>,
    /// Axial strain of the central half of the specimen (the gauge) at every curve sample.
    #[serde(default)]
    pub gauge_strain: Vec<f64>,
    pub cracks: CrackCounts,
    pub cracks_at_peak: CrackCounts,
    pub steps: u64,
    pub dt: f64,
    pub width: f64,
    pub height: f64,
    /// Why the test stopped: "post-peak drop" or "max strain".
    pub stopped_by: String,
    /// Platen displacement per step over the specimen height (strain per step).
    pub strain_per_step: f64,
    /// Steps (of `steps`) with the platens paused while bonds broke (crack-paced loading).
    #[serde(default)]
    pub paused_steps: u64,
}

impl UcsResult {
    /// The Young's modulus this project reports, compares with the lab and calibrates: the
    /// secant at 50% of the peak against the gauge strain (the module's note says why not the
    /// tangent).
    pub fn modulus(&self) -> f64 {
        self.e_secant
    }

    /// The secant modulus (Pa) at `fraction` of the peak against the gauge strain, on the
    /// loading branch (the recorded curve up to its first maximum); `e_secant` is this at
    /// 0.5. At a small fraction it reads the nearly elastic modulus, before cracking (the
    /// stiffness anisotropy of an elastic laminate), at 0.5 what cracking has added by then.
    /// NaN without a gauge record.
    pub fn secant_at(&self, fraction: f64) -> f64 {
        if self.gauge_strain.len() != self.curve.len() || self.curve.is_empty() {
            return f64::NAN;
        }
        // The first maximum, as the test records its peak (a later equal stress is not it).
        let peak_idx = self.curve.iter().enumerate().fold(0, |best, (i, c)| {
            if c[1] > self.curve[best][1] {
                i
            } else {
                best
            }
        });
        let branch: Vec<[f64; 2]> = self.gauge_strain[..=peak_idx]
            .iter()
            .zip(&self.curve)
            .map(|(e, c)| [*e, c[1]])
            .collect();
        secant(&branch, self.curve[peak_idx][1], fraction)
    }
}

/// Runs the test on a bonded specimen (any walls it has are replaced by the platens).
/// `progress` receives the current strain as a fraction of `max_strain`.
pub fn run_ucs(
    mut w: World,
    p: &UcsParams,
    progress: impl FnMut(f64),
) -> Result<(UcsResult, World), SimError> {
    if !(p.platen_speed > 0.0 && p.stop_drop > 0.0 && p.stop_drop < 1.0 && p.max_strain > 0.0) {
        return Err(SimError::Setup(
            "UCS: platen speed and max strain must be positive, stop_drop in (0, 1)".into(),
        ));
    }
    w.walls.clear();
    w.wall_contacts.clear();
    let (y0, y1) = vertical_extent(&w);
    let (x0, x1) = horizontal_extent(&w);
    let (height, width) = (y1 - y0, x1 - x0);
    let plane = |y: f64, ny: f64| {
        Wall::new(
            WallShape::Plane {
                point: [0.0, y],
                normal: [0.0, ny],
            },
            p.platen_emod,
            1.5,
            p.platen_friction,
        )
    };
    let bottom = w.add_wall(plane(y0, 1.0));
    let top = w.add_wall(plane(y1, -1.0));
    let breaks0 = w.breaks.len();
    let area = width * w.thickness;
    let gauge = Gauge::new(&w, y0, height);
    let drive = Drive {
        speed: p.platen_speed,
        ramp_steps: p.ramp_steps,
        record_every: p.record_every,
        equilibrium_ratio: p.equilibrium_ratio,
        max_relax_steps: p.max_relax_steps,
        stop_drop: p.stop_drop,
        post_peak_margin: p.post_peak_margin,
        post_peak_min: 0.0,
        max_x: p.max_strain,
        max_reason: "max strain",
        pause: p.pause,
    };
    let d = super::drive(
        &mut w,
        bottom,
        top,
        &drive,
        |closure| closure / height,
        |force| force / area,
        |w| gauge.length(w),
        |_| false,
        progress,
    )?;
    let (curve, peak, peak_strain, peak_idx) = (d.curve, d.peak, d.peak_x, d.peak_idx);
    let gauge_strain: Vec<f64> = d
        .gauge
        .iter()
        .map(|l| (d.gauge[0] - l) / d.gauge[0])
        .collect();
    let gauge_curve: Vec<[f64; 2]> = gauge_strain
        .iter()
        .zip(&curve)
        .map(|(e, c)| [*e, c[1]])
        .collect();
    let (e_tangent, e_secant) = moduli(&gauge_curve[..=peak_idx], peak);
    let (e_platen, _) = moduli(&curve[..=peak_idx], peak);
    let dt = w.dt();
    let result = UcsResult {
        ucs: peak,
        strain_at_peak: peak_strain,
        e_tangent,
        e_secant,
        e_tangent_platen: e_platen,
        curve,
        gauge_strain,
        cracks: CrackCounts::from_breaks(&w.breaks[breaks0..]),
        cracks_at_peak: d.cracks_at_peak,
        steps: d.steps,
        dt,
        width,
        height,
        stopped_by: d.stopped_by.to_string(),
        strain_per_step: p.platen_speed * dt / height,
        paused_steps: d.paused_steps,
    };
    Ok((result, w))
}

/// A virtual axial strain gauge: the mean height of the discs in a band at 25% of the height
/// and of those in a band at 75%, so the gauge spans the central half of the specimen, away
/// from the platens (as strain gauges or LVDTs on the specimen do in the lab; ISRM suggests
/// measuring the axial strain on the specimen).
struct Gauge {
    bottom: Vec<usize>,
    top: Vec<usize>,
}

impl Gauge {
    fn new(w: &World, y0: f64, height: f64) -> Gauge {
        let band = |lo: f64, hi: f64| -> Vec<usize> {
            (0..w.particles.len())
                .filter(|&q| {
                    let y = w.particles.y[q];
                    y >= y0 + lo * height && y <= y0 + hi * height
                })
                .collect()
        };
        Gauge {
            bottom: band(0.2, 0.3),
            top: band(0.7, 0.8),
        }
    }

    /// Current gauge length (m).
    fn length(&self, w: &World) -> f64 {
        let mean = |set: &[usize]| {
            set.iter().map(|&q| w.particles.y[q]).sum::<f64>() / set.len().max(1) as f64
        };
        mean(&self.top) - mean(&self.bottom)
    }
}

/// (tangent, secant) modulus at 50% of `peak` from the loading branch `curve` of (strain,
/// stress) points, which ends at the peak. Tangent: least-squares slope of the points between
/// 40% and 60% of the peak (the secant when fewer than three points are in that band). Secant:
/// 50% of the peak over the strain where the branch first reaches it, interpolated linearly
/// between the two points around it.
pub fn moduli(curve: &[[f64; 2]], peak: f64) -> (f64, f64) {
    let band: Vec<&[f64; 2]> = curve
        .iter()
        .filter(|c| c[1] >= 0.4 * peak && c[1] <= 0.6 * peak)
        .collect();
    let tangent = if band.len() >= 3 {
        let n = band.len() as f64;
        let mx = band.iter().map(|c| c[0]).sum::<f64>() / n;
        let my = band.iter().map(|c| c[1]).sum::<f64>() / n;
        let sxy: f64 = band.iter().map(|c| (c[0] - mx) * (c[1] - my)).sum();
        let sxx: f64 = band.iter().map(|c| (c[0] - mx).powi(2)).sum();
        if sxx > 0.0 {
            sxy / sxx
        } else {
            f64::NAN
        }
    } else {
        f64::NAN
    };
    let secant = secant(curve, peak, 0.5);
    (if tangent.is_nan() { secant } else { tangent }, secant)
}

/// The secant modulus at `fraction` of `peak` on the loading branch `curve` of (strain,
/// stress) points: that stress over the strain where the branch first reaches it,
/// interpolated linearly between the two points around it; NaN if it never does or the
/// strain there is not positive.
pub fn secant(curve: &[[f64; 2]], peak: f64, fraction: f64) -> f64 {
    let level = fraction * peak;
    curve
        .iter()
        .position(|c| c[1] >= level)
        .map(|i| {
            let [e1, s1] = curve[i];
            let strain = match i.checked_sub(1).map(|j| curve[j]) {
                Some([e0, s0]) if s1 > s0 => e0 + (e1 - e0) * (level - s0) / (s1 - s0),
                _ => e1,
            };
            if strain > 0.0 {
                level / strain
            } else {
                f64::NAN
            }
        })
        .unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::moduli;

    /// A curve of `n` points per unit strain along the given (strain, stress) corners.
    fn polyline(corners: &[[f64; 2]], n: usize) -> Vec<[f64; 2]> {
        let mut out = vec![corners[0]];
        for w in corners.windows(2) {
            for k in 1..=n {
                let a = k as f64 / n as f64;
                out.push([
                    w[0][0] + a * (w[1][0] - w[0][0]),
                    w[0][1] + a * (w[1][1] - w[0][1]),
                ]);
            }
        }
        out
    }

    #[test]
    fn on_a_linear_branch_both_moduli_are_its_slope() {
        // 7 GPa to a 20 MPa peak, sampled coarsely so the secant needs its interpolation:
        // 50% of the peak falls between samples.
        let e = 7e9;
        let curve = polyline(&[[0.0, 0.0], [20e6 / e, 20e6]], 7);
        let (t, s) = moduli(&curve, 20e6);
        assert!((t / e - 1.0).abs() < 1e-12, "tangent {t}");
        assert!((s / e - 1.0).abs() < 1e-12, "secant {s}");
    }

    #[test]
    fn on_a_branch_that_yields_before_half_the_peak_the_moduli_are_their_closed_forms() {
        // Linear at E1 = 8 GPa to 12 MPa, then E2 = 2 GPa to the 30 MPa peak: 40-60% of the
        // peak (12-18 MPa) lies on the second segment, so the tangent is E2; the secant at
        // 15 MPa is 15 MPa over (12/E1 + 3/E2) MPa of strain.
        let (e1, e2) = (8e9, 2e9);
        let y = [12e6 / e1, 12e6];
        let curve = polyline(&[[0.0, 0.0], y, [y[0] + 18e6 / e2, 30e6]], 50);
        let (t, s) = moduli(&curve, 30e6);
        assert!((t / e2 - 1.0).abs() < 1e-9, "tangent {t}");
        let secant = 15e6 / (12e6 / e1 + 3e6 / e2);
        assert!((s / secant - 1.0).abs() < 1e-9, "secant {s} vs {secant}");
    }

    #[test]
    fn a_result_reads_its_secant_at_any_fraction_of_the_peak_on_the_gauge_branch() {
        // The branch of the test above against the platen strain, then past the peak down to
        // 20 MPa and up to 30 MPa again (a later equal stress is not the peak); the gauge
        // reads 0.8 of the platen strain (the platens' seating is outside it).
        let (e1, e2) = (8e9, 2e9);
        let y = [12e6 / e1, 12e6];
        let top = [y[0] + 18e6 / e2, 30e6];
        let curve = polyline(
            &[
                [0.0, 0.0],
                y,
                top,
                [top[0] + 0.001, 20e6],
                [top[0] + 0.002, 30e6],
            ],
            50,
        );
        let result = super::UcsResult {
            ucs: 30e6,
            strain_at_peak: top[0],
            e_tangent: f64::NAN,
            e_secant: f64::NAN,
            e_tangent_platen: f64::NAN,
            gauge_strain: curve.iter().map(|c| 0.8 * c[0]).collect(),
            curve,
            cracks: Default::default(),
            cracks_at_peak: Default::default(),
            steps: 0,
            dt: 0.0,
            width: 0.054,
            height: 0.125,
            stopped_by: "post-peak drop".into(),
            strain_per_step: 0.0,
            paused_steps: 0,
        };
        // At 10% (3 MPa) the first segment's modulus over the gauge's 0.8; at 50% the closed
        // form above over 0.8.
        let at10 = result.secant_at(0.1);
        assert!((at10 / (e1 / 0.8) - 1.0).abs() < 1e-9, "{at10}");
        let at50 = result.secant_at(0.5);
        let expected = 15e6 / (0.8 * (12e6 / e1 + 3e6 / e2));
        assert!((at50 / expected - 1.0).abs() < 1e-9, "{at50} vs {expected}");
        // Without a gauge record there is no gauge modulus.
        let none = super::UcsResult {
            gauge_strain: Vec::new(),
            ..result
        };
        assert!(none.secant_at(0.1).is_nan());
    }

    #[test]
    fn the_secant_moves_less_than_the_tangent_when_a_late_peak_moves() {
        // Linear at 7 GPa to 16 MPa, then yielding at 2 GPa: the peak read at 31 or at 37 MPa
        // (the two peaks of the module note's specimen). The secant is the branch's mean
        // compliance to 50% of the peak, so it moves less than the local slope there: 7 GPa at
        // 31 MPa, 18.5 MPa / (16/7 + 2.5/2) mm/m = 5.23 GPa at 37 MPa.
        let y = [16e6 / 7e9, 16e6];
        let curve = polyline(&[[0.0, 0.0], y, [y[0] + 21e6 / 2e9, 37e6]], 200);
        let (t31, s31) = moduli(&curve, 31e6);
        let (t37, s37) = moduli(&curve, 37e6);
        assert!((s31 / 7e9 - 1.0).abs() < 1e-9, "secant {s31}");
        let s = 18.5e6 / (16e6 / 7e9 + 2.5e6 / 2e9);
        assert!((s37 / s - 1.0).abs() < 1e-9, "secant {s37} vs {s}");
        assert!(
            (s31 / s37).ln() < 0.7 * (t31 / t37).ln(),
            "secant {s31} vs {s37}, tangent {t31} vs {t37}"
        );
    }

    #[test]
    fn a_branch_that_never_leaves_zero_strain_has_no_modulus() {
        let curve = vec![[0.0, 0.0], [0.0, 1e6], [0.0, 2e6]];
        let (t, s) = moduli(&curve, 2e6);
        assert!(t.is_nan() && s.is_nan(), "{t} {s}");
    }
}
