//! The validation report: a typed, fully computed study result ([`ReportInput`]) turned into
//! `index.html` (self-contained), `summary.json`, `figures/*.svg` and `tables/*.csv`.
//!
//! Everything is rendered in memory first; [`write_report`] then writes the files atomically
//! (see [`atomic`]), `summary.json` and `index.html` last, so an interrupted run leaves the
//! previous report whole. Numbers come only from the input, and what follows from them
//! (fit lines, differences, ratios); the report adds none of its own.

pub mod atomic;
mod error;
pub mod figures;
pub mod format;
mod html;
pub mod model;
mod summary;
pub mod tables;

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

pub use atomic::{OutFile, Stage};
pub use error::{ReportError, Result};
pub use figures::{LineFit, RenderedScatter, ScatterPoint, ScatterSummary};
pub use html::{PAPER_TITLE, TEMPLATE};
pub use model::{
    Anisotropy, AnisotropyRatio, CalibratedParameter, Calibration, CalibrationIteration,
    CalibrationTarget, Curve, GroupStats, Loo, MicroParameter, PaperNumbers, Picture, PlRow,
    PrintedTable7, Protocol, ProtocolKind, Provenance, ReportInput, StudyStats, TestKind, UcsRow,
};
pub use summary::{Summary, SummaryProtocol, SummaryProvenance, SUMMARY_FILE};

use crate::data::Orientation;
use figures::{scatter, scatter_axis_max, scatter_with_loo, ScatterSpec};
use format::fixed;

/// File name of the HTML report inside the report directory.
pub const INDEX_FILE: &str = "index.html";
/// Sub-directory of the figures.
pub const FIGURES_DIR: &str = "figures";
/// Sub-directory of the CSV tables.
pub const TABLES_DIR: &str = "tables";

/// A drawn stress-strain panel.
#[derive(Clone, Debug)]
pub(crate) struct CurveFigure {
    pub(crate) file: String,
    pub(crate) svg: String,
    pub(crate) caption: String,
}

/// A failure picture ready to inline.
#[derive(Clone, Debug)]
pub(crate) struct PictureFigure {
    pub(crate) test: TestKind,
    pub(crate) orientation: Orientation,
    pub(crate) file: String,
    pub(crate) svg: String,
    pub(crate) caption: String,
}

/// Figure 17 of one protocol.
#[derive(Clone, Debug)]
pub(crate) struct ProtocolFigure {
    /// File name inside `figures/` (`figure17_<key>.svg`).
    pub(crate) file: String,
    /// The scatter, `None` when its points give no statistics.
    pub(crate) fig17: Option<RenderedScatter>,
}

/// All figures of a report, drawn once and used by the HTML, the SVG files and the tables.
#[derive(Clone, Debug)]
pub(crate) struct Figures {
    /// Figure 17 of each protocol, in the order of `ReportInput::protocols`.
    pub(crate) protocols: Vec<ProtocolFigure>,
    pub(crate) fig17_ours: Option<RenderedScatter>,
    pub(crate) fig17_paper: Option<RenderedScatter>,
    pub(crate) point_load: Option<RenderedScatter>,
    pub(crate) curves: Vec<CurveFigure>,
    pub(crate) pictures: Vec<PictureFigure>,
    pub(crate) objective: Option<String>,
}

