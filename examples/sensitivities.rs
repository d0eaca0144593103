//! The log-sensitivities of the six calibration targets to each knob, read from a finished
//! calibration: every point of its log (`calibration: [..] -> objective` lines) is evaluated
//! again, which on the calibration's own code and cache (`cache/calibration/`, keyed by the
//! config and the code) runs no simulation. Where the log holds a central-difference pair
//! around a point (one knob times exp(+h) and exp(-h), the others equal), the column
//! d ln(target) / d ln(knob) is (ln sim+ - ln sim-) / 2h, as the calibration differences it
//! (`calibrate::central_jacobian`). Then what a strength step can do:
//! the singular values of the four peaks' block, and the sensitivity of each anisotropy ratio.
//!
//! `cargo run --release --example sensitivities -- CONFIG START LOG`: CONFIG and START as the
//! calibration ran (`calibrate --config CONFIG --start START`), LOG its stderr.

use std::path::Path;
use std::sync::atomic::AtomicUsize;

use shale_dem::calibrate::{central_jacobian, CalibratedFile, Evaluation, Problem, TARGET_NAMES};
use shale_dem::config::Study;
use shale_dem::data::LabData;

fn points(log: &str) -> anyhow::Result<Vec<Vec<f64>>> {
    let mut out = Vec::new();
    for l in log.lines().filter(|l| l.starts_with("calibration: [")) {
        let (a, b) = (l.find('[').unwrap(), l.find(']').unwrap_or(l.len()));
        out.push(
            l[a + 1..b]
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()?,
        );
    }
    Ok(out)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [config, start, log] = args.as_slice() else {
        anyhow::bail!("usage: sensitivities CONFIG START LOG");
    };
    let study = Study::load(Path::new(config))?;
    let lab = LabData::load(&study.lab_dir)?;
    let mut problem = Problem::new(&study, &lab)?;
    let (file, sha) = CalibratedFile::read(Path::new(start))?;
    problem.start_from(&file, Path::new(start), &sha)?;
    let pts = points(&std::fs::read_to_string(log)?)?;
    anyhow::ensure!(!pts.is_empty(), "{log}: no 'calibration: [..]' lines");
    let counter = AtomicUsize::new(0);
    let evals = problem.evaluate(&pts, &indicatif::ProgressBar::hidden(), &counter)?;
    let names: Vec<&str> = problem.knobs.iter().map(|k| k.name()).collect();
    let targets = problem.targets.values;
    println!("targets (SI): {targets:?}");
    for e in &evals {
        println!(
            "{:?} -> {:?} objective {:.5}",
            e.values, e.sims, e.objective
        );
    }
    println!("simulations run: {}", counter.into_inner());

    let h = problem.difference_step;
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    let n = problem.knobs.len();
    for (b, base) in evals.iter().enumerate() {
        // The forward points of every knob, then the backward ones: the order
        // `calibrate::central_jacobian` differences.
        let at = |k: usize, f: f64| {
            evals.iter().find(|e| {
                (0..n).all(|j| {
                    let want = base.values[j] * if j == k { f } else { 1.0 };
                    same(e.values[j], want)
                })
            })
        };
        let pairs: Option<Vec<(&Evaluation, &Evaluation)>> = (0..n)
            .map(|k| Some((at(k, h.exp())?, at(k, (-h).exp())?)))
            .collect();
        let Some(pairs) = pairs else { continue };
        let diffs: Vec<Evaluation> = pairs
            .iter()
            .map(|p| p.0.clone())
            .chain(pairs.iter().map(|p| p.1.clone()))
            .collect();
        let r0 = problem.residuals(&base.sims);
        let jac = central_jacobian(&problem, &r0, &diffs, h);
        println!(
            "\npoint {b} (objective {:.5}): d ln(target) / d ln(knob), central, h = {h}",
            base.objective
        );
        println!("{:<24} {}", "", names.join("  "));
        for t in 0..6 {
            let row: Vec<String> = (0..n).map(|k| format!("{:+.3}", jac[(t, k)])).collect();
            println!(
                "{:<24} {}   ln(sim/lab) {:+.3}",
                TARGET_NAMES[t],
                row.join("  "),
                r0[t]
            );
        }
        let peaks = jac.rows(2, 4).clone_owned();
        let sv = peaks.clone().svd(false, false).singular_values;
        println!(
            "singular values of the four peaks' block: {:.3?}",
            sv.as_slice()
        );
        for (label, a, c) in [
            ("UCS parallel / perpendicular", 2, 3),
            ("PL parallel / perpendicular", 4, 5),
            ("UCS parallel / PL parallel", 2, 4),
        ] {
            let row: Vec<String> = (0..n)
                .map(|k| format!("{:+.3}", jac[(a, k)] - jac[(c, k)]))
                .collect();
            let lab_ratio = targets[a] / targets[c];
            let sim_ratio = base.sims[a] / base.sims[c];
            println!(
                "d ln({label}): {}   sim {:.3}, lab {:.3}",
                row.join("  "),
                sim_ratio,
                lab_ratio
            );
        }
    }
    Ok(())
}
