//! `summary.json`: the machine-readable result of a run, read back by the `check` command.
//!
//! Its first fields are, in this order and with exactly these names: `provenance`
//! (`config_sha256`, `git_commit`, `seed`), `ucs`, `point_load`, `stats` (`ucs`,
//! `point_load`, each `n, lab_mean, lab_sd, sim_mean, sim_sd, r2, pearson_r2, rmse, bias`)
//! and `audit`; others follow (`protocols` last, empty when the run computed none). It holds nothing that changes between two runs of the same
//! configuration and code (no wall time, no date), so such runs give the same file.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::analysis::{Finding, R2Budget};

use super::error::{ReportError, Result};
use super::model::{
    Anisotropy, PaperNumbers, PlRow, ProtocolKind, ReportInput, StudyStats, UcsRow,
};

/// File name of the summary inside the report directory.
pub const SUMMARY_FILE: &str = "summary.json";

/// The reproducible part of the provenance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryProvenance {
    /// SHA-256 of the configuration file, lowercase hex.
    pub config_sha256: String,
    /// Git commit of the code.
    pub git_commit: String,
    /// Master random seed.
    pub seed: u64,
}

/// The agreement of one protocol, in `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryProtocol {
    /// The protocol's key (`published`, `rock`, `specimen`).
    pub key: String,
    /// Prediction or fit (a fit's R2 is not predictive skill).
    pub kind: ProtocolKind,
    /// R2 about the 1:1 line of UCS, lab vs simulated.
    pub r2_ucs: f64,
    /// R2 about the 1:1 line of the point-load failure force, lab vs simulated.
    pub r2_pl: f64,
    /// The same for the leave-one-out predictions of UCS, `null` without them.
    pub loo_r2_ucs: Option<f64>,
    /// The same for the leave-one-out predictions of point load, `null` without them.
    pub loo_r2_pl: Option<f64>,
    /// Where the UCS misfit of a prediction comes from (`analysis::budget`); `null` for a
    /// fit or without enough values.
    #[serde(default)]
    pub budget_ucs: Option<R2Budget>,
    /// The same for the point-load failure force.
    #[serde(default)]
    pub budget_pl: Option<R2Budget>,
}

/// The content of `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Where the numbers come from.
    pub provenance: SummaryProvenance,
    /// UCS specimens.
    pub ucs: Vec<UcsRow>,
    /// Point-load specimens.
    pub point_load: Vec<PlRow>,
    /// Agreement statistics.
    pub stats: StudyStats,
    /// Lab-data audit findings.
    pub audit: Vec<Finding>,
    /// Strength anisotropy.
    pub anisotropy: Anisotropy,
    /// The paper's own numbers (printed and recomputed).
    pub paper: PaperNumbers,
    /// Every protocol of the run, in order (the first is the primary one, whose rows and
    /// statistics are the ones above); empty when the run computed none.
    #[serde(default)]
    pub protocols: Vec<SummaryProtocol>,
}

impl Summary {
    /// The summary of a report input.
    pub fn from_input(input: &ReportInput) -> Summary {
        Summary {
            provenance: SummaryProvenance {
                config_sha256: input.provenance.config_sha256.clone(),
                git_commit: input.provenance.git_commit.clone(),
                seed: input.provenance.seed,
            },
            ucs: input.ucs.clone(),
            point_load: input.point_load.clone(),
            stats: input.stats.clone(),
            audit: input.audit.clone(),
            anisotropy: input.anisotropy.clone(),
            paper: input.paper.clone(),
            protocols: input
                .protocols
                .iter()
                .map(|p| {
                    let [budget_ucs, budget_pl] = p.budgets();
                    SummaryProtocol {
                        key: p.key.clone(),
                        kind: p.kind,
                        r2_ucs: p.stats.ucs.r2,
                        r2_pl: p.stats.point_load.r2,
                        loo_r2_ucs: p.loo.as_ref().map(|l| l.stats.ucs.r2),
                        loo_r2_pl: p.loo.as_ref().map(|l| l.stats.point_load.r2),
                        budget_ucs,
                        budget_pl,
                    }
                })
                .collect(),
        }
    }

    /// Pretty-printed JSON, ending in a newline.
    pub fn to_json(&self) -> Result<String> {
        let mut text = serde_json::to_string_pretty(self).map_err(|source| ReportError::Json {
            path: SUMMARY_FILE.into(),
            source,
        })?;
        text.push('\n');
        Ok(text)
    }

    /// Load a `summary.json`.
    pub fn read(path: &Path) -> Result<Summary> {
        let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, "read", e))?;
        serde_json::from_str(&text).map_err(|source| ReportError::Json {
            path: path.to_path_buf(),
            source,
        })
    }
}
