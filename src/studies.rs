//! Numerical-convergence studies: `sweep` repeats one test while varying the loading speed,
//! the disc size or the timestep and writes one [`SweepLine`] per value (JSON lines); the
//! report reads the shipped `studies/*.jsonl` and states, from their numbers, how far the
//! pipeline's own settings are from quasi-static, from converged in the disc size and from
//! converged in the timestep.

use crate::analysis::stats;
use crate::config::Study;
use crate::lab::CrackCounts;
use crate::simulate::TestKind;
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Halving the loading speed must move the mean peak by less than this (quasi-static).
pub const RATE_TOLERANCE: f64 = 0.03;
/// Doubling the disc count (smallest radius / sqrt 2) must move it by less than this.
pub const RESOLUTION_TOLERANCE: f64 = 0.10;
/// Halving the loading test's timestep must move the mean peak by less than this: the
/// quasi-static criterion, as the timestep is the other numerical parameter of the loading
/// (a tenth to a fifth of the lab's scatter between specimens).
pub const TIMESTEP_TOLERANCE: f64 = 0.03;

/// Whether a sweep of `param` runs the same specimens at every value: a speed or a timestep
/// (the packing and bonds do not depend on either), not a disc size (new packings).
fn paired_param(param: &str) -> bool {
    matches!(param, "speed" | "dt_safety")
}

/// One value of a sweep: the peaks of every seed and their mean.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepLine {
    /// "ucs" or "pl".
    pub test: String,
    /// "speed" (closing speed, m/s), "rmin" (smallest radius, mm) or "dt_safety" (the
    /// loading test's timestep as a fraction of the stable limit).
    pub param: String,
    pub value: f64,
    pub orientation: String,
    #[serde(default)]
    pub laminated: bool,
    pub seeds: Vec<u64>,
    /// UCS (MPa) or point-load failure force (kN) per seed.
    pub peaks: Vec<f64>,
    pub mean_peak: f64,
    pub unit: String,
    /// Relative change of the mean from the previous value of the same sweep.
    pub relative_change_from_previous: Option<f64>,
    pub particles: Vec<usize>,
    pub wall_s: f64,
    /// Steps per seed (of the attempt kept, where an invalid point-load test was retested):
    /// the cost of a test, independent of the machine and of what else ran
    /// (absent from lines written before it was recorded).
    #[serde(default)]
    pub steps: Vec<u64>,
    /// Broken bonds by kind per seed at the end of the test kept, to tell failure modes apart
    /// (absent from lines written before session 22).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cracks: Vec<crate::lab::CrackCounts>,
    pub config_sha256: String,
    /// The model hash of the configuration ([`crate::config::model_sha256`]; absent from lines
    /// written before session 33, unless stamped since by `examples/stamp_model.rs`).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub model_sha256: String,
    /// The hash of the family of models the sweep walks through
    /// ([`crate::config::family_sha256`]: this test's model less the swept parameter; absent
    /// from lines written before session 34, unless stamped since).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub family_sha256: String,
    pub git_commit: String,
}

/// Which of a line's hashes judges it: the most specific one it records.
enum Judged<'a> {
    Family(&'a str),
    Model(&'a str),
    Config(&'a str),
}

impl Judged<'_> {
    fn hash(&self) -> &str {
        match self {
            Judged::Family(h) | Judged::Model(h) | Judged::Config(h) => h,
        }
    }

    /// `hash` (this kind's) shortened and named.
    fn label(&self, hash: &str) -> String {
        let kind = match self {
            Judged::Family(_) => "model family",
            Judged::Model(_) => "model",
            Judged::Config(_) => "config",
        };
        format!("{kind} {}", short(hash))
    }
}

impl SweepLine {
    fn judged(&self) -> Judged<'_> {
        if !self.family_sha256.is_empty() {
            Judged::Family(&self.family_sha256)
        } else if !self.model_sha256.is_empty() {
            Judged::Model(&self.model_sha256)
        } else {
            Judged::Config(&self.config_sha256)
        }
    }

    /// What `study` would record in the field this line is judged by.
    fn study_hash(&self, study: &Study) -> String {
        match self.judged() {
            Judged::Family(_) => crate::simulate::TestKind::from_name(&self.test)
                .map(|k| crate::config::family_sha256(&study.raw, k, &self.param))
                .unwrap_or_default(),
            Judged::Model(_) => study.model_sha256.clone(),
            Judged::Config(_) => study.config_sha256.clone(),
        }
    }

    /// Whether this line is a study of `study`'s model: of the same family where the line
    /// records one (the same model but for the parameter swept and the other test's
    /// settings), else of the same model, else of the same config file.
    pub fn ran_on(&self, study: &Study) -> bool {
        let theirs = self.study_hash(study);
        !theirs.is_empty() && self.judged().hash() == theirs
    }

    /// Whether two lines come from one configuration, judged by the most specific hash both
    /// record.
    fn same_configuration(&self, other: &SweepLine) -> bool {
        if !self.family_sha256.is_empty() && !other.family_sha256.is_empty() {
            self.family_sha256 == other.family_sha256
        } else if !self.model_sha256.is_empty() && !other.model_sha256.is_empty() {
            self.model_sha256 == other.model_sha256
        } else {
            self.config_sha256 == other.config_sha256
        }
    }

    /// The hash this line is judged by, shortened and named.
    fn configuration(&self) -> String {
        let j = self.judged();
        j.label(j.hash())
    }

    /// `study`'s hash of the kind this line is judged by, shortened and named.
    fn named(&self, study: &Study) -> String {
        self.judged().label(&self.study_hash(study))
    }
}

fn short(sha: &str) -> &str {
    &sha[..sha.len().min(12)]
}

/// Stamps the lines of a study file (JSON lines) that ran on the config `config_sha256` with
/// the hashes they lack: `"model_sha256":"<model>"` after the config hash and
/// `"family_sha256":"<family>"` after the model hash, `family(test, param)` giving the family
/// of the line's sweep. Every other line, and the rest of each stamped line, is kept byte for
/// byte. Returns the text and how many lines were stamped. The caller proves that the hashes
/// are that config's (`examples/stamp_model.rs` rebuilds the study from the files whose hash
/// the lines record).
pub fn stamp_model(
    text: &str,
    config_sha256: &str,
    model: &str,
    family: &dyn Fn(&str, &str) -> Option<String>,
) -> (String, usize) {
    let field = format!("\"config_sha256\":\"{config_sha256}\"");
    let mut stamped = 0;
    let lines: Vec<String> = text
        .split_inclusive('\n')
        .map(|l| {
            let Some(k) = l.find(&field) else {
                return l.to_string();
            };
            let mut out = l.to_string();
            let mut changed = false;
            if !out.contains("\"model_sha256\"") {
                let end = k + field.len();
                out.insert_str(end, &format!(",\"model_sha256\":\"{model}\""));
                changed = true;
            }
            let parsed = serde_json::from_str::<SweepLine>(out.trim_end());
            if let (false, Ok(line)) = (out.contains("\"family_sha256\""), parsed) {
                if let Some(f) = family(&line.test, &line.param) {
                    let m = format!("\"model_sha256\":\"{}\"", line.model_sha256);
                    if let Some(at) = out.find(&m) {
                        out.insert_str(at + m.len(), &format!(",\"family_sha256\":\"{f}\""));
                        changed = true;
                    }
                }
            }
            stamped += changed as usize;
            out
        })
        .collect();
    (lines.concat(), stamped)
}

/// One value of a sweep with every specimen run at it: the lines of that value pooled (a sweep
/// is extended by appending more seeds).
#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    pub value: f64,
    pub seeds: Vec<u64>,
    /// UCS (MPa) or point-load failure force (kN), one per seed.
    pub peaks: Vec<f64>,
    pub particles: Vec<usize>,
}

impl Value {
    pub fn mean(&self) -> f64 {
        stats::mean(&self.peaks).unwrap_or(f64::NAN)
    }

    /// Where `seed` ran at this value.
    fn index_of(&self, seed: u64) -> Option<usize> {
        self.seeds.iter().position(|s| *s == seed)
    }

    fn peak_of(&self, seed: u64) -> Option<f64> {
        self.index_of(seed).map(|k| self.peaks[k])
    }
}

/// A sweep file: its name, its lines in order, and its values with their lines pooled.
#[derive(Clone, Debug)]
pub struct Sweep {
    pub file: String,
    pub lines: Vec<SweepLine>,
    pub values: Vec<Value>,
    /// The commits the lines were run at, in order of first appearance.
    pub commits: Vec<String>,
}

impl Sweep {
    /// Pools the lines of each value, in order of first appearance. `lines` carry their line
    /// numbers (from 1). Lines of one file must be one study: the same test, parameter,
    /// orientation, lamination, unit and configuration; a seed may run once per value. Errors
    /// name the file and the lines.
    pub fn new(file: &str, lines: Vec<(usize, SweepLine)>) -> anyhow::Result<Sweep> {
        let Some((n0, first)) = lines.first().cloned() else {
            anyhow::bail!("{file}: no sweep lines");
        };
        let mut values: Vec<Value> = Vec::new();
        let mut commits: Vec<String> = Vec::new();
        for (n, l) in &lines {
            if l.peaks.len() != l.seeds.len()
                || l.particles.len() != l.seeds.len()
                || l.peaks.is_empty()
            {
                anyhow::bail!(
                    "{file} line {n}: {} peaks and {} disc counts for {} seeds",
                    l.peaks.len(),
                    l.particles.len(),
                    l.seeds.len()
                );
            }
            let same = (&l.test, &l.param, &l.orientation, l.laminated, &l.unit)
                == (
                    &first.test,
                    &first.param,
                    &first.orientation,
                    first.laminated,
                    &first.unit,
                );
            if !same {
                anyhow::bail!(
                    "{file} line {n}: a different study from line {n0} ({} {} {} against {} {} {})",
                    l.test,
                    l.param,
                    l.orientation,
                    first.test,
                    first.param,
                    first.orientation
                );
            }
            if !l.same_configuration(&first) {
                anyhow::bail!(
                    "{file} line {n}: configuration {} differs from line {n0}'s {}: pooled \
                     specimens must come from one configuration",
                    l.configuration(),
                    first.configuration()
                );
            }
            if let Some(k) = l.peaks.iter().position(|p| !p.is_finite()) {
                anyhow::bail!("{file} line {n}: peak of seed {} is not finite", l.seeds[k]);
            }
            if !commits.contains(&l.git_commit) {
                commits.push(l.git_commit.clone());
            }
            let v = match values.iter_mut().find(|v| close(v.value, l.value)) {
                Some(v) => v,
                None => {
                    values.push(Value {
                        value: l.value,
                        seeds: Vec::new(),
                        peaks: Vec::new(),
                        particles: Vec::new(),
                    });
                    values.last_mut().expect("just pushed")
                }
            };
            for (k, &seed) in l.seeds.iter().enumerate() {
                if v.seeds.contains(&seed) {
                    anyhow::bail!(
                        "{file} line {n}: seed {seed} already run at {} {}",
                        l.param,
                        l.value
                    );
                }
                v.seeds.push(seed);
                v.peaks.push(l.peaks[k]);
                v.particles.push(l.particles[k]);
            }
        }
        Ok(Sweep {
            file: file.to_string(),
            lines: lines.into_iter().map(|(_, l)| l).collect(),
            values,
            commits,
        })
    }
}

