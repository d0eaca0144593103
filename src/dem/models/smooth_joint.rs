//! Smooth-joint contact: the lamination model of Mas Ivars et al. (2011).
//!
//! Source: D. Mas Ivars, M.E. Pierce, C. Darcel, J. Reyes-Montes, D.O. Potyondy, R.P. Young,
//! P.A. Cundall, "The synthetic rock mass approach for jointed rock mass modelling",
//! Int. J. Rock Mech. Min. Sci. 48 (2011) 219-244, section 2.2; PFC's smooth-joint model.
//!
//! The force acts in the frame of the joint plane, not of the particles: with `n_j` the joint
//! normal (oriented from i's side to j's side) and `t_j` the in-plane direction, the relative
//! displacement increment `du` at the contact is split into `du_n = -du . n_j` (closing
//! positive) and `du_s = du . t_j`. Then `Fn = kn*A*(un + u_dil)` with `un` the accumulated
//! closure since installation and `Fs -= ks*A*du_s`, with `A = 2*lambda*min(R1,R2)*t` and kn, ks
//! per area (Pa/m). Bonded: tension allowed, breaks in tension at `Fn <= -sigma_c*A`, in shear at
//! `|Fs| >= (c + (Fn/A)*tan(phi_b))*A`. Unbonded: no force unless closed, Coulomb slip
//! `|Fs| <= mu*Fn`; while slipping, the dilation angle psi adds closure
//! `excess/(ks*A)*tan(psi)` (the slip displacement times tan(psi)), raising the normal force.
//! No moment is transmitted across the joint (the force still has a lever arm about the centres).
//! Particles therefore slide along the plane instead of riding over each other's bumps.

use super::{
    intern, BreakList, BreakMode, ContactForce, Kinematics, MaterialId, Materials, Stiffness,
};
use serde::{Deserialize, Serialize};

/// Smooth-joint parameters (SI: Pa/m for stiffness, Pa, rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SmoothJointParams {
    /// Normal stiffness per area (Pa/m).
    pub kn: f64,
    /// Shear stiffness per area (Pa/m).
    pub ks: f64,
    /// Radius multiplier lambda of the joint cross-section.
    pub radius_mult: f64,
    /// Bond tensile strength (Pa).
    pub tensile: f64,
    /// Bond cohesion (Pa).
    pub cohesion: f64,
    /// Bond friction angle (rad).
    pub friction_angle: f64,
    /// Friction coefficient of the unbonded joint.
    pub friction: f64,
    /// Dilation angle (rad).
    pub dilation: f64,
}

/// A family of parallel planes `n . x = offset + k*spacing`, k integer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointPlanes {
    /// Unit normal of the planes.
    pub nx: f64,
    pub ny: f64,
    /// Spacing between planes (m).
    pub spacing: f64,
    /// Position of plane 0 along the normal (m).
    pub offset: f64,
}

impl JointPlanes {
    /// Planes whose trace makes `angle` (rad) with the x axis.
    pub fn at_angle(angle: f64, spacing: f64, offset: f64) -> Self {
        JointPlanes {
            nx: -angle.sin(),
            ny: angle.cos(),
            spacing,
            offset,
        }
    }

    /// Index of the layer (between two planes) that contains point (x, y).
    pub fn layer(&self, x: f64, y: f64) -> i64 {
        ((self.nx * x + self.ny * y - self.offset) / self.spacing).floor() as i64
    }

    /// Whether the segment from p to q crosses a plane of the family.
    pub fn crosses(&self, p: [f64; 2], q: [f64; 2]) -> bool {
        self.layer(p[0], p[1]) != self.layer(q[0], q[1])
    }
}

/// What every smooth joint of one material shares (an entry of `Materials::smooth_joint`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothJointMaterial {
    pub params: SmoothJointParams,
    /// `tan(phi_b)` and `tan(psi)`.
    pub tan_phi: f64,
    pub tan_psi: f64,
}

impl SmoothJointMaterial {
    /// The entry for `p` in `materials`, added if new.
    pub fn id(materials: &mut Materials, p: &SmoothJointParams) -> MaterialId {
        let m = SmoothJointMaterial {
            params: *p,
            tan_phi: p.friction_angle.tan(),
            tan_psi: p.dilation.tan(),
        };
        intern(&mut materials.smooth_joint, m)
    }
}

