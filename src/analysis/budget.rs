//! Where a prediction's misfit comes from: the R2 budget of a prediction that gives each
//! specimen a simulated twin, and tests of what differs between the lab and the simulation
//! within each orientation.
//!
//! **The budget.** With lab values y_i, simulated twins s_i and the orientation groups g, the
//! residual of every specimen splits into three parts,
//! `y_i - s_i = (y_i - ybar_g) + (ybar_g - sbar_g) + (sbar_g - s_i)`:
//! the lab's own scatter about its group mean, the group bias of the simulation (what a
//! calibration can change) and the twins' scatter about theirs (packing noise: each twin is
//! one draw of the model). Squared and summed, the first two cross terms vanish (deviations
//! from a group mean sum to zero), so
//! `SS_res = SS_lab + SS_bias + SS_twins + SS_cross`, with
//! `SS_cross = -2 sum (y_i - ybar_g)(s_i - sbar_g)`: the chance correlation of the twins with
//! the lab within a group, which averages to zero over the ways of pairing a group's twins
//! with its specimens. From it:
//! - `r2_ceiling = 1 - SS_lab / SS_tot`: no prediction that gives every specimen of an
//!   orientation the same value can do better (the lab's scatter within an orientation is
//!   not predictable from the orientation);
//! - `r2_group_means = 1 - (SS_lab + SS_bias) / SS_tot`: the R2 when every specimen is
//!   predicted by the mean of its orientation's twins (the model's expected value estimated
//!   from those twins: their scatter averaged out);
//! - `r2_unpaired = 1 - (SS_res - SS_cross) / SS_tot`: the mean R2 over every pairing of a
//!   group's twins with its specimens (the realized R2 minus its luck of pairing).
//!
//! **The tests**, within each orientation with at least two specimens, on the logarithms
//! (strengths and forces are positive and scatter in proportion to their size, so the log
//! makes both tests scale free; the SD of a log is about the coefficient of variation):
//! Welch's t test of the means of ln(lab) and ln(sim) (is the simulation biased?) and the F
//! test of their variances (do the twins scatter as the lab does?), both two-sided. The
//! tests of one budget (two per orientation) are one family, held at a family-wise error
//! rate of [`ALPHA`] by Holm's step-down rule, so data with no effect give no finding in at
//! least 95% of cases however many orientations there are.

use serde::{Deserialize, Serialize};

use crate::analysis::dist::{f_two_sided_p, t_two_sided_p, welch_df};
use crate::analysis::stats::{self, StatsError};
use crate::data::Orientation;

/// A value that is NaN or infinite when it cannot be computed (an orientation with one
/// specimen has no SD and no test) is written as JSON `null` and read back as NaN: JSON has no
/// NaN, and `summary.json` must read back (`check` reads it).
mod finite_or_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// Family-wise significance level of the tests of one budget.
pub const ALPHA: f64 = 0.05;

/// Lab against simulation within one orientation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupComparison {
    pub orientation: Orientation,
    /// Specimens (each with its twin).
    pub n: usize,
    /// Arithmetic means and sample SDs in the unit of the values.
    pub lab_mean: f64,
    #[serde(with = "finite_or_null")]
    pub lab_sd: f64,
    pub sim_mean: f64,
    #[serde(with = "finite_or_null")]
    pub sim_sd: f64,
    /// Ratio of the geometric means, sim / lab.
    pub mean_ratio: f64,
    /// Two-sided p of Welch's t test of the log means (NaN when untestable).
    #[serde(with = "finite_or_null")]
    pub mean_p: f64,
    /// Ratio of the SDs of the logs, sim / lab (about the ratio of the coefficients of
    /// variation).
    #[serde(with = "finite_or_null")]
    pub scatter_ratio: f64,
    /// Two-sided p of the F test of the log variances (NaN when untestable).
    #[serde(with = "finite_or_null")]
    pub scatter_p: f64,
    /// The mean differs at the family-wise level (Holm).
    pub mean_differs: bool,
    /// The scatter differs at the family-wise level (Holm).
    pub scatter_differs: bool,
}

