//! The report's input: a typed, fully computed study result, and helpers that fill its
//! derived parts from `analysis`.
//!
//! Units are in the field names (`_mpa`, `_kn`, `_s`); strains are dimensionless.

use serde::{Deserialize, Serialize};

use crate::analysis::{mean, Finding, R2Budget, Stats, StatsError};
use crate::data::{LabData, Orientation, Printed};

use super::error::ReportError;

/// Which virtual test a row, picture or statistic belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TestKind {
    /// Uniaxial compression.
    Ucs,
    /// Point load.
    PointLoad,
}

impl TestKind {
    /// Both tests, UCS first.
    pub const ALL: [TestKind; 2] = [TestKind::Ucs, TestKind::PointLoad];

    /// The snake_case name used in files and serde.
    pub fn as_str(self) -> &'static str {
        match self {
            TestKind::Ucs => "ucs",
            TestKind::PointLoad => "point_load",
        }
    }

    /// A human name.
    pub fn title(self) -> &'static str {
        match self {
            TestKind::Ucs => "UCS",
            TestKind::PointLoad => "Point load",
        }
    }
}

/// Where the numbers come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// SHA-256 of the configuration file the study ran from, lowercase hex.
    pub config_sha256: String,
    /// Git commit of the code (with a `-dirty` suffix if the tree had changes).
    pub git_commit: String,
    /// Master random seed.
    pub seed: u64,
    /// Version of the crate that produced the results.
    pub code_version: String,
    /// Wall time of the run, s.
    pub wall_time_s: f64,
    /// Simulated twins behind the report, and how many were read back from the twin cache of
    /// an earlier run with the same configuration and code (their wall time is not in
    /// `wall_time_s`).
    #[serde(default)]
    pub simulations: usize,
    #[serde(default)]
    pub resumed: usize,
    /// When the run finished, as text (ISO 8601 expected, shown as given).
    pub created: String,
}

/// One UCS specimen: lab, our simulated twin, and the paper's PFC2D result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UcsRow {
    /// Specimen key (`lab-data/ucs.csv`).
    pub sample_id: String,
    /// Loading direction relative to the lamination.
    pub orientation: Orientation,
    /// Lab UCS, MPa.
    pub lab_mpa: f64,
    /// Our simulated UCS, MPa.
    pub sim_mpa: f64,
    /// The paper's PFC2D UCS (Table 8), MPa, where it prints one.
    pub paper_pfc_mpa: Option<f64>,
    /// Lab modulus of elasticity, MPa, where the paper prints one.
    pub lab_e_mpa: Option<f64>,
    /// Our simulated modulus, MPa.
    pub sim_e_mpa: f64,
}

/// One point-load specimen: lab and our simulated twin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlRow {
    /// Specimen key (`lab-data/point_load.csv`; not the UCS specimen of the same name).
    pub sample_id: String,
    /// Loading direction relative to the lamination.
    pub orientation: Orientation,
    /// Lab failure load, kN.
    pub lab_force_kn: f64,
    /// Simulated failure load, kN.
    pub sim_force_kn: f64,
    /// Lab point load index Is50, MPa, as the pipeline chose to compare it (Table 1's printed
    /// values do not follow ISRM from its sizes and loads: see the audit).
    pub lab_is50_mpa: f64,
    /// Simulated point load index Is50, MPa.
    pub sim_is50_mpa: f64,
}

/// Agreement statistics of one test within one orientation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GroupStats {
    /// The test.
    pub test: TestKind,
    /// The orientation.
    pub orientation: Orientation,
    /// Number of specimens in the group.
    pub n: usize,
    /// The statistics (failure load for point load), `None` when they cannot be computed.
    pub stats: Option<Stats>,
    /// Why not, when `stats` is `None`.
    pub unavailable: Option<String>,
}

/// Agreement statistics of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyStats {
    /// UCS, lab vs simulated, MPa.
    pub ucs: Stats,
    /// Point load failure force, lab vs simulated, kN.
    pub point_load: Stats,
    /// The same per test and orientation (UCS parallel, UCS perpendicular, PL parallel, PL
    /// perpendicular).
    pub by_orientation: Vec<GroupStats>,
}

