//! Each contact law against hand-computed forces, moments and strengths (two-disc tests).
//!
//! Set-up shared by the bond tests: two discs of radius R = 1 mm, thickness t = 20 mm, both
//! with prescribed motion. For the bond: kb_n = Eb/(2R), A = 2Rt, so kb_n*A = Eb*t and
//! kb_n*I = Eb/(2R)*(2/3)R^3*t.

use crate::common::*;
use shale_dem::dem::models::{FlatJoint, FlatJointParams, Linear, SmoothJoint, SmoothJointParams};
use shale_dem::dem::{BreakMode, Law, ModelKind, SimParams, World};

const R: f64 = 1e-3;
const EB: f64 = 1e9;

fn params() -> SimParams {
    SimParams {
        damping: 0.0,
        fixed_dt: Some(1e-7),
        ..SimParams::default()
    }
}

fn pb_pair(kratio: f64) -> World {
    let mut w = two_discs(R, params());
    bond_touching(&mut w, &pb(EB, kratio), 1e-12);
    assert_eq!(w.contacts.len(), 1);
    w
}

/// Places disc 1 at distance 2R + gap along x (gap > 0 = apart) and evaluates one step at rest.
fn place(w: &mut World, gap: f64) {
    w.particles.x[1] = 2.0 * R + gap;
    w.step().unwrap();
}

#[test]
fn parallel_bond_pulled_gives_eb_t_delta_and_breaks_exactly_at_tensile_strength() {
    let mut w = pb_pair(2.0);
    let kn_a = EB * T; // N/m
    let delta_c = 5e6 * (2.0 * R * T) / kn_a; // sigma_c*A/(kb_n*A) = 1e-5 m
    for f in [0.2, 0.5, 0.999] {
        place(&mut w, f * delta_c);
        let expected = -kn_a * f * delta_c; // force on disc 1 pulls it back
        assert!(
            rel(w.particles.fx[1], expected) < 1e-9,
            "{} vs {}",
            w.particles.fx[1],
            expected
        );
        assert_eq!(w.particles.fx[0], -w.particles.fx[1]);
        assert!(w.breaks.is_empty());
    }
    place(&mut w, 1.001 * delta_c);
    assert_eq!(w.breaks.len(), 1);
    let b = w.breaks[0];
    assert_eq!(
        (b.mode, b.model),
        (BreakMode::Tensile, ModelKind::ParallelBond)
    );
    assert!(!b.is_joint());
    // Same step: the broken contact is a linear contact, apart, so no force.
    assert_eq!(w.particles.fx[1], 0.0);
    // Contact point recorded between the discs.
    assert!((b.x - R).abs() < 2e-5 && b.y.abs() < 1e-12);
}

#[test]
fn parallel_bond_in_compression_adds_the_linear_contact() {
    let mut w = pb_pair(2.0);
    let u = 2e-6;
    place(&mut w, -u);
    // Bond Eb*t*u plus linear contact E*(2Rt)/(2R)*u, both Eb*t here.
    let expected = EB * T * u + EB * T * u;
    assert!(rel(w.particles.fx[1], expected) < 1e-9);
}

/// Shears disc 1 along +y at speed v until the bond breaks; returns (steps, shear force history).
fn shear_until_break(w: &mut World, v: f64, max_steps: usize) -> (usize, Vec<f64>) {
    w.particles.vy[1] = v;
    let mut hist = vec![];
    for s in 1..=max_steps {
        w.step().unwrap();
        hist.push(w.particles.fy[1]);
        if !w.breaks.is_empty() {
            return (s, hist);
        }
    }
    (max_steps + 1, hist)
}

#[test]
fn parallel_bond_sheared_follows_ks_and_breaks_at_cohesion() {
    // A shear-stiff bond keeps the break displacement small (1e-5 m), so the stretch of the
    // bond by the rotation of the line of centres (delta^2/4R) changes its normal stress by
    // under 0.1% of the cohesion: within the one-step resolution (0.4%).
    let kratio = 0.25;
    let mut w = pb_pair(kratio);
    let dt = 1e-7;
    let v = 0.37; // m/s: 3.7e-8 m per step
    let ks_a = EB * T / kratio;
    let area = 2.0 * R * T;
    let (steps, hist) = shear_until_break(&mut w, v, 100_000);
    // Before the break, force after s increments = -ks*A*s*v*dt (small rotation: the normal
    // turns by < 0.01 rad, so the cosine error is < 1e-4).
    let s = steps - 1;
    let expected = -ks_a * s as f64 * v * dt;
    assert!(
        rel(hist[s - 1], expected) < 1e-3,
        "{} vs {}",
        hist[s - 1],
        expected
    );
    // Break when tau = ks*A*delta/A >= c: first step with s*v*dt >= c*A/(ks*A).
    let delta_c = 10e6 * area / ks_a;
    let predicted = (delta_c / (v * dt)).ceil() as usize;
    assert!(
        steps.abs_diff(predicted) <= 1,
        "broke at {steps}, predicted {predicted}"
    );
    assert_eq!(w.breaks[0].mode, BreakMode::Shear);
}

