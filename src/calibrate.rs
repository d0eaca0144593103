//! Rock-level calibration: one set of micro-parameters fitted to the lab's group targets
//! (mean Young's modulus and mean UCS per orientation, mean point-load failure force per
//! orientation), replacing the paper's trial and error by a method.
//!
//! The method works in log space on the chosen knobs (positive micro-parameters):
//! 0. The stiffness stage (PFC practice: stiffness to the moduli first): steps 1-3 below on
//!    the stiffness knobs alone against the two moduli alone, the strengths held at their
//!    start values ([`Problem::stiffness_stage`]). The moduli are smooth functions of the
//!    stiffnesses and barely depend on the strengths; the peaks are noisy (a packing takes
//!    another failure path between nearby parameter points), and fitted together from the
//!    start the stiffness knobs absorbed that noise. Then steps 1-3 on every knob against
//!    every target, from where it ended.
//! 1. Evaluate the start point (the config's `[matrix]` and `[lamination]`).
//! 2. Similarity steps. A bonded packing with linear contacts is self-similar: scaling every
//!    stiffness by k scales the moduli by k and leaves the peaks alone; scaling every strength
//!    by s scales the peaks by s (in the quasi-static limit). So the stiffness knobs move
//!    together by the mean log error of the moduli, the strength knobs by that of the peaks;
//!    repeated once while it helps.
//! 3. Levenberg-Marquardt on the log residuals r = ln(sim / target), Jacobian by central
//!    differences (two evaluations per knob, all in parallel; a difference point better than
//!    the best is moved to at once), Broyden updates after accepted steps, a fresh Jacobian
//!    after two rejected steps; steps capped at a factor of 2. It stops when every target is
//!    within tolerance, when two steps from a fresh Jacobian fail (the noise floor), when two
//!    accepted steps gain under 2%, or at the iteration limit. A point whose simulation fails
//!    (the engine goes unstable or refuses the setup) scores as failed: a step to it is
//!    rejected, and a knob with a failed difference point is differenced one-sidedly from the
//!    best point (held for that Jacobian if both of its points failed); only a failed start
//!    point stops the search.
//! 4. Optionally, and not validated yet (`calibration.coarse_scale`; off in the shipped config,
//!    docs/NOTEBOOK.md), steps 1-3 run first on specimens
//!    scaled down in size, an eighth of the cost at half size, against the same moduli and
//!    UCS and size-scaled point-load forces; then 1-3 again at full size from where that
//!    ended, starting from the coarse Jacobian and refreshing it on the coarse specimens
//!    (at full size once two steps from a fresh coarse one fail). The coarse stage finds the
//!    region, the similarity steps at full size take out most of the size effect, and the
//!    few full-size iterations what is left.
//!
//! Every evaluation runs the UCS test in both orientations on the same `seeds` specimens and
//! the point-load test on the same `point_load_seeds` blocks (common random numbers: packing
//! noise is the same at every point, so it cannot steer the search; a block's failure force
//! also scatters from one parameter point to the next, as a chaotic system's outcome does, and
//! only more blocks average that out: they are cheap),
//! all simulations of an evaluation (and of all finite-difference points) in parallel with
//! rayon, the longest first. One serial engine per simulation: the result does not depend on
//! the thread count.

use crate::config::{RawConfig, Study};
use crate::data::{LabData, Orientation};
use crate::report::model::{
    CalibratedParameter, Calibration, CalibrationIteration, CalibrationTarget,
};
use crate::simulate::{simulate, TestKind};
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// A micro-parameter the calibration may move. All are positive and moved in log space.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Knob {
    /// Flat-joint effective modulus (`matrix.emod_gpa`).
    MatrixEmod,
    /// Smooth-joint normal stiffness (`lamination.kn_gpa_per_m`); the shear stiffness moves
    /// with it (their ratio is kept).
    JointKn,
    /// Smooth-joint shear stiffness alone (`lamination.ks_gpa_per_m`).
    JointKs,
    /// Flat-joint tensile strength (`matrix.tensile_mpa`).
    MatrixTensile,
    /// Flat-joint cohesion (`matrix.cohesion_mpa`).
    MatrixCohesion,
    /// Smooth-joint tensile strength (`lamination.tensile_mpa`).
    JointTensile,
    /// Smooth-joint cohesion (`lamination.cohesion_mpa`).
    JointCohesion,
    /// Both smooth-joint strengths at once (`lamination.tensile_mpa`, read and set; the
    /// cohesion moves with it, their ratio kept as the start point has it). Tying the
    /// cohesion to the tensile strength removes a direction the lab targets barely read
    /// while the cohesion is far above what the joints see: left free, the session-21 search
    /// put it at 100 times the tensile strength, where no compressed joint under a
    /// point-load tip can break in shear (docs/NOTEBOOK.md, "The joint cohesion and the point-load
    /// tail").
    JointStrength,
    /// The effective spacing of the smooth-joint planes (`lamination.spacing_mm`): a length,
    /// neither a stiffness nor a strength, so the similarity steps leave it alone. The UCS
    /// anisotropy follows it and barely any strength (docs/NOTEBOOK.md, session 22).
    LaminaSpacing,
    /// The matrix's strength fabric (`matrix.across_strength_ratio`, 1 where unset): the bond
    /// strengths across the laminae over those along them. A ratio, so the similarity steps
    /// leave it alone; it reads the UCS anisotropy at every disc size, where the joints'
    /// strengths barely do (docs/NOTEBOOK.md, session 42).
    Fabric,
}

impl Knob {
    pub fn name(self) -> &'static str {
        match self {
            Knob::MatrixEmod => "matrix.emod_gpa",
            Knob::JointKn => "lamination.kn_gpa_per_m",
            Knob::JointKs => "lamination.ks_gpa_per_m",
            Knob::MatrixTensile => "matrix.tensile_mpa",
            Knob::MatrixCohesion => "matrix.cohesion_mpa",
            Knob::JointTensile => "lamination.tensile_mpa",
            Knob::JointCohesion => "lamination.cohesion_mpa",
            Knob::JointStrength => "lamination.tensile_mpa (cohesion tied)",
            Knob::LaminaSpacing => "lamination.spacing_mm",
            Knob::Fabric => "matrix.across_strength_ratio",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Knob::MatrixEmod => "GPa",
            Knob::JointKn | Knob::JointKs => "GPa/m",
            Knob::LaminaSpacing => "mm",
            Knob::Fabric => "",
            _ => "MPa",
        }
    }

    fn is_stiffness(self) -> bool {
        matches!(self, Knob::MatrixEmod | Knob::JointKn | Knob::JointKs)
    }

    /// The log factor a similarity step moves this knob by: every stiffness by the mean log
    /// error of the moduli `re`, every strength by that of the peaks `rp` (each with the
    /// opposite sign), a length not at all (no similarity law scales it at fixed specimen
    /// size).
    fn similarity_log_step(self, re: f64, rp: f64) -> f64 {
        match self {
            Knob::LaminaSpacing | Knob::Fabric => 0.0,
            k if k.is_stiffness() => -re,
            _ => -rp,
        }
    }

    pub fn get(self, raw: &RawConfig) -> f64 {
        match self {
            Knob::MatrixEmod => raw.matrix.emod_gpa,
            Knob::JointKn => raw.lamination.kn_gpa_per_m,
            Knob::JointKs => raw.lamination.ks_gpa_per_m,
            Knob::MatrixTensile => raw.matrix.tensile_mpa,
            Knob::MatrixCohesion => raw.matrix.cohesion_mpa,
            Knob::JointTensile => raw.lamination.tensile_mpa,
            Knob::JointCohesion => raw.lamination.cohesion_mpa,
            Knob::JointStrength => raw.lamination.tensile_mpa,
            Knob::LaminaSpacing => raw.lamination.spacing_mm,
            Knob::Fabric => raw.matrix.across_strength_ratio.unwrap_or(1.0),
        }
    }

    pub fn set(self, raw: &mut RawConfig, v: f64) {
        match self {
            Knob::MatrixEmod => raw.matrix.emod_gpa = v,
            Knob::JointKn => {
                let l = &mut raw.lamination;
                set_keeping_ratio(&mut l.kn_gpa_per_m, &mut l.ks_gpa_per_m, v);
            }
            Knob::JointKs => raw.lamination.ks_gpa_per_m = v,
            Knob::MatrixTensile => raw.matrix.tensile_mpa = v,
            Knob::MatrixCohesion => raw.matrix.cohesion_mpa = v,
            Knob::JointTensile => raw.lamination.tensile_mpa = v,
            Knob::JointCohesion => raw.lamination.cohesion_mpa = v,
            Knob::JointStrength => {
                let l = &mut raw.lamination;
                set_keeping_ratio(&mut l.tensile_mpa, &mut l.cohesion_mpa, v);
            }
            Knob::LaminaSpacing => raw.lamination.spacing_mm = v,
            Knob::Fabric => raw.matrix.across_strength_ratio = Some(v),
        }
    }
}

/// Sets `lead` to `v` and moves `follower` with it, keeping `follower / lead`.
fn set_keeping_ratio(lead: &mut f64, follower: &mut f64, v: f64) {
    let ratio = *follower / *lead;
    *lead = v;
    *follower = v * ratio;
}

/// The knobs of the rock-level calibration: one per target.
pub const DEFAULT_KNOBS: [Knob; 6] = [
    Knob::MatrixEmod,
    Knob::JointKn,
    Knob::MatrixTensile,
    Knob::MatrixCohesion,
    Knob::JointTensile,
    Knob::JointCohesion,
];

/// Scales every strength of the matrix and the joints by `s` (the specimen-level adjustment).
pub fn scale_strengths(raw: &mut RawConfig, s: f64) {
    for k in [
        Knob::MatrixTensile,
        Knob::MatrixCohesion,
        Knob::JointTensile,
        Knob::JointCohesion,
    ] {
        k.set(raw, k.get(raw) * s);
    }
    if let Some(a) = raw.alternate_matrix.as_mut() {
        a.tensile_mpa *= s;
        a.cohesion_mpa *= s;
    }
}

/// Scales every stress-dimensioned parameter by `s` (the specimen-level adjustment of a
/// point-load twin): the strengths as [`scale_strengths`], the matrix and wall moduli and the
/// joint stiffnesses, both loading speeds by `sqrt(s)` and crack pacing's quiet times by
/// `1/sqrt(s)`. Dimensional analysis: with every
/// stiffness times `s` the timestep and the time to any displacement shrink by `sqrt(s)`
/// (density fixed), so the same number of steps reaches the same displacement, every force
/// is `s` times the unscaled one and the damping (a fraction of the net force) is unchanged.
/// The twin is the unscaled one with its forces times `s`: peaks scale exactly, where a
/// strength scale alone stops working once broken material carries load by contact stiffness
/// and friction. Genesis (its own modulus) and the packing are untouched.
pub fn scale_stresses(raw: &mut RawConfig, s: f64) {
    scale_strengths(raw, s);
    raw.matrix.emod_gpa *= s;
    raw.lamination.kn_gpa_per_m *= s;
    raw.lamination.ks_gpa_per_m *= s;
    if let Some(a) = raw.alternate_matrix.as_mut() {
        a.emod_gpa *= s;
    }
    raw.ucs_test.platen_speed_m_s *= s.sqrt();
    raw.point_load_test.speed_m_s *= s.sqrt();
    // Crack pacing's quiet time is a time: it shrinks by sqrt(s) with every other.
    for q in [
        &mut raw.ucs_test.pause_quiet_us,
        &mut raw.point_load_test.pause_quiet_us,
    ]
    .into_iter()
    .flatten()
    {
        *q /= s.sqrt();
    }
}

/// The `[calibration]` section of `pipeline.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCalibration {
    /// "off": run the `[matrix]`/`[lamination]` parameters only; "file": also run the
    /// calibrated parameters in `file` (made by `calibrate`); "run": calibrate first.
    #[serde(default = "default_mode")]
    pub mode: String,
    /// Where `calibrate` writes the parameters and the pipeline reads them (relative to the
    /// config file).
    #[serde(default = "default_file")]
    pub file: String,
    /// UCS specimens (seeds) per orientation in every evaluation.
    #[serde(default = "default_seeds")]
    pub seeds: usize,
    /// Point-load blocks per orientation in every evaluation (default: `seeds`).
    #[serde(default)]
    pub point_load_seeds: Option<usize>,
    #[serde(default = "default_iterations")]
    pub max_iterations: usize,
    /// Relative tolerance of every target.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Fixed (not fitted) matrix kn/ks of the calibrated set; omit to keep `matrix.kratio`.
    #[serde(default)]
    pub matrix_kratio: Option<f64>,
    /// The knobs moved; default: the six of [`DEFAULT_KNOBS`].
    #[serde(default)]
    pub knobs: Option<Vec<Knob>>,
    /// Two stages: the search first runs to its end (`max_iterations`) on specimens whose
    /// sides are this fraction of the config's (same discs, same lamination spacing: about
    /// `coarse_scale^3` of the cost), then goes on at full size from where it ended
    /// (`fine_iterations`), with the coarse stage's Jacobian, refreshed on coarse specimens
    /// when needed. Omit for one stage at full size.
    #[serde(default)]
    pub coarse_scale: Option<f64>,
    /// The iteration limit of the full-size stage after a coarse one.
    #[serde(default = "default_fine_iterations")]
    pub fine_iterations: usize,
    /// The search keeps the smooth joints' normal contact stiffness at most this times the
    /// matrix's at the mean disc pair (`lamination.kn_gpa_per_m` at most this times
    /// `matrix.emod_gpa / (R1 + R2)`, both per unit contact area, corrected for their
    /// `radius_mult`): a weak plane is not stiffer than the rock it cuts, and a stiffer joint
    /// only shrinks the timestep ([`Problem::joint_kn_max`]).
    #[serde(default = "default_joint_kn_max_ratio")]
    pub joint_kn_max_ratio: f64,
    /// The central differences' step in log space (each knob times `exp(+-h)`). The peaks
    /// are chaotic: a mean of a few specimens carries a log standard error (about 0.06 for 3
    /// UCS specimens, 0.3 for 4 point-load blocks), which a difference reads as a slope error
    /// of about that times sqrt(2) / (2 h). At 0.15 the point-load rows are noise (docs/NOTEBOOK.md:
    /// "The UCS and the point-load force have separate knobs").
    #[serde(default = "default_difference_step")]
    pub difference_step: f64,
    /// Whether the objective counts the two moduli (default: yes). With `false` the search
    /// fits the four peak means alone and reports the moduli: for a search on strengths
    /// alone, which moves a modulus only through the cracking before half the peak, a
    /// modulus miss no strength can close (the shipped model's parallel modulus is 1.63 times
    /// the lab's, the moduli's anisotropy the lab's reversed) otherwise steers the strengths.
    /// Refused with a stiffness knob.
    #[serde(default = "default_fit_moduli")]
    pub fit_moduli: bool,
}

fn default_mode() -> String {
    "off".into()
}
fn default_file() -> String {
    "calibrated.toml".into()
}
fn default_seeds() -> usize {
    2
}
fn default_iterations() -> usize {
    10
}
fn default_tolerance() -> f64 {
    0.05
}
fn default_fine_iterations() -> usize {
    4
}
fn default_joint_kn_max_ratio() -> f64 {
    1.0
}
fn default_difference_step() -> f64 {
    0.15
}
fn default_fit_moduli() -> bool {
    true
}

impl Default for RawCalibration {
    fn default() -> Self {
        RawCalibration {
            mode: default_mode(),
            file: default_file(),
            seeds: default_seeds(),
            point_load_seeds: None,
            max_iterations: default_iterations(),
            tolerance: default_tolerance(),
            matrix_kratio: None,
            knobs: None,
            coarse_scale: None,
            fine_iterations: default_fine_iterations(),
            joint_kn_max_ratio: default_joint_kn_max_ratio(),
            difference_step: default_difference_step(),
            fit_moduli: default_fit_moduli(),
        }
    }
}