impl StudyStats {
    /// All statistics from the rows (UCS on strength, point load on failure force).
    pub fn compute(ucs: &[UcsRow], point_load: &[PlRow]) -> Result<StudyStats, StatsError> {
        let [ucs_pairs, pl_pairs] = triples(ucs, point_load);
        let all = |pairs: &[(Orientation, f64, f64)]| {
            let lab: Vec<f64> = pairs.iter().map(|p| p.1).collect();
            let sim: Vec<f64> = pairs.iter().map(|p| p.2).collect();
            Stats::compute(&lab, &sim)
        };
        let mut by_orientation = Vec::new();
        for (test, pairs) in [
            (TestKind::Ucs, &ucs_pairs),
            (TestKind::PointLoad, &pl_pairs),
        ] {
            for orientation in Orientation::ALL {
                let group: Vec<(Orientation, f64, f64)> = pairs
                    .iter()
                    .copied()
                    .filter(|p| p.0 == orientation)
                    .collect();
                let (stats, unavailable) = match all(&group) {
                    Ok(s) => (Some(s), None),
                    Err(e) => (None, Some(e.to_string())),
                };
                by_orientation.push(GroupStats {
                    test,
                    orientation,
                    n: group.len(),
                    stats,
                    unavailable,
                });
            }
        }
        Ok(StudyStats {
            ucs: all(&ucs_pairs)?,
            point_load: all(&pl_pairs)?,
            by_orientation,
        })
    }
}

/// Table 7 of the paper as printed (MPa, with the decimals it was printed with).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PrintedTable7 {
    /// Lab mean UCS.
    pub lab_mean_mpa: Printed,
    /// Lab standard deviation.
    pub lab_sd_mpa: Printed,
    /// PFC mean UCS.
    pub pfc_mean_mpa: Printed,
    /// PFC standard deviation.
    pub pfc_sd_mpa: Printed,
}

/// The paper's own numbers, for side-by-side comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperNumbers {
    /// Table 7 as printed.
    pub table7_printed: PrintedTable7,
    /// The determination coefficient stated in the abstract and conclusions (0.99).
    pub r2_printed: Printed,
    /// Table 7 and R2 recomputed from Table 8 (lab column vs PFC column, all rows).
    pub table8_recomputed: Stats,
}

impl PaperNumbers {
    /// The printed Table 7 and R2 from the lab data, and their recomputation from Table 8.
    pub fn from_lab(lab: &LabData) -> Result<PaperNumbers, StatsError> {
        let lab_ucs: Vec<f64> = lab.paper_pfc.iter().map(|r| r.lab_ucs_mpa.value).collect();
        let pfc_ucs: Vec<f64> = lab.paper_pfc.iter().map(|r| r.pfc_ucs_mpa.value).collect();
        Ok(PaperNumbers {
            table7_printed: PrintedTable7 {
                lab_mean_mpa: lab.summary.lab_mean_mpa.value,
                lab_sd_mpa: lab.summary.lab_sd_mpa.value,
                pfc_mean_mpa: lab.summary.pfc_mean_mpa.value,
                pfc_sd_mpa: lab.summary.pfc_sd_mpa.value,
            },
            r2_printed: lab.summary.r2.value,
            table8_recomputed: Stats::compute(&lab_ucs, &pfc_ucs)?,
        })
    }
}

/// One stress-strain curve of a simulated UCS specimen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Specimen key (a `sample_id` of the UCS rows).
    pub sample_id: String,
    /// Loading direction relative to the lamination.
    pub orientation: Orientation,
    /// Axial strain, dimensionless (compression positive).
    pub strain: Vec<f64>,
    /// Axial stress, MPa (compression positive), one per strain.
    pub stress_mpa: Vec<f64>,
    /// The lab modulus of the same specimen, MPa, drawn dashed for comparison.
    pub lab_e_mpa: Option<f64>,
}

impl Curve {
    /// The peak: (strain at the highest stress, highest stress in MPa); `None` when empty.
    pub fn peak(&self) -> Option<(f64, f64)> {
        self.strain
            .iter()
            .zip(&self.stress_mpa)
            .fold(None, |best: Option<(f64, f64)>, (e, s)| match best {
                Some((_, b)) if b >= *s => best,
                _ => Some((*e, *s)),
            })
    }
}

/// A failure picture of a simulated specimen, as SVG text made elsewhere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Picture {
    /// The test.
    pub test: TestKind,
    /// Loading direction relative to the lamination.
    pub orientation: Orientation,
    /// A standalone SVG document (an XML prolog is allowed; scripts and network references
    /// are not).
    pub svg: String,
    /// What it shows.
    pub caption: String,
}

