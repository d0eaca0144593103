//! Output of world snapshots for inspection: VTK XML files for ParaView (`vtk`) and standalone
//! SVG failure pictures (`svg`).
//!
//! Nothing here changes a world; every writer takes `&World` and only reads its public state.
//! Lengths are written in metres in VTK files and in millimetres in SVG pictures.

pub mod svg;
pub mod vtk;

use crate::dem::{BreakEvent, BreakMode, ModelKind};

/// The four kinds of crack a failure picture distinguishes: failure mode crossed with where the
/// bond was (rock matrix or lamination plane).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CrackKind {
    TensileMatrix,
    ShearMatrix,
    TensileJoint,
    ShearJoint,
}

impl CrackKind {
    /// All kinds, in legend order.
    pub const ALL: [CrackKind; 4] = [
        CrackKind::TensileMatrix,
        CrackKind::ShearMatrix,
        CrackKind::TensileJoint,
        CrackKind::ShearJoint,
    ];

    /// The kind of one break event.
    pub fn of(event: &BreakEvent) -> CrackKind {
        match (event.mode, event.is_joint()) {
            (BreakMode::Tensile, false) => CrackKind::TensileMatrix,
            (BreakMode::Shear, false) => CrackKind::ShearMatrix,
            (BreakMode::Tensile, true) => CrackKind::TensileJoint,
            (BreakMode::Shear, true) => CrackKind::ShearJoint,
        }
    }

    /// Position in `ALL` (0..4).
    pub fn index(self) -> usize {
        match self {
            CrackKind::TensileMatrix => 0,
            CrackKind::ShearMatrix => 1,
            CrackKind::TensileJoint => 2,
            CrackKind::ShearJoint => 3,
        }
    }

    /// Human-readable name used in legends.
    pub fn label(self) -> &'static str {
        match self {
            CrackKind::TensileMatrix => "tensile, matrix",
            CrackKind::ShearMatrix => "shear, matrix",
            CrackKind::TensileJoint => "tensile, lamination",
            CrackKind::ShearJoint => "shear, lamination",
        }
    }
}

/// Number of break events of each kind, indexed by `CrackKind::index`.
pub fn crack_counts(breaks: &[BreakEvent]) -> [usize; 4] {
    let mut n = [0; 4];
    for b in breaks {
        n[CrackKind::of(b).index()] += 1;
    }
    n
}

/// Stable integer code of a contact model, as written to VTK files:
/// 0 linear, 1 parallel bond, 2 flat joint, 3 smooth joint.
pub fn model_code(kind: ModelKind) -> i32 {
    match kind {
        ModelKind::Linear => 0,
        ModelKind::ParallelBond => 1,
        ModelKind::FlatJoint => 2,
        ModelKind::SmoothJoint => 3,
    }
}

/// Escapes text for XML character data and attribute values.
pub(crate) fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Test helpers shared by the writers' tests: a small world and a minimal XML checker.
#[cfg(test)]
pub(crate) mod testutil {
    use crate::dem::models::{
        JointPlanes, LinearParams, ParallelBond, ParallelBondParams, SmoothJoint, SmoothJointParams,
    };
    use crate::dem::{BreakEvent, BreakMode, Law, ModelKind, NewContactRule, SimParams, World};