impl RawCalibration {
    pub fn knobs(&self) -> Vec<Knob> {
        self.knobs.clone().unwrap_or_else(|| DEFAULT_KNOBS.to_vec())
    }

    /// The calibrated-parameter file, relative to the config file's folder.
    pub fn file_path(&self, config_path: &Path) -> PathBuf {
        config_path
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join(&self.file)
    }
}

/// The six group targets, in SI (Pa for moduli and UCS, N for point-load force).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Targets {
    /// [E parallel, E perpendicular, UCS parallel, UCS perpendicular, PL parallel, PL perp].
    pub values: [f64; 6],
}

pub const TARGET_NAMES: [&str; 6] = [
    "E parallel",
    "E perpendicular",
    "UCS parallel",
    "UCS perpendicular",
    "PL force parallel",
    "PL force perpendicular",
];

/// The targets each test of an evaluation gives (indices into [`TARGET_NAMES`]), in the order
/// of the tests: UCS parallel, UCS perpendicular, point load parallel, perpendicular.
const TEST_TARGETS: [&[usize]; 4] = [&[0, 2], &[1, 3], &[4], &[5]];

/// Display units of the targets and their factor from SI.
const TARGET_UNITS: [(&str, f64); 6] = [
    ("GPa", 1e-9),
    ("GPa", 1e-9),
    ("MPa", 1e-6),
    ("MPa", 1e-6),
    ("kN", 1e-3),
    ("kN", 1e-3),
];

impl Targets {
    /// Group means of the lab data. Fails if a group is empty.
    pub fn from_lab(lab: &LabData) -> anyhow::Result<Targets> {
        let mean = |v: Vec<f64>, what: &str| -> anyhow::Result<f64> {
            if v.is_empty() {
                bail!("calibration target {what}: no lab values");
            }
            Ok(v.iter().sum::<f64>() / v.len() as f64)
        };
        let mut values = [0.0; 6];
        for (k, o) in Orientation::ALL.iter().enumerate() {
            let name = o.as_str();
            values[k] = mean(
                lab.ucs
                    .iter()
                    .filter(|r| r.orientation == *o)
                    .filter_map(|r| r.e_mpa.map(|e| e.value * 1e6))
                    .collect(),
                &format!("E {name}"),
            )?;
            values[2 + k] = mean(
                lab.ucs
                    .iter()
                    .filter(|r| r.orientation == *o)
                    .map(|r| r.ucs_mpa.value * 1e6)
                    .collect(),
                &format!("UCS {name}"),
            )?;
            values[4 + k] = mean(
                lab.point_load
                    .iter()
                    .filter(|r| r.orientation == *o)
                    .map(|r| r.force_kn.value * 1e3)
                    .collect(),
                &format!("PL {name}"),
            )?;
        }
        Ok(Targets { values })
    }
}

/// One evaluated parameter point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Knob values (config units).
    pub values: Vec<f64>,
    /// The six simulated group means (SI), in the order of [`TARGET_NAMES`].
    pub sims: [f64; 6],
    /// Sum of squared log residuals (infinite when a simulation failed).
    pub objective: f64,
    /// The simulations of this point that failed (the engine went unstable or refused the
    /// setup), one line each: the point is scored as failed, so a step to it is rejected,
    /// rather than the calibration aborting.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failures: Vec<String>,
}

impl Evaluation {
    /// Whether every simulation of this point finished.
    pub fn ok(&self) -> bool {
        self.failures.is_empty()
    }
}

/// What the calibration cache holds for one simulation: its (modulus, peak), or why it
/// failed (an unstable run fails the same way when run again).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
enum SimRecord {
    Done((f64, f64)),
    Failed { failed: String },
}

/// What the calibration settings and the base config give before any simulation.
#[derive(Clone)]
pub struct Problem {
    pub base: RawConfig,
    pub config_path: PathBuf,
    pub knobs: Vec<Knob>,
    /// UCS specimens.
    pub seeds: Vec<u64>,
    /// Point-load blocks (the first of them are the UCS seeds).
    pub point_load_seeds: Vec<u64>,
    pub targets: Targets,
    pub tolerance: f64,
    pub max_iterations: usize,
    /// The knob values of the config itself (the paper's Tables 5-6 as shipped), which the
    /// report shows next to the calibrated ones whatever the start point was.
    pub config_values: Vec<f64>,
    /// A previous calibration the search starts from (`calibrate --start`): its path and
    /// SHA-256. `None`: it starts from the config's values.
    pub start: Option<(PathBuf, String)>,
    /// The coarse stage's specimen scale (`calibration.coarse_scale`); `None`: one stage.
    pub coarse_scale: Option<f64>,
    /// The full-size stage's iteration limit after a coarse stage.
    pub fine_iterations: usize,
    /// Which of the six targets ([`TARGET_NAMES`] order) the objective counts: all of them,
    /// but the two moduli alone in the stiffness stage ([`Problem::stiffness_stage`]).
    pub fitted: [bool; 6],
    /// `calibration.joint_kn_max_ratio`: the bound of [`Problem::joint_kn_max`].
    pub joint_kn_max_ratio: f64,
    /// `calibration.difference_step`: the central differences' log step.
    pub difference_step: f64,
}

/// A point's knob values in the search's log space.
fn log_knobs(values: &[f64]) -> DVector<f64> {
    DVector::from_iterator(values.len(), values.iter().map(|v| v.ln()))
}

/// The search's one inequality constraint, in log knob space: `x[kn] - x[emod] <= b` (the
/// joint normal stiffness at most a multiple of the matrix modulus), or `x[kn] <= b` when the
/// matrix modulus is not a knob of the problem.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bound {
    kn: usize,
    emod: Option<usize>,
    b: f64,
}

impl Bound {
    /// How far inside the bound a log point is (negative: outside).
    fn slack(&self, x: &DVector<f64>) -> f64 {
        self.b - x[self.kn] + self.emod.map_or(0.0, |e| x[e])
    }

    /// How far a log step moves towards the bound.
    fn towards(&self, step: &DVector<f64>) -> f64 {
        step[self.kn] - self.emod.map_or(0.0, |e| step[e])
    }

    /// Whether the point (knob values) lies inside, to rounding.
    fn admits(&self, values: &[f64]) -> bool {
        self.slack(&log_knobs(values)) >= -1e-9
    }

    /// Moves a log point outside the bound onto it, along the joint stiffness alone.
    fn project(&self, x: &mut DVector<f64>) {
        let s = self.slack(x);
        if s < 0.0 {
            x[self.kn] += s;
        }
    }

    /// A basis (columns) of the log steps that keep `x[kn] - x[emod]` fixed: every knob but
    /// the joint stiffness alone, the matrix modulus carrying the joint stiffness with it.
    fn along(&self, n: usize) -> DMatrix<f64> {
        let mut p = DMatrix::zeros(n, n - 1);
        for (c, k) in (0..n).filter(|&k| k != self.kn).enumerate() {
            p[(k, c)] = 1.0;
            if Some(k) == self.emod {
                p[(self.kn, c)] = 1.0;
            }
        }
        p
    }
}

/// Ends every calibration point-load simulation once its failure force is settled, so that
/// the calibration does not pay for the post-failure closure the report's tests draw. The
/// failure force is frozen at the first recorded point where the block has failed through
/// ([`crate::lab`]'s `drive`), so stopping at the next point (`post_peak_margin = 0`, shipped
/// 0.25) reads the same force by construction; a block that never fails through still stops
/// at `post_peak_closure_mm` past its peak.
///
/// The UCS test keeps its full stop: stopping it past the peak once below 80% of it (instead
/// of `ucs_test.stop_drop`, 60% shipped) was tried, and the perpendicular specimen of the
/// synthetic calibration test (20 x 40 mm) fell below 80% after a first peak of 23.24 MPa and
/// then carried 25.16 MPa, its UCS: the peak is known only once the specimen has failed
/// (`tests/lab`: `the_ucs_stop_ends_no_test_before_its_peak`).
pub fn stop_point_load_at_failure(raw: &mut RawConfig) {
    raw.point_load_test.post_peak_margin = 0.0;
}

/// The seeds of the calibration specimens, derived from the master seed only.
pub fn calibration_seeds(master: u64, n: usize) -> Vec<u64> {
    (0..n as u64)
        .map(|k| crate::pipeline::mix(master ^ 0xca11_b7a7_e000 ^ k))
        .collect()
}

/// Runs `f` on every job, on all of rayon's threads, handing the jobs out in the given order
/// (a pull queue, where `par_iter` would split the list in halves): the caller puts the long
/// jobs first. The results are in job order whichever thread ran each.
fn longest_first<J: Sync, R: Send>(jobs: &[J], f: impl Fn(&J) -> R + Sync) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let slots: Vec<std::sync::Mutex<Option<R>>> =
        jobs.iter().map(|_| std::sync::Mutex::new(None)).collect();
    rayon::scope(|s| {
        for _ in 0..rayon::current_num_threads().min(jobs.len()) {
            s.spawn(|_| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(k) else { break };
                let r = f(job);
                *slots[k].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
            });
        }
    });
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every job index below the length was taken by a worker")
        })
        .collect()
}

impl Problem {
    /// The problem of a loaded study and its lab data.
    pub fn new(study: &Study, lab: &LabData) -> anyhow::Result<Problem> {
        let c = study.raw.calibration.clone().unwrap_or_default();
        if c.seeds == 0 || c.point_load_seeds == Some(0) {
            bail!(
                "config {}: calibration.seeds and point_load_seeds must be at least 1",
                study.config_path.display()
            );
        }
        if !(c.tolerance > 0.0 && c.tolerance < 1.0) {
            bail!(
                "config {}: calibration.tolerance must be in (0, 1)",
                study.config_path.display()
            );
        }
        let mut base = study.raw.clone();
        if let Some(k) = c.matrix_kratio {
            base.matrix.kratio = k;
        }
        if let Some(s) = c.coarse_scale {
            // Below a third the point-load block (50 mm shipped) holds a handful of discs
            // and one or two laminae.
            if !(s > 0.3 && s < 1.0) {
                bail!(
                    "config {}: calibration.coarse_scale = {s}: must lie in (0.3, 1)",
                    study.config_path.display()
                );
            }
        }
        if !(c.joint_kn_max_ratio.is_finite() && c.joint_kn_max_ratio > 0.0) {
            bail!(
                "config {}: calibration.joint_kn_max_ratio = {}: must be positive",
                study.config_path.display(),
                c.joint_kn_max_ratio
            );
        }
        // Above ln 3 a difference point is a different rock, not a neighbour.
        if !(c.difference_step >= 0.01 && c.difference_step <= 1.1) {
            bail!(
                "config {}: calibration.difference_step = {}: must lie in [0.01, 1.1] (log space)",
                study.config_path.display(),
                c.difference_step
            );
        }
        let knobs = c.knobs();
        if let Some(k) = knobs.iter().find(|k| k.is_stiffness() && !c.fit_moduli) {
            bail!(
                "config {}: calibration.fit_moduli = false with the stiffness knob {}: a \
                 stiffness is fitted to the moduli",
                study.config_path.display(),
                k.name()
            );
        }
        let config_values = knobs.iter().map(|k| k.get(&base)).collect();
        Ok(Problem {
            joint_kn_max_ratio: c.joint_kn_max_ratio,
            difference_step: c.difference_step,
            coarse_scale: c.coarse_scale,
            fine_iterations: c.fine_iterations,
            base,
            config_path: study.config_path.clone(),
            config_values,
            start: None,
            knobs,
            seeds: calibration_seeds(study.seed, c.seeds),
            point_load_seeds: calibration_seeds(study.seed, c.point_load_seeds.unwrap_or(c.seeds)),
            targets: Targets::from_lab(lab)?,
            tolerance: c.tolerance,
            max_iterations: c.max_iterations,
            fitted: [c.fit_moduli, c.fit_moduli, true, true, true, true],
        })
    }

    /// Starts the search from the knob values of a previous calibration instead of the
    /// config's (a warm start after a change of protocol: the similarity steps and the first
    /// iterations from Tables 5-6 are not repeated). Every parameter a calibration fits (the
    /// six of [`DEFAULT_KNOBS`], and the joint shear stiffness when it is a knob) takes the
    /// file's value, whether this search moves it or not: with a subset of the knobs, the
    /// others stay where the previous calibration put them, not at the config's Tables 5-6
    /// (session 21 lost a run to that: the strengths alone from a calibrated file, the
    /// moduli of the Tables 5-6 stiffnesses, 50 times too soft, an objective of 31 that no
    /// strength could lower). Every other parameter (friction, spacing, ...) stays the
    /// config's. Fails if the file's contact models are not the config's.
    pub fn start_from(
        &mut self,
        file: &CalibratedFile,
        path: &Path,
        sha: &str,
    ) -> anyhow::Result<()> {
        if file.matrix.model != self.base.matrix.model {
            bail!(
                "calibration start {}: its matrix model is {:?}, the config's {:?}",
                path.display(),
                file.matrix.model,
                self.base.matrix.model
            );
        }
        let mut from = self.base.clone();
        from.matrix = file.matrix.clone();
        from.lamination = file.lamination.clone();
        let mut fitted: Vec<Knob> = DEFAULT_KNOBS.to_vec();
        fitted.extend(self.knobs.iter().filter(|k| !DEFAULT_KNOBS.contains(k)));
        for k in &fitted {
            let v = k.get(&from);
            if !(v.is_finite() && v > 0.0) {
                bail!(
                    "calibration start {}: {} = {v} (a knob must be positive)",
                    path.display(),
                    k.name()
                );
            }
            k.set(&mut self.base, v);
        }
        self.start = Some((path.to_path_buf(), sha.to_string()));
        Ok(())
    }

    /// The same problem on specimens whose sides are `s` times the config's (UCS specimen
    /// and point-load block; the discs, the laminae's spacing, the slab thickness, the
    /// loader tips and the loading speeds are the config's), with one stage. The modulus and
    /// UCS targets stay; the point-load force targets are times `s`, the force a block `s`
    /// times the size carries at the same stresses (the 2D force scales with the loaded
    /// length, the thickness is the same).
    ///
    /// The tips keep their size: with 2.5 mm tips on the half-size blocks (discs 1.4-2.3 mm
    /// across) the shipped problem's coarse stage stalled at an objective of 3.7 and the
    /// full-size stage began at 4.5, where with 5 mm tips they reached 0.19 and began at 2.1.
    pub fn scaled(&self, s: f64) -> Problem {
        let mut p = self.clone();
        let sp = &mut p.base.specimen;
        sp.ucs_width_mm *= s;
        sp.ucs_height_mm *= s;
        sp.pl_width_mm *= s;
        sp.pl_height_mm *= s;
        p.targets.values[4] *= s;
        p.targets.values[5] *= s;
        p.coarse_scale = None;
        p
    }

    /// This problem's coarse stage with its targets mapped onto the coarse specimens by what
    /// they were measured to give: each fitted target times `coarse / full`, the group means
    /// of one point on the coarse specimens and on the full-size ones (output space mapping).
    /// The point-load scaling of [`Problem::scaled`] assumes the forces go with the block's
    /// size at equal stresses, and the UCS none; measured (session 18, two points far apart),
    /// the half-size specimens were 1.48-1.54 times as strong in UCS and their blocks carried
    /// 1.38-1.80 times the full-size force (not 0.5), so the coarse optimum scored 0.14 on the
    /// coarse specimens and 2.62 at full size. The ratios are not constant, though: mapped at
    /// the shipped point (UCS 1.36 / 1.26, point load 1.19 / 1.99), the next coarse optimum
    /// had 1.40 / 1.68 and 1.93 / 3.52, and scored 0.62 coarse against 2.29 at full size
    /// (docs/NOTEBOOK.md, session 18); the mapping is measured once, at the start. `None` when a ratio
    /// of a fitted target is not finite and positive (a failed simulation).
    pub fn mapped(&self, s: f64, coarse: &[f64; 6], full: &[f64; 6]) -> Option<Problem> {
        let mut p = self.scaled(s);
        for k in 0..6 {
            if !self.fitted[k] {
                continue;
            }
            let q = coarse[k] / full[k];
            if !(q.is_finite() && q > 0.0) {
                return None;
            }
            p.targets.values[k] = self.targets.values[k] * q;
        }
        Some(p)
    }

