//! Linear parallel bond: the bonded-particle model of Potyondy & Cundall (2004).
//!
//! Source: D.O. Potyondy and P.A. Cundall, "A bonded-particle model for rock",
//! Int. J. Rock Mech. Min. Sci. 41 (2004) 1329-1364, section 2.2 (2D form).
//!
//! A cement of half-width `Rb = lambda*min(R1,R2)` acts in parallel with a linear contact.
//! With `t` the disc thickness: `A = 2*Rb*t`, `I = (2/3)*Rb^3*t`, normal stiffness per area
//! `kb_n = Eb*/(R1+R2)`, `kb_s = kb_n/kappa_b`. Bond forces start at zero at installation:
//! `Fn = kb_n*A*(u - u0)` (compression positive), `dFs = -kb_s*A*d_delta_s`,
//! `M = -kb_n*I*(theta_rel - theta_rel0)` (the moment on j). Maximum edge stresses (tension
//! positive): `sigma = -Fn/A + |M|*Rb/I`, `tau = |Fs|/A`. The bond breaks in tension when
//! `sigma >= sigma_c`, otherwise in shear when `tau >= c + (Fn/A)*tan(phi)`, i.e. the
//! Mohr-Coulomb envelope `tau_c = c - sigma_n*tan(phi)` of the paper with `sigma_n` tension
//! positive: compression raises the shear strength. A bond that breaks is removed in the same
//! step and only the linear contact remains.

use super::linear::{normal_stiffness, spring};
use super::{
    intern, BreakList, BreakMode, ContactForce, Kinematics, LinearParams, MaterialId, Materials,
    Stiffness,
};
use serde::{Deserialize, Serialize};

/// Parallel-bond parameters (SI: Pa, rad, dimensionless).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParallelBondParams {
    /// Bond effective modulus Eb* (Pa).
    pub emod: f64,
    /// Bond normal-to-shear stiffness ratio.
    pub kratio: f64,
    /// Bond radius multiplier lambda.
    pub radius_mult: f64,
    /// Tensile strength sigma_c (Pa).
    pub tensile: f64,
    /// Cohesion c (Pa).
    pub cohesion: f64,
    /// Friction angle phi (rad).
    pub friction_angle: f64,
    /// The linear contact that acts in parallel and survives the bond.
    pub linear: LinearParams,
}

/// What every parallel bond of one material shares (an entry of `Materials::parallel_bond`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParallelBondMaterial {
    pub params: ParallelBondParams,
    /// Disc thickness t (m).
    pub thickness: f64,
    /// `tan(phi)`.
    pub tan_phi: f64,
}

impl ParallelBondMaterial {
    /// The entry for `p` at thickness `thickness` in `materials`, added if new.
    pub fn id(materials: &mut Materials, p: &ParallelBondParams, thickness: f64) -> MaterialId {
        let m = ParallelBondMaterial {
            params: *p,
            thickness,
            tan_phi: p.friction_angle.tan(),
        };
        intern(&mut materials.parallel_bond, m)
    }
}

/// State of one parallel bond. The cross-section constants are recomputed from `rb` and the
/// material when needed (a few multiplications are cheaper than loading them from memory):
/// `A = 2*Rb*t`, `I = (2/3)*Rb^3*t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParallelBond {
    /// Index into `Materials::parallel_bond`.
    pub material: MaterialId,
    pub bonded: bool,
    /// The linear contact in parallel: normal and shear stiffness (N/m) and shear force (N).
    /// Its reference overlap is `max(u0, 0)`: it starts stress free too (discs bonded while
    /// overlapping after genesis would otherwise push apart with their locked-in overlap).
    pub kn: f64,
    pub ks: f64,
    pub fs_linear: f64,
    /// Bond normal and shear stiffness per area kb_n, kb_s (Pa/m).
    pub kbn: f64,
    pub kbs: f64,
    /// Bond half-width Rb (m).
    pub rb: f64,
    /// Overlap and relative rotation at installation (the stress-free state).
    pub u0: f64,
    pub theta0: f64,
    /// Bond shear force (N).
    pub fs: f64,
}

