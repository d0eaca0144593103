//! Why a calibration missed a target, read off the search's own local response surface.
//!
//! A rock-level calibration fits a few parameters to six group means, so some targets can be
//! missed. The search records, for every fitted target, the slopes `d ln(target) / d ln(p)` of
//! a linear surface fitted over the points it evaluated near its end, and the scatter of those
//! points about it (`calibrate::SearchPrecision`). On that surface a missed target is one of:
//! - **noise**: it is off by less than twice the scatter between nearby points, so no step the
//!   search can take resolves it on its specimens;
//! - **insensitive**: no searched parameter moves it: the smallest step (in the logs) that
//!   closes the gap alone takes a parameter more than ten times up or down;
//! - **in conflict**: bringing it to its tolerance edge at the least cost to the others (a
//!   least-squares step under that one constraint) pushes another target out of its tolerance
//!   or further out: the fit is their compromise, and the parameters searched cannot give both;
//! - **reachable**: that step keeps every other target within its tolerance or no further
//!   out, so the search stopped before it got there.
//!
//! Everything is in logs, as the calibration's objective is: a residual is `ln(achieved /
//! target)`, a tolerance edge `ln(1 +- tolerance / target)`.

use crate::report::model::Calibration;
use nalgebra::{DMatrix, DVector};

/// A miss is within the noise when it is at most this many times the scatter between nearby
/// points about the surface (about a 95% band).
const NOISE_MULTIPLE: f64 = 2.0;

/// A target is insensitive when the smallest step (in the logs) that closes it alone takes a
/// parameter more than this factor up or down.
const INSENSITIVE_FACTOR: f64 = 10.0;

/// A target counts as pushed further out when its log residual grows by more than this (1%)
/// and by more than `NOISE_MULTIPLE` times its own scatter about the surface (a smaller
/// growth is not resolved by the surface).
const WORSE_BY: f64 = 0.01;

/// What keeps one missed target from its tolerance.
#[derive(Clone, Debug, PartialEq)]
pub enum Miss {
    /// Off by `miss` (log) with nearby points scattering by `noise` (SD of the log).
    Noise { miss: f64, noise: f64 },
    /// The largest slope is `slope`, on parameter `parameter`; the smallest step (in the logs)
    /// that closes the gap alone moves that parameter `factor` times up or down.
    /// `stiffness_held`: the target is a modulus and no stiffness was searched.
    Insensitive {
        slope: f64,
        parameter: usize,
        factor: f64,
        stiffness_held: bool,
    },
    /// The least-cost step to the tolerance edge (log change of each parameter) pushes the
    /// targets `worsened` out: (target index, log residual before, after), worst first.
    Conflict {
        step: Vec<f64>,
        worsened: Vec<(usize, f64, f64)>,
    },
    /// That step keeps every other target within its tolerance or no further out.
    Reachable { step: Vec<f64> },
}

/// A fitted target on the search's response surface.
struct OnSurface<'a> {
    /// Its index in `Calibration::targets`.
    index: usize,
    /// `ln(achieved / target)`.
    r: f64,
    /// Its tolerance relative to the target.
    tol: f64,
    /// `d ln(target) / d ln(parameter)`, in parameter order.
    slopes: &'a [f64],
}

impl OnSurface<'_> {
    /// The log residuals of its tolerance edges, low and high.
    fn edges(&self) -> (f64, f64) {
        ((1.0 - self.tol).ln(), (1.0 + self.tol).ln())
    }

    /// Its log residual after the log step `d` of the parameters.
    fn after(&self, d: &[f64]) -> f64 {
        self.r + self.slopes.iter().zip(d).map(|(a, b)| a * b).sum::<f64>()
    }
}

