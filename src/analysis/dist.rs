//! The sampling distributions the significance tests need: Student's t and Fisher's F, both
//! through the regularized incomplete beta function.
//!
//! `ln_gamma` is Lanczos' approximation (g = 7, nine coefficients, relative error below 1e-15
//! for positive arguments); the incomplete beta is evaluated by its continued fraction with
//! the modified Lentz method, on the side of the symmetry point where it converges fast
//! (Press et al., Numerical Recipes, 3rd ed., section 6.4). Checked against closed forms
//! (`I_x(a, 1) = x^a`, `I_x(1, b) = 1 - (1 - x)^b`, the t with one degree of freedom, which is
//! Cauchy) and against printed quantiles.

/// ln(Gamma(x)) for x > 0.
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Gamma(x) Gamma(1 - x) = pi / sin(pi x).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Continued fraction of the incomplete beta (converges for x < (a + 1) / (a + b + 2)).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    const EPS: f64 = 1e-15;
    let nonzero = |v: f64| if v.abs() < TINY { TINY } else { v };
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let (mut c, mut d) = (1.0, 1.0 / nonzero(1.0 - qab * x / qap));
    let mut h = d;
    // One Lentz step with the partial numerator `aa`: returns the factor h is multiplied by.
    let mut step = |aa: f64| {
        d = 1.0 / nonzero(1.0 + aa * d);
        c = nonzero(1.0 + aa / c);
        d * c
    };
    for m in 1..=10_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        h *= step(m * (b - m) * x / ((qam + m2) * (a + m2)));
        let del = step(-(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)));
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    h
}