/// Perpendicular-to-parallel ratio of one quantity's means, dimensionless.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnisotropyRatio {
    /// What is averaged (e.g. `mean UCS`).
    pub quantity: String,
    /// Lab ratio.
    pub lab: f64,
    /// Simulated ratio.
    pub sim: f64,
    /// The paper's PFC2D ratio, where it has the numbers (UCS only).
    pub paper_pfc: Option<f64>,
}

/// Strength anisotropy of the shale: perpendicular over parallel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Anisotropy {
    /// Mean UCS perpendicular / mean UCS parallel.
    pub ucs: AnisotropyRatio,
    /// Mean Is50 perpendicular / mean Is50 parallel (the ISRM strength anisotropy index
    /// Ia(50)).
    pub point_load: AnisotropyRatio,
}

fn ratio_of_means(values: &[(Orientation, f64)], what: &str) -> Result<f64, ReportError> {
    let of = |o: Orientation| -> Result<f64, ReportError> {
        let v: Vec<f64> = values
            .iter()
            .filter(|(oo, _)| *oo == o)
            .map(|(_, x)| *x)
            .collect();
        mean(&v).map_err(|e| ReportError::Invalid(format!("{what}, {o}: {e}")))
    };
    let par = of(Orientation::Parallel)?;
    if par == 0.0 {
        return Err(ReportError::Invalid(format!(
            "{what}: the parallel mean is zero, no ratio"
        )));
    }
    Ok(of(Orientation::Perpendicular)? / par)
}

impl Anisotropy {
    /// The ratios from the rows; each orientation must have at least one row. The paper's
    /// UCS ratio is given only when every UCS row has a paper PFC value.
    pub fn compute(ucs: &[UcsRow], point_load: &[PlRow]) -> Result<Anisotropy, ReportError> {
        let pick = |f: &dyn Fn(&UcsRow) -> f64| -> Vec<(Orientation, f64)> {
            ucs.iter().map(|r| (r.orientation, f(r))).collect()
        };
        let paper: Option<Vec<(Orientation, f64)>> = ucs
            .iter()
            .map(|r| r.paper_pfc_mpa.map(|p| (r.orientation, p)))
            .collect();
        let paper_pfc = match paper {
            Some(p) => Some(ratio_of_means(&p, "paper PFC UCS")?),
            None => None,
        };
        let pl = |f: &dyn Fn(&PlRow) -> f64| -> Vec<(Orientation, f64)> {
            point_load.iter().map(|r| (r.orientation, f(r))).collect()
        };
        Ok(Anisotropy {
            ucs: AnisotropyRatio {
                quantity: "mean UCS".to_string(),
                lab: ratio_of_means(&pick(&|r| r.lab_mpa), "lab UCS")?,
                sim: ratio_of_means(&pick(&|r| r.sim_mpa), "simulated UCS")?,
                paper_pfc,
            },
            point_load: AnisotropyRatio {
                quantity: "mean Is50".to_string(),
                lab: ratio_of_means(&pl(&|r| r.lab_is50_mpa), "lab Is50")?,
                sim: ratio_of_means(&pl(&|r| r.sim_is50_mpa), "simulated Is50")?,
                paper_pfc: None,
            },
        })
    }
}

/// One micro-parameter of the model, next to the paper's value (Tables 5-6) where it has one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MicroParameter {
    /// The group (e.g. `smooth joint (laminae)`, `flat joint (matrix)`).
    pub group: String,
    /// The parameter.
    pub name: String,
    /// Our value, in `unit`.
    pub value: f64,
    /// Unit of `value` and `paper_value` (empty for dimensionless).
    pub unit: String,
    /// The paper's value in the same unit, where it prints one.
    pub paper_value: Option<f64>,
}

/// One calibrated parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibratedParameter {
    /// The parameter.
    pub name: String,
    /// Its unit (empty for dimensionless).
    pub unit: String,
    /// Starting value.
    pub initial: f64,
    /// Calibrated value.
    pub calibrated: f64,
    /// Standard error of its log from the search's own points (`calibrate::SearchPrecision`):
    /// how precisely the noise between nearby points lets the search place it. `None` when not
    /// measured (files written before session 24, two-stage searches).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search_se: Option<f64>,
    /// Lower bound of the search, if any.
    pub lower: Option<f64>,
    /// Upper bound of the search, if any.
    pub upper: Option<f64>,
}

