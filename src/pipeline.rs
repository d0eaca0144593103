//! The study as a plan of stages: lab data -> audit -> one simulated twin per lab specimen
//! (UCS and point load, at the specimen's orientation, each with its own seed) -> statistics ->
//! report. The plan owns no physics; each stage is a function of typed inputs.
//!
//! Twins run in parallel with rayon (one serial engine per twin, so results do not depend on
//! the thread count). Each finished twin is written at once to `cache/twins/<key>/`, so an
//! interrupted run loses nothing already computed and a rerun resumes.

use crate::analysis::audit::{audit, Finding};
use crate::config::Study;
use crate::data::{LabData, Orientation};
use crate::simulate::{simulate, write_atomic, Outcome, TestKind, GIT_COMMIT};
use anyhow::Context;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;

/// A lab specimen and the simulated test that twins it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TwinJob {
    pub test: TestKind,
    pub sample_id: String,
    pub orientation: Orientation,
    pub seed: u64,
}

/// A finished twin.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Twin {
    pub job: TwinJob,
    pub outcome: Outcome,
    /// Failure picture (SVG text).
    pub picture_svg: String,
}

/// Everything the statistics and the report are computed from.
#[derive(Clone, Debug)]
pub struct StudyRun {
    pub lab: LabData,
    pub audit: Vec<Finding>,
    pub twins: Vec<Twin>,
    pub wall_s: f64,
    pub resumed: usize,
}

/// splitmix64: a well-mixed 64-bit hash step.
fn mix(mut z: u64) -> u64 {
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
        });
    }
    for p in &lab.point_load {
        jobs.push(TwinJob {
            test: TestKind::PointLoad,
            sample_id: p.sample_id.clone(),
            orientation: p.orientation,
            seed: twin_seed(study.seed, TestKind::PointLoad, &p.sample_id),
        });
    }
    jobs
}

/// Where finished twins of this study and code version are kept.
pub fn twin_dir(study: &Study) -> PathBuf {
    study
        .cache_dir
        .join("twins")
        .join(format!("{}-{}", &study.config_sha256[..12], GIT_COMMIT))
}

fn twin_file(study: &Study, job: &TwinJob) -> PathBuf {
    let test = match job.test {
        TestKind::Ucs => "ucs",
        TestKind::PointLoad => "pl",
    };
    twin_dir(study).join(format!("{test}-{}-{}.json", job.sample_id, job.seed))
}