/// The regularized incomplete beta function I_x(a, b), for a, b > 0 and x in [0, 1] (NaN
/// otherwise).
pub fn beta_inc(a: f64, b: f64, x: f64) -> f64 {
    if !(a > 0.0 && b > 0.0 && (0.0..=1.0).contains(&x)) {
        return f64::NAN;
    }
    if x == 0.0 || x == 1.0 {
        return x;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

/// Two-sided p-value of Student's t statistic with `df` (> 0, not necessarily whole) degrees
/// of freedom: P(|T| >= |t|).
pub fn t_two_sided_p(t: f64, df: f64) -> f64 {
    if !(t.is_finite() && df > 0.0) {
        return if t.is_infinite() && df > 0.0 {
            0.0
        } else {
            f64::NAN
        };
    }
    beta_inc(0.5 * df, 0.5, df / (df + t * t))
}

/// The cumulative distribution of Fisher's F with (d1, d2) degrees of freedom: P(F <= f).
pub fn f_cdf(f: f64, d1: f64, d2: f64) -> f64 {
    if !(d1 > 0.0 && d2 > 0.0) || f.is_nan() {
        return f64::NAN;
    }
    if f <= 0.0 {
        return 0.0;
    }
    if f.is_infinite() {
        return 1.0;
    }
    beta_inc(0.5 * d1, 0.5 * d2, d1 * f / (d1 * f + d2))
}

/// Two-sided p-value of a variance ratio `f = s1^2 / s2^2` with (d1, d2) degrees of freedom:
/// twice the smaller tail, at most 1.
pub fn f_two_sided_p(f: f64, d1: f64, d2: f64) -> f64 {
    let c = f_cdf(f, d1, d2);
    (2.0 * c.min(1.0 - c)).min(1.0)
}

/// The quantile of F(d1, d2) at probability `p` in (0, 1), by bisection on [`f_cdf`] (to a
/// relative 1e-12).
pub fn f_quantile(p: f64, d1: f64, d2: f64) -> f64 {
    if !(p > 0.0 && p < 1.0 && d1 > 0.0 && d2 > 0.0) {
        return f64::NAN;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while f_cdf(hi, d1, d2) < p {
        hi *= 2.0;
    }
    while hi - lo > 1e-12 * hi {
        let mid = 0.5 * (lo + hi);
        if f_cdf(mid, d1, d2) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Welch-Satterthwaite degrees of freedom of the difference of two means, from the two
/// samples' variances of the mean (`s^2 / n`) and sizes.
pub fn welch_df(v1: f64, n1: usize, v2: f64, n2: usize) -> f64 {
    let num = (v1 + v2).powi(2);
    let den = v1 * v1 / (n1 as f64 - 1.0) + v2 * v2 / (n2 as f64 - 1.0);
    num / den
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1e-300)
    }

    #[test]
    fn ln_gamma_matches_factorials_and_the_half_integer() {
        // Gamma(n) = (n - 1)!, to an absolute 1e-12 in the log (ln 1 = 0 twice).
        let mut ln_fact = 0.0f64;
        for n in 1..=20u32 {
            assert!((ln_gamma(n as f64) - ln_fact).abs() < 1e-12, "n = {n}");
            ln_fact += (n as f64).ln();
        }
        // Gamma(1/2) = sqrt(pi), Gamma(0.1) = 9.513507698668732.
        assert!(close(ln_gamma(0.5), 0.5 * std::f64::consts::PI.ln(), 1e-14));
        assert!(close(ln_gamma(0.1), 9.513_507_698_668_732f64.ln(), 1e-13));
    }

    #[test]
    fn the_incomplete_beta_meets_its_closed_forms() {
        for &x in &[1e-6, 0.03, 0.2, 0.5, 0.77, 0.999] {
            for &a in &[0.5, 1.0, 2.5, 7.0, 40.0] {
                // I_x(a, 1) = x^a and I_x(1, b) = 1 - (1 - x)^b.
                assert!(close(beta_inc(a, 1.0, x), x.powf(a), 1e-12), "a {a} x {x}");
                assert!(
                    close(beta_inc(1.0, a, x), -(a * (-x).ln_1p()).exp_m1(), 1e-12),
                    "b {a} x {x}"
                );
                // Symmetry: I_x(a, b) = 1 - I_{1-x}(b, a).
                let b = 3.3;
                assert!((beta_inc(a, b, x) + beta_inc(b, a, 1.0 - x) - 1.0).abs() < 1e-13);
            }
        }
        assert!(beta_inc(2.0, 2.0, -0.1).is_nan() && beta_inc(0.0, 2.0, 0.5).is_nan());
    }

    #[test]
    fn student_t_is_cauchy_at_one_degree_and_meets_the_printed_quantiles() {
        // df = 1: P(|T| >= t) = 1 - 2 atan(t) / pi.
        for &t in &[0.1, 1.0, 3.0, 30.0] {
            let exact = 1.0 - 2.0 * f64::atan(t) / std::f64::consts::PI;
            assert!(close(t_two_sided_p(t, 1.0), exact, 1e-12), "t {t}");
        }
        // df = 2: P(|T| >= t) = 1 - t / sqrt(2 + t^2).
        for &t in &[0.5, 2.0, 9.0] {
            assert!(close(
                t_two_sided_p(t, 2.0),
                1.0 - t / (2.0 + t * t).sqrt(),
                1e-12
            ));
        }
        // The 97.5% quantiles printed to 3 decimals give p = 0.05 to the rounding.
        for df in 1..=30 {
            let q = crate::studies::t975(df);
            let p = t_two_sided_p(q, df as f64);
            assert!((p - 0.05).abs() < 4e-4, "df {df}: p {p}");
        }
        assert_eq!(t_two_sided_p(0.0, 4.0), 1.0);
        assert_eq!(t_two_sided_p(f64::INFINITY, 4.0), 0.0);
    }

    #[test]
    fn fisher_f_meets_the_printed_quantiles_and_its_reciprocal_symmetry() {
        // Printed F tables: F(0.975; 4, 4) = 9.6045, F(0.95; 4, 4) = 6.3882,
        // F(0.975; 9, 9) = 4.0260, F(0.99; 10, 20) = 3.3682.
        for (p, d1, d2, q) in [
            (0.975, 4.0, 4.0, 9.6045),
            (0.95, 4.0, 4.0, 6.3882),
            (0.975, 9.0, 9.0, 4.0260),
            (0.99, 10.0, 20.0, 3.3682),
        ] {
            assert!(close(f_cdf(q, d1, d2), p, 2e-5), "F({p}; {d1}, {d2})");
            assert!(close(f_quantile(p, d1, d2), q, 2e-4));
        }
        // P(F(d1, d2) <= f) = 1 - P(F(d2, d1) <= 1 / f); F(2, 2) has cdf f / (1 + f).
        for &f in &[0.2, 1.0, 3.7] {
            assert!((f_cdf(f, 3.0, 7.0) + f_cdf(1.0 / f, 7.0, 3.0) - 1.0).abs() < 1e-13);
            assert!(close(f_cdf(f, 2.0, 2.0), f / (1.0 + f), 1e-12));
        }
        assert!(close(f_two_sided_p(9.6045, 4.0, 4.0), 0.05, 1e-4));
        assert!(close(f_two_sided_p(1.0 / 9.6045, 4.0, 4.0), 0.05, 1e-4));
        assert!((f_two_sided_p(1.0, 5.0, 5.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn welch_df_is_the_pooled_df_for_equal_samples() {
        // Equal sizes and variances: n1 + n2 - 2.
        assert!(close(welch_df(0.2, 5, 0.2, 5), 8.0, 1e-12));
        // One sample without variance: that of the other.
        assert!(close(welch_df(0.3, 7, 0.0, 4), 6.0, 1e-12));
    }
}