    fn raw_at(&self, values: &[f64]) -> RawConfig {
        let mut raw = self.base.clone();
        // Every calibration block is kept, valid or not: the ISRM retest replaces an invalid
        // block by another packing, so the objective would jump wherever a knob step flips one
        // block's validity, and the finite-difference Jacobian would be taken across the jump
        // (tests/calibration.rs stalled 28% off the matrix modulus with retests on).
        raw.point_load_test.invalid_retests = 0;
        stop_point_load_at_failure(&mut raw);
        for (k, v) in self.knobs.iter().zip(values) {
            k.set(&mut raw, *v);
        }
        raw
    }

    /// The stiffness stage: the stiffness knobs alone, fitted to the two moduli alone, the
    /// other knobs held at the base config's values. PFC practice, and what the targets'
    /// noise asks for: the moduli are smooth functions of the stiffnesses and barely depend
    /// on the strengths (a modulus at half the peak is nearly elastic), while each peak jumps
    /// between nearby parameter points where a packing takes another failure path. Fitted
    /// together from the start, the stiffness knobs absorb that noise (tests/calibration.rs
    /// stalled with the matrix modulus 30-45% off; the moduli alone pinned both stiffnesses
    /// within 2.1%). `None` when the knobs are all stiffnesses or none are.
    pub fn stiffness_stage(&self) -> Option<Problem> {
        let stiff: Vec<Knob> = self
            .knobs
            .iter()
            .copied()
            .filter(|k| k.is_stiffness())
            .collect();
        if stiff.is_empty() || stiff.len() == self.knobs.len() {
            return None;
        }
        let mut p = self.clone();
        p.knobs = stiff;
        p.fitted = [true, true, false, false, false, false];
        Some(p)
    }

    /// The full knob values of a point of `sub` (a stage of this problem that may vary fewer
    /// knobs): the knobs it varies from `values`, the others from its base config.
    fn values_of(&self, sub: &Problem, values: &[f64]) -> Vec<f64> {
        self.knobs
            .iter()
            .map(|k| match sub.knobs.iter().position(|s| s == k) {
                Some(i) => values[i],
                None => k.get(&sub.base),
            })
            .collect()
    }

    /// The largest joint normal stiffness (GPa/m) the search admits at a matrix modulus of
    /// `emod_gpa`: `joint_kn_max_ratio` times the matrix bond's normal stiffness per unit area
    /// at the mean disc pair, `E / (R1 + R2)` with `R1 + R2 = rmin (1 + radius_ratio)` (radii
    /// uniform), scaled by the two models' `radius_mult` so that the two contact stiffnesses
    /// compare (the contact area of either is `2 radius_mult min(R1, R2) t`). At ratio 1 a
    /// joint contact is as stiff as the matrix contact it replaces and adds no compliance;
    /// above it the laminae would be stiffer than the rock, which no weak plane is, and the
    /// stable timestep shrinks (session 13's unbounded search drove the joints to 33 times the
    /// matrix and cut the timestep 3.1 times: docs/NOTEBOOK.md).
    pub fn joint_kn_max(&self, emod_gpa: f64) -> f64 {
        let s = &self.base.specimen;
        let pair_m = s.rmin_mm * 1e-3 * (1.0 + s.radius_ratio);
        self.joint_kn_max_ratio * emod_gpa / pair_m * self.base.matrix.radius_mult
            / self.base.lamination.radius_mult
    }

    /// The bound on the joint stiffness in this problem's log knob space; `None` when the
    /// joint normal stiffness is not one of its knobs.
    fn bound(&self) -> Option<Bound> {
        let kn = self.knobs.iter().position(|k| *k == Knob::JointKn)?;
        let emod = self.knobs.iter().position(|k| *k == Knob::MatrixEmod);
        // x[kn] - x[emod] <= ln(kn_max(E) / E); with the modulus fixed, x[kn] <= ln kn_max.
        let b = match emod {
            Some(_) => self.joint_kn_max(1.0).ln(),
            None => self.joint_kn_max(self.base.matrix.emod_gpa).ln(),
        };
        Some(Bound { kn, emod, b })
    }

    /// Whether a point (knob values) has its joint stiffness at the bound, to 0.1%.
    pub fn at_bound(&self, values: &[f64]) -> bool {
        self.bound()
            .is_some_and(|bd| bd.slack(&log_knobs(values)) < 1e-3)
    }

    /// Whether an evaluation runs test `t` (0, 1: UCS parallel, perpendicular; 2, 3: point
    /// load parallel, perpendicular): whether the objective counts any of its targets.
    fn runs(&self, t: usize) -> bool {
        TEST_TARGETS[t].iter().any(|&k| self.fitted[k])
    }

    /// How many targets the objective counts.
    fn n_fitted(&self) -> usize {
        self.fitted.iter().filter(|f| **f).count()
    }

    /// The log residuals ln(sim / target) of six group means, zero for a target this problem
    /// does not fit, NaN for a failed mean.
    pub fn residuals(&self, sims: &[f64; 6]) -> DVector<f64> {
        DVector::from_iterator(
            6,
            sims.iter()
                .zip(self.targets.values.iter())
                .zip(self.fitted)
                // A NaN mean (a failed simulation) stays NaN: `max` would make it 1e-30.
                .map(|((s, t), fitted)| {
                    if !fitted {
                        0.0
                    } else if s.is_nan() {
                        f64::NAN
                    } else {
                        (s.max(1e-30) / t).ln()
                    }
                }),
        )
    }

    /// Evaluates every point (knob values) with all its simulations in one parallel batch.
    pub fn evaluate(
        &self,
        points: &[Vec<f64>],
        bar: &ProgressBar,
        counter: &AtomicUsize,
    ) -> anyhow::Result<Vec<Evaluation>> {
        let configs: Vec<RawConfig> = points.iter().map(|v| self.raw_at(v)).collect();
        // The cache key of a simulation starts with its config as JSON.
        let raws: Vec<String> = configs
            .iter()
            .map(serde_json::to_string)
            .collect::<Result<_, _>>()?;
        let studies: Vec<Study> = configs
            .into_iter()
            .map(|raw| Study::from_raw(raw, &self.config_path, String::new()))
            .collect::<Result<_, _>>()?;
        let tests = [
            (TestKind::Ucs, 0.0),
            (TestKind::Ucs, 90.0),
            (TestKind::PointLoad, 0.0),
            (TestKind::PointLoad, 90.0),
        ];
        // Longest first (the perpendicular UCS test is the longest, point load the shortest):
        // with a few long jobs per batch on a few cores, the batch ends when its last job does.
        // A test whose targets this problem does not fit is not run (the stiffness stage runs
        // the UCS tests alone); its means stay NaN.
        let order = [1usize, 0, 3, 2];
        let jobs: Vec<(usize, usize, u64)> = order
            .iter()
            .filter(|&&t| self.runs(t))
            .flat_map(|&t| {
                let seeds = if t < 2 {
                    &self.seeds
                } else {
                    &self.point_load_seeds
                };
                (0..points.len()).flat_map(move |p| seeds.iter().map(move |s| (p, t, *s)))
            })
            .collect();
        let out = longest_first(&jobs, |&(p, t, seed)| -> anyhow::Result<SimRecord> {
            let (test, angle) = tests[t];
            // Every simulation is kept as soon as it finishes, keyed by everything that
            // defines it, so an interrupted calibration resumes without redoing it.
            let key = {
                use sha2::Digest;
                let text = format!(
                    "{}|{test:?}|{angle}|{seed}|{}",
                    raws[p],
                    crate::simulate::CODE_HASH
                );
                format!("{:x}", sha2::Sha256::digest(text.as_bytes()))
            };
            let path = studies[p]
                .cache_dir
                .join("calibration")
                .join(format!("{}.json", &key[..24]));
            if let Some(r) = std::fs::read_to_string(&path)
                .ok()
                .and_then(|t| serde_json::from_str::<SimRecord>(&t).ok())
            {
                bar.inc(1);
                return Ok(r);
            }
            let r = match simulate(&studies[p], test, angle, true, seed, |_| {}) {
                Ok((o, _)) => match (o.ucs, o.point_load) {
                    (Some(u), _) => SimRecord::Done((u.modulus(), u.ucs)),
                    (_, Some(pl)) => SimRecord::Done((0.0, pl.peak_force)),
                    _ => SimRecord::Done((f64::NAN, f64::NAN)),
                },
                // The engine failed at this point's values (went unstable, or refused the
                // setup): the point is scored as failed and the search goes on.
                Err(e) if e.downcast_ref::<crate::dem::SimError>().is_some() => SimRecord::Failed {
                    failed: format!(
                        "{test:?} at {angle} deg, seed {seed}, {}: {e:#}",
                        self.specimen(test)
                    ),
                },
                Err(e) => {
                    return Err(e.context(format!(
                        "calibration: {test:?} at {angle} deg, seed {seed}, {}, at {}",
                        self.specimen(test),
                        self.describe(&points[p])
                    )))
                }
            };
            counter.fetch_add(1, Ordering::Relaxed);
            bar.inc(1);
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir)?;
            }
            crate::simulate::write_atomic(&path, serde_json::to_string(&r)?.as_bytes())?;
            Ok(r)
        });
        // Each point's group means start at zero, those of a test not run at NaN.
        let mut zero = [0.0f64; 6];
        for (t, targets) in TEST_TARGETS.iter().enumerate() {
            if !self.runs(t) {
                targets.iter().for_each(|&k| zero[k] = f64::NAN);
            }
        }
        let mut sums = vec![zero; points.len()];
        let mut failures = vec![Vec::new(); points.len()];
        for (&(p, t, _), r) in jobs.iter().zip(out) {
            let (e, peak) = match r? {
                SimRecord::Done(r) => r,
                SimRecord::Failed { failed } => {
                    failures[p].push(failed);
                    (f64::NAN, f64::NAN)
                }
            };
            match t {
                0 | 1 => {
                    let n = self.seeds.len() as f64;
                    sums[p][t] += e / n;
                    sums[p][2 + t] += peak / n;
                }
                _ => sums[p][4 + (t - 2)] += peak / self.point_load_seeds.len() as f64,
            }
        }
        Ok(points
            .iter()
            .zip(sums)
            .zip(failures)
            .map(|((v, sims), failures)| self.score(v.clone(), sims, failures))
            .collect())
    }

    /// A point's evaluation from its group means: the objective is infinite when a
    /// simulation failed or a residual is not finite.
    fn score(&self, values: Vec<f64>, sims: [f64; 6], failures: Vec<String>) -> Evaluation {
        let r = self.residuals(&sims);
        let objective = if failures.is_empty() && r.iter().all(|x| x.is_finite()) {
            r.norm_squared()
        } else {
            f64::INFINITY
        };
        Evaluation {
            values,
            sims,
            objective,
            failures,
        }
    }

    /// The knob values of a point, by name, for messages.
    fn describe(&self, values: &[f64]) -> String {
        self.knobs
            .iter()
            .zip(values)
            .map(|(k, v)| format!("{} = {v:.6}", k.name()))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The specimen size of a test, for messages.
    fn specimen(&self, test: TestKind) -> String {
        let s = &self.base.specimen;
        let (w, h) = match test {
            TestKind::Ucs => (s.ucs_width_mm, s.ucs_height_mm),
            TestKind::PointLoad => (s.pl_width_mm, s.pl_height_mm),
        };
        format!("{w} x {h} mm specimen")
    }

    fn hits(&self, sims: &[f64; 6]) -> usize {
        sims.iter()
            .zip(self.targets.values.iter())
            .zip(self.fitted)
            .filter(|((s, t), fitted)| *fitted && ((*s - *t) / *t).abs() <= self.tolerance)
            .count()
    }
}

/// The outcome of a calibration.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Outcome {
    pub knobs: Vec<Knob>,
    /// The start point's evaluation (on the coarse specimens when there is a coarse stage).
    pub initial: Evaluation,
    /// The best full-size point.
    pub best: Evaluation,
    /// Best objective after each iteration (iteration 0 = start point), the coarse stage's
    /// first when there is one.
    pub history: Vec<f64>,
    /// How many entries of `history` are the coarse stage's (0: one stage at full size).
    pub coarse_iterations: usize,
    /// Iterations of the stiffness stage, which `history` does not show (its objective counts
    /// the two moduli alone); 0: no stiffness stage.
    #[serde(default)]
    pub stiffness_iterations: usize,
    /// Every evaluated point, in order (finite-difference points included).
    pub trace: Vec<Evaluation>,
    pub simulations: usize,
    /// Simulations of the evaluated points that failed (those points scored as failed).
    #[serde(default)]
    pub failed_simulations: usize,
    pub wall_s: f64,
    /// Why the iteration stopped (each stage's reason when there are two).
    pub stop: String,
    /// The coarse stage's target ratios (coarse over full-size group mean at the start point,
    /// [`Problem::mapped`]); `None`: one stage, or the coarse targets scaled by size alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coarse_map: Option<[f64; 6]>,
    /// How precisely the points evaluated locate the best one ([`search_precision`], within
    /// twice the difference step); `None` for a two-stage search (its coarse points ran on
    /// other specimens) or too few points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precision: Option<SearchPrecision>,
}

/// What one stage of the search ends with.
struct Stage {
    /// Its start point's evaluation.
    initial: Evaluation,
    best: Evaluation,
    history: Vec<f64>,
    /// The last Jacobian (log residuals by log knobs), for the next stage.
    jac: Option<DMatrix<f64>>,
    stop: String,
}

