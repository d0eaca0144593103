//! Hold test: load a UCS specimen continuously to a strain, stop the platens and watch the
//! platen stress relax. Usage: hold CONFIG SPEED STRAIN [SEED] [parallel|perpendicular]
use shale_dem::config::Study;
use shale_dem::lab::run_ucs;
use shale_dem::specimen::build::build;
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
    let (w, _) = build(&study, study.ucs_size, angle, true, seed, true)?;
    let (r, mut w) = run_ucs(w, &study.ucs, |_| {})?;
    let area = r.width * w.thickness;
    let s = |w: &shale_dem::dem::World| {
        0.5 * (w.walls[0].force[1].abs() + w.walls[1].force[1].abs()) / area
    };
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
    for k in 0..20 {
        w.run(1000)?;
        println!(
            "hold {:>6}: stress {:.4} MPa, ufr {:.2e}, new breaks {}",
            (k + 1) * 1000,
            s(&w) / 1e6,
            w.unbalanced_force_ratio(),
            w.breaks.len() - b0
        );
    }
    Ok(())
}
