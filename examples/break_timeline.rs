//! When a UCS specimen's bonds break, against its loading: the stress (fraction of the peak)
//! and the share of the steps to the peak at which the first break, and 1%, 5%, 10%, 25% and
//! 50% of the breaks up to the peak, happened. (Session 37, on the shipped calibration, seed 1:
//! half the breaks before the peak happen below 27% of it in both orientations, so a test
//! loaded faster until its first breaks would save almost nothing.)
//!
//! Usage: break_timeline CONFIG SEED [parallel|perpendicular] [SPEED]
use shale_dem::calibrate::CalibratedFile;
use shale_dem::config::Study;
use shale_dem::lab::run_ucs;
use shale_dem::specimen::build::build;
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let mut study = CalibratedFile::applied(&Study::load(Path::new(&a[0]))?)?;
    let seed: u64 = a[1].parse()?;
    let angle = if a.get(2).map(|s| s.as_str()) == Some("perpendicular") {
        90.0
    } else {
        0.0
    };
    if let Some(v) = a.get(3) {
        study.ucs.platen_speed = v.parse()?;
    }
    let (w, _) = build(&study, study.ucs_size, angle, true, seed, true)?;
    let (r, w) = run_ucs(w, &study.ucs, |_| {})?;
    let c = &r.curve;
    let pk = (0..c.len()).fold(0, |b, i| if c[i][1] > c[b][1] { i } else { b });
    // Steps of the test (the ramp's 500 half-speed steps are ignored in the strain).
    let peak_step = (c[pk][0] / r.strain_per_step) as u64;
    let start = w.step - r.steps;
    let in_test: Vec<u64> = w
        .breaks
        .iter()
        .filter(|b| b.step >= start)
        .map(|b| b.step - start)
        .collect();
    let to_peak: Vec<u64> = in_test
        .iter()
        .copied()
        .filter(|s| *s <= peak_step)
        .collect();
    println!(
        "UCS {:.3} MPa, {} steps, the peak at step {peak_step}; {} breaks up to it, {} in all",
        r.ucs / 1e6,
        r.steps,
        to_peak.len(),
        in_test.len()
    );
    if to_peak.is_empty() {
        return Ok(());
    }
    for f in [0.0, 0.01, 0.05, 0.1, 0.25, 0.5] {
        let s = to_peak[((f * to_peak.len() as f64) as usize).min(to_peak.len() - 1)];
        let i = c
            .iter()
            .position(|p| p[0] >= s as f64 * r.strain_per_step)
            .unwrap_or(pk);
        println!(
            "{:>4.0}% of the breaks to the peak by step {s:>7} ({:.2} of the steps to the peak), \
             stress {:.2} of the peak",
            f * 100.0,
            s as f64 / peak_step as f64,
            c[i][1] / c[pk][1]
        );
    }
    Ok(())
}
