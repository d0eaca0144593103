//! The study as a plan of stages: lab data -> audit -> one simulated twin per lab specimen
//! (UCS and point load, at the specimen's orientation, each with its own seed) -> statistics ->
//! report. The plan owns no physics; each stage is a function of typed inputs.
//!
//! Twins run in parallel with rayon (one serial engine per twin, so results do not depend on
//! the thread count). Each finished twin is written at once to `cache/twins/<key>/` (the key:
//! [`twin_dir`]), so an interrupted run loses nothing already computed and a rerun resumes.

use crate::analysis::audit::{audit, Finding};
use crate::config::Study;
use crate::data::{LabData, Orientation};
use crate::simulate::{simulate, write_atomic, Outcome, TestKind, CODE_HASH, GIT_COMMIT};
use anyhow::Context;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;

/// A lab specimen and the simulated test that twins it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwinJob {
    pub test: TestKind,
    pub sample_id: String,
    pub orientation: Orientation,
    pub seed: u64,
    /// Specimen-level fit: the factor of the specimen's adjustment ([`adjust`]).
    #[serde(default)]
    pub scale: Option<f64>,
}

/// A finished twin.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Twin {
    pub job: TwinJob,
    pub outcome: Outcome,
    /// Failure picture (SVG text).
    pub picture_svg: String,
}

/// The twins of one protocol and the study they ran from.
#[derive(Clone, Debug)]
pub struct ProtocolRun<'a> {
    pub key: &'static str,
    pub title: String,
    pub kind: crate::report::model::ProtocolKind,
    pub description: String,
    pub study: &'a Study,
    pub twins: &'a [Twin],
}

/// Everything the statistics and the report are computed from.
#[derive(Clone, Debug)]
pub struct StudyRun {
    pub lab: LabData,
    pub audit: Vec<Finding>,
    /// The paper's Tables 5-6 as published (the config's own parameters).
    pub twins: Vec<Twin>,
    /// Rock-level calibrated prediction and specimen-level fit, when calibration is on.
    pub calibrated: Option<Calibrated>,
    pub wall_s: f64,
    /// Simulated twins of every protocol, and how many of them were read back from the twin
    /// cache of an earlier run (same configuration and code) instead of run.
    pub simulations: usize,
    pub resumed: usize,
}

/// The calibrated protocols.
#[derive(Clone, Debug)]
pub struct Calibrated {
    pub file: crate::calibrate::CalibratedFile,
    pub study: Study,
    pub rock: Vec<Twin>,
    /// The fit: per specimen, the nearest of a similarity-step and a secant-step trial, and of
    /// a second secant step where both missed by more than the calibration's tolerance.
    pub fit: Vec<Twin>,
    /// Each fitted specimen rerun with the others' mean scale.
    pub loo: Vec<Twin>,
}

/// splitmix64: a well-mixed 64-bit hash step.
pub(crate) fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of one twin: derived from the study seed, the test and the sample id only.
pub fn twin_seed(master: u64, test: TestKind, sample_id: &str) -> u64 {
    let mut h = mix(master ^ if test == TestKind::Ucs { 0x55 } else { 0xaa });
    for b in sample_id.bytes() {
        h = mix(h ^ b as u64);
    }
    h
}

/// Loading angle to the lamination for a lab orientation.
pub fn angle_of(o: Orientation) -> f64 {
    match o {
        Orientation::Parallel => 0.0,
        Orientation::Perpendicular => 90.0,
    }
}

/// One job per lab UCS specimen and per lab point-load specimen.
pub fn plan(study: &Study, lab: &LabData) -> Vec<TwinJob> {
    let mut jobs = Vec::new();
    for u in &lab.ucs {
        jobs.push(TwinJob {
            test: TestKind::Ucs,
            sample_id: u.sample_id.clone(),
            orientation: u.orientation,
            seed: twin_seed(study.seed, TestKind::Ucs, &u.sample_id),
            scale: None,
        });
    }
    for p in &lab.point_load {
        jobs.push(TwinJob {
            test: TestKind::PointLoad,
            sample_id: p.sample_id.clone(),
            orientation: p.orientation,
            seed: twin_seed(study.seed, TestKind::PointLoad, &p.sample_id),
            scale: None,
        });
    }
    jobs
}

/// Where finished twins of one test of this study are kept: keyed by the model of that test
/// ([`crate::config::test_model_sha256`]: the specimen, the contact models, the engine and that
/// test's section, as parsed) and by the code's content hash. A comment, the lab or report
/// settings, or the other test's section can change without rerunning them; a change to
/// anything a simulation of this test reads reruns them.
/// (A timestep set apart from `[engine]`'s, as the timestep sweep sets it, is part of the key.)
pub fn twin_dir(study: &Study, test: TestKind) -> PathBuf {
    let model = crate::config::test_model_sha256(&study.raw, test);
    let dt = study
        .test_dt_safety
        .map(|d| format!("-dt{:016x}", d.to_bits()))
        .unwrap_or_default();
    study.cache_dir.join("twins").join(format!(
        "{}-{}{dt}-{}",
        test.name(),
        &model[..12],
        CODE_HASH
    ))
}

/// A job's file in its test's twin folder (`dir`, from [`twin_dir`]).
fn twin_file(dir: &std::path::Path, job: &TwinJob) -> PathBuf {
    let scale = job
        .scale
        .map(|s| format!("-s{:016x}", s.to_bits()))
        .unwrap_or_default();
    dir.join(format!("{}-{}{scale}.json", job.sample_id, job.seed))
}

/// The specimen-level adjustment by the factor `s`. A UCS specimen's strengths are scaled
/// (its modulus is compared with the lab's too, so the stiffnesses stay); a point-load
/// specimen's stresses are (strengths and stiffnesses: the lab measured no stiffness of it),
/// under which its peak scales by `s` in exact arithmetic (`calibrate::scale_stresses`). A strength scale
/// alone cannot fit every point-load specimen: at strengths scaled down several times the
/// broken block still carries load by contact stiffness and friction, and the peak stops
/// following the strengths (the notebook's specimen-fit section).
pub fn adjust(raw: &mut crate::config::RawConfig, test: TestKind, s: f64) {
    match test {
        TestKind::Ucs => crate::calibrate::scale_strengths(raw, s),
        TestKind::PointLoad => crate::calibrate::scale_stresses(raw, s),
    }
}

/// The study a job runs: the protocol's, with the job's adjustment applied.
fn job_study(study: &Study, job: &TwinJob) -> anyhow::Result<Study> {
    match job.scale {
        None => Ok(study.clone()),
        Some(s) => {
            let mut raw = study.raw.clone();
            adjust(&mut raw, job.test, s);
            // An adjusted twin reruns its specimen (the packing its unadjusted twin kept), so
            // an invalid result is reported, not retested on another packing.
            raw.point_load_test.invalid_retests = 0;
            Ok(Study::from_raw(
                raw,
                &study.config_path,
                study.config_sha256.clone(),
            )?)
        }
    }
}

/// The twin kept at `path`, if it is this job's. The file's name holds the test, the sample,
/// the seed and the adjustment but not the orientation, which comes from the lab data: a
/// specimen whose orientation was corrected in the lab file keeps its name and seed, and its
/// old twin, loaded the other way, must be run again rather than reused.
fn cached_twin(path: &std::path::Path, job: &TwinJob) -> Option<Twin> {
    let text = std::fs::read_to_string(path).ok()?;
    let t = serde_json::from_str::<Twin>(&text).ok()?;
    (t.job == *job).then_some(t)
}

