//! Numerical-convergence studies: `sweep` repeats one test while varying the loading speed or
//! the disc size and writes one [`SweepLine`] per value (JSON lines); the report reads the
//! shipped `studies/*.jsonl` and states, from their numbers, how far the pipeline's own
//! settings are from quasi-static and from converged in the disc size.

use crate::config::Study;
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Halving the loading speed must move the mean peak by less than this (quasi-static).
pub const RATE_TOLERANCE: f64 = 0.03;
/// Doubling the disc count (smallest radius / sqrt 2) must move it by less than this.
pub const RESOLUTION_TOLERANCE: f64 = 0.10;

/// One value of a sweep: the peaks of every seed and their mean.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepLine {
    /// "ucs" or "pl".
    pub test: String,
    /// "speed" (closing speed, m/s) or "rmin" (smallest radius, mm).
    pub param: String,
    pub value: f64,
    pub orientation: String,
    #[serde(default)]
    pub laminated: bool,
    pub seeds: Vec<u64>,
    /// UCS (MPa) or point-load failure force (kN) per seed.
    pub peaks: Vec<f64>,
    pub mean_peak: f64,
    pub unit: String,
    /// Relative change of the mean from the previous value of the same sweep.
    pub relative_change_from_previous: Option<f64>,
    pub particles: Vec<usize>,
    pub wall_s: f64,
    pub config_sha256: String,
    pub git_commit: String,
}

/// A sweep file: its name and lines, in order.
pub struct Sweep {
    pub file: String,
    pub lines: Vec<SweepLine>,
}

/// Reads every `*.jsonl` in `dir` (sorted by name); a missing folder is no studies. A line that
/// does not parse is an error naming the file and line.
pub fn load(dir: &Path) -> anyhow::Result<Vec<Sweep>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let mut paths: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "jsonl"))
        .collect();
    paths.sort();
    let mut out = Vec::new();
    for path in paths {
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let mut lines = Vec::new();
        for (k, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let l: SweepLine = serde_json::from_str(line)
                .with_context(|| format!("{} line {}: not a sweep line", path.display(), k + 1))?;
            if l.peaks.len() != l.seeds.len() || l.peaks.is_empty() {
                anyhow::bail!(
                    "{} line {}: {} peaks for {} seeds",
                    path.display(),
                    k + 1,
                    l.peaks.len(),
                    l.seeds.len()
                );
            }
            lines.push(l);
        }
        let file = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        out.push(Sweep { file, lines });
    }
    Ok(out)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// The relative change of the mean peak from `from` to `to` in a sweep, if it has both values.
pub fn change(s: &Sweep, from: f64, to: f64) -> Option<f64> {
    let a = s.lines.iter().find(|l| close(l.value, from))?;
    let b = s.lines.iter().find(|l| close(l.value, to))?;
    Some(b.mean_peak / a.mean_peak - 1.0)
}

/// One sentence per sweep: its values, means and changes, and, where it holds the pipeline's
/// own setting and the next one (half the speed; the smallest radius over sqrt 2, about twice
/// the discs), whether that change meets the criterion.
pub fn statements(study: &Study, sweeps: &[Sweep]) -> Vec<String> {
    sweeps.iter().filter_map(|s| statement(study, s)).collect()
}

