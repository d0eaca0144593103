//! One calibration point, scored on the full-size specimens and on those of a coarse stage:
//! each target's simulated group mean against the lab's, the lab's scaled by size alone
//! ([`Problem::scaled`]), and the coarse-to-full ratio that [`Problem::mapped`] maps by. The
//! simulations are the calibration's own (its cache in `cache/calibration/`, keyed by the
//! config and the code), so a point a calibration has evaluated is read back at once.
//!
//! `cargo run --release --example cal_point -- CONFIG SCALE V1 .. Vn` with the knob values in
//! the order and units of the calibration's knobs (`calibrate`'s printout, or the log's
//! `calibration: [..]` lines).

use std::path::Path;
use std::sync::atomic::AtomicUsize;

use shale_dem::calibrate::{Problem, TARGET_NAMES};
use shale_dem::config::Study;
use shale_dem::data::LabData;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [config, scale, values @ ..] = args.as_slice() else {
        anyhow::bail!("usage: cal_point CONFIG SCALE V1 .. Vn");
    };
    let study = Study::load(Path::new(config))?;
    let lab = LabData::load(&study.lab_dir)?;
    let full = Problem::new(&study, &lab)?;
    let values: Vec<f64> = values
        .iter()
        .map(|v| v.parse::<f64>())
        .collect::<Result<_, _>>()?;
    if values.len() != full.knobs.len() {
        anyhow::bail!(
            "{} knob values given; the config's calibration has {} ({})",
            values.len(),
            full.knobs.len(),
            full.knobs
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let s: f64 = scale.parse()?;
    let coarse = full.scaled(s);
    let bar = indicatif::ProgressBar::hidden();
    let n = AtomicUsize::new(0);
    let f = full
        .evaluate(std::slice::from_ref(&values), &bar, &n)?
        .remove(0);
    let c = coarse
        .evaluate(std::slice::from_ref(&values), &bar, &n)?
        .remove(0);
    println!("{n:?} simulations run (the others read from the cache)");
    println!(
        "{:<24} {:>10} {:>10} {:>10} {:>10} {:>8}",
        "target", "lab", "full", "coarse", "scaled lab", "c/f"
    );
    for (k, name) in TARGET_NAMES.iter().enumerate() {
        println!(
            "{:<24} {:>10.4e} {:>10.4e} {:>10.4e} {:>10.4e} {:>8.3}",
            name,
            full.targets.values[k],
            f.sims[k],
            c.sims[k],
            coarse.targets.values[k],
            c.sims[k] / f.sims[k]
        );
    }
    println!(
        "objective: full size {:.4}, coarse {:.4}",
        f.objective, c.objective
    );
    Ok(())
}
