//! Probe of a point-load block's motion between the loaders: loads to a closure, then prints
//! the force, the rigid-body fit of the block's motion, and the discs touching each loader.
//!
//! Usage: pl_probe CONFIG SEED CLOSURE_MM [parallel|perpendicular]
use shale_dem::config::Study;
use shale_dem::lab::point_load::BlockMotion;
use shale_dem::lab::{horizontal_extent, run_point_load, vertical_extent};
use shale_dem::simulate::TestKind;
use shale_dem::specimen::build::build;
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let base = Study::load(Path::new(&a[0]))?;
    let base = shale_dem::calibrate::CalibratedFile::applied(&base)?;
    let seed: u64 = a[1].parse()?;
    let closure: f64 = a[2].parse::<f64>()? * 1e-3;
    let angle = if a.get(3).map(|s| s.as_str()) == Some("perpendicular") {
        90.0
    } else {
        0.0
    };
    let study = base.for_test(TestKind::PointLoad).into_owned();
    let (w, _) = build(&study, study.pl_size, angle, true, seed, true)?;
    let m0 = BlockMotion::new(&w);
    // The loaders' axis and the block's faces (where the tips seat), as run_point_load
    // places them, from the block at the start.
    let (x0, x1) = horizontal_extent(&w);
    let xc = 0.5 * (x0 + x1);
    let (ylo, yhi) = vertical_extent(&w);
    let mut p = study.point_load;
    for k in 1..=10 {
        p.max_closure = closure * k as f64 / 10.0;
        let (r, w2) = run_point_load(w.clone(), &p, |_| {})?;
        let (t, th) = m0.fit(&w2);
        let f = r.curve.last().unwrap()[1];
        print!(
            "closure {:.1} um force {:.1} N breaks {} t=({:.2},{:.2}) um theta {:.2e} |",
            p.max_closure * 1e6,
            f,
            w2.breaks.len(),
            t[0] * 1e6,
            t[1] * 1e6,
            th
        );
        // Breaks within a tip radius (5 mm) of either loading point, against the rest: a
        // block crushed under a tip breaks there before it splits.
        let near = w2
            .breaks
            .iter()
            .filter(|b| {
                let d = |y: f64| ((b.x - xc).powi(2) + (b.y - y).powi(2)).sqrt();
                d(ylo).min(d(yhi)) < 5e-3
            })
            .count();
        // Smooth-joint breaks (the laminae) and breaks within 5 mm of the loaders' axis (the
        // split's path).
        let joint = w2
            .breaks
            .iter()
            .filter(|b| b.model == shale_dem::dem::models::ModelKind::SmoothJoint)
            .count();
        let on_axis = w2.breaks.iter().filter(|b| (b.x - xc).abs() < 5e-3).count();
        print!(" near tips {near} joint {joint} within 5 mm of the axis {on_axis}");
        for c in &w2.wall_contacts {
            let q = c.particle as usize;
            print!(
                " w{} d{} dx {:.2} mm r {:.2} fs {:.1}",
                c.wall,
                q,
                (w.particles.x[q] - xc) * 1e3,
                w.particles.radius[q] * 1e3,
                c.fs
            );
        }
        println!();
    }
    Ok(())
}