/// Runs (or resumes) every twin of the plan.
pub fn run_twins(
    study: &Study,
    jobs: &[TwinJob],
    bars: &MultiProgress,
) -> anyhow::Result<(Vec<Twin>, usize)> {
    // Each test's folder, its model hashed once for all of its jobs.
    let dirs = [TestKind::Ucs, TestKind::PointLoad].map(|test| twin_dir(study, test));
    for dir in &dirs {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let dir_of = |test: TestKind| match test {
        TestKind::Ucs => &dirs[0],
        TestKind::PointLoad => &dirs[1],
    };
    let style = ProgressStyle::with_template("{prefix:>16} [{bar:30}] {percent:>3}% {msg}")
        .context("progress template")?;
    let results: Vec<anyhow::Result<(Twin, bool)>> = jobs
        .par_iter()
        .map(|job| {
            let path = twin_file(dir_of(job.test), job);
            if let Some(t) = cached_twin(&path, job) {
                return Ok((t, true));
            }
            let bar = bars.add(ProgressBar::new(1000));
            bar.set_style(style.clone());
            bar.set_prefix(format!(
                "{} {}",
                if job.test == TestKind::Ucs {
                    "UCS"
                } else {
                    "PL"
                },
                job.sample_id
            ));
            bar.set_message(job.orientation.as_str().to_string());
            let job_study = job_study(study, job)?;
            let (outcome, world) = simulate(
                &job_study,
                job.test,
                angle_of(job.orientation),
                true,
                job.seed,
                |f| bar.set_position((f * 1000.0) as u64),
            )
            .with_context(|| format!("twin {:?} {}", job.test, job.sample_id))?;
            bar.finish_with_message("done");
            let picture_svg = crate::simulate::picture(study, &world, &outcome);
            let twin = Twin {
                job: job.clone(),
                outcome,
                picture_svg,
            };
            write_atomic(&path, serde_json::to_string(&twin)?.as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
            Ok((twin, false))
        })
        .collect();
    let mut twins = Vec::with_capacity(results.len());
    let mut resumed = 0;
    for r in results {
        let (t, cached) = r?;
        resumed += cached as usize;
        twins.push(t);
    }
    Ok((twins, resumed))
}

/// The lab value a twin is compared with (MPa for UCS, kN for point load) and its simulated
/// value in the same unit.
fn lab_and_sim(lab: &LabData, t: &Twin) -> Option<(f64, f64)> {
    match (&t.outcome.ucs, &t.outcome.point_load) {
        (Some(u), _) => lab
            .ucs_row(&t.job.sample_id)
            .map(|r| (r.ucs_mpa.value, u.ucs / 1e6)),
        (_, Some(p)) => lab
            .point_load
            .iter()
            .find(|r| r.sample_id == t.job.sample_id)
            .map(|r| (r.force_kn.value, p.peak_force / 1e3)),
        _ => None,
    }
}

/// Whether two twins are runs of the same specimen and test (in different protocols or trials).
fn same_specimen(a: &Twin, b: &Twin) -> bool {
    a.job.sample_id == b.job.sample_id && a.job.test == b.job.test
}

/// Specimen-level fit (the paper's protocol): each specimen adjusted ([`adjust`]) by
/// lab / simulated of its twin (times the scale that twin already had). UCS peaks scale with
/// the strengths in the quasi-static limit and point-load peaks with the stresses exactly
/// (similarity), so each step lands near the lab value;
/// the pipeline takes this step, then a secant step (`fit_jobs_secant`), and the report shows
/// how near they land.
pub fn fit_jobs(lab: &LabData, twins: &[Twin]) -> Vec<TwinJob> {
    twins
        .iter()
        .filter_map(|t| {
            let (l, s) = lab_and_sim(lab, t)?;
            (s > 0.0).then(|| TwinJob {
                scale: Some(t.job.scale.unwrap_or(1.0) * l / s),
                // The packing the twin kept (a retest's when its first one was invalid).
                seed: t.outcome.provenance.seed,
                ..t.job.clone()
            })
        })
        .collect()
}

/// The fit's second step, a secant step in log space: from a specimen's two runs (scale,
/// peak) it takes the measured exponent `a` of peak ~ scale^a and scales by
/// (lab / peak)^(1/a). When failure changes mode with the strength scale `a` is far from 1
/// and the similarity step under- or overshoots. Against noise, an exponent below 0.25 (or a
/// pair of runs too close to measure it) falls back to a similarity step, one above 4 is
/// taken as 4, and the step's factor is kept within [1/4, 4].
pub fn fit_jobs_secant(lab: &LabData, before: &[Twin], after: &[Twin]) -> Vec<TwinJob> {
    after
        .iter()
        .filter_map(|t| {
            let (l, s1) = lab_and_sim(lab, t)?;
            let k1 = t.job.scale.unwrap_or(1.0);
            let previous = before.iter().find(|b| same_specimen(b, t)).and_then(|b| {
                let (_, s0) = lab_and_sim(lab, b)?;
                Some((b.job.scale.unwrap_or(1.0), s0))
            });
            (s1 > 0.0).then(|| TwinJob {
                scale: Some(secant_scale(previous, (k1, s1), l)),
                ..t.job.clone()
            })
        })
        .collect()
}

/// The scale of the secant step from the runs `(scale, peak)` `previous` and
/// `current` towards the peak `lab` (see `fit_jobs_secant`).
pub fn secant_scale(previous: Option<(f64, f64)>, (k1, s1): (f64, f64), lab: f64) -> f64 {
    let exponent = previous
        .and_then(|(k0, s0)| {
            let dk = (k1 / k0).ln();
            (s0 > 0.0 && dk.abs() > 0.05).then(|| (s1 / s0).ln() / dk)
        })
        .filter(|a| *a >= 0.25)
        .map_or(1.0, |a| a.min(4.0));
    k1 * (lab / s1).powf(1.0 / exponent).clamp(0.25, 4.0)
}

/// Each specimen's run nearest its lab value (in log ratio) among its trials `a` and `b`,
/// as a trial-and-error calibration keeps its best trial. A point-load peak can jump with a
/// small strength change (the fracture takes another path), so the later trial is not
/// always the nearer one.
pub fn closest_trials(lab: &LabData, a: &[Twin], b: &[Twin]) -> Vec<Twin> {
    a.iter()
        .map(|ta| {
            b.iter()
                .find(|tb| same_specimen(tb, ta))
                .filter(|tb| miss(lab, tb) < miss(lab, ta))
                .unwrap_or(ta)
                .clone()
        })
        .collect()
}

/// How far a twin lies from its lab value: |ln(simulated / lab)| (infinite without both).
fn miss(lab: &LabData, t: &Twin) -> f64 {
    lab_and_sim(lab, t)
        .filter(|(l, s)| *l > 0.0 && *s > 0.0)
        .map_or(f64::INFINITY, |(l, s)| (s / l).ln().abs())
}

/// The fit's third trial, for the specimens whose nearer trial (`kept`) still misses its lab
/// value by more than `tolerance` (a factor 1 + `tolerance` either way): a secant step from
/// their two trials (`first`, `second`), as a trial-and-error fit takes another trial when
/// the last two missed. A trial reruns the specimen with scaled strengths, which acts on its
/// failure sequence like a new packing, so two trials do not always land (session 34: both of
/// SH-1's missed by 15% or more at 0.00625 m/s).
pub fn fit_jobs_third(
    lab: &LabData,
    first: &[Twin],
    second: &[Twin],
    kept: &[Twin],
    tolerance: f64,
) -> Vec<TwinJob> {
    let outside = |j: &TwinJob| {
        kept.iter()
            .find(|t| t.job.sample_id == j.sample_id && t.job.test == j.test)
            .is_some_and(|t| miss(lab, t) > (1.0 + tolerance).ln())
    };
    fit_jobs_secant(lab, first, second)
        .into_iter()
        .filter(outside)
        .collect()
}

/// Leave-one-out jobs of the specimen-level fit: each specimen rerun with the geometric mean
/// of the scales fitted to the other specimens of its test and orientation.
pub fn loo_jobs(fit: &[Twin]) -> Vec<TwinJob> {
    let key = |t: &Twin| (t.job.test == TestKind::Ucs, t.job.orientation);
    let scales = loo_of(fit, key, |t| t.job.scale.unwrap_or(1.0), geo_mean);
    fit.iter()
        .zip(scales)
        .map(|(t, s)| TwinJob {
            scale: Some(s),
            ..t.job.clone()
        })
        .collect()
}

/// Lab data, audit and twins of every protocol the config asks for.
pub fn run_study(study: &Study, bars: &MultiProgress) -> anyhow::Result<StudyRun> {
    let t0 = Instant::now();
    let lab = LabData::load(&study.lab_dir)?;
    let findings = audit(&lab);
    let jobs = plan(study, &lab);
    let (twins, mut resumed) = run_twins(study, &jobs, bars)?;
    let mut simulations = twins.len();
    let settings = study.raw.calibration.clone().unwrap_or_default();
    let file = match settings.mode.as_str() {
        "off" => None,
        "run" | "file" => {
            if settings.mode == "run" {
                crate::calibrate::run(study, &lab, bars, None)?;
            }
            Some(crate::calibrate::CalibratedFile::read_for(study)?)
        }
        other => anyhow::bail!(
            "config {}: calibration.mode '{other}': use off, file or run",
            study.config_path.display()
        ),
    };
    let calibrated = match file {
        None => None,
        Some((file, sha)) => {
            let cal = file.apply(study, &sha)?;
            let (rock, r1) = run_twins(&cal, &plan(&cal, &lab), bars)?;
            let (fit1, r2) = run_twins(&cal, &fit_jobs(&lab, &rock), bars)?;
            let (fit2, r3) = run_twins(&cal, &fit_jobs_secant(&lab, &rock, &fit1), bars)?;
            let kept = closest_trials(&lab, &fit1, &fit2);
            let third = fit_jobs_third(&lab, &fit1, &fit2, &kept, settings.tolerance);
            let (fit3, r5) = run_twins(&cal, &third, bars)?;
            let fit = closest_trials(&lab, &kept, &fit3);
            let (loo, r4) = run_twins(&cal, &loo_jobs(&fit), bars)?;
            resumed += r1 + r2 + r3 + r4 + r5;
            simulations += rock.len() + fit1.len() + fit2.len() + fit3.len() + loo.len();
            Some(Calibrated {
                file,
                study: cal,
                rock,
                fit,
                loo,
            })
        }
    };
    Ok(StudyRun {
        lab,
        audit: findings,
        twins,
        calibrated,
        wall_s: t0.elapsed().as_secs_f64(),
        simulations,
        resumed,
    })
}

/// Our micro-parameters next to the paper's Tables 5-6.
pub fn micro_parameters(study: &Study) -> Vec<crate::report::model::MicroParameter> {
    use crate::report::model::MicroParameter;
    use crate::specimen::lamination::{paper_flat_joint, paper_smooth_joint};
    use crate::specimen::MatrixModel;
    let mut v = Vec::new();
    let mut add = |group: &str, name: &str, value: f64, unit: &str, paper: Option<f64>| {
        v.push(MicroParameter {
            group: group.into(),
            name: name.into(),
            value,
            unit: unit.into(),
            paper_value: paper,
        })
    };
    let pf = paper_flat_joint();
    add("disc", "density", study.density, "kg/m3", Some(2330.0));
    add("disc", "smallest radius", study.rmin * 1e3, "mm", None);
    if study.pl_rmin != study.rmin {
        add(
            "disc",
            "smallest radius, point-load blocks",
            study.pl_rmin * 1e3,
            "mm",
            None,
        );
    }
    add("disc", "radius ratio", study.radius_ratio, "", None);
    add("disc", "porosity (2D)", study.porosity, "", None);
    let (group, emod, kratio, tensile, cohesion, phi, mu) = match study.matrix {
        MatrixModel::FlatJoint(f) => (
            "flat joint (matrix)",
            f.emod,
            f.kratio,
            f.tensile,
            f.cohesion,
            f.friction_angle,
            f.friction,
        ),
        MatrixModel::ParallelBond(p) => (
            "parallel bond (matrix)",
            p.emod,
            p.kratio,
            p.tensile,
            p.cohesion,
            p.friction_angle,
            p.linear.friction,
        ),
    };
    add(
        group,
        "effective modulus",
        emod / 1e9,
        "GPa",
        Some(pf.emod / 1e9),
    );
    add(
        group,
        "normal/shear stiffness ratio",
        kratio,
        "",
        Some(pf.kratio),
    );
    add(
        group,
        "particle friction coefficient",
        mu,
        "",
        Some(pf.friction),
    );
    add(
        group,
        "tensile strength",
        tensile / 1e6,
        "MPa",
        Some(pf.tensile / 1e6),
    );
    add(
        group,
        "cohesion",
        cohesion / 1e6,
        "MPa",
        Some(pf.cohesion / 1e6),
    );
    add(
        group,
        "friction angle",
        phi.to_degrees(),
        "deg",
        Some(pf.friction_angle.to_degrees()),
    );
    if let Some(s) = study.strength_scaling[0] {
        add(
            group,
            "strengths stated at smallest radius (scaled by its ratio to a specimen's, to the power below)",
            s.rmin * 1e3,
            "mm",
            None,
        );
        add(group, "strength size exponent", s.exponent, "", None);
    }
    if study.lamination.is_some() && study.fabric[0] != 1.0 {
        add(
            group,
            "strength fabric: bond strengths across the laminae over along them",
            study.fabric[0],
            "",
            None,
        );
    }
    if let Some(l) = &study.lamination {
        let ps = paper_smooth_joint();
        let g = "smooth joint (laminae)";
        add(
            g,
            "normal stiffness",
            l.joint.kn / 1e9,
            "GPa/m",
            Some(ps.kn / 1e9),
        );
        add(
            g,
            "shear stiffness",
            l.joint.ks / 1e9,
            "GPa/m",
            Some(ps.ks / 1e9),
        );
        add(
            g,
            "tensile strength",
            l.joint.tensile / 1e6,
            "MPa",
            Some(ps.tensile / 1e6),
        );
        add(
            g,
            "shear strength (cohesion)",
            l.joint.cohesion / 1e6,
            "MPa",
            Some(ps.cohesion / 1e6),
        );
        add(
            g,
            "friction coefficient",
            l.joint.friction,
            "",
            Some(ps.friction),
        );
        add(g, "spacing", l.spacing * 1e3, "mm", None);
    }
    v
}

fn orientation_mean(v: &[(Orientation, f64)], o: Orientation) -> f64 {
    let xs: Vec<f64> = v.iter().filter(|x| x.0 == o).map(|x| x.1).collect();
    xs.iter().sum::<f64>() / xs.len().max(1) as f64
}

/// The R2 budget of one test in words: where the misfit comes from, what bounds the R2, and
/// what the tests find (`analysis::budget`).
pub fn budget_statement(
    b: &crate::analysis::R2Budget,
    quantity: &str,
    unit: &str,
    digits: usize,
) -> String {
    let f = |ss: f64| format!("{:.3}", ss / b.ss_total);
    let mut text = format!(
        "{quantity}, where the misfit comes from (fractions of the lab's sum of squares, adding \
         up to 1 - R2 = {:.3}): the lab's own scatter within an orientation {}, the \
         simulation's bias of the orientation means {}, the twins' packing scatter {}, their \
         chance correlation with the lab {}. No prediction that gives every specimen of an \
         orientation one value can exceed R2 = {:.3}; predicted by the mean of its \
         orientation's twins, each specimen would give R2 = {:.3}; over every pairing of the \
         twins with the specimens the R2 averages {:.3} (here {:.3}).",
        1.0 - b.r2,
        f(b.ss_lab_scatter),
        f(b.ss_group_bias),
        f(b.ss_sim_scatter),
        f(b.ss_cross),
        b.r2_ceiling,
        b.r2_group_means,
        b.r2_unpaired,
        b.r2,
    );
    let n: Vec<String> = b.groups.iter().map(|g| g.n.to_string()).collect();
    let found = b.findings(quantity, unit, digits);
    if found.is_empty() {
        text.push_str(&format!(
            " Within each orientation the tests find no difference between lab and simulation \
             in mean or scatter (5% family-wise; n = {}).",
            n.join(" and ")
        ));
        // Named only when it is suggestive (p < 0.1): a p of 0.6 is not close to anything.
        if let Some(c) = b.closest().filter(|c| c.p < 0.1) {
            text.push_str(&format!(
                " Closest to a finding: {quantity} {}, {} ratio {:.2}, p = {} against the {} \
                 that Holm's rule asks of the smallest of the {} tests; with so few specimens \
                 only large differences can be shown.",
                c.orientation.as_str(),
                c.what,
                c.ratio,
                crate::analysis::budget::p_text(c.p),
                crate::analysis::budget::p_text(c.threshold),
                c.tests
            ));
        }
    } else {
        text.push(' ');
        text.push_str(&found.join(" "));
    }
    // A model whose twins were draws of the lab's rock would scatter as the lab does: the
    // excess over the lab's scatter is what the model adds.
    let excess = b.ss_sim_scatter - b.ss_lab_scatter;
    if excess.max(b.ss_group_bias) <= 0.05 * b.ss_total {
        text.push_str(
            " Neither the bias nor any excess scatter of the twins over the lab's is large \
             (each at most 0.05 of the lab's sum of squares).",
        );
    } else {
        let named = |differs: fn(&crate::analysis::GroupComparison) -> bool| {
            let o: Vec<&str> = b
                .groups
                .iter()
                .filter(|g| differs(g))
                .map(|g| g.orientation.as_str())
                .collect();
            o.join(" and ")
        };
        let (larger, shown) = if excess > b.ss_group_bias {
            (
                format!(
                    "the twins' scatter ({:.3} against the lab's {:.3}) adds more than the bias \
                     does: one packing is a noisier draw of the model than a lab specimen is of \
                     the rock",
                    b.ss_sim_scatter / b.ss_total,
                    b.ss_lab_scatter / b.ss_total
                ),
                named(|g| g.scatter_differs),
            )
        } else {
            (
                "the bias adds more than any excess scatter of the twins over the lab's: the \
                 calibrated level is the larger part"
                    .to_string(),
                named(|g| g.mean_differs),
            )
        };
        text.push_str(&format!(" Of what the model adds to the misfit, {larger}"));
        if shown.is_empty() {
            text.push_str(&format!(
                "; in these numbers only, as the tests cannot tell it from chance with n = {}.",
                n.join(" and ")
            ));
        } else {
            text.push_str(&format!(", as the tests show for {shown} loading."));
        }
    }
    text
}

/// "What makes them differ": statements computed from this run's numbers.
pub fn discrepancy(
    study: &Study,
    input: &crate::report::model::ReportInput,
    twins: &[Twin],
    what: &str,
    studies: &[String],
) -> Vec<String> {
    use crate::specimen::MatrixModel;
    let mut out = Vec::new();
    let s = &input.stats.ucs;
    out.push(format!(
        "UCS: our R2 about the 1:1 line is {:.3} against the paper's printed {:.2} (recomputed \
         from its Table 8: {:.4}). Simulated mean {:.3} MPa vs lab {:.3} MPa (bias {:+.3} MPa, \
         RMSE {:.3} MPa). The paper's R2 compares each specimen with a model tuned by hand \
         until it matched; ours is a prediction from one parameter set ({what}).",
        s.r2,
        input.paper.r2_printed.value,
        input.paper.table8_recomputed.r2,
        s.sim_mean,
        s.lab_mean,
        s.bias,
        s.rmse
    ));
    let p = &input.stats.point_load;
    out.push(format!(
        "Point load: R2 {:.3}; simulated mean force {:.4} kN vs lab {:.4} kN ({:.1}% of lab).",
        p.r2,
        p.sim_mean,
        p.lab_mean,
        100.0 * p.sim_mean / p.lab_mean
    ));
    let [bu, bp] = crate::report::model::budgets(&input.ucs, &input.point_load);
    for (b, quantity, unit, digits) in [(bu, "UCS", "MPa", 2), (bp, "Point-load force", "kN", 3)] {
        if let Some(b) = b {
            out.push(budget_statement(&b, quantity, unit, digits));
        }
    }
    let e_sim: Vec<(Orientation, f64)> = input
        .ucs
        .iter()
        .map(|r| (r.orientation, r.sim_e_mpa))
        .collect();
    let e_lab: Vec<(Orientation, f64)> = input
        .ucs
        .iter()
        .filter_map(|r| r.lab_e_mpa.map(|e| (r.orientation, e)))
        .collect();
    let emod = match study.matrix {
        MatrixModel::FlatJoint(f) => f.emod,
        MatrixModel::ParallelBond(b) => b.emod,
    };
    out.push(format!(
        "Stiffness: the simulated Young's modulus (secant at 50% of peak) is {:.0} MPa parallel \
         and {:.0} MPa perpendicular against the lab's {:.0} and {:.0} MPa. The matrix contact \
         modulus is {:.2} GPa; a flat-jointed 2D packing is about as stiff as its \
         contact modulus, so a modulus of the lab's order needs an effective modulus of that \
         order, and the joints (normal stiffness {:.1} GPa/m against the matrix's \
         E*/(R1+R2) of about {:.0} GPa/m) soften it further.",
        orientation_mean(&e_sim, Orientation::Parallel),
        orientation_mean(&e_sim, Orientation::Perpendicular),
        orientation_mean(&e_lab, Orientation::Parallel),
        orientation_mean(&e_lab, Orientation::Perpendicular),
        emod / 1e9,
        study
            .lamination
            .map(|l| l.joint.kn / 1e9)
            .unwrap_or(f64::NAN),
        emod / (2.0 * study.rmin * (1.0 + study.radius_ratio) / 2.0) / 1e9,
    ));
    let (_, kratio) = study.matrix_emod_kratio();
    if kratio < 1.0 {
        out.push(format!(
            "Table 6 gives the normal-to-shear stiffness ratio as {kratio}: contacts {:.0} times \
             stiffer in shear than in compression, outside PFC practice (1-3) and giving a \
             negative lattice Poisson ratio (kn-ks)/(3kn+ks) = {:.2}. It is run as printed.",
            1.0 / kratio,
            (1.0 - 1.0 / kratio) / (3.0 + 1.0 / kratio)
        ));
    }
    let joints: usize = twins
        .iter()
        .map(|t| t.outcome.specimen.bonds.joint_bonds)
        .sum();
    let all: usize = twins
        .iter()
        .map(|t| {
            let b = &t.outcome.specimen.bonds;
            b.joint_bonds + b.matrix_bonds + b.alternate_bonds
        })
        .sum();
    if let Some(l) = &study.lamination {
        let placement = plane_placement(l);
        out.push(format!(
            "Resolution: with laminae {:.1} mm apart and discs {:.2}-{:.2} mm across, {:.0}% of \
             all bonds are smooth joints, so the joints' strengths ({:.3} MPa tension, {:.2} MPa \
             shear) govern both tests. {placement}",
            l.spacing * 1e3,
            2.0 * study.rmin * 1e3,
            2.0 * study.rmin * study.radius_ratio * 1e3,
            100.0 * joints as f64 / all.max(1) as f64,
            l.joint.tensile / 1e6,
            l.joint.cohesion / 1e6
        ));
    }
    let a = &input.anisotropy;
    out.push(format!(
        "Anisotropy (perpendicular / parallel): UCS {:.2} in the lab, {:.2} simulated; point \
         load {:.2} in the lab, {:.2} simulated.",
        a.ucs.lab, a.ucs.sim, a.point_load.lab, a.point_load.sim
    ));
    let ucs_discs: Vec<usize> = twins
        .iter()
        .filter(|t| t.outcome.ucs.is_some())
        .map(|t| t.outcome.specimen.particles)
        .collect();
    let loading = |stepped: bool, pause: Option<crate::lab::Pause>| match (stepped, pause) {
        (true, _) => "stepped (equilibrium)".to_string(),
        (false, Some(p)) => format!(
            "crack-paced (the walls stop after every break until none for {:.0} us)",
            p.quiet * 1e6
        ),
        (false, None) => "continuous".to_string(),
    };
    out.push(format!(
        "Numerical convergence: these peaks come from {} UCS loading at {} m/s platen and {} \
         point-load loading at {} m/s loader closing speed, with {}-{} discs per UCS \
         specimen and a timestep {} times the stable limit (2 / the highest natural \
         frequency, at every neighbour-list rebuild). The platens have friction \
         (0.3): with frictionless platens split laminae slid apart undamped and the parallel \
         UCS fell 8.5% per halving of the speed (docs/NOTEBOOK.md). The convergence studies shipped in \
         {} follow; the simulated values carry their numerical uncertainty on top of the \
         seed scatter.",
        loading(study.ucs.equilibrium_ratio.is_some(), study.ucs.pause),
        study.ucs.platen_speed,
        loading(
            study.point_load.equilibrium_ratio.is_some(),
            study.point_load.pause
        ),
        study.point_load.speed,
        ucs_discs.iter().min().copied().unwrap_or(0),
        ucs_discs.iter().max().copied().unwrap_or(0),
        study.sim.dt_safety,
        study.studies_dir.display(),
    ));
    out.extend(studies.iter().map(|s| format!("Convergence study: {s}")));
    let invalid = twins
        .iter()
        .filter(|t| t.outcome.point_load.as_ref().is_some_and(|p| !p.valid))
        .count();
    let retests = study.raw.point_load_test.invalid_retests;
    let retested: Vec<&Twin> = twins
        .iter()
        .filter(|t| !t.outcome.rejected.is_empty())
        .collect();
    if !retested.is_empty() {
        let forces: Vec<String> = retested
            .iter()
            .map(|t| {
                let kn: Vec<String> = t
                    .outcome
                    .rejected
                    .iter()
                    .map(|r| format!("{:.3}", r.peak_force / 1e3))
                    .collect();
                format!("{} {} kN", t.job.sample_id, kn.join(", "))
            })
            .collect();
        out.push(format!(
            "{} of {} simulated point-load tests ended invalid by ISRM (the fracture did not run \
             through both loading points) and were repeated on another packing, as a lab \
             discards an invalid test and tests another lump (at most {retests} retests); the \
             discarded attempts' forces: {}.",
            retested.len(),
            input.point_load.len(),
            forces.join("; ")
        ));
    }
    if invalid > 0 {
        out.push(format!(
            "{invalid} of {} simulated point-load tests are not valid by ISRM (the fracture does \
             not run through both loading points){}; they are reported, not dropped.",
            input.point_load.len(),
            if retests > 0 {
                format!(" after {retests} retests")
            } else {
                String::new()
            }
        ));
    }
    out
}

/// Rows, curves and pictures of one set of twins.
struct Rows {
    ucs: Vec<crate::report::model::UcsRow>,
    point_load: Vec<crate::report::model::PlRow>,
    curves: Vec<crate::report::model::Curve>,
    pictures: Vec<crate::report::model::Picture>,
}

fn rows(lab: &LabData, twins: &[Twin]) -> anyhow::Result<Rows> {
    use crate::analysis::audit::isrm_is50_mpa;
    use crate::report::model as m;
    let mut out = Rows {
        ucs: Vec::new(),
        point_load: Vec::new(),
        curves: Vec::new(),
        pictures: Vec::new(),
    };
    let mut pictured = std::collections::BTreeSet::new();
    for t in twins {
        let o = &t.outcome;
        match (&o.ucs, &o.point_load) {
            (Some(u), _) => {
                let row = lab
                    .ucs_row(&t.job.sample_id)
                    .with_context(|| format!("no lab UCS row {}", t.job.sample_id))?;
                let paper = lab
                    .paper_pfc
                    .iter()
                    .find(|r| r.sample_id == t.job.sample_id)
                    .map(|r| r.pfc_ucs_mpa.value);
                out.ucs.push(m::UcsRow {
                    sample_id: t.job.sample_id.clone(),
                    orientation: t.job.orientation,
                    lab_mpa: row.ucs_mpa.value,
                    sim_mpa: u.ucs / 1e6,
                    paper_pfc_mpa: paper,
                    lab_e_mpa: row.e_mpa.map(|e| e.value),
                    sim_e_mpa: u.modulus() / 1e6,
                });
                out.curves.push(m::Curve {
                    sample_id: t.job.sample_id.clone(),
                    orientation: t.job.orientation,
                    strain: u.curve.iter().map(|c| c[0]).collect(),
                    stress_mpa: u.curve.iter().map(|c| c[1] / 1e6).collect(),
                    lab_e_mpa: row.e_mpa.map(|e| e.value),
                });
            }
            (_, Some(p)) => {
                let row = lab
                    .point_load
                    .iter()
                    .find(|r| r.sample_id == t.job.sample_id)
                    .with_context(|| format!("no lab point-load row {}", t.job.sample_id))?;
                out.point_load.push(m::PlRow {
                    sample_id: t.job.sample_id.clone(),
                    orientation: t.job.orientation,
                    lab_force_kn: row.force_kn.value,
                    sim_force_kn: p.peak_force / 1e3,
                    lab_is50_mpa: isrm_is50_mpa(
                        row.force_kn.value,
                        row.length_mm.value,
                        row.width_mm.value,
                    ),
                    sim_is50_mpa: p.is50 / 1e6,
                });
            }
            _ => {}
        }
        let test = if o.ucs.is_some() {
            m::TestKind::Ucs
        } else {
            m::TestKind::PointLoad
        };
        if pictured.insert((test, t.job.orientation)) {
            out.pictures.push(m::Picture {
                test,
                orientation: t.job.orientation,
                svg: t.picture_svg.clone(),
                caption: format!(
                    "{} {} (loading {} to the lamination), seed {}: discs, lamination traces, \
                     broken bonds by kind.",
                    test.title(),
                    t.job.sample_id,
                    t.job.orientation.as_str(),
                    t.job.seed
                ),
            });
        }
    }
    Ok(out)
}

/// Geometric mean of `xs` (1 when empty).
fn geo_mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return 1.0;
    }
    (xs.iter().map(|x| x.ln()).sum::<f64>() / xs.len() as f64).exp()
}

