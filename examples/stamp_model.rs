//! Stamps the model hash into study lines written before sweeps recorded it (session 33).
//!
//! A study line records the SHA-256 of the config it ran on (of both files, with a
//! calibration applied), so a comment edited in `pipeline.toml`, or a calibration file rewritten
//! with the same parameters and a new search record, made the report call a study of the same
//! model "another configuration" and drop its pools. Given the files a line ran on (from git:
//! `git show <commit>:pipeline.toml`, and its `calibrated.toml` beside it), this rebuilds the
//! study as `sweep` built it, with and without the calibration, and stamps each line whose
//! config hash is one of the two with that study's model hash. The line's own hash proves the
//! files are the ones it ran on; any other line is left as it is, byte for byte.
//!
//! Since session 34 it also stamps each such line with its sweep's family hash
//! (`config::family_sha256`: the model of the line's test less the parameter swept), which
//! keeps a study of the pipeline's model when only the pipeline's speed has changed. A line
//! stamped with its model before gets its family, the rest kept.
//!
//! Usage: stamp_model CONFIG STUDY.jsonl...
use shale_dem::calibrate::CalibratedFile;
use shale_dem::config::{family_sha256, Study};
use shale_dem::simulate::TestKind;
use shale_dem::studies::stamp_model;
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let Some((config, files)) = a.split_first() else {
        anyhow::bail!("usage: stamp_model CONFIG STUDY.jsonl...");
    };
    let plain = Study::load(Path::new(config))?;
    let mut studies = vec![plain.clone()];
    match CalibratedFile::applied(&plain) {
        Ok(s) => studies.push(s),
        Err(e) => eprintln!("{config}: no calibration applied ({e:#})"),
    }
    for file in files {
        let path = Path::new(file);
        let mut text = std::fs::read_to_string(path)?;
        let mut total = 0;
        for s in &studies {
            let family = |test: &str, param: &str| {
                TestKind::from_name(test).map(|kind| family_sha256(&s.raw, kind, param))
            };
            let (out, n) = stamp_model(&text, &s.config_sha256, &s.model_sha256, &family);
            if n > 0 {
                println!(
                    "{file}: {n} lines of config {} stamped with model {} and their families",
                    &s.config_sha256[..12],
                    &s.model_sha256[..12]
                );
            }
            text = out;
            total += n;
        }
        if total > 0 {
            shale_dem::simulate::write_atomic(path, text.as_bytes())?;
        }
    }
    Ok(())
}
