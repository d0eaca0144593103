//! The virtual laboratory: genesis, lamination, UCS and point-load tests.

use shale_dem::config::{RawConfig, Study};
use shale_dem::dem::{Law, SimParams, World};
use shale_dem::lab::{run_point_load, run_ucs};
use shale_dem::specimen::build::build;
use shale_dem::specimen::genesis::support_counts;
use shale_dem::specimen::{bond, pack, BondSpec, GenesisParams, GenesisReport};
use std::path::Path;

/// The shipped study with its own cache folder.
fn study(name: &str) -> Study {
    let mut s = Study::load(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("pipeline.toml")
            .as_path(),
    )
    .expect("shipped pipeline.toml loads");
    s.cache_dir =
        std::env::temp_dir().join(format!("shale-dem-test-{name}-{}", std::process::id()));
    // The point-load blocks of these tests are built of the UCS specimens' discs, the size
    // each test's premise was measured at (for one, that about a third of the 25 mm
    // perpendicular blocks end invalid); `point_load_blocks_are_built_of_their_own_disc_size`
    // tests the blocks' own size.
    // The planes at fixed positions (offset 0), as when these tests' seeds were chosen: with
    // each specimen's own position (`random_offset`, the candidate procedure, not shipped)
    // seed 6's block below ends invalid and a held specimen of seed 3 creeps by 7 micrometres.
    // The tests that exercise random positions set it themselves.
    // The discs of 0.7 mm smallest radius, the size these tests' seeds and premises were
    // measured at, whatever the shipped default (the resolution study chooses that one).
    edited(&s, |raw| {
        raw.specimen.rmin_mm = 0.7;
        raw.specimen.pl_rmin_mm = None;
        raw.lamination.random_offset = false;
    })
}

#[test]
fn genesis_reaches_target_porosity_and_leaves_no_floaters() {
    let s = study("genesis");
    for seed in [1, 2] {
        let g = s.genesis([0.04, 0.06], seed);
        let (w, rep) = pack(&g, SimParams::default()).unwrap();
        // PFC's porosity (sum of disc areas) within 1% of the target, no floaters, and the
        // union of the discs (overlaps counted once) within 1.5%: the overlaps stay small.
        assert_packed(&w, &rep, &g);
        assert!(
            (rep.porosity_union - g.porosity).abs() < 0.015,
            "union porosity {} vs target {}",
            rep.porosity_union,
            g.porosity
        );
        assert!(rep.coordination > 3.0);
        // Flat faces: no disc sticks out of the vessel, and the discs flush with the top and
        // bottom faces (within 1 nm) cover at least half of each face's width.
        let p = &w.particles;
        let (mut top, mut bottom) = (0.0, 0.0);
        for q in 0..p.len() {
            let (y, r) = (p.y[q], p.radius[q]);
            assert!(
                y - r >= -1e-12 && y + r <= g.height + 1e-12,
                "disc {q} sticks out"
            );
            if y + r > g.height - 1e-9 {
                top += 2.0 * r;
            }
            if y - r < 1e-9 {
                bottom += 2.0 * r;
            }
        }
        assert!(
            top > 0.5 * g.width && bottom > 0.5 * g.width,
            "flush cover {top} {bottom} of {}",
            g.width
        );
    }
}

/// A small vessel (16 x 16 mm, 76 discs of the shipped sizes, the coarse point-load block of
/// the two-stage calibration test), most of whose discs lie on or near a face. While the
/// vessel's walls were not counted as supports, its floater cascade removed a third of the
/// discs (the growth back to the target porosity was then 23%, which blew the packing apart
/// when grown at once; `regrow` grows in steps since, tested in the genesis module). Counting
/// the walls, the face discs are held and none is removed; it packs at the target porosity
/// without floaters.
#[test]
fn a_small_vessel_keeps_its_face_discs_and_packs() {
    let s = study("small-genesis");
    let g = s.genesis([0.016, 0.016], 4_981_765_479_354_750_792);
    let (w, rep) = pack(&g, s.sim).expect("packs");
    assert!(
        rep.floaters_removed <= 2,
        "{} of {} discs removed as floaters",
        rep.floaters_removed,
        rep.particles
    );
    assert_packed(&w, &rep, &g);
}

/// PFC's porosity (sum of disc areas) within 1% of the target, and no floaters (every disc
/// has at least 3 supports within the bonding gap: neighbours, or the vessel's walls for a
/// disc on a face).
fn assert_packed(w: &World, rep: &GenesisReport, g: &GenesisParams) {
    assert!(
        (rep.porosity - g.porosity).abs() < 0.01,
        "porosity {} vs target {}",
        rep.porosity,
        g.porosity
    );
    let gap = g.bond_gap_ratio * w.particles.radius.iter().sum::<f64>() / w.particles.len() as f64;
    let floaters = support_counts(w, gap, [g.width, g.height])
        .iter()
        .filter(|&&c| c < 3)
        .count();
    assert_eq!(floaters, 0, "discs with fewer than 3 supports");
}