/// Leave-one-out value of `i` in its group: `f` of the other members' values.
fn loo_of<T>(
    items: &[T],
    group: impl Fn(&T) -> (bool, Orientation),
    value: impl Fn(&T) -> f64,
    f: impl Fn(&[f64]) -> f64,
) -> Vec<f64> {
    (0..items.len())
        .map(|i| {
            let g = group(&items[i]);
            let others: Vec<f64> = (0..items.len())
                .filter(|&j| j != i && group(&items[j]) == g)
                .map(|j| value(&items[j]))
                .collect();
            f(&others)
        })
        .collect()
}

/// Leave-one-out of the rock-level calibration. The calibration fits each group mean; without
/// specimen i the group's target is the mean of the others, and since peaks scale with the
/// strengths (similarity) the recalibrated model predicts sim_i * mean_others / mean_all.
fn rock_loo(r: &Rows) -> anyhow::Result<crate::report::model::Loo> {
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let ucs_lab: Vec<(Orientation, f64)> =
        r.ucs.iter().map(|x| (x.orientation, x.lab_mpa)).collect();
    let pl_lab: Vec<(Orientation, f64)> = r
        .point_load
        .iter()
        .map(|x| (x.orientation, x.lab_force_kn))
        .collect();
    let ucs_all = |o: Orientation| orientation_mean(&ucs_lab, o);
    let pl_all = |o: Orientation| orientation_mean(&pl_lab, o);
    let u_others = loo_of(&r.ucs, |x| (true, x.orientation), |x| x.lab_mpa, mean);
    let p_others = loo_of(
        &r.point_load,
        |x| (false, x.orientation),
        |x| x.lab_force_kn,
        mean,
    );
    let ucs_sim_mpa: Vec<f64> = r
        .ucs
        .iter()
        .zip(&u_others)
        .map(|(x, o)| x.sim_mpa * o / ucs_all(x.orientation))
        .collect();
    let pl_sim_kn: Vec<f64> = r
        .point_load
        .iter()
        .zip(&p_others)
        .map(|(x, o)| x.sim_force_kn * o / pl_all(x.orientation))
        .collect();
    loo_stats(
        r,
        ucs_sim_mpa,
        pl_sim_kn,
        "Each specimen predicted by the rock-level model \
        recalibrated without it: its group target becomes the mean of the other specimens of its \
        test and orientation, and the prediction scales with that target (peaks scale with the \
        strengths)."
            .to_string(),
    )
}