/// The diagnosis of each of `c.targets` (`None` for a target hit, or one with no surface).
pub fn diagnose(c: &Calibration) -> Vec<Option<Miss>> {
    let n = c.parameters.len();
    let on: Vec<OnSurface> = c
        .targets
        .iter()
        .enumerate()
        .filter_map(|(index, t)| {
            let slopes = t.slopes.as_deref().filter(|s| s.len() == n)?;
            let ok = t.target > 0.0 && t.achieved > 0.0 && t.tolerance >= 0.0;
            let tol = t.tolerance / t.target;
            (ok && tol < 1.0 && slopes.iter().all(|v| v.is_finite())).then(|| OnSurface {
                index,
                r: (t.achieved / t.target).ln(),
                tol,
                slopes,
            })
        })
        .collect();
    let stiffness_searched = c
        .parameters
        .iter()
        .any(|p| p.unit == "GPa" || p.unit == "GPa/m");
    c.targets
        .iter()
        .enumerate()
        .map(|(k, t)| {
            if t.hit {
                return None;
            }
            let me = on.iter().find(|o| o.index == k)?;
            let (r, s) = (me.r, me.slopes);
            let (low, high) = me.edges();
            let edge = if r > 0.0 { high } else { low };
            if let Some(noise) = t.noise.filter(|v| v.is_finite()) {
                if r.abs() <= NOISE_MULTIPLE * noise {
                    return Some(Miss::Noise { miss: r, noise });
                }
            }
            // The smallest step that closes the gap alone, `s (edge - r) / |s|^2`, moves the
            // parameter of the largest slope the most.
            let norm2: f64 = s.iter().map(|v| v * v).sum();
            let (parameter, slope) = s
                .iter()
                .copied()
                .enumerate()
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
            let alone = if norm2 > 0.0 {
                (edge - r).abs() * slope.abs() / norm2
            } else {
                f64::INFINITY
            };
            if alone > INSENSITIVE_FACTOR.ln() {
                return Some(Miss::Insensitive {
                    slope,
                    parameter,
                    factor: alone.exp(),
                    stiffness_held: t.unit == "GPa" && !stiffness_searched,
                });
            }
            let others: Vec<&OnSurface> = on.iter().filter(|o| o.index != k).collect();
            // The smallest step is the fallback should the system be singular (it is not
            // while `s` is not zero, which `alone` being finite guarantees).
            let step = least_cost_step(s, edge - r, &others)
                .unwrap_or_else(|| s.iter().map(|v| v * (edge - r) / norm2).collect());
            let mut worsened: Vec<(usize, f64, f64)> = others
                .iter()
                .filter_map(|o| {
                    let after = o.after(&step);
                    let (low, high) = o.edges();
                    let resolved = c.targets[o.index]
                        .noise
                        .filter(|v| v.is_finite())
                        .map_or(WORSE_BY, |v| WORSE_BY.max(NOISE_MULTIPLE * v));
                    let out = after > high || after < low;
                    (out && after.abs() > o.r.abs() + resolved).then_some((o.index, o.r, after))
                })
                .collect();
            worsened.sort_by(|a, b| (b.2.abs() - b.1.abs()).total_cmp(&(a.2.abs() - a.1.abs())));
            Some(if worsened.is_empty() {
                Miss::Reachable { step }
            } else {
                Miss::Conflict { step, worsened }
            })
        })
        .collect()
}

/// The step `d` (log parameters) that moves the target of slopes `s` by `gap` while moving
/// the `others` the least in the sum of their squared log residuals: the stationary point of
/// `sum (r_j + s_j . d)^2 + 2 lambda (s . d - gap)`, a system of `n + 1` equations. A tiny
/// ridge keeps it solvable when the others do not determine every direction; `None` if it is
/// singular all the same.
fn least_cost_step(s: &[f64], gap: f64, others: &[&OnSurface]) -> Option<Vec<f64>> {
    let n = s.len();
    let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
    let mut rhs = DVector::<f64>::zeros(n + 1);
    for o in others {
        for a in 0..n {
            for b in 0..n {
                m[(a, b)] += o.slopes[a] * o.slopes[b];
            }
            rhs[a] -= o.slopes[a] * o.r;
        }
    }
    let scale = (0..n).map(|a| m[(a, a)]).fold(0.0, f64::max).max(1.0);
    for a in 0..n {
        m[(a, a)] += 1e-9 * scale;
        m[(a, n)] = s[a];
        m[(n, a)] = s[a];
    }
    rhs[n] = gap;
    let x = m.lu().solve(&rhs)?;
    Some(x.rows(0, n).iter().copied().collect())
}

