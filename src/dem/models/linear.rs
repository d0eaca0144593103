//! Linear frictional contact with no tension.
//!
//! Source: Cundall & Strack (1979), "A discrete numerical model for granular assemblies",
//! Geotechnique 29(1); stiffness convention of PFC's linear model (Itasca PFC 5/6 docs,
//! "Linear Model"): `A = 2*min(R1,R2)*t`, `L = R1+R2`, `kn = E* A / L`, `ks = kn/kappa`.
//!
//! `Fn = kn*overlap` when overlapping, zero otherwise; shear is incremental,
//! `Fs -= ks*d_delta_s`, capped at `mu*Fn`; the history is cleared when the discs separate.

use super::{coulomb_cap, intern, ContactForce, Kinematics, MaterialId, Materials, Stiffness};
use serde::{Deserialize, Serialize};

/// Parameters of the linear model. Units: `emod` Pa, the rest dimensionless.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearParams {
    /// Effective modulus E* (Pa).
    pub emod: f64,
    /// Normal-to-shear stiffness ratio kn/ks.
    pub kratio: f64,
    /// Friction coefficient mu.
    pub friction: f64,
}

/// What every linear contact of one material shares (an entry of `Materials::linear`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearMaterial {
    pub params: LinearParams,
}

impl LinearMaterial {
    /// The entry for `p` in `materials`, added if new.
    pub fn id(materials: &mut Materials, p: &LinearParams) -> MaterialId {
        intern(&mut materials.linear, LinearMaterial { params: *p })
    }
}

/// State of one linear contact: its stiffnesses (they depend on the radii) and shear force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linear {
    /// Index into `Materials::linear`.
    pub material: MaterialId,
    /// Normal stiffness (N/m).
    pub kn: f64,
    /// Shear stiffness (N/m).
    pub ks: f64,
    /// Shear force (N), along the contact tangent.
    pub fs: f64,
}

/// Normal stiffness `E* A / L` with `A = 2*min(R1,R2)*t`, `L = R1+R2` (N/m).
pub fn normal_stiffness(p: &LinearParams, ri: f64, rj: f64, thickness: f64) -> f64 {
    let area = 2.0 * ri.min(rj) * thickness;
    p.emod * area / (ri + rj)
}

/// The linear spring shared by the linear model and the parallel bond's linear part: updates
/// the shear force `fs` for a normal closure `u` (overlap beyond the reference, m) and returns
/// (normal, shear) force; zero, with the history cleared, when `u <= 0`.
#[inline(always)]
pub fn spring(kn: f64, ks: f64, mu: f64, fs: &mut f64, u: f64, dus: f64) -> (f64, f64) {
    if u <= 0.0 {
        *fs = 0.0;
        return (0.0, 0.0);
    }
    let fnormal = kn * u;
    *fs = coulomb_cap(*fs - ks * dus, fnormal, mu);
    (fnormal, *fs)
}

impl Linear {
    pub fn new(
        materials: &mut Materials,
        p: &LinearParams,
        ri: f64,
        rj: f64,
        thickness: f64,
    ) -> Self {
        let kn = normal_stiffness(p, ri, rj, thickness);
        Linear {
            material: LinearMaterial::id(materials, p),
            kn,
            ks: kn / p.kratio,
            fs: 0.0,
        }
    }

    #[inline(always)]
    pub fn force(&mut self, k: &Kinematics, m: &LinearMaterial) -> (ContactForce, bool) {
        let (fnormal, fs) = spring(
            self.kn,
            self.ks,
            m.params.friction,
            &mut self.fs,
            k.overlap,
            k.dus,
        );
        (
            ContactForce::from_normal_shear(k, fnormal, fs, 0.0),
            k.overlap > 0.0,
        )
    }

    pub fn stiffness(&self) -> Stiffness {
        Stiffness {
            normal: self.kn,
            shear: self.ks,
            bending: 0.0,
            frame: None,
        }
    }
}