/// Leave-one-out of the specimen-level fit: each specimen's twin rerun with the geometric
/// mean of the scales fitted to the other specimens of its test and orientation.
fn fit_loo(r: &Rows, loo: &[Twin], lab: &LabData) -> anyhow::Result<crate::report::model::Loo> {
    let find = |id: &str, ucs: bool| {
        loo.iter()
            .find(|t| t.job.sample_id == id && (t.job.test == TestKind::Ucs) == ucs)
            .and_then(|t| lab_and_sim(lab, t))
            .map(|(_, s)| s)
            .unwrap_or(f64::NAN)
    };
    let ucs_sim_mpa = r.ucs.iter().map(|x| find(&x.sample_id, true)).collect();
    let pl_sim_kn = r
        .point_load
        .iter()
        .map(|x| find(&x.sample_id, false))
        .collect();
    loo_stats(
        r,
        ucs_sim_mpa,
        pl_sim_kn,
        "Each specimen's twin rerun with the geometric mean of \
        the scales (strength scales for UCS, stress scales for point load) fitted to the other specimens of its test and orientation: a \
        prediction of the specimen from the others' calibration."
            .to_string(),
    )
}

fn loo_stats(
    r: &Rows,
    ucs_sim_mpa: Vec<f64>,
    pl_sim_kn: Vec<f64>,
    method: String,
) -> anyhow::Result<crate::report::model::Loo> {
    use crate::report::model as m;
    let ucs: Vec<m::UcsRow> = r
        .ucs
        .iter()
        .zip(&ucs_sim_mpa)
        .map(|(x, s)| m::UcsRow {
            sim_mpa: *s,
            ..x.clone()
        })
        .collect();
    let pl: Vec<m::PlRow> = r
        .point_load
        .iter()
        .zip(&pl_sim_kn)
        .map(|(x, s)| m::PlRow {
            sim_force_kn: *s,
            ..x.clone()
        })
        .collect();
    Ok(m::Loo {
        method,
        stats: m::StudyStats::compute(&ucs, &pl)?,
        ucs_sim_mpa,
        pl_sim_kn,
    })
}

/// The protocols of a run, primary first: the rock-level prediction when calibrated, else
/// the paper's parameters as published.
pub fn protocol_runs<'a>(study: &'a Study, run: &'a StudyRun) -> Vec<ProtocolRun<'a>> {
    use crate::report::model::ProtocolKind;
    let published = ProtocolRun {
        key: "published",
        title: "Paper's Tables 5-6 as published".into(),
        kind: ProtocolKind::Prediction,
        description: "The micro-parameters of the paper's Tables 5 and 6, run as printed: one \
            parameter set for every specimen."
            .into(),
        study,
        twins: &run.twins,
    };
    let Some(c) = &run.calibrated else {
        return vec![published];
    };
    let rock = ProtocolRun {
        key: "rock",
        title: "Rock-level calibration (prediction)".into(),
        kind: ProtocolKind::Prediction,
        description: "One micro-parameter set for the rock, calibrated to the lab's group means \
            (E and UCS per orientation, point-load force per orientation) on calibration \
            specimens of their own seeds, then run on every specimen's twin."
            .into(),
        study: &c.study,
        twins: &c.rock,
    };
    let fit = ProtocolRun {
        key: "specimen",
        title: "Specimen-level fit (the paper's protocol)".into(),
        kind: ProtocolKind::Fit,
        description: "Each specimen adjusted by lab / simulated of its rock-level twin and \
            rerun, then rescaled by a secant step in log space (the exponent of peak against \
            scale measured from its two runs) and rerun; where both trials miss the lab value \
            by more than the calibration's tolerance, a third, by a secant step from the two; \
            the nearest trial is kept. \
            A UCS specimen's strengths are scaled (its modulus stays); a point-load specimen's \
            stresses are (strengths, moduli and stiffnesses, with the loader speed by the \
            square root: by dimensional analysis its peak scales by the factor, up to the \
            unscaled genesis stress and to twins that take another failure path at the \
            smallest perturbation), since a strength scale alone cannot bring \
            every point-load twin to its lab force (the broken block carries load by contact \
            stiffness and friction). Fitted to the very values it is compared with, so its R2 \
            is not a prediction; the leave-one-out R2 is."
            .into(),
        study: &c.study,
        twins: &c.fit,
    };
    vec![rock, published, fit]
}