/// A file-name-safe form of an id (`SH-1` stays, anything else becomes `_`).
fn file_stem(id: &str) -> String {
    id.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Lab vs simulated UCS points of some rows, the simulated value taken by `sim`.
fn ucs_points(rows: &[UcsRow], sim: impl Fn(usize, &UcsRow) -> f64) -> Vec<ScatterPoint> {
    rows.iter()
        .enumerate()
        .map(|(i, r)| ScatterPoint {
            sample_id: r.sample_id.clone(),
            orientation: r.orientation,
            lab: r.lab_mpa,
            sim: sim(i, r),
        })
        .collect()
}

/// Figure 17 of a set of UCS rows (ours, or one protocol's): lab against simulated, with the
/// leave-one-out predictions as a second series when given (aligned with `rows`).
fn fig17_panel(
    title: &str,
    y_label: &str,
    rows: &[UcsRow],
    loo: Option<&[f64]>,
    axis_max: f64,
) -> Result<Option<RenderedScatter>> {
    let points = ucs_points(rows, |_, r| r.sim_mpa);
    let loo_points = loo.map(|v| ucs_points(rows, |i, _| v[i]));
    scatter_with_loo(
        &ScatterSpec {
            title,
            x_label: "lab UCS (MPa)",
            y_label,
            axis_max,
            decimals: 3,
        },
        &points,
        loo_points.as_deref(),
    )
}

/// Figure 17 of every protocol, on one scale so they can be compared by eye.
fn draw_protocol_figures(protocols: &[Protocol]) -> Result<Vec<ProtocolFigure>> {
    let axis_max = scatter_axis_max(protocols.iter().flat_map(|p| {
        let loo = p
            .loo
            .as_ref()
            .map(|l| l.ucs_sim_mpa.as_slice())
            .unwrap_or(&[]);
        p.ucs
            .iter()
            .flat_map(|r| [r.lab_mpa, r.sim_mpa])
            .chain(loo.iter().copied())
    }));
    protocols
        .iter()
        .map(|p| {
            let title = format!("{} ({}): lab vs DEM UCS", p.title, p.kind.as_str());
            let y_label = match p.kind {
                ProtocolKind::Prediction => "simulated UCS, predicted (MPa)",
                ProtocolKind::Fit => "simulated UCS, fitted (MPa)",
            };
            let loo = p.loo.as_ref().map(|l| l.ucs_sim_mpa.as_slice());
            Ok(ProtocolFigure {
                file: format!("figure17_{}.svg", p.key),
                fig17: fig17_panel(&title, y_label, &p.ucs, loo, axis_max)?,
            })
        })
        .collect()
}

fn draw_figures(input: &ReportInput) -> Result<Figures> {
    let ours = ucs_points(&input.ucs, |_, r| r.sim_mpa);
    let paper: Vec<ScatterPoint> = input
        .ucs
        .iter()
        .filter_map(|r| {
            r.paper_pfc_mpa.map(|p| ScatterPoint {
                sample_id: r.sample_id.clone(),
                orientation: r.orientation,
                lab: r.lab_mpa,
                sim: p,
            })
        })
        .collect();
    // One scale for both panels of Figure 17, so they can be compared by eye.
    let ucs_max = scatter_axis_max(ours.iter().chain(&paper).flat_map(|p| [p.lab, p.sim]));
    let fig17_ours = fig17_panel(
        "This study: lab vs DEM UCS",
        "simulated UCS, our DEM (MPa)",
        &input.ucs,
        None,
        ucs_max,
    )?;
    let fig17_paper = scatter(
        &ScatterSpec {
            title: "Paper (Table 8): lab vs PFC2D UCS",
            x_label: "lab UCS (MPa)",
            y_label: "simulated UCS, paper's PFC2D (MPa)",
            axis_max: ucs_max,
            decimals: 3,
        },
        &paper,
    )?;
    let pl: Vec<ScatterPoint> = input
        .point_load
        .iter()
        .map(|r| ScatterPoint {
            sample_id: r.sample_id.clone(),
            orientation: r.orientation,
            lab: r.lab_force_kn,
            sim: r.sim_force_kn,
        })
        .collect();
    let point_load = scatter(
        &ScatterSpec {
            title: "Point load: lab vs simulated failure load",
            x_label: "lab failure load (kN)",
            y_label: "simulated failure load (kN)",
            axis_max: scatter_axis_max(pl.iter().flat_map(|p| [p.lab, p.sim])),
            decimals: 3,
        },
        &pl,
    )?;

    let mut curves = Vec::new();
    for c in &input.curves {
        let row = input.ucs.iter().find(|r| r.sample_id == c.sample_id);
        let lab_ucs = row.map(|r| r.lab_mpa);
        let sim_e = row.map(|r| r.sim_e_mpa);
        let svg = figures::stress_strain(c, lab_ucs, sim_e)?;
        let (peak_at, peak) = c.peak().unwrap_or((0.0, 0.0));
        let mut caption = format!(
            "{}, load {} to the laminae: simulated peak {} MPa at {} % strain",
            c.sample_id,
            c.orientation,
            fixed(peak, 2),
            fixed(100.0 * peak_at, 3)
        );
        if let Some(u) = lab_ucs {
            caption.push_str(&format!("; lab UCS {} MPa", fixed(u, 2)));
        }
        match (c.lab_e_mpa, sim_e) {
            (Some(l), Some(s)) => caption.push_str(&format!(
                "; modulus ours {} MPa, lab {} MPa",
                fixed(s, 0),
                fixed(l, 0)
            )),
            (None, _) => caption.push_str("; the paper prints no lab modulus for it"),
            (Some(l), None) => caption.push_str(&format!("; lab modulus {} MPa", fixed(l, 0))),
        }
        caption.push('.');
        curves.push(CurveFigure {
            file: format!("stress_strain_{}.svg", file_stem(&c.sample_id)),
            svg,
            caption,
        });
    }

    let mut pictures = Vec::new();
    for (i, p) in input.pictures.iter().enumerate() {
        let what = format!(
            "picture {} ({} {}, '{}')",
            i + 1,
            p.test.as_str(),
            p.orientation,
            p.caption
        );
        pictures.push(PictureFigure {
            test: p.test,
            orientation: p.orientation,
            file: format!(
                "failure_{}_{}_{}.svg",
                p.test.as_str(),
                p.orientation,
                i + 1
            ),
            svg: figures::inline_svg(&p.svg, &what)?,
            caption: p.caption.clone(),
        });
    }

    let objective = match &input.calibration {
        Some(cal) => figures::objective(&cal.iterations)?,
        None => None,
    };
    Ok(Figures {
        protocols: draw_protocol_figures(&input.protocols)?,
        fig17_ours,
        fig17_paper,
        point_load,
        curves,
        pictures,
        objective,
    })
}

/// Render every file of the report in memory, in the order they are to be put in place:
/// figures, tables, then `summary.json`, then `index.html`. Paths are relative to the
/// report directory.
pub fn render_files(input: &ReportInput) -> Result<Vec<OutFile>> {
    input.validate()?;
    let figures = draw_figures(input)?;
    let mut out = Vec::new();
    let fig = |name: &str, svg: &str| OutFile {
        path: Path::new(FIGURES_DIR).join(name),
        bytes: svg.as_bytes().to_vec(),
    };
    for (name, r) in [
        ("fig17_ours.svg", &figures.fig17_ours),
        ("fig17_paper.svg", &figures.fig17_paper),
        ("point_load_scatter.svg", &figures.point_load),
    ] {
        if let Some(r) = r {
            out.push(fig(name, &r.svg));
        }
    }
    for p in &figures.protocols {
        if let Some(r) = &p.fig17 {
            out.push(fig(&p.file, &r.svg));
        }
    }
    for c in &figures.curves {
        out.push(fig(&c.file, &c.svg));
    }
    for p in &figures.pictures {
        out.push(fig(&p.file, &p.svg));
    }
    if let Some(svg) = &figures.objective {
        out.push(fig("calibration_objective.svg", svg));
    }
    for t in tables::build(input, &figures) {
        out.push(OutFile {
            path: Path::new(TABLES_DIR).join(&t.name),
            bytes: t.to_csv().into_bytes(),
        });
    }
    out.push(OutFile {
        path: PathBuf::from(SUMMARY_FILE),
        bytes: Summary::from_input(input).to_json()?.into_bytes(),
    });
    out.push(OutFile {
        path: PathBuf::from(INDEX_FILE),
        bytes: html::render(input, &figures)?.into_bytes(),
    });
    let mut paths = BTreeSet::new();
    for f in &out {
        if !paths.insert(&f.path) {
            return Err(ReportError::Invalid(format!(
                "two report files would be named {} (a protocol key clashing with a fixed \
                 file name?)",
                f.path.display()
            )));
        }
    }
    Ok(out)
}

/// Write the report into `dir` (created if needed): `index.html`, `summary.json`,
/// `figures/*.svg`, `tables/*.csv`. Atomic per file, `summary.json` and `index.html` last;
/// on any error the files not yet replaced keep their previous content and no temporary
/// file is left. After success, `.svg` files in `figures/` and `.csv` files in `tables/`
/// that this report did not write (left by an earlier report) are removed.
pub fn write_report(input: &ReportInput, dir: &Path) -> Result<()> {
    write_report_with_hook(input, dir, &mut |_| Ok(()))
}

/// [`write_report`] with a hook called at each commit [`Stage`], for failure injection in tests.
pub(crate) fn write_report_with_hook(
    input: &ReportInput,
    dir: &Path,
    hook: &mut dyn FnMut(Stage) -> Result<()>,
) -> Result<()> {
    let files = render_files(input)?;
    atomic::commit(dir, &files, hook)?;
    let written: BTreeSet<PathBuf> = files.iter().map(|f| dir.join(&f.path)).collect();
    for (sub, ext) in [(FIGURES_DIR, "svg"), (TABLES_DIR, "csv")] {
        let sub = dir.join(sub);
        let entries = fs::read_dir(&sub).map_err(|e| ReportError::io(&sub, "list", e))?;
        for entry in entries {
            let entry = entry.map_err(|e| ReportError::io(&sub, "list", e))?;
            let path = entry.path();
            let ours = path.extension().is_some_and(|x| x == ext)
                && entry.file_type().is_ok_and(|t| t.is_file());
            if ours && !written.contains(&path) {
                fs::remove_file(&path).map_err(|e| ReportError::io(&path, "remove stale", e))?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod test_dir {
    //! Temporary directories for report tests.

    use std::path::PathBuf;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A fresh empty directory, removed on drop.
    pub struct TestDir {
        /// The directory.
        pub path: PathBuf,
    }

    impl TestDir {
        /// A new directory named after the test.
        pub fn new(name: &str) -> TestDir {
            static COUNTER: AtomicUsize = AtomicUsize::new(0);
            let n = COUNTER.fetch_add(1, Ordering::SeqCst);
            let path = std::env::temp_dir().join(format!(
                "shale-dem-report-{}-{}-{}",
                std::process::id(),
                n,
                name
            ));
            let _ = std::fs::remove_dir_all(&path);
            std::fs::create_dir_all(&path).expect("create a temp dir");
            TestDir { path }
        }
    }

    impl Drop for TestDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

#[cfg(test)]
mod tests;
