//! Agreement statistics between lab values and simulated values (Table 7, Figure 17).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a statistic cannot be computed.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum StatsError {
    /// `lab` and `sim` (or `x` and `y`) do not pair up.
    #[error("the two sets do not pair up: {lab} lab (or x) values, {sim} sim (or y) values")]
    LengthMismatch {
        /// Number of lab (or x) values.
        lab: usize,
        /// Number of simulated (or y) values.
        sim: usize,
    },
    /// Fewer values than the statistic needs.
    #[error("{n} values given, at least {min} needed")]
    TooFew {
        /// Number of values given.
        n: usize,
        /// Number needed.
        min: usize,
    },
    /// A set of values with no spread, where the statistic divides by it.
    #[error("{what} has zero variance")]
    ZeroVariance {
        /// Which set of values.
        what: &'static str,
    },
    /// A value that must be positive (a strength or force) is not (or is not finite).
    #[error("{what}[{index}] is not a positive number")]
    NotPositive {
        /// Which set of values.
        what: &'static str,
        /// Position of the value.
        index: usize,
    },
    /// A NaN or infinite input.
    #[error("{what}[{index}] is not finite")]
    NotFinite {
        /// Which set of values.
        what: &'static str,
        /// Position of the value.
        index: usize,
    },
}

/// Agreement of simulated values with lab values, in the unit of the inputs (MPa for UCS).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Number of pairs.
    pub n: usize,
    /// Mean of the lab values.
    pub lab_mean: f64,
    /// Sample standard deviation (n - 1) of the lab values.
    pub lab_sd: f64,
    /// Mean of the simulated values.
    pub sim_mean: f64,
    /// Sample standard deviation (n - 1) of the simulated values.
    pub sim_sd: f64,
    /// Coefficient of determination of sim as a prediction of lab, about the 1:1 line:
    /// `1 - sum((lab - sim)^2) / sum((lab - mean(lab))^2)`. Dimensionless, at most 1,
    /// negative when sim predicts worse than the lab mean.
    pub r2: f64,
    /// Squared Pearson correlation between lab and sim (the R2 of a fitted trend line,
    /// blind to any offset or scale error). Dimensionless, in [0, 1].
    pub pearson_r2: f64,
    /// Root mean square of `sim - lab`.
    pub rmse: f64,
    /// Mean of `sim - lab` (negative: the simulation is too weak on average).
    pub bias: f64,
}

fn check_finite(values: &[f64], what: &'static str) -> Result<(), StatsError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(StatsError::NotFinite { what, index }),
        None => Ok(()),
    }
}

fn check_pairs(lab: &[f64], sim: &[f64], min: usize) -> Result<(), StatsError> {
    if lab.len() != sim.len() {
        return Err(StatsError::LengthMismatch {
            lab: lab.len(),
            sim: sim.len(),
        });
    }
    if lab.len() < min {
        return Err(StatsError::TooFew { n: lab.len(), min });
    }
    Ok(())
}

/// Arithmetic mean. Needs at least one finite value.
pub fn mean(values: &[f64]) -> Result<f64, StatsError> {
    if values.is_empty() {
        return Err(StatsError::TooFew { n: 0, min: 1 });
    }
    check_finite(values, "values")?;
    Ok(values.iter().sum::<f64>() / values.len() as f64)
}

/// Sum of squared deviations from the mean.
fn sum_sq_dev(values: &[f64], m: f64) -> f64 {
    values.iter().map(|v| (v - m) * (v - m)).sum()
}

/// Sample standard deviation, `sqrt(sum((x - mean)^2) / (n - 1))`. Needs at least two values.
pub fn sample_sd(values: &[f64]) -> Result<f64, StatsError> {
    if values.len() < 2 {
        return Err(StatsError::TooFew {
            n: values.len(),
            min: 2,
        });
    }
    let m = mean(values)?;
    Ok((sum_sq_dev(values, m) / (values.len() - 1) as f64).sqrt())
}