/// A log residual as a signed percentage.
fn pct(r: f64) -> String {
    format!("{:+.1}%", 100.0 * r.exp_m1())
}

/// A log step of the parameters as "name x factor" for those it moves by more than 0.5%,
/// with a warning when it leaves the region the surface was fitted over.
fn moves(c: &Calibration, step: &[f64]) -> String {
    let far = step.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    let beyond = match c.surface_radius {
        Some(radius) if far > radius => {
            format!(" (beyond the exp(+-{radius}) the surface was fitted over: an extrapolation)")
        }
        _ => String::new(),
    };
    let parts: Vec<String> = c
        .parameters
        .iter()
        .zip(step)
        .filter(|(_, d)| d.abs() > 0.005)
        .map(|(p, d)| format!("{} x{:.2}", p.name, d.exp()))
        .collect();
    if parts.is_empty() {
        format!("no parameter moved{beyond}")
    } else {
        parts.join(", ") + &beyond
    }
}

/// Fills every missed target's `why` from [`diagnose`] (a target with no surface gets a
/// sentence saying so); a hit target gets none.
/// How many times the specimens per evaluation would shrink a scatter `noise` (SD of the
/// log), falling as one over the root of their number, below a miss `miss` (log) divided by
/// [`NOISE_MULTIPLE`]: the multiple, rounded up to a whole number.
fn specimens_to_resolve(miss: f64, noise: f64) -> u64 {
    (NOISE_MULTIPLE * noise / miss.abs()).powi(2).ceil() as u64
}