/// State of one smooth joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothJoint {
    /// Index into `Materials::smooth_joint`.
    pub material: MaterialId,
    pub bonded: bool,
    /// Joint normal, oriented from i's side to j's side.
    pub nx: f64,
    pub ny: f64,
    /// kn*A and ks*A (N/m), A (m^2).
    pub kn_a: f64,
    pub ks_a: f64,
    pub area: f64,
    /// Accumulated closure along the joint normal (m), and closure added by dilation.
    pub un: f64,
    pub udil: f64,
    /// Shear force along the joint tangent (N).
    pub fs: f64,
}

impl SmoothJoint {
    /// A joint between discs whose centres are `branch` = x_j - x_i apart, with plane normal
    /// (`nx`, `ny`), current closure along the joint normal `un0` (0 for a bonded joint installed
    /// stress free). The normal is flipped to point from i's side to j's side.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        materials: &mut Materials,
        p: &SmoothJointParams,
        ri: f64,
        rj: f64,
        thickness: f64,
        branch: [f64; 2],
        plane_normal: [f64; 2],
        un0: f64,
        bonded: bool,
    ) -> Self {
        let s = if branch[0] * plane_normal[0] + branch[1] * plane_normal[1] >= 0.0 {
            1.0
        } else {
            -1.0
        };
        let area = 2.0 * p.radius_mult * ri.min(rj) * thickness;
        SmoothJoint {
            material: SmoothJointMaterial::id(materials, p),
            bonded,
            nx: s * plane_normal[0],
            ny: s * plane_normal[1],
            kn_a: p.kn * area,
            ks_a: p.ks * area,
            area,
            un: un0,
            udil: 0.0,
            fs: 0.0,
        }
    }

    /// The closure along the joint normal of two touching-or-not discs: the particle overlap
    /// projected on the joint normal (negative when apart).
    pub fn projected_overlap(overlap: f64, contact_n: [f64; 2], plane_normal: [f64; 2]) -> f64 {
        overlap * (contact_n[0] * plane_normal[0] + contact_n[1] * plane_normal[1]).abs()
    }

    #[inline(always)]
    pub fn force(
        &mut self,
        k: &Kinematics,
        m: &SmoothJointMaterial,
        breaks: &mut BreakList,
    ) -> (ContactForce, bool) {
        let p = &m.params;
        let (tx, ty) = (-self.ny, self.nx);
        self.un -= k.dux * self.nx + k.duy * self.ny;
        let dus = k.dux * tx + k.duy * ty;
        let mut fs = self.fs - self.ks_a * dus;
        let mut fnormal = 0.0;
        if self.bonded {
            fnormal = self.kn_a * self.un;
            if -fnormal >= p.tensile * self.area {
                self.bonded = false;
                breaks.push(BreakMode::Tensile, 0);
            } else if fs.abs() >= p.cohesion * self.area + fnormal * m.tan_phi {
                self.bonded = false;
                breaks.push(BreakMode::Shear, 0);
            }
        }
        let active;
        if self.bonded {
            active = true;
        } else {
            fnormal = self.kn_a * (self.un + self.udil).max(0.0);
            if fnormal <= 0.0 {
                fs = 0.0;
                active = false;
            } else {
                let cap = p.friction * fnormal;
                if fs.abs() > cap {
                    let excess = fs.abs() - cap;
                    fs = cap * fs.signum();
                    self.udil += excess / self.ks_a * m.tan_psi;
                    fnormal = self.kn_a * (self.un + self.udil).max(0.0);
                }
                active = true;
            }
        }
        self.fs = fs;
        let fx = fnormal * self.nx + fs * tx;
        let fy = fnormal * self.ny + fs * ty;
        (ContactForce::at_contact_point(k, fx, fy, 0.0), active)
    }

    pub fn stiffness(&self) -> Stiffness {
        Stiffness {
            normal: self.kn_a,
            shear: self.ks_a,
            bending: 0.0,
            frame: Some([self.nx, self.ny]),
        }
    }
}