/// What the rock-level calibration could not reach, and why, from its own targets.
///
/// `secants`: the mean secant moduli (Pa, parallel and perpendicular) of the rock-level
/// protocol's UCS twins at 10% and at 50% of the peak, and how many twins
/// ([`rock_secants`]), which the anisotropy statement reads.
fn calibration_limits(
    cal: &crate::report::model::Calibration,
    secants: Option<([f64; 2], [f64; 2], usize)>,
) -> Vec<String> {
    let get = |name: &str| cal.targets.iter().find(|t| t.name == name);
    let mut out = Vec::new();
    let missed: Vec<&str> = cal
        .targets
        .iter()
        .filter(|t| !t.hit)
        .map(|t| t.name.as_str())
        .collect();
    out.push(format!(
        "Rock-level calibration: {} of {} targets within tolerance{}.",
        cal.targets.len() - missed.len(),
        cal.targets.len(),
        if missed.is_empty() {
            String::new()
        } else {
            format!(" (missed: {})", missed.join(", "))
        }
    ));
    if let Some(p) = cal.parameters.iter().find(|p| {
        p.name == "lamination.kn_gpa_per_m" && p.upper.is_some_and(|u| p.calibrated >= 0.999 * u)
    }) {
        out.push(format!(
            "The joint normal stiffness ended on its bound ({:.0} GPa/m, the matrix contacts' \
             normal stiffness times the configured ratio): the fit would make the laminae \
             stiffer than the rock, to take their compliance out of the perpendicular \
             modulus, and the moduli it reached are the best the bounded model gives.",
            p.calibrated
        ));
    }
    if let (Some(ep), Some(en)) = (get("E parallel"), get("E perpendicular")) {
        let (lab, model) = (en.target / ep.target, en.achieved / ep.achieved);
        let measured =
            secants.map_or_else(String::new, |(s10, s50, n)| secant_statement(s10, s50, n));
        out.push(format!(
            "Stiffness anisotropy: the lab's perpendicular modulus is {lab:.2} times its \
             parallel one; the calibrated model gives {model:.2} on its calibration specimens. \
             Smooth joints add compliance only in series across the laminae, so with an \
             isotropic matrix the elastic (small-strain) modulus perpendicular is at most the \
             parallel one. {}{measured}",
            if model > 1.0 {
                "The model's ratio above 1 must then come from the inelastic part of its \
                 modulus, the secant at 50% of the peak (cracking and joint slip before that \
                 point)."
            } else {
                "A ratio above 1 is out of its reach, and a least-squares fit splits the \
                 difference."
            }
        ));
    }
    if let (Some(up), Some(un)) = (get("UCS parallel"), get("UCS perpendicular")) {
        let (lab, model) = (un.target / up.target, un.achieved / up.achieved);
        out.push(format!(
            "Strength anisotropy: the lab's perpendicular UCS is {lab:.2} times its parallel \
             one; the calibrated model gives {model:.2} on its calibration specimens.{}",
            match (
                (model / lab).ln().abs() > 0.05,
                cal.parameters
                    .iter()
                    .any(|p| p.name == crate::calibrate::Knob::LaminaSpacing.name()),
            ) {
                (false, _) => "",
                (true, false) => {
                    " The strengths cannot close that gap: in this model both UCS follow the \
                     matrix cohesion alike and the joints barely enter either, so no strength \
                     moves the ratio by more than 7% per factor e (measured at the session-21 \
                     calibration's difference points). The lamina spacing, which this \
                     calibration did not move, does (docs/NOTEBOOK.md: \"Why no strength reaches the \
                     UCS anisotropy\")."
                }
                (true, true) => {
                    " This calibration moved the lamina spacing, the knob the ratio follows \
                     (docs/NOTEBOOK.md: \"Why no strength reaches the UCS anisotropy\"), and still \
                     missed it."
                }
            }
        ));
    }
    for o in ["parallel", "perpendicular"] {
        if let (Some(u), Some(p)) = (get(&format!("UCS {o}")), get(&format!("PL force {o}"))) {
            out.push(format!(
                "UCS / point-load force, {o}: {:.1} MPa/kN in the lab, {:.1} MPa/kN in the \
                 calibrated model. The lab's point-load strengths are very low next to its UCS \
                 (the lab UCS is about {:.0} times the Is50 of a 50 mm block failing at the lab force, \
                 where rocks usually show 15-25). The model is not bound to one ratio: its \
                 UCS follows the matrix cohesion and its point-load force the matrix tensile \
                 strength, nearly independently (measured on the session-5 set, docs/NOTEBOOK.md: \
                 \"The UCS and the point-load force have separate knobs\", and at the \
                 session-21 calibration's difference points). This set's ratio \
                 is {:.2} times the lab's.",
                u.target / p.target,
                u.achieved / p.achieved,
                u.target / (p.target * 1e3 / (4.0 * 50e-3 * 50e-3 / std::f64::consts::PI) / 1e6),
                (u.achieved / p.achieved) / (u.target / p.target)
            ));
        }
    }
    out
}

/// How well the calibration's strength targets can be measured at all: the standard errors
/// of the lab's group means and of a calibration evaluation's means of `counts` (UCS
/// specimens, point-load blocks) twins per orientation, at the rock-level twins' scatter
/// (`budgets`, from the rock-level rows), against the tolerance; and how many twins a mean
/// to the tolerance (1 SE) takes. `None` without both budgets.
fn measurement_statement(
    tolerance: f64,
    counts: [usize; 2],
    budgets: &[Option<crate::analysis::R2Budget>; 2],
) -> Option<String> {
    let [Some(u), Some(p)] = budgets else {
        return None;
    };
    // An orientation with one specimen has no SD: nothing to say of its standard error.
    if u.groups.iter().chain(&p.groups).any(|g| {
        !(g.lab_sd.is_finite() && g.sim_sd.is_finite() && g.lab_mean > 0.0 && g.sim_mean > 0.0)
    }) {
        return None;
    }
    let pct = |x: f64| format!("{:.0}%", 100.0 * x);
    let pair = |b: &crate::analysis::R2Budget,
                f: &dyn Fn(&crate::analysis::GroupComparison) -> String| {
        let v: Vec<String> = b.groups.iter().map(f).collect();
        v.join(" / ")
    };
    let lab_se =
        |g: &crate::analysis::GroupComparison| pct(g.lab_sd / g.lab_mean / (g.n as f64).sqrt());
    let cv = |g: &crate::analysis::GroupComparison| g.sim_sd / g.sim_mean;
    let twins =
        |n: usize| move |g: &crate::analysis::GroupComparison| pct(cv(g) / (n as f64).sqrt());
    let needed =
        |g: &crate::analysis::GroupComparison| format!("{:.0}", (cv(g) / tolerance).powi(2).ceil());
    Some(format!(
        "What a target within {} means: each target is a mean, and a mean has a standard \
         error. The lab's own means carry {} (UCS) and {} (point load), parallel / \
         perpendicular. An evaluation of the calibration averages {} UCS specimens and {} \
         blocks per orientation (this configuration's `calibration.seeds` and \
         `point_load_seeds`); at the scatter of the rock-level twins here (CV UCS {}, point \
         load {}) its means carry {} (UCS) and {} (point load). A hit or a miss by {} on the \
         calibration specimens is therefore mostly the luck of their packings, and a parameter \
         set that fits them more closely need not predict the rock better. A mean to {} (1 SE) \
         takes about {} UCS specimens and {} blocks per orientation.",
        pct(tolerance),
        pair(u, &lab_se),
        pair(p, &lab_se),
        counts[0],
        counts[1],
        pair(u, &|g| pct(cv(g))),
        pair(p, &|g| pct(cv(g))),
        pair(u, &twins(counts[0])),
        pair(p, &twins(counts[1])),
        pct(tolerance),
        pct(tolerance),
        pair(u, &needed),
        pair(p, &needed),
    ))
}

/// What the twins' mean secant moduli (Pa; parallel, perpendicular) at 10% and at 50% of the
/// peak say of the order of the moduli, from `n` UCS twins; empty unless all four are finite.
fn secant_statement(s10: [f64; 2], s50: [f64; 2], n: usize) -> String {
    if !s10.iter().chain(&s50).all(|e| e.is_finite()) {
        return String::new();
    }
    let (r10, r50) = (s10[1] / s10[0], s50[1] / s50[0]);
    let order = match (r10 <= 1.0, r50 <= 1.0) {
        (true, true) => {
            "Both have the elastic order: the joints' compliance makes the perpendicular softer."
        }
        (true, false) => {
            "At small stress the model has the elastic order; its ratio above 1 at half the \
             peak is inelastic: the parallel specimens soften before then (cracking, and joints \
             opening across the laminae)."
        }
        (false, _) => {
            "The ratio is above 1 already at 10% of the peak, where an elastic laminate puts it \
             at most 1: the parallel specimens are inelastic there too."
        }
    };
    format!(
        " Measured on the {n} rock-level UCS twins (mean secant against the gauge, parallel / \
         perpendicular): {:.2} / {:.2} GPa at 10% of the peak (ratio {r10:.2}), {:.2} / {:.2} \
         GPa at 50% (ratio {r50:.2}). {order}",
        s10[0] * 1e-9,
        s10[1] * 1e-9,
        s50[0] * 1e-9,
        s50[1] * 1e-9,
    )
}

/// The mean secant moduli (Pa; parallel, perpendicular) of the UCS twins at 10% and at 50%
/// of the peak, and how many UCS twins there are; `None` without a UCS twin.
fn rock_secants(rock: &[Twin]) -> Option<([f64; 2], [f64; 2], usize)> {
    let n = rock.iter().filter(|t| t.outcome.ucs.is_some()).count();
    let at = |fraction: f64| {
        Orientation::ALL.map(|o| {
            let v: Vec<f64> = rock
                .iter()
                .filter(|t| t.job.orientation == o)
                .filter_map(|t| t.outcome.ucs.as_ref())
                .map(|u| u.secant_at(fraction))
                .filter(|e| e.is_finite())
                .collect();
            crate::analysis::stats::mean(&v).unwrap_or(f64::NAN)
        })
    };
    (n > 0).then(|| (at(0.1), at(0.5), n))
}

/// Where the lamination planes lie, in words: per specimen, or the same in every specimen.
fn plane_placement(l: &crate::specimen::Lamination) -> String {
    if l.random_offset {
        "Each specimen's planes lie at a position drawn from its own seed, uniform over one \
         spacing, as a lab specimen's laminae lie anywhere relative to its loading points."
            .to_string()
    } else {
        format!(
            "The planes lie at the same position in every specimen ({:.2} mm along their \
             normal from its corner): in the point load the nearest plane is then as far \
             from the loading axis in every block, which biases the parallel force (docs/NOTEBOOK.md, \
             lamination position).",
            l.offset * 1e3
        )
    }
}

/// How many mean disc diameters a lamina is thick; below about 4 a lamina is a column of one or
/// two discs and the parallel strength depends on the resolution (see the notebook's resolution
/// study, where the parallel UCS roughly doubles with each doubling of the disc count).
pub fn lamina_thickness_in_discs(study: &Study) -> Option<f64> {
    let lam = study.lamination.as_ref()?;
    let mean_diameter = study.rmin * (1.0 + study.radius_ratio);
    Some(lam.spacing / mean_diameter)
}

