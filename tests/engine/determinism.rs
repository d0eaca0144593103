//! The same inputs give the same bits serially, and in parallel at 1 and 2 threads, and with
//! the step compiled for AVX2 as with the baseline instruction set.

use crate::common::*;
use shale_dem::dem::{SimParams, Wall, WallShape, World};
use shale_dem::specimen::lamination::{
    self, paper_flat_joint, paper_smooth_joint, BondSpec, Lamination, MatrixModel,
};

fn scene(parallel: bool) -> World {
    let r = 1e-3;
    let mut bond = pb(1e9, 2.0);
    bond.tensile = 2e6;
    bond.cohesion = 4e6;
    let params = SimParams {
        parallel,
        ..SimParams::default()
    };
    let mut w = hex_lattice(20, 20, r, params, &bond);
    let ymax = w.particles.y.iter().copied().fold(f64::MIN, f64::max);
    let mut top = Wall::new(
        WallShape::Plane {
            point: [0.0, ymax + r],
            normal: [0.0, -1.0],
        },
        1e9,
        1.5,
        0.3,
    );
    top.velocity = [0.0, -0.5];
    w.add_wall(Wall::new(
        WallShape::Plane {
            point: [0.0, -r],
            normal: [0.0, 1.0],
        },
        1e9,
        1.5,
        0.3,
    ));
    w.add_wall(top);
    let mut rng = Lcg(3);
    for i in 0..w.particles.len() {
        w.particles.vx[i] = 1e-2 * (rng.next() - 0.5);
    }
    w
}

fn fingerprint(w: &World) -> Vec<u64> {
    let p = &w.particles;
    let mut v: Vec<u64> = [&p.x, &p.y, &p.vx, &p.vy, &p.theta, &p.omega]
        .iter()
        .flat_map(|a| a.iter().map(|x| x.to_bits()))
        .collect();
    v.extend(
        w.breaks
            .iter()
            .map(|b| b.step ^ ((b.i as u64) << 32) ^ b.j as u64),
    );
    v.push(w.walls[1].force[1].to_bits());
    v
}

fn run_in_pool(threads: usize, parallel: bool) -> (Vec<u64>, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut w = scene(parallel);
        w.run(4000).unwrap();
        (fingerprint(&w), w.breaks.len())
    })
}

#[test]
fn same_bits_serial_and_parallel_at_one_and_two_threads() {
    let (a, breaks) = run_in_pool(1, false);
    let (b, _) = run_in_pool(1, false);
    let (c, _) = run_in_pool(1, true);
    let (d, _) = run_in_pool(2, true);
    assert!(
        breaks > 0,
        "the scene must break bonds to exercise the break log"
    );
    assert_eq!(a, b, "two serial runs");
    assert_eq!(a, c, "serial vs parallel on 1 thread");
    assert_eq!(a, d, "serial vs parallel on 2 threads");
}

/// The specimens' laws on a lattice: flat joints, and smooth joints on planes at 30 degrees to
/// the loading axis, bonded by the specimen code, compressed between platens until bonds of both
/// kinds break.
fn laminated_scene() -> World {
    let r = 1e-3;
    let mut w = hex_lattice(16, 24, r, SimParams::default(), &pb(1e9, 2.0));
    let mut matrix = paper_flat_joint();
    (matrix.emod, matrix.kratio, matrix.tensile, matrix.cohesion) = (1e9, 2.5, 1e6, 4e6);
    let mut joint = paper_smooth_joint();
    (joint.kn, joint.ks, joint.tensile, joint.cohesion) = (5e11, 2e11, 0.2e6, 1e6);
    let spec = BondSpec {
        matrix: MatrixModel::FlatJoint(matrix),
        alternate: None,
        lamination: Some(Lamination {
            spacing: 6.0 * r,
            angle_to_load: 30f64.to_radians(),
            offset: 0.5 * r,
            random_offset: false,
            joint,
        }),
        gap_ratio: 0.01,
        fabric: [1.0, 1.0],
    };
    let report = lamination::bond(&mut w, &spec);
    assert!(
        report.matrix_bonds > 500 && report.joint_bonds > 30,
        "{report:?}"
    );
    let ymax = w.particles.y.iter().copied().fold(f64::MIN, f64::max);
    let platen = |y: f64, ny: f64| {
        Wall::new(
            WallShape::Plane {
                point: [0.0, y],
                normal: [0.0, ny],
            },
            1e9,
            1.5,
            0.3,
        )
    };
    let mut top = platen(ymax + r, -1.0);
    top.velocity = [0.0, -1.0];
    w.add_wall(platen(-r, 1.0));
    w.add_wall(top);
    w
}

#[test]
fn same_bits_with_the_step_compiled_for_avx2_and_for_the_baseline() {
    let mut wide = laminated_scene();
    let mut base = wide.clone();
    base.portable = true;
    assert_eq!(base.instruction_set(), "baseline");
    // On a CPU without AVX2 both worlds take the baseline path and this compares it with
    // itself; say so rather than pass silently.
    if wide.instruction_set() != "avx2" {
        eprintln!("no AVX2 on this CPU: both runs took the baseline path");
    }
    wide.run(6000).unwrap();
    base.run(6000).unwrap();
    let kinds = |w: &World| {
        let joint = w.breaks.iter().filter(|b| b.is_joint()).count();
        (w.breaks.len() - joint, joint)
    };
    let (matrix_breaks, joint_breaks) = kinds(&base);
    assert!(
        matrix_breaks > 0 && joint_breaks > 0,
        "the scene must break flat joints ({matrix_breaks}) and smooth joints ({joint_breaks})"
    );
    assert_eq!(fingerprint(&wide), fingerprint(&base));
    assert_eq!(wide.breaks, base.breaks);
}
