//! Contact laws: one file per model, each citing the paper it implements.
//!
//! Conventions shared by every law (see `Kinematics`):
//! - the contact normal `n` points from particle `i` to particle `j`; the tangent is
//!   `t = (-n_y, n_x)` (n rotated by +90 degrees);
//! - normal forces are stored compression-positive inside the engine; bond *stresses* used for
//!   strength checks are tension-positive, as in Potyondy & Cundall (2004);
//! - the force returned is the force acting on `j`; `i` receives its negative. Moments are
//!   about each particle's own centre.

pub mod flat_joint;
pub mod linear;
pub mod parallel_bond;
pub mod smooth_joint;

pub use flat_joint::{FlatJoint, FlatJointMaterial, FlatJointParams, MAX_ELEMENTS};
pub use linear::{Linear, LinearMaterial, LinearParams};
pub use parallel_bond::{ParallelBond, ParallelBondMaterial, ParallelBondParams};
pub use smooth_joint::{JointPlanes, SmoothJoint, SmoothJointMaterial, SmoothJointParams};

use serde::{Deserialize, Serialize};

/// Index of a material in one of the tables of `Materials`.
pub type MaterialId = u16;

/// The constants that every contact of one material shares (parameters and what is derived
/// from them alone), one table per law. Contacts hold only their own state, the stiffnesses
/// that depend on their radii and the index of their material, which keeps the contact array
/// small enough to stay in cache. A world owns one `Materials`; laws are built against it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Materials {
    pub linear: Vec<LinearMaterial>,
    pub parallel_bond: Vec<ParallelBondMaterial>,
    pub flat_joint: Vec<FlatJointMaterial>,
    pub smooth_joint: Vec<SmoothJointMaterial>,
}

/// The index of `m` in `table`, appended if it is not there yet.
fn intern<T: PartialEq>(table: &mut Vec<T>, m: T) -> MaterialId {
    let k = match table.iter().position(|x| *x == m) {
        Some(k) => k,
        None => {
            table.push(m);
            table.len() - 1
        }
    };
    MaterialId::try_from(k).expect("more distinct contact materials than a MaterialId holds")
}

/// Relative geometry and motion of a contact pair over the current step.
#[derive(Clone, Copy, Debug, Default)]
pub struct Kinematics {
    /// Unit normal from i to j.
    pub nx: f64,
    pub ny: f64,
    /// Overlap `R_i + R_j - d` (m); negative when the discs are apart.
    pub overlap: f64,
    /// Distances from the centres of i and j to the contact point (m).
    pub di: f64,
    pub dj: f64,
    /// Displacement increment of j relative to i at the contact point over this step (m),
    /// including the rotational terms.
    pub dux: f64,
    pub duy: f64,
    /// Tangential part of that increment, `du . t` (m).
    pub dus: f64,
    /// Relative rotation `theta_j - theta_i` (rad), absolute since creation.
    pub theta_rel: f64,
}

impl Kinematics {
    #[inline(always)]
    pub fn tx(&self) -> f64 {
        -self.ny
    }
    #[inline(always)]
    pub fn ty(&self) -> f64 {
        self.nx
    }
}

/// Force on j (N) and moments on i and j (N m) from one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForce {
    pub fx: f64,
    pub fy: f64,
    pub mi: f64,
    pub mj: f64,
}

impl ContactForce {
    /// Assembles a contact force from a force on j in the global frame acting at the contact
    /// point, plus a couple `couple_j` on j (and `-couple_j` on i).
    #[inline(always)]
    pub fn at_contact_point(k: &Kinematics, fx: f64, fy: f64, couple_j: f64) -> Self {
        // Moment of the force about each centre: r x F with r = -dj*n for j, and
        // r = di*n for i acting with -F.
        let n_cross_f = k.nx * fy - k.ny * fx;
        ContactForce {
            fx,
            fy,
            mi: -k.di * n_cross_f - couple_j,
            mj: -k.dj * n_cross_f + couple_j,
        }
    }

    /// Same, from normal (compression-positive, along n) and shear (along t) components.
    #[inline(always)]
    pub fn from_normal_shear(k: &Kinematics, fnormal: f64, fshear: f64, couple_j: f64) -> Self {
        let fx = fnormal * k.nx + fshear * k.tx();
        let fy = fnormal * k.ny + fshear * k.ty();
        ContactForce {
            fx,
            fy,
            mi: -k.di * fshear - couple_j,
            mj: -k.dj * fshear + couple_j,
        }
    }
}

/// How a bond failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BreakMode {
    Tensile,
    Shear,
}

/// Which contact model a contact (or a broken bond) belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    Linear,
    ParallelBond,
    FlatJoint,
    SmoothJoint,
}

impl ModelKind {
    /// Matrix (rock between laminae) or joint (lamination plane).
    pub fn is_joint(self) -> bool {
        matches!(self, ModelKind::SmoothJoint)
    }
}

/// The bond breaks produced by one contact in one step (a flat joint can lose several
/// elements at once). Fixed capacity, no allocation in the contact loop.
#[derive(Clone, Copy, Debug, Default)]
pub struct BreakList {
    pub len: u8,
    pub items: [(Option<BreakMode>, u8); MAX_ELEMENTS],
}

impl BreakList {
    #[inline(always)]
    pub fn push(&mut self, mode: BreakMode, element: u8) {
        if (self.len as usize) < MAX_ELEMENTS {
            self.items[self.len as usize] = (Some(mode), element);
            self.len += 1;
        }
    }
    pub fn iter(&self) -> impl Iterator<Item = (BreakMode, u8)> + '_ {
        self.items[..self.len as usize]
            .iter()
            .filter_map(|&(m, e)| m.map(|m| (m, e)))
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Tangent stiffness of a contact, for the stable-timestep estimate.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stiffness {
    /// Normal stiffness (N/m).
    pub normal: f64,
    /// Shear stiffness (N/m).
    pub shear: f64,
    /// Rotational (bending) stiffness between the two discs (N m/rad).
    pub bending: f64,
    /// The unit normal of the frame the stiffnesses act in, when it is not the contact normal
    /// (a smooth joint acts in the joint plane's frame).
    pub frame: Option<[f64; 2]>,
}

/// Coulomb cap: limits `fs` to `mu*fn` (fn compression-positive). Returns the capped force.
#[inline(always)]
pub fn coulomb_cap(fs: f64, fn_comp: f64, mu: f64) -> f64 {
    let cap = mu * fn_comp.max(0.0);
    if fs > cap {
        cap
    } else if fs < -cap {
        -cap
    } else {
        fs
    }
}