/// Least-squares line `y = slope * x + intercept` (the Figure 17 trend line when x is lab
/// and y is simulated). Needs two or more pairs and some spread in `x`.
pub fn linear_fit(x: &[f64], y: &[f64]) -> Result<(f64, f64), StatsError> {
    check_pairs(x, y, 2)?;
    check_finite(x, "x")?;
    check_finite(y, "y")?;
    let mx = mean(x)?;
    let my = mean(y)?;
    let sxx = sum_sq_dev(x, mx);
    if sxx == 0.0 {
        return Err(StatsError::ZeroVariance { what: "x" });
    }
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = sxy / sxx;
    Ok((slope, my - slope * mx))
}

impl Stats {
    /// All agreement statistics of `sim` against `lab` (paired by position).
    ///
    /// Errors rather than NaN: mismatched lengths, fewer than two pairs, non-finite values,
    /// or zero variance in either set (r2 divides by the lab spread, Pearson by both).
    pub fn compute(lab: &[f64], sim: &[f64]) -> Result<Stats, StatsError> {
        check_pairs(lab, sim, 2)?;
        check_finite(lab, "lab")?;
        check_finite(sim, "sim")?;
        let n = lab.len();
        let lab_mean = mean(lab)?;
        let sim_mean = mean(sim)?;
        let s_lab = sum_sq_dev(lab, lab_mean);
        let s_sim = sum_sq_dev(sim, sim_mean);
        if s_lab == 0.0 {
            return Err(StatsError::ZeroVariance { what: "lab" });
        }
        if s_sim == 0.0 {
            return Err(StatsError::ZeroVariance { what: "sim" });
        }
        let s_cross: f64 = lab
            .iter()
            .zip(sim)
            .map(|(l, s)| (l - lab_mean) * (s - sim_mean))
            .sum();
        let ss_res: f64 = lab.iter().zip(sim).map(|(l, s)| (l - s) * (l - s)).sum();
        let bias = sim.iter().zip(lab).map(|(s, l)| s - l).sum::<f64>() / n as f64;
        Ok(Stats {
            n,
            lab_mean,
            lab_sd: (s_lab / (n - 1) as f64).sqrt(),
            sim_mean,
            sim_sd: (s_sim / (n - 1) as f64).sqrt(),
            r2: 1.0 - ss_res / s_lab,
            pearson_r2: s_cross * s_cross / (s_lab * s_sim),
            rmse: (ss_res / n as f64).sqrt(),
            bias,
        })
    }
}

#[cfg(test)]
mod tests {
    //! Statistics pinned against hand arithmetic.

    use super::*;

    /// Table 8 of the paper, Lab column (MPa), SH-1 .. SH-6 and the second "SH-6" (our SH-7).
    const LAB: [f64; 7] = [26.30, 22.83, 18.57, 15.41, 13.15, 10.84, 7.90];
    /// Table 8, PFC column (MPa).
    const PFC: [f64; 7] = [26.01, 22.50, 18.05, 15.00, 12.90, 10.00, 7.15];

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn small_hand_computed_case() {
        // lab = [1, 2, 3], sim = [1, 3, 2].
        // mean(lab) = 2, mean(sim) = 2.
        // sum (lab - mean)^2 = 1 + 0 + 1 = 2  -> lab_sd = sqrt(2 / 2) = 1; same for sim.
        // residuals lab - sim = [0, -1, 1] -> SS_res = 2 -> r2 = 1 - 2 / 2 = 0.
        // cross sum = (-1)(-1) + 0*1 + 1*0 = 1 -> pearson_r2 = 1^2 / (2 * 2) = 0.25.
        // rmse = sqrt(2 / 3) = 0.816496...; bias = mean(sim - lab) = (0 + 1 - 1) / 3 = 0.
        let s = Stats::compute(&[1.0, 2.0, 3.0], &[1.0, 3.0, 2.0]).expect("valid input");
        assert_eq!(s.n, 3);
        assert!(close(s.lab_mean, 2.0, 1e-12));
        assert!(close(s.sim_mean, 2.0, 1e-12));
        assert!(close(s.lab_sd, 1.0, 1e-12));
        assert!(close(s.sim_sd, 1.0, 1e-12));
        assert!(close(s.r2, 0.0, 1e-12));
        assert!(close(s.pearson_r2, 0.25, 1e-12));
        assert!(close(s.rmse, (2.0f64 / 3.0).sqrt(), 1e-12));
        assert!(close(s.bias, 0.0, 1e-12));
    }