#[test]
fn parallel_bond_shear_strength_rises_with_compression() {
    let kratio = 0.25;
    let mut w = pb_pair(kratio);
    let u = 5e-6;
    place(&mut w, -u);
    let dt = 1e-7;
    let v = 0.37;
    let area = 2.0 * R * T;
    let ks_a = EB * T / kratio;
    let (steps, _) = shear_until_break(&mut w, v, 100_000);
    // tau_c = c + sigma_n*tan(phi), sigma_n = Eb*t*u/A = 2.5 MPa compressive.
    let sigma_n = EB * T * u / area;
    let tau_c = 10e6 + sigma_n * 30f64.to_radians().tan();
    let predicted = (tau_c * area / ks_a / (v * dt)).ceil() as usize;
    assert!(
        steps.abs_diff(predicted) <= 2,
        "broke at {steps}, predicted {predicted}"
    );
    assert_eq!(w.breaks[0].mode, BreakMode::Shear);
}

#[test]
fn parallel_bond_bent_gives_kn_i_theta_and_breaks_at_edge_stress() {
    let mut w = pb_pair(2.0);
    let kn_i = EB / (2.0 * R) * (2.0 / 3.0) * R.powi(3) * T;
    // sigma = |M|*Rb/I = kb_n*theta*Rb -> theta_c = sigma_c*2R/(Eb*R).
    let theta_c = 5e6 * 2.0 * R / (EB * R);
    for f in [0.3, 0.999] {
        w.particles.theta[1] = f * theta_c;
        w.step().unwrap();
        assert!(rel(w.particles.mz[1], -kn_i * f * theta_c) < 1e-9);
        assert!(rel(w.particles.mz[0], kn_i * f * theta_c) < 1e-9);
        assert!(w.particles.fx[1].abs() < 1e-9 * kn_i * theta_c / R);
        assert!(w.breaks.is_empty());
    }
    w.particles.theta[1] = 1.001 * theta_c;
    w.step().unwrap();
    assert_eq!(w.breaks.len(), 1);
    assert_eq!(w.breaks[0].mode, BreakMode::Tensile);
    assert_eq!(w.particles.mz[1], 0.0);
}

fn fj_params() -> FlatJointParams {
    FlatJointParams {
        emod: EB,
        kratio: 2.0,
        radius_mult: 1.0,
        elements: 2,
        tensile: 5e6,
        cohesion: 10e6,
        friction_angle: 30f64.to_radians(),
        friction: 0.5,
    }
}

fn fj_pair() -> World {
    let mut w = two_discs(R, params());
    let law = Law::FlatJoint(FlatJoint::install(
        &mut w.materials,
        &fj_params(),
        R,
        R,
        T,
        0.0,
        0.0,
    ));
    w.add_contact(0, 1, law, 0);
    w
}

fn fj(w: &World) -> FlatJoint {
    match w.contacts[0].law {
        Law::FlatJoint(f) => f,
        _ => unreachable!(),
    }
}

#[test]
fn flat_joint_pulled_and_bent_matches_closed_form_and_breaks_element_by_element() {
    let kn = EB / (2.0 * R); // Pa/m
    let mut w = fj_pair();
    // Bending: moment kn*t*(2/3)Rb^3*theta on the intact face.
    let theta = 0.01;
    w.particles.theta[1] = theta;
    w.step().unwrap();
    let kn_i = kn * T * 2.0 / 3.0 * R.powi(3);
    assert!(rel(w.particles.mz[1], -kn_i * theta) < 1e-12);
    // Element 0 (s in [-Rb, 0]) is in tension with mean stress kn*theta*Rb/2; it breaks at
    // theta_c = 2*sigma_c/(kn*Rb) = 0.02 rad, element 1 stays in compression.
    let theta_c = 2.0 * 5e6 / (kn * R);
    w.particles.theta[1] = 0.999 * theta_c;
    w.step().unwrap();
    assert!(w.breaks.is_empty());
    w.particles.theta[1] = 1.001 * theta_c;
    w.step().unwrap();
    assert_eq!(w.breaks.len(), 1);
    assert_eq!(
        (w.breaks[0].element, w.breaks[0].mode),
        (0, BreakMode::Tensile)
    );
    assert_eq!(fj(&w).bonded_count(), 1);
}