/// Redraws of the primary protocol's R2 ([`crate::analysis::redraw`]) from each test's
/// largest pool per orientation: the specimens of a speed sweep run at this configuration and
/// at the pipeline's own speed.
const REDRAWS: usize = 20_000;

/// The pools of `test` ("ucs" or "pl") in `sweeps` at `speed` (m/s) on the configuration of
/// `study` (its model family or model, where a sweep records one:
/// [`crate::studies::SweepLine::ran_on`]): per
/// orientation, the peaks (MPa or kN) of the speed sweep with the most specimens there, and
/// its file.
fn redraw_pools(
    sweeps: &[crate::studies::Sweep],
    test: &str,
    speed: f64,
    study: &Study,
) -> [Option<(Vec<f64>, String)>; 2] {
    let pool = |orientation: &str| {
        sweeps
            .iter()
            .filter_map(|s| {
                let first = s.lines.first()?;
                let fits = first.test == test
                    && first.param == "speed"
                    && first.laminated
                    && first.orientation == orientation
                    && s.lines.iter().all(|l| l.ran_on(study));
                let v = s
                    .values
                    .iter()
                    .find(|v| (v.value / speed - 1.0).abs() < 1e-9)?;
                fits.then(|| (v.peaks.clone(), s.file.clone()))
            })
            .max_by_key(|(peaks, _)| peaks.len())
    };
    [pool("parallel"), pool("perpendicular")]
}

/// What the primary protocol's R2 would be over redraws of its twins, where the studies hold
/// pools of the same model at the same settings: the realized R2 is one draw. `rows`: the
/// (orientation, lab value) of the UCS specimens (MPa) and of the point-load ones (kN), each
/// with the R2 its twins realized.
fn redraw_statements(
    study: &Study,
    rows: [(Vec<(Orientation, f64)>, f64); 2],
    sweeps: &[crate::studies::Sweep],
) -> Vec<String> {
    let tests = [
        ("ucs", "UCS", study.ucs.platen_speed),
        ("pl", "point-load", study.point_load.speed),
    ];
    let mut out = Vec::new();
    for (k, ((test, name, speed), (lab, realized))) in tests.into_iter().zip(rows).enumerate() {
        if lab.is_empty() {
            continue;
        }
        let [Some((par, par_file)), Some((perp, perp_file))] =
            redraw_pools(sweeps, test, speed, study)
        else {
            continue;
        };
        let seed = mix(study.seed ^ 0x7ed7_a300_0000 ^ k as u64);
        let Some((r, _)) = crate::analysis::redraw_r2(&lab, &[par, perp], realized, REDRAWS, seed)
        else {
            continue;
        };
        let verdict = if r.realized_rank >= 0.9 {
            format!(
                "above {:.0}% of the redraws: these twins are a lucky draw, and the model's \
                 typical R2 is the median",
                100.0 * r.realized_rank
            )
        } else if r.realized_rank <= 0.1 {
            format!(
                "below {:.0}% of the redraws: these twins are an unlucky draw, and the \
                 model's typical R2 is the median",
                100.0 * (1.0 - r.realized_rank)
            )
        } else {
            format!(
                "at the {} percentile of the redraws: a typical draw",
                crate::report::format::ordinal((100.0 * r.realized_rank).round() as usize)
            )
        };
        out.push(format!(
            "{name} R2 over redraws of the twins: each twin replaced by one of the {} + {} \
             specimens ({par_file}, {perp_file}) run at this configuration and the pipeline's \
             {speed} m/s, {} seeded redraws: mean {:.3} (exact), median {:.3}, 5-95% {:.3} to \
             {:.3}, 1% quantile {:.3}. The realized R2 of {realized:.3} lies {verdict}. A twin \
             is one packing of the model; another set of seeds, or any change to the engine's \
             arithmetic, draws again, and a gate on this R2 that the unchanged model should \
             pass 99 times in 100 lies at the 1% quantile.",
            r.pool[0],
            r.pool[1],
            crate::report::format::thousands(r.draws),
            r.expected,
            r.median,
            r.q05,
            r.q95,
            r.q01
        ));
    }
    out
}

fn lamina_resolution(study: &Study) -> Vec<String> {
    let (Some(lam), Some(k)) = (&study.lamination, lamina_thickness_in_discs(study)) else {
        return Vec::new();
    };
    let (spacing_mm, rmin_mm) = (lam.spacing * 1e3, study.rmin * 1e3);
    vec![if k < 4.0 {
        format!(
            "Resolution: a lamina ({spacing_mm:.1} mm) is {k:.1} mean disc diameters thick \
             (smallest radius {rmin_mm:.2} mm), so between two smooth-joint planes stand columns \
             one or two discs wide. The parallel strength is then a property of the \
             discretisation as much as of the rock: in the resolution study (docs/NOTEBOOK.md) the mean \
             parallel UCS of four specimens roughly doubles with each doubling of the disc \
             count, and every calibrated micro-parameter holds for this resolution only. \
             Resolving the laminae (4 or more discs across) needs discs about {:.1} times \
             smaller, about {:.0} times the disc count per test.",
            4.0 / k,
            (4.0 / k).powi(2)
        )
    } else {
        format!(
            "Resolution: a lamina ({spacing_mm:.1} mm, an effective weak-plane spacing; the thin \
             sections show 2-3 mm laminae) is {k:.1} mean disc diameters thick (smallest radius \
             {rmin_mm:.2} mm). Below about 4 the parallel strength is a property of the \
             discretisation (docs/NOTEBOOK.md: with 1.3 discs across it roughly doubled per doubling of \
             the disc count). Above it the dependence is smaller, not gone: loaded along the \
             planes the specimen splits into columns and every column loses a band about two \
             disc diameters wide, so the parallel UCS is a share of the matrix's that rises \
             with finer discs (the decomposition of the anisotropy above, where the studies \
             hold it; docs/NOTEBOOK.md, resolution). What the shipped configuration's disc size does to \
             both orientations is measured in the convergence studies above."
        )
    }]
    .into_iter()
    .chain((study.pl_rmin != study.rmin).then(|| {
        let pl_mm = study.pl_rmin * 1e3;
        let tip_mm = study.point_load.tip_radius * 1e3;
        // Why finer blocks (the shipped choice); coarser ones are stated, not argued for.
        let (size, why) = if study.pl_rmin < study.rmin {
            (
                "finer",
                format!(
                    ": at {rmin_mm:.2} mm a {tip_mm:.0} mm tip seats on one or two discs, and \
                     blocks crushed under a tip fail at several times the median force \
                     (docs/NOTEBOOK.md, resolution)"
                ),
            )
        } else {
            ("coarser", String::new())
        };
        format!(
            "The point-load blocks are built of {size} discs (smallest radius {pl_mm:.3} mm, \
             against {rmin_mm:.2} mm in the UCS specimens){why}. The micro-parameters are the \
             same in both tests."
        )
    }))
    .collect()
}

/// Assembles the report input from a finished run.
pub fn report_input(
    study: &Study,
    run: &StudyRun,
) -> anyhow::Result<crate::report::model::ReportInput> {
    use crate::report::model as m;
    let runs = protocol_runs(study, run);
    let primary = &runs[0];
    // Rows of every protocol, once; the primary's curves and pictures go to the top level.
    let mut all = runs
        .iter()
        .map(|p| rows(&run.lab, p.twins))
        .collect::<anyhow::Result<Vec<Rows>>>()?;
    let (curves, pictures) = (
        std::mem::take(&mut all[0].curves),
        std::mem::take(&mut all[0].pictures),
    );
    let (top_ucs, top_pl) = (all[0].ucs.clone(), all[0].point_load.clone());
    let mut protocols = Vec::new();
    for (p, r) in runs.iter().zip(all) {
        let loo = match (p.key, &run.calibrated) {
            ("rock", _) => Some(rock_loo(&r)?),
            ("specimen", Some(c)) => Some(fit_loo(&r, &c.loo, &run.lab)?),
            _ => None,
        };
        protocols.push(m::Protocol {
            key: p.key.to_string(),
            title: p.title.clone(),
            kind: p.kind,
            description: p.description.clone(),
            stats: m::StudyStats::compute(&r.ucs, &r.point_load)?,
            ucs: r.ucs,
            point_load: r.point_load,
            loo,
        });
    }
    let stats = m::StudyStats::compute(&top_ucs, &top_pl)?;
    let paper = m::PaperNumbers::from_lab(&run.lab)?;
    let anisotropy = m::Anisotropy::compute(&top_ucs, &top_pl)?;
    let mut input = m::ReportInput {
        provenance: m::Provenance {
            config_sha256: study.config_sha256.clone(),
            git_commit: GIT_COMMIT.to_string(),
            seed: study.seed,
            code_version: crate::simulate::CODE_VERSION.to_string(),
            wall_time_s: run.wall_s,
            simulations: run.simulations,
            resumed: run.resumed,
            created: created_now(),
        },
        ucs: top_ucs,
        point_load: top_pl,
        stats,
        paper,
        audit: run.audit.clone(),
        curves,
        pictures,
        anisotropy,
        micro_parameters: micro_parameters(primary.study),
        discrepancy: Vec::new(),
        calibration: run.calibrated.as_ref().map(|c| {
            let mut record = c.file.record.clone();
            crate::analysis::misses::explain(&mut record);
            record
        }),
        protocols: if run.calibrated.is_some() {
            protocols
        } else {
            Vec::new()
        },
    };
    let mut extra = run
        .calibrated
        .as_ref()
        .map(|c| {
            let mut v = calibration_limits(&c.file.record, rock_secants(&c.rock));
            v.extend(crate::calibrate::genesis_staleness(
                c.file.provenance.genesis_version,
                crate::specimen::build::GENESIS_VERSION,
            ));
            v
        })
        .unwrap_or_default();
    if run.calibrated.is_some() {
        let settings = study.raw.calibration.clone().unwrap_or_default();
        let counts = [
            settings.seeds,
            settings.point_load_seeds.unwrap_or(settings.seeds),
        ];
        let budgets = crate::report::model::budgets(&input.ucs, &input.point_load);
        extra.extend(measurement_statement(settings.tolerance, counts, &budgets));
    }
    extra.extend(lamina_resolution(study));
    let sweeps = crate::studies::load(&study.studies_dir)?;
    // The realized R2 are the primary protocol's (`input.stats`, from the same rows).
    extra.extend(redraw_statements(
        primary.study,
        [
            (
                input
                    .ucs
                    .iter()
                    .map(|r| (r.orientation, r.lab_mpa))
                    .collect(),
                input.stats.ucs.r2,
            ),
            (
                input
                    .point_load
                    .iter()
                    .map(|r| (r.orientation, r.lab_force_kn))
                    .collect(),
                input.stats.point_load.r2,
            ),
        ],
        &sweeps,
    ));
    let studies = crate::studies::statements(primary.study, &sweeps);
    input.discrepancy = discrepancy(
        primary.study,
        &input,
        primary.twins,
        if run.calibrated.is_some() {
            "the rock-level calibration"
        } else {
            "the paper's Tables 5-6, run as published"
        },
        &studies,
    );
    input.discrepancy.extend(extra);
    Ok(input)
}