fn statement(study: &Study, s: &Sweep) -> Option<String> {
    let first = s.lines.first()?;
    let test = if first.test == "ucs" {
        "UCS"
    } else {
        "point-load force"
    };
    let means: Vec<String> = s
        .lines
        .iter()
        .map(|l| format!("{:.3}", l.mean_peak))
        .collect();
    let changes: Vec<String> = s
        .lines
        .iter()
        .filter_map(|l| l.relative_change_from_previous)
        .map(|c| format!("{:+.1}%", 100.0 * c))
        .collect();
    let discs = |l: &SweepLine| l.particles.iter().sum::<usize>() / l.particles.len().max(1);
    let (what, values, verdict) = match first.param.as_str() {
        "speed" => {
            let default = if first.test == "ucs" {
                study.ucs.platen_speed
            } else {
                study.point_load.speed
            };
            let verdict = change(s, default, 0.5 * default).map(|c| {
                format!(
                    " Halving the pipeline's {default} m/s: {:+.1}%, {} the {:.0}% criterion.",
                    100.0 * c,
                    if c.abs() < RATE_TOLERANCE {
                        "within"
                    } else {
                        "outside"
                    },
                    100.0 * RATE_TOLERANCE
                )
            });
            let values: Vec<String> = s.lines.iter().map(|l| format!("{}", l.value)).collect();
            ("speed (m/s)", values.join(" / "), verdict)
        }
        "rmin" => {
            let default = study.rmin * 1e3;
            let finer = s
                .lines
                .iter()
                .map(|l| l.value)
                .find(|v| (v / default - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.02);
            let verdict = finer.and_then(|f| change(s, default, f)).map(|c| {
                format!(
                    " Doubling the pipeline's disc count (smallest radius {default} mm): {:+.1}%, \
                     {} the {:.0}% criterion.",
                    100.0 * c,
                    if c.abs() < RESOLUTION_TOLERANCE {
                        "within"
                    } else {
                        "outside"
                    },
                    100.0 * RESOLUTION_TOLERANCE
                )
            });
            let values: Vec<String> = s
                .lines
                .iter()
                .map(|l| format!("{} mm ({} discs)", l.value, discs(l)))
                .collect();
            ("smallest radius", values.join(" / "), verdict)
        }
        _ => return None,
    };
    Some(format!(
        "{test} {}{}, {what} {values}: mean of {} specimens {} {} ({}).{} [{}, config {}, \
         commit {}]",
        first.orientation,
        if first.laminated {
            ""
        } else {
            " without lamination"
        },
        first.seeds.len(),
        means.join(" / "),
        first.unit,
        if changes.is_empty() {
            "one value".to_string()
        } else {
            changes.join(", ")
        },
        verdict.unwrap_or_default(),
        s.file,
        &first.config_sha256[..first.config_sha256.len().min(12)],
        first.git_commit
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(param: &str, value: f64, mean: f64, change: Option<f64>) -> SweepLine {
        SweepLine {
            test: "ucs".into(),
            param: param.into(),
            value,
            orientation: "parallel".into(),
            laminated: true,
            seeds: vec![1, 2],
            peaks: vec![mean, mean],
            mean_peak: mean,
            unit: "MPa".into(),
            relative_change_from_previous: change,
            particles: vec![1000, 1002],
            wall_s: 1.0,
            config_sha256: "abcdef0123456789".into(),
            git_commit: "c0ffee".into(),
        }
    }

    fn shipped() -> Study {
        Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml")).unwrap()
    }

    #[test]
    fn the_rate_verdict_uses_the_pipelines_speed_and_half_of_it() {
        let study = shipped();
        let v = study.ucs.platen_speed;
        let s = Sweep {
            file: "rate.jsonl".into(),
            lines: vec![
                line("speed", 2.0 * v, 10.0, None),
                line("speed", v, 9.0, Some(-0.1)),
                line("speed", 0.5 * v, 8.91, Some(-0.01)),
            ],
        };
        let text = statement(&study, &s).unwrap();
        assert!(text.contains("-1.0%, within the 3% criterion"), "{text}");
        // Without the pipeline's speed in the sweep there is no verdict.
        let s = Sweep {
            file: "rate.jsonl".into(),
            lines: vec![line("speed", 3.0 * v, 10.0, None)],
        };
        assert!(!statement(&study, &s).unwrap().contains("criterion"));
    }

    #[test]
    fn the_resolution_verdict_takes_the_radius_over_root_two() {
        let study = shipped();
        let r = study.rmin * 1e3;
        let s = Sweep {
            file: "res.jsonl".into(),
            lines: vec![
                line("rmin", r, 12.0, None),
                line(
                    "rmin",
                    (r / 2f64.sqrt() * 1000.0).round() / 1000.0,
                    10.5,
                    Some(-0.125),
                ),
            ],
        };
        let text = statement(&study, &s).unwrap();
        assert!(text.contains("-12.5%, outside the 10% criterion"), "{text}");
        assert!(text.contains("1001 discs"), "{text}");
    }

    #[test]
    fn a_bad_line_is_an_error_naming_file_and_line() {
        let dir = std::env::temp_dir().join(format!("shale-dem-studies-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = serde_json::to_string(&line("speed", 0.1, 1.0, None)).unwrap();
        std::fs::write(dir.join("a.jsonl"), format!("{good}\n{{\"test\": 3}}\n")).unwrap();
        let err = format!("{:#}", load(&dir).err().unwrap());
        assert!(err.contains("a.jsonl line 2"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