#[test]
fn flat_joint_with_one_element_broken_still_carries_moment_under_compression() {
    let kn = EB / (2.0 * R);
    let mut w = fj_pair();
    w.particles.theta[1] = 0.0201;
    w.step().unwrap();
    assert_eq!(fj(&w).bonded_count(), 1);
    // Compress by u and rotate by theta so that the broken element is only partly closed:
    // u(s) = u + theta*s, open for s < -u/theta.
    let (u, theta) = (0.5e-6, 1e-3);
    w.particles.x[1] = 2.0 * R - u;
    w.particles.theta[1] = theta;
    w.step().unwrap();
    let rb = R;
    // Bonded element [0, Rb]: F = kn t (u Rb + theta Rb^2/2), M_c = kn t (u Rb^2/2 + theta Rb^3/3).
    let f1 = kn * T * (u * rb + theta * rb * rb / 2.0);
    let m1 = kn * T * (u * rb * rb / 2.0 + theta * rb.powi(3) / 3.0);
    // Broken element, compressive part [s0, 0], s0 = -u/theta = -0.5 mm.
    let s0 = -u / theta;
    let f0 = kn * T * (u * (0.0 - s0) + theta * (0.0 - s0 * s0) / 2.0);
    let m0 = kn * T * (u * (0.0 - s0 * s0) / 2.0 + theta * (0.0 - s0.powi(3)) / 3.0);
    assert!(f0 > 0.0);
    assert!(rel(w.particles.fx[1], f1 + f0) < 1e-9);
    // Moment on j is minus the moment of the pressure about the contact point.
    assert!(
        rel(w.particles.mz[1], -(m1 + m0)) < 1e-9,
        "{} vs {}",
        w.particles.mz[1],
        -(m1 + m0)
    );
    assert!(w.particles.mz[1].abs() > 0.5 * kn * T * theta * 2.0 / 3.0 * rb.powi(3));

    // Break the second element too (pull apart), then press again: a fully broken face still
    // resists rotation while pressed, and carries nothing when open.
    w.particles.theta[1] = 0.0;
    w.particles.x[1] = 2.0 * R + 1e-4;
    w.step().unwrap();
    assert_eq!(fj(&w).bonded_count(), 0);
    assert_eq!(w.particles.fx[1], 0.0);
    w.particles.x[1] = 2.0 * R - 2e-6;
    w.particles.theta[1] = 1e-3; // theta*Rb = 1e-6 < u: the whole face is closed
    w.step().unwrap();
    let m_full = kn * T * 1e-3 * 2.0 / 3.0 * rb.powi(3);
    assert!(rel(w.particles.mz[1], -m_full) < 1e-9);
}

#[test]
fn flat_joint_pulled_breaks_all_elements_in_tension_at_sigma_c() {
    let kn = EB / (2.0 * R);
    let mut w = fj_pair();
    let delta_c = 5e6 / kn;
    place(&mut w, 0.999 * delta_c);
    assert!(rel(w.particles.fx[1], -EB * T * 0.999 * delta_c) < 1e-9);
    assert!(w.breaks.is_empty());
    place(&mut w, 1.001 * delta_c);
    assert_eq!(w.breaks.len(), 2);
    assert!(w.breaks.iter().all(|b| b.mode == BreakMode::Tensile));
    assert_eq!(w.particles.fx[1], 0.0);
}

fn sj_params(dilation_deg: f64) -> SmoothJointParams {
    SmoothJointParams {
        kn: 20e9 * 50.0,
        ks: 6.86e9 * 50.0,
        radius_mult: 1.0,
        tensile: 1e6,
        cohesion: 2e6,
        friction_angle: 0.0,
        friction: 0.6,
        dilation: dilation_deg.to_radians(),
    }
}