/// Depth (m) of the face below the vessel's bottom (`bottom`) or top wall at abscissa `x`:
/// the distance from the wall to the nearest disc surface over `x`.
fn face_depth(w: &World, height: f64, x: f64, bottom: bool) -> f64 {
    let p = &w.particles;
    (0..p.len())
        .filter(|&q| (p.x[q] - x).abs() < p.radius[q])
        .map(|q| {
            let h = (p.radius[q].powi(2) - (p.x[q] - x).powi(2)).sqrt();
            if bottom {
                p.y[q] - h
            } else {
                height - (p.y[q] + h)
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// The faces a loader seats on are whole. A disc on a face pressed onto the vessel by two
/// neighbours was counted a floater (the wall was not counted as a support) and removed, and
/// the removal cascaded: the shipped 50 mm blocks of 0.495 mm discs lost 14-123 discs each
/// (seeds 1-12), and on average 16% of a face (seeds 1-4, both faces; up to 50% of one face in seeds 1-12) lay
/// over a gap deeper than 1 mm, with pits up to 4.8 mm deep. A loader seated on the flank of
/// such a pit pushed the block out sideways without breaking a bond (a lab SH-4 twin: 0.57 mm
/// of closure at 19 N before it jammed). Counting the walls: 1-19 discs removed and 4.4% of
/// the faces over such a gap (seeds 1-4; 0-11% per face). The bound, 10%, is between the two.
#[test]
fn point_load_blocks_have_whole_faces() {
    let s = Study::load(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("pipeline.toml")
            .as_path(),
    )
    .unwrap()
    .for_test(shale_dem::simulate::TestKind::PointLoad)
    .into_owned();
    let (mut over, mut samples) = (0usize, 0usize);
    for seed in 1..=4 {
        let g = s.genesis(s.pl_size, seed);
        let (w, rep) = pack(&g, s.sim).unwrap();
        assert_packed(&w, &rep, &g);
        assert!(
            (rep.floaters_removed as f64) < 0.02 * rep.particles as f64,
            "seed {seed}: {} of {} discs removed as floaters",
            rep.floaters_removed,
            rep.particles
        );
        for k in 4..197 {
            let x = k as f64 * 0.25e-3;
            for bottom in [true, false] {
                samples += 1;
                if face_depth(&w, g.height, x, bottom) > 1e-3 {
                    over += 1;
                }
            }
        }
    }
    let fraction = over as f64 / samples as f64;
    assert!(
        fraction < 0.10,
        "{fraction} of the faces over gaps deeper than 1 mm"
    );
}

/// Checked at fixed plane positions and at each specimen's own (`random_offset`), from the
/// offset the specimen reports.
#[test]
fn smooth_joints_go_exactly_to_contacts_that_cross_a_plane() {
    let fixed = study("lamination");
    let random = edited(&fixed, |raw| raw.lamination.random_offset = true);
    let spacing = fixed.lamination.unwrap().spacing;
    let mut drawn = Vec::new();
    for (s, seed) in [(&fixed, 3), (&random, 3), (&random, 4)] {
        for angle in [0.0f64, 30.0, 90.0] {
            let (w, rep) = build(s, [0.03, 0.05], angle, true, seed, true).unwrap();
            let offset = rep
                .lamination_offset
                .expect("a laminated specimen reports its planes");
            if s.lamination.unwrap().random_offset {
                drawn.push((seed, offset));
            } else {
                assert_eq!(offset, s.lamination.unwrap().offset);
            }
            assert_joints_cross(&w, angle, offset, spacing);
        }
    }
    // Each seed draws one position for all its angles, inside one spacing; two seeds differ.
    assert!(
        drawn.iter().all(|&(_, o)| (0.0..spacing).contains(&o)),
        "{drawn:?}"
    );
    for pair in drawn.windows(2) {
        assert_eq!(pair[0].0 == pair[1].0, pair[0].1 == pair[1].1, "{drawn:?}");
    }
}

/// Every smooth joint of `w` crosses a plane of the family at `angle` (deg) to the loading
/// axis, `offset` and `spacing` (m), recomputed here, and no other contact does.
fn assert_joints_cross(w: &World, angle: f64, offset: f64, spacing: f64) {
    // Traces at (90 - angle) deg from the x axis.
    let trace = (90.0 - angle).to_radians();
    let n = [-trace.sin(), trace.cos()];
    let layer = |x: f64, y: f64| ((n[0] * x + n[1] * y - offset) / spacing).floor();
    let (mut joints, mut matrix) = (0, 0);
    for c in &w.contacts {
        let (i, j) = (c.i as usize, c.j as usize);
        let p = &w.particles;
        let crosses = layer(p.x[i], p.y[i]) != layer(p.x[j], p.y[j]);
        match c.law {
            Law::SmoothJoint(_) => {
                assert!(crosses, "smooth joint on a non-crossing contact");
                joints += 1;
            }
            Law::FlatJoint(_) | Law::ParallelBond(_) => {
                assert!(!crosses, "matrix bond across a lamination plane");
                matrix += 1;
            }
            Law::Linear(_) => assert!(!crosses, "linear contact across a plane"),
        }
    }
    assert!(
        joints > 0 && matrix > 0,
        "angle {angle}, offset {offset}: {joints} joints, {matrix} matrix"
    );
}

#[test]
fn ucs_and_point_load_give_finite_peaks_with_a_post_peak_drop() {
    let s = study("peaks");
    let (w, _) = build(&s, [0.027, 0.0625], 0.0, true, 5, true).unwrap();
    let (u, _) = run_ucs(w, &s.ucs, |_| {}).unwrap();
    assert!(u.ucs.is_finite() && u.ucs > 0.0);
    assert_eq!(u.stopped_by, "post-peak drop");
    let last = u.curve.last().unwrap()[1];
    assert!(last < s.ucs.stop_drop * u.ucs);
    assert!(u.modulus().is_finite() && u.modulus() > 0.0);
    assert!(u.cracks.total() > 0);

    // Seed 6: a block that fails through both loading points (seed 5 did before the genesis
    // counted the vessel's walls as supports; it now ends invalid, as 2 of seeds 5-13 do).
    let (w, _) = build(&s, [0.025, 0.025], 90.0, true, 6, true).unwrap();
    let (p, _) = run_point_load(w, &s.point_load, |_| {}).unwrap();
    assert!(p.peak_force.is_finite() && p.peak_force > 0.0);
    assert!(
        p.stopped_by == "post-peak drop" || p.stopped_by == "failed through",
        "{}",
        p.stopped_by
    );
    assert!(p.is50 > 0.0 && p.cracks.total() > 0);
    // The failure force is the highest force up to the through-going fracture, and the test
    // went on past it (to show the fracture), where the force may rise again (inertia).
    let through = p
        .failure_closure
        .expect("the block fails through both loading points");
    assert!(p.valid);
    let before = p
        .curve
        .iter()
        .filter(|c| c[0] <= through)
        .map(|c| c[1])
        .fold(0.0, f64::max);
    assert_eq!(p.peak_force, before);
    assert!(p.curve.last().unwrap()[0] > through);
    // Seated loaders: the force rises from the first recorded point (no approach travel).
    assert!(
        p.curve[1][1] > 0.0,
        "loaders not seated: {:?}",
        &p.curve[..3]
    );
}

/// Point-load peak force of a square block loaded along y, or along x (the packing turned by a
/// quarter turn before bonding), with or without lamination.
fn pl_force(s: &Study, seed: u64, turned: bool, laminated: bool, angle: f64) -> f64 {
    let size = [0.025, 0.025];
    let g = s.genesis(size, seed);
    let (mut w, _) = pack(&g, s.sim).unwrap();
    if turned {
        let p = &mut w.particles;
        for q in 0..p.len() {
            let (x, y) = (p.x[q], p.y[q]);
            p.x[q] = y;
            p.y[q] = size[0] - x;
        }
        w.contacts.clear();
        w.wall_contacts.clear();
        w.invalidate();
    }
    let lamination = if laminated {
        s.lamination.map(|l| l.for_specimen(angle, seed))
    } else {
        None
    };
    bond(
        &mut w,
        &BondSpec {
            matrix: s.matrix,
            alternate: None,
            lamination,
            gap_ratio: s.bond_gap_ratio,
            fabric: s.fabric,
        },
    );
    shale_dem::specimen::genesis::settle(&mut w, 1e-3, 5000).unwrap();
    run_point_load(w, &s.point_load, |_| {})
        .unwrap()
        .0
        .peak_force
}

#[test]
fn without_smooth_joints_the_two_loading_directions_agree_within_seed_scatter() {
    let s = study("isotropy");
    let seeds = [11, 12, 13, 14];
    let along_y: Vec<f64> = seeds
        .iter()
        .map(|&k| pl_force(&s, k, false, false, 0.0))
        .collect();
    let along_x: Vec<f64> = seeds
        .iter()
        .map(|&k| pl_force(&s, k, true, false, 0.0))
        .collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let sd = |v: &[f64]| {
        let m = mean(v);
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    let diff = (mean(&along_y) - mean(&along_x)).abs();
    // Standard error of the difference of two means of 4: sqrt(sd1^2/4 + sd2^2/4). Agreement
    // within 2.5 standard errors (a two-sided 5% test with 6 degrees of freedom).
    let se = (sd(&along_y).powi(2) / 4.0 + sd(&along_x).powi(2) / 4.0).sqrt();
    assert!(
        diff < 2.5 * se,
        "y {along_y:?} vs x {along_x:?}: diff {diff} > 2.5 x {se}"
    );
}

#[test]
fn with_the_shipped_parameters_perpendicular_loading_is_stronger_in_both_tests() {
    // Each specimen's planes at its own position (the candidate procedure: README, lamination
    // position); the anisotropy holds with it too.
    let s = edited(&study("anisotropy"), |raw| {
        raw.lamination.random_offset = true
    });
    let seeds = [21, 22];
    let pl = |angle: f64| -> f64 {
        seeds
            .iter()
            .map(|&k| pl_force(&s, k, false, true, angle))
            .sum::<f64>()
            / 2.0
    };
    let (pl_par, pl_perp) = (pl(0.0), pl(90.0));
    assert!(
        pl_perp > pl_par,
        "PL perpendicular {pl_perp} <= parallel {pl_par}"
    );
    let ucs = |angle: f64| -> f64 {
        let (w, _) = build(&s, [0.027, 0.0625], angle, true, 31, true).unwrap();
        run_ucs(w, &s.ucs, |_| {}).unwrap().0.ucs
    };
    let (u_par, u_perp) = (ucs(0.0), ucs(90.0));
    assert!(
        u_perp > u_par,
        "UCS perpendicular {u_perp} <= parallel {u_par}"
    );
}

#[test]
fn a_cached_packing_is_bit_identical_to_a_fresh_one() {
    let s = study("cache");
    let g = s.genesis([0.02, 0.03], 9);
    let (fresh, _, _, from_cache) =
        shale_dem::specimen::build::packing(&g, s.sim, Some(s.cache_dir.as_path())).unwrap();
    assert!(!from_cache);
    let (cached, _, _, from_cache) =
        shale_dem::specimen::build::packing(&g, s.sim, Some(s.cache_dir.as_path())).unwrap();
    assert!(from_cache);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (a, b) = (&fresh.particles, &cached.particles);
    assert_eq!(bits(&a.x), bits(&b.x));
    assert_eq!(bits(&a.y), bits(&b.y));
    assert_eq!(bits(&a.radius), bits(&b.radius));
    assert_eq!(bits(&a.mass), bits(&b.mass));
    assert_eq!(bits(&a.inertia), bits(&b.inertia));
    // And a specimen built from a fresh packing (seed 10, not cached yet) is the one built from
    // its cached copy: same timestep, same relaxed state.
    let (mut w1, r1) = build(&s, [0.02, 0.03], 0.0, true, 10, true).unwrap();
    let (mut w2, r2) = build(&s, [0.02, 0.03], 0.0, true, 10, true).unwrap();
    assert!(!r1.from_cache && r2.from_cache);
    assert_eq!(w1.dt().to_bits(), w2.dt().to_bits());
    assert_eq!(bits(&w1.particles.x), bits(&w2.particles.x));
    assert_eq!(bits(&w1.particles.theta), bits(&w2.particles.theta));
}

/// `s` with its raw config edited by `change` (same config path, hash and cache folder).
fn edited(s: &Study, change: impl FnOnce(&mut RawConfig)) -> Study {
    let mut raw = s.raw.clone();
    change(&mut raw);
    let mut out = Study::from_raw(raw, &s.config_path, s.config_sha256.clone()).unwrap();
    out.cache_dir = s.cache_dir.clone();
    out
}

/// The shipped study with matrix (modulus GPa, tensile MPa, cohesion MPa, kn/ks 2.5) and joints
/// (kn, ks GPa/m, tensile, cohesion MPa) replaced.
fn rock_study(name: &str, matrix: [f64; 3], joints: [f64; 4]) -> Study {
    edited(&study(name), |raw| {
        raw.matrix.kratio = 2.5;
        [
            raw.matrix.emod_gpa,
            raw.matrix.tensile_mpa,
            raw.matrix.cohesion_mpa,
        ] = matrix;
        let l = &mut raw.lamination;
        [
            l.kn_gpa_per_m,
            l.ks_gpa_per_m,
            l.tensile_mpa,
            l.cohesion_mpa,
        ] = joints;
    })
}

/// Session 5's rock on a square point-load block of `mm` (0.7 mm discs), without ISRM
/// retests: the small block of the point-load tests.
fn block_study(name: &str, mm: f64) -> Study {
    edited(&session5_rock(name), |raw| {
        raw.specimen.pl_width_mm = mm;
        raw.specimen.pl_height_mm = mm;
        raw.point_load_test.invalid_retests = 0;
    })
}

/// The shipped study with session 5's calibrated rock (shipped until session 21, now
/// `studies/superseded-calibration-e7d2ce2/calibrated.toml`; rounded): the rock the tests below
/// were measured on. The shipped calibration's strengths are 1.9 / 0.79 / 2.9 / 2.7 times its
/// matrix tensile / matrix cohesion / joint tensile / joint cohesion; its stiffnesses are these.
fn session5_rock(name: &str) -> Study {
    rock_study(
        name,
        [17.885, 0.3998, 42.165],
        [2284.16, 783.467, 0.04538, 4.7997],
    )
}

/// The shipped study with a stiff, strong rock of the lab's order (E about 10-15 GPa, UCS
/// about 10-25 MPa), as in the calibration test.
fn stiff_study(name: &str) -> Study {
    rock_study(name, [40.0, 15.0, 20.0], [4000.0, 1372.0, 3.0, 8.0])
}

/// Quasi-static loading: at the shipped platen speed, halving it changes the mean UCS of four
/// specimens by less than 3%, in both orientations (stiff rock, half-size specimens: the lag
/// of continuous loading scales with v / (wave speed x peak strain), not with the size). The
/// mean, because a single specimen's peak moves by a few per cent either way with any
/// perturbation of its failure sequence (a speed change acts like a new seed); the
/// systematic lag that this test guards against moves every specimen the same way.
#[test]
fn halving_the_default_platen_speed_changes_the_ucs_by_less_than_3_percent() {
    let s = stiff_study("rate");
    let mut slow_params = s.ucs;
    slow_params.platen_speed *= 0.5;
    for angle in [0.0, 90.0] {
        let (mut fast, mut slow) = (0.0, 0.0);
        for seed in 11..15 {
            let (w, _) = build(&s, [0.027, 0.0625], angle, true, seed, true).unwrap();
            fast += run_ucs(w.clone(), &s.ucs, |_| {}).unwrap().0.ucs / 4.0;
            slow += run_ucs(w, &slow_params, |_| {}).unwrap().0.ucs / 4.0;
        }
        let change = (slow - fast) / fast;
        assert!(
            change.abs() < 0.03,
            "angle {angle}: mean UCS {:.3} MPa at {} m/s, {:.3} MPa at half speed ({:+.1}%)",
            fast / 1e6,
            s.ucs.platen_speed,
            slow / 1e6,
            100.0 * change
        );
    }
}

/// The stress of a UCS curve ([strain, stress] points) at `strain`, linearly interpolated.
fn stress_at(curve: &[[f64; 2]], strain: f64) -> f64 {
    let k = curve
        .windows(2)
        .position(|w| w[1][0] >= strain)
        .expect("the curve reaches the strain");
    let ([e0, s0], [e1, s1]) = (curve[k], curve[k + 1]);
    s0 + (s1 - s0) * (strain - e0) / (e1 - e0)
}

/// The explicit scheme is converged in the timestep at the shipped 0.7 of the stable limit:
/// halving it (the same specimens, from the first rebuild of the test on) leaves the elastic
/// response and the secant modulus unchanged within 0.1%, and moves the mean UCS of four
/// specimens by less than 3% in both orientations (the stiff rock on half-size specimens, as
/// the rate test above; the criterion is the rate test's). The stress is compared at a tenth
/// of the peak strain, where the scheme's error is second order in the step and few bonds
/// have broken. Measured (session 30): the stress and the modulus within 0.012% and 0.002%
/// on every specimen, so 0.1% is eight times the largest; the mean UCS -0.4% (parallel) and
/// +0.2% (perpendicular), the largest single specimen -1.4%: a changed step acts on the
/// failure sequence like a new seed, hence the mean.
/// The full-size study on the shipped calibration is `studies/timestep-*.jsonl` (README).
#[test]
fn halving_the_timestep_leaves_the_elastic_response_and_the_mean_ucs() {
    let s = stiff_study("timestep");
    for angle in [0.0, 90.0] {
        let (mut coarse, mut fine) = (0.0, 0.0);
        for seed in 11..15 {
            let (w, _) = build(&s, [0.027, 0.0625], angle, true, seed, true).unwrap();
            let mut half = w.clone();
            half.params.dt_safety = 0.5 * w.params.dt_safety;
            half.invalidate();
            let a = run_ucs(w, &s.ucs, |_| {}).unwrap().0;
            let (b, wb) = run_ucs(half, &s.ucs, |_| {}).unwrap();
            assert!((wb.params.dt_safety - 0.5 * s.sim.dt_safety).abs() < 1e-12);
            let e = 0.1 * a.strain_at_peak;
            let (sa, sb) = (stress_at(&a.curve, e), stress_at(&b.curve, e));
            eprintln!(
                "angle {angle} seed {seed}: stress at {e:.2e} {:.4} / {:.4} MPa ({:+.3}%), \
                 E secant {:.4} / {:.4} GPa ({:+.3}%), UCS {:.3} / {:.3} MPa, steps {} / {}",
                sa / 1e6,
                sb / 1e6,
                100.0 * (sb / sa - 1.0),
                a.e_secant / 1e9,
                b.e_secant / 1e9,
                100.0 * (b.e_secant / a.e_secant - 1.0),
                a.ucs / 1e6,
                b.ucs / 1e6,
                a.steps,
                b.steps
            );
            assert!(
                (sb / sa - 1.0).abs() < 0.001,
                "angle {angle} seed {seed}: {sa} / {sb}"
            );
            assert!(
                (b.e_secant / a.e_secant - 1.0).abs() < 0.001,
                "angle {angle} seed {seed}: {} / {}",
                a.e_secant,
                b.e_secant
            );
            // The step really was halved: the strain is reached after twice the records
            // (one every `record_every` steps; the whole tests' step counts differ by more,
            // as the failures run differently past the peak).
            let reached = |c: &[[f64; 2]]| c.iter().position(|p| p[0] >= e).unwrap() as f64;
            let ratio = reached(&b.curve) / reached(&a.curve);
            assert!((ratio - 2.0).abs() < 0.1, "records to the strain: {ratio}");
            coarse += a.ucs / 4.0;
            fine += b.ucs / 4.0;
        }
        let change = fine / coarse - 1.0;
        assert!(
            change.abs() < 0.03,
            "angle {angle}: mean UCS {:.3} MPa at 0.7 of the stable step, {:.3} at 0.35 \
             ({:+.1}%)",
            coarse / 1e6,
            fine / 1e6,
            100.0 * change
        );
    }
}

/// Similarity, the law the specimen-level point-load fit rests on: every stress-dimensioned
/// parameter (strengths, moduli, joint stiffnesses) times `s` and the loader speed times
/// `sqrt(s)` gives the same test in the same number of steps with every force times `s`
/// (dimensional analysis; the packing, made with its own genesis modulus, is the same). The
/// residue is the genesis stress locked in at bonding, which is not scaled.
#[test]
fn scaling_every_stress_scales_the_point_load_peak_by_the_same_factor() {
    let s = stiff_study("similarity");
    let scale = 0.2;
    let scaled = edited(&s, |raw| shale_dem::calibrate::scale_stresses(raw, scale));
    for angle in [0.0, 90.0] {
        let (w, _) = build(&s, [0.025, 0.025], angle, true, 7, true).unwrap();
        let (w2, _) = build(&scaled, [0.025, 0.025], angle, true, 7, true).unwrap();
        assert_eq!(w.particles.x, w2.particles.x, "same packing");
        let (a, _) = run_point_load(w, &s.point_load, |_| {}).unwrap();
        let (b, _) = run_point_load(w2, &scaled.point_load, |_| {}).unwrap();
        // Measured: 0.035% at 0 degrees, 0.001% at 90 (the unscaled locked-in stress). Past
        // the peak the round-off of the scaled run grows (the fracture is chaotic), so where
        // the block splits and the test stops may differ; the failure force does not.
        let ratio = b.peak_force / a.peak_force;
        assert!(
            (ratio / scale - 1.0).abs() < 0.005,
            "angle {angle}: peak {:.4} N, scaled by {scale}: {:.4} N (ratio {ratio:.4})",
            a.peak_force,
            b.peak_force
        );
    }
}

/// The shipped study with the previous rock-level calibration's kind of rock (session 4's
/// `calibrated.toml`, rounded): laminae 25 times weaker in tension than the matrix.
fn weak_joint_study(name: &str) -> Study {
    rock_study(name, [14.0, 2.8, 13.9], [1026.0, 352.0, 0.112, 3.6])
}

/// Loads a half-size laminated (parallel) specimen of the weak-joint rock to 80% of its strain
/// at peak, stops the platens and holds them for 20,000 steps. Returns, over the second half
/// of the hold: the bond breaks, the specimen's widening (m), and the kinetic energy at its end
/// as a fraction of the specimen's moving bodily at the platen speed.
fn hold(platen_friction: f64, seed: u64) -> (usize, f64, f64) {
    let s = weak_joint_study(&format!("hold-{platen_friction}-{seed}"));
    let mut params = s.ucs;
    params.platen_friction = platen_friction;
    let (w, _) = build(&s, [0.027, 0.0625], 0.0, true, seed, true).unwrap();
    let (peak, _) = run_ucs(w.clone(), &params, |_| {}).unwrap();
    params.max_strain = 0.8 * peak.strain_at_peak;
    let (_, mut w) = run_ucs(w, &params, |_| {}).unwrap();
    for v in w.walls.iter_mut() {
        v.velocity = [0.0; 2];
    }
    w.run(10_000).unwrap();
    let (b0, (x0, x1)) = (w.breaks.len(), shale_dem::lab::horizontal_extent(&w));
    w.run(10_000).unwrap();
    let (y0, y1) = shale_dem::lab::horizontal_extent(&w);
    let mass: f64 = w.particles.mass.iter().sum();
    let bodily = 0.5 * mass * params.platen_speed * params.platen_speed;
    (
        w.breaks.len() - b0,
        (y1 - y0) - (x1 - x0),
        w.particles.kinetic_energy() / bodily,
    )
}

/// Why the platens have friction: held at 80% of its peak strain, a laminated specimen whose
/// laminae split (weak joints) comes to rest between steel platens (friction 0.3), but between
/// frictionless ones its split laminae keep sliding apart, undamped (local damping acts on the
/// net force, and a coasting lamina has none), so the strength depends on how long the loading
/// took (the README's rate study). Measured at the shipped 0.0125 m/s on seeds 1-4: with
/// friction no breaks, a widening below 1e-9 m and a kinetic energy at most 5e-6 of the bodily
/// one; frictionless, seeds 1, 2 and 4 widen by 0.19-0.63 mm (kinetic energy 1.3-44 times the
/// bodily one) and seed 3 by 13 micrometres (7e-4). (Before the genesis counted the vessel's
/// walls as supports the test held seed 3 alone, which then widened by 0.13 mm.)
#[test]
fn held_below_its_peak_a_laminated_specimen_comes_to_rest_between_rough_platens_only() {
    let mut sliding = 0;
    for seed in 1..=4 {
        let (breaks, widening, ke) = hold(0.3, seed);
        assert_eq!(
            breaks, 0,
            "seed {seed}, rough platens: bonds still breaking"
        );
        assert!(
            widening.abs() < 1e-6 && ke < 1e-3,
            "seed {seed}, rough platens: widening {widening:.3e} m, kinetic energy {ke:.2e} of \
             the bodily one"
        );
        let (_, widening, ke) = hold(0.0, seed);
        if widening > 5e-5 && ke > 1e-2 {
            sliding += 1;
        }
    }
    assert!(
        sliding >= 2,
        "frictionless platens: {sliding} of 4 specimens still sliding apart"
    );
}

/// ISRM: a point-load test whose fracture does not run through both loading points is
/// discarded and another lump tested. With `invalid_retests` the simulation does the same on
/// other packings: an invalid first attempt is recorded (its seed and force) and the kept
/// attempt is the first valid one, reproducible from the seed it records.
#[test]
fn an_invalid_point_load_test_is_repeated_on_another_packing_and_recorded() {
    use shale_dem::simulate::{retest_seed, simulate, TestKind};
    // Session 5's rock on 25 mm blocks loaded across the laminae: about a
    // third of them end invalid (they crush under the tips before a fracture runs through).
    let base = session5_rock("retest");
    let small = |retests: u32| {
        edited(&base, |raw| {
            raw.specimen.pl_width_mm = 25.0;
            raw.specimen.pl_height_mm = 25.0;
            raw.point_load_test.invalid_retests = retests;
        })
    };
    let (once, thrice) = (small(0), small(3));
    let first_invalid = (1..=8u64)
        .map(|seed| {
            let (o, _) = simulate(&once, TestKind::PointLoad, 90.0, true, seed, |_| {}).unwrap();
            (seed, o)
        })
        .find(|(_, o)| !o.point_load.as_ref().unwrap().valid);
    let (seed, invalid) = first_invalid.expect("an invalid block among 8 perpendicular ones");
    assert!(invalid.rejected.is_empty(), "no retests when they are off");
    let (o, _) = simulate(&thrice, TestKind::PointLoad, 90.0, true, seed, |_| {}).unwrap();
    assert!(!o.rejected.is_empty());
    assert_eq!(o.rejected[0].seed, seed);
    assert_eq!(
        o.rejected[0].peak_force,
        invalid.point_load.as_ref().unwrap().peak_force
    );
    let kept = o.point_load.as_ref().unwrap();
    assert!(kept.valid || o.rejected.len() == 3, "{:?}", o.rejected);
    for (k, r) in o.rejected.iter().enumerate().skip(1) {
        assert_eq!(r.seed, retest_seed(seed, k as u32));
    }
    let kept_seed = retest_seed(seed, o.rejected.len() as u32);
    assert_eq!(o.provenance.seed, kept_seed);
    // The kept attempt is the plain test of the packing it records.
    let (again, _) = simulate(&once, TestKind::PointLoad, 90.0, true, kept_seed, |_| {}).unwrap();
    assert_eq!(
        again.point_load.unwrap().peak_force.to_bits(),
        kept.peak_force.to_bits()
    );
}

/// A calibration point-load test ends at the first recorded point past its through-going
/// failure (`calibrate::stop_point_load_at_failure`): it reads the same failure force, to the
/// bit, as the full test, in fewer steps. Session 5's rock on 25 mm blocks, in
/// both orientations.
#[test]
fn a_calibration_point_load_test_stopped_at_its_failure_reads_the_full_tests_force() {
    use shale_dem::calibrate::stop_point_load_at_failure;
    use shale_dem::simulate::{simulate, TestKind};
    let full = block_study("failure-stop", 25.0);
    let early = edited(&full, stop_point_load_at_failure);
    let (mut saved, mut split, mut whole) = (0u64, 0, 0);
    for angle in [0.0, 90.0] {
        for seed in 1..=3 {
            let run = |s: &Study| {
                simulate(s, TestKind::PointLoad, angle, true, seed, |_| {})
                    .unwrap()
                    .0
                    .point_load
                    .unwrap()
            };
            let (a, b) = (run(&full), run(&early));
            assert_eq!(
                a.peak_force.to_bits(),
                b.peak_force.to_bits(),
                "point load at {angle} deg, seed {seed}: {} N full, {} N stopped at failure",
                a.peak_force,
                b.peak_force
            );
            assert_eq!(a.failure_closure, b.failure_closure);
            assert!(b.steps <= a.steps);
            saved += a.steps - b.steps;
            match a.failure_closure {
                Some(_) => split += 1,
                None => whole += 1,
            }
        }
    }
    assert!(
        saved > 0 && split > 0,
        "steps saved {saved}; {split} failed through, {whole} not"
    );
}

/// A point-load block is built of its own discs (`specimen.pl_rmin_mm`), a UCS specimen of
/// the same study of `rmin_mm`'s. At a fixed porosity a block holds discs in proportion to the
/// inverse square of their size: (0.7 / 0.495)^2 = 2.0 times as many, and a few per cent more
/// in a 20 mm block, whose faces' layer of discs fills less of it than the interior and is
/// thinner with finer discs (measured: 102 and 215 discs, 2.11).
/// A specimen is bonded with the matrix strengths of its own disc size
/// (`matrix.strength_rmin_mm`, `Study::matrices_at`): stated at twice its smallest radius, every
/// flat joint gets sqrt(2) times the stated tensile strength and cohesion; stated at its own
/// radius, exactly the stated ones; the smooth joints keep theirs either way.
#[test]
fn a_specimen_is_bonded_with_the_matrix_strengths_of_its_disc_size() {
    use shale_dem::specimen::MatrixModel;
    let s = study("strength-size");
    let MatrixModel::FlatJoint(stated) = s.matrix else {
        panic!("the shipped matrix is a flat joint")
    };
    let joints = s.lamination.unwrap().joint;
    for (at, factor) in [(2.0, 2f64.sqrt()), (1.0, 1.0)] {
        let st = edited(&s, |raw| {
            raw.matrix.strength_rmin_mm = Some(at * raw.specimen.rmin_mm)
        });
        let (w, _) = build(&st, [0.015, 0.03], 90.0, true, 1, false).unwrap();
        let m = &w.materials;
        assert!(!m.flat_joint.is_empty() && !m.smooth_joint.is_empty());
        for f in &m.flat_joint {
            for (got, want) in [
                (f.params.tensile, stated.tensile),
                (f.params.cohesion, stated.cohesion),
            ] {
                assert!(
                    (got / (want * factor) - 1.0).abs() < 1e-15,
                    "{got} vs {want} x {factor}"
                );
                if factor == 1.0 {
                    assert_eq!(got, want);
                }
            }
            assert_eq!(f.params.emod, stated.emod);
        }
        for j in &m.smooth_joint {
            assert_eq!(
                (j.params.tensile, j.params.cohesion),
                (joints.tensile, joints.cohesion)
            );
        }
    }
    let _ = std::fs::remove_dir_all(&s.cache_dir);
}

/// A strength fabric (`matrix.across_strength_ratio = r`) gives every flat joint
/// `1 - (1 - r) cos^2 theta` times the stated tensile strength and cohesion, theta between its
/// branch vector and the laminae's normal (checked here from the geometry: the traces at 90 -
/// angle degrees from the x axis, as `assert_joints_cross` does). The code takes theta to the
/// nearest degree and the specimen settles after bonding, so the factor is checked within
/// (1 - r) x 2 degrees (in radians: |d cos^2 / d theta| <= 1). Bonds across the laminae get
/// about r, along them about 1; the moduli and the smooth joints are untouched, and without
/// the lamination the matrix is isotropic.
#[test]
fn a_strength_fabric_weakens_the_bonds_across_the_laminae_by_their_angle() {
    let s = study("fabric");
    let r = 0.4;
    let st = edited(&s, |raw| raw.matrix.across_strength_ratio = Some(r));
    let shale_dem::specimen::MatrixModel::FlatJoint(stated) = st.matrix else {
        panic!("the shipped matrix is a flat joint")
    };
    let joints = st.lamination.unwrap().joint;
    for (angle, laminated) in [(90.0, true), (0.0, true), (30.0, true), (90.0, false)] {
        let (w, _) = build(&st, [0.015, 0.03], angle, laminated, 1, false).unwrap();
        let trace = (90.0f64 - angle).to_radians();
        let n = [-trace.sin(), trace.cos()];
        let (mut lo, mut hi, mut count) = (f64::INFINITY, 0.0f64, 0);
        for c in &w.contacts {
            let Law::FlatJoint(fj) = c.law else { continue };
            let f = w.materials.flat_joint[fj.material as usize].params;
            let factor = f.tensile / stated.tensile;
            assert!((f.cohesion / stated.cohesion - factor).abs() < 1e-12);
            assert_eq!(f.emod, stated.emod);
            let p = &w.particles;
            let (i, j) = (c.i as usize, c.j as usize);
            let b = [p.x[j] - p.x[i], p.y[j] - p.y[i]];
            let cos = (b[0] * n[0] + b[1] * n[1]) / b[0].hypot(b[1]);
            let want = if laminated {
                1.0 - (1.0 - r) * cos * cos
            } else {
                1.0
            };
            let tol = (1.0 - r) * 2f64.to_radians() + 1e-12;
            assert!(
                (factor - want).abs() <= tol,
                "angle {angle}: factor {factor}, want {want} (cos {cos})"
            );
            (lo, hi, count) = (lo.min(factor), hi.max(factor), count + 1);
        }
        assert!(count > 100, "{count} flat joints");
        if laminated {
            assert!(
                lo < r + 0.02 && hi > 0.98,
                "angle {angle}: factors {lo} to {hi}"
            );
        } else {
            assert_eq!((lo, hi), (1.0, 1.0));
        }
        for j in &w.materials.smooth_joint {
            assert_eq!(
                (j.params.tensile, j.params.cohesion),
                (joints.tensile, joints.cohesion)
            );
        }
    }
    let _ = std::fs::remove_dir_all(&s.cache_dir);
}

#[test]
fn point_load_blocks_are_built_of_their_own_disc_size() {
    use shale_dem::simulate::{simulate, TestKind};
    let coarse = block_study("pl-rmin", 20.0);
    let fine = edited(&coarse, |raw| raw.specimen.pl_rmin_mm = Some(0.495));
    assert_eq!(fine.for_test(TestKind::Ucs).rmin, coarse.rmin);
    assert_eq!(fine.for_test(TestKind::PointLoad).rmin, 0.495e-3);
    assert_eq!(coarse.for_test(TestKind::PointLoad).rmin, coarse.rmin);
    let run = |s: &Study| simulate(s, TestKind::PointLoad, 0.0, true, 3, |_| {}).unwrap();
    let ((a, wa), (b, wb)) = (run(&coarse), run(&fine));
    let ratio = b.specimen.particles as f64 / a.specimen.particles as f64;
    assert!(
        (1.9..=2.25).contains(&ratio),
        "{} discs at 0.7 mm, {} at 0.495 mm: ratio {ratio}",
        a.specimen.particles,
        b.specimen.particles
    );
    let smallest = |w: &World| w.particles.radius.iter().copied().fold(f64::MAX, f64::min);
    assert!(smallest(&wa) > 0.6e-3 && smallest(&wb) < 0.6e-3);
    for o in [&a, &b] {
        let f = o.point_load.as_ref().unwrap().peak_force;
        assert!(f.is_finite() && f > 0.0, "{f}");
    }
}

/// The point-load twin job of lab specimen SH-1 on packing seed 3, loaded `orientation`.
fn sh1_block_job(orientation: shale_dem::data::Orientation) -> shale_dem::pipeline::TwinJob {
    shale_dem::pipeline::TwinJob {
        test: shale_dem::simulate::TestKind::PointLoad,
        sample_id: "SH-1".into(),
        orientation,
        seed: 3,
        scale: None,
    }
}

/// Progress bars that draw nowhere, for `run_twins` in a test.
fn hidden_bars() -> indicatif::MultiProgress {
    indicatif::MultiProgress::with_draw_target(indicatif::ProgressDrawTarget::hidden())
}

/// A finished twin is kept on disk and a rerun reads it back, but only for the same job. The
/// cache file is named by the test, the sample, the seed and the adjustment; the orientation
/// comes from the lab file, so a specimen whose orientation is corrected there keeps its name
/// and seed. Its old twin, loaded the other way, must be run again: until session 34 it was
/// read back and reported as the corrected specimen's.
#[test]
fn a_cached_twin_is_reused_only_for_its_own_job() {
    use shale_dem::data::Orientation;
    use shale_dem::pipeline::run_twins;
    let s = block_study("twin-cache", 20.0);
    let bars = hidden_bars();
    let run = |o| {
        let (twins, resumed) = run_twins(&s, &[sh1_block_job(o)], &bars).unwrap();
        (twins[0].outcome.angle_to_load_deg, resumed)
    };
    assert_eq!(run(Orientation::Parallel), (0.0, 0), "first run simulates");
    assert_eq!(
        run(Orientation::Parallel),
        (0.0, 1),
        "the same job is read back"
    );
    assert_eq!(
        run(Orientation::Perpendicular),
        (90.0, 0),
        "the same sample and seed loaded the other way is run, not read back"
    );
    assert_eq!(run(Orientation::Perpendicular), (90.0, 1));
    let _ = std::fs::remove_dir_all(&s.cache_dir);
}

/// Saved twins are keyed by the model of their own test (`config::test_model_sha256`), not by
/// the config file's bytes: a config that differs only in the other test's section (and in its
/// file hash, as an edited comment makes it) reads a point-load twin back, to the bit; one that
/// changes anything the point load reads runs it again. Until session 35 the key was the
/// config file's hash, and a comment edited in `pipeline.toml` reran every twin.
#[test]
fn a_saved_twin_is_kept_across_changes_its_test_does_not_read() {
    use shale_dem::pipeline::run_twins;
    let s = block_study("twin-key", 20.0);
    let bars = hidden_bars();
    let job = sh1_block_job(shale_dem::data::Orientation::Parallel);
    let run = |study: &Study| {
        let (twins, resumed) = run_twins(study, std::slice::from_ref(&job), &bars).unwrap();
        (
            twins[0].outcome.point_load.as_ref().unwrap().peak_force,
            resumed,
        )
    };
    let (first, resumed) = run(&s);
    assert_eq!(resumed, 0, "first run simulates");
    let mut other_ucs = edited(&s, |raw| raw.ucs_test.platen_speed_m_s *= 2.0);
    other_ucs.config_sha256 = "another config file".into();
    assert_eq!(
        run(&other_ucs),
        (first, 1),
        "the UCS section is not the point load's model"
    );
    let other_pl = edited(&s, |raw| raw.point_load_test.loader_friction = 0.5);
    assert_eq!(
        run(&other_pl).1,
        0,
        "a point-load setting changed: run again"
    );
    let _ = std::fs::remove_dir_all(&s.cache_dir);
}

/// The specimen-level fit takes a third trial only for a specimen whose nearer trial still
/// misses its lab value by more than the tolerance: a secant step from its two trials, in
/// closed form, and the nearest of the three is kept. Twins of a 20 mm block with their peaks
/// set by hand (SH-1's lab force 0.400 kN, SH-2's 0.350 kN).
#[test]
fn the_fit_takes_a_third_trial_only_where_both_trials_missed() {
    use shale_dem::data::{LabData, Orientation};
    use shale_dem::pipeline::{closest_trials, fit_jobs_third, run_twins, Twin};
    let s = block_study("third-trial", 20.0);
    let lab = LabData::load(&s.lab_dir).unwrap();
    let bars = hidden_bars();
    let job = sh1_block_job(Orientation::Parallel);
    let (twins, _) = run_twins(&s, &[job], &bars).unwrap();
    let trial = |id: &str, scale: f64, kn: f64| {
        let mut t: Twin = twins[0].clone();
        t.job.sample_id = id.into();
        t.job.scale = Some(scale);
        t.outcome.point_load.as_mut().unwrap().peak_force = kn * 1e3;
        t
    };
    // SH-1: +15% and +10%, both outside 5%; SH-2: +2.9% and +5.7%, the first within.
    let first = vec![trial("SH-1", 1.2, 0.46), trial("SH-2", 1.0, 0.36)];
    let second = vec![trial("SH-1", 1.1, 0.44), trial("SH-2", 1.05, 0.37)];
    let kept = closest_trials(&lab, &first, &second);
    assert_eq!(kept[0].job.scale, Some(1.1));
    assert_eq!(kept[1].job.scale, Some(1.0));
    let third = fit_jobs_third(&lab, &first, &second, &kept, 0.05);
    assert_eq!(third.len(), 1, "{third:?}");
    assert_eq!(third[0].sample_id, "SH-1");
    // The exponent a = ln(0.44 / 0.46) / ln(1.1 / 1.2); the step 1.1 (0.40 / 0.44)^(1 / a).
    let a = (0.44f64 / 0.46).ln() / (1.1f64 / 1.2).ln();
    let expected = 1.1 * (0.40f64 / 0.44).powf(1.0 / a);
    let got = third[0].scale.unwrap();
    assert!(
        (got / expected - 1.0).abs() < 1e-12,
        "{got} against {expected}"
    );
    // The third trial is kept when it lands nearer, and only then.
    let landed = closest_trials(&lab, &kept, &[trial("SH-1", got, 0.41)]);
    assert_eq!(landed[0].job.scale, Some(got));
    assert_eq!(landed[1].job.scale, Some(1.0));
    let farther = closest_trials(&lab, &kept, &[trial("SH-1", got, 0.30)]);
    assert_eq!(farther[0].job.scale, Some(1.1));
    let _ = std::fs::remove_dir_all(&s.cache_dir);
}

/// The UCS stop (past the peak, below `stop_drop` = 60% of it) ends no test before its peak,
/// on a specimen that carries more after a dip: a perpendicular specimen of the kind of
/// tests/calibration.rs (stiff rock, 20 x 40 mm, laminae 2.5 mm apart; the calibration's
/// fourth seed) falls below 80% of a first peak (28.65 MPa) and then rises to 31.55 MPa.
/// Stopped at 60% it reads the same UCS as run on to 30%; stopped at 80% it reads the first
/// peak. (Of the first six seeds it is the one that dips; before the genesis counted the
/// vessel's walls as supports it was the first.) Pinned at 0.0125 m/s, the speed of the
/// calibration test and the shipped one: at 0.00625 m/s (the UCS speed session 34 prepared)
/// this specimen does not dip (27.05 MPa at either stop), and the test is of the stop rule, not
/// of a speed.
#[test]
fn the_ucs_stop_ends_no_test_before_its_peak() {
    let s = edited(
        &rock_study("ucs-stop", [30.0, 12.0, 20.0], [3000.0, 1000.0, 3.0, 8.0]),
        |raw| {
            raw.lamination.spacing_mm = 2.5;
            raw.ucs_test.platen_speed_m_s = 0.0125;
        },
    );
    assert_eq!(s.ucs.stop_drop, 0.6, "the shipped stop");
    let seed = shale_dem::calibrate::calibration_seeds(7, 4)[3];
    let (w, _) = build(&s, [0.020, 0.040], 90.0, true, seed, true).unwrap();
    let at = |stop_drop: f64| {
        let mut p = s.ucs;
        p.stop_drop = stop_drop;
        run_ucs(w.clone(), &p, |_| {}).unwrap().0
    };
    let (shipped, deep, early) = (at(0.6), at(0.3), at(0.8));
    assert_eq!(
        shipped.ucs.to_bits(),
        deep.ucs.to_bits(),
        "UCS {} MPa at the 60% stop, {} MPa run on to 30%",
        shipped.ucs / 1e6,
        deep.ucs / 1e6
    );
    assert!(deep.steps >= shipped.steps);
    assert!(
        early.ucs < 0.95 * shipped.ucs,
        "the 80% stop should end this test at its first peak: {} against {} MPa",
        early.ucs / 1e6,
        shipped.ucs / 1e6
    );
}

/// Crack-paced loading (`point_load_test.pause_quiet_us`): after a break the loaders stand
/// still until no bond has broken for the quiet time, so a burst of breaks runs its course at
/// a fixed closure. Before the first break the paced test is the continuous one, to the bit;
/// after it, it pauses, and every step is either a moving step (one recorded point per
/// `record_every` of them, the test ending at a recorded point) or a paused one. The shipped
/// calibration's rock on a 25 mm parallel block (0.7 mm discs).
#[test]
fn a_crack_paced_test_is_the_continuous_one_until_the_first_break_and_then_pauses() {
    let base = edited(&session5_rock("paced"), |raw| {
        raw.specimen.pl_width_mm = 25.0;
        raw.specimen.pl_height_mm = 25.0;
    });
    let paced = edited(&base, |raw| {
        raw.point_load_test.pause_quiet_us = Some(300.0)
    });
    let (w, _) = build(&base, [0.025, 0.025], 0.0, true, 1, true).unwrap();
    let (step0, breaks0) = (w.step, w.breaks.len());
    let (c, wc) = run_point_load(w.clone(), &base.point_load, |_| {}).unwrap();
    let (p, _) = run_point_load(w, &paced.point_load, |_| {}).unwrap();
    let every = base.point_load.record_every;
    let first_break = wc.breaks[breaks0].step - step0;
    let before = (first_break / every) as usize; // points recorded before any break
    assert!(before >= 2, "first break at step {first_break}");
    for k in 0..=before {
        assert_eq!(
            p.curve[k][0].to_bits(),
            c.curve[k][0].to_bits(),
            "point {k}"
        );
        assert_eq!(
            p.curve[k][1].to_bits(),
            c.curve[k][1].to_bits(),
            "point {k}"
        );
    }
    assert_eq!(c.paused_steps, 0);
    let quiet_steps = (300e-6 / p.dt) as u64;
    assert!(
        p.paused_steps >= quiet_steps,
        "{} paused steps, one quiet time is {quiet_steps}",
        p.paused_steps
    );
    for r in [&c, &p] {
        assert_eq!(r.steps - r.paused_steps, (r.curve.len() as u64 - 1) * every);
    }
    assert!(p.valid && c.valid);
}