/// The test nearest to a finding ([`R2Budget::closest`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Closest {
    pub orientation: Orientation,
    /// "mean" or "scatter".
    pub what: &'static str,
    /// Its ratio, simulated / lab.
    pub ratio: f64,
    pub p: f64,
    /// What Holm's rule asks of the smallest p: ALPHA / tests.
    pub threshold: f64,
    /// Testable tests in the family.
    pub tests: usize,
}

/// The R2 budget of one set of paired values (see the module text).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct R2Budget {
    pub n: usize,
    /// Sum of squares of the lab values about their mean.
    pub ss_total: f64,
    /// Sum of squared residuals, lab - sim.
    pub ss_residual: f64,
    /// The lab's scatter within its orientations.
    pub ss_lab_scatter: f64,
    /// The simulation's bias of the orientation means, n_g (sbar_g - ybar_g)^2 summed.
    pub ss_group_bias: f64,
    /// The twins' scatter within their orientations.
    pub ss_sim_scatter: f64,
    /// The chance correlation term (negative when the twins happen to follow the lab).
    pub ss_cross: f64,
    /// R2 about the 1:1 line (as `Stats::r2`).
    pub r2: f64,
    pub r2_ceiling: f64,
    pub r2_group_means: f64,
    pub r2_unpaired: f64,
    /// Per orientation, parallel first; only orientations present.
    pub groups: Vec<GroupComparison>,
}

/// Arithmetic mean (`stats::mean`); the values are checked finite before.
fn mean(v: &[f64]) -> f64 {
    stats::mean(v).unwrap_or(f64::NAN)
}

/// Sample variance (`stats::sample_sd` squared); NaN below two values.
fn var(v: &[f64]) -> f64 {
    stats::sample_sd(v).map_or(f64::NAN, |s| s * s)
}

fn compare(orientation: Orientation, lab: &[f64], sim: &[f64]) -> GroupComparison {
    let n = lab.len();
    let (ll, ls): (Vec<f64>, Vec<f64>) = (
        lab.iter().map(|x| x.ln()).collect(),
        sim.iter().map(|x| x.ln()).collect(),
    );
    let (vl, vs) = (var(&ll), var(&ls));
    let (mean_p, scatter_p) = if n >= 2 && vl > 0.0 && vs > 0.0 {
        let (ml, ms) = (vl / n as f64, vs / n as f64);
        let t = (mean(&ls) - mean(&ll)) / (ml + ms).sqrt();
        let d = (n - 1) as f64;
        (
            t_two_sided_p(t, welch_df(ml, n, ms, n)),
            f_two_sided_p(vs / vl, d, d),
        )
    } else {
        (f64::NAN, f64::NAN)
    };
    GroupComparison {
        orientation,
        n,
        lab_mean: mean(lab),
        lab_sd: var(lab).sqrt(),
        sim_mean: mean(sim),
        sim_sd: var(sim).sqrt(),
        mean_ratio: (mean(&ls) - mean(&ll)).exp(),
        mean_p,
        scatter_ratio: (vs / vl).sqrt(),
        scatter_p,
        mean_differs: false,
        scatter_differs: false,
    }
}

/// Holm's step-down rule at family-wise level `alpha`: which of `p` are rejected (NaN: never).
pub fn holm(p: &[f64], alpha: f64) -> Vec<bool> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| p[i].is_finite()).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let m = order.len();
    let mut out = vec![false; p.len()];
    for (k, &i) in order.iter().enumerate() {
        if p[i] <= alpha / (m - k) as f64 {
            out[i] = true;
        } else {
            break;
        }
    }
    out
}