/// Disc 1 placed at `angle` around disc 0, joint plane at 30 degrees, bonded or not.
fn sj_pair(angle_deg: f64, bonded: bool, dilation_deg: f64) -> World {
    let mut w = two_discs(R, params());
    let a = angle_deg.to_radians();
    w.particles.x[1] = 2.0 * R * a.cos();
    w.particles.y[1] = 2.0 * R * a.sin();
    let plane = 30f64.to_radians();
    let n = [-plane.sin(), plane.cos()];
    let branch = [w.particles.x[1], w.particles.y[1]];
    let law = SmoothJoint::new(
        &mut w.materials,
        &sj_params(dilation_deg),
        R,
        R,
        T,
        branch,
        n,
        0.0,
        bonded,
    );
    w.add_contact(0, 1, Law::SmoothJoint(law), 0);
    w
}

fn drive(w: &mut World, v: [f64; 2], steps: usize) {
    w.particles.vx[1] = v[0];
    w.particles.vy[1] = v[1];
    for _ in 0..steps {
        w.step().unwrap();
    }
}

#[test]
fn smooth_joint_force_depends_only_on_the_joint_normal() {
    let v = [0.02, -0.05];
    let steps = 50;
    let mut forces = vec![];
    // All three positions are on the same side of the joint plane.
    for angle in [0.0, -40.0, -100.0] {
        let mut w = sj_pair(angle, true, 0.0);
        drive(&mut w, v, steps);
        assert!(w.breaks.is_empty());
        forces.push((w.particles.fx[1], w.particles.fy[1]));
    }
    // Closed form: du = steps*v*dt; Fn = kn*A*(-du.n_j), Fs = -ks*A*(du.t_j), n_j pointing
    // from disc 0's side to disc 1's side (here the plane normal flipped).
    let p = sj_params(0.0);
    let area = 2.0 * R * T;
    let dt = 1e-7;
    let du = [steps as f64 * v[0] * dt, steps as f64 * v[1] * dt];
    let plane = 30f64.to_radians();
    let nj = [plane.sin(), -plane.cos()];
    let tj = [-nj[1], nj[0]];
    let fnj = -p.kn * area * (du[0] * nj[0] + du[1] * nj[1]);
    let fsj = -p.ks * area * (du[0] * tj[0] + du[1] * tj[1]);
    let expected = (fnj * nj[0] + fsj * tj[0], fnj * nj[1] + fsj * tj[1]);
    for f in &forces {
        assert!((f.0 - expected.0).abs() < 1e-9 * expected.0.abs().max(expected.1.abs()));
        assert!((f.1 - expected.1).abs() < 1e-9 * expected.0.abs().max(expected.1.abs()));
    }
    assert_eq!(forces[0], forces[1]);
    assert_eq!(forces[0], forces[2]);
}

#[test]
fn unbonded_smooth_joint_slips_at_mu_fn_and_dilates_with_psi() {
    let plane = 30f64.to_radians();
    let nj = [plane.sin(), -plane.cos()]; // from disc 0's side to disc 1's (angle 0 position)
    let tj = [-nj[1], nj[0]];
    let p = sj_params(0.0);
    let area = 2.0 * R * T;
    let dt = 1e-7;
    for psi in [0.0, 10.0] {
        let mut w = sj_pair(0.0, false, psi);
        // Close the joint: move disc 1 towards disc 0 along -n_j.
        let vc = 0.01;
        drive(&mut w, [-vc * nj[0], -vc * nj[1]], 40);
        let fn0 = p.kn * area * 40.0 * vc * dt;
        let fnow = w.particles.fx[1] * nj[0] + w.particles.fy[1] * nj[1];
        assert!(rel(fnow, fn0) < 1e-9);
        // Shear along the plane far past the elastic limit mu*Fn/ks.
        let vs = 0.05;
        let steps = 400;
        drive(&mut w, [vs * tj[0], vs * tj[1]], steps);
        let fnormal = w.particles.fx[1] * nj[0] + w.particles.fy[1] * nj[1];
        let fshear = w.particles.fx[1] * tj[0] + w.particles.fy[1] * tj[1];
        let sj = match w.contacts[0].law {
            Law::SmoothJoint(s) => s,
            _ => unreachable!(),
        };
        // The cap uses the normal force before this step's dilation.
        assert!(fshear < 0.0);
        let slip_total = steps as f64 * vs * dt;
        if psi == 0.0 {
            assert!(rel(fnormal, fn0) < 1e-9);
            assert!(rel(-fshear, p.friction * fnormal) < 1e-9);
        } else {
            // Dilation: normal force grows by kn*A*tan(psi) per unit of plastic slip, the slip
            // being the shear displacement less the elastic part |Fs|/(ks*A).
            let slip = slip_total + fshear / (p.ks * area);
            let expected = fn0 + p.kn * area * psi.to_radians().tan() * slip;
            assert!(rel(fnormal, expected) < 0.02, "{fnormal} vs {expected}");
            assert!(sj.udil > 0.0);
            assert!(-fshear <= p.friction * fnormal * (1.0 + 1e-12));
        }
    }
}