/// The bond's cross-section terms, derived from `Rb` and the material.
struct Section {
    /// kb_n*A (N/m), kb_s*A (N/m), kb_n*I (N m/rad).
    kn_a: f64,
    ks_a: f64,
    kn_i: f64,
    /// Strengths as forces: `sigma_c*A` and `c*A` (N).
    tensile_force: f64,
    cohesion_force: f64,
}

impl ParallelBond {
    #[inline(always)]
    fn section(&self, m: &ParallelBondMaterial) -> Section {
        let (rb, t) = (self.rb, m.thickness);
        let area = 2.0 * rb * t;
        let inertia = 2.0 / 3.0 * rb * rb * rb * t;
        Section {
            kn_a: self.kbn * area,
            ks_a: self.kbs * area,
            kn_i: self.kbn * inertia,
            tensile_force: m.params.tensile * area,
            cohesion_force: m.params.cohesion * area,
        }
    }

    /// The linear part's reference overlap.
    #[inline(always)]
    pub fn u_ref(&self) -> f64 {
        self.u0.max(0.0)
    }
}

impl ParallelBond {
    /// Installs a bond between discs of radii `ri`, `rj` whose current overlap is `overlap0` and
    /// relative rotation `theta_rel0`; the bond is stress free in that state.
    pub fn install(
        materials: &mut Materials,
        p: &ParallelBondParams,
        ri: f64,
        rj: f64,
        thickness: f64,
        overlap0: f64,
        theta_rel0: f64,
    ) -> Self {
        let kbn = p.emod / (ri + rj);
        let kn = normal_stiffness(&p.linear, ri, rj, thickness);
        ParallelBond {
            material: ParallelBondMaterial::id(materials, p, thickness),
            bonded: true,
            kn,
            ks: kn / p.linear.kratio,
            fs_linear: 0.0,
            kbn,
            kbs: kbn / p.kratio,
            rb: p.radius_mult * ri.min(rj),
            u0: overlap0,
            theta0: theta_rel0,
            fs: 0.0,
        }
    }

    #[inline(always)]
    pub fn force(
        &mut self,
        k: &Kinematics,
        m: &ParallelBondMaterial,
        breaks: &mut BreakList,
    ) -> (ContactForce, bool) {
        let u_ref = self.u_ref();
        let (mut fnormal, mut fshear) = spring(
            self.kn,
            self.ks,
            m.params.linear.friction,
            &mut self.fs_linear,
            k.overlap - u_ref,
            k.dus,
        );
        let mut couple = 0.0;
        if self.bonded {
            let s = self.section(m);
            let fnb = s.kn_a * (k.overlap - self.u0);
            let fsb = self.fs - s.ks_a * k.dus;
            let mb = -s.kn_i * (k.theta_rel - self.theta0);
            // The stress criteria multiplied through by A (I = (2/3)*Rb^3*t, so Rb*A/I = 3/Rb).
            if -fnb + mb.abs() * (3.0 / self.rb) >= s.tensile_force {
                self.bonded = false;
                breaks.push(BreakMode::Tensile, 0);
            } else if fsb.abs() >= s.cohesion_force + fnb * m.tan_phi {
                self.bonded = false;
                breaks.push(BreakMode::Shear, 0);
            }
            if self.bonded {
                self.fs = fsb;
                fnormal += fnb;
                fshear += fsb;
                couple = mb;
            } else {
                self.fs = 0.0;
            }
        }
        (
            ContactForce::from_normal_shear(k, fnormal, fshear, couple),
            self.bonded || k.overlap > u_ref,
        )
    }

    pub fn stiffness(&self, m: &ParallelBondMaterial) -> Stiffness {
        let mut s = Stiffness {
            normal: self.kn,
            shear: self.ks,
            bending: 0.0,
            frame: None,
        };
        if self.bonded {
            let b = self.section(m);
            s.normal += b.kn_a;
            s.shear += b.ks_a;
            s.bending += b.kn_i;
        }
        s
    }
}