/// Runs the calibration. `bar` counts simulations.
pub fn calibrate(problem: &Problem, bar: &ProgressBar) -> anyhow::Result<Outcome> {
    let t0 = Instant::now();
    let counter = AtomicUsize::new(0);
    let x0: Vec<f64> = problem.knobs.iter().map(|k| k.get(&problem.base)).collect();
    let mut trace = Vec::new();
    let mut eval = |p: &Problem, points: &[Vec<f64>]| -> anyhow::Result<Vec<Evaluation>> {
        let e = p.evaluate(points, bar, &counter)?;
        if bar.is_hidden() {
            for x in &e {
                eprintln!(
                    "calibration: {:?} -> objective {:.5}",
                    x.values, x.objective
                );
                for f in &x.failures {
                    eprintln!("calibration:   failed: {f}");
                }
            }
        }
        // The trace holds every knob's value, those a stage holds fixed included.
        trace.extend(e.iter().map(|x| Evaluation {
            values: problem.values_of(p, &x.values),
            ..x.clone()
        }));
        Ok(e)
    };
    // The stiffness stage first, on the specimens of the first stage (the coarse ones when
    // there is a coarse stage).
    // A coarse stage aims at the lab targets mapped onto its specimens by the ratio of the
    // start point's group means there and at full size.
    let (first, coarse_map) = match problem.coarse_scale {
        None => (problem.clone(), None),
        Some(s) => {
            let scaled = problem.scaled(s);
            let f = eval(problem, std::slice::from_ref(&x0))?.remove(0);
            let c = eval(&scaled, std::slice::from_ref(&x0))?.remove(0);
            match problem.mapped(s, &c.sims, &f.sims) {
                Some(m) => {
                    let q: [f64; 6] = std::array::from_fn(|k| c.sims[k] / f.sims[k]);
                    (m, Some(q))
                }
                None => (scaled, None),
            }
        }
    };
    let (x0, stiffness) = match first.stiffness_stage() {
        Some(sp) => {
            // The start point scored on every target, the calibration's initial point: the
            // stiffness stage runs the UCS tests alone (its start reads them from the cache).
            let start = eval(&first, std::slice::from_ref(&x0))?.remove(0);
            let xs: Vec<f64> = sp.knobs.iter().map(|k| k.get(&sp.base)).collect();
            let st = search(
                &sp,
                None,
                xs,
                None,
                problem.max_iterations,
                "stiffness ",
                &mut eval,
                bar,
            )?;
            (problem.values_of(&sp, &st.best.values), Some((start, st)))
        }
        None => (x0, None),
    };
    let (initial, best, history, coarse_iterations, stop) = match problem.coarse_scale {
        None => {
            let one = search(
                problem,
                None,
                x0,
                None,
                problem.max_iterations,
                "",
                &mut eval,
                bar,
            )?;
            (one.initial, one.best, one.history, 0, one.stop)
        }
        Some(_) => {
            let coarse = &first;
            let coarse_stage = search(
                coarse,
                None,
                x0,
                None,
                problem.max_iterations,
                "coarse ",
                &mut eval,
                bar,
            )?;
            let second = search(
                problem,
                Some(coarse),
                coarse_stage.best.values.clone(),
                coarse_stage.jac,
                problem.fine_iterations,
                "full size ",
                &mut eval,
                bar,
            )?;
            let mut history = coarse_stage.history;
            let n = history.len();
            history.extend(second.history);
            let stop = format!(
                "coarse stage: {}; full size: {}",
                coarse_stage.stop, second.stop
            );
            (coarse_stage.initial, second.best, history, n, stop)
        }
    };
    // The start point is the one scored on every target before the stiffness stage.
    let (initial, stiffness_iterations, stop) = match stiffness {
        Some((start, st)) => (
            start,
            st.history.len(),
            format!("stiffness stage: {}; then: {stop}", st.stop),
        ),
        None => (initial, 0, stop),
    };
    let precision = match problem.coarse_scale {
        None => search_precision(problem, &trace, &best, 2.0 * problem.difference_step),
        Some(_) => None,
    };
    Ok(Outcome {
        knobs: problem.knobs.clone(),
        initial,
        best,
        precision,
        history,
        coarse_iterations,
        stiffness_iterations,
        failed_simulations: trace.iter().map(|e| e.failures.len()).sum(),
        trace,
        simulations: counter.load(Ordering::Relaxed),
        wall_s: t0.elapsed().as_secs_f64(),
        stop,
        coarse_map,
    })
}

/// One stage of the search on `problem`'s specimens, from `x0`: the start point, the
/// similarity steps, then Levenberg-Marquardt from `jac0` (or a Jacobian measured first).
/// Jacobians are measured on `jac_on`'s specimens when given (the coarse ones) until two
/// steps from a fresh one fail, then on `problem`'s.
#[allow(clippy::too_many_arguments)]
fn search(
    problem: &Problem,
    jac_on: Option<&Problem>,
    x0: Vec<f64>,
    jac0: Option<DMatrix<f64>>,
    max_iterations: usize,
    label: &str,
    eval: &mut impl FnMut(&Problem, &[Vec<f64>]) -> anyhow::Result<Vec<Evaluation>>,
    bar: &ProgressBar,
) -> anyhow::Result<Stage> {
    let n = problem.knobs.len();
    let log = log_knobs;
    let exp = |v: &DVector<f64>| v.iter().map(|x| x.exp()).collect::<Vec<f64>>();
    // The joint-stiffness bound ([`Problem::joint_kn_max`]): a start outside it (a warm start
    // from an unbounded calibration) is moved onto it, the joint stiffness alone.
    let bound = problem.bound();
    let x0 = match bound {
        Some(bd) if !bd.admits(&x0) => {
            let mut x = log(&x0);
            bd.project(&mut x);
            exp(&x)
        }
        _ => x0,
    };
    let mut best = eval(problem, &[x0])?.remove(0);
    if !best.ok() {
        bail!(
            "calibration: the start point ({}) failed, so there is nothing to search from: {}",
            problem.describe(&best.values),
            best.failures.join("; ")
        );
    }
    let initial = best.clone();
    let mut history = vec![best.objective];
    let status = |it: usize, e: &Evaluation| {
        bar.set_message(format!(
            "{label}iteration {it}: objective {:.4}, {}/{} targets within {:.0}%",
            e.objective,
            problem.hits(&e.sims),
            problem.n_fitted(),
            100.0 * problem.tolerance
        ))
    };
    status(0, &best);

    // Similarity steps: every stiffness by the mean modulus error, every strength by the mean
    // peak error, a length (the lamina spacing) not at all. Exact in the quasi-static,
    // scale-free limit; repeated while it helps (the second step corrects what the first
    // one's nonlinearity left), at most twice.
    // Only the errors the knobs move decide whether a step is worth its evaluation: in a
    // search on the strengths alone a modulus error, which no strength step reduces, would
    // keep buying steps of the size of the peak error, however small that is.
    let moves_stiffness = problem.knobs.iter().any(|k| k.is_stiffness());
    let moves_strength = problem
        .knobs
        .iter()
        .any(|k| k.similarity_log_step(0.0, 1.0) != 0.0);
    for _ in 0..2 {
        let r = problem.residuals(&best.sims);
        let (re, rp) = ((r[0] + r[1]) / 2.0, (r[2] + r[3] + r[4] + r[5]) / 4.0);
        let movable = [(moves_stiffness, re), (moves_strength, rp)]
            .into_iter()
            .filter(|(moves, _)| *moves)
            .fold(0.0_f64, |m, (_, e)| m.max(e.abs()));
        if !(re.is_finite() && rp.is_finite()) || movable < 0.02 {
            break;
        }
        let mut x: Vec<f64> = problem
            .knobs
            .iter()
            .zip(&best.values)
            .map(|(k, v)| v * k.similarity_log_step(re, rp).exp())
            .collect();
        // Every stiffness moves alike, so the joints stay inside their bound unless the
        // matrix modulus is not a knob.
        if let Some(bd) = bound.filter(|bd| !bd.admits(&x)) {
            let mut l = log(&x);
            bd.project(&mut l);
            x = exp(&l);
        }
        let e = eval(problem, &[x])?.remove(0);
        if e.objective >= best.objective {
            break;
        }
        best = e;
    }
    history.push(best.objective);
    status(1, &best);

    // Levenberg-Marquardt with a central-difference Jacobian and Broyden updates.
    let h = problem.difference_step;
    let mut jac = jac0;
    let mut lambda = 1e-2;
    let mut rejected = 0;
    // Whether the Jacobian is a finite-difference one at the current best point (refreshing
    // it again before the point moves would give the same matrix).
    let mut fresh = false;
    let mut stop = format!("iteration limit ({max_iterations})");
    // Objective before the last two accepted steps, for the stall test.
    let mut accepted: Vec<f64> = vec![best.objective];
    // Where the next Jacobian is measured: on the coarse specimens while their Jacobian
    // guides the steps, here once it does not.
    let mut jac_on = jac_on;
    for it in 2..=max_iterations.max(1) {
        if problem.hits(&best.sims) == problem.n_fitted() {
            stop = "every target within tolerance".to_string();
            break;
        }
        if rejected >= 2 && fresh {
            if jac_on.is_some() {
                // Two damped steps along a Jacobian just measured at this point on the
                // coarse specimens both failed: the coarse problem no longer describes this
                // one near here. Measure it on these specimens from now on.
                jac_on = None;
                fresh = false;
            } else {
                // Two damped steps along a Jacobian just measured at this point both failed:
                // what is left of the objective is below what the packing noise lets it
                // resolve.
                stop = "two steps from a fresh Jacobian rejected (noise floor)".to_string();
                break;
            }
        }
        if accepted.len() >= 3 {
            let a = accepted[accepted.len() - 3];
            let b = accepted[accepted.len() - 1];
            if a - b < 0.02 * a {
                stop = "the last two accepted steps gained less than 2%".to_string();
                break;
            }
        }
        let x = log(&best.values);
        let r = problem.residuals(&best.sims);
        if jac.is_none() || (rejected >= 2 && !fresh) {
            // Central differences: the forward and the backward point of every knob, in one
            // batch. On a noisy objective a forward difference alone reads the noise of two
            // points as a slope over h; the central one reads it over 2h and cancels the
            // curvature, and either point is a candidate step. tests/calibration.rs with two
            // specimens per test stopped at objective 0.173 (cohesion 35% off) when the step
            // from its forward-difference Jacobian scored 0.50 and the next 0.49; from the
            // central one the step went from 0.190 to 0.048, and the search on to 0.0013.
            let mut points: Vec<Vec<f64>> = Vec::with_capacity(2 * n + 1);
            // On other specimens the differences are taken from the point evaluated there.
            if jac_on.is_some() {
                points.push(best.values.clone());
            }
            for sign in [1.0, -1.0] {
                for k in 0..n {
                    let mut xk = x.clone();
                    xk[k] += sign * h;
                    points.push(exp(&xk));
                }
            }
            // Differences of residuals against the targets of the specimens they ran on
            // (the coarse problem's point-load targets are scaled).
            let on = jac_on.unwrap_or(problem);
            let mut evals = eval_admitted(on, bound, &points, eval)?;
            let r0 = match jac_on {
                Some(c) => c.residuals(&evals.remove(0).sims),
                None => r.clone(),
            };
            if !r0.iter().all(|x| x.is_finite()) {
                // The best point failed on the coarse specimens: measure at full size.
                jac_on = None;
                fresh = false;
                history.push(best.objective);
                status(it, &best);
                continue;
            }
            let j = central_jacobian(on, &r0, &evals, h);
            jac = Some(j);
            fresh = true;
            lambda = 1e-2;
            rejected = 0;
            // A difference point that beats the best is a step already paid for: move there.
            // The Jacobian stays valid (along that knob it is exact by construction).
            if let Some(e) = evals
                .into_iter()
                .filter(|e| jac_on.is_none() && e.objective < best.objective)
                .min_by(|a, b| a.objective.total_cmp(&b.objective))
            {
                best = e;
                accepted.push(best.objective);
                fresh = false;
                history.push(best.objective);
                status(it, &best);
                continue;
            }
        }
        let j = jac.as_ref().expect("Jacobian set above");
        // The damped least-squares step for residuals `r`, over every knob or (`along`: a
        // basis of the steps allowed) within a subspace.
        let lm = |along: Option<&DMatrix<f64>>, r: &DVector<f64>| -> Option<DVector<f64>> {
            let jp = match along {
                Some(p) => j * p,
                None => j.clone(),
            };
            let jtj = jp.transpose() * &jp;
            let mut a = jtj.clone();
            for k in 0..jtj.nrows() {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-6);
            }
            let g = jp.transpose() * r;
            let z = a.lu().solve(&(-g))?;
            Some(match along {
                Some(p) => p * z,
                None => z,
            })
        };
        // The joint-stiffness bound. A step that would cross it is cut short on it when the
        // point lies well inside (the linear model falls all along a damped step); from on or
        // near it (within 2% of the joint stiffness), the step moves the joint stiffness onto
        // it and then takes the least-squares step along it (the joint stiffness tied to the
        // matrix modulus: the constraint active). A step away from it is taken as it is.
        let step = match (bound, lm(None, &r)) {
            (Some(bd), Some(s)) if bd.towards(&s) > bd.slack(&x) => {
                let slack = bd.slack(&x).max(0.0);
                if slack >= 0.02 {
                    Some(&s * (slack / bd.towards(&s)))
                } else {
                    let mut onto = DVector::zeros(n);
                    onto[bd.kn] = slack;
                    let r_onto = &r + j * &onto;
                    lm(Some(&bd.along(n)), &r_onto).map(|z| z + onto)
                }
            }
            (_, s) => s,
        };
        let Some(step) = step else {
            lambda *= 10.0;
            rejected += 1;
            history.push(best.objective);
            continue;
        };
        let cap = 2f64.ln();
        let big = step.amax();
        let step = if big > cap { step * (cap / big) } else { step };
        // A step that ends on the bound may end a rounding error outside it.
        let mut xn = &x + &step;
        let step = match bound.filter(|bd| bd.slack(&xn) < 0.0) {
            Some(bd) => {
                bd.project(&mut xn);
                &xn - &x
            }
            None => step,
        };
        let e = eval(problem, &[exp(&xn)])?.remove(0);
        if e.objective < best.objective {
            // Broyden's rank-one update of the Jacobian along the accepted step.
            let rn = problem.residuals(&e.sims);
            let dj = (&rn - &r - j * &step) * step.transpose() / step.norm_squared();
            jac = Some(j + dj);
            fresh = false;
            best = e;
            accepted.push(best.objective);
            lambda = (lambda / 3.0).max(1e-4);
            rejected = 0;
        } else {
            lambda *= 4.0;
            rejected += 1;
        }
        history.push(best.objective);
        status(it, &best);
    }
    Ok(Stage {
        initial,
        best,
        history,
        jac,
        stop,
    })
}

/// Evaluates the points the bound admits; every other one (a difference point across the
/// joint-stiffness bound) gets a failed evaluation without being run, so that the Jacobian
/// differences that knob one-sidedly from inside ([`central_jacobian`]).
fn eval_admitted(
    on: &Problem,
    bound: Option<Bound>,
    points: &[Vec<f64>],
    eval: &mut impl FnMut(&Problem, &[Vec<f64>]) -> anyhow::Result<Vec<Evaluation>>,
) -> anyhow::Result<Vec<Evaluation>> {
    let inside = |v: &Vec<f64>| bound.is_none_or(|b| b.admits(v));
    let run: Vec<Vec<f64>> = points.iter().filter(|v| inside(v)).cloned().collect();
    let mut done = eval(on, &run)?.into_iter();
    Ok(points
        .iter()
        .map(|v| match inside(v) {
            true => done.next().expect("one evaluation per point run"),
            false => on.score(
                v.clone(),
                [f64::NAN; 6],
                vec!["outside the joint-stiffness bound (not run)".to_string()],
            ),
        })
        .collect())
}

/// The Jacobian (log residuals by log knobs) at a point with residuals `r0` from its
/// difference points on `on`'s specimens: `evals` holds the forward point of every knob
/// (log step `+h`), then the backward ones (`-h`). A point that failed (or scored no finite
/// residuals: `score` makes either an infinite objective) leaves a one-sided difference from
/// `r0`; if both of a knob's points failed, its column stays zero (the knob is held until the
/// next Jacobian).
pub fn central_jacobian(
    on: &Problem,
    r0: &DVector<f64>,
    evals: &[Evaluation],
    h: f64,
) -> DMatrix<f64> {
    let n = evals.len() / 2;
    let usable = |e: &Evaluation| e.objective.is_finite().then(|| on.residuals(&e.sims));
    let mut j = DMatrix::zeros(r0.len(), n);
    for k in 0..n {
        let column = match (usable(&evals[k]), usable(&evals[n + k])) {
            (Some(f), Some(b)) => (f - b) / (2.0 * h),
            (Some(f), None) => (f - r0) / h,
            (None, Some(b)) => (r0 - b) / h,
            (None, None) => continue,
        };
        j.set_column(k, &column);
    }
    j
}

