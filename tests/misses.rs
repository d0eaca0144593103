//! The calibration's miss diagnosis marks a step beyond the region its response surface was
//! fitted over as an extrapolation, and only such a step (the cases themselves are tested
//! beside the code, in `src/analysis/misses.rs`).

use shale_dem::analysis::misses::{diagnose, explain, Miss};
use shale_dem::report::{CalibratedParameter, Calibration, CalibrationTarget};

/// One knob `a` and one target `X` at `ratio` times its lab value, rising with `a` at slope 1;
/// the surface fitted within `radius` (log) of the calibrated point.
fn one_target(ratio: f64, radius: Option<f64>) -> Calibration {
    Calibration {
        method: String::new(),
        parameters: vec![CalibratedParameter {
            name: "a".into(),
            unit: "MPa".into(),
            initial: 1.0,
            calibrated: 1.0,
            search_se: None,
            lower: None,
            upper: None,
        }],
        targets: vec![CalibrationTarget {
            name: "X".into(),
            unit: "MPa".into(),
            target: 10.0,
            achieved: 10.0 * ratio,
            tolerance: 0.5,
            hit: false,
            reported_only: false,
            slopes: Some(vec![1.0]),
            noise: Some(0.01),
            why: None,
        }],
        iterations: Vec::new(),
        surface_radius: radius,
    }
}

#[test]
fn a_step_beyond_the_surface_is_marked_as_an_extrapolation() {
    // X three times too high: the step to its edge is ln(1.05 / 3) = -1.05 in the log of a,
    // beyond a radius of 1.
    let mut far = one_target(3.0, Some(1.0));
    let Some(Miss::Reachable { step }) = diagnose(&far)[0].clone() else {
        panic!("{:?}", diagnose(&far))
    };
    assert!((step[0] - (1.05f64 / 3.0).ln()).abs() < 1e-6, "{step:?}");
    explain(&mut far);
    let why = far.targets[0].why.clone().unwrap();
    assert!(
        why.contains("a x0.35") && why.contains("an extrapolation"),
        "{why}"
    );
    // The same step inside a radius of 1.1, or with no radius recorded: not marked.
    for radius in [Some(1.1), None] {
        let mut c = one_target(3.0, radius);
        explain(&mut c);
        let why = c.targets[0].why.clone().unwrap();
        assert!(!why.contains("extrapolation"), "{radius:?}: {why}");
    }
    // A step well inside: not marked.
    let mut near = one_target(1.2, Some(1.0));
    explain(&mut near);
    assert!(!near.targets[0]
        .why
        .clone()
        .unwrap()
        .contains("extrapolation"));
}