/// Reads every `*.jsonl` in `dir` (sorted by name); a missing folder is no studies. A line that
/// does not parse, or does not belong with the file's other lines, is an error naming the file
/// and line.
pub fn load(dir: &Path) -> anyhow::Result<Vec<Sweep>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let mut paths: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "jsonl"))
        .collect();
    paths.sort();
    let mut out = Vec::new();
    for path in paths {
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let mut lines = Vec::new();
        for (k, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let l: SweepLine = serde_json::from_str(line)
                .with_context(|| format!("{} line {}: not a sweep line", path.display(), k + 1))?;
            lines.push((k + 1, l));
        }
        if lines.is_empty() {
            continue;
        }
        // Errors name the whole path; the report names the file.
        let mut s = Sweep::new(&path.display().to_string(), lines)?;
        s.file = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        out.push(s);
    }
    Ok(out)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// The two-sided 95% quantile of Student's t with `df` degrees of freedom (df >= 1).
pub fn t975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::INFINITY,
        1..=30 => TABLE[df - 1],
        // Within 0.003 of the exact quantile above 30 degrees of freedom.
        _ => 1.96 + 2.4 / df as f64,
    }
}

/// The relative change of the mean peak between two values of a sweep, with its standard
/// error; or, [`Scale::Log`], the change of a typical specimen (the geometric mean of the
/// paired ratios).
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    /// mean(to) / mean(from) - 1 (linear); exp(mean(ln(to / from))) - 1 (log).
    pub relative: f64,
    /// Standard error of `relative` (linear: first-order, ratio of means) or of the mean log
    /// ratio (log); NaN below two specimens.
    pub se: f64,
    /// Specimens at each value (the common seeds, when paired).
    pub n: (usize, usize),
    /// Paired: the same specimens at both values (a speed or timestep sweep; the packing
    /// depends on neither). Unpaired: different packings (a disc-size sweep).
    pub paired: bool,
    /// Degrees of freedom of the interval.
    pub df: usize,
    pub scale: Scale,
}

/// What a [`Change`] estimates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// The change of the group mean: what the pipeline compares with the lab.
    Linear,
    /// The geometric mean of the paired ratios: the change of a typical specimen, on the log
    /// scale where a multiplicative effect is additive and a few specimens whose peak doubles
    /// or halves (a failure path that switches) weigh as much as any other.
    Log,
}

impl Change {
    /// The 95% interval of `relative`.
    pub fn interval(&self) -> (f64, f64) {
        self.interval_at(self.n.0.min(self.n.1))
    }

    /// The 95% interval `relative` would have with `m` specimens per value, if the change and
    /// the scatter stay as measured.
    fn interval_at(&self, m: usize) -> (f64, f64) {
        let n = self.n.0.min(self.n.1);
        let df = if m == n { self.df } else { m.saturating_sub(1) };
        let h = t975(df) * self.se * (n as f64 / m as f64).sqrt();
        match self.scale {
            Scale::Linear => (self.relative - h, self.relative + h),
            Scale::Log => {
                let l = self.relative.ln_1p();
                ((l - h).exp_m1(), (l + h).exp_m1())
            }
        }
    }
}

/// Sample variance (n - 1); NaN below two values, so a standard error built on it is NaN.
fn sample_var(x: &[f64]) -> f64 {
    stats::sample_sd(x).map_or(f64::NAN, |s| s * s)
}

/// The sweep's values `from` and `to`, if it has both.
fn values_at(s: &Sweep, from: f64, to: f64) -> Option<(&Value, &Value)> {
    Some((value_at(s, from)?, value_at(s, to)?))
}

/// The sweep's value `v`, if it has it.
fn value_at(s: &Sweep, v: f64) -> Option<&Value> {
    s.values.iter().find(|w| close(w.value, v))
}

/// The peaks of the seeds run at both values, in `a`'s order: (at `a`, at `b`).
fn pairs(a: &Value, b: &Value) -> (Vec<f64>, Vec<f64>) {
    a.seeds
        .iter()
        .zip(&a.peaks)
        .filter_map(|(seed, pa)| b.peak_of(*seed).map(|pb| (*pa, pb)))
        .unzip()
}

/// The ratio of means mean(y) / mean(x) of paired samples (the same specimens) and its standard
/// error, sd(y - R x) / (sqrt(n) mean(x)) (first order); the error is NaN below two pairs.
fn paired_ratio(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let (mx, my) = (stats::mean(x).ok()?, stats::mean(y).ok()?);
    let r = my / mx;
    let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| b - r * a).collect();
    Some((r, (sample_var(&d) / x.len() as f64).sqrt() / mx))
}

/// The change of the mean peak from value `from` to value `to`, if the sweep has both. A
/// speed or timestep sweep is paired by seed (the common seeds only): the standard error of
/// the ratio of means R is sd(b - R a) / (sqrt(n) mean(a)). A disc-size sweep is not (every
/// value has its own packings): R sqrt(var(a) / (n_a mean(a)^2) + var(b) / (n_b mean(b)^2)), with the smaller
/// sample's degrees of freedom (conservative).
pub fn change(s: &Sweep, from: f64, to: f64) -> Option<Change> {
    let (a, b) = values_at(s, from, to)?;
    let paired = paired_param(&s.lines.first()?.param);
    if paired {
        let (x, y) = pairs(a, b);
        let n = x.len();
        let (r, se) = paired_ratio(&x, &y)?;
        Some(Change {
            relative: r - 1.0,
            se,
            n: (n, n),
            paired,
            df: n.saturating_sub(1),
            scale: Scale::Linear,
        })
    } else {
        let (na, nb) = (a.peaks.len(), b.peaks.len());
        let (ma, mb) = (a.mean(), b.mean());
        let r = mb / ma;
        let se = r
            * (sample_var(&a.peaks) / (na as f64 * ma * ma)
                + sample_var(&b.peaks) / (nb as f64 * mb * mb))
                .sqrt();
        Some(Change {
            relative: r - 1.0,
            se,
            n: (na, nb),
            paired,
            df: na.min(nb).saturating_sub(1),
            scale: Scale::Linear,
        })
    }
}

/// The change of a typical specimen from value `from` to value `to` of a speed or timestep
/// sweep (paired by seed): the geometric mean of the ratios to / from, with the standard error of their mean
/// log, sd(ln r) / sqrt(n). None for a disc-size sweep (no pairs), a value missing, or a peak
/// that is not positive.
pub fn typical_change(s: &Sweep, from: f64, to: f64) -> Option<Change> {
    if !paired_param(&s.lines.first()?.param) {
        return None;
    }
    let (a, b) = values_at(s, from, to)?;
    let (x, y) = pairs(a, b);
    let logs: Vec<f64> = x
        .iter()
        .zip(&y)
        .map(|(pa, pb)| pb / pa)
        .map(|r| if r > 0.0 { r.ln() } else { f64::NAN })
        .collect();
    if logs.is_empty() || logs.iter().any(|l| !l.is_finite()) {
        return None;
    }
    let n = logs.len();
    let m = stats::mean(&logs).ok()?;
    Some(Change {
        relative: m.exp_m1(),
        se: (sample_var(&logs) / n as f64).sqrt(),
        n: (n, n),
        paired: true,
        df: n.saturating_sub(1),
        scale: Scale::Log,
    })
}

/// Whether a change meets a criterion |change| < tolerance, judged on its 95% interval.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// The whole interval is inside the tolerance.
    Within,
    /// The whole interval is outside it.
    Outside,
    /// The interval straddles a bound: these specimens cannot tell. `needed`: about how many
    /// specimens per value would, if the change and the scatter stay as measured (None: more
    /// than 100,000, or the change sits on the bound).
    Unresolved { needed: Option<usize> },
}

pub fn verdict(c: &Change, tolerance: f64) -> Verdict {
    if !c.se.is_finite() {
        return Verdict::Unresolved { needed: None };
    }
    let (lo, hi) = c.interval();
    if lo > -tolerance && hi < tolerance {
        return Verdict::Within;
    }
    if lo > tolerance || hi < -tolerance {
        return Verdict::Outside;
    }
    // The interval at N specimens per value, its half-width shrunk by sqrt(n / N).
    let n = c.n.0.min(c.n.1);
    let decided = |m: usize| {
        let (lo, hi) = c.interval_at(m);
        (lo > -tolerance && hi < tolerance) || lo > tolerance || hi < -tolerance
    };
    let needed = (n + 1..=100_000).find(|&m| decided(m));
    Verdict::Unresolved { needed }
}