/// Runs (or resumes) every twin of the plan.
pub fn run_twins(
    study: &Study,
    jobs: &[TwinJob],
    bars: &MultiProgress,
) -> anyhow::Result<(Vec<Twin>, usize)> {
    let dir = twin_dir(study);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let style = ProgressStyle::with_template("{prefix:>16} [{bar:30}] {percent:>3}% {msg}")
        .context("progress template")?;
    let results: Vec<anyhow::Result<(Twin, bool)>> = jobs
        .par_iter()
        .map(|job| {
            let path = twin_file(study, job);
            if let Ok(text) = std::fs::read_to_string(&path) {
                if let Ok(t) = serde_json::from_str::<Twin>(&text) {
                    return Ok((t, true));
                }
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
            let (outcome, world) = simulate(
                study,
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

/// Lab data, audit and twins.
pub fn run_study(study: &Study, bars: &MultiProgress) -> anyhow::Result<StudyRun> {
    let t0 = Instant::now();
    let lab = LabData::load(&study.lab_dir)?;
    let findings = audit(&lab);
    let jobs = plan(study, &lab);
    let (twins, resumed) = run_twins(study, &jobs, bars)?;
    Ok(StudyRun {
        lab,
        audit: findings,
        twins,
        wall_s: t0.elapsed().as_secs_f64(),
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

/// "What makes them differ": statements computed from this run's numbers.
pub fn discrepancy(
    study: &Study,
    input: &crate::report::model::ReportInput,
    run: &StudyRun,
) -> Vec<String> {
    use crate::specimen::MatrixModel;
    let mut out = Vec::new();
    let s = &input.stats.ucs;
    out.push(format!(
        "UCS: our R2 about the 1:1 line is {:.3} against the paper's printed {:.2} (recomputed \
         from its Table 8: {:.4}). Simulated mean {:.3} MPa vs lab {:.3} MPa (bias {:+.3} MPa, \
         RMSE {:.3} MPa). The paper's R2 compares each specimen with a model tuned by hand \
         until it matched; ours is a prediction from one parameter set, run as published.",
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
        "Stiffness: the simulated Young's modulus (tangent at 50% of peak) is {:.0} MPa parallel \
         and {:.0} MPa perpendicular against the lab's {:.0} and {:.0} MPa. The matrix contact \
         modulus is {:.2} GPa (Table 6); a flat-jointed 2D packing is about as stiff as its \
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
    let joints: usize = run
        .twins
        .iter()
        .map(|t| t.outcome.specimen.bonds.joint_bonds)
        .sum();
    let all: usize = run
        .twins
        .iter()
        .map(|t| {
            let b = &t.outcome.specimen.bonds;
            b.joint_bonds + b.matrix_bonds + b.alternate_bonds
        })
        .sum();
    if let Some(l) = &study.lamination {
        out.push(format!(
            "Resolution: with laminae {:.1} mm apart and discs {:.2}-{:.2} mm across, {:.0}% of \
             all bonds are smooth joints, so the joints' strengths ({:.3} MPa tension, {:.2} MPa \
             shear) govern both tests.",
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
    let ucs_discs: Vec<usize> = run
        .twins
        .iter()
        .filter(|t| t.outcome.ucs.is_some())
        .map(|t| t.outcome.specimen.particles)
        .collect();
    out.push(format!(
        "Numerical convergence: these peaks come from {} loading at {} m/s platen closing speed \
         with {}-{} discs per UCS specimen. For these parameters neither the loading rate nor \
         the resolution is converged yet (measured with `sweep --param speed` and \
         `sweep --param rmin`; see the README), so the simulated values carry a numerical \
         uncertainty larger than their seed-to-seed scatter.",
        if study.ucs.equilibrium_ratio.is_some() {
            "stepped (equilibrium)"
        } else {
            "continuous"
        },
        study.ucs.platen_speed,
        ucs_discs.iter().min().copied().unwrap_or(0),
        ucs_discs.iter().max().copied().unwrap_or(0),
    ));
    let invalid = run
        .twins
        .iter()
        .filter(|t| t.outcome.point_load.as_ref().is_some_and(|p| !p.valid))
        .count();
    if invalid > 0 {
        out.push(format!(
            "{invalid} of {} simulated point-load tests are not valid by ISRM (the fracture does \
             not run through both loading points); they are reported, not dropped.",
            input.point_load.len()
        ));
    }
    out
}

/// Assembles the report input from a finished run.
pub fn report_input(
    study: &Study,
    run: &StudyRun,
) -> anyhow::Result<crate::report::model::ReportInput> {
    use crate::analysis::audit::isrm_is50_mpa;
    use crate::report::model as m;
    let mut ucs = Vec::new();
    let mut point_load = Vec::new();
    let mut curves = Vec::new();
    let mut pictures = Vec::new();
    let mut pictured = std::collections::BTreeSet::new();
    for t in &run.twins {
        let o = &t.outcome;
        match (&o.ucs, &o.point_load) {
            (Some(u), _) => {
                let lab = run
                    .lab
                    .ucs_row(&t.job.sample_id)
                    .with_context(|| format!("no lab UCS row {}", t.job.sample_id))?;
                let paper = run
                    .lab
                    .paper_pfc
                    .iter()
                    .find(|r| r.sample_id == t.job.sample_id)
                    .map(|r| r.pfc_ucs_mpa.value);
                ucs.push(m::UcsRow {
                    sample_id: t.job.sample_id.clone(),
                    orientation: t.job.orientation,
                    lab_mpa: lab.ucs_mpa.value,
                    sim_mpa: u.ucs / 1e6,
                    paper_pfc_mpa: paper,
                    lab_e_mpa: lab.e_mpa.map(|e| e.value),
                    sim_e_mpa: u.e_tangent / 1e6,
                });
                curves.push(m::Curve {
                    sample_id: t.job.sample_id.clone(),
                    orientation: t.job.orientation,
                    strain: u.curve.iter().map(|c| c[0]).collect(),
                    stress_mpa: u.curve.iter().map(|c| c[1] / 1e6).collect(),
                    lab_e_mpa: lab.e_mpa.map(|e| e.value),
                });
            }
            (_, Some(p)) => {
                let lab = run
                    .lab
                    .point_load
                    .iter()
                    .find(|r| r.sample_id == t.job.sample_id)
                    .with_context(|| format!("no lab point-load row {}", t.job.sample_id))?;
                point_load.push(m::PlRow {
                    sample_id: t.job.sample_id.clone(),
                    orientation: t.job.orientation,
                    lab_force_kn: lab.force_kn.value,
                    sim_force_kn: p.peak_force / 1e3,
                    lab_is50_mpa: isrm_is50_mpa(
                        lab.force_kn.value,
                        lab.length_mm.value,
                        lab.width_mm.value,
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
            pictures.push(m::Picture {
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
    let stats = m::StudyStats::compute(&ucs, &point_load)?;
    let paper = m::PaperNumbers::from_lab(&run.lab)?;
    let anisotropy = m::Anisotropy::compute(&ucs, &point_load)?;
    let mut input = m::ReportInput {
        provenance: m::Provenance {
            config_sha256: study.config_sha256.clone(),
            git_commit: GIT_COMMIT.to_string(),
            seed: study.seed,
            code_version: crate::simulate::CODE_VERSION.to_string(),
            wall_time_s: run.wall_s,
            created: created_now(),
        },
        ucs,
        point_load,
        stats,
        paper,
        audit: run.audit.clone(),
        curves,
        pictures,
        anisotropy,
        micro_parameters: micro_parameters(study),
        discrepancy: Vec::new(),
        calibration: None,
        protocols: Vec::new(),
    };
    input.discrepancy = discrepancy(study, &input, run);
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