/// One macro-property target of the calibration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationTarget {
    /// The property (e.g. `UCS parallel`).
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// The lab target.
    pub target: f64,
    /// What the calibrated model gives.
    pub achieved: f64,
    /// Allowed absolute deviation, in `unit`.
    pub tolerance: f64,
    /// Whether `|achieved - target| <= tolerance`.
    pub hit: bool,
    /// Reported, not fitted: the search's objective left it out (`calibration.fit_moduli =
    /// false`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub reported_only: bool,
    /// The search's local response surface at the calibrated point: `d ln(achieved) /
    /// d ln(parameter)` for each of `Calibration::parameters`, in their order (`None`: no
    /// surface was measured, or the target was not fitted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slopes: Option<Vec<f64>>,
    /// The scatter (SD of the log) of nearby points about that surface.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<f64>,
    /// Why a missed target was missed ([`crate::analysis::misses`]), filled when the record is
    /// read for a report (a calibration writes none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub why: Option<String>,
}

/// The objective after one calibration iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationIteration {
    /// Iteration number.
    pub iteration: usize,
    /// Objective value (dimensionless; lower is better).
    pub objective: f64,
    /// Whether it is the coarse stage's, on scaled-down specimens against size-scaled
    /// targets (so not comparable with a full-size objective).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub coarse: bool,
}

/// The calibration of micro-parameters to the lab targets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// How it was done, in words.
    pub method: String,
    /// The parameters searched.
    pub parameters: Vec<CalibratedParameter>,
    /// The targets, hit or missed.
    pub targets: Vec<CalibrationTarget>,
    /// Objective per iteration.
    pub iterations: Vec<CalibrationIteration>,
    /// The distance (in the log of any parameter) from the calibrated point within which lie
    /// the points the targets' `slopes` were fitted over (`None`: no surface).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface_radius: Option<f64>,
}

/// Whether a protocol's simulated values are predictions or were fitted to the very values
/// they are compared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProtocolKind {
    /// The simulated values were not fitted to the specimens they are compared with.
    Prediction,
    /// Each simulated value was fitted to its own lab value (the paper's protocol): its R2
    /// measures the fit, not predictive skill; the leave-one-out R2 measures the latter.
    Fit,
}

/// Leave-one-out predictions of a protocol: each specimen predicted from a calibration that
/// did not see it. Aligned with the protocol's rows (`ucs_sim_mpa[i]` belongs to `ucs[i]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Loo {
    /// How the left-out predictions were made, in words.
    pub method: String,
    /// Left-out prediction of each UCS row, MPa.
    pub ucs_sim_mpa: Vec<f64>,
    /// Left-out prediction of each point-load row, kN.
    pub pl_sim_kn: Vec<f64>,
    /// Statistics of the left-out predictions against the lab.
    pub stats: StudyStats,
}

/// One way of producing simulated twins of the lab specimens (the paper's parameters as
/// published, a rock-level calibration, a per-specimen fit), with its Tables 7-8 rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Protocol {
    /// Short key for files and anchors: `published`, `rock`, `specimen`.
    pub key: String,
    /// Human title.
    pub title: String,
    /// Prediction or fit.
    pub kind: ProtocolKind,
    /// What was done, in words.
    pub description: String,
    /// UCS specimens under this protocol.
    pub ucs: Vec<UcsRow>,
    /// Point-load specimens under this protocol.
    pub point_load: Vec<PlRow>,
    /// Agreement statistics of the rows.
    pub stats: StudyStats,
    /// Leave-one-out predictions, when the protocol was calibrated.
    pub loo: Option<Loo>,
}

/// The R2 budgets (`analysis::budget`) of UCS strength and point-load failure force of a
/// prediction's rows; `None` for a test whose rows give none (too few, or no lab spread).
pub fn budgets(ucs: &[UcsRow], point_load: &[PlRow]) -> [Option<R2Budget>; 2] {
    let [u, p] = triples(ucs, point_load);
    [R2Budget::compute(&u).ok(), R2Budget::compute(&p).ok()]
}

