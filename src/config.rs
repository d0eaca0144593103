//! `pipeline.toml`: the raw schema (units in the field names, as a user writes them) and its
//! validated, SI form (`Study`). Unknown fields are errors; every conversion to SI happens here.

use crate::dem::models::{FlatJointParams, LinearParams, ParallelBondParams, SmoothJointParams};
use crate::dem::SimParams;
use crate::lab::{PointLoadParams, UcsParams};
use crate::specimen::{GenesisParams, Lamination, MatrixModel};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read config {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("config {path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("config {path}: {field}: {message}")]
    Invalid {
        path: PathBuf,
        field: String,
        message: String,
    },
}

/// The file as written. Lengths in mm, stresses in MPa, moduli in GPa, angles in degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// Master seed: every random choice of the study derives from it.
    pub seed: u64,
    pub lab: RawLab,
    pub specimen: RawSpecimen,
    pub matrix: RawMatrix,
    /// Matrix of every other lamina, if the laminae alternate (siltstone/mudstone).
    #[serde(default)]
    pub alternate_matrix: Option<RawMatrix>,
    pub lamination: RawLamination,
    pub ucs_test: RawUcs,
    pub point_load_test: RawPointLoad,
    #[serde(default)]
    pub engine: RawEngine,
    #[serde(default)]
    pub report: RawReport,
    /// Calibration settings; absent = off.
    #[serde(default)]
    pub calibration: Option<crate::calibrate::RawCalibration>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLab {
    /// Folder of the lab CSV files, relative to the config file.
    pub data_dir: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpecimen {
    pub thickness_mm: f64,
    pub rmin_mm: f64,
    pub radius_ratio: f64,
    pub porosity: f64,
    pub isotropic_stress_mpa: f64,
    /// Contact modulus of the unbonded packing during genesis. Genesis is geometric (the bonds
    /// are installed stress free), so this only sets how the packing settles; keeping it apart
    /// from the matrix modulus means a calibration that changes the matrix reuses the same
    /// packings.
    #[serde(default = "default_genesis_emod")]
    pub genesis_emod_gpa: f64,
    pub bond_gap_ratio: f64,
    pub density_kg_m3: f64,
    pub ucs_width_mm: f64,
    pub ucs_height_mm: f64,
    pub pl_width_mm: f64,
    pub pl_height_mm: f64,
    /// Smallest disc radius of the point-load blocks (omit: `rmin_mm`, the UCS specimens'). The
    /// block is loaded through two 5 mm tips, each seated on one or two discs at 0.7 mm; its
    /// failure force converges at finer discs than the UCS does (docs/NOTEBOOK.md, resolution).
    #[serde(default)]
    pub pl_rmin_mm: Option<f64>,
    /// Folder for cached packings, relative to the config file.
    #[serde(default = "default_cache")]
    pub cache_dir: String,
}

fn default_genesis_emod() -> f64 {
    0.6
}

fn default_cache() -> String {
    "cache".into()
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMatrix {
    /// "flat_joint" or "parallel_bond".
    pub model: String,
    pub emod_gpa: f64,
    /// Normal-to-shear stiffness ratio kn/ks.
    pub kratio: f64,
    pub friction: f64,
    pub tensile_mpa: f64,
    pub cohesion_mpa: f64,
    pub friction_angle_deg: f64,
    #[serde(default = "one")]
    pub radius_mult: f64,
    /// Flat-joint elements per interface.
    #[serde(default = "two")]
    pub elements: u8,
    /// The smallest disc radius (mm) the strengths are stated at. When set, a specimen whose
    /// smallest radius is `rmin` gets its tensile strength and cohesion times
    /// `(strength_rmin_mm / rmin)^q`, q = `strength_size_exponent`. Unset (the default, PFC's
    /// convention): the strengths as stated at every disc size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strength_rmin_mm: Option<f64>,
    /// The exponent q of that scaling, in [0, 1]; only with `strength_rmin_mm`. Unset: 0.5, the
    /// square root that keeps a bonded-particle model's fracture toughness (bond strength times
    /// the square root of the disc size; Potyondy & Cundall 2004). A smaller q keeps a measured
    /// macroscopic strength instead: a matrix whose UCS goes as rmin^b at fixed bond strengths
    /// (and in proportion to them) holds its UCS with q = b.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strength_size_exponent: Option<f64>,
    /// The matrix's strength fabric: the tensile strength and cohesion of a bond whose normal
    /// lies across the laminae (the bonds a parting along a lamina opens) over those of a bond
    /// along them. A bond whose normal makes the angle theta with the laminae's normal gets
    /// `1 - (1 - ratio) cos^2 theta` times the stated strengths
    /// ([`crate::specimen::lamination::fabric_factor`]). The fabric is the lamination's: with
    /// the lamination off the matrix is isotropic. Unset (the default): isotropic strengths.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub across_strength_ratio: Option<f64>,
}

fn one() -> f64 {
    1.0
}
fn two() -> u8 {
    2
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLamination {
    pub enabled: bool,
    pub spacing_mm: f64,
    #[serde(default)]
    pub offset_mm: f64,
    /// Each specimen's planes at a position drawn from its seed (uniform over one spacing);
    /// `offset_mm` is then not used.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub random_offset: bool,
    pub kn_gpa_per_m: f64,
    pub ks_gpa_per_m: f64,
    pub tensile_mpa: f64,
    pub cohesion_mpa: f64,
    pub friction: f64,
    #[serde(default)]
    pub friction_angle_deg: f64,
    #[serde(default)]
    pub dilation_deg: f64,
    #[serde(default = "one")]
    pub radius_mult: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawUcs {
    pub platen_speed_m_s: f64,
    pub ramp_steps: u64,
    pub record_every: u64,
    pub stop_drop: f64,
    /// The drop must hold until the strain is (1 + this) times the strain at the peak.
    #[serde(default = "default_margin")]
    pub post_peak_margin: f64,
    pub max_strain: f64,
    #[serde(default)]
    pub platen_friction: f64,
    /// Stepped loading: relax to this mean unbalanced force ratio after every recorded
    /// increment (omit for continuous loading).
    #[serde(default)]
    pub equilibrium_ratio: Option<f64>,
    #[serde(default = "default_relax")]
    pub max_relax_steps: u64,
    /// Crack-paced loading: after a bond breaks the platens stop until none has broken for
    /// this long (microseconds); omit for continuous loading.
    #[serde(default)]
    pub pause_quiet_us: Option<f64>,
}

/// Crack-paced loading from its quiet time in microseconds.
fn pause(quiet_us: Option<f64>) -> Option<crate::lab::Pause> {
    quiet_us.map(|q| crate::lab::Pause {
        quiet: q * 1e-6,
        max_steps: crate::lab::MAX_PAUSED_STEPS,
    })
}

fn default_post_peak_closure() -> f64 {
    0.2
}

fn default_margin() -> f64 {
    0.25
}

fn default_relax() -> u64 {
    5000
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPointLoad {
    pub tip_radius_mm: f64,
    pub cone_half_angle_deg: f64,
    pub speed_m_s: f64,
    pub ramp_steps: u64,
    pub record_every: u64,
    pub stop_drop: f64,
    #[serde(default = "default_margin")]
    pub post_peak_margin: f64,
    /// ... and at least this much closure (mm) past the peak's (seated loaders start in
    /// contact, so a relative margin alone is a few microns after a first-contact peak).
    #[serde(default = "default_post_peak_closure")]
    pub post_peak_closure_mm: f64,
    pub max_closure_mm: f64,
    #[serde(default)]
    pub loader_friction: f64,
    #[serde(default)]
    pub equilibrium_ratio: Option<f64>,
    #[serde(default = "default_relax")]
    pub max_relax_steps: u64,
    /// ISRM: a test whose fracture does not run through both loading points is invalid, and
    /// the lab discards it and tests another lump. A simulated test that ends invalid is
    /// repeated on another packing (a seed derived from its own), at most this many times;
    /// the rejected attempts are recorded with the result. 0: every test is kept as it ends.
    #[serde(default)]
    pub invalid_retests: u32,
    /// Crack-paced loading: after a bond breaks the loaders stop until none has broken for
    /// this long (microseconds); omit for continuous loading.
    #[serde(default)]
    pub pause_quiet_us: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEngine {
    pub damping: f64,
    pub dt_safety: f64,
    pub density_scale: f64,
}

impl Default for RawEngine {
    fn default() -> Self {
        let s = SimParams::default();
        RawEngine {
            damping: s.damping,
            dt_safety: s.dt_safety,
            density_scale: s.density_scale,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawReport {
    pub out_dir: String,
    /// Numerical-convergence studies (`sweep --out`, JSON lines) the report states.
    #[serde(default = "default_studies_dir")]
    pub studies_dir: String,
}

fn default_studies_dir() -> String {
    "studies".into()
}

impl Default for RawReport {
    fn default() -> Self {
        RawReport {
            out_dir: "reports".into(),
            studies_dir: default_studies_dir(),
        }
    }
}

/// Matrix strengths stated at one disc size and scaled to others (`strength_rmin_mm`,
/// `strength_size_exponent`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StrengthScaling {
    /// The smallest disc radius (m) the strengths are stated at.
    pub rmin: f64,
    /// q: a specimen of smallest radius r gets the strengths times `(rmin / r)^q`.
    pub exponent: f64,
}

impl StrengthScaling {
    /// The exponent when `strength_size_exponent` is unset: the toughness-keeping square root.
    pub const SQUARE_ROOT: f64 = 0.5;

    /// The factor on the stated strengths of a specimen whose smallest radius is `rmin` (m).
    pub fn factor_at(self, rmin: f64) -> f64 {
        let ratio = self.rmin / rmin;
        if self.exponent == Self::SQUARE_ROOT {
            // The square root as before the exponent existed, to the bit (powf may differ
            // in the last place), so the studies run with it reproduce.
            ratio.sqrt()
        } else {
            ratio.powf(self.exponent)
        }
    }
}

/// The validated study, in SI units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Study {
    pub seed: u64,
    /// SHA-256 of the config file's bytes (of both files, with a calibration applied).
    pub config_sha256: String,
    /// SHA-256 of what defines a simulation: the specimen, the contact models, the tests and
    /// the engine, as parsed ([`model_sha256`]). Unlike `config_sha256` it does not change
    /// with a comment, a path, the report or calibration settings, or the search record of a
    /// calibration file, so a study of the same model is recognised as one.
    pub model_sha256: String,
    pub config_path: PathBuf,
    pub lab_dir: PathBuf,
    pub cache_dir: PathBuf,
    pub out_dir: PathBuf,
    pub studies_dir: PathBuf,
    pub thickness: f64,
    pub rmin: f64,
    /// Smallest disc radius of the point-load blocks (m): `specimen.pl_rmin_mm`, else `rmin`.
    pub pl_rmin: f64,
    pub radius_ratio: f64,
    pub porosity: f64,
    pub isotropic_stress: f64,
    pub genesis_emod: f64,
    pub bond_gap_ratio: f64,
    pub density: f64,
    pub ucs_size: [f64; 2],
    pub pl_size: [f64; 2],
    pub matrix: MatrixModel,
    pub alternate: Option<MatrixModel>,
    /// The smallest radius (m) the matrix strengths are stated at and the exponent they scale
    /// with, and the alternate matrix's (`strength_rmin_mm`, `strength_size_exponent`;
    /// [`Study::matrices_at`]).
    pub strength_scaling: [Option<StrengthScaling>; 2],
    /// The across-laminae strength ratio of the matrix and of the alternate matrix
    /// (`across_strength_ratio`; 1 where unset). The bonding applies it only with a
    /// lamination, whose planes orient it.
    pub fabric: [f64; 2],
    /// Lamination without its angle (set per test orientation); None when disabled.
    pub lamination: Option<Lamination>,
    pub ucs: UcsParams,
    pub point_load: PointLoadParams,
    pub sim: SimParams,
    /// The timestep safety factor of the loading test alone, where it differs from
    /// `sim.dt_safety` (which the genesis, bonding and settling keep, so the specimen is the
    /// same): the knob of a timestep-convergence sweep (`sweep --param dt_safety`), never set
    /// from `pipeline.toml`.
    pub test_dt_safety: Option<f64>,
    pub raw: RawConfig,
}

impl Study {
    pub fn load(path: &Path) -> Result<Study, ConfigError> {
        let bytes = std::fs::read(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let text = String::from_utf8_lossy(&bytes);
        let raw: RawConfig = toml::from_str(&text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let sha = format!("{:x}", Sha256::digest(&bytes));
        Study::from_raw(raw, path, sha)
    }

    pub fn from_raw(raw: RawConfig, path: &Path, sha: String) -> Result<Study, ConfigError> {
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let bad = |field: &str, message: &str| ConfigError::Invalid {
            path: path.to_path_buf(),
            field: field.to_string(),
            message: message.to_string(),
        };
        let positive = |field: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(v)
            } else {
                Err(bad(field, &format!("must be a positive number, got {v}")))
            }
        };
        let s = &raw.specimen;
        positive("specimen.thickness_mm", s.thickness_mm)?;
        positive("specimen.rmin_mm", s.rmin_mm)?;
        let pl_rmin_mm = positive("specimen.pl_rmin_mm", s.pl_rmin_mm.unwrap_or(s.rmin_mm))?;
        positive("specimen.isotropic_stress_mpa", s.isotropic_stress_mpa)?;
        positive("specimen.genesis_emod_gpa", s.genesis_emod_gpa)?;
        positive("specimen.density_kg_m3", s.density_kg_m3)?;
        positive("specimen.bond_gap_ratio", s.bond_gap_ratio)?;
        for (f, v) in [
            ("specimen.ucs_width_mm", s.ucs_width_mm),
            ("specimen.ucs_height_mm", s.ucs_height_mm),
            ("specimen.pl_width_mm", s.pl_width_mm),
            ("specimen.pl_height_mm", s.pl_height_mm),
        ] {
            positive(f, v)?;
        }
        if s.radius_ratio < 1.0 {
            return Err(bad("specimen.radius_ratio", "must be >= 1"));
        }
        if !(s.porosity > 0.05 && s.porosity < 0.5) {
            return Err(bad(
                "specimen.porosity",
                "must be between 0.05 and 0.5 (2D)",
            ));
        }
        let matrix = matrix_model(&raw.matrix, "matrix", &bad)?;
        let alternate = match &raw.alternate_matrix {
            Some(m) => Some(matrix_model(m, "alternate_matrix", &bad)?),
            None => None,
        };
        // Validated with the rest of each matrix (`matrix_model`).
        let matrices = [Some(&raw.matrix), raw.alternate_matrix.as_ref()];
        let strength_scaling = matrices.map(|m| {
            m.and_then(|m| {
                m.strength_rmin_mm.map(|mm| StrengthScaling {
                    rmin: mm * 1e-3,
                    exponent: m
                        .strength_size_exponent
                        .unwrap_or(StrengthScaling::SQUARE_ROOT),
                })
            })
        });
        let fabric = matrices.map(|m| m.and_then(|m| m.across_strength_ratio).unwrap_or(1.0));
        let l = &raw.lamination;
        let lamination = if l.enabled {
            positive("lamination.spacing_mm", l.spacing_mm)?;
            positive("lamination.kn_gpa_per_m", l.kn_gpa_per_m)?;
            positive("lamination.ks_gpa_per_m", l.ks_gpa_per_m)?;
            Some(Lamination {
                spacing: l.spacing_mm * 1e-3,
                angle_to_load: 0.0,
                offset: l.offset_mm * 1e-3,
                random_offset: l.random_offset,
                joint: SmoothJointParams {
                    kn: l.kn_gpa_per_m * 1e9,
                    ks: l.ks_gpa_per_m * 1e9,
                    radius_mult: l.radius_mult,
                    tensile: l.tensile_mpa * 1e6,
                    cohesion: l.cohesion_mpa * 1e6,
                    friction_angle: l.friction_angle_deg.to_radians(),
                    friction: l.friction,
                    dilation: l.dilation_deg.to_radians(),
                },
            })
        } else {
            None
        };
        let emod = match matrix {
            MatrixModel::FlatJoint(f) => f.emod,
            MatrixModel::ParallelBond(p) => p.emod,
        };
        let u = &raw.ucs_test;
        positive("ucs_test.platen_speed_m_s", u.platen_speed_m_s)?;
        positive("ucs_test.max_strain", u.max_strain)?;
        if !(u.stop_drop > 0.0 && u.stop_drop < 1.0) {
            return Err(bad("ucs_test.stop_drop", "must be in (0, 1)"));
        }
        if u.record_every == 0 {
            return Err(bad("ucs_test.record_every", "must be at least 1"));
        }
        let pl = &raw.point_load_test;
        positive("point_load_test.tip_radius_mm", pl.tip_radius_mm)?;
        positive("point_load_test.speed_m_s", pl.speed_m_s)?;
        positive("point_load_test.max_closure_mm", pl.max_closure_mm)?;
        if !(pl.stop_drop > 0.0 && pl.stop_drop < 1.0) {
            return Err(bad("point_load_test.stop_drop", "must be in (0, 1)"));
        }
        for (f, v) in [
            ("ucs_test.pause_quiet_us", u.pause_quiet_us),
            ("point_load_test.pause_quiet_us", pl.pause_quiet_us),
        ] {
            if let Some(q) = v {
                positive(f, q)?;
            }
        }
        if pl.record_every == 0 {
            return Err(bad("point_load_test.record_every", "must be at least 1"));
        }
        let e = &raw.engine;
        if !(e.damping >= 0.0 && e.damping < 1.0) {
            return Err(bad("engine.damping", "must be in [0, 1)"));
        }
        if !(e.dt_safety > 0.0 && e.dt_safety < 1.0) {
            return Err(bad("engine.dt_safety", "must be in (0, 1)"));
        }
        positive("engine.density_scale", e.density_scale)?;
        Ok(Study {
            seed: raw.seed,
            config_sha256: sha,
            model_sha256: model_sha256(&raw),
            config_path: path.to_path_buf(),
            lab_dir: base.join(&raw.lab.data_dir),
            cache_dir: base.join(&s.cache_dir),
            out_dir: base.join(&raw.report.out_dir),
            studies_dir: base.join(&raw.report.studies_dir),
            thickness: s.thickness_mm * 1e-3,
            rmin: s.rmin_mm * 1e-3,
            pl_rmin: pl_rmin_mm * 1e-3,
            radius_ratio: s.radius_ratio,
            porosity: s.porosity,
            isotropic_stress: s.isotropic_stress_mpa * 1e6,
            genesis_emod: s.genesis_emod_gpa * 1e9,
            bond_gap_ratio: s.bond_gap_ratio,
            density: s.density_kg_m3,
            ucs_size: [s.ucs_width_mm * 1e-3, s.ucs_height_mm * 1e-3],
            pl_size: [s.pl_width_mm * 1e-3, s.pl_height_mm * 1e-3],
            matrix,
            alternate,
            strength_scaling,
            fabric,
            lamination,
            ucs: UcsParams {
                platen_speed: u.platen_speed_m_s,
                ramp_steps: u.ramp_steps,
                record_every: u.record_every,
                stop_drop: u.stop_drop,
                post_peak_margin: u.post_peak_margin,
                max_strain: u.max_strain,
                platen_emod: emod,
                platen_friction: u.platen_friction,
                equilibrium_ratio: u.equilibrium_ratio,
                max_relax_steps: u.max_relax_steps,
                pause: pause(u.pause_quiet_us),
            },
            point_load: PointLoadParams {
                tip_radius: pl.tip_radius_mm * 1e-3,
                half_angle: pl.cone_half_angle_deg.to_radians(),
                speed: pl.speed_m_s,
                ramp_steps: pl.ramp_steps,
                record_every: pl.record_every,
                stop_drop: pl.stop_drop,
                post_peak_margin: pl.post_peak_margin,
                post_peak_closure: pl.post_peak_closure_mm * 1e-3,
                max_closure: pl.max_closure_mm * 1e-3,
                loader_emod: emod,
                loader_friction: pl.loader_friction,
                equilibrium_ratio: pl.equilibrium_ratio,
                max_relax_steps: pl.max_relax_steps,
                pause: pause(pl.pause_quiet_us),
            },
            sim: SimParams {
                damping: e.damping,
                dt_safety: e.dt_safety,
                density_scale: e.density_scale,
                ..SimParams::default()
            },
            test_dt_safety: None,
            raw,
        })
    }

    /// The study a test's specimens are built from: this one, with the point-load blocks'
    /// own disc size (`pl_rmin`) for a point-load test.
    pub fn for_test(&self, test: crate::simulate::TestKind) -> std::borrow::Cow<'_, Study> {
        match test {
            crate::simulate::TestKind::PointLoad if self.pl_rmin != self.rmin => {
                std::borrow::Cow::Owned(Study {
                    rmin: self.pl_rmin,
                    ..self.clone()
                })
            }
            _ => std::borrow::Cow::Borrowed(self),
        }
    }

    /// The matrix and alternate matrix of a specimen whose smallest disc radius is `rmin` (m):
    /// the stated ones, with the strengths of each that states a `strength_rmin_mm` times
    /// `(strength_rmin / rmin)^q` (exactly the stated ones at that radius).
    pub fn matrices_at(&self, rmin: f64) -> (MatrixModel, Option<MatrixModel>) {
        let at = |m: MatrixModel, stated: Option<StrengthScaling>| match stated {
            Some(s) if s.rmin != rmin => m.with_strengths_scaled(s.factor_at(rmin)),
            _ => m,
        };
        (
            at(self.matrix, self.strength_scaling[0]),
            self.alternate.map(|m| at(m, self.strength_scaling[1])),
        )
    }

    /// Genesis parameters for a specimen of `size` (m) with its own `seed`.
    pub fn genesis(&self, size: [f64; 2], seed: u64) -> GenesisParams {
        GenesisParams {
            width: size[0],
            height: size[1],
            thickness: self.thickness,
            rmin: self.rmin,
            radius_ratio: self.radius_ratio,
            porosity: self.porosity,
            density: self.density,
            emod: self.genesis_emod,
            kratio: 1.5,
            isotropic_stress: self.isotropic_stress,
            bond_gap_ratio: self.bond_gap_ratio,
            seed,
        }
    }

    pub fn matrix_emod_kratio(&self) -> (f64, f64) {
        match self.matrix {
            MatrixModel::FlatJoint(f) => (f.emod, f.kratio),
            MatrixModel::ParallelBond(p) => (p.emod, p.kratio),
        }
    }
}

fn matrix_model(
    m: &RawMatrix,
    section: &str,
    bad: &dyn Fn(&str, &str) -> ConfigError,
) -> Result<MatrixModel, ConfigError> {
    let f = |name: &str| format!("{section}.{name}");
    for (name, v) in [
        ("emod_gpa", m.emod_gpa),
        ("kratio", m.kratio),
        ("tensile_mpa", m.tensile_mpa),
        ("cohesion_mpa", m.cohesion_mpa),
        ("radius_mult", m.radius_mult),
    ]
    .into_iter()
    .chain(m.strength_rmin_mm.map(|r| ("strength_rmin_mm", r)))
    .chain(
        m.across_strength_ratio
            .map(|r| ("across_strength_ratio", r)),
    ) {
        if !(v > 0.0 && v.is_finite()) {
            return Err(bad(
                &f(name),
                &format!("must be a positive number, got {v}"),
            ));
        }
    }
    if let Some(q) = m.strength_size_exponent {
        if m.strength_rmin_mm.is_none() {
            return Err(bad(
                &f("strength_size_exponent"),
                "needs strength_rmin_mm, the disc size the strengths are stated at",
            ));
        }
        if !(0.0..=1.0).contains(&q) {
            return Err(bad(
                &f("strength_size_exponent"),
                &format!("must be between 0 and 1, got {q}"),
            ));
        }
    }
    if !(m.friction >= 0.0) {
        return Err(bad(&f("friction"), "must be >= 0"));
    }
    if !(0.0..90.0).contains(&m.friction_angle_deg) {
        return Err(bad(&f("friction_angle_deg"), "must be in [0, 90)"));
    }
    let fj = FlatJointParams {
        emod: m.emod_gpa * 1e9,
        kratio: m.kratio,
        radius_mult: m.radius_mult,
        elements: m.elements,
        tensile: m.tensile_mpa * 1e6,
        cohesion: m.cohesion_mpa * 1e6,
        friction_angle: m.friction_angle_deg.to_radians(),
        friction: m.friction,
    };
    match m.model.as_str() {
        "flat_joint" => {
            if !(1..=crate::dem::models::MAX_ELEMENTS as u8).contains(&m.elements) {
                return Err(bad(&f("elements"), "must be between 1 and 4"));
            }
            Ok(MatrixModel::FlatJoint(fj))
        }
        "parallel_bond" => Ok(MatrixModel::ParallelBond(ParallelBondParams {
            emod: fj.emod,
            kratio: fj.kratio,
            radius_mult: fj.radius_mult,
            tensile: fj.tensile,
            cohesion: fj.cohesion,
            friction_angle: fj.friction_angle,
            linear: LinearParams {
                emod: fj.emod,
                kratio: fj.kratio,
                friction: fj.friction,
            },
        })),
        other => Err(bad(
            &f("model"),
            &format!("unknown model '{other}' (flat_joint or parallel_bond)"),
        )),
    }
}

/// SHA-256 (lowercase hex) of the sections of `raw` that define a simulation of a given
/// specimen seed: `[specimen]` (without its cache folder), `[matrix]`, `[alternate_matrix]`,
/// `[lamination]`, `[ucs_test]`, `[point_load_test]` and `[engine]`, as parsed and written
/// back as JSON in their declared field order. Left out: the master seed (a study names its
/// specimens' seeds), the lab, report and calibration settings, and everything a file holds
/// that is not parsed (comments, layout).
pub fn model_sha256(raw: &RawConfig) -> String {
    #[derive(Serialize)]
    struct Model<'a> {
        specimen: RawSpecimen,
        matrix: &'a RawMatrix,
        alternate_matrix: &'a Option<RawMatrix>,
        lamination: &'a RawLamination,
        ucs_test: &'a RawUcs,
        point_load_test: &'a RawPointLoad,
        engine: &'a RawEngine,
    }
    let model = Model {
        specimen: RawSpecimen {
            cache_dir: String::new(),
            ..raw.specimen.clone()
        },
        matrix: &raw.matrix,
        alternate_matrix: &raw.alternate_matrix,
        lamination: &raw.lamination,
        ucs_test: &raw.ucs_test,
        point_load_test: &raw.point_load_test,
        engine: &raw.engine,
    };
    let json = serde_json::to_string(&model).expect("the config sections serialize");
    format!("{:x}", Sha256::digest(json.as_bytes()))
}

/// SHA-256 (lowercase hex) of the model of one test: what [`model_sha256`] covers, less the
/// other test's section. Every simulation of `test` at a given specimen seed and orientation
/// reads nothing else of the config, so the pipeline keys its saved twins by it.
pub fn test_model_sha256(raw: &RawConfig, test: crate::simulate::TestKind) -> String {
    family_sha256(raw, test, "")
}

/// SHA-256 (lowercase hex) of the family of models a sweep of `param` over `test` walks
/// through: what [`model_sha256`] covers, less the other test's section (a UCS simulation
/// never reads `[point_load_test]`, nor a point load `[ucs_test]`), less the UCS specimens'
/// disc size where the point-load blocks have their own (`pl_rmin_mm`: the point load then
/// never reads `rmin_mm`, so its studies and twins outlive a change of the UCS resolution; a
/// config without `pl_rmin_mm` hashes as before) and less the parameter swept, which the
/// line's own value sets:
/// - `speed`: the test's closing speed;
/// - `rmin`: the test's smallest disc radius (for the point load both fields, since a sweep
///   sets its blocks' size whatever `pl_rmin_mm` says);
/// - `dt_safety`: nothing, since the sweep sets the loading test's timestep and the genesis
///   keeps `[engine]`'s.
///
/// Two study lines of one family at the same value ran the same simulations. So a study run
/// before the pipeline's speed was changed, with every other parameter kept, is still a study
/// of the pipeline's model, and its line at the new speed is the pipeline's test.
pub fn family_sha256(raw: &RawConfig, test: crate::simulate::TestKind, param: &str) -> String {
    use crate::simulate::TestKind;
    #[derive(Serialize)]
    struct Family<'a> {
        test: &'a str,
        swept: &'a str,
        specimen: RawSpecimen,
        matrix: &'a RawMatrix,
        alternate_matrix: &'a Option<RawMatrix>,
        lamination: &'a RawLamination,
        ucs_test: Option<RawUcs>,
        point_load_test: Option<RawPointLoad>,
        engine: &'a RawEngine,
    }
    let mut specimen = RawSpecimen {
        cache_dir: String::new(),
        ..raw.specimen.clone()
    };
    // The disc size the point load's blocks are built of, in the field a config without
    // `pl_rmin_mm` states it in.
    if test == TestKind::PointLoad {
        if let Some(pl_rmin) = specimen.pl_rmin_mm.take() {
            specimen.rmin_mm = pl_rmin;
        }
    }
    let (mut ucs, mut pl) = match test {
        TestKind::Ucs => (Some(raw.ucs_test.clone()), None),
        TestKind::PointLoad => (None, Some(raw.point_load_test.clone())),
    };
    match param {
        "speed" => {
            if let Some(u) = ucs.as_mut() {
                u.platen_speed_m_s = 0.0;
            }
            if let Some(p) = pl.as_mut() {
                p.speed_m_s = 0.0;
            }
        }
        "rmin" => match test {
            TestKind::Ucs => specimen.rmin_mm = 0.0,
            TestKind::PointLoad => {
                specimen.rmin_mm = 0.0;
                specimen.pl_rmin_mm = None;
            }
        },
        _ => {}
    }
    let family = Family {
        test: test.name(),
        swept: param,
        specimen,
        matrix: &raw.matrix,
        alternate_matrix: &raw.alternate_matrix,
        lamination: &raw.lamination,
        ucs_test: ucs,
        point_load_test: pl,
        engine: &raw.engine,
    };
    let json = serde_json::to_string(&family).expect("the config sections serialize");
    format!("{:x}", Sha256::digest(json.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::TestKind;

    /// The model hash names the simulation, not the file: a comment, the paths, the report
    /// and calibration settings and the master seed leave it; any parameter of a model or a
    /// test, the disc size or the timestep moves it.
    #[test]
    fn the_model_hash_follows_the_parameters_and_not_the_file() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let shipped = shipped();
        let reparsed = |text: &str| {
            let raw: RawConfig = toml::from_str(text).unwrap();
            Study::from_raw(raw, &path, "unused".into()).unwrap()
        };
        let commented = reparsed(&format!("# a note\n{text}"));
        assert_eq!(commented.model_sha256, shipped.model_sha256);
        assert_eq!(shipped.model_sha256.len(), 64);
        let with = |edit: &dyn Fn(&mut RawConfig)| {
            let mut raw = shipped.raw.clone();
            edit(&mut raw);
            Study::from_raw(raw, &path, String::new())
                .unwrap()
                .model_sha256
        };
        let same: [&dyn Fn(&mut RawConfig); 5] = [
            &|r| r.specimen.cache_dir = "elsewhere".into(),
            &|r| r.lab.data_dir = "other-lab".into(),
            &|r| r.report.out_dir = "other-reports".into(),
            &|r| r.seed += 1,
            &|r| r.calibration.get_or_insert_with(Default::default).seeds += 1,
        ];
        for (k, edit) in same.iter().enumerate() {
            assert_eq!(
                with(*edit),
                shipped.model_sha256,
                "edit {k} moved the model hash"
            );
        }
        let other: [&dyn Fn(&mut RawConfig); 6] = [
            &|r| r.matrix.tensile_mpa *= 1.0 + 1e-12,
            &|r| r.lamination.spacing_mm = 6.0,
            &|r| r.ucs_test.platen_speed_m_s /= 2.0,
            &|r| r.point_load_test.tip_radius_mm = 4.0,
            &|r| r.specimen.rmin_mm = 0.35,
            &|r| r.engine.dt_safety = 0.35,
        ];
        for (k, edit) in other.iter().enumerate() {
            assert_ne!(
                with(*edit),
                shipped.model_sha256,
                "edit {k} left the model hash"
            );
        }
    }

    /// A sweep's family is the model of its test less the swept parameter: a speed sweep of
    /// the UCS is the same family whatever the UCS speed or anything of the point-load test;
    /// it follows the specimens, the contact models, the engine and the rest of its own test.
    /// A timestep sweep keeps `[engine]` in (the genesis runs at its timestep), and a family
    /// never coincides with another test's or another parameter's.
    #[test]
    fn a_sweeps_family_leaves_out_the_swept_parameter_and_the_other_test() {
        let shipped = shipped();
        let fam = |edit: &dyn Fn(&mut RawConfig), test, param| {
            let mut raw = shipped.raw.clone();
            edit(&mut raw);
            family_sha256(&raw, test, param)
        };
        let none: &dyn Fn(&mut RawConfig) = &|_| {};
        let (ucs, pl) = (TestKind::Ucs, TestKind::PointLoad);
        let base = fam(none, ucs, "speed");
        assert_eq!(base.len(), 64);
        let same: [&dyn Fn(&mut RawConfig); 5] = [
            &|r| r.ucs_test.platen_speed_m_s /= 2.0,
            &|r| r.point_load_test.speed_m_s *= 3.0,
            &|r| r.point_load_test.tip_radius_mm = 4.0,
            &|r| r.specimen.cache_dir = "elsewhere".into(),
            &|r| r.seed += 1,
        ];
        for (k, edit) in same.iter().enumerate() {
            assert_eq!(fam(*edit, ucs, "speed"), base, "edit {k} moved the family");
        }
        let other: [&dyn Fn(&mut RawConfig); 5] = [
            &|r| r.matrix.cohesion_mpa *= 1.0 + 1e-12,
            &|r| r.ucs_test.stop_drop = 0.5,
            &|r| r.specimen.rmin_mm = 0.35,
            &|r| r.engine.damping = 0.5,
            &|r| r.lamination.enabled = false,
        ];
        for (k, edit) in other.iter().enumerate() {
            assert_ne!(fam(*edit, ucs, "speed"), base, "edit {k} left the family");
        }
        // The point load's speed family ignores the UCS and follows its own tips.
        let pl_base = fam(none, pl, "speed");
        assert_eq!(
            fam(&|r| r.ucs_test.platen_speed_m_s /= 2.0, pl, "speed"),
            pl_base
        );
        assert_eq!(
            fam(&|r| r.point_load_test.speed_m_s /= 2.0, pl, "speed"),
            pl_base
        );
        assert_ne!(
            fam(&|r| r.point_load_test.tip_radius_mm = 4.0, pl, "speed"),
            pl_base
        );
        // Blocks with their own disc size never read the UCS specimens': their family
        // follows the blocks' size alone, and is the family of a config that states that
        // size as `rmin_mm` without `pl_rmin_mm`.
        assert!(shipped.raw.specimen.pl_rmin_mm.is_some());
        for param in ["speed", "dt_safety", ""] {
            let own = fam(none, pl, param);
            assert_eq!(fam(&|r| r.specimen.rmin_mm = 0.35, pl, param), own);
            assert_ne!(fam(&|r| r.specimen.pl_rmin_mm = Some(0.35), pl, param), own);
            let stated_as_rmin = |r: &mut RawConfig| {
                r.specimen.rmin_mm = r.specimen.pl_rmin_mm.take().unwrap();
            };
            assert_eq!(fam(&stated_as_rmin, pl, param), own);
            // The UCS specimens are of `rmin_mm`.
            assert_ne!(
                fam(&|r| r.specimen.rmin_mm = 0.35, ucs, param),
                fam(none, ucs, param)
            );
        }
        // A timestep family follows the timestep the genesis runs at and the test's speed.
        let dt = fam(none, ucs, "dt_safety");
        assert_ne!(fam(&|r| r.engine.dt_safety = 0.35, ucs, "dt_safety"), dt);
        assert_ne!(
            fam(&|r| r.ucs_test.platen_speed_m_s /= 2.0, ucs, "dt_safety"),
            dt
        );
        // A disc-size family leaves out the test's disc size: both fields for the blocks.
        let rmin = fam(none, pl, "rmin");
        assert_eq!(
            fam(&|r| r.specimen.pl_rmin_mm = Some(0.35), pl, "rmin"),
            rmin
        );
        assert_eq!(fam(&|r| r.specimen.rmin_mm = 0.5, pl, "rmin"), rmin);
        assert_eq!(
            fam(&|r| r.specimen.rmin_mm = 0.5, ucs, "rmin"),
            fam(none, ucs, "rmin")
        );
        let all = [base, pl_base, dt, rmin, fam(none, ucs, "rmin")];
        for (a, x) in all.iter().enumerate() {
            for y in &all[a + 1..] {
                assert_ne!(x, y, "two families coincide");
            }
        }
    }

    fn shipped() -> Study {
        Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml")).unwrap()
    }

    #[test]
    fn the_point_load_disc_size_defaults_to_the_ucs_one_and_must_be_positive() {
        let s = shipped();
        let with = |v: Option<f64>| {
            let mut raw = s.raw.clone();
            raw.specimen.pl_rmin_mm = v;
            Study::from_raw(raw, &s.config_path, String::new())
        };
        let same = with(None).unwrap();
        assert_eq!(same.pl_rmin, same.rmin);
        assert_eq!(same.for_test(TestKind::PointLoad).rmin, same.rmin);
        let own = with(Some(0.5)).unwrap();
        assert_eq!(own.pl_rmin, 0.5e-3);
        assert_eq!(own.for_test(TestKind::Ucs).rmin, own.rmin);
        for bad in [0.0, -0.5, f64::NAN] {
            match with(Some(bad)) {
                Err(ConfigError::Invalid { field, .. }) => assert_eq!(field, "specimen.pl_rmin_mm"),
                other => panic!("pl_rmin_mm = {bad}: {other:?}"),
            }
        }
    }

    /// `strength_rmin_mm` scales the matrix strengths by the square root of the stated radius
    /// over a specimen's (closed form: twice the strengths at a quarter of the radius, exactly
    /// the stated ones at it); unset, the strengths are the stated ones at every size and the
    /// model hash is the one before the field existed; a bad value is named by its field.
    #[test]
    fn stated_strengths_scale_with_the_square_root_of_the_disc_size() {
        let s = shipped();
        let strengths = |m: MatrixModel| match m {
            MatrixModel::FlatJoint(f) => (f.tensile, f.cohesion, f.emod),
            MatrixModel::ParallelBond(p) => (p.tensile, p.cohesion, p.emod),
        };
        let stated = strengths(s.matrix);
        assert_eq!(s.strength_scaling, [None, None]);
        assert_eq!(strengths(s.matrices_at(s.rmin / 4.0).0), stated);
        let with = |v: f64, alternate: bool| {
            let mut raw = s.raw.clone();
            raw.matrix.strength_rmin_mm = Some(v);
            if alternate {
                let mut alt = raw.matrix.clone();
                alt.tensile_mpa *= 3.0;
                raw.alternate_matrix = Some(alt);
            }
            Study::from_raw(raw, &s.config_path, String::new())
        };
        let scaled = with(0.7, true).unwrap();
        let r = scaled.strength_scaling[0].unwrap().rmin;
        assert_eq!(r, 0.7e-3);
        assert_eq!(scaled.strength_scaling[0].unwrap().exponent, 0.5);
        assert_eq!(scaled.strength_scaling[1], scaled.strength_scaling[0]);
        assert_eq!(strengths(scaled.matrices_at(r).0), stated);
        let (matrix, alternate) = scaled.matrices_at(r / 4.0);
        assert_eq!(
            strengths(matrix),
            (2.0 * stated.0, 2.0 * stated.1, stated.2)
        );
        assert_eq!(strengths(alternate.unwrap()).0, 2.0 * 3.0 * stated.0);
        let (matrix, _) = scaled.matrices_at(2.0 * r);
        assert!((strengths(matrix).0 / stated.0 - 0.5f64.sqrt()).abs() < 1e-15);
        // The default exponent is the square root to the bit, as before the exponent existed.
        for at in [0.35e-3, 0.495e-3, 0.25e-3] {
            let m = scaled.matrices_at(at).0;
            assert_eq!(m, s.matrix.with_strengths_scaled((r / at).sqrt()));
        }
        assert_ne!(scaled.model_sha256, s.model_sha256);
        // The shipped file's hash, written before the field existed, is unchanged.
        let json = serde_json::to_string(&s.raw.matrix).unwrap();
        assert!(!json.contains("strength_rmin"), "{json}");
        assert!(!json.contains("strength_size_exponent"), "{json}");
        for bad in [0.0, -0.5, f64::NAN] {
            match with(bad, false) {
                Err(ConfigError::Invalid { field, .. }) => {
                    assert_eq!(field, "matrix.strength_rmin_mm")
                }
                other => panic!("strength_rmin_mm = {bad}: {other:?}"),
            }
        }
    }

    /// `strength_size_exponent` q replaces the square root: the strengths times
    /// `(stated / rmin)^q` (closed form: 4^0.27 at a quarter of the stated radius, 2^-0.27 at
    /// twice it, the stated ones at it and at every size with q = 0); it names another model,
    /// needs `strength_rmin_mm`, and a value outside [0, 1] is named by its field.
    #[test]
    fn stated_strengths_scale_with_a_chosen_exponent_of_the_disc_size() {
        let s = shipped();
        let tensile = |m: MatrixModel| match m {
            MatrixModel::FlatJoint(f) => f.tensile,
            MatrixModel::ParallelBond(p) => p.tensile,
        };
        let stated = tensile(s.matrix);
        let with = |at: Option<f64>, q: f64| {
            let mut raw = s.raw.clone();
            raw.matrix.strength_rmin_mm = at;
            raw.matrix.strength_size_exponent = Some(q);
            Study::from_raw(raw, &s.config_path, String::new())
        };
        let scaled = with(Some(0.495), 0.27).unwrap();
        let r = 0.495e-3;
        assert_eq!(
            scaled.strength_scaling[0],
            Some(StrengthScaling {
                rmin: r,
                exponent: 0.27
            })
        );
        assert_eq!(tensile(scaled.matrices_at(r).0), stated);
        let ratio = |rmin: f64| tensile(scaled.matrices_at(rmin).0) / stated;
        assert!((ratio(r / 4.0) - 4f64.powf(0.27)).abs() < 1e-14);
        assert!((ratio(2.0 * r) - 2f64.powf(-0.27)).abs() < 1e-14);
        assert!((ratio(0.35e-3) - 1.0982).abs() < 1e-4);
        assert_ne!(
            scaled.model_sha256,
            with(Some(0.495), 0.5).unwrap().model_sha256
        );
        let flat = with(Some(0.495), 0.0).unwrap();
        assert_eq!(tensile(flat.matrices_at(r / 4.0).0), stated);
        for (at, q) in [
            (None, 0.27),
            (Some(0.495), -0.1),
            (Some(0.495), 1.5),
            (Some(0.495), f64::NAN),
        ] {
            match with(at, q) {
                Err(ConfigError::Invalid { field, .. }) => {
                    assert_eq!(field, "matrix.strength_size_exponent")
                }
                other => panic!("strength_size_exponent = {q} at {at:?}: {other:?}"),
            }
        }
    }

    /// `across_strength_ratio` is read per matrix (1 where unset); unset, the model hash is
    /// the one before the field existed; set, it names another model; a bad value is named by
    /// its field.
    #[test]
    fn the_strength_fabric_is_read_per_matrix_and_validated() {
        let s = shipped();
        assert_eq!(s.fabric, [1.0, 1.0]);
        let json = serde_json::to_string(&s.raw.matrix).unwrap();
        assert!(!json.contains("across_strength_ratio"), "{json}");
        let with = |v: f64, alternate: Option<f64>| {
            let mut raw = s.raw.clone();
            raw.matrix.across_strength_ratio = Some(v);
            if let Some(a) = alternate {
                let mut alt = raw.matrix.clone();
                alt.across_strength_ratio = Some(a);
                raw.alternate_matrix = Some(alt);
            }
            Study::from_raw(raw, &s.config_path, String::new())
        };
        let f = with(0.5, Some(0.8)).unwrap();
        assert_eq!(f.fabric, [0.5, 0.8]);
        assert_ne!(f.model_sha256, s.model_sha256);
        assert_eq!(with(0.5, None).unwrap().fabric, [0.5, 1.0]);
        for bad in [0.0, -0.5, f64::NAN, f64::INFINITY] {
            match with(bad, None) {
                Err(ConfigError::Invalid { field, .. }) => {
                    assert_eq!(field, "matrix.across_strength_ratio")
                }
                other => panic!("across_strength_ratio = {bad}: {other:?}"),
            }
        }
    }
}