    /// Five discs (three in a row, two above) with four parallel bonds, one bonded smooth joint,
    /// one unbonded linear contact between discs that do not touch, and three break events
    /// (tensile matrix, shear matrix, shear joint).
    pub fn small_world() -> World {
        let lin = LinearParams {
            emod: 1e9,
            kratio: 1.5,
            friction: 0.5,
        };
        let pb = ParallelBondParams {
            emod: 1e9,
            kratio: 1.5,
            radius_mult: 1.0,
            tensile: 5e6,
            cohesion: 10e6,
            friction_angle: 0.5,
            linear: lin,
        };
        let sj = SmoothJointParams {
            kn: 20e9,
            ks: 7e9,
            radius_mult: 1.0,
            tensile: 1e5,
            cohesion: 1e5,
            friction_angle: 0.0,
            friction: 0.5,
            dilation: 0.0,
        };
        let mut w = World::new(0.02, SimParams::default(), NewContactRule::linear_only(lin));
        let r = 1.0e-3;
        let pos = [
            (0.0, 0.0),
            (2.0 * r, 0.0),
            (4.0 * r, 0.0),
            (r, 1.7320508075688772 * r),
            (3.2 * r, 1.7320508075688772 * r + 1e-7),
        ];
        for (k, &(x, y)) in pos.iter().enumerate() {
            w.add_particle(
                x + 0.123456789e-3,
                y - 0.5e-3,
                r * (1.0 + 0.01 * k as f64),
                2650.0,
            );
        }
        w.particles.vx[2] = 0.25;
        w.particles.vy[3] = -1.5e-3;
        w.particles.theta[4] = 0.125;
        let t = w.thickness;
        let bond = |w: &mut World, i: usize, j: usize| {
            let (_, _, overlap, th) = w.pair_geometry(i, j);
            let (ri, rj) = (w.particles.radius[i], w.particles.radius[j]);
            Law::ParallelBond(ParallelBond::install(
                &mut w.materials,
                &pb,
                ri,
                rj,
                t,
                overlap,
                th,
            ))
        };
        for &(i, j) in &[(0, 1), (1, 2), (0, 3), (1, 3)] {
            let law = bond(&mut w, i, j);
            w.add_contact(i as u32, j as u32, law, 0);
        }
        let planes = JointPlanes::at_angle(0.0, 1.0e-3, 0.5e-3);
        let p = &w.particles;
        let branch = [p.x[4] - p.x[2], p.y[4] - p.y[2]];
        let joint = SmoothJoint::new(
            &mut w.materials,
            &sj,
            p.radius[2],
            p.radius[4],
            t,
            branch,
            [planes.nx, planes.ny],
            0.0,
            true,
        );
        let linear =
            crate::dem::models::Linear::new(&mut w.materials, &lin, p.radius[3], p.radius[4], t);
        w.add_contact(2, 4, Law::SmoothJoint(joint), 2);
        w.add_contact(3, 4, Law::Linear(linear), 1);
        let ev = |step, x, y, mode, model, i, j, tag| BreakEvent {
            step,
            x,
            y,
            mode,
            model,
            i,
            j,
            element: 0,
            tag,
        };
        w.breaks.push(ev(
            10,
            1.0e-3,
            0.0,
            BreakMode::Tensile,
            ModelKind::ParallelBond,
            0,
            1,
            0,
        ));
        w.breaks.push(ev(
            25,
            2.5e-3,
            0.4e-3,
            BreakMode::Shear,
            ModelKind::ParallelBond,
            1,
            3,
            0,
        ));
        w.breaks.push(ev(
            31,
            3.5e-3,
            0.9e-3,
            BreakMode::Shear,
            ModelKind::SmoothJoint,
            2,
            4,
            2,
        ));
        w
    }

    /// Minimal well-formedness check: every start tag is closed by a matching end tag in the
    /// right order, self-closing tags are accepted, the prolog and comments are skipped, and
    /// there is exactly one root element. Returns the number of elements.
    pub fn check_balanced(xml: &str) -> Result<usize, String> {
        let mut stack: Vec<&str> = Vec::new();
        let mut rest = xml;
        let mut elements = 0;
        let mut roots = 0;
        while let Some(start) = rest.find('<') {
            let after = &rest[start..];
            if after.starts_with("<?") {
                let end = after
                    .find("?>")
                    .ok_or("unterminated processing instruction")?;
                rest = &after[end + 2..];
                continue;
            }
            if after.starts_with("<!--") {
                let end = after.find("-->").ok_or("unterminated comment")?;
                rest = &after[end + 3..];
                continue;
            }
            let end = after.find('>').ok_or("unterminated tag")?;
            let tag = &after[1..end];
            if tag.contains('<') {
                return Err(format!("'<' inside tag: {tag}"));
            }
            if let Some(name) = tag.strip_prefix('/') {
                let name = name.trim();
                match stack.pop() {
                    Some(open) if open == name => {}
                    other => return Err(format!("</{name}> closes {other:?}")),
                }
            } else {
                let name = tag
                    .trim_end_matches('/')
                    .split_whitespace()
                    .next()
                    .ok_or("empty tag")?;
                if stack.is_empty() {
                    roots += 1;
                }
                elements += 1;
                if !tag.ends_with('/') {
                    stack.push(name);
                }
            }
            rest = &after[end + 1..];
        }
        if !stack.is_empty() {
            return Err(format!("unclosed elements: {stack:?}"));
        }
        if roots != 1 {
            return Err(format!("{roots} root elements"));
        }
        Ok(elements)
    }
}