impl R2Budget {
    /// The budget of `(orientation, lab, sim)` triples: at least two, all finite and
    /// positive, the lab values not all equal.
    pub fn compute(rows: &[(Orientation, f64, f64)]) -> Result<R2Budget, StatsError> {
        if rows.len() < 2 {
            return Err(StatsError::TooFew {
                n: rows.len(),
                min: 2,
            });
        }
        for (index, r) in rows.iter().enumerate() {
            if !(r.1.is_finite() && r.1 > 0.0) {
                return Err(StatsError::NotPositive { what: "lab", index });
            }
            if !(r.2.is_finite() && r.2 > 0.0) {
                return Err(StatsError::NotPositive { what: "sim", index });
            }
        }
        let lab: Vec<f64> = rows.iter().map(|r| r.1).collect();
        let ybar = mean(&lab);
        let ss_total: f64 = lab.iter().map(|y| (y - ybar).powi(2)).sum();
        if ss_total == 0.0 {
            return Err(StatsError::ZeroVariance { what: "lab" });
        }
        let ss_residual: f64 = rows.iter().map(|r| (r.1 - r.2).powi(2)).sum();
        let (mut ss_lab, mut ss_bias, mut ss_sim, mut ss_cross) = (0.0, 0.0, 0.0, 0.0);
        let mut groups = Vec::new();
        for o in Orientation::ALL {
            let (y, s): (Vec<f64>, Vec<f64>) =
                rows.iter().filter(|r| r.0 == o).map(|r| (r.1, r.2)).unzip();
            if y.is_empty() {
                continue;
            }
            let (my, ms) = (mean(&y), mean(&s));
            ss_lab += y.iter().map(|v| (v - my).powi(2)).sum::<f64>();
            ss_sim += s.iter().map(|v| (v - ms).powi(2)).sum::<f64>();
            ss_bias += y.len() as f64 * (ms - my).powi(2);
            ss_cross -= 2.0
                * y.iter()
                    .zip(&s)
                    .map(|(a, b)| (a - my) * (b - ms))
                    .sum::<f64>();
            groups.push(compare(o, &y, &s));
        }
        let p: Vec<f64> = groups
            .iter()
            .flat_map(|g| [g.mean_p, g.scatter_p])
            .collect();
        let rejected = holm(&p, ALPHA);
        for (k, g) in groups.iter_mut().enumerate() {
            g.mean_differs = rejected[2 * k];
            g.scatter_differs = rejected[2 * k + 1];
        }
        Ok(R2Budget {
            n: rows.len(),
            ss_total,
            ss_residual,
            ss_lab_scatter: ss_lab,
            ss_group_bias: ss_bias,
            ss_sim_scatter: ss_sim,
            ss_cross,
            r2: 1.0 - ss_residual / ss_total,
            r2_ceiling: 1.0 - ss_lab / ss_total,
            r2_group_means: 1.0 - (ss_lab + ss_bias) / ss_total,
            r2_unpaired: 1.0 - (ss_residual - ss_cross) / ss_total,
            groups,
        })
    }

    /// The test nearest to rejection when none is rejected: the smallest p with Holm's
    /// threshold for it; `None` when something was rejected or nothing is testable.
    pub fn closest(&self) -> Option<Closest> {
        if self
            .groups
            .iter()
            .any(|g| g.mean_differs || g.scatter_differs)
        {
            return None;
        }
        let tests = self
            .groups
            .iter()
            .flat_map(|g| [g.mean_p, g.scatter_p])
            .filter(|p| p.is_finite())
            .count();
        self.groups
            .iter()
            .flat_map(|g| {
                [
                    (g, "mean", g.mean_ratio, g.mean_p),
                    (g, "scatter", g.scatter_ratio, g.scatter_p),
                ]
            })
            .filter(|t| t.3.is_finite())
            .min_by(|a, b| a.3.total_cmp(&b.3))
            .map(|(g, what, ratio, p)| Closest {
                orientation: g.orientation,
                what,
                ratio,
                p,
                threshold: ALPHA / tests as f64,
                tests,
            })
    }

    /// Sentences naming what differs, for `quantity` (e.g. "UCS") in `unit`; empty when the
    /// tests find nothing.
    pub fn findings(&self, quantity: &str, unit: &str, digits: usize) -> Vec<String> {
        let mut out = Vec::new();
        for g in &self.groups {
            let o = g.orientation.as_str();
            if g.mean_differs {
                out.push(format!(
                    "{quantity} {o}: the simulation is biased, {} of the lab's level (geometric \
                     means; mean {:.d$} {unit} simulated against {:.d$} {unit}, Welch p = {}, n \
                     = {}).",
                    percent_of(g.mean_ratio),
                    g.sim_mean,
                    g.lab_mean,
                    p_text(g.mean_p),
                    g.n,
                    d = digits
                ));
            }
            if g.scatter_differs {
                out.push(format!(
                    "{quantity} {o}: the twins scatter {:.1} times as much as the lab specimens \
                     (SD of the logs, F test p = {}, n = {}).",
                    g.scatter_ratio,
                    p_text(g.scatter_p),
                    g.n
                ));
            }
        }
        out
    }
}