/// (orientation, lab, simulated) of every UCS row (strength, MPa) and point-load row
/// (failure force, kN).
fn triples(ucs: &[UcsRow], point_load: &[PlRow]) -> [Vec<(Orientation, f64, f64)>; 2] {
    [
        ucs.iter()
            .map(|r| (r.orientation, r.lab_mpa, r.sim_mpa))
            .collect(),
        point_load
            .iter()
            .map(|r| (r.orientation, r.lab_force_kn, r.sim_force_kn))
            .collect(),
    ]
}

impl Protocol {
    /// The R2 budgets of a prediction ([`budgets`]). A fit has none: its twins were fitted to
    /// the lab values, so their scatter is not the model's.
    pub fn budgets(&self) -> [Option<R2Budget>; 2] {
        match self.kind {
            ProtocolKind::Prediction => budgets(&self.ucs, &self.point_load),
            ProtocolKind::Fit => [None, None],
        }
    }
}

/// Everything the report shows. Filled by the pipeline; the report shows these numbers and
/// only what follows from them (differences, ratios, fit lines), never numbers of its own.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReportInput {
    /// Where the numbers come from.
    pub provenance: Provenance,
    /// UCS specimens.
    pub ucs: Vec<UcsRow>,
    /// Point-load specimens.
    pub point_load: Vec<PlRow>,
    /// Agreement statistics ([`StudyStats::compute`] of the rows).
    pub stats: StudyStats,
    /// The paper's own numbers ([`PaperNumbers::from_lab`]).
    pub paper: PaperNumbers,
    /// Lab-data audit findings (`analysis::audit`).
    pub audit: Vec<Finding>,
    /// Stress-strain curves of the simulated UCS specimens.
    pub curves: Vec<Curve>,
    /// Failure pictures.
    pub pictures: Vec<Picture>,
    /// Strength anisotropy ([`Anisotropy::compute`] of the rows).
    pub anisotropy: Anisotropy,
    /// Micro-parameters of the model.
    pub micro_parameters: Vec<MicroParameter>,
    /// "What makes them differ": paragraphs of plain text.
    pub discrepancy: Vec<String>,
    /// The calibration, when one was run.
    pub calibration: Option<Calibration>,
    /// Every protocol the run computed, in order. When present, the first is the primary one
    /// and its rows and statistics are `ucs`, `point_load` and `stats` above.
    #[serde(default)]
    pub protocols: Vec<Protocol>,
}

/// Relative closeness for consistency checks of derived numbers.
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

fn same_stats(a: &Stats, b: &Stats) -> bool {
    a.n == b.n
        && same(a.lab_mean, b.lab_mean)
        && same(a.lab_sd, b.lab_sd)
        && same(a.sim_mean, b.sim_mean)
        && same(a.sim_sd, b.sim_sd)
        && same(a.r2, b.r2)
        && same(a.pearson_r2, b.pearson_r2)
        && same(a.rmse, b.rmse)
        && same(a.bias, b.bias)
}

fn check_finite(what: &str, x: f64) -> Result<(), ReportError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(ReportError::Invalid(format!("{what} is not finite ({x})")))
    }
}

fn check_unique<'a>(what: &str, ids: impl Iterator<Item = &'a str>) -> Result<(), ReportError> {
    let mut seen = std::collections::BTreeSet::new();
    for id in ids {
        if !seen.insert(id) {
            return Err(ReportError::Invalid(format!(
                "{what}: sample_id {id} appears twice"
            )));
        }
    }
    Ok(())
}