/// The sentence on one change against its criterion.
fn judged(what: &str, c: &Change, tolerance: f64) -> String {
    let (lo, hi) = c.interval();
    let pct = |x: f64| format!("{:+.1}%", 100.0 * x);
    let sample = if c.paired {
        format!("{} paired specimens", c.n.0)
    } else {
        format!("{} and {} specimens", c.n.0, c.n.1)
    };
    let tol = format!("{:.0}%", 100.0 * tolerance);
    let outcome = match verdict(c, tolerance) {
        Verdict::Within => format!("within the {tol} criterion over the whole interval"),
        Verdict::Outside => format!("outside the {tol} criterion over the whole interval"),
        Verdict::Unresolved { needed } => format!(
            "the interval straddles the {tol} criterion, so these specimens cannot tell{}",
            match needed {
                Some(n) => format!(
                    " (about {n} per value would, if the change and the scatter stay as measured)"
                ),
                None => String::new(),
            }
        ),
    };
    if c.se.is_finite() {
        let se = match c.scale {
            Scale::Linear => format!("standard error {:.1}%", 100.0 * c.se),
            Scale::Log => format!("standard error of the mean log ratio {:.3}", c.se),
        };
        format!(
            " {what}: {} ({se}, {sample}; 95% interval {} to {}): {outcome}.",
            pct(c.relative),
            pct(lo),
            pct(hi)
        )
    } else {
        format!(
            " {what}: {} ({sample}, no error estimate): {outcome}.",
            pct(c.relative)
        )
    }
}

/// The change of the median specimen between two values of a paired sweep: the median of the
/// paired ratios with its distribution-free 95% interval (the sign test's: the `k`-th smallest
/// and the `k`-th largest ratio). Where a few specimens switch failure mode between the two
/// values (a point-load block that jams into the high cluster carries three times the force),
/// the mean and even the geometric mean follow the switches; the median follows the specimens
/// that did not switch, so it tells a systematic lag from a bistable failure.
#[derive(Clone, Debug, PartialEq)]
pub struct MedianChange {
    /// median(to / from) - 1.
    pub relative: f64,
    /// The interval: the `k`-th smallest and `k`-th largest ratio, less one.
    pub interval: (f64, f64),
    pub n: usize,
    pub k: usize,
    /// The interval's coverage, 1 - 2 P(Bin(n, 1/2) < k): at least 95%.
    pub coverage: f64,
}

/// The order statistic of the sign test's interval for the median of `n` values: the largest
/// `k` with P(Bin(n, 1/2) < k) <= 2.5%, and the interval's coverage; None below 6 values (no
/// interval reaches 95%) and above 1,000 (the exact sum would underflow; no study is near).
fn sign_test_order(n: usize) -> Option<(usize, f64)> {
    if !(6..=1000).contains(&n) {
        return None;
    }
    // P(B = i), from P(B = 0) = 2^-n, and the running P(B < k).
    let mut pmf = 0.5f64.powi(n as i32);
    let mut below = 0.0;
    let mut k = 0;
    while below + pmf <= 0.025 {
        below += pmf;
        pmf *= (n - k) as f64 / (k + 1) as f64;
        k += 1;
    }
    Some((k, 1.0 - 2.0 * below))
}

/// [`MedianChange`] from value `from` to value `to` of a paired (speed or timestep) sweep.
pub fn median_change(s: &Sweep, from: f64, to: f64) -> Option<MedianChange> {
    if !paired_param(&s.lines.first()?.param) {
        return None;
    }
    let (a, b) = values_at(s, from, to)?;
    let (x, y) = pairs(a, b);
    let mut r: Vec<f64> = x.iter().zip(&y).map(|(pa, pb)| pb / pa).collect();
    if r.iter().any(|v| !v.is_finite()) {
        return None;
    }
    r.sort_by(f64::total_cmp);
    let n = r.len();
    let (k, coverage) = sign_test_order(n)?;
    Some(MedianChange {
        relative: 0.5 * (r[(n - 1) / 2] + r[n / 2]) - 1.0,
        interval: (r[k - 1] - 1.0, r[n - k] - 1.0),
        n,
        k,
        coverage,
    })
}

/// The sentence on the median specimen's change against its criterion.
fn judged_median(m: &MedianChange, tolerance: f64) -> String {
    let (lo, hi) = m.interval;
    let pct = |x: f64| format!("{:+.1}%", 100.0 * x);
    let tol = format!("{:.0}%", 100.0 * tolerance);
    let outcome = if lo > -tolerance && hi < tolerance {
        format!("within the {tol} criterion over the whole interval")
    } else if lo > tolerance || hi < -tolerance {
        format!("outside the {tol} criterion over the whole interval")
    } else {
        format!("the interval straddles the {tol} criterion, so these specimens cannot tell")
    };
    format!(
        " The median specimen (the median of the paired ratios): {} ({:.1}% interval {} to {}, \
         the {} smallest and largest of {} ratios, distribution-free): {outcome}.",
        pct(m.relative),
        100.0 * m.coverage,
        pct(lo),
        pct(hi),
        crate::report::format::ordinal(m.k),
        m.n
    )
}

/// One sentence per sweep: its values, means and changes, and, where it holds the pipeline's
/// own setting and the next one (half the speed; the smallest radius over sqrt 2, about twice
/// the discs), whether that change meets the criterion, judged on its 95% interval.
/// Then, where the UCS resolution studies of both orientations and of the isotropic matrix
/// ran on one model, what the UCS anisotropy is made of ([`anisotropy`]).
pub fn statements(study: &Study, sweeps: &[Sweep]) -> Vec<String> {
    let mut out: Vec<String> = sweeps.iter().filter_map(|s| statement(study, s)).collect();
    out.extend(anisotropy(sweeps).map(|d| anisotropy_statement(study, d)));
    out
}

/// The UCS of one orientation as a share of the isotropic matrix's, at one disc size, on the
/// same packings (the same seed at the same smallest radius packs the same specimen; the
/// laminae only decide which of its contacts are smooth joints).
#[derive(Clone, Debug, PartialEq)]
pub struct Share {
    /// Mean UCS with the laminae over the mean without them (ratio of means).
    pub ratio: f64,
    /// Its standard error, paired by packing ([`paired_ratio`]).
    pub se: f64,
    pub n: usize,
}

impl Share {
    fn interval(&self) -> (f64, f64) {
        let h = t975(self.n.saturating_sub(1)) * self.se;
        (self.ratio - h, self.ratio + h)
    }
}

/// One disc size of [`anisotropy`].
#[derive(Clone, Debug, PartialEq)]
pub struct AnisotropyAt {
    /// Smallest disc radius (mm).
    pub rmin_mm: f64,
    /// Laminae along the load (parallel) and across it (perpendicular).
    pub parallel: Share,
    pub perpendicular: Share,
}

impl AnisotropyAt {
    /// Perpendicular over parallel UCS.
    pub fn anisotropy(&self) -> f64 {
        self.perpendicular.ratio / self.parallel.ratio
    }
}

/// The change of a [`Share`] from one disc size to the next finer one (new packings: the two
/// errors add), with its 95% interval on the smaller sample's degrees of freedom.
#[derive(Clone, Debug, PartialEq)]
pub struct ShareChange {
    pub delta: f64,
    pub lo: f64,
    pub hi: f64,
}

impl ShareChange {
    fn between(a: &Share, b: &Share) -> ShareChange {
        let delta = b.ratio - a.ratio;
        let h = t975(a.n.min(b.n).saturating_sub(1)) * (a.se * a.se + b.se * b.se).sqrt();
        ShareChange {
            delta,
            lo: delta - h,
            hi: delta + h,
        }
    }

    /// Whether the whole interval lies on one side of zero.
    pub fn measured(&self) -> bool {
        self.lo > 0.0 || self.hi < 0.0
    }
}

/// [`anisotropy`]'s result.
#[derive(Clone, Debug)]
pub struct Decomposition {
    /// Coarsest disc size first.
    pub sizes: Vec<AnisotropyAt>,
    /// The parallel, perpendicular and isotropic studies' files.
    pub files: [String; 3],
    /// The isotropic study's first line: the configuration all three ran on.
    first: SweepLine,
}

/// The UCS resolution studies decomposed: at every disc size that the parallel, the
/// perpendicular and the isotropic (no laminae) study share, each orientation's UCS as a share
/// of the isotropic matrix's on the same packings. The first study of each kind in `sweeps`
/// is taken (the shipped folder has one of each). A seed whose disc counts differ between the
/// studies is not the same packing and is left out (a check: the same seed and disc size in one
/// configuration pack the same specimen by construction). None unless the three studies exist
/// and ran on one configuration (model family), or they share no disc size with two such
/// packings.
pub fn anisotropy(sweeps: &[Sweep]) -> Option<Decomposition> {
    let find = |laminated: bool, orientation: &str| {
        sweeps.iter().find(|s| {
            s.lines.first().is_some_and(|l| {
                l.test == "ucs"
                    && l.param == "rmin"
                    && l.laminated == laminated
                    && (!laminated || l.orientation == orientation)
            })
        })
    };
    let iso = find(false, "")?;
    let par = find(true, "parallel")?;
    let perp = find(true, "perpendicular")?;
    let first = |s: &Sweep| s.lines.first().cloned();
    let (i0, a0, e0) = (first(iso)?, first(par)?, first(perp)?);
    if !(i0.same_configuration(&a0) && i0.same_configuration(&e0)) {
        return None;
    }
    let share = |iso: &Value, laminated: &Value| -> Option<Share> {
        let (x, y): (Vec<f64>, Vec<f64>) = iso
            .seeds
            .iter()
            .enumerate()
            .filter_map(|(k, seed)| {
                let j = laminated.index_of(*seed)?;
                (laminated.particles[j] == iso.particles[k])
                    .then_some((iso.peaks[k], laminated.peaks[j]))
            })
            .unzip();
        if x.len() < 2 {
            return None;
        }
        let (ratio, se) = paired_ratio(&x, &y)?;
        Some(Share {
            ratio,
            se,
            n: x.len(),
        })
    };
    let mut sizes: Vec<AnisotropyAt> = iso
        .values
        .iter()
        .filter_map(|v| {
            Some(AnisotropyAt {
                rmin_mm: v.value,
                parallel: share(v, value_at(par, v.value)?)?,
                perpendicular: share(v, value_at(perp, v.value)?)?,
            })
        })
        .collect();
    if sizes.is_empty() {
        return None;
    }
    sizes.sort_by(|a, b| b.rmin_mm.total_cmp(&a.rmin_mm));
    Some(Decomposition {
        sizes,
        files: [par.file.clone(), perp.file.clone(), iso.file.clone()],
        first: i0,
    })
}