/// How precisely a search's own points locate its optimum. Every fitted target's log is fitted
/// by least squares as a linear function of the knobs' logs over the distinct points evaluated
/// within `radius` (in the log of every knob) of the best one: a local response surface. Its
/// residual scatter is the noise between nearby points (the peaks' chaotic dependence on the
/// parameters, on the same specimens), which no step can resolve; propagated through the
/// surface's sensitivities into the least-squares solution it gives each knob a standard
/// error. This is the precision of the search on its specimens, not the uncertainty from the
/// choice of specimens or from the lab means' own scatter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchPrecision {
    /// Distinct points the surface was fitted to.
    pub points: usize,
    /// Their largest distance from the best point allowed, in the log of any knob.
    pub radius: f64,
    /// SD of each target's log about the surface (NaN for a target not fitted).
    pub target_noise: [f64; 6],
    /// Standard error of each knob's log (about its relative standard error), in knob order.
    pub knob_se: Vec<f64>,
    /// The surface's slopes: for each target, `d ln(target) / d ln(knob)` in knob order
    /// (empty for a target not fitted). What the miss diagnosis ([`crate::analysis::misses`])
    /// reads.
    #[serde(default)]
    pub slopes: Vec<Vec<f64>>,
}

/// The [`SearchPrecision`] of `best` from the evaluated points `trace` (every knob's value in
/// `problem.knobs` order). `None` when fewer than `knobs + 3` usable points lie within
/// `radius` (two degrees of freedom for the scatter) or the surface does not determine every
/// knob (its sensitivities are rank-deficient).
pub fn search_precision(
    problem: &Problem,
    trace: &[Evaluation],
    best: &Evaluation,
    radius: f64,
) -> Option<SearchPrecision> {
    let n = problem.knobs.len();
    let fitted: Vec<usize> = (0..6).filter(|&t| problem.fitted[t]).collect();
    if best.values.len() != n
        || best.values.iter().any(|v| v.is_nan() || *v <= 0.0)
        || fitted.is_empty()
    {
        return None;
    }
    let xb: Vec<f64> = best.values.iter().map(|v| v.ln()).collect();
    // Each usable point with its knobs' logs relative to the best point's.
    let mut used: Vec<(&Evaluation, Vec<f64>)> = Vec::new();
    for e in trace {
        if !(e.ok()
            && e.values.len() == n
            && e.values.iter().all(|v| *v > 0.0)
            && fitted
                .iter()
                .all(|&t| e.sims[t].is_finite() && e.sims[t] > 0.0))
        {
            continue;
        }
        let dx: Vec<f64> = e.values.iter().zip(&xb).map(|(v, b)| v.ln() - b).collect();
        // A point evaluated twice (read back from the cache) is one observation.
        if dx.iter().all(|d| d.abs() <= radius) && !used.iter().any(|(u, _)| u.values == e.values) {
            used.push((e, dx));
        }
    }
    let m = used.len();
    if m < n + 3 {
        return None;
    }
    let a = DMatrix::from_fn(m, n + 1, |r, c| if c == 0 { 1.0 } else { used[r].1[c - 1] });
    let y = DMatrix::from_fn(m, fitted.len(), |r, c| used[r].0.sims[fitted[c]].ln());
    let coef = a.clone().svd(true, true).solve(&y, 1e-12).ok()?;
    let resid = &y - &a * &coef;
    let dof = (m - n - 1) as f64;
    let noise: Vec<f64> = (0..fitted.len())
        .map(|c| (resid.column(c).norm_squared() / dof).sqrt())
        .collect();
    // Sensitivities (targets by knobs) and, from one decomposition, their rank and the
    // least-squares map G = (J^T J)^-1 J^T from target errors to knob errors.
    let svd = coef.rows(1, n).transpose().svd(true, true);
    let top = svd.singular_values.max();
    if top.is_nan() || top <= 0.0 || svd.singular_values.min() <= 1e-9 * top {
        return None;
    }
    let g = svd.pseudo_inverse(0.0).ok()?;
    let sigma2 = DMatrix::from_diagonal(&DVector::from_iterator(
        noise.len(),
        noise.iter().map(|s| s * s),
    ));
    let cov = &g * sigma2 * g.transpose();
    let mut target_noise = [f64::NAN; 6];
    let mut slopes = vec![Vec::new(); 6];
    for (c, &t) in fitted.iter().enumerate() {
        target_noise[t] = noise[c];
        slopes[t] = (0..n).map(|k| coef[(k + 1, c)]).collect();
    }
    Some(SearchPrecision {
        points: m,
        radius,
        target_noise,
        knob_se: (0..n).map(|k| cov[(k, k)].max(0.0).sqrt()).collect(),
        slopes,
    })
}

/// The sentence of the calibration's method on its search precision (empty without one).
fn precision_note(out: &Outcome) -> String {
    let Some(p) = &out.precision else {
        return String::new();
    };
    let noise: Vec<String> = TARGET_NAMES
        .iter()
        .zip(p.target_noise)
        .filter(|(_, s)| s.is_finite())
        .map(|(n, s)| format!("{n} {:.1}%", 100.0 * s))
        .collect();
    format!(
        " Search SE: a linear response surface of every target's log on the knobs' logs over \
         the {} distinct points evaluated within exp(+-{}) of the best one; about it the \
         targets scatter by {} (the noise between nearby points, which no step resolves), \
         propagated to each knob's least-squares value.",
        p.points,
        p.radius,
        noise.join(", ")
    )
}

/// The report's view of a calibration.
pub fn report_section(problem: &Problem, out: &Outcome, method_note: &str) -> Calibration {
    let parameters = out
        .knobs
        .iter()
        .enumerate()
        .map(|(k, knob)| CalibratedParameter {
            name: knob.name().to_string(),
            unit: knob.unit().to_string(),
            initial: problem.config_values[k],
            calibrated: out.best.values[k],
            search_se: out.precision.as_ref().map(|p| p.knob_se[k]),
            lower: None,
            // The joint stiffness's bound at the calibrated matrix modulus.
            upper: (*knob == Knob::JointKn).then(|| {
                let emod = match out.knobs.iter().position(|k| *k == Knob::MatrixEmod) {
                    Some(e) => out.best.values[e],
                    None => problem.base.matrix.emod_gpa,
                };
                problem.joint_kn_max(emod)
            }),
        })
        .collect();
    let bound_note = if out.knobs.contains(&Knob::JointKn) {
        format!(
            "The joint normal stiffness was kept at most {} times the matrix's normal \
             stiffness per unit area at the mean disc pair (the Upper column: a weak plane is \
             not stiffer than the rock it cuts){}. ",
            problem.joint_kn_max_ratio,
            if problem.at_bound(&out.best.values) {
                "; it ended on that bound, where the fit would have the joints stiffer"
            } else {
                "; it ended inside it"
            }
        )
    } else {
        String::new()
    };
    let targets = (0..6)
        .map(|k| {
            let (unit, f) = TARGET_UNITS[k];
            let target = problem.targets.values[k] * f;
            let achieved = out.best.sims[k] * f;
            let tolerance = problem.tolerance * target.abs();
            let surface = out.precision.as_ref().filter(|p| !p.slopes[k].is_empty());
            CalibrationTarget {
                name: TARGET_NAMES[k].to_string(),
                unit: unit.to_string(),
                target,
                achieved,
                tolerance,
                hit: (achieved - target).abs() <= tolerance,
                reported_only: !problem.fitted[k],
                slopes: surface.map(|p| p.slopes[k].clone()),
                noise: surface.map(|p| p.target_noise[k]),
                why: None,
            }
        })
        .collect();
    Calibration {
        method: format!(
            "Rock-level calibration of {} knobs ({}) to {}, in log space: \
             {}similarity steps (all stiffnesses by the mean modulus error, all strengths by the \
             mean peak error), then Levenberg-Marquardt with a central-difference Jacobian \
             (each knob times exp(+-{})) and Broyden updates. {}{}Each evaluation runs the UCS \
             test in both orientations on the \
             same {} specimens and the point load on the same {} blocks (common random \
             numbers; every block kept, valid or not, without the ISRM retest, and stopped \
             at its through-going failure). {}{} simulations, {:.0} s on this machine; \
             stopped: {}. {}{}",
            out.knobs.len(),
            out.knobs
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join(", "),
            if problem.fitted[..2].iter().all(|f| *f) {
                "the six lab group means"
            } else {
                "the lab's four peak means (the two moduli reported, not fitted: \
                 calibration.fit_moduli = false)"
            },
            if out.stiffness_iterations > 0 {
                format!(
                    "first the stiffness knobs alone against the two moduli alone ({} \
                     iterations, the strengths held at their start values: the moduli barely \
                     depend on the strengths, and the peaks are noisy), then every knob against \
                     every target: ",
                    out.stiffness_iterations
                )
            } else {
                String::new()
            },
            problem.difference_step,
            match problem.coarse_scale {
                Some(s) => format!(
                    "In two stages: first on specimens {:.0}% of the size ({}), then on from \
                     its end at full size with the coarse Jacobian, refreshed on the coarse \
                     specimens when needed (at most {} full-size iterations); the achieved \
                     values are the full-size ones. ",
                    100.0 * s,
                    match &out.coarse_map {
                        Some(q) => format!(
                            "each target times the ratio of the start point's group means on \
                             them and at full size: {}",
                            TARGET_NAMES
                                .iter()
                                .zip(q)
                                .map(|(n, q)| format!("{n} {q:.3}"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                        None => "point-load force targets scaled with them".to_string(),
                    },
                    problem.fine_iterations
                ),
                None => String::new(),
            },
            match &problem.start {
                Some((path, sha)) => format!(
                    "Started from the previous calibration {} (SHA-256 {}), not from the \
                     config's values (the Initial column). ",
                    path.file_name()
                        .unwrap_or(path.as_os_str())
                        .to_string_lossy(),
                    &sha[..sha.len().min(12)]
                ),
                None => String::new(),
            },
            problem.seeds.len(),
            problem.point_load_seeds.len(),
            bound_note,
            out.simulations,
            out.wall_s,
            out.stop,
            match out.failed_simulations {
                0 => String::new(),
                k => format!(
                    "{k} simulations failed (the engine went unstable or refused the setup): \
                     their points were scored as failed and not stepped to. "
                ),
            },
            method_note
        ) + &precision_note(out),
        parameters,
        targets,
        iterations: out
            .history
            .iter()
            .enumerate()
            .map(|(iteration, &objective)| CalibrationIteration {
                iteration,
                objective,
                coarse: iteration < out.coarse_iterations,
            })
            .collect(),
        surface_radius: out.precision.as_ref().map(|p| p.radius),
    }
}

/// Where the calibrated parameters came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FileProvenance {
    pub seed: u64,
    pub config_sha256: String,
    pub git_commit: String,
    pub code_version: String,
    pub simulations: usize,
    pub wall_s: f64,
    /// SHA-256 of the previous calibration the search started from (`calibrate --start`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_sha256: Option<String>,
    /// [`crate::specimen::build::GENESIS_VERSION`] of the packings the search ran on; `None` in a
    /// file written before it was recorded. Parameters fitted on other packings are stale
    /// against the twins' (the pipeline's report says so: [`genesis_staleness`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub genesis_version: Option<u32>,
}

/// What the report says when a calibrated file was fitted on packings of another genesis
/// than the twins' (`file_version`: the file's record; `None` when not recorded); `None` when
/// they agree.
pub fn genesis_staleness(file_version: Option<u32>, current: u32) -> Option<String> {
    let was = match file_version {
        Some(v) if v == current => return None,
        Some(v) => format!("genesis version {v}"),
        None => "an earlier genesis (the file does not record its version)".to_string(),
    };
    Some(format!(
        "The calibrated parameters were fitted on packings of {was}; the twins run on \
         packings of genesis version {current}. The calibration is stale against them: its \
         targets were met (or missed) on other packings, and part of the rock-level bias is \
         that change, which only a recalibration measures."
    ))
}

/// The file `calibrate` writes and the pipeline reads: the calibrated `[matrix]` and
/// `[lamination]` sections in `pipeline.toml` units, and the record the report shows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibratedFile {
    pub provenance: FileProvenance,
    pub matrix: crate::config::RawMatrix,
    pub lamination: crate::config::RawLamination,
    pub record: Calibration,
}

impl CalibratedFile {
    pub fn new(study: &Study, problem: &Problem, out: &Outcome, record: Calibration) -> Self {
        let raw = problem.raw_at(&out.best.values);
        CalibratedFile {
            provenance: FileProvenance {
                seed: study.seed,
                config_sha256: study.config_sha256.clone(),
                git_commit: crate::simulate::GIT_COMMIT.to_string(),
                code_version: crate::simulate::CODE_VERSION.to_string(),
                simulations: out.simulations,
                wall_s: out.wall_s,
                start_sha256: problem.start.as_ref().map(|(_, sha)| sha.clone()),
                genesis_version: Some(crate::specimen::build::GENESIS_VERSION),
            },
            matrix: raw.matrix,
            lamination: raw.lamination,
            record,
        }
    }

    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        let text = format!(
            "# Calibrated micro-parameters written by `shale-dem calibrate`. The pipeline uses\n\
             # [matrix] and [lamination] below in place of the config's when\n\
             # calibration.mode = \"file\". Units as in pipeline.toml.\n{}",
            toml::to_string(self).context("serialising the calibrated parameters")?
        );
        crate::simulate::write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))
    }

    pub fn read(path: &Path) -> anyhow::Result<(CalibratedFile, String)> {
        let bytes = std::fs::read(path).with_context(|| {
            format!(
                "reading calibrated parameters {} (run `shale-dem calibrate` to make it)",
                path.display()
            )
        })?;
        let text = String::from_utf8_lossy(&bytes);
        let f: CalibratedFile =
            toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
        use sha2::Digest;
        Ok((f, format!("{:x}", sha2::Sha256::digest(&bytes))))
    }

    /// The path of the file the study's `[calibration]` names (relative to its config).
    pub fn path_for(study: &Study) -> PathBuf {
        let settings = study.raw.calibration.clone().unwrap_or_default();
        settings.file_path(&study.config_path)
    }

    /// The file at [`CalibratedFile::path_for`] and its SHA-256.
    pub fn read_for(study: &Study) -> anyhow::Result<(CalibratedFile, String)> {
        CalibratedFile::read(&CalibratedFile::path_for(study))
    }

    /// The study with the parameters of the file its `[calibration]` names in place of the
    /// config's (as the pipeline's rock-level protocol runs it).
    pub fn applied(study: &Study) -> anyhow::Result<Study> {
        let (file, sha) = CalibratedFile::read_for(study)?;
        file.apply(study, &sha)
    }

    /// The study with these parameters in place of the config's; its hash covers both files.
    ///
    /// The file's strengths were fitted at the disc size its `[matrix]` states them at
    /// (`strength_rmin_mm`, or none: as stated at every size). A config that states another
    /// is refused: the file would otherwise override it without a word, and its point-load
    /// blocks (at their own disc size) would run strengths the calibration never saw. So is a
    /// config whose matrix states another strength fabric (`across_strength_ratio`), unless
    /// the file fitted it (the `fabric` knob, named in its record): then the file's applies, as
    /// every fitted knob's does.
    pub fn apply(&self, study: &Study, file_sha: &str) -> anyhow::Result<Study> {
        let (config, file) = (&study.raw.matrix, &self.matrix);
        let mut agree = vec![
            (
                "strength_rmin_mm",
                config.strength_rmin_mm,
                file.strength_rmin_mm,
            ),
            (
                "strength_size_exponent",
                config.strength_size_exponent,
                file.strength_size_exponent,
            ),
        ];
        if !self
            .record
            .parameters
            .iter()
            .any(|p| p.name == Knob::Fabric.name())
        {
            agree.push((
                "across_strength_ratio",
                config.across_strength_ratio,
                file.across_strength_ratio,
            ));
        }
        for (name, config, file) in agree {
            if config != file {
                let said = |v: Option<f64>| match v {
                    Some(r) => format!("{name} = {r}"),
                    None => format!("no {name}"),
                };
                bail!(
                    "{}'s [matrix] states {}, the calibrated parameters in {} were fitted with \
                     {}: state the same in both, or recalibrate",
                    study.config_path.display(),
                    said(config),
                    CalibratedFile::path_for(study).display(),
                    said(file)
                );
            }
        }
        let mut raw = study.raw.clone();
        raw.matrix = self.matrix.clone();
        raw.lamination = self.lamination.clone();
        use sha2::Digest;
        let sha = format!(
            "{:x}",
            sha2::Sha256::digest(format!("{}{}", study.config_sha256, file_sha).as_bytes())
        );
        Ok(Study::from_raw(raw, &study.config_path, sha)?)
    }
}