fn percent_of(ratio: f64) -> String {
    format!("{:.0}%", 100.0 * ratio)
}

/// A p-value in words: four decimals, or "< 0.0001".
pub fn p_text(p: f64) -> String {
    if !p.is_finite() {
        "not testable".into()
    } else if p < 1e-4 {
        "< 0.0001".into()
    } else {
        format!("{p:.4}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use Orientation::{Parallel as Par, Perpendicular as Perp};

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn the_budget_adds_up_and_matches_a_hand_computed_case() {
        // Parallel: lab 2, 4; twins 3, 7. Perpendicular: lab 10, 12, 14; twins 9, 9, 15.
        let rows = [
            (Par, 2.0, 3.0),
            (Par, 4.0, 7.0),
            (Perp, 10.0, 9.0),
            (Perp, 12.0, 9.0),
            (Perp, 14.0, 15.0),
        ];
        let b = R2Budget::compute(&rows).unwrap();
        // Lab mean 8.4: SS_tot = 6.4^2 + 4.4^2 + 1.6^2 + 3.6^2 + 5.6^2 = 107.2.
        assert!(close(b.ss_total, 107.2, 1e-12));
        // Residuals -1, -3, 1, 3, -1: 21.
        assert!(close(b.ss_residual, 21.0, 1e-12));
        // Lab within: 2 + 8 = 10; twins within: 8 + 24 = 32;
        // bias: 2 (5 - 3)^2 + 3 (11 - 12)^2 = 11.
        assert!(close(b.ss_lab_scatter, 10.0, 1e-12));
        assert!(close(b.ss_sim_scatter, 32.0, 1e-12));
        assert!(close(b.ss_group_bias, 11.0, 1e-12));
        // Cross: -2 [(-1)(-2) + (1)(2) + (-2)(-2) + 0 + (2)(4)] = -32.
        assert!(close(b.ss_cross, -32.0, 1e-12));
        assert!(close(
            b.ss_lab_scatter + b.ss_group_bias + b.ss_sim_scatter + b.ss_cross,
            b.ss_residual,
            1e-12
        ));
        assert!(close(b.r2, 1.0 - 21.0 / 107.2, 1e-12));
        assert!(close(b.r2_ceiling, 1.0 - 10.0 / 107.2, 1e-12));
        assert!(close(b.r2_group_means, 1.0 - 21.0 / 107.2, 1e-12));
        assert!(close(b.r2_unpaired, 1.0 - 53.0 / 107.2, 1e-12));
        assert_eq!(b.groups.len(), 2);
        assert_eq!(b.groups[0].orientation, Par);
        assert!(close(b.groups[0].mean_ratio, (21.0f64 / 8.0).sqrt(), 1e-12));
    }

    #[test]
    fn the_unpaired_r2_is_the_mean_over_every_pairing_within_a_group() {
        let rows = [
            (Par, 5.0, 6.1),
            (Par, 6.5, 4.0),
            (Par, 7.0, 9.5),
            (Perp, 12.0, 10.0),
            (Perp, 15.0, 17.5),
        ];
        let b = R2Budget::compute(&rows).unwrap();
        // Every permutation of the parallel twins (6) times those of the perpendicular (2).
        let par_twins = [6.1, 4.0, 9.5];
        let perms = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        let mut sum = 0.0;
        let mut count = 0;
        for p in perms {
            for q in [[10.0, 17.5], [17.5, 10.0]] {
                let r = [
                    (Par, 5.0, par_twins[p[0]]),
                    (Par, 6.5, par_twins[p[1]]),
                    (Par, 7.0, par_twins[p[2]]),
                    (Perp, 12.0, q[0]),
                    (Perp, 15.0, q[1]),
                ];
                sum += R2Budget::compute(&r).unwrap().r2;
                count += 1;
            }
        }
        assert!(close(b.r2_unpaired, sum / count as f64, 1e-12));
    }

    #[test]
    fn bad_values_are_errors_naming_the_row() {
        let e = R2Budget::compute(&[(Par, 1.0, 2.0), (Par, 3.0, -1.0)]).unwrap_err();
        assert_eq!(
            e,
            StatsError::NotPositive {
                what: "sim",
                index: 1
            }
        );
        let e = R2Budget::compute(&[(Par, f64::NAN, 2.0), (Par, 3.0, 1.0)]).unwrap_err();
        assert_eq!(
            e,
            StatsError::NotPositive {
                what: "lab",
                index: 0
            }
        );
        let e = R2Budget::compute(&[(Par, 3.0, 2.0), (Perp, 3.0, 1.0)]).unwrap_err();
        assert_eq!(e, StatsError::ZeroVariance { what: "lab" });
        assert!(R2Budget::compute(&[(Par, 3.0, 2.0)]).is_err());
    }

    /// An orientation with one specimen has no SD and no test: the budget still adds up, its
    /// untestable values are null in JSON and the budget reads back (as `check` reads
    /// summary.json).
    #[test]
    fn a_single_specimen_orientation_is_untestable_and_round_trips_through_json() {
        let rows = [(Par, 2.0, 3.0), (Perp, 10.0, 9.0), (Perp, 12.0, 13.5)];
        let b = R2Budget::compute(&rows).unwrap();
        assert!(b.groups[0].mean_p.is_nan() && b.groups[0].lab_sd.is_nan());
        assert!(!b.groups[0].mean_differs && !b.groups[0].scatter_differs);
        assert!(b.groups[1].mean_p.is_finite());
        let json = serde_json::to_string(&b).unwrap();
        assert!(json.contains("\"lab_sd\":null") && json.contains("\"scatter_p\":null"));
        let back: R2Budget = serde_json::from_str(&json).unwrap();
        assert!(back.groups[0].mean_p.is_nan());
        assert_eq!(back.groups[1], b.groups[1]);
        assert_eq!(back.ss_residual, b.ss_residual);
    }

    #[test]
    fn holm_steps_down_and_stops_at_the_first_retained() {
        // m = 4: thresholds 0.0125, 0.0167, 0.025, 0.05.
        assert_eq!(
            holm(&[0.04, 0.001, 0.016, 0.03], 0.05),
            [false, true, true, false]
        );
        assert_eq!(holm(&[0.01, 0.02, f64::NAN], 0.05), [true, true, false]);
        assert_eq!(holm(&[0.2, 0.3], 0.05), [false, false]);
    }

    /// A lognormal draw: exp(mu + sigma z), z standard normal by Box-Muller.
    fn lognormal(rng: &mut ChaCha8Rng, median: f64, sigma: f64) -> f64 {
        let (u1, u2): (f64, f64) = (rng.random(), rng.random());
        let z = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        median * (sigma * z).exp()
    }

    /// Lab and twins of both orientations; the twins' median and log-SD of the parallel
    /// group are the lab's times `bias` and `scatter`.
    fn draw(rng: &mut ChaCha8Rng, n: usize, bias: f64, scatter: f64) -> R2Budget {
        let mut rows = Vec::new();
        for (o, median) in [(Par, 0.36), (Perp, 0.81)] {
            let (b, s) = if o == Par {
                (bias, scatter)
            } else {
                (1.0, 1.0)
            };
            for _ in 0..n {
                rows.push((
                    o,
                    lognormal(rng, median, 0.18),
                    lognormal(rng, median * b, 0.18 * s),
                ));
            }
        }
        R2Budget::compute(&rows).unwrap()
    }

    const REPLICATES: usize = 4_000;

    /// Data with no effect (lab and twins drawn from the same rock): no finding in at least
    /// 95% of replicates (Holm over the four tests), and each single test rejects at its
    /// nominal 5%. With 4,000 replicates the binomial SE of a 5% rate is 0.34%: the bands are
    /// over 4 SE wide.
    #[test]
    fn data_with_no_effect_give_no_finding_at_the_nominal_rate() {
        let mut rng = ChaCha8Rng::seed_from_u64(20261217);
        let (mut any, mut mean_single, mut scatter_single) = (0, 0, 0);
        for _ in 0..REPLICATES {
            let b = draw(&mut rng, 5, 1.0, 1.0);
            any += usize::from(!b.findings("PL", "kN", 3).is_empty());
            mean_single += usize::from(b.groups[0].mean_p < 0.05);
            scatter_single += usize::from(b.groups[0].scatter_p < 0.05);
        }
        let rate = |k: usize| k as f64 / REPLICATES as f64;
        eprintln!(
            "no effect: any finding {}, single mean test {}, single scatter test {}",
            rate(any),
            rate(mean_single),
            rate(scatter_single)
        );
        assert!(rate(any) < 0.065, "family-wise rate {}", rate(any));
        assert!(rate(any) > 0.02, "Holm too conservative: {}", rate(any));
        // Welch's test is slightly conservative at n = 5; the F test is exact for normal logs.
        assert!(
            (0.03..0.065).contains(&rate(mean_single)),
            "{}",
            rate(mean_single)
        );
        assert!(
            (0.035..0.065).contains(&rate(scatter_single)),
            "{}",
            rate(scatter_single)
        );
    }

    /// A bias hidden in the parallel twins (twice the lab's level, the size of the shipped
    /// calibration's parallel point-load bias) is found, in that group only.
    #[test]
    fn a_hidden_bias_is_found_where_it_is() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut found, mut elsewhere, mut ratio) = (0, 0, 0.0);
        for _ in 0..REPLICATES {
            let b = draw(&mut rng, 5, 0.5, 1.0);
            found += usize::from(b.groups[0].mean_differs);
            elsewhere += usize::from(b.groups[1].mean_differs || b.groups[1].scatter_differs);
            ratio += b.groups[0].mean_ratio.ln();
        }
        let rate = |k: usize| k as f64 / REPLICATES as f64;
        eprintln!(
            "hidden bias: found {}, elsewhere {}",
            rate(found),
            rate(elsewhere)
        );
        // Noncentrality ln 2 / (0.18 sqrt(2/5)) = 6.1 against a Holm threshold of at most
        // t = 4.0 (8 df, 0.0125): power near 1.
        assert!(rate(found) > 0.95, "power {}", rate(found));
        assert!(rate(elsewhere) < 0.05, "false findings {}", rate(elsewhere));
        // The estimated ratio is unbiased in the log: SE 0.114 / sqrt(4000) = 0.0018.
        assert!(close(ratio / REPLICATES as f64, 0.5f64.ln(), 0.01));
        let one = draw(&mut rng, 5, 0.5, 1.0);
        assert!(one.groups[0].mean_differs);
        let text = one.findings("PL", "kN", 3).join(" ");
        assert!(
            text.contains("PL parallel: the simulation is biased"),
            "{text}"
        );
        assert!(!text.contains("perpendicular"), "{text}");
    }

    /// Scatter hidden in the parallel twins (4 times the lab's log-SD) is found at the rate
    /// the F distribution gives: the single test's power, P(F > q_0.975 / 16) + P(F < q_0.025
    /// / 16) with F ~ F(9, 9), computed from our own F, within 4 binomial SE.
    #[test]
    fn hidden_scatter_is_found_at_the_power_the_f_distribution_gives() {
        use crate::analysis::dist::{f_cdf, f_quantile};
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (n, rho2) = (10usize, 16.0);
        let d = (n - 1) as f64;
        let power = 1.0 - f_cdf(f_quantile(0.975, d, d) / rho2, d, d)
            + f_cdf(f_quantile(0.025, d, d) / rho2, d, d);
        let mut single = 0;
        let mut family = 0;
        for _ in 0..REPLICATES {
            let b = draw(&mut rng, n, 1.0, 4.0);
            single += usize::from(b.groups[0].scatter_p < 0.05);
            family += usize::from(b.groups[0].scatter_differs);
        }
        let rate = single as f64 / REPLICATES as f64;
        let se = (power * (1.0 - power) / REPLICATES as f64).sqrt();
        eprintln!(
            "hidden scatter: single {rate} (power {power}), Holm {}",
            family as f64 / REPLICATES as f64
        );
        assert!(
            (rate - power).abs() < 4.0 * se,
            "rate {rate}, power {power}"
        );
        assert!(power > 0.9, "the design finds it: {power}");
        // Holm's family needs more (the smallest p against 0.0125): still most of the time.
        assert!(family as f64 / REPLICATES as f64 > 0.8);
    }
}