/// The report's sentence on [`anisotropy`]: the shares at each disc size and how each moves
/// one size finer, judged on its 95% interval, and whether the studies ran on `study`'s model.
fn anisotropy_statement(study: &Study, d: Decomposition) -> String {
    let Decomposition {
        sizes,
        files,
        first,
    } = d;
    let share = |s: &Share| {
        let (lo, hi) = s.interval();
        format!("{:.3} (95% {lo:.3} to {hi:.3})", s.ratio)
    };
    let at: Vec<String> = sizes
        .iter()
        .map(|a| {
            format!(
                "at {} mm {} along the load and {} across it ({} and {} packings; \
                 perpendicular over parallel {:.2})",
                a.rmin_mm,
                share(&a.parallel),
                share(&a.perpendicular),
                a.parallel.n,
                a.perpendicular.n,
                a.anisotropy()
            )
        })
        .collect();
    let mut moved = false;
    let changes: Vec<String> = sizes
        .windows(2)
        .map(|w| {
            let mut said = |name: &str, c: ShareChange| {
                moved |= c.measured();
                let how = match (c.measured(), c.delta > 0.0) {
                    (true, true) => "rises",
                    (true, false) => "falls",
                    (false, _) => "moves, not measurably,",
                };
                format!(
                    "the {name} share {how} by {:+.3} (95% {:+.3} to {:+.3})",
                    c.delta, c.lo, c.hi
                )
            };
            let par = said(
                "parallel",
                ShareChange::between(&w[0].parallel, &w[1].parallel),
            );
            let perp = said(
                "perpendicular",
                ShareChange::between(&w[0].perpendicular, &w[1].perpendicular),
            );
            format!(
                " From {} to {} mm {par} and {perp}.",
                w[0].rmin_mm, w[1].rmin_mm
            )
        })
        .collect();
    let other = if first.ran_on(study) {
        String::new()
    } else {
        format!(
            " These studies ran on another configuration ({}) than this one ({}): their \
             numbers describe that one.",
            first.configuration(),
            first.named(study)
        )
    };
    format!(
        "What the UCS anisotropy is made of, on the same packings with and without the laminae \
         (the UCS with them over the isotropic matrix's): {}.{}{}{other} [{}]",
        at.join("; "),
        changes.concat(),
        if moved {
            " A share that moves with the disc size is anisotropy the discretization makes, \
             not the laminae's material (docs/NOTEBOOK.md, resolution)."
        } else {
            ""
        },
        files.join(", ")
    )
}

fn statement(study: &Study, s: &Sweep) -> Option<String> {
    let first = s.lines.first()?;
    let test = if first.test == "ucs" {
        "UCS"
    } else {
        "point-load force"
    };
    let means: Vec<String> = s
        .values
        .iter()
        .map(|v| format!("{:.3}", v.mean()))
        .collect();
    let counts: Vec<String> = s.values.iter().map(|v| v.peaks.len().to_string()).collect();
    // Paired over the common seeds in a speed or timestep sweep, as the verdict.
    let changes: Vec<String> = s
        .values
        .windows(2)
        .filter_map(|w| change(s, w[0].value, w[1].value))
        .map(|c| format!("{:+.1}%", 100.0 * c.relative))
        .collect();
    let discs = |v: &Value| v.particles.iter().sum::<usize>() / v.particles.len().max(1);
    let listed = || {
        let values: Vec<String> = s.values.iter().map(|v| format!("{}", v.value)).collect();
        values.join(" / ")
    };
    // A paired sweep (speed, timestep) judged from the pipeline's setting to half of it: the
    // change of the mean, then that of a typical specimen, then that of the median one.
    let halving = |default: f64, what: &str, tolerance: f64| {
        let mean = change(s, default, 0.5 * default).map(|c| judged(what, &c, tolerance));
        let typical = typical_change(s, default, 0.5 * default).map(|c| {
            judged(
                "A typical specimen (the geometric mean of the paired ratios)",
                &c,
                tolerance,
            )
        });
        let median = median_change(s, default, 0.5 * default).map(|m| judged_median(&m, tolerance));
        mean.map(|m| m + &typical.unwrap_or_default() + &median.unwrap_or_default())
    };
    let (what, values, verdict) = match first.param.as_str() {
        "speed" => {
            let default = if first.test == "ucs" {
                study.ucs.platen_speed
            } else {
                study.point_load.speed
            };
            let what = format!("Halving the pipeline's {default} m/s moves the mean");
            let verdict = halving(default, &what, RATE_TOLERANCE);
            ("speed (m/s)", listed(), verdict)
        }
        "rmin" => {
            let default = if first.test == "ucs" {
                study.rmin
            } else {
                study.pl_rmin
            } * 1e3;
            let finer = s
                .values
                .iter()
                .map(|v| v.value)
                .find(|v| (v / default - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.02);
            let verdict = finer.and_then(|f| change(s, default, f)).map(|c| {
                judged(
                    &format!("Doubling the pipeline's disc count (smallest radius {default} mm)"),
                    &c,
                    RESOLUTION_TOLERANCE,
                )
            });
            let values: Vec<String> = s
                .values
                .iter()
                .map(|v| format!("{} mm ({} discs)", v.value, discs(v)))
                .collect();
            ("smallest radius", values.join(" / "), verdict)
        }
        "dt_safety" => {
            let default = study.sim.dt_safety;
            let what = format!(
                "Halving the pipeline's timestep ({default} of the stable limit) moves the mean"
            );
            let verdict = halving(default, &what, TIMESTEP_TOLERANCE);
            ("timestep (fraction of the stable limit)", listed(), verdict)
        }
        _ => return None,
    };
    let other = if first.ran_on(study) {
        String::new()
    } else {
        format!(
            " This study ran on another configuration ({}) than this one ({}): its numbers \
             describe that one.",
            first.configuration(),
            first.named(study)
        )
    };
    Some(format!(
        "{test} {}, {what} {values}: mean of {} specimens {} {} ({}).{}{other} [{}, config {}{}, \
         commit {}]",
        // Without lamination the matrix is isotropic and the orientation names nothing.
        if first.laminated {
            first.orientation.as_str()
        } else {
            "without lamination (isotropic matrix)"
        },
        counts.join(" / "),
        means.join(" / "),
        first.unit,
        if changes.is_empty() {
            "one value".to_string()
        } else {
            changes.join(", ")
        },
        verdict.unwrap_or_default(),
        s.file,
        short(&first.config_sha256),
        match first.judged() {
            Judged::Config(_) => String::new(),
            _ => format!(", {}", first.configuration()),
        },
        s.commits.join(", ")
    ))
}

/// The study one value of a sweep runs: `base` with `param` (`speed`, `rmin` in mm or
/// `dt_safety`) set to `v` for `test`.
///
/// A timestep at `[engine]`'s own fraction is the base simulation itself, not the same
/// timestep set apart from the engine's, so a timestep line at the engine's value and a rate
/// line at the pipeline's speed are one simulation ([`seed_key`]).
pub fn swept(base: &Study, test: TestKind, param: &str, v: f64) -> anyhow::Result<Study> {
    let mut study = base.clone();
    match param {
        "speed" => {
            study.ucs.platen_speed = v;
            study.point_load.speed = v;
        }
        // The disc size of the test swept (the point-load blocks have their own).
        "rmin" if test == TestKind::PointLoad => study.pl_rmin = v * 1e-3,
        "rmin" => study.rmin = v * 1e-3,
        // The loading test's timestep as a fraction of the stable limit (the specimen built as
        // shipped): a timestep-convergence study.
        "dt_safety" if v > 0.0 && v < 1.0 => {
            study.test_dt_safety = (v != study.sim.dt_safety).then_some(v);
        }
        "dt_safety" => anyhow::bail!(
            "sweep parameter dt_safety must be in (0, 1), got {v}: the timestep as a fraction \
             of the stable limit"
        ),
        other => anyhow::bail!("unknown sweep parameter '{other}': speed, rmin or dt_safety"),
    }
    Ok(study)
}

/// One seed's test in a sweep, as `cache/sweeps/` keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedRun {
    /// [`seed_key`] of the run: a file is taken for a run only if its key is the run's.
    pub key: String,
    /// UCS (MPa) or point-load failure force (kN).
    pub peak: f64,
    pub particles: usize,
    /// The run's own wall time (s), also when it is read back.
    pub wall_s: f64,
    pub steps: u64,
    pub cracks: CrackCounts,
}

/// The key of one seed's test in a sweep (SHA-256, lowercase hex): everything the simulation
/// reads. That is the test's model as configured ([`crate::config::test_model_sha256`]), the
/// disc sizes, closing speed and timestep the run uses (which a sweep sets apart from the
/// configuration), the orientation, the lamination switch, the seed and the code's content
/// hash. So a rate line at the pipeline's speed, a timestep line at the engine's own timestep
/// and a resolution line at the default disc size run each seed once between them, and an
/// interrupted sweep starts again at the seed it lost.
pub fn seed_key(
    study: &Study,
    test: TestKind,
    angle_deg: f64,
    laminated: bool,
    seed: u64,
) -> String {
    use sha2::{Digest, Sha256};
    #[derive(Serialize)]
    struct Key<'a> {
        code: &'a str,
        test: &'a str,
        model: String,
        rmin_bits: u64,
        pl_rmin_bits: u64,
        speed_bits: u64,
        test_dt_safety_bits: Option<u64>,
        angle_bits: u64,
        laminated: bool,
        seed: u64,
    }
    let speed = match test {
        TestKind::Ucs => study.ucs.platen_speed,
        TestKind::PointLoad => study.point_load.speed,
    };
    let key = Key {
        code: crate::simulate::CODE_HASH,
        test: test.name(),
        model: crate::config::test_model_sha256(&study.raw, test),
        rmin_bits: study.rmin.to_bits(),
        pl_rmin_bits: study.pl_rmin.to_bits(),
        speed_bits: speed.to_bits(),
        test_dt_safety_bits: study.test_dt_safety.map(f64::to_bits),
        angle_bits: angle_deg.to_bits(),
        laminated,
        seed,
    };
    let text = serde_json::to_string(&key).expect("a key serializes");
    format!("{:x}", Sha256::digest(text.as_bytes()))
}