#[test]
fn bonded_smooth_joint_breaks_in_tension_at_its_strength() {
    let plane = 30f64.to_radians();
    let nj = [plane.sin(), -plane.cos()];
    let p = sj_params(0.0);
    let area = 2.0 * R * T;
    let dt = 1e-7;
    let mut w = sj_pair(0.0, true, 0.0);
    // Open along +n_j: Fn = -kn*A*s*v*dt; breaks when kn*s*v*dt >= sigma_c.
    let v = 0.013;
    w.particles.vx[1] = v * nj[0];
    w.particles.vy[1] = v * nj[1];
    let mut s: usize = 0;
    while w.breaks.is_empty() && s < 10_000 {
        w.step().unwrap();
        s += 1;
    }
    let predicted = (p.tensile / (p.kn * v * dt)).ceil() as usize;
    assert!(s.abs_diff(predicted) <= 1, "{s} vs {predicted}");
    assert_eq!(w.breaks[0].mode, BreakMode::Tensile);
    assert!(w.breaks[0].is_joint());
    let _ = area;
    // Open and unbonded: no force.
    assert_eq!(w.particles.fx[1], 0.0);
}

#[test]
fn linear_contact_has_no_tension_and_slips_at_mu_fn() {
    let mut w = two_discs(R, params());
    let lin = linear(1e9);
    let law = Law::Linear(Linear::new(&mut w.materials, &lin, R, R, T));
    w.add_contact(0, 1, law, 0);
    place(&mut w, 1e-6);
    assert_eq!(w.particles.fx[1], 0.0);
    let u = 1e-6;
    place(&mut w, -u);
    let kn = 1e9 * T; // E*(2Rt)/(2R)
    assert!(rel(w.particles.fx[1], kn * u) < 1e-12);
    w.particles.vy[1] = 0.5;
    for _ in 0..200 {
        w.step().unwrap();
    }
    // One step at rest so that the force is evaluated at the current geometry.
    w.particles.vy[1] = 0.0;
    w.step().unwrap();
    let f = (w.particles.fx[1], w.particles.fy[1]);
    let d = (w.particles.x[1].powi(2) + w.particles.y[1].powi(2)).sqrt();
    let n = [w.particles.x[1] / d, w.particles.y[1] / d];
    let fnormal = f.0 * n[0] + f.1 * n[1];
    let fshear = -f.0 * n[1] + f.1 * n[0];
    assert!(rel(-fshear, 0.5 * fnormal) < 1e-9, "{fshear} {fnormal}");
}

#[test]
fn flat_joint_sheared_breaks_each_element_at_cohesion_times_its_area() {
    // Pure shear: every element carries ks*A_e*delta; each breaks when that reaches c*A_e,
    // i.e. at delta_c = c/ks, the same for both elements (no normal stress). A shear-stiff
    // joint keeps delta_c small, so the stretch from the turning line of centres is negligible
    // (as in the parallel-bond shear test).
    let mut p = fj_params();
    p.kratio = 0.25;
    let kn = EB / (2.0 * R);
    let ks = kn / p.kratio;
    let mut w = two_discs(R, params());
    let law = Law::FlatJoint(FlatJoint::install(&mut w.materials, &p, R, R, T, 0.0, 0.0));
    w.add_contact(0, 1, law, 0);
    let dt = 1e-7;
    let v = 0.37;
    let (steps, hist) = shear_until_break(&mut w, v, 100_000);
    let delta_c = p.cohesion / ks;
    let predicted = (delta_c / (v * dt)).ceil() as usize;
    assert!(
        steps.abs_diff(predicted) <= 1,
        "broke at {steps}, predicted {predicted}"
    );
    assert_eq!(w.breaks.len(), 2);
    assert!(w.breaks.iter().all(|b| b.mode == BreakMode::Shear));
    // Before the break: total shear force ks*A*delta with A = 2*Rb*t.
    let s = steps - 1;
    let expected = -ks * 2.0 * R * T * s as f64 * v * dt;
    assert!(
        rel(hist[s - 1], expected) < 1e-3,
        "{} vs {}",
        hist[s - 1],
        expected
    );
}
