//! Contacts between two discs: the pair, the law that acts on it and its history.

use super::models::{
    BreakList, ContactForce, FlatJoint, JointPlanes, Kinematics, Linear, LinearParams, Materials,
    ModelKind, ParallelBond, SmoothJoint, SmoothJointParams, Stiffness,
};
use serde::{Deserialize, Serialize};

/// The law acting on a contact, with its state. Enum dispatch keeps the contact loop free of
/// indirection; every variant is `Copy` and lives inline in the contact array. The constants of
/// each variant's material are in the world's `Materials`, at the variant's `material` index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    Linear(Linear),
    ParallelBond(ParallelBond),
    FlatJoint(FlatJoint),
    SmoothJoint(SmoothJoint),
}

impl Law {
    /// Evaluates the law for this step, updating its history. Returns the force and whether the
    /// contact is active (bonded or carrying load).
    #[inline(always)]
    pub fn force(
        &mut self,
        k: &Kinematics,
        materials: &Materials,
        breaks: &mut BreakList,
    ) -> (ContactForce, bool) {
        match self {
            Law::Linear(l) => l.force(k, &materials.linear[l.material as usize]),
            Law::ParallelBond(b) => {
                b.force(k, &materials.parallel_bond[b.material as usize], breaks)
            }
            Law::FlatJoint(f) => f.force(k, &materials.flat_joint[f.material as usize], breaks),
            Law::SmoothJoint(s) => s.force(k, &materials.smooth_joint[s.material as usize], breaks),
        }
    }

    pub fn kind(&self) -> ModelKind {
        match self {
            Law::Linear(_) => ModelKind::Linear,
            Law::ParallelBond(_) => ModelKind::ParallelBond,
            Law::FlatJoint(_) => ModelKind::FlatJoint,
            Law::SmoothJoint(_) => ModelKind::SmoothJoint,
        }
    }

    /// Whether any bond (or bonded element) remains.
    pub fn is_bonded(&self) -> bool {
        match self {
            Law::Linear(_) => false,
            Law::ParallelBond(b) => b.bonded,
            Law::FlatJoint(f) => f.bonded != 0,
            Law::SmoothJoint(s) => s.bonded,
        }
    }

    pub fn stiffness(&self, materials: &Materials) -> Stiffness {
        match self {
            Law::Linear(l) => l.stiffness(),
            Law::ParallelBond(b) => b.stiffness(&materials.parallel_bond[b.material as usize]),
            Law::FlatJoint(f) => f.stiffness(&materials.flat_joint[f.material as usize]),
            Law::SmoothJoint(s) => s.stiffness(),
        }
    }
}

/// A contact between discs `i < j`. `tag` is a user label (e.g. the lamina material index).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    pub i: u32,
    pub j: u32,
    pub tag: u16,
    pub law: Law,
}

/// What a contact that forms during a run (between discs not bonded to each other) becomes:
/// a linear frictional contact, or an unbonded smooth joint if the pair straddles a lamination
/// plane (the plane is still there after its bonds broke).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NewContactRule {
    pub linear: LinearParams,
    pub joints: Option<(JointPlanes, SmoothJointParams)>,
}

impl NewContactRule {
    pub fn linear_only(linear: LinearParams) -> Self {
        NewContactRule {
            linear,
            joints: None,
        }
    }

    /// Creates the law for a new pair with centres `pi`, `pj`, radii `ri`, `rj`.
    pub fn create(
        &self,
        materials: &mut Materials,
        pi: [f64; 2],
        pj: [f64; 2],
        ri: f64,
        rj: f64,
        thickness: f64,
    ) -> Law {
        if let Some((planes, sj)) = &self.joints {
            if planes.crosses(pi, pj) {
                let branch = [pj[0] - pi[0], pj[1] - pi[1]];
                let d = (branch[0] * branch[0] + branch[1] * branch[1]).sqrt();
                let n = if d > 0.0 {
                    [branch[0] / d, branch[1] / d]
                } else {
                    [planes.nx, planes.ny]
                };
                let un0 = SmoothJoint::projected_overlap(ri + rj - d, n, [planes.nx, planes.ny]);
                return Law::SmoothJoint(SmoothJoint::new(
                    materials,
                    sj,
                    ri,
                    rj,
                    thickness,
                    branch,
                    [planes.nx, planes.ny],
                    un0,
                    false,
                ));
            }
        }
        Law::Linear(Linear::new(materials, &self.linear, ri, rj, thickness))
    }
}