    #[test]
    fn offset_prediction_has_perfect_pearson_but_not_r2() {
        // sim = lab + 1 for lab = [1, 2, 3]: Pearson r2 = 1 exactly, but about the 1:1 line
        // SS_res = 3 * 1^2 = 3, SS_lab = 2 -> r2 = 1 - 3 / 2 = -0.5; rmse = 1; bias = +1.
        let s = Stats::compute(&[1.0, 2.0, 3.0], &[2.0, 3.0, 4.0]).expect("valid input");
        assert!(close(s.pearson_r2, 1.0, 1e-12));
        assert!(close(s.r2, -0.5, 1e-12));
        assert!(close(s.rmse, 1.0, 1e-12));
        assert!(close(s.bias, 1.0, 1e-12));
    }

    #[test]
    fn table_8_lab_versus_pfc() {
        // Hand arithmetic on Table 8 (values in MPa):
        // sum(lab) = 115.00 -> lab_mean = 115 / 7 = 16.428571
        // sum(pfc) = 111.61 -> sim_mean = 111.61 / 7 = 15.944286
        // sum(lab^2) = 691.69 + 521.2089 + 344.8449 + 237.4681 + 172.9225 + 117.5056 + 62.41
        //            = 2148.05 -> Sxx = 2148.05 - 115^2 / 7 = 2148.05 - 1889.285714 = 258.764286
        // sum(pfc^2) = 676.5201 + 506.25 + 325.8025 + 225 + 166.41 + 100 + 51.1225
        //            = 2051.1051 -> Syy = 2051.1051 - 111.61^2 / 7 = 271.563371
        // sum(lab*pfc) = 684.063 + 513.675 + 335.1885 + 231.15 + 169.635 + 108.4 + 56.485
        //              = 2098.5965 -> Sxy = 2098.5965 - 115 * 111.61 / 7 = 265.003643
        // lab - pfc = 0.29, 0.33, 0.52, 0.41, 0.25, 0.84, 0.75
        //   squares 0.0841 + 0.1089 + 0.2704 + 0.1681 + 0.0625 + 0.7056 + 0.5625 = 1.9621
        // lab_sd = sqrt(258.764286 / 6) = 6.567144;  sim_sd = sqrt(271.563371 / 6) = 6.727597
        // r2 (1:1 line) = 1 - 1.9621 / 258.764286 = 0.992417
        // pearson_r2 = 265.003643^2 / (258.764286 * 271.563371) = 0.999374
        // rmse = sqrt(1.9621 / 7) = 0.529434;  bias = (111.61 - 115) / 7 = -0.484286
        // Both round to the paper's stated R2 = 0.99 at two decimals only if truncated for
        // Pearson (0.9994 rounds to 1.00); the 1:1 value 0.9924 rounds to 0.99.
        // Table 7 prints lab mean 16.420 / SD 6.56 (ours 16.4286 / 6.5671) and PFC mean
        // 14.267 / SD 5.53 (ours 15.9443 / 6.7276): see the audit for where those come from.
        let s = Stats::compute(&LAB, &PFC).expect("Table 8 is valid");
        assert_eq!(s.n, 7);
        assert!(close(s.lab_mean, 16.428571, 1e-6));
        assert!(close(s.sim_mean, 15.944286, 1e-6));
        assert!(close(s.lab_sd, 6.567144, 1e-6));
        assert!(close(s.sim_sd, 6.727597, 1e-6));
        assert!(close(s.r2, 0.992417, 1e-6));
        assert!(close(s.pearson_r2, 0.999374, 1e-6));
        assert!(close(s.rmse, 0.529434, 1e-6));
        assert!(close(s.bias, -0.484286, 1e-6));
        // To 4 decimals, as reported.
        assert_eq!(format!("{:.4}", s.r2), "0.9924");
        assert_eq!(format!("{:.4}", s.pearson_r2), "0.9994");
    }