/// The folder sweeps keep their seeds' runs in.
pub fn seed_dir(study: &Study) -> std::path::PathBuf {
    study.cache_dir.join("sweeps")
}

/// Where the run of `key` is kept.
fn seed_file(study: &Study, key: &str) -> std::path::PathBuf {
    seed_dir(study).join(format!("{}.json", &key[..32]))
}

/// The kept run of `key`, if there is one and it is of this key. A file that does not parse
/// is reported and run again.
pub fn saved(study: &Study, key: &str) -> Option<SeedRun> {
    let path = seed_file(study, key);
    let text = std::fs::read_to_string(&path).ok()?;
    match serde_json::from_str::<SeedRun>(&text) {
        Ok(run) if run.key == key => Some(run),
        Ok(_) => None,
        Err(e) => {
            eprintln!("{}: {e}; running the seed again", path.display());
            None
        }
    }
}

/// Keeps `run` (atomically: a reader sees the whole file or none).
pub fn save(study: &Study, run: &SeedRun) -> anyhow::Result<()> {
    let path = seed_file(study, &run.key);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    crate::simulate::write_atomic(&path, serde_json::to_string(run)?.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

/// One seed of a sweep: read back if it ran before, else run and kept at once. The flag says
/// whether it was read.
pub fn run_seed(
    study: &Study,
    test: TestKind,
    angle_deg: f64,
    laminated: bool,
    seed: u64,
) -> anyhow::Result<(SeedRun, bool)> {
    let key = seed_key(study, test, angle_deg, laminated, seed);
    if let Some(run) = saved(study, &key) {
        return Ok((run, true));
    }
    let (o, _) = crate::simulate::simulate(study, test, angle_deg, laminated, seed, |_| {})?;
    let (peak, steps, cracks) = match (&o.ucs, &o.point_load) {
        (Some(u), _) => (u.ucs / 1e6, u.steps, u.cracks),
        (_, Some(p)) => (p.peak_force / 1e3, p.steps, p.cracks),
        _ => anyhow::bail!("{} seed {seed}: the test returned no result", test.name()),
    };
    let run = SeedRun {
        key,
        peak,
        particles: o.specimen.particles,
        wall_s: o.wall_s,
        steps,
        cracks,
    };
    save(study, &run)?;
    Ok((run, false))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(param: &str, value: f64, seeds: &[u64], peaks: &[f64]) -> SweepLine {
        let mean = peaks.iter().sum::<f64>() / peaks.len() as f64;
        SweepLine {
            test: "ucs".into(),
            param: param.into(),
            value,
            orientation: "parallel".into(),
            laminated: true,
            seeds: seeds.to_vec(),
            peaks: peaks.to_vec(),
            mean_peak: mean,
            unit: "MPa".into(),
            relative_change_from_previous: None,
            particles: seeds.iter().map(|s| 1000 + *s as usize).collect(),
            wall_s: 1.0,
            steps: Vec::new(),
            cracks: Vec::new(),
            config_sha256: "abcdef0123456789".into(),
            model_sha256: String::new(),
            family_sha256: String::new(),
            git_commit: "c0ffee".into(),
        }
    }

    fn sweep(lines: Vec<SweepLine>) -> anyhow::Result<Sweep> {
        Sweep::new(
            "s.jsonl",
            lines
                .into_iter()
                .enumerate()
                .map(|(k, l)| (k + 1, l))
                .collect(),
        )
    }

    fn shipped() -> Study {
        Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml")).unwrap()
    }

    /// Twelve specimens with a 20% spread of strength between them.
    const SEEDS: [u64; 12] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12];
    const BASE: [f64; 12] = [
        10.0, 12.0, 9.0, 11.5, 13.0, 8.5, 10.5, 12.5, 9.5, 11.0, 14.0, 8.0,
    ];

    /// `BASE` times `factor`, with a per-specimen jitter of +-`jitter` (relative).
    fn moved(factor: f64, jitter: f64) -> Vec<f64> {
        jittered(&BASE.map(|b| b * factor), jitter)
    }

    /// `peaks` with a per-specimen jitter of +-`jitter` (relative), alternating in sign.
    fn jittered(peaks: &[f64], jitter: f64) -> Vec<f64> {
        peaks
            .iter()
            .enumerate()
            .map(|(k, b)| b * (1.0 + jitter * if k % 2 == 0 { 1.0 } else { -1.0 }))
            .collect()
    }

    #[test]
    fn a_rate_effect_hidden_in_paired_data_is_found_and_none_is_found_where_there_is_none() {
        let study = shipped();
        let v = study.ucs.platen_speed;
        // A 6% drop at half speed, 0.5% jitter per specimen: outside the 3% criterion, though
        // the specimens themselves scatter by 20% (pairing removes that).
        let s = sweep(vec![
            line("speed", v, &SEEDS, &BASE),
            line("speed", 0.5 * v, &SEEDS, &moved(0.94, 0.005)),
        ])
        .unwrap();
        let c = change(&s, v, 0.5 * v).unwrap();
        assert!(c.paired && c.n == (12, 12));
        assert_eq!(verdict(&c, RATE_TOLERANCE), Verdict::Outside, "{c:?}");
        let text = statement(&study, &s).unwrap();
        assert!(text.contains("outside the 3% criterion"), "{text}");
        assert!(text.starts_with("UCS parallel, speed"), "{text}");
        // The same without lamination names the isotropic matrix, not an orientation.
        let iso = |mut l: SweepLine| {
            l.laminated = false;
            l
        };
        let flat = sweep(vec![
            iso(line("speed", v, &SEEDS, &BASE)),
            iso(line("speed", 0.5 * v, &SEEDS, &moved(0.94, 0.005))),
        ])
        .unwrap();
        let text = statement(&study, &flat).unwrap();
        assert!(
            text.starts_with("UCS without lamination (isotropic matrix), speed"),
            "{text}"
        );
        // No effect, same jitter: within.
        let s = sweep(vec![
            line("speed", v, &SEEDS, &BASE),
            line("speed", 0.5 * v, &SEEDS, &moved(1.0, 0.005)),
        ])
        .unwrap();
        let c = change(&s, v, 0.5 * v).unwrap();
        assert_eq!(verdict(&c, RATE_TOLERANCE), Verdict::Within, "{c:?}");
        assert!(statement(&study, &s)
            .unwrap()
            .contains("within the 3% criterion"));
        // No effect but a 10% jitter per specimen (a chaotic failure): cannot tell, and the
        // number of specimens that could is stated.
        let s = sweep(vec![
            line("speed", v, &SEEDS, &BASE),
            line("speed", 0.5 * v, &SEEDS, &moved(1.0, 0.10)),
        ])
        .unwrap();
        let c = change(&s, v, 0.5 * v).unwrap();
        // By hand: change +0.19%, standard error 3.05%; the smallest N with
        // t(N - 1) * 3.05% * sqrt(12 / N) below 3% - 0.19% is 58.
        assert!(
            (c.relative - 0.00193).abs() < 1e-5 && (c.se - 0.030548).abs() < 1e-5,
            "{c:?}"
        );
        assert_eq!(
            verdict(&c, RATE_TOLERANCE),
            Verdict::Unresolved { needed: Some(58) },
            "{c:?}"
        );
        assert!(statement(&study, &s).unwrap().contains("cannot tell"));
        // Without the pipeline's speed in the sweep there is no verdict.
        let s = sweep(vec![line("speed", 3.0 * v, &SEEDS, &BASE)]).unwrap();
        assert!(!statement(&study, &s).unwrap().contains("criterion"));
    }

    /// A timestep sweep is paired like a speed sweep and judged at the engine's own safety
    /// factor and half of it: a 5% change hidden under 0.5% jitter is found, none is not, and
    /// a sweep without the engine's factor gives no verdict.
    #[test]
    fn a_timestep_effect_hidden_in_paired_data_is_found_and_none_where_there_is_none() {
        let study = shipped();
        let f = study.sim.dt_safety;
        let s = sweep(vec![
            line("dt_safety", f, &SEEDS, &BASE),
            line("dt_safety", 0.5 * f, &SEEDS, &moved(1.05, 0.005)),
        ])
        .unwrap();
        let c = change(&s, f, 0.5 * f).unwrap();
        assert!(c.paired && c.n == (12, 12), "{c:?}");
        assert!((c.relative - 0.05).abs() < 0.002, "{c:?}");
        assert_eq!(verdict(&c, TIMESTEP_TOLERANCE), Verdict::Outside, "{c:?}");
        let t = typical_change(&s, f, 0.5 * f).unwrap();
        assert!((t.relative - 0.05).abs() < 0.002, "{t:?}");
        let text = statement(&study, &s).unwrap();
        assert!(
            text.starts_with("UCS parallel, timestep (fraction of the stable limit) 0.7 / 0.35"),
            "{text}"
        );
        assert!(
            text.contains(
                "Halving the pipeline's timestep (0.7 of the stable limit) moves the mean"
            ) && text.contains("outside the 3% criterion"),
            "{text}"
        );
        let s = sweep(vec![
            line("dt_safety", f, &SEEDS, &BASE),
            line("dt_safety", 0.5 * f, &SEEDS, &moved(1.0, 0.005)),
        ])
        .unwrap();
        let c = change(&s, f, 0.5 * f).unwrap();
        assert_eq!(verdict(&c, TIMESTEP_TOLERANCE), Verdict::Within, "{c:?}");
        assert!(statement(&study, &s)
            .unwrap()
            .contains("within the 3% criterion"));
        let s = sweep(vec![
            line("dt_safety", 0.9, &SEEDS, &BASE),
            line("dt_safety", 0.45, &SEEDS, &moved(1.05, 0.005)),
        ])
        .unwrap();
        assert!(!statement(&study, &s).unwrap().contains("criterion"));
    }

    /// The sign test's order statistics, checked against sums done by hand: n = 16 takes the
    /// 4th (P(B <= 3) = 697 / 65536), n = 20 the 6th (21700 / 2^20), n = 6 the extremes
    /// (1 / 64); below 6 no interval reaches 95%.
    #[test]
    fn the_median_interval_is_the_sign_tests_order_statistics() {
        let (k, cov) = sign_test_order(16).unwrap();
        assert_eq!(k, 4);
        assert!((cov - (1.0 - 2.0 * 697.0 / 65536.0)).abs() < 1e-12, "{cov}");
        let (k, cov) = sign_test_order(20).unwrap();
        assert_eq!(k, 6);
        assert!(
            (cov - (1.0 - 2.0 * 21700.0 / 1048576.0)).abs() < 1e-12,
            "{cov}"
        );
        assert_eq!(sign_test_order(6), Some((1, 1.0 - 2.0 / 64.0)));
        assert_eq!(sign_test_order(5), None);
    }

    /// Three of sixteen blocks switch failure mode between the speeds (three, two and a half
    /// times the force, and 0.4 times): the mean and the typical (geometric-mean) change follow
    /// them and cannot tell, while the median finds a 6% drop of the other thirteen, and finds
    /// nothing where they did not move.
    #[test]
    fn the_median_specimen_finds_a_change_under_failure_mode_switches_and_none_without_one() {
        let study = shipped();
        let v = study.point_load.speed;
        let (seeds, base) = base16();
        let at_half = |factor: f64| -> Vec<f64> {
            jittered(&base, 0.003)
                .iter()
                .enumerate()
                .map(|(k, b)| match k {
                    2 => 3.0 * b,
                    7 => 2.5 * b,
                    12 => 0.4 * b,
                    _ => factor * b,
                })
                .collect()
        };
        let pl = |mut l: SweepLine| {
            l.test = "pl".into();
            l.unit = "kN".into();
            l
        };
        let s = sweep(vec![
            pl(line("speed", v, &seeds, &base)),
            pl(line("speed", 0.5 * v, &seeds, &at_half(0.94))),
        ])
        .unwrap();
        let m = median_change(&s, v, 0.5 * v).unwrap();
        assert!((m.relative + 0.06).abs() < 0.004, "{m:?}");
        assert!(m.interval.1 < -0.03 && m.n == 16 && m.k == 4, "{m:?}");
        let c = change(&s, v, 0.5 * v).unwrap();
        assert!(
            matches!(verdict(&c, RATE_TOLERANCE), Verdict::Unresolved { .. }),
            "{c:?}"
        );
        let t = typical_change(&s, v, 0.5 * v).unwrap();
        assert!(
            matches!(verdict(&t, RATE_TOLERANCE), Verdict::Unresolved { .. }),
            "{t:?}"
        );
        let text = statement(&study, &s).unwrap();
        assert!(
            text.contains("The median specimen (the median of the paired ratios): -6.0%")
                && text.contains("the 4th smallest and largest of 16 ratios")
                && text.ends_with("[s.jsonl, config abcdef012345, commit c0ffee]")
                && text.contains("distribution-free): outside the 3% criterion"),
            "{text}"
        );
        let s = sweep(vec![
            pl(line("speed", v, &seeds, &base)),
            pl(line("speed", 0.5 * v, &seeds, &at_half(1.0))),
        ])
        .unwrap();
        let m = median_change(&s, v, 0.5 * v).unwrap();
        assert!(m.interval.0 > -0.03 && m.interval.1 < 0.03, "{m:?}");
        assert!(statement(&study, &s)
            .unwrap()
            .contains("distribution-free): within the 3% criterion"));
        // A disc-size sweep has no pairs, so no median change.
        let r = sweep(vec![
            line("rmin", 0.7, &seeds, &base),
            line("rmin", 0.495, &seeds, &base),
        ])
        .unwrap();
        assert_eq!(median_change(&r, 0.7, 0.495), None);
    }

    /// Sixteen specimens: `BASE` and its first four again, 10% stronger.
    fn base16() -> (Vec<u64>, Vec<f64>) {
        let seeds: Vec<u64> = (1..=16).collect();
        let peaks: Vec<f64> = BASE
            .iter()
            .copied()
            .chain(BASE[..4].iter().map(|b| 1.1 * b))
            .collect();
        (seeds, peaks)
    }

    #[test]
    fn a_typical_specimens_change_is_found_and_a_switch_either_way_weighs_alike() {
        let study = shipped();
        let v = study.ucs.platen_speed;
        let (seeds, base) = base16();
        // Fourteen blocks 20% weaker at half speed (+-3% jitter); two switch failure path and
        // carry 1.25 times as much.
        let slow: Vec<f64> = base
            .iter()
            .enumerate()
            .map(|(k, b)| match k {
                3 | 9 => 1.25 * b,
                _ => b * 0.8 * (1.0 + 0.03 * if k % 2 == 0 { 1.0 } else { -1.0 }),
            })
            .collect();
        let s = sweep(vec![
            line("speed", v, &seeds, &base),
            line("speed", 0.5 * v, &seeds, &slow),
        ])
        .unwrap();
        let typ = typical_change(&s, v, 0.5 * v).unwrap();
        assert_eq!(typ.scale, Scale::Log);
        assert_eq!(verdict(&typ, RATE_TOLERANCE), Verdict::Outside, "{typ:?}");
        // exp(mean ln r) - 1 with 8 x ln(0.824) (even k), 6 x ln(0.776), 2 x ln(1.25).
        let want =
            ((8.0 * 0.824f64.ln() + 6.0 * 0.776f64.ln() + 2.0 * 1.25f64.ln()) / 16.0).exp_m1();
        assert!((typ.relative - want).abs() < 1e-12, "{typ:?} {want}");
        let text = statement(&study, &s).unwrap();
        assert!(
            text.contains("moves the mean")
                && text.contains(
                    "A typical specimen (the geometric mean of the paired ratios): -15.1%"
                )
                && text.contains("outside the 3% criterion"),
            "{text}"
        );
        // No effect: every ratio 1 +- 0.5% and two blocks that switch both ways (x2 and x0.5).
        // The typical change is nil and is not found outside the criterion.
        let same: Vec<f64> = base
            .iter()
            .enumerate()
            .map(|(k, b)| match k {
                3 => 2.0 * b,
                9 => 0.5 * b,
                _ => b * (1.0 + 0.005 * if k % 2 == 0 { 1.0 } else { -1.0 }),
            })
            .collect();
        let s = sweep(vec![
            line("speed", v, &seeds, &base),
            line("speed", 0.5 * v, &seeds, &same),
        ])
        .unwrap();
        let typ = typical_change(&s, v, 0.5 * v).unwrap();
        // The switches cancel: 8 x ln(1.005) + 6 x ln(0.995) + ln 2 + ln 0.5.
        let want = ((8.0 * 1.005f64.ln() + 6.0 * 0.995f64.ln()) / 16.0).exp_m1();
        assert!((typ.relative - want).abs() < 1e-12, "{typ:?} {want}");
        assert!(
            matches!(verdict(&typ, RATE_TOLERANCE), Verdict::Unresolved { .. }),
            "{typ:?}"
        );
        // The mean gains more from the doubled block than it loses from the halved one.
        let mean = change(&s, v, 0.5 * v).unwrap();
        assert!(mean.relative > 0.02, "{mean:?}");
        // Without the switching blocks: within.
        let s = sweep(vec![
            line("speed", v, &seeds, &base),
            line("speed", 0.5 * v, &seeds, &jittered(&base, 0.005)),
        ])
        .unwrap();
        let typ = typical_change(&s, v, 0.5 * v).unwrap();
        assert_eq!(verdict(&typ, RATE_TOLERANCE), Verdict::Within, "{typ:?}");
        // A disc-size sweep has no pairs, so no typical change.
        let s = sweep(vec![
            line("rmin", 0.7, &seeds, &base),
            line("rmin", 0.495, &seeds, &base),
        ])
        .unwrap();
        assert!(typical_change(&s, 0.7, 0.495).is_none());
    }

    #[test]
    fn the_typical_change_is_the_geometric_mean_with_the_mean_logs_error() {
        // Ratios 0.5 and 2: mean log 0, sd(ln r) = sqrt(2) ln 2, se = ln 2; the interval is
        // exp(+-t(1) ln 2) - 1.
        let s = sweep(vec![
            line("speed", 1.0, &[1, 2], &[10.0, 12.0]),
            line("speed", 0.5, &[1, 2], &[5.0, 24.0]),
        ])
        .unwrap();
        let c = typical_change(&s, 1.0, 0.5).unwrap();
        assert!(c.relative.abs() < 1e-15, "{c:?}");
        assert!((c.se - 2f64.ln()).abs() < 1e-12, "{c:?}");
        let (lo, hi) = c.interval();
        let h = 12.706 * 2f64.ln();
        assert!((lo - (-h).exp_m1()).abs() < 1e-12 && (hi - h.exp_m1()).abs() < 1e-9);
        // A peak of zero has no log ratio.
        let s = sweep(vec![
            line("speed", 1.0, &[1, 2], &[10.0, 12.0]),
            line("speed", 0.5, &[1, 2], &[0.0, 24.0]),
        ])
        .unwrap();
        assert!(typical_change(&s, 1.0, 0.5).is_none());
    }

    #[test]
    fn the_paired_standard_error_is_the_ratio_estimators() {
        // a = (10, 12), b = (9, 12): R = 21/22, d = b - R a = (-6/11, +6/11), sd(d) = 6 sqrt(2)/11,
        // se = sd(d) / (sqrt(2) * 11) = 6/121.
        let s = sweep(vec![
            line("speed", 1.0, &[1, 2], &[10.0, 12.0]),
            line("speed", 0.5, &[2, 1], &[12.0, 9.0]),
        ])
        .unwrap();
        let c = change(&s, 1.0, 0.5).unwrap();
        assert!((c.relative - (21.0 / 22.0 - 1.0)).abs() < 1e-12, "{c:?}");
        assert!((c.se - 6.0 / 121.0).abs() < 1e-12, "{c:?}");
        assert_eq!(c.df, 1);
        let (lo, hi) = c.interval();
        assert!((hi - lo - 2.0 * 12.706 * 6.0 / 121.0).abs() < 1e-9);
    }

    #[test]
    fn the_unpaired_standard_error_adds_both_relative_variances() {
        // a = (10, 12, 14): mean 12, var 4; b = (9, 10, 11): mean 10, var 1.
        // se = (10/12) sqrt(4 / (3 * 144) + 1 / (3 * 100)).
        let s = sweep(vec![
            line("rmin", 0.7, &[1, 2, 3], &[10.0, 12.0, 14.0]),
            line("rmin", 0.495, &[1, 2, 3], &[9.0, 10.0, 11.0]),
        ])
        .unwrap();
        let c = change(&s, 0.7, 0.495).unwrap();
        let want = 10.0 / 12.0 * (4.0 / 432.0 + 1.0 / 300.0f64).sqrt();
        assert!(!c.paired && (c.se - want).abs() < 1e-12, "{c:?}");
        assert!((c.relative + 1.0 / 6.0).abs() < 1e-12);
    }

    /// A resolution sweep of `study`'s disc size and the radius over root two, on different
    /// packings at each radius (no pairing): a 12.5% drop well above the scatter.
    fn resolution_lines(study: &Study) -> Vec<SweepLine> {
        let r = study.rmin * 1e3;
        let finer = (r / 2f64.sqrt() * 1000.0).round() / 1000.0;
        vec![
            line(
                "rmin",
                r,
                &SEEDS[..6],
                &[12.0, 12.2, 11.8, 12.1, 11.9, 12.0],
            ),
            line(
                "rmin",
                finer,
                &SEEDS[..6],
                &[10.5, 10.6, 10.4, 10.55, 10.45, 10.5],
            ),
        ]
    }

    #[test]
    fn the_resolution_verdict_takes_the_radius_over_root_two() {
        let study = shipped();
        let s = sweep(resolution_lines(&study)).unwrap();
        let text = statement(&study, &s).unwrap();
        assert!(text.contains("-12.5%"), "{text}");
        assert!(text.contains("outside the 10% criterion"), "{text}");
        assert!(text.contains("1003 discs"), "{text}");
        assert!(
            text.contains("ran on another configuration (config abcdef012345)"),
            "{text}"
        );
        let mut same = study.clone();
        same.config_sha256 = "abcdef0123456789".into();
        assert!(!statement(&same, &s)
            .unwrap()
            .contains("another configuration"));
    }

    /// A study that records its model hash is the pipeline's own when the model is, whatever
    /// the config file's hash (a comment edited, a calibration file rewritten with the same
    /// parameters), and another one when the model differs, whatever the file's.
    #[test]
    fn a_study_with_a_model_hash_is_judged_by_the_model() {
        let study = shipped();
        let stamped = |model: &str| {
            let mut lines = resolution_lines(&study);
            for l in &mut lines {
                l.model_sha256 = model.to_string();
            }
            sweep(lines).unwrap()
        };
        let ours = stamped(&study.model_sha256);
        let text = statement(&study, &ours).unwrap();
        assert!(!text.contains("another configuration"), "{text}");
        let short = &study.model_sha256[..12];
        assert!(
            text.contains(&format!("config abcdef012345, model {short}")),
            "{text}"
        );
        let theirs = stamped("fedcba9876543210");
        let mut same_file = study.clone();
        same_file.config_sha256 = "abcdef0123456789".into();
        let text = statement(&same_file, &theirs).unwrap();
        assert!(
            text.contains(&format!(
                "ran on another configuration (model fedcba987654) than this one (model {short})"
            )),
            "{text}"
        );
        // A file's lines pool by model where both record one, else by the config file.
        let mut a = line("speed", 1.0, &[1], &[10.0]);
        let mut b = line("speed", 0.5, &[1], &[9.0]);
        b.config_sha256 = "0123".into();
        a.model_sha256 = "m1".into();
        b.model_sha256 = "m1".into();
        assert!(sweep(vec![a.clone(), b.clone()]).is_ok());
        b.model_sha256 = "m2".into();
        let err = sweep(vec![a.clone(), b.clone()]).err().unwrap().to_string();
        assert!(
            err.contains("configuration model m2 differs from line 1's model m1"),
            "{err}"
        );
        b.model_sha256.clear();
        let err = sweep(vec![a, b]).err().unwrap().to_string();
        assert!(err.contains("configuration config 0123 differs"), "{err}");
    }

    /// A study that records its sweep's family is the pipeline's own when the family is,
    /// whatever its model: a UCS rate study run at another pipeline speed, or with another
    /// point-load test, is a study of this model. A timestep study at another UCS speed is
    /// not: the speed is part of its family.
    #[test]
    fn a_study_with_a_family_hash_is_judged_by_the_family() {
        use crate::simulate::TestKind;
        let study = shipped();
        let mut raw = study.raw.clone();
        raw.ucs_test.platen_speed_m_s *= 2.0;
        raw.point_load_test.tip_radius_mm = 4.0;
        let before = Study::from_raw(raw, &study.config_path, "before".into()).unwrap();
        assert_ne!(before.model_sha256, study.model_sha256);
        let v = study.ucs.platen_speed;
        let of = |param: &str, s: &Study| {
            let mut l = line(param, v, &[1, 2], &[10.0, 12.0]);
            l.config_sha256 = s.config_sha256.clone();
            l.model_sha256 = s.model_sha256.clone();
            l.family_sha256 = crate::config::family_sha256(&s.raw, TestKind::Ucs, param);
            l
        };
        let rate = of("speed", &before);
        assert!(
            rate.ran_on(&study),
            "a rate study at another speed is of this model"
        );
        let s = sweep(vec![
            rate.clone(),
            line("speed", v / 2.0, &[1, 2], &[9.0, 11.0]),
        ]);
        assert!(
            s.is_err(),
            "a line with no model hash pools by the config file: another one"
        );
        let text = statement(&study, &sweep(vec![rate]).unwrap()).unwrap();
        assert!(!text.contains("another configuration"), "{text}");
        assert!(text.contains(", model family "), "{text}");
        let timestep = of("dt_safety", &before);
        assert!(!timestep.ran_on(&study));
        let text = statement(&study, &sweep(vec![timestep]).unwrap()).unwrap();
        assert!(
            text.contains("ran on another configuration (model family "),
            "{text}"
        );
        assert!(of("dt_safety", &study).ran_on(&study));
        // The other test's family is another one.
        let mut pl = of("speed", &study);
        pl.test = "pl".into();
        assert!(!pl.ran_on(&study));
    }

    /// Stamping inserts the model and family hashes into the lines of the named config only,
    /// leaves every other byte as it was, and does not stamp a line twice.
    #[test]
    fn stamping_adds_the_model_hash_to_the_named_configs_lines_only() {
        let mut a = line("speed", 1.0, &[1], &[10.0]);
        a.config_sha256 = "aaaa".into();
        let mut b = a.clone();
        b.config_sha256 = "bbbb".into();
        let text = [&a, &b, &a]
            .iter()
            .map(|l| serde_json::to_string(l).unwrap() + "\n")
            .collect::<String>();
        let family = |test: &str, param: &str| Some(format!("f-{test}-{param}"));
        let (out, n) = stamp_model(&text, "aaaa", "m0del", &family);
        assert_eq!(n, 2);
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines[1], text.lines().nth(1).unwrap());
        for k in [0, 2] {
            let l: SweepLine = serde_json::from_str(lines[k]).unwrap();
            assert_eq!(l.model_sha256, "m0del");
            assert_eq!(l.family_sha256, "f-ucs-speed");
            assert_eq!(
                SweepLine {
                    model_sha256: String::new(),
                    family_sha256: String::new(),
                    ..l
                },
                a
            );
            assert_eq!(
                lines[k].replace(
                    ",\"model_sha256\":\"m0del\",\"family_sha256\":\"f-ucs-speed\"",
                    ""
                ),
                text.lines().next().unwrap()
            );
        }
        let (again, n) = stamp_model(&out, "aaaa", "other", &family);
        assert_eq!((again.as_str(), n), (out.as_str(), 0));
        // A line stamped with its model before (session 33) gets its family, the model kept.
        let (model_only, _) = stamp_model(&text, "aaaa", "m0del", &|_, _| None);
        let (both, n) = stamp_model(&model_only, "aaaa", "other", &family);
        assert_eq!((both.as_str(), n), (out.as_str(), 2));
    }

    #[test]
    fn lines_of_one_value_pool_and_a_seed_run_twice_or_another_config_is_an_error() {
        let s = sweep(vec![
            line("speed", 1.0, &[1, 2], &[10.0, 12.0]),
            line("speed", 0.5, &[1, 2], &[9.0, 11.0]),
            line("speed", 1.0, &[3], &[14.0]),
            line("speed", 0.5, &[3], &[13.0]),
        ])
        .unwrap();
        assert_eq!(s.values.len(), 2);
        assert_eq!(s.values[0].seeds, vec![1, 2, 3]);
        assert!((s.values[0].mean() - 12.0).abs() < 1e-12);
        assert_eq!(change(&s, 1.0, 0.5).unwrap().n, (3, 3));
        let err = sweep(vec![
            line("speed", 1.0, &[1, 2], &[10.0, 12.0]),
            line("speed", 1.0, &[2], &[12.0]),
        ])
        .err()
        .unwrap()
        .to_string();
        assert!(err.contains("s.jsonl line 2: seed 2 already run"), "{err}");
        let mut other = line("speed", 0.5, &[1], &[9.0]);
        other.config_sha256 = "0123".into();
        let err = sweep(vec![line("speed", 1.0, &[1], &[10.0]), other])
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains("line 2: configuration config 0123 differs from line 1"),
            "{err}"
        );
        let mut short = line("speed", 1.0, &[1, 2], &[10.0, 12.0]);
        short.peaks.pop();
        let err = sweep(vec![short]).err().unwrap().to_string();
        assert!(err.contains("line 1: 1 peaks"), "{err}");
    }

    #[test]
    fn student_t_quantiles() {
        assert_eq!(t975(3), 3.182);
        assert!((t975(60) - 2.000).abs() < 0.003);
        assert!((t975(120) - 1.980).abs() < 0.003);
        assert!(t975(0).is_infinite());
    }

    #[test]
    fn a_sweep_seed_runs_once_and_any_change_to_what_it_reads_runs_it_again() {
        let mut base = shipped();
        let dir = std::env::temp_dir().join(format!("shale-dem-seed-runs-{}", std::process::id()));
        base.cache_dir = dir.clone();
        let ucs = TestKind::Ucs;
        let key = |s: &Study| seed_key(s, ucs, 0.0, true, 1);
        let at = |param: &str, v: f64| swept(&base, ucs, param, v).unwrap();
        let base_key = key(&base);
        // A rate line at the pipeline's speed, a resolution line at the default size and a
        // timestep line at the engine's own timestep are the base simulation.
        assert_eq!(key(&at("speed", base.ucs.platen_speed)), base_key);
        assert_eq!(key(&at("rmin", base.raw.specimen.rmin_mm)), base_key);
        assert_eq!(key(&at("dt_safety", base.sim.dt_safety)), base_key);
        // Every change to what the simulation reads is another run.
        let mut weaker = base.clone();
        weaker.raw.matrix.tensile_mpa *= 1.01;
        let pl = |s: &Study| seed_key(s, TestKind::PointLoad, 0.0, true, 1);
        let pl_finer = swept(&base, TestKind::PointLoad, "rmin", 0.35).unwrap();
        let keys = [
            base_key.clone(),
            key(&at("speed", base.ucs.platen_speed / 2.0)),
            key(&at("rmin", 0.35)),
            key(&at("dt_safety", 0.35)),
            seed_key(&base, ucs, 90.0, true, 1),
            seed_key(&base, ucs, 0.0, false, 1),
            seed_key(&base, ucs, 0.0, true, 2),
            key(&weaker),
            pl(&base),
            pl(&pl_finer),
        ];
        let distinct: std::collections::HashSet<&String> = keys.iter().collect();
        assert_eq!(distinct.len(), keys.len(), "{keys:#?}");
        // A kept run reads back to the bit, through `run_seed` without simulating.
        assert!(saved(&base, &base_key).is_none());
        let run = SeedRun {
            key: base_key.clone(),
            peak: 13.979_876_543_21,
            particles: 3923,
            wall_s: 78.25,
            steps: 290_640,
            cracks: CrackCounts {
                tensile_matrix: 412,
                shear_matrix: 37,
                tensile_joint: 95,
                shear_joint: 8,
            },
        };
        save(&base, &run).unwrap();
        assert_eq!(saved(&base, &base_key), Some(run.clone()));
        let (back, read) = run_seed(&base, ucs, 0.0, true, 1).unwrap();
        assert!(read);
        assert_eq!(back, run);
        // A file in the key's place holding another run's result is not taken for this run,
        // nor one that does not parse.
        let other = SeedRun {
            key: keys[6].clone(),
            ..run.clone()
        };
        let path = seed_file(&base, &base_key);
        std::fs::write(&path, serde_json::to_string(&other).unwrap()).unwrap();
        assert!(saved(&base, &base_key).is_none());
        std::fs::write(&path, "{\"key\": ").unwrap();
        assert!(saved(&base, &base_key).is_none());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_bad_line_is_an_error_naming_file_and_line() {
        let dir = std::env::temp_dir().join(format!("shale-dem-studies-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = serde_json::to_string(&line("speed", 0.1, &[1], &[1.0])).unwrap();
        std::fs::write(dir.join("a.jsonl"), format!("{good}\n{{\"test\": 3}}\n")).unwrap();
        let err = format!("{:#}", load(&dir).err().unwrap());
        assert!(err.contains("a.jsonl line 2"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn crack_counts_per_seed_round_trip_and_older_lines_without_them_still_load() {
        let mut with = line("speed", 0.1, &[1, 2], &[1.0, 2.0]);
        with.cracks = vec![
            crate::lab::CrackCounts {
                tensile_matrix: 3,
                shear_matrix: 1,
                tensile_joint: 7,
                shear_joint: 0,
            },
            crate::lab::CrackCounts::default(),
        ];
        let text = serde_json::to_string(&with).unwrap();
        assert!(text.contains("\"tensile_joint\":7"), "{text}");
        assert_eq!(serde_json::from_str::<SweepLine>(&text).unwrap(), with);
        // A line as written before the counts were recorded: no "cracks" key.
        let old = serde_json::to_string(&line("speed", 0.1, &[1], &[1.0])).unwrap();
        assert!(!old.contains("cracks"), "{old}");
        assert!(serde_json::from_str::<SweepLine>(&old)
            .unwrap()
            .cracks
            .is_empty());
    }

    /// The three UCS resolution studies of one model, at 0.7 and 0.495 mm on the same twelve
    /// packings per size: the isotropic matrix `BASE` (then 12% weaker), the laminae across
    /// the load 0.90 of it at both sizes, the laminae along it `par` of it, each specimen off
    /// by a jitter.
    fn decomposed(par: [f64; 2], jitter: [f64; 2]) -> Vec<Sweep> {
        let study = |orientation: &str, laminated: bool, share: [f64; 2], jit: [f64; 2]| {
            let lines = [(0.7, 1.0, 0), (0.495, 0.88, 1)]
                .map(|(r, size, k)| {
                    let mut l = line("rmin", r, &SEEDS, &moved(size * share[k], jit[k]));
                    l.orientation = orientation.into();
                    l.laminated = laminated;
                    l
                })
                .to_vec();
            let mut s = sweep(lines).unwrap();
            s.file = format!("{orientation}-{laminated}.jsonl");
            s
        };
        vec![
            study("parallel", true, par, jitter),
            study("perpendicular", true, [0.9, 0.9], [jitter[1], jitter[0]]),
            study("perpendicular", false, [1.0, 1.0], [0.0, 0.0]),
        ]
    }

    #[test]
    fn a_share_of_the_matrix_strength_hidden_in_the_orientations_is_found_and_none_where_none_moves(
    ) {
        // The parallel share rises from 0.56 to 0.66 one doubling finer, each specimen off by
        // 2-3%: found, with the perpendicular's 0.90 at both sizes not.
        let study = shipped();
        let d = anisotropy(&decomposed([0.56, 0.66], [0.02, 0.03])).unwrap();
        let sizes = d.sizes.clone();
        assert_eq!(sizes.len(), 2);
        assert_eq!(sizes[0].rmin_mm, 0.7, "coarsest first");
        assert!((sizes[0].parallel.ratio - 0.56).abs() < 0.005, "{sizes:?}");
        assert!((sizes[1].parallel.ratio - 0.66).abs() < 0.005, "{sizes:?}");
        assert!((sizes[0].perpendicular.ratio - 0.90).abs() < 0.005);
        assert_eq!(sizes[0].parallel.n, 12);
        assert!((sizes[0].anisotropy() - 0.90 / 0.56).abs() < 0.02);
        let par = ShareChange::between(&sizes[0].parallel, &sizes[1].parallel);
        assert!(par.measured() && par.lo > 0.05 && par.hi < 0.15, "{par:?}");
        let perp = ShareChange::between(&sizes[0].perpendicular, &sizes[1].perpendicular);
        assert!(
            !perp.measured() && perp.lo < 0.0 && perp.hi > 0.0,
            "{perp:?}"
        );
        let text = anisotropy_statement(&study, d);
        assert!(text.contains("the parallel share rises by +0.10"), "{text}");
        assert!(
            text.contains("the perpendicular share moves, not measurably,"),
            "{text}"
        );
        assert!(
            text.contains("anisotropy the discretization makes"),
            "{text}"
        );
        assert!(text.contains("parallel-true.jsonl"), "{text}");
        // The synthetic studies name another config than the shipped one, and say so.
        assert!(
            text.contains("ran on another configuration (config abcdef012345)"),
            "{text}"
        );

        // The same scatter, both shares fixed: nothing is found and nothing is said of the
        // discretization.
        let d = anisotropy(&decomposed([0.60, 0.60], [0.02, 0.03])).unwrap();
        let sizes = d.sizes.clone();
        for c in [
            ShareChange::between(&sizes[0].parallel, &sizes[1].parallel),
            ShareChange::between(&sizes[0].perpendicular, &sizes[1].perpendicular),
        ] {
            assert!(!c.measured(), "{c:?}");
        }
        let text = anisotropy_statement(&study, d);
        assert!(!text.contains("rises") && !text.contains("falls"), "{text}");
        assert!(!text.contains("discretization"), "{text}");
    }

    #[test]
    fn the_decomposition_pairs_only_the_same_packings_and_only_studies_of_one_model() {
        let mut sweeps = decomposed([0.56, 0.66], [0.02, 0.03]);
        // Seed 3 packed another specimen for the parallel study at 0.7 mm: left out there.
        let k = sweeps[0].values[0]
            .seeds
            .iter()
            .position(|s| *s == 3)
            .unwrap();
        sweeps[0].values[0].particles[k] += 1;
        let sizes = anisotropy(&sweeps).unwrap().sizes;
        assert_eq!(sizes[0].parallel.n, 11);
        assert_eq!(sizes[0].perpendicular.n, 12);
        assert_eq!(sizes[1].parallel.n, 12);
        // Without the isotropic study, or with one of another model, there is nothing to say.
        assert!(anisotropy(&sweeps[..2]).is_none());
        for l in sweeps[2].lines.iter_mut() {
            l.config_sha256 = "0123".into();
        }
        assert!(anisotropy(&sweeps).is_none());
    }
}