/// UTC time as ISO 8601, from the system clock.
fn created_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let mo = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + (mo <= 2) as i64;
    format!(
        "{y:04}-{mo:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem % 3600) / 60,
        rem % 60
    )
}

#[cfg(test)]
mod fit_tests {
    use super::secant_scale;

    #[test]
    fn secant_step_lands_on_a_power_law_response() {
        // peak = 3 k^0.5: runs at k = 1 and 2, lab peak 6 -> k = 4 exactly (factor 2, within
        // the clamp), where a similarity step would give 2*sqrt(2).
        let peak = |k: f64| 3.0 * k.sqrt();
        let k = secant_scale(Some((1.0, peak(1.0))), (2.0, peak(2.0)), 6.0);
        assert!((k - 4.0).abs() < 1e-12, "{k}");
        // A super-linear response (exponent 2) steps less than similarity would.
        let peak2 = |k: f64| 3.0 * k * k;
        let k2 = secant_scale(Some((1.0, peak2(1.0))), (1.5, peak2(1.5)), 12.0);
        assert!((k2 - 2.0).abs() < 1e-12, "{k2}");
    }

    #[test]
    fn secant_step_falls_back_to_similarity_on_noise_and_is_bounded() {
        // Peak fell as the strength rose (noise): similarity step k1 * lab / s1.
        let k = secant_scale(Some((1.0, 5.0)), (2.0, 4.0), 6.0);
        assert!((k - 3.0).abs() < 1e-12, "{k}");
        // Runs too close to measure the exponent: similarity too.
        let k = secant_scale(Some((1.0, 5.0)), (1.01, 5.2), 6.0);
        assert!((k - 1.01 * 6.0 / 5.2).abs() < 1e-12, "{k}");
        // No earlier run: similarity.
        assert!((secant_scale(None, (2.0, 4.0), 6.0) - 3.0).abs() < 1e-12);
        // A flat response (exponent 0.3) would ask for a factor of 10^(1/0.3); capped at 4.
        let flat = |k: f64| k.powf(0.3);
        let k = secant_scale(Some((1.0, flat(1.0))), (2.0, flat(2.0)), 10.0 * flat(2.0));
        assert!((k - 8.0).abs() < 1e-9, "{k}");
    }
}

#[cfg(test)]
mod limits_tests {
    use super::calibration_limits;

    /// The report says where the planes lie: per specimen, or at the one position it names.
    #[test]
    fn the_limits_say_where_the_lamination_planes_lie() {
        let mut l = crate::specimen::Lamination {
            spacing: 7.5e-3,
            angle_to_load: 0.0,
            offset: 2.5e-3,
            random_offset: true,
            joint: crate::specimen::lamination::paper_smooth_joint(),
        };
        let random = super::plane_placement(&l);
        assert!(random.contains("drawn from its own seed"), "{random}");
        l.random_offset = false;
        let fixed = super::plane_placement(&l);
        assert!(
            fixed.contains("same position in every specimen (2.50 mm")
                && fixed.contains("biases the parallel force"),
            "{fixed}"
        );
    }
    use crate::report::model::{CalibratedParameter, Calibration, CalibrationTarget};

    /// A target within 5% (the unit is not read by the limits).
    fn target(name: &str, target: f64, achieved: f64) -> CalibrationTarget {
        CalibrationTarget {
            name: name.into(),
            unit: "GPa".into(),
            target,
            achieved,
            tolerance: 0.05 * target,
            hit: (achieved - target).abs() <= 0.05 * target,
            reported_only: false,
            slopes: None,
            noise: None,
            why: None,
        }
    }

    fn calibration(e_model: [f64; 2], kn: f64, kn_upper: Option<f64>) -> Calibration {
        Calibration {
            method: String::new(),
            parameters: vec![CalibratedParameter {
                name: "lamination.kn_gpa_per_m".into(),
                unit: "GPa/m".into(),
                initial: 20.0,
                calibrated: kn,
                search_se: None,
                lower: None,
                upper: kn_upper,
            }],
            targets: vec![
                target("E parallel", 5.02, e_model[0]),
                target("E perpendicular", 7.13, e_model[1]),
            ],
            iterations: Vec::new(),
            surface_radius: None,
        }
    }

    #[test]
    fn the_limits_say_when_the_joint_stiffness_bound_binds_and_what_the_secants_measure() {
        let text = |c: &Calibration, s| calibration_limits(c, s).join("\n");
        // The joints on their bound (to 0.1%), and well inside it, and with no bound.
        let on = text(&calibration([4.5, 6.5], 4237.0, Some(4237.4)), None);
        assert!(on.contains("ended on its bound (4237 GPa/m"), "{on}");
        let inside = text(&calibration([4.5, 6.5], 3647.0, Some(4237.4)), None);
        assert!(!inside.contains("bound"), "{inside}");
        assert!(!text(&calibration([4.5, 6.5], 4237.0, None), None).contains("bound"));
        // The model's ratio 6.5 / 4.5 > 1 with the elastic order at 10% of the peak: an
        // inelastic ratio, stated with the twins' numbers in GPa.
        let inelastic = text(
            &calibration([4.5, 6.5], 3647.0, None),
            Some(([9.65e9, 7.97e9], [4.15e9, 6.76e9], 24)),
        );
        assert!(
            inelastic.contains("the calibrated model gives 1.44"),
            "{inelastic}"
        );
        assert!(
            inelastic.contains("24 rock-level UCS twins")
                && inelastic.contains("9.65 / 7.97 GPa at 10% of the peak (ratio 0.83)")
                && inelastic.contains("4.15 / 6.76 GPa at 50% (ratio 1.63)")
                && inelastic.contains("its ratio above 1 at half the peak is inelastic"),
            "{inelastic}"
        );
        // Above 1 already at 10%: inelastic there too; both below 1: the elastic order.
        let early = text(
            &calibration([4.5, 6.5], 3647.0, None),
            Some(([5.55e9, 8.49e9], [4.15e9, 6.76e9], 24)),
        );
        assert!(
            early.contains("above 1 already at 10% of the peak"),
            "{early}"
        );
        let elastic = text(
            &calibration([7.7, 4.5], 3647.0, None),
            Some(([9.65e9, 7.97e9], [7.81e9, 7.16e9], 24)),
        );
        assert!(
            elastic.contains("out of its reach") && elastic.contains("Both have the elastic order"),
            "{elastic}"
        );
        // The UCS anisotropy: the session-21 calibration's own numbers (lab 22.57 / 11.83 =
        // 1.91, model 21.65 / 15.07 = 1.44) are more than 5% apart and get the cause; a model
        // within 5% of the lab's ratio gets the numbers alone.
        let mut c = calibration([4.5, 6.5], 3647.0, None);
        c.targets.push(target("UCS parallel", 11.83, 15.07));
        c.targets.push(target("UCS perpendicular", 22.57, 21.65));
        let gap = text(&c, None);
        assert!(
            gap.contains("perpendicular UCS is 1.91 times")
                && gap.contains("the calibrated model gives 1.44 on its calibration specimens")
                && gap.contains("The lamina spacing"),
            "{gap}"
        );
        c.targets[3] = target("UCS perpendicular", 22.57, 22.57 * 15.07 / 11.83 * 0.97);
        let near = text(&c, None);
        assert!(
            near.contains("Strength anisotropy") && !near.contains("cannot close"),
            "{near}"
        );
        // A calibration that moved the spacing and still missed is not told to move it.
        c.targets[3] = target("UCS perpendicular", 22.57, 21.65);
        c.parameters.push(CalibratedParameter {
            name: "lamination.spacing_mm".into(),
            unit: "mm".into(),
            initial: 7.5,
            calibrated: 6.0,
            search_se: None,
            lower: None,
            upper: None,
        });
        let moved = text(&c, None);
        assert!(
            moved.contains("moved the lamina spacing") && !moved.contains("did not move"),
            "{moved}"
        );
        // No twin secants (no UCS twin, or a curve without a gauge): nothing measured is said.
        let none = text(&calibration([7.7, 4.5], 3647.0, None), None);
        assert!(!none.contains("Measured"), "{none}");
        let nan = text(
            &calibration([7.7, 4.5], 3647.0, None),
            Some(([f64::NAN, 7.97e9], [7.81e9, 7.16e9], 24)),
        );
        assert!(!nan.contains("Measured"), "{nan}");
    }
}

#[cfg(test)]
mod budget_statement_tests {
    use super::budget_statement;
    use crate::analysis::R2Budget;
    use crate::data::Orientation::{self, Parallel as Par, Perpendicular as Perp};

    /// Session 15's shipped point-load rows (reports/summary.json at 50d1576, blocks of 0.7 mm
    /// discs; the blocks are finer since): lab and twin forces in kN. Checked by hand from them: SS_tot 0.6000625, lab scatter 0.105.
    const SHIPPED_PL: [(Orientation, f64, f64); 10] = [
        (Par, 0.40, 0.094_522_423_069_765_01),
        (Par, 0.35, 0.215_345_114_214_698_18),
        (Par, 0.30, 0.115_172_573_621_459_16),
        (Par, 0.45, 0.259_192_166_598_050_9),
        (Par, 0.30, 0.206_607_083_958_745_83),
        (Perp, 0.80, 0.417_349_651_090_788_5),
        (Perp, 0.75, 0.409_150_873_136_684_3),
        (Perp, 0.875, 1.302_283_553_989_421_3),
        (Perp, 1.00, 1.887_836_420_138_006_5),
        (Perp, 0.60, 1.020_905_268_171_373_3),
    ];