/// Runs the calibration of a study with a progress bar and writes the file. Returns it.
pub fn run(
    study: &Study,
    lab: &LabData,
    bars: &indicatif::MultiProgress,
    start: Option<&Path>,
) -> anyhow::Result<CalibratedFile> {
    let mut problem = Problem::new(study, lab)?;
    if let Some(path) = start {
        let (file, sha) = CalibratedFile::read(path)?;
        problem.start_from(&file, path, &sha)?;
    }
    let per_eval = 2 * (problem.seeds.len() + problem.point_load_seeds.len());
    let mut estimate = per_eval * (2 + problem.knobs.len() * 2 + problem.max_iterations);
    if let Some(sp) = problem.stiffness_stage() {
        // The start point on every target, then the stiffness stage, UCS tests alone: its
        // start, similarity steps, one central-difference Jacobian (two points per knob) and
        // a few steps.
        estimate += per_eval + 2 * problem.seeds.len() * (2 + 2 * sp.knobs.len() + 3);
    }
    if problem.coarse_scale.is_some() {
        // The full-size stage: its start, similarity steps and iterations (a coarse
        // simulation counts as one, as it does in the bar).
        estimate += per_eval * (3 + problem.fine_iterations);
    }
    let bar = bars.add(ProgressBar::new(estimate as u64));
    bar.set_style(
        ProgressStyle::with_template("{prefix:>16} [{bar:30}] {pos}/~{len} simulations {msg}")
            .context("progress template")?,
    );
    bar.set_prefix("calibration");
    let out = calibrate(&problem, &bar)?;
    bar.finish_with_message(format!("done: objective {:.4}", out.best.objective));
    let note = match study.raw.calibration.as_ref().and_then(|c| c.matrix_kratio) {
        Some(k) => format!(
            "Matrix kn/ks fixed at {k} (not fitted: no lab target constrains it; Table 6 prints \
             {}).",
            study.raw.matrix.kratio
        ),
        None => String::new(),
    };
    let record = report_section(&problem, &out, &note);
    let file = CalibratedFile::new(study, &problem, &out, record);
    let c = study.raw.calibration.clone().unwrap_or_default();
    file.write(&c.file_path(&study.config_path))?;
    Ok(file)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped config with the method's defaults: the six knobs and the default
    /// difference step (the shipped calibration moved the strengths alone, at 0.5), so that
    /// these tests check the method, not which settings the shipped file was made with.
    fn problem() -> (Study, Problem) {
        let study = method_defaults(shipped_study());
        let lab = LabData::load(&study.lab_dir).expect("shipped lab data loads");
        let problem = Problem::new(&study, &lab).expect("shipped calibration settings");
        (study, problem)
    }

    fn shipped_study() -> Study {
        Study::load(Path::new("pipeline.toml")).expect("shipped config loads")
    }

    fn method_defaults(mut study: Study) -> Study {
        let c = study.raw.calibration.get_or_insert_with(Default::default);
        c.knobs = None;
        c.difference_step = RawCalibration::default().difference_step;
        study
    }

    #[test]
    fn a_calibration_of_other_packings_is_called_stale_and_one_of_these_is_not() {
        assert_eq!(genesis_staleness(Some(5), 5), None);
        let other = genesis_staleness(Some(4), 5).expect("another version is stale");
        assert!(other.contains("genesis version 4") && other.contains("genesis version 5"));
        let unknown = genesis_staleness(None, 5).expect("an unrecorded version is stale");
        assert!(unknown.contains("does not record"));
        // A file written now records the version it ran on, and reads back with it.
        let (study, problem) = problem();
        let (file, _) = CalibratedFile::read(Path::new("calibrated.toml")).unwrap();
        let out = Outcome {
            knobs: problem.knobs.clone(),
            initial: problem.score(problem.config_values.clone(), [1.0; 6], Vec::new()),
            best: problem.score(problem.config_values.clone(), [1.0; 6], Vec::new()),
            history: vec![1.0],
            coarse_iterations: 0,
            stiffness_iterations: 0,
            trace: Vec::new(),
            simulations: 0,
            failed_simulations: 0,
            wall_s: 0.0,
            stop: String::new(),
            coarse_map: None,
            precision: None,
        };
        let mut written = CalibratedFile::new(&study, &problem, &out, file.record.clone());
        // A file written before the search precision (session 24) has none and reads back
        // without it; a file that has it keeps it.
        written
            .record
            .parameters
            .iter_mut()
            .for_each(|p| p.search_se = None);
        let old: CalibratedFile = toml::from_str(&toml::to_string(&written).unwrap()).unwrap();
        assert!(old.record.parameters.iter().all(|p| p.search_se.is_none()));
        written.record.parameters[0].search_se = Some(0.0525);
        assert_eq!(
            written.provenance.genesis_version,
            Some(crate::specimen::build::GENESIS_VERSION)
        );
        let back: CalibratedFile = toml::from_str(&toml::to_string(&written).unwrap()).unwrap();
        assert_eq!(
            back.provenance.genesis_version,
            written.provenance.genesis_version
        );
        assert_eq!(back.record.parameters[0].search_se, Some(0.0525));
    }

    #[test]
    fn a_warm_start_takes_the_fitted_parameters_of_the_previous_calibration() {
        let (study, mut problem) = problem();
        let path = Path::new("calibrated.toml");
        let (file, sha) = CalibratedFile::read(path).expect("shipped calibration reads");
        let before = problem.base.clone();
        problem.start_from(&file, path, &sha).unwrap();
        let values: Vec<f64> = problem.knobs.iter().map(|k| k.get(&problem.base)).collect();
        assert_eq!(values[0], file.matrix.emod_gpa);
        assert_eq!(values[1], file.lamination.kn_gpa_per_m);
        assert_eq!(values[3], file.matrix.cohesion_mpa);
        assert_eq!(values[5], file.lamination.cohesion_mpa);
        // Not a knob: stays the config's.
        assert_eq!(problem.base.matrix.friction, before.matrix.friction);
        assert_eq!(
            problem.base.lamination.spacing_mm,
            before.lamination.spacing_mm
        );
        // The joint shear stiffness moves with kn at the config's ratio.
        let ratio = before.lamination.ks_gpa_per_m / before.lamination.kn_gpa_per_m;
        let moved = problem.base.lamination.ks_gpa_per_m / problem.base.lamination.kn_gpa_per_m;
        assert!((moved / ratio - 1.0).abs() < 1e-12);
        // The report's Initial column stays the config's (the paper's Tables 5-6).
        assert_eq!(problem.config_values[0], study.raw.matrix.emod_gpa);
        assert_eq!(
            problem.start.as_ref().map(|s| s.1.as_str()),
            Some(sha.as_str())
        );
    }

    #[test]
    fn a_file_fitted_at_another_stated_disc_size_is_refused_and_a_start_keeps_the_configs() {
        let shipped = shipped_study();
        let (mut file, sha) = CalibratedFile::read(Path::new("calibrated.toml")).unwrap();
        for stated in [None, Some(0.7)] {
            let mut raw = shipped.raw.clone();
            raw.matrix.strength_rmin_mm = stated;
            let study = Study::from_raw(raw, &shipped.config_path, "s".into()).unwrap();
            for other in [None, Some(0.5), Some(0.7)] {
                file.matrix.strength_rmin_mm = other;
                let applied = file.apply(&study, &sha);
                if other == stated {
                    let s = applied.expect("the same stated size is applied");
                    assert_eq!(s.raw.matrix.strength_rmin_mm, stated);
                    assert_eq!(s.raw.matrix.tensile_mpa, file.matrix.tensile_mpa);
                } else {
                    let e = format!("{:#}", applied.expect_err("another stated size is refused"));
                    assert!(
                        e.contains("pipeline.toml") && e.contains("calibrated.toml"),
                        "{e}"
                    );
                    assert!(e.contains("strength_rmin_mm"), "{e}");
                }
            }
        }
        // So is one fitted with the strengths scaled by another exponent.
        for (stated, other) in [
            (Some(0.27), None),
            (None, Some(0.27)),
            (Some(0.27), Some(0.3)),
        ] {
            let mut raw = shipped.raw.clone();
            raw.matrix.strength_rmin_mm = Some(0.7);
            raw.matrix.strength_size_exponent = stated;
            let study = Study::from_raw(raw, &shipped.config_path, "s".into()).unwrap();
            file.matrix.strength_rmin_mm = Some(0.7);
            file.matrix.strength_size_exponent = other;
            let e = format!(
                "{:#}",
                file.apply(&study, &sha).expect_err("another exponent")
            );
            assert!(e.contains("strength_size_exponent = 0.27"), "{e}");
        }
        file.matrix.strength_size_exponent = None;
        file.matrix.strength_rmin_mm = None;
        for (stated, other) in [(Some(0.5), None), (None, Some(0.5)), (Some(0.5), Some(0.6))] {
            let mut raw = shipped.raw.clone();
            raw.matrix.across_strength_ratio = stated;
            let study = Study::from_raw(raw, &shipped.config_path, "s".into()).unwrap();
            file.matrix.across_strength_ratio = other;
            let e = format!(
                "{:#}",
                file.apply(&study, &sha).expect_err("another fabric")
            );
            assert!(e.contains("across_strength_ratio"), "{e}");
        }
        file.matrix.across_strength_ratio = Some(0.5);
        let mut raw = shipped.raw.clone();
        raw.matrix.across_strength_ratio = Some(0.5);
        let study = Study::from_raw(raw, &shipped.config_path, "s".into()).unwrap();
        assert_eq!(file.apply(&study, &sha).unwrap().fabric[0], 0.5);
        // A file that fitted the fabric applies its own over the config's, as any knob's.
        let mut fitted = file.clone();
        fitted.record.parameters[0].name = Knob::Fabric.name().into();
        fitted.matrix.across_strength_ratio = Some(0.45);
        assert_eq!(fitted.apply(&shipped, &sha).unwrap().fabric[0], 0.45);
        file.matrix.across_strength_ratio = None;
        // A warm start takes the file's knobs and keeps the config's stated size, from a file
        // fitted without one too (a refit after the config states one).
        let (_, mut problem) = problem();
        problem.base.matrix.strength_rmin_mm = Some(0.7);
        file.matrix.strength_rmin_mm = None;
        problem
            .start_from(&file, Path::new("calibrated.toml"), &sha)
            .unwrap();
        assert_eq!(problem.base.matrix.strength_rmin_mm, Some(0.7));
        assert_eq!(problem.base.matrix.tensile_mpa, file.matrix.tensile_mpa);
    }

    #[test]
    fn a_coarse_problem_scales_the_specimens_and_the_point_load_targets_only() {
        let (_, problem) = problem();
        let c = problem.scaled(0.5);
        let (a, b) = (&problem.base, &c.base);
        assert_eq!(b.specimen.ucs_width_mm, 0.5 * a.specimen.ucs_width_mm);
        assert_eq!(b.specimen.ucs_height_mm, 0.5 * a.specimen.ucs_height_mm);
        assert_eq!(b.specimen.pl_width_mm, 0.5 * a.specimen.pl_width_mm);
        assert_eq!(b.specimen.pl_height_mm, 0.5 * a.specimen.pl_height_mm);
        // The discs, the laminae, the slab, the materials, the tips and the loading are the
        // config's.
        assert_eq!(b.specimen.rmin_mm, a.specimen.rmin_mm);
        assert_eq!(b.specimen.thickness_mm, a.specimen.thickness_mm);
        assert_eq!(b.lamination, a.lamination);
        assert_eq!(b.matrix, a.matrix);
        assert_eq!(b.point_load_test, a.point_load_test);
        assert_eq!(b.ucs_test, a.ucs_test);
        // Moduli and UCS targets stay; point-load forces scale with the loaded length.
        assert_eq!(c.targets.values[..4], problem.targets.values[..4]);
        assert_eq!(c.targets.values[4], 0.5 * problem.targets.values[4]);
        assert_eq!(c.targets.values[5], 0.5 * problem.targets.values[5]);
        assert!(c.coarse_scale.is_none(), "the coarse problem has one stage");
    }

    #[test]
    fn mapped_coarse_targets_are_the_lab_times_the_measured_ratio() {
        let (_, mut problem) = problem();
        let full = [5e9, 7e9, 10e6, 20e6, 200.0, 400.0];
        let coarse = [5.5e9, 7e9, 15e6, 30e6, 300.0, 800.0];
        let m = problem
            .mapped(0.5, &coarse, &full)
            .expect("finite ratios map");
        let want = [1.1, 1.0, 1.5, 1.5, 1.5, 2.0];
        for k in 0..6 {
            let got = m.targets.values[k] / problem.targets.values[k];
            assert!((got - want[k]).abs() < 1e-12, "{}: {got}", TARGET_NAMES[k]);
        }
        // The specimens are the scaled ones, and the mapped problem has one stage.
        assert_eq!(
            m.base.specimen.pl_width_mm,
            0.5 * problem.base.specimen.pl_width_mm
        );
        assert!(m.coarse_scale.is_none());
        // A failed simulation of a fitted target leaves nothing to map; of a target the
        // problem does not fit (the stiffness stage's peaks), it does not matter.
        let mut failed = coarse;
        failed[4] = f64::NAN;
        assert!(problem.mapped(0.5, &failed, &full).is_none());
        problem.fitted = [true, true, false, false, false, false];
        let m = problem
            .mapped(0.5, &failed, &full)
            .expect("unfitted targets are not mapped");
        assert_eq!(m.targets.values[4], 0.5 * problem.targets.values[4]);
    }

    /// `Problem::new` refuses the study with an error naming the config file and `setting`.
    fn refused(study: &Study, lab: &LabData, setting: &str) {
        let err = Problem::new(study, lab).err().expect("refused").to_string();
        assert!(
            err.contains("pipeline.toml") && err.contains(setting),
            "{err}"
        );
    }

    #[test]
    fn a_coarse_scale_outside_its_range_is_refused() {
        let mut study = Study::load(Path::new("pipeline.toml")).unwrap();
        let lab = LabData::load(&study.lab_dir).unwrap();
        for bad in [0.2, 1.0, 1.5, f64::NAN] {
            study
                .raw
                .calibration
                .get_or_insert_with(Default::default)
                .coarse_scale = Some(bad);
            refused(&study, &lab, "calibration.coarse_scale");
        }
    }

    #[test]
    fn a_difference_step_outside_its_range_is_refused_and_one_inside_reaches_the_problem() {
        let mut study = method_defaults(shipped_study());
        let lab = LabData::load(&study.lab_dir).unwrap();
        assert_eq!(Problem::new(&study, &lab).unwrap().difference_step, 0.15);
        // The shipped file's step, from the shipped config.
        let shipped = shipped_study();
        assert_eq!(Problem::new(&shipped, &lab).unwrap().difference_step, 0.5);
        for bad in [0.0, 0.005, 1.2, -0.5, f64::NAN] {
            study
                .raw
                .calibration
                .get_or_insert_with(Default::default)
                .difference_step = bad;
            refused(&study, &lab, "calibration.difference_step");
        }
        study.raw.calibration.as_mut().unwrap().difference_step = 0.7;
        assert_eq!(Problem::new(&study, &lab).unwrap().difference_step, 0.7);
    }

    #[test]
    fn the_joint_stiffness_bound_is_the_matrix_contact_stiffness_per_unit_area() {
        let (mut study, problem) = problem();
        // Radius ratio 1.66, so R1 + R2 = 2.66 rmin at the mean pair: at the shipped rmin the
        // Tables 5-6 matrix (0.6 GPa) gives 322.2 GPa/m at 0.7 mm and 455.7 at 0.495 mm; the
        // joints' 20 are inside either way.
        assert_eq!(problem.joint_kn_max_ratio, 1.0);
        assert_eq!(study.radius_ratio, 1.66);
        let expected = 0.6 / (study.rmin * 2.66);
        assert!((problem.joint_kn_max(0.6) / expected - 1.0).abs() < 1e-12);
        assert!(!problem.at_bound(&problem.config_values));
        let mut v = problem.config_values.clone();
        v[1] = expected;
        assert!(problem.at_bound(&v));
        let bd = problem.bound().expect("the joint stiffness is a knob");
        assert!(bd.admits(&v) && !bd.admits(&[v[0], v[1] * 1.001, 1.0, 1.0, 1.0, 1.0]));
        // Along the bound the joint stiffness moves with the matrix modulus, the rest alone.
        let p = bd.along(6);
        assert_eq!(p.shape(), (6, 5));
        for c in 0..5 {
            assert_eq!(bd.towards(&p.column(c).into_owned()), 0.0, "column {c}");
        }
        // Contact areas scale with radius_mult: a joint twice as wide may be half as stiff.
        let mut wide = problem.clone();
        wide.base.lamination.radius_mult = 2.0;
        assert!((wide.joint_kn_max(0.6) / expected - 0.5).abs() < 1e-12);
        let lab = LabData::load(&study.lab_dir).unwrap();
        for bad in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            study
                .raw
                .calibration
                .get_or_insert_with(Default::default)
                .joint_kn_max_ratio = bad;
            let err = Problem::new(&study, &lab)
                .err()
                .expect("refused")
                .to_string();
            assert!(err.contains("calibration.joint_kn_max_ratio"), "{err}");
        }
    }

    #[test]
    fn a_search_whose_optimum_lies_beyond_the_bound_ends_on_it_at_the_constrained_optimum() {
        let (_, mut problem) = problem();
        // At 0.7 mm discs, whatever the shipped default: the numbers below are of that size.
        problem.base.specimen.rmin_mm = 0.7;
        let star = problem.config_values.clone();
        // The synthetic problem's optimum is the config's values, joints at 20 GPa/m against
        // a matrix of 0.6 GPa: ln(kn/E) = 3.507. A ratio of 0.03 bounds ln(kn/E) at
        // ln(0.03 / 1.862 mm) = 2.779, so the optimum lies c = -0.727 outside the bound.
        problem.joint_kn_max_ratio = 0.03;
        let bd = problem.bound().unwrap();
        let c = bd.b - (star[1] / star[0]).ln();
        assert!((c + 0.727).abs() < 1e-3, "{c}");
        // The residuals of the two moduli are M (d_E, d_kn), M = [[1, 0.2], [0.2, 1]];
        // minimising |M d|^2 with d_kn - d_E = c: a = (-1, 1) is an eigenvector of M^T M
        // (eigenvalue 0.64), so d = (-c/2, c/2) and the objective is 0.32 c^2.
        let optimum = 0.32 * c * c;
        // From inside the bound (d_kn - d_E = -0.8), every target off.
        let d: [f64; 6] = [0.3, -0.5, 0.2, -0.2, 0.1, -0.1];
        let x0: Vec<f64> = star.iter().zip(d).map(|(s, d)| s * d.exp()).collect();
        assert!(bd.admits(&x0));
        let outside = std::cell::Cell::new(0);
        let mut eval = synthetic(&problem, |v| {
            outside.set(outside.get() + usize::from(!bd.admits(v)));
            false
        });
        let mut run = |x0: Vec<f64>| {
            one_stage(&problem, x0, 12, &mut eval).expect("the synthetic problem has no failures")
        };
        let stage = run(x0);
        assert_eq!(outside.get(), 0, "no point outside the bound was run");
        assert!(
            problem.at_bound(&stage.best.values),
            "{:?}",
            stage.best.values
        );
        assert!(
            (stage.best.objective / optimum - 1.0).abs() < 0.01,
            "objective {} vs the constrained optimum {optimum}",
            stage.best.objective
        );
        let dn: Vec<f64> = stage
            .best
            .values
            .iter()
            .zip(&star)
            .map(|(x, s)| (x / s).ln())
            .collect();
        assert!(
            (dn[0] + c / 2.0).abs() < 0.01 && (dn[1] - c / 2.0).abs() < 0.01,
            "{dn:?}"
        );
        // The strengths, free of the bound, reach their optimum.
        assert!(dn[2..].iter().all(|d| d.abs() < 0.01), "{dn:?}");
        // Started outside (a warm start from an unbounded calibration), the search is moved
        // onto the bound first and ends at the same point.
        let d: [f64; 6] = [0.3, 0.2, 0.2, -0.2, 0.1, -0.1];
        let x0: Vec<f64> = star.iter().zip(d).map(|(s, d)| s * d.exp()).collect();
        assert!(!bd.admits(&x0));
        let stage = run(x0);
        assert_eq!(outside.get(), 0);
        assert!(problem.at_bound(&stage.best.values));
        assert!((stage.best.objective / optimum - 1.0).abs() < 0.01);
        assert!(stage.initial.values[1] < star[1] * 0.2f64.exp());
    }

    /// A search on the strengths alone stops its similarity steps once the peaks are matched
    /// on average, whatever the moduli's error (which no strength step moves): the peaks here
    /// scale exactly with the strengths' geometric mean, so one step matches them and a
    /// second would spend an evaluation on a step of zero length.
    #[test]
    fn a_strength_search_takes_no_similarity_step_for_an_error_only_stiffnesses_move() {
        let (_, mut problem) = problem();
        problem.knobs = vec![
            Knob::MatrixTensile,
            Knob::MatrixCohesion,
            Knob::JointStrength,
        ];
        problem.config_values = problem.knobs.iter().map(|k| k.get(&problem.base)).collect();
        let star = problem.config_values.clone();
        let evaluations = std::cell::Cell::new(0);
        let mut eval = |p: &Problem, points: &[Vec<f64>]| -> anyhow::Result<Vec<Evaluation>> {
            evaluations.set(evaluations.get() + points.len());
            Ok(points
                .iter()
                .map(|v| {
                    let d = v.iter().zip(&star).map(|(x, s)| (x / s).ln()).sum::<f64>()
                        / v.len() as f64;
                    // The moduli 35% off at every point; the peaks with the strengths.
                    let sims: [f64; 6] = std::array::from_fn(|t| {
                        p.targets.values[t] * if t < 2 { 0.3f64.exp() } else { d.exp() }
                    });
                    p.score(v.clone(), sims, Vec::new())
                })
                .collect())
        };
        // Every strength 40% high; one iteration: the start and the similarity steps only.
        let x0: Vec<f64> = star.iter().map(|s| s * 1.4).collect();
        let stage = one_stage(&problem, x0, 1, &mut eval).unwrap();
        assert_eq!(evaluations.get(), 2, "the start and one similarity step");
        let r = problem.residuals(&stage.best.sims);
        assert!(r.iter().skip(2).all(|x| x.abs() < 1e-9), "{r:?}");
        assert!(
            (r[0] - 0.3).abs() < 1e-12 && (r[1] - 0.3).abs() < 1e-12,
            "{r:?}"
        );
    }

    /// One search stage on `problem`'s own specimens from `x0` (no coarse Jacobian, no
    /// progress bar): what every test of the search runs.
    fn one_stage(
        problem: &Problem,
        x0: Vec<f64>,
        max_iterations: usize,
        eval: &mut impl FnMut(&Problem, &[Vec<f64>]) -> anyhow::Result<Vec<Evaluation>>,
    ) -> anyhow::Result<Stage> {
        search(
            problem,
            None,
            x0,
            None,
            max_iterations,
            "",
            eval,
            &ProgressBar::hidden(),
        )
    }

    /// A synthetic calibration problem, linear in log space: the log residuals are
    /// `A (ln x - ln x*)` with `x*` the config's knob values and `A` coupling the knobs in
    /// pairs; every point with `fails(x)` fails as an unstable simulation does.
    fn synthetic<'a>(
        problem: &'a Problem,
        fails: impl Fn(&[f64]) -> bool + 'a,
    ) -> impl FnMut(&Problem, &[Vec<f64>]) -> anyhow::Result<Vec<Evaluation>> + 'a {
        move |p: &Problem, points: &[Vec<f64>]| {
            Ok(points
                .iter()
                .map(|v| {
                    let d: Vec<f64> = v
                        .iter()
                        .zip(&problem.config_values)
                        .map(|(x, s)| (x / s).ln())
                        .collect();
                    let mut sims = [0.0; 6];
                    for k in 0..6 {
                        let partner = k ^ 1;
                        sims[k] = p.targets.values[k] * (d[k] + 0.2 * d[partner]).exp();
                    }
                    let failures = if fails(v) {
                        vec!["PointLoad at 90 deg, seed 7: run became unstable".to_string()]
                    } else {
                        Vec::new()
                    };
                    p.score(v.clone(), sims, failures)
                })
                .collect())
        }
    }

    /// A trace on a 2^k factorial design around the best point whose log responses are
    /// linear with each knob moving one target alone (sensitivity `s_k`), plus a noise of
    /// +-`sigma_t` along the product of all the design signs, which is orthogonal to the
    /// intercept and every main effect: the fitted surface is then exact, its residuals are
    /// the noise, and everything has a closed form.
    fn factorial_trace(problem: &Problem, s: &[f64], sigma: &[f64; 6]) -> Vec<Evaluation> {
        let n = problem.knobs.len();
        assert!(n <= 6, "one target per knob");
        let x0 = &problem.config_values;
        (0..1usize << n)
            .map(|code| {
                let d: Vec<f64> = (0..n)
                    .map(|k| if code >> k & 1 == 1 { 0.3 } else { -0.3 })
                    .collect();
                let sign: f64 = d.iter().map(|x| x.signum()).product();
                let sims: [f64; 6] = std::array::from_fn(|t| {
                    let linear = if t < n { s[t] * d[t] } else { 0.0 };
                    problem.targets.values[t] * (linear + sign * sigma[t]).exp()
                });
                let values = x0.iter().zip(&d).map(|(x, dk)| x * dk.exp()).collect();
                problem.score(values, sims, Vec::new())
            })
            .collect()
    }

    #[test]
    fn the_search_precision_is_the_surface_scatter_over_the_sensitivity() {
        let (_, problem) = problem();
        let n = problem.knobs.len();
        let s = &[0.8, 0.5, 0.25, 0.1, 0.6, 0.4][..n];
        let sigma = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06];
        let trace = factorial_trace(&problem, s, &sigma);
        let m = 1usize << n;
        let best = problem.score(
            problem.config_values.clone(),
            problem.targets.values,
            vec![],
        );
        let p = search_precision(&problem, &trace, &best, 0.5).expect("a full factorial");
        assert_eq!(p.points, m);
        // Residual SD, with m - n - 1 degrees of freedom, of a noise of +-sigma on every point.
        let inflate = (m as f64 / (m - n - 1) as f64).sqrt();
        for t in 0..6 {
            let expect = if problem.fitted[t] {
                sigma[t] * inflate
            } else {
                f64::NAN
            };
            assert!(
                (p.target_noise[t] - expect).abs() < 1e-9
                    || expect.is_nan() && p.target_noise[t].is_nan(),
                "{t}: {p:?}"
            );
        }
        // The slopes are the design's: knob k moves target k alone, by s_k.
        for t in 0..6 {
            if !problem.fitted[t] {
                assert!(p.slopes[t].is_empty(), "{t}: {p:?}");
                continue;
            }
            for k in 0..n {
                let expect = if k == t { s[k] } else { 0.0 };
                assert!((p.slopes[t][k] - expect).abs() < 1e-9, "{t} {k}: {p:?}");
            }
        }
        // Each knob moves its own target alone: SE = noise / sensitivity.
        for k in 0..n {
            let expect = sigma[k] * inflate / s[k];
            assert!(
                (p.knob_se[k] - expect).abs() < 1e-9 * expect.max(1.0),
                "{k}: {p:?}"
            );
        }
        // Points outside the radius are not used; too few left is no estimate.
        assert!(search_precision(&problem, &trace, &best, 0.2).is_none());
        // A point read back twice counts once.
        let mut twice = trace.clone();
        twice.push(trace[3].clone());
        assert_eq!(
            search_precision(&problem, &twice, &best, 0.5)
                .unwrap()
                .points,
            m
        );
        // A knob no target depends on is not determined: no estimate.
        let mut dead = s.to_vec();
        dead[n - 1] = 0.0;
        let flat = factorial_trace(&problem, &dead, &sigma);
        assert!(search_precision(&problem, &flat, &best, 0.5).is_none());
    }

    #[test]
    fn the_difference_points_lie_the_configured_step_either_side_of_the_point() {
        let (_, mut problem) = problem();
        problem.difference_step = 0.6;
        let star = problem.config_values.clone();
        // Mean errors of zero (no similarity step): the first batch of several points is the
        // Jacobian's, in the loop's first iteration (numbered 2).
        let d: [f64; 6] = [0.3, -0.3, 0.2, -0.2, 0.1, -0.1];
        let x0: Vec<f64> = star.iter().zip(d).map(|(s, d)| s * d.exp()).collect();
        let batches = std::cell::RefCell::new(Vec::new());
        let mut inner = synthetic(&problem, |_| false);
        let mut eval = |p: &Problem, points: &[Vec<f64>]| {
            batches.borrow_mut().push(points.to_vec());
            inner(p, points)
        };
        one_stage(&problem, x0.clone(), 2, &mut eval).unwrap();
        let batches = batches.into_inner();
        let jac = batches
            .iter()
            .find(|b| b.len() > 1)
            .expect("a batch of difference points");
        // Forward points of every knob, then backward ones, each exp(+-0.6) in one knob only.
        let n = x0.len();
        assert_eq!(jac.len(), 2 * n);
        for (m, point) in jac.iter().enumerate() {
            let (k, sign) = (m % n, if m < n { 1.0 } else { -1.0 });
            for (i, (v, v0)) in point.iter().zip(&x0).enumerate() {
                let want = if i == k { (sign * 0.6f64).exp() } else { 1.0 };
                assert!((v / v0 / want - 1.0).abs() < 1e-12, "point {m} knob {i}");
            }
        }
    }

    #[test]
    fn a_failed_simulation_is_a_rejected_point_and_the_search_goes_around_it() {
        let (_, problem) = problem();
        let star = problem.config_values.clone();
        // Start off the solution with mean errors of zero (so the similarity steps are
        // skipped) and the matrix modulus just below a region where every simulation fails:
        // its forward difference point (x 1.16) lies in it.
        let d: [f64; 6] = [0.3, -0.3, 0.2, -0.2, 0.1, -0.1];
        let x0: Vec<f64> = star.iter().zip(d).map(|(s, d)| s * d.exp()).collect();
        let limit = star[0] * 0.35f64.exp();
        let met = std::cell::Cell::new(0);
        let mut eval = synthetic(&problem, |v| {
            let fails = v[0] > limit;
            met.set(met.get() + usize::from(fails));
            fails
        });
        let stage = one_stage(&problem, x0, 8, &mut eval)
            .expect("a failed difference point does not abort the search");
        assert!(stage.best.ok());
        assert_eq!(stage.stop, "every target within tolerance");
        for (k, (x, s)) in stage.best.values.iter().zip(&star).enumerate() {
            assert!((x / s - 1.0).abs() < 0.02, "knob {k}: {x} vs {s}");
        }
        assert!(met.get() >= 1, "the search met the failing region");
    }

    #[test]
    fn the_jacobian_is_exact_on_quadratic_residuals_and_one_sided_around_a_failed_point() {
        let (_, problem) = problem();
        let t = problem.targets.values;
        let h = 0.15;
        // Log residuals quadratic in the log step of knob 0 (r_i = a_i d + c_i d^2 for the
        // first two targets, zero for the rest), around a point at d0 = 0.2: the central
        // difference is the exact derivative a_i + 2 c_i d0; a forward one would be off by
        // c_i h.
        let (a, c, d0) = ([0.8, -0.3], [1.5, 0.7], 0.2);
        let r = |i: usize, d: f64| a[i] * d + c[i] * d * d;
        let point = |d: f64, failed: bool| {
            let mut sims = t;
            for i in 0..2 {
                sims[i] = t[i] * r(i, d).exp();
            }
            let failures = if failed {
                vec!["unstable".to_string()]
            } else {
                Vec::new()
            };
            problem.score(vec![], sims, failures)
        };
        let ok = point(d0, false);
        let r0 = problem.residuals(&ok.sims);
        // Knob 0 moves d, its forward or backward point failing as asked; knob 1 leaves every
        // residual alone.
        let jacobian = |forward_fails: bool, backward_fails: bool| {
            let evals = [
                point(d0 + h, forward_fails),
                ok.clone(),
                point(d0 - h, backward_fails),
                ok.clone(),
            ];
            central_jacobian(&problem, &r0, &evals, h)
        };
        let j = jacobian(false, false);
        assert_eq!(j.shape(), (6, 2));
        for i in 0..2 {
            let exact = a[i] + 2.0 * c[i] * d0;
            assert!(
                (j[(i, 0)] - exact).abs() < 1e-12,
                "row {i}: {} vs {exact}",
                j[(i, 0)]
            );
        }
        assert_eq!(j.rows(2, 4).amax(), 0.0);
        assert_eq!(j.column(1).amax(), 0.0);
        // The forward point failed: the backward difference from the point itself.
        let backward = (r(0, d0) - r(0, d0 - h)) / h;
        let j = jacobian(true, false);
        assert!(
            (j[(0, 0)] - backward).abs() < 1e-12,
            "{} vs {backward}",
            j[(0, 0)]
        );
        // Both failed: the column is held at zero.
        assert_eq!(jacobian(true, true).column(0).amax(), 0.0);
    }

    #[test]
    fn the_stiffness_stage_moves_the_stiffnesses_alone_against_the_moduli_alone() {
        let (_, problem) = problem();
        let sp = problem
            .stiffness_stage()
            .expect("the shipped knobs mix stiffnesses and strengths");
        assert_eq!(sp.knobs, vec![Knob::MatrixEmod, Knob::JointKn]);
        // Only the moduli count: a point off every peak target by 50% scores its moduli's
        // errors alone, and hits its two targets when they are within tolerance.
        let t = problem.targets.values;
        let mut sims = t.map(|x| x * 1.5);
        sims[0] = t[0] * 1.01;
        sims[1] = t[1] * 0.99;
        let r = sp.residuals(&sims);
        assert_eq!(r.rows(2, 4).amax(), 0.0);
        let e = sp.score(vec![1.0, 1.0], sims, Vec::new());
        assert!((e.objective - (1.01f64.ln().powi(2) + 0.99f64.ln().powi(2))).abs() < 1e-15);
        assert_eq!((sp.hits(&sims), sp.n_fitted()), (2, 2));
        assert_eq!(problem.hits(&sims), 2);
        // Its evaluations run the UCS tests alone (they give both moduli); the full
        // problem's run all four.
        let runs = |p: &Problem| (0..4).map(|t| p.runs(t)).collect::<Vec<_>>();
        assert_eq!(runs(&sp), [true, true, false, false]);
        assert_eq!(runs(&problem), [true; 4]);
        // A stage point lifts to every knob: its two values, the strengths from the base.
        let full = problem.values_of(&sp, &[11.0, 22.0]);
        assert_eq!(full[..2], [11.0, 22.0]);
        assert_eq!(full[2..], problem.config_values[2..]);
        // The search of that stage on the synthetic problem (each target depends on its own
        // knob and its partner's) ends with both moduli on target and the strengths unmoved.
        let star = problem.config_values.clone();
        let d = [0.3, -0.3, 0.2, -0.2, 0.1, -0.1];
        let mut off = sp.clone();
        for ((k, s), d) in problem.knobs.iter().zip(&star).zip(d) {
            k.set(&mut off.base, s * f64::exp(d));
        }
        let mut eval = synthetic(&problem, |_| false);
        let x0: Vec<f64> = off.knobs.iter().map(|k| k.get(&off.base)).collect();
        let mut lifted = |p: &Problem, pts: &[Vec<f64>]| {
            let full: Vec<Vec<f64>> = pts.iter().map(|v| problem.values_of(p, v)).collect();
            let e = eval(p, &full)?;
            Ok(e.into_iter()
                .zip(pts)
                .map(|(e, v)| p.score(v.clone(), e.sims, e.failures))
                .collect())
        };
        let stage =
            one_stage(&off, x0, 8, &mut lifted).expect("the synthetic problem has no failures");
        assert_eq!(stage.stop, "every target within tolerance");
        assert_eq!(stage.best.values.len(), 2);
        let e = stage.best.sims;
        assert!((e[0] / t[0] - 1.0).abs() <= 0.05 && (e[1] / t[1] - 1.0).abs() <= 0.05);
        assert!(problem.hits(&e) < 6, "the peaks were not fitted");
    }

    #[test]
    fn a_failed_point_scores_infinite_and_a_failed_start_is_a_clear_error() {
        let (_, problem) = problem();
        let e = problem.score(
            problem.config_values.clone(),
            [f64::NAN; 6],
            vec!["Ucs at 90 deg, seed 3: unstable".into()],
        );
        assert!(!e.ok() && e.objective == f64::INFINITY);
        // A NaN group mean alone (no failure recorded) is not scored as a near-zero one.
        let mut sims = problem.targets.values;
        sims[0] = f64::NAN;
        let e = problem.score(problem.config_values.clone(), sims, Vec::new());
        assert_eq!(e.objective, f64::INFINITY);

        let mut eval = synthetic(&problem, |_| true);
        let err = one_stage(&problem, problem.config_values.clone(), 4, &mut eval)
            .err()
            .expect("nothing to search from")
            .to_string();
        assert!(
            err.contains("start point")
                && err.contains("matrix.emod_gpa = ")
                && err.contains("seed 7: run became unstable"),
            "{err}"
        );
    }

    #[test]
    fn the_simulation_cache_reads_old_results_and_failures() {
        let done: SimRecord = serde_json::from_str("[5.0e9,1.25e7]").unwrap();
        assert!(matches!(done, SimRecord::Done((e, p)) if e == 5.0e9 && p == 1.25e7));
        let text = serde_json::to_string(&SimRecord::Failed {
            failed: "unstable".into(),
        })
        .unwrap();
        let back: SimRecord = serde_json::from_str(&text).unwrap();
        assert!(matches!(back, SimRecord::Failed { failed } if failed == "unstable"));
    }

    /// The method-default problem with these knobs, before and after a warm start from
    /// `file` (the shipped `calibrated.toml`, possibly edited).
    fn warm_started(knobs: Vec<Knob>, file: &CalibratedFile) -> (Study, Problem, Problem) {
        let (mut study, _) = problem();
        study
            .raw
            .calibration
            .as_mut()
            .expect("set by problem()")
            .knobs = Some(knobs);
        let lab = LabData::load(&study.lab_dir).unwrap();
        let before = Problem::new(&study, &lab).unwrap();
        let mut after = before.clone();
        let path = Path::new("calibrated.toml");
        let sha = CalibratedFile::read(path).unwrap().1;
        after.start_from(file, path, &sha).unwrap();
        (study, before, after)
    }

    #[test]
    fn a_warm_start_on_a_knob_subset_keeps_the_previous_stiffnesses() {
        let (file, _) = CalibratedFile::read(Path::new("calibrated.toml")).unwrap();
        let (_, before, problem) = warm_started(
            vec![
                Knob::MatrixTensile,
                Knob::MatrixCohesion,
                Knob::JointTensile,
                Knob::JointCohesion,
            ],
            &file,
        );
        // The config holds Tables 5-6: a modulus 30 times below the calibrated one.
        assert!(before.base.matrix.emod_gpa < file.matrix.emod_gpa / 10.0);
        let friction = before.base.matrix.friction;
        // Not moved by this search, but fitted by the previous one: the file's.
        assert_eq!(problem.base.matrix.emod_gpa, file.matrix.emod_gpa);
        assert_eq!(
            problem.base.lamination.kn_gpa_per_m,
            file.lamination.kn_gpa_per_m
        );
        // Moved: the file's as well.
        assert_eq!(problem.base.matrix.tensile_mpa, file.matrix.tensile_mpa);
        // Never fitted: the config's.
        assert_eq!(problem.base.matrix.friction, friction);
    }

    #[test]
    fn the_tied_joint_strength_moves_both_joint_strengths_at_their_start_ratio() {
        let c: RawCalibration = toml::from_str("knobs = [\"joint_strength\"]").unwrap();
        assert_eq!(c.knobs(), vec![Knob::JointStrength]);
        let k = Knob::JointStrength;
        assert_eq!(k.unit(), "MPa");
        let mut raw = shipped_study().raw;
        raw.lamination.tensile_mpa = 0.1;
        raw.lamination.cohesion_mpa = 0.2;
        assert_eq!(k.get(&raw), 0.1);
        k.set(&mut raw, 0.3);
        assert_eq!(raw.lamination.tensile_mpa, 0.3);
        assert!((raw.lamination.cohesion_mpa - 0.6).abs() < 1e-15);
        // A strength: the similarity step moves it by the peaks' error.
        assert_eq!(k.similarity_log_step(0.2, -0.1), 0.1);
        // A warm start takes both of the file's joint strengths, and so its ratio.
        let (mut file, _) = CalibratedFile::read(Path::new("calibrated.toml")).unwrap();
        file.lamination.tensile_mpa = 0.15;
        file.lamination.cohesion_mpa = 0.3;
        let (_, _, p) = warm_started(vec![Knob::MatrixCohesion, Knob::JointStrength], &file);
        assert_eq!(p.base.lamination.tensile_mpa, 0.15);
        assert_eq!(p.base.lamination.cohesion_mpa, 0.3);
        // The specimen-level strength scale keeps the ratio too.
        let mut r = p.base.clone();
        scale_strengths(&mut r, 2.0);
        assert!((r.lamination.cohesion_mpa / r.lamination.tensile_mpa - 2.0).abs() < 1e-12);
    }

    #[test]
    fn the_lamina_spacing_is_a_knob_that_similarity_steps_leave_alone_and_a_warm_start_takes() {
        // Named in a config as the other knobs are.
        let c: RawCalibration =
            toml::from_str("knobs = [\"matrix_cohesion\", \"lamina_spacing\"]").unwrap();
        assert_eq!(c.knobs(), vec![Knob::MatrixCohesion, Knob::LaminaSpacing]);
        let k = Knob::LaminaSpacing;
        assert_eq!((k.name(), k.unit()), ("lamination.spacing_mm", "mm"));
        let mut raw = shipped_study().raw;
        k.set(&mut raw, 6.0);
        assert_eq!((raw.lamination.spacing_mm, k.get(&raw)), (6.0, 6.0));
        // A similarity step: stiffnesses by -re, strengths by -rp, the spacing not at all.
        let (re, rp) = (0.2, -0.1);
        assert_eq!(Knob::MatrixEmod.similarity_log_step(re, rp), -0.2);
        assert_eq!(Knob::JointKs.similarity_log_step(re, rp), -0.2);
        assert_eq!(Knob::JointCohesion.similarity_log_step(re, rp), 0.1);
        assert_eq!(k.similarity_log_step(re, rp), 0.0);
        // A warm start with the spacing a knob takes the file's spacing; without, the config's.
        let (mut file, _) = CalibratedFile::read(Path::new("calibrated.toml")).unwrap();
        file.lamination.spacing_mm = 6.0;
        let (_, _, with) = warm_started(vec![Knob::MatrixCohesion, Knob::LaminaSpacing], &file);
        assert_eq!(with.base.lamination.spacing_mm, 6.0);
        let (study, _, without) = warm_started(vec![Knob::MatrixCohesion], &file);
        assert_eq!(
            without.base.lamination.spacing_mm,
            study.raw.lamination.spacing_mm
        );
    }

    #[test]
    fn the_strength_fabric_is_a_knob_that_starts_isotropic_and_similarity_steps_leave_alone() {
        let c: RawCalibration = toml::from_str("knobs = [\"matrix_tensile\", \"fabric\"]").unwrap();
        assert_eq!(c.knobs(), vec![Knob::MatrixTensile, Knob::Fabric]);
        let k = Knob::Fabric;
        assert_eq!(k.name(), "matrix.across_strength_ratio");
        let mut raw = shipped_study().raw;
        assert_eq!((raw.matrix.across_strength_ratio, k.get(&raw)), (None, 1.0));
        k.set(&mut raw, 0.6);
        assert_eq!(
            (raw.matrix.across_strength_ratio, k.get(&raw)),
            (Some(0.6), 0.6)
        );
        assert_eq!(k.similarity_log_step(0.2, -0.1), 0.0);
        // A warm start from a file without a fabric starts it isotropic.
        let (file, _) = CalibratedFile::read(Path::new("calibrated.toml")).unwrap();
        let (_, _, with) = warm_started(vec![Knob::MatrixTensile, Knob::Fabric], &file);
        assert_eq!(with.base.matrix.across_strength_ratio, Some(1.0));
    }

    /// `fit_moduli = false`: the objective counts the four peaks alone, so a modulus miss
    /// no strength can close adds nothing to it, and a stiffness knob is refused.
    #[test]
    fn a_search_told_not_to_fit_the_moduli_scores_the_peaks_alone() {
        let mut study = shipped_study();
        let lab = LabData::load(&study.lab_dir).unwrap();
        let shipped = Problem::new(&study, &lab).unwrap();
        assert_eq!(shipped.fitted, [true; 6]);
        let c = study.raw.calibration.as_mut().unwrap();
        c.fit_moduli = false;
        let peaks = Problem::new(&study, &lab).unwrap();
        assert_eq!(peaks.fitted, [false, false, true, true, true, true]);
        assert_eq!(peaks.n_fitted(), 4);
        // Every target 10% high but the parallel modulus, 63% high (the shipped model's).
        let mut sims = peaks.targets.values.map(|t| 1.1 * t);
        sims[0] = 1.63 * peaks.targets.values[0];
        let (all, four) = (shipped.residuals(&sims), peaks.residuals(&sims));
        assert_eq!((four[0], four[1]), (0.0, 0.0));
        assert!((four[2] - 1.1f64.ln()).abs() < 1e-12 && (all[0] - 1.63f64.ln()).abs() < 1e-12);
        assert_eq!(peaks.hits(&peaks.targets.values), 4);
        let c = study.raw.calibration.as_mut().unwrap();
        c.knobs = Some(vec![Knob::MatrixTensile, Knob::MatrixEmod]);
        let Err(err) = Problem::new(&study, &lab) else {
            panic!("a stiffness knob with fit_moduli = false was accepted")
        };
        let err = err.to_string();
        assert!(
            err.contains("fit_moduli") && err.contains("matrix.emod_gpa"),
            "{err}"
        );
    }

    #[test]
    fn a_warm_start_from_another_matrix_model_is_refused() {
        let (_, mut problem) = problem();
        let path = Path::new("calibrated.toml");
        let (mut file, sha) = CalibratedFile::read(path).unwrap();
        file.matrix.model = "parallel_bond".into();
        let err = problem
            .start_from(&file, path, &sha)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("calibrated.toml") && err.contains("parallel_bond"),
            "{err}"
        );
        file.matrix.model = problem.base.matrix.model.clone();
        file.matrix.tensile_mpa = 0.0;
        let err = problem
            .start_from(&file, path, &sha)
            .unwrap_err()
            .to_string();
        assert!(err.contains("matrix.tensile_mpa"), "{err}");
    }
}