    #[test]
    fn table_8_trend_line() {
        // slope = Sxy / Sxx = 265.003643 / 258.764286 = 1.024112
        // intercept = 15.944286 - 1.024112 * 16.428571 = -0.880414
        let (slope, intercept) = linear_fit(&LAB, &PFC).expect("valid input");
        assert!(close(slope, 1.024112, 1e-6));
        assert!(close(intercept, -0.880414, 1e-6));
        // An exact line is recovered: y = 2x - 1.
        let (a, b) = linear_fit(&[0.0, 1.0, 2.0], &[-1.0, 1.0, 3.0]).expect("valid input");
        assert!(close(a, 2.0, 1e-12) && close(b, -1.0, 1e-12));
    }

    #[test]
    fn mean_and_sample_sd() {
        // mean([2, 4, 4, 4, 5, 5, 7, 9]) = 40 / 8 = 5; sum of squared deviations = 32;
        // sample SD = sqrt(32 / 7) = 2.138090 (population SD would be 2).
        let v = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        assert!(close(mean(&v).expect("non-empty"), 5.0, 1e-12));
        assert!(close(
            sample_sd(&v).expect("n >= 2"),
            (32.0f64 / 7.0).sqrt(),
            1e-12
        ));
        assert_eq!(sample_sd(&[3.0, 3.0]), Ok(0.0));
    }

    #[test]
    fn bad_input_is_an_error_not_nan() {
        assert_eq!(
            Stats::compute(&[1.0, 2.0], &[1.0]),
            Err(StatsError::LengthMismatch { lab: 2, sim: 1 })
        );
        assert_eq!(
            Stats::compute(&[1.0], &[1.0]),
            Err(StatsError::TooFew { n: 1, min: 2 })
        );
        assert_eq!(
            Stats::compute(&[2.0, 2.0, 2.0], &[1.0, 2.0, 3.0]),
            Err(StatsError::ZeroVariance { what: "lab" })
        );
        assert_eq!(
            Stats::compute(&[1.0, 2.0, 3.0], &[2.0, 2.0, 2.0]),
            Err(StatsError::ZeroVariance { what: "sim" })
        );
        assert_eq!(
            Stats::compute(&[1.0, f64::NAN], &[1.0, 2.0]),
            Err(StatsError::NotFinite {
                what: "lab",
                index: 1
            })
        );
        assert_eq!(mean(&[]), Err(StatsError::TooFew { n: 0, min: 1 }));
        assert_eq!(sample_sd(&[1.0]), Err(StatsError::TooFew { n: 1, min: 2 }));
        assert_eq!(
            linear_fit(&[1.0, 1.0], &[1.0, 2.0]),
            Err(StatsError::ZeroVariance { what: "x" })
        );
        assert_eq!(
            linear_fit(&[1.0, 2.0, 3.0], &[1.0, 2.0]),
            Err(StatsError::LengthMismatch { lab: 3, sim: 2 })
        );
    }

    #[test]
    fn stats_serialise() {
        let s = Stats::compute(&LAB, &PFC).expect("valid input");
        let json = serde_json::to_string(&s).expect("serialise");
        let back: Stats = serde_json::from_str(&json).expect("deserialise");
        assert_eq!(back.n, 7);
        assert!(close(back.r2, s.r2, 1e-15));
    }
}