pub fn explain(c: &mut Calibration) {
    let found = diagnose(c);
    let words: Vec<Option<String>> = found
        .iter()
        .zip(&c.targets)
        .map(|(d, t)| {
            if t.hit {
                return None;
            }
            if t.reported_only {
                return Some(
                    "Not fitted: the search fitted the peaks alone (calibration.fit_moduli = \
                     false) and moved no stiffness, so this is the start point's stiffnesses' \
                     miss, not the search's."
                        .to_string(),
                );
            }
            Some(match d {
                None => "Not diagnosed: the calibration recorded no response surface for it \
                         (a file written before session 32, a two-stage search, or too few \
                         points near the best)."
                    .to_string(),
                Some(Miss::Noise { miss, noise }) => format!(
                    "Within the search's noise: the points near the best scatter by {:.1}% \
                     about its response surface and the miss ({}) is under {NOISE_MULTIPLE} \
                     times that, so no step resolves it on these specimens. If that scatter \
                     fell as one over the root of their number, about {} times as many \
                     specimens per evaluation would put this miss outside {NOISE_MULTIPLE} \
                     times it.",
                    100.0 * noise,
                    pct(*miss),
                    specimens_to_resolve(*miss, *noise)
                ),
                Some(Miss::Insensitive {
                    slope,
                    parameter,
                    factor,
                    stiffness_held,
                }) => format!(
                    "No searched parameter moves it: its largest slope is {slope:.3} (d ln / d \
                     ln {}), so the smallest step (in the logs) to its tolerance would take \
                     that parameter {} times up or down.{}",
                    c.parameters[*parameter].name,
                    if *factor > 1e3 {
                        "over a thousand".to_string()
                    } else {
                        format!("{factor:.0}")
                    },
                    if *stiffness_held {
                        " It is a modulus and every stiffness was held (none is searched)."
                    } else {
                        ""
                    }
                ),
                Some(Miss::Conflict { step, worsened }) => format!(
                    "In conflict: on the search's response surface, the least-cost step to its \
                     tolerance ({}) moves {}. The calibrated point is their least-squares \
                     compromise: the parameters searched cannot satisfy them together.",
                    moves(c, step),
                    worsened
                        .iter()
                        .map(|&(j, a, b)| format!(
                            "{} from {} to {}",
                            c.targets[j].name,
                            pct(a),
                            pct(b)
                        ))
                        .collect::<Vec<_>>()
                        .join(" and ")
                ),
                Some(Miss::Reachable { step }) => format!(
                    "Reachable on the search's response surface: {} would bring it within \
                     tolerance and push no other target out of its own or further out; the \
                     search stopped before (see its stop above).",
                    moves(c, step)
                ),
            })
        })
        .collect();
    for (t, w) in c.targets.iter_mut().zip(words) {
        t.why = w;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::model::{CalibratedParameter, CalibrationTarget};

    fn param(name: &str, unit: &str) -> CalibratedParameter {
        CalibratedParameter {
            name: name.into(),
            unit: unit.into(),
            initial: 1.0,
            calibrated: 1.0,
            search_se: None,
            lower: None,
            upper: None,
        }
    }

    /// A target at `achieved / target = ratio`, tolerance 5%, on the surface with `slopes`.
    fn target(name: &str, unit: &str, ratio: f64, slopes: &[f64], noise: f64) -> CalibrationTarget {
        CalibrationTarget {
            name: name.into(),
            unit: unit.into(),
            target: 10.0,
            achieved: 10.0 * ratio,
            tolerance: 0.5,
            hit: (ratio - 1.0).abs() <= 0.05,
            reported_only: false,
            slopes: Some(slopes.to_vec()),
            noise: Some(noise),
            why: None,
        }
    }

    fn calibration(targets: Vec<CalibrationTarget>) -> Calibration {
        Calibration {
            method: String::new(),
            parameters: vec![param("a", "MPa"), param("b", "MPa")],
            targets,
            iterations: Vec::new(),
            surface_radius: Some(1.0),
        }
    }

    /// Two targets pulled apart by the same parameter (one 20% high, one 20% low, each
    /// rising with `a`), a third on `b` alone and hit: each of the pair is in conflict with
    /// the other, and the least-cost step moves `a` alone.
    #[test]
    fn a_planted_conflict_is_found_and_named() {
        let c = calibration(vec![
            target("X", "MPa", 1.2, &[1.0, 0.0], 0.01),
            target("Y", "MPa", 0.8, &[1.0, 0.0], 0.01),
            target("Z", "MPa", 1.0, &[0.0, 1.0], 0.01),
        ]);
        let d = diagnose(&c);
        let Some(Miss::Conflict { step, worsened }) = &d[0] else {
            panic!("{d:?}")
        };
        // X to its edge, ln(1.05) - ln(1.2), by `a` alone (Z's row pins `b`).
        assert!((step[0] - (1.05f64 / 1.2).ln()).abs() < 1e-6, "{step:?}");
        assert!(step[1].abs() < 1e-6, "{step:?}");
        assert_eq!(worsened.len(), 1);
        assert_eq!(worsened[0].0, 1, "Y is the one pushed out");
        assert!((worsened[0].2 - (0.8f64 * 1.05 / 1.2).ln()).abs() < 1e-6);
        assert!(matches!(d[1], Some(Miss::Conflict { .. })));
        assert_eq!(d[2], None, "a hit target is not diagnosed");
        // Y pushed out by less than twice its own scatter about the surface is not named:
        // the surface does not resolve that growth.
        let mut noisy = c.clone();
        noisy.targets[1].noise = Some(0.5 * (1.2f64 / 1.05).ln() + 1e-6);
        noisy.targets[1].achieved = 10.0 * 0.5; // outside the noise band itself
        assert!(matches!(diagnose(&noisy)[0], Some(Miss::Reachable { .. })));
    }

    /// The same miss with the other target on its own parameter: nothing is in the way, so
    /// the miss is reachable, by `a` alone; and the words say so.
    #[test]
    fn a_miss_nothing_opposes_is_reachable() {
        let mut c = calibration(vec![
            target("X", "MPa", 1.2, &[1.0, 0.0], 0.01),
            target("Y", "MPa", 1.0, &[0.0, 1.0], 0.01),
        ]);
        let d = diagnose(&c);
        let Some(Miss::Reachable { step }) = &d[0] else {
            panic!("{d:?}")
        };
        assert!((step[0] - (1.05f64 / 1.2).ln()).abs() < 1e-6, "{step:?}");
        assert!(step[1].abs() < 1e-6, "{step:?}");
        explain(&mut c);
        let why = c.targets[0].why.as_deref().unwrap();
        assert!(
            why.starts_with("Reachable") && why.contains("a x0.88"),
            "{why}"
        );
        assert_eq!(c.targets[1].why, None);
    }

    /// A modulus no strength moves: insensitive, and the held stiffnesses are named; with a
    /// stiffness among the parameters they are not.
    #[test]
    fn a_target_no_parameter_moves_is_insensitive() {
        let mut c = calibration(vec![
            target("E parallel", "GPa", 1.6, &[0.01, -0.02], 0.01),
            target("Y", "MPa", 1.0, &[1.0, 0.0], 0.01),
        ]);
        let Some(Miss::Insensitive {
            parameter,
            factor,
            stiffness_held,
            ..
        }) = diagnose(&c)[0].clone()
        else {
            panic!()
        };
        assert_eq!(parameter, 1);
        // The minimal-norm step s d / |s|^2 moves `b` by d 0.02 / 0.0005 in the log.
        let expect = ((1.6f64 / 1.05).ln() * 0.02 / (0.01f64.powi(2) + 0.02f64.powi(2))).exp();
        assert!((factor / expect - 1.0).abs() < 1e-9, "{factor} {expect}");
        assert!(stiffness_held);
        c.parameters[0].unit = "GPa".into();
        let Some(Miss::Insensitive { stiffness_held, .. }) = diagnose(&c)[0].clone() else {
            panic!()
        };
        assert!(!stiffness_held);
    }

    /// A miss within twice the scatter of nearby points is noise; just outside it, not.
    #[test]
    fn a_miss_inside_the_scatter_is_noise_and_outside_it_is_not() {
        let r = 1.2f64.ln();
        let c = calibration(vec![target("X", "kN", 1.2, &[1.0, 0.0], r / 2.0 + 1e-9)]);
        assert!(matches!(diagnose(&c)[0], Some(Miss::Noise { .. })));
        let c = calibration(vec![target("X", "kN", 1.2, &[1.0, 0.0], r / 2.0 - 1e-6)]);
        assert!(matches!(diagnose(&c)[0], Some(Miss::Reachable { .. })));
        // Scattering by the miss itself, four times the specimens would halve the scatter to
        // half the miss: the miss would then lie at twice it.
        let mut c = calibration(vec![target("X", "kN", 1.2, &[1.0, 0.0], r)]);
        explain(&mut c);
        let why = c.targets[0].why.as_deref().unwrap();
        assert!(why.contains("about 4 times as many specimens"), "{why}");
        assert_eq!(specimens_to_resolve(-0.5, 0.75), 9);
    }

    /// No surface, no diagnosis, and the words say that rather than guess.
    #[test]
    fn a_target_without_a_surface_is_not_diagnosed() {
        let mut t = target("X", "MPa", 1.2, &[1.0, 0.0], 0.01);
        t.slopes = None;
        let mut c = calibration(vec![t]);
        assert_eq!(diagnose(&c), vec![None]);
        explain(&mut c);
        assert!(c.targets[0]
            .why
            .as_deref()
            .unwrap()
            .starts_with("Not diagnosed"));
        // A target the search did not fit is said to be so, whatever its surface.
        let mut t = target("E", "GPa", 1.6, &[1.0, 0.0], 0.01);
        t.reported_only = true;
        let mut c = calibration(vec![t]);
        explain(&mut c);
        assert!(c.targets[0]
            .why
            .as_deref()
            .unwrap()
            .starts_with("Not fitted"));
    }
}