/// Finite numbers and unique specimens in a set of rows; `ctx` prefixes every message
/// (empty for the top level, `protocol 'rock': ` for a protocol).
fn check_rows(ctx: &str, ucs: &[UcsRow], point_load: &[PlRow]) -> Result<(), ReportError> {
    check_unique(
        &format!("{ctx}ucs"),
        ucs.iter().map(|r| r.sample_id.as_str()),
    )?;
    check_unique(
        &format!("{ctx}point_load"),
        point_load.iter().map(|r| r.sample_id.as_str()),
    )?;
    for r in ucs {
        let id = &r.sample_id;
        check_finite(&format!("{ctx}ucs {id} lab_mpa"), r.lab_mpa)?;
        check_finite(&format!("{ctx}ucs {id} sim_mpa"), r.sim_mpa)?;
        check_finite(&format!("{ctx}ucs {id} sim_e_mpa"), r.sim_e_mpa)?;
        if let Some(p) = r.paper_pfc_mpa {
            check_finite(&format!("{ctx}ucs {id} paper_pfc_mpa"), p)?;
        }
        if let Some(e) = r.lab_e_mpa {
            check_finite(&format!("{ctx}ucs {id} lab_e_mpa"), e)?;
        }
    }
    for r in point_load {
        let id = &r.sample_id;
        check_finite(
            &format!("{ctx}point_load {id} lab_force_kn"),
            r.lab_force_kn,
        )?;
        check_finite(
            &format!("{ctx}point_load {id} sim_force_kn"),
            r.sim_force_kn,
        )?;
        check_finite(
            &format!("{ctx}point_load {id} lab_is50_mpa"),
            r.lab_is50_mpa,
        )?;
        check_finite(
            &format!("{ctx}point_load {id} sim_is50_mpa"),
            r.sim_is50_mpa,
        )?;
    }
    Ok(())
}

/// Check that `given` is [`StudyStats::compute`] of the rows. `what` names the statistics
/// (`stats`, `loo.stats`) and `rows` the values they must come from (`the rows`).
fn check_study_stats(
    ctx: &str,
    what: &str,
    given: &StudyStats,
    ucs: &[UcsRow],
    point_load: &[PlRow],
    rows: &str,
) -> Result<(), ReportError> {
    let recomputed = StudyStats::compute(ucs, point_load)
        .map_err(|e| ReportError::Invalid(format!("{ctx}statistics of {rows}: {e}")))?;
    for (test, given, expected) in [
        ("ucs", &given.ucs, &recomputed.ucs),
        ("point_load", &given.point_load, &recomputed.point_load),
    ] {
        if !same_stats(given, expected) {
            return Err(ReportError::Invalid(format!(
                "{ctx}{what}.{test} does not match {rows}: given {given:?}, {rows} give \
                 {expected:?}"
            )));
        }
    }
    for g in &given.by_orientation {
        let Some(expected) = recomputed
            .by_orientation
            .iter()
            .find(|e| e.test == g.test && e.orientation == g.orientation)
        else {
            continue;
        };
        let agrees = g.n == expected.n
            && match (&g.stats, &expected.stats) {
                (Some(a), Some(b)) => same_stats(a, b),
                (None, None) => true,
                _ => false,
            };
        if !agrees {
            return Err(ReportError::Invalid(format!(
                "{ctx}{what}.by_orientation {} {} does not match {rows}",
                g.test.as_str(),
                g.orientation
            )));
        }
    }
    Ok(())
}

/// Whether two sets of study statistics agree (to rounding).
fn same_study_stats(a: &StudyStats, b: &StudyStats) -> bool {
    let same_group = |x: &GroupStats, y: &GroupStats| {
        x.test == y.test
            && x.orientation == y.orientation
            && x.n == y.n
            && match (&x.stats, &y.stats) {
                (Some(p), Some(q)) => same_stats(p, q),
                (None, None) => true,
                _ => false,
            }
    };
    same_stats(&a.ucs, &b.ucs)
        && same_stats(&a.point_load, &b.point_load)
        && a.by_orientation.len() == b.by_orientation.len()
        && a.by_orientation
            .iter()
            .zip(&b.by_orientation)
            .all(|(x, y)| same_group(x, y))
}

/// Where two row lists first differ, in words; `None` when they are equal.
fn first_difference<T: PartialEq + std::fmt::Debug>(
    what: &str,
    a: &[T],
    b: &[T],
) -> Option<String> {
    if a.len() != b.len() {
        return Some(format!("{} {what} rows against {}", a.len(), b.len()));
    }
    a.iter()
        .zip(b)
        .position(|(x, y)| x != y)
        .map(|i| format!("{what} row {}: {:?} against {:?}", i + 1, a[i], b[i]))
}

impl ProtocolKind {
    /// The snake_case name used in files and serde (`prediction`, `fit`).
    pub fn as_str(self) -> &'static str {
        match self {
            ProtocolKind::Prediction => "prediction",
            ProtocolKind::Fit => "fit",
        }
    }

    /// What the kind means for the protocol's R2, in words for the report.
    pub fn meaning(self) -> &'static str {
        match self {
            ProtocolKind::Prediction => "not fitted to the values it is compared with",
            ProtocolKind::Fit => "fitted to these very values: not a prediction",
        }
    }
}

