//! Builds a small laminated specimen, compresses it between platens past its peak and writes
//! the failure picture (SVG) and a ParaView snapshot.
//!
//! Usage: `cargo run --release --example failure_picture -- [OUT_DIR] [DISCS]`
//! (defaults `runs/failure_picture` and 3000 discs). Writes `OUT_DIR/ucs.svg` and
//! `OUT_DIR/ucs_{particles,bonds,cracks}.vtu` plus `OUT_DIR/ucs.pvd`.

use shale_dem::dem::{SimParams, Wall, WallShape};
use shale_dem::io::svg::{write_failure_picture, PictureOptions};
use shale_dem::io::vtk::{write_snapshot, ContactSelection};
use shale_dem::io::{crack_counts, CrackKind};
use shale_dem::specimen::lamination::{paper_flat_joint, paper_smooth_joint};
use shale_dem::specimen::{bond, pack, BondSpec, GenesisParams, Lamination, MatrixModel};
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "runs/failure_picture".into()));
    let discs: usize = args.next().map_or(Ok(3000), |s| s.parse())?;
    std::fs::create_dir_all(&out)?;

    // A box in the UCS aspect ratio (54 x 125) holding about `discs` discs of 0.4-0.66 mm.
    let (rmin, ratio, porosity) = (0.4e-3, 1.66, 0.18);
    let r2 = rmin * rmin * (1.0 + ratio + ratio * ratio) / 3.0;
    let area = discs as f64 * std::f64::consts::PI * r2 / (1.0 - porosity);
    let width = (area / (125.0 / 54.0)).sqrt();
    let g = GenesisParams {
        width,
        height: width * 125.0 / 54.0,
        thickness: 0.02,
        rmin,
        radius_ratio: ratio,
        porosity,
        density: 2330.0,
        emod: 0.6e9,
        kratio: 1.5,
        isotropic_stress: 0.05e6,
        bond_gap_ratio: 0.1,
        seed: 7,
    };
    let (mut w, report) = pack(&g, SimParams::default())?;
    let mut fj = paper_flat_joint();
    fj.kratio = 1.5;
    let mut stronger = fj;
    stronger.tensile *= 1.5;
    stronger.cohesion *= 1.5;
    let lamination = Lamination {
        spacing: 6e-3,
        angle_to_load: 45f64.to_radians(),
        offset: 0.0,
        random_offset: false,
        joint: paper_smooth_joint(),
    };
    let bonds = bond(
        &mut w,
        &BondSpec {
            matrix: MatrixModel::FlatJoint(fj),
            alternate: Some(MatrixModel::FlatJoint(stronger)),
            lamination: Some(lamination),
            gap_ratio: g.bond_gap_ratio,
            fabric: [1.0, 1.0],
        },
    );
    eprintln!("{} discs, {bonds:?}", report.particles);

    // Platens: bottom fixed, top moving down.
    let speed = 0.05;
    let plane = |point, normal| Wall::new(WallShape::Plane { point, normal }, fj.emod, 1.5, 0.0);
    w.add_wall(plane([0.0, 0.0], [0.0, 1.0]));
    let top = w.add_wall(plane([0.0, g.height], [0.0, -1.0]));
    w.walls[top].velocity = [0.0, -speed];

    let (mut peak, mut stress) = (0.0f64, 0.0f64);
    while w.step < 200_000 {
        w.run(200)?;
        stress = w.walls[top].force[1].abs() / (g.width * w.thickness);
        peak = peak.max(stress);
        if peak > 0.0 && stress < 0.75 * peak && w.breaks.len() > 50 {
            break;
        }
    }
    let n = crack_counts(&w.breaks);
    eprintln!(
        "step {}: stress {:.3} MPa, peak {:.3} MPa, cracks {:?}",
        w.step,
        stress / 1e6,
        peak / 1e6,
        CrackKind::ALL.map(|k| (k.label(), n[k.index()]))
    );

    let opts = PictureOptions {
        title: format!(
            "UCS, laminae at 45 deg to load: peak {:.2} MPa, step {}",
            peak / 1e6,
            w.step
        ),
        planes: Some(lamination.planes()),
        joint_bonds: true,
        ..PictureOptions::default()
    };
    let svg = out.join("ucs.svg");
    write_failure_picture(&w, &opts, &svg)?;
    let files = write_snapshot(&w, &out, "ucs", ContactSelection::BondedOrTouching)?;
    println!("{}", svg.display());
    println!("{}", files.pvd.display());
    Ok(())
}
