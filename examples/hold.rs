//! Hold test: load a UCS specimen continuously to a strain, stop the platens and watch what
//! the specimen does at fixed platens: platen stress, new bond breaks by kind, kinetic energy,
//! specimen width and mean particle speeds. A specimen below its quasi-static strength comes to
//! rest (the kinetic energy decays to round-off); one above it keeps cracking and widening.
//!
//! Usage: hold CONFIG SPEED STRAIN [SEED] [parallel|perpendicular] [no-lamination]
use shale_dem::config::Study;
use shale_dem::dem::World;
use shale_dem::lab::{horizontal_extent, run_ucs};
use shale_dem::specimen::build::build;
use std::collections::BTreeMap;
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let mut study = Study::load(Path::new(&a[0]))?;
    study.ucs.platen_speed = a[1].parse()?;
    study.ucs.max_strain = a[2].parse()?;
    let seed: u64 = a.get(3).map_or(Ok(study.seed), |s| s.parse())?;
    let angle = if a.get(4).map(|s| s.as_str()) == Some("perpendicular") {
        90.0
    } else {
        0.0
    };
    let laminated = a.get(5).map(|s| s.as_str()) != Some("no-lamination");
    let (w, _) = build(&study, study.ucs_size, angle, laminated, seed, true)?;
    let (r, mut w) = run_ucs(w, &study.ucs, |_| {})?;
    let area = r.width * w.thickness;
    let s = |w: &World| 0.5 * (w.walls[0].force[1].abs() + w.walls[1].force[1].abs()) / area;
    let b0 = w.breaks.len();
    println!(
        "loaded: strain {:.3e} stress {:.4} MPa, steps {}, breaks {}",
        study.ucs.max_strain,
        s(&w) / 1e6,
        r.steps,
        b0
    );
    for v in w.walls.iter_mut() {
        v.velocity = [0.0; 2];
    }
    for k in 0..60 {
        w.run(1000)?;
        if k % 5 != 0 {
            continue;
        }
        let mut kinds = BTreeMap::new();
        for b in &w.breaks[b0..] {
            *kinds
                .entry(format!("{:?}/{:?}", b.mode, b.model))
                .or_insert(0) += 1;
        }
        let p = &w.particles;
        let n = p.len() as f64;
        let vx = p.vx.iter().map(|v| v.abs()).sum::<f64>() / n;
        let vy = p.vy.iter().map(|v| v.abs()).sum::<f64>() / n;
        let (x0, x1) = horizontal_extent(&w);
        println!(
            "hold {:>6}: stress {:.4} MPa, ufr {:.2e}, KE {:.2e} J, width {:.3} mm, \
             mean |vx| {vx:.1e} |vy| {vy:.1e} m/s, new breaks {kinds:?}",
            (k + 1) * 1000,
            s(&w) / 1e6,
            w.unbalanced_force_ratio(),
            p.kinetic_energy(),
            (x1 - x0) * 1e3,
        );
    }
    Ok(())
}