    #[test]
    fn the_statement_gives_the_shares_the_bounds_and_the_findings() {
        let rows = SHIPPED_PL;
        let b = R2Budget::compute(&rows).unwrap();
        assert!((b.ss_total - 0.600_062_5).abs() < 1e-9);
        assert!((b.ss_lab_scatter - 0.105).abs() < 1e-9);
        assert!((b.r2_ceiling - (1.0 - 0.105 / 0.600_062_5)).abs() < 1e-12);
        let text = budget_statement(&b, "Point-load force", "kN", 3);
        assert!(
            text.contains(&format!("can exceed R2 = {:.3}", b.r2_ceiling)),
            "{text}"
        );
        assert!(text.contains(&format!(
            "the twins' packing scatter {:.3}",
            b.ss_sim_scatter / b.ss_total
        )));
        // The parallel twins are at 47% of the lab's level, but with 5 specimens a side the
        // Welch p (0.014) misses Holm's 0.0125: no finding, and the statement says how close.
        assert!(b
            .groups
            .iter()
            .all(|g| !g.mean_differs && !g.scatter_differs));
        assert!(text.contains("the tests find no difference"), "{text}");
        assert!(
            text.contains("Closest to a finding: Point-load force parallel, mean ratio 0.47"),
            "{text}"
        );
        assert!(text.contains("against the 0.0125"), "{text}");
        assert!(
            text.contains(
                "the twins' scatter (2.647 against the lab's 0.175) adds more than the bias"
            ),
            "{text}"
        );
        assert!(
            text.contains(
                "in these numbers only, as the tests cannot tell it from chance with n = 5 and 5."
            ),
            "{text}"
        );
        // Session 15's shipped figures (its notes): R2 -1.669, ceiling 0.825, orientation
        // means 0.208.
        assert!((b.r2 - -1.6686).abs() < 1e-4 && (b.r2_group_means - 0.2078).abs() < 1e-4);

        // The same lab values with a bias hidden in the parallel twins: each exactly half its
        // specimen (the lab's scatter, half its level). Found, and named; nothing else.
        let half: Vec<_> = rows
            .iter()
            .map(|r| (r.0, r.1, if r.0 == Par { 0.5 * r.1 } else { r.1 }))
            .collect();
        let b = R2Budget::compute(&half).unwrap();
        let text = budget_statement(&b, "Point-load force", "kN", 3);
        assert!(b.groups[0].mean_differs && !b.groups[0].scatter_differs);
        assert!(!b.groups[1].mean_differs && !b.groups[1].scatter_differs);
        assert!(
            text.contains("Point-load force parallel: the simulation is biased, 50% of the lab's"),
            "{text}"
        );
        assert!(!text.contains("Closest to a finding"), "{text}");
        assert!(
            text.contains("the bias adds more than any excess scatter"),
            "{text}"
        );
        assert!(
            text.contains("as the tests show for parallel loading."),
            "{text}"
        );

        // Twins that are the lab values themselves: nothing to find, and no bias.
        let same: Vec<_> = rows.iter().map(|r| (r.0, r.1, r.1)).collect();
        let b = R2Budget::compute(&same).unwrap();
        let text = budget_statement(&b, "Point-load force", "kN", 3);
        assert!(text.contains("the tests find no difference"), "{text}");
        assert!(text.contains("; n = 5 and 5)"), "{text}");
        assert!(!text.contains("Closest to a finding"), "{text}");
        assert!(
            text.contains("Neither the bias nor any excess scatter"),
            "{text}"
        );

        // Twins at 1.5 times the lab, each: the bias outweighs (no excess scatter beyond the
        // lab's times 1.5^2).
        let high: Vec<_> = rows.iter().map(|r| (r.0, r.1, 1.5 * r.1)).collect();
        let b = R2Budget::compute(&high).unwrap();
        let text = budget_statement(&b, "Point-load force", "kN", 3);
        assert!(
            text.contains("the bias adds more than any excess scatter"),
            "{text}"
        );
        assert!(
            text.contains("as the tests show for parallel and perpendicular loading."),
            "{text}"
        );
    }

    /// Session 15's shipped rock-level rows give the figures its README stated: lab SEs 14% / 10% (UCS)
    /// and 8% / 8%; twins' CVs 28% / 26% and 39% / 62%; with 2 of each, SEs 20% / 18% and 28%
    /// / 44%; a 5% mean takes 31 / 27 specimens and 63 / 155 blocks.
    #[test]
    fn the_measurement_statement_gives_the_standard_errors_of_the_targets() {
        let pl = SHIPPED_PL;
        let ucs = [
            (Perp, 26.30, 28.229_473_016_476_327),
            (Perp, 22.83, 17.155_940_847_357_77),
            (Perp, 18.57, 27.603_034_900_327_41),
            (Par, 15.41, 16.796_198_710_264_584),
            (Par, 13.15, 13.045_621_233_981_876),
            (Par, 10.84, 13.507_440_308_702_805),
            (Par, 7.90, 8.131_454_031_495_895),
        ];
        let budgets = [R2Budget::compute(&ucs).ok(), R2Budget::compute(&pl).ok()];
        let text = super::measurement_statement(0.05, [2, 2], &budgets).expect("both budgets");
        for part in [
            "What a target within 5% means",
            "The lab's own means carry 14% / 10% (UCS) and 8% / 8% (point load)",
            "averages 2 UCS specimens and 2 blocks",
            "(CV UCS 28% / 26%, point load 39% / 62%)",
            "its means carry 20% / 18% (UCS) and 28% / 44% (point load)",
            "takes about 31 / 27 UCS specimens and 63 / 155 blocks",
        ] {
            assert!(text.contains(part), "{part}: {text}");
        }
        assert!(super::measurement_statement(0.05, [2, 2], &[budgets[0].clone(), None]).is_none());
        // One parallel UCS specimen: no SD there, so no statement (rather than "NaN%").
        let one = R2Budget::compute(&ucs[..4]).ok();
        assert!(one.as_ref().is_some_and(|b| b.groups[0].lab_sd.is_nan()));
        assert!(super::measurement_statement(0.05, [2, 2], &[one, budgets[1].clone()]).is_none());
    }
}

#[cfg(test)]
mod lamina_resolution_tests {
    use crate::config::Study;
    use std::path::Path;

    /// The report's parameter table states a strength fabric where the laminae orient one, and
    /// says nothing of it otherwise (unset, or with the lamination off).
    #[test]
    fn the_parameter_table_states_a_fabric_only_where_one_acts() {
        let s = Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml")).unwrap();
        let fabric_rows = |study: &Study| {
            super::micro_parameters(study)
                .into_iter()
                .filter(|p| p.name.starts_with("strength fabric"))
                .map(|p| p.value)
                .collect::<Vec<_>>()
        };
        assert!(fabric_rows(&s).is_empty());
        let with = Study {
            fabric: [0.4, 1.0],
            ..s.clone()
        };
        assert_eq!(fabric_rows(&with), vec![0.4]);
        let off = Study {
            lamination: None,
            ..with
        };
        assert!(fabric_rows(&off).is_empty());
    }

    /// The report says why the point-load blocks have finer discs than the UCS specimens (the
    /// shipped choice), and only states coarser ones; with one disc size it says nothing.
    #[test]
    fn the_blocks_own_disc_size_is_stated_and_argued_for_only_when_finer() {
        let s = Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml")).unwrap();
        let text = |pl: f64| {
            let study = Study {
                pl_rmin: pl,
                ..s.clone()
            };
            super::lamina_resolution(&study).join(" ")
        };
        let finer = text(0.5 * s.rmin);
        assert!(finer.contains("built of finer discs"), "{finer}");
        assert!(
            finer.contains("a 5 mm tip seats on one or two discs"),
            "{finer}"
        );
        let coarser = text(2.0 * s.rmin);
        assert!(coarser.contains("built of coarser discs"), "{coarser}");
        assert!(!coarser.contains("tip seats"), "{coarser}");
        assert!(!text(s.rmin).contains("point-load blocks"));
    }
}

#[cfg(test)]
mod redraw_statement_tests {
    use super::redraw_statements;
    use crate::config::Study;
    use crate::data::Orientation::{Parallel as Par, Perpendicular as Perp};
    use crate::studies::{Sweep, SweepLine};
    use std::path::Path;

    fn line(study: &Study, orientation: &str, speed: f64, peaks: &[f64]) -> SweepLine {
        SweepLine {
            test: "pl".into(),
            param: "speed".into(),
            value: speed,
            orientation: orientation.into(),
            laminated: true,
            seeds: (1..=peaks.len() as u64).collect(),
            peaks: peaks.to_vec(),
            mean_peak: peaks.iter().sum::<f64>() / peaks.len() as f64,
            unit: "kN".into(),
            relative_change_from_previous: None,
            particles: vec![1000; peaks.len()],
            wall_s: 1.0,
            steps: Vec::new(),
            cracks: Vec::new(),
            config_sha256: study.config_sha256.clone(),
            model_sha256: String::new(),
            family_sha256: String::new(),
            git_commit: "c0ffee".into(),
        }
    }

    fn sweep(file: &str, l: SweepLine) -> Sweep {
        Sweep::new(file, vec![(1, l)]).unwrap()
    }

    /// Twins that fit the lab closely while the pool of the same model scatters widely are
    /// called a lucky draw, with the pools' sizes and files; a sweep at another speed or
    /// configuration is not a pool of this model; the larger of two pools is used.
    #[test]
    fn twins_better_than_their_model_are_called_lucky() {
        let s = Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml")).unwrap();
        let v = s.point_load.speed;
        let rows = [
            (Par, 0.40, 0.41),
            (Par, 0.30, 0.31),
            (Perp, 0.80, 0.79),
            (Perp, 0.70, 0.72),
        ];
        let wide_par = [0.1, 0.2, 0.9, 1.4, 0.35, 0.6];
        let wide_perp = [0.3, 0.5, 1.6, 2.0, 0.75, 1.1];
        let mut elsewhere = line(&s, "parallel", v, &[0.35; 3]);
        elsewhere.config_sha256 = "0123456789ab".into();
        let sweeps = vec![
            sweep("small-par.jsonl", line(&s, "parallel", v, &wide_par[..2])),
            sweep("par.jsonl", line(&s, "parallel", v, &wide_par)),
            sweep("perp.jsonl", line(&s, "perpendicular", v, &wide_perp)),
            sweep(
                "other-speed.jsonl",
                line(&s, "parallel", 2.0 * v, &[0.35; 9]),
            ),
            sweep("other-config.jsonl", elsewhere),
        ];
        let lab: Vec<_> = rows.iter().map(|(o, y, _)| (*o, *y)).collect();
        let (labs, sims): (Vec<f64>, Vec<f64>) = rows.iter().map(|(_, y, t)| (*y, *t)).unzip();
        let realized = crate::analysis::Stats::compute(&labs, &sims).unwrap().r2;
        let pl = (lab, realized);
        let text = redraw_statements(&s, [(Vec::new(), 0.0), pl.clone()], &sweeps).join(" ");
        assert!(text.starts_with("point-load R2 over redraws"), "{text}");
        assert!(
            text.contains("6 + 6 specimens (par.jsonl, perp.jsonl)"),
            "{text}"
        );
        assert!(text.contains("lucky draw"), "{text}");
        assert!(text.contains("20,000 seeded redraws"), "{text}");
        // A sweep whose config file changed since (a comment, a calibration file rewritten with
        // the same parameters) but that records this model is a pool of it; one that records
        // another model is not, though its config file is this one.
        let mut edited = line(
            &s,
            "parallel",
            v,
            &[0.2, 0.3, 0.5, 0.9, 1.2, 0.4, 0.25, 0.6],
        );
        edited.config_sha256 = "edited".into();
        edited.model_sha256 = s.model_sha256.clone();
        let mut other_model = line(&s, "parallel", v, &[0.35; 12]);
        other_model.model_sha256 = "another model".into();
        let mut with = sweeps.clone();
        with.push(sweep("edited.jsonl", edited));
        with.push(sweep("other-model.jsonl", other_model));
        let text = redraw_statements(&s, [(Vec::new(), 0.0), pl.clone()], &with).join(" ");
        assert!(
            text.contains("8 + 6 specimens (edited.jsonl, perp.jsonl)"),
            "{text}"
        );
        // Without a perpendicular pool at this speed and configuration there is nothing to say.
        let text = redraw_statements(&s, [(Vec::new(), 0.0), pl], &sweeps[..2]);
        assert!(text.is_empty(), "{text:?}");
    }
}