impl Protocol {
    /// The protocol's rows with each simulated value replaced by its leave-one-out
    /// prediction; `None` without LOO or when the lengths do not match.
    pub fn loo_rows(&self) -> Option<(Vec<UcsRow>, Vec<PlRow>)> {
        let loo = self.loo.as_ref()?;
        if loo.ucs_sim_mpa.len() != self.ucs.len() || loo.pl_sim_kn.len() != self.point_load.len() {
            return None;
        }
        let ucs = self
            .ucs
            .iter()
            .zip(&loo.ucs_sim_mpa)
            .map(|(r, s)| UcsRow {
                sim_mpa: *s,
                ..r.clone()
            })
            .collect();
        let point_load = self
            .point_load
            .iter()
            .zip(&loo.pl_sim_kn)
            .map(|(r, s)| PlRow {
                sim_force_kn: *s,
                ..r.clone()
            })
            .collect();
        Some((ucs, point_load))
    }
}

/// Whether a protocol key can name files and anchors as it is.
fn valid_key(key: &str) -> bool {
    !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

impl ReportInput {
    /// Check that the input can be reported without contradicting itself: finite numbers,
    /// unique specimens, curves that pair up, statistics and anisotropy equal to what the
    /// rows give, calibration hits consistent with their tolerances, and protocols that
    /// agree with their rows, their leave-one-out predictions and the top level.
    pub fn validate(&self) -> Result<(), ReportError> {
        check_finite("provenance.wall_time_s", self.provenance.wall_time_s)?;
        check_rows("", &self.ucs, &self.point_load)?;
        check_study_stats(
            "",
            "stats",
            &self.stats,
            &self.ucs,
            &self.point_load,
            "the rows",
        )?;
        let anisotropy = Anisotropy::compute(&self.ucs, &self.point_load)?;
        for (what, a, b) in [
            ("ucs", &self.anisotropy.ucs, &anisotropy.ucs),
            (
                "point_load",
                &self.anisotropy.point_load,
                &anisotropy.point_load,
            ),
        ] {
            let paper_ok = match (a.paper_pfc, b.paper_pfc) {
                (Some(x), Some(y)) => same(x, y),
                (None, None) => true,
                _ => false,
            };
            if !(same(a.lab, b.lab) && same(a.sim, b.sim) && paper_ok) {
                return Err(ReportError::Invalid(format!(
                    "anisotropy.{what} does not match the rows: given {a:?}, the rows give {b:?}"
                )));
            }
        }
        for c in &self.curves {
            if c.strain.len() != c.stress_mpa.len() {
                return Err(ReportError::Invalid(format!(
                    "curve {}: {} strains but {} stresses",
                    c.sample_id,
                    c.strain.len(),
                    c.stress_mpa.len()
                )));
            }
            if c.strain.len() < 2 {
                return Err(ReportError::Invalid(format!(
                    "curve {}: fewer than two points",
                    c.sample_id
                )));
            }
            for (i, (e, s)) in c.strain.iter().zip(&c.stress_mpa).enumerate() {
                check_finite(&format!("curve {} strain[{i}]", c.sample_id), *e)?;
                check_finite(&format!("curve {} stress_mpa[{i}]", c.sample_id), *s)?;
            }
            if let Some(e) = c.lab_e_mpa {
                check_finite(&format!("curve {} lab_e_mpa", c.sample_id), e)?;
            }
        }
        for m in &self.micro_parameters {
            check_finite(&format!("micro-parameter {}", m.name), m.value)?;
            if let Some(p) = m.paper_value {
                check_finite(&format!("micro-parameter {} paper_value", m.name), p)?;
            }
        }
        if let Some(cal) = &self.calibration {
            for t in &cal.targets {
                check_finite(&format!("calibration target {}", t.name), t.achieved)?;
                check_finite(&format!("calibration target {}", t.name), t.target)?;
                let within = (t.achieved - t.target).abs() <= t.tolerance;
                if within != t.hit {
                    return Err(ReportError::Invalid(format!(
                        "calibration target {}: hit = {} but |{} - {}| {} {}",
                        t.name,
                        t.hit,
                        t.achieved,
                        t.target,
                        if within { "<=" } else { ">" },
                        t.tolerance
                    )));
                }
            }
            for it in &cal.iterations {
                check_finite(
                    &format!("calibration objective at iteration {}", it.iteration),
                    it.objective,
                )?;
            }
        }
        self.validate_protocols()
    }

    /// The protocol part of [`ReportInput::validate`].
    fn validate_protocols(&self) -> Result<(), ReportError> {
        let mut keys = std::collections::BTreeSet::new();
        for (i, p) in self.protocols.iter().enumerate() {
            if !valid_key(&p.key) {
                return Err(ReportError::Invalid(format!(
                    "protocol {} (\"{}\"): key '{}' must be non-empty ASCII letters, digits, \
                     '-' or '_' (it names files and anchors)",
                    i + 1,
                    p.title,
                    p.key
                )));
            }
            if !keys.insert(p.key.as_str()) {
                return Err(ReportError::Invalid(format!(
                    "protocol '{}' appears more than once (keys must be unique)",
                    p.key
                )));
            }
            let ctx = format!("protocol '{}': ", p.key);
            check_rows(&ctx, &p.ucs, &p.point_load)?;
            // The lab side is the same whatever the protocol.
            for r in &p.ucs {
                if let Some(top) = self.ucs.iter().find(|t| t.sample_id == r.sample_id) {
                    if top.orientation != r.orientation || !same(top.lab_mpa, r.lab_mpa) {
                        return Err(ReportError::Invalid(format!(
                            "{ctx}ucs {} has lab {} MPa, {} but the top-level row has {} MPa, {}",
                            r.sample_id, r.lab_mpa, r.orientation, top.lab_mpa, top.orientation
                        )));
                    }
                }
            }
            for r in &p.point_load {
                if let Some(top) = self.point_load.iter().find(|t| t.sample_id == r.sample_id) {
                    if top.orientation != r.orientation || !same(top.lab_force_kn, r.lab_force_kn) {
                        return Err(ReportError::Invalid(format!(
                            "{ctx}point_load {} has lab {} kN, {} but the top-level row has {} \
                             kN, {}",
                            r.sample_id,
                            r.lab_force_kn,
                            r.orientation,
                            top.lab_force_kn,
                            top.orientation
                        )));
                    }
                }
            }
            if i == 0 {
                let differs = first_difference("ucs", &p.ucs, &self.ucs)
                    .or_else(|| first_difference("point_load", &p.point_load, &self.point_load));
                if let Some(d) = differs {
                    return Err(ReportError::Invalid(format!(
                        "{ctx}the first protocol is the primary one and must equal the top-level \
                         ucs, point_load and stats, but it differs from the top level: {d}"
                    )));
                }
                if !same_study_stats(&p.stats, &self.stats) {
                    return Err(ReportError::Invalid(format!(
                        "{ctx}the first protocol is the primary one, but its stats differ from \
                         the top-level stats"
                    )));
                }
            }
            check_study_stats(&ctx, "stats", &p.stats, &p.ucs, &p.point_load, "its rows")?;
            if let Some(loo) = &p.loo {
                for (what, n_values, n_rows, unit) in [
                    ("loo.ucs_sim_mpa", loo.ucs_sim_mpa.len(), p.ucs.len(), "UCS"),
                    (
                        "loo.pl_sim_kn",
                        loo.pl_sim_kn.len(),
                        p.point_load.len(),
                        "point-load",
                    ),
                ] {
                    if n_values != n_rows {
                        return Err(ReportError::Invalid(format!(
                            "{ctx}{what} has {n_values} values but the protocol has {n_rows} \
                             {unit} rows"
                        )));
                    }
                }
                for (r, x) in p.ucs.iter().zip(&loo.ucs_sim_mpa) {
                    check_finite(&format!("{ctx}loo.ucs_sim_mpa of {}", r.sample_id), *x)?;
                }
                for (r, x) in p.point_load.iter().zip(&loo.pl_sim_kn) {
                    check_finite(&format!("{ctx}loo.pl_sim_kn of {}", r.sample_id), *x)?;
                }
                let (ucs, point_load) = p.loo_rows().ok_or_else(|| {
                    ReportError::Invalid(format!("{ctx}leave-one-out values do not pair up"))
                })?;
                check_study_stats(
                    &ctx,
                    "loo.stats",
                    &loo.stats,
                    &ucs,
                    &point_load,
                    "the leave-one-out predictions",
                )?;
            }
        }
        Ok(())
    }
}
