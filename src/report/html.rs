//! `index.html`: the tera template filled with a view of the input whose numbers are already
//! formatted for reading. Self-contained: CSS and SVG inline, no scripts, no network.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::data::Orientation;

use super::error::{ReportError, Result};
use super::format::{compact, duration, fixed, opt, percent, printed, sig, signed};
use super::model::{
    Calibration, CalibrationIteration, PlRow, ProtocolKind, ReportInput, StudyStats, TestKind,
    UcsRow,
};
use super::{Figures, ProtocolFigure};

/// The template, compiled into the binary.
pub const TEMPLATE: &str = include_str!("templates/index.html.tera");

/// Title of the paper the study reproduces (shown in the header and footer).
pub const PAPER_TITLE: &str =
    "Experimental Evaluation and Discrete Element Modeling of Shale Delamination Mechanism";

#[derive(Serialize)]
struct KeyValue {
    key: &'static str,
    value: String,
    mono: bool,
}

#[derive(Serialize)]
struct TocEntry {
    id: &'static str,
    title: &'static str,
}

#[derive(Serialize)]
struct PrimaryNote {
    title: String,
    anchor: String,
    is_fit: bool,
    meaning: &'static str,
}

#[derive(Serialize)]
struct Glance {
    ucs_r2: String,
    paper_r2_printed: String,
    paper_r2_recomputed: String,
    pl_r2: String,
    ucs_bias: String,
    ucs_rmse: String,
}

#[derive(Serialize)]
struct Table7Row {
    class: &'static str,
    source: &'static str,
    n: String,
    lab_mean: String,
    lab_sd: String,
    sim_mean: String,
    sim_sd: String,
    r2: String,
    pearson_r2: String,
    rmse: String,
    bias: String,
}

#[derive(Serialize)]
struct GroupRow {
    /// Which values the statistics are of (`simulated`, `leave-one-out`), when a table holds
    /// more than one kind.
    values: &'static str,
    /// First row of a new kind of values.
    values_start: bool,
    test: &'static str,
    orientation: String,
    unit: &'static str,
    n: String,
    lab_mean: String,
    lab_sd: String,
    sim_mean: String,
    sim_sd: String,
    r2: String,
    pearson_r2: String,
    rmse: String,
    bias: String,
    note: Option<String>,
}

#[derive(Serialize)]
struct Table8Row {
    sample_id: String,
    orientation: &'static str,
    lab: String,
    sim: String,
    diff: String,
    rel: String,
    loo: String,
    loo_diff: String,
    paper: String,
    paper_diff: String,
    lab_e: String,
    sim_e: String,
}

#[derive(Serialize)]
struct PlViewRow {
    sample_id: String,
    orientation: &'static str,
    lab_force: String,
    sim_force: String,
    rel: String,
    loo_force: String,
    loo_rel: String,
    lab_is50: String,
    sim_is50: String,
}

#[derive(Serialize)]
struct SvgItem {
    svg: String,
    caption: String,
}

#[derive(Serialize)]
struct PictureGroup {
    heading: String,
    orientation: &'static str,
    items: Vec<SvgItem>,
}

#[derive(Serialize)]
struct AnisotropyRow {
    test: &'static str,
    quantity: String,
    lab: String,
    sim: String,
    rel: String,
    paper: String,
}

#[derive(Serialize)]
struct AuditRow {
    table: String,
    sample_id: String,
    column: String,
    reported: String,
    recomputed: String,
    message: String,
}

#[derive(Serialize)]
struct AuditCount {
    table: String,
    column: String,
    count: usize,
}

#[derive(Serialize)]
struct MicroRow {
    off: bool,
    group: String,
    name: String,
    unit: String,
    value: String,
    paper: String,
    ratio: String,
}

#[derive(Serialize)]
struct TargetRow {
    name: String,
    unit: String,
    target: String,
    achieved: String,
    tolerance: String,
    rel: String,
    hit: bool,
    /// Why it was missed (`analysis::misses`), for a missed target.
    why: Option<String>,
}

#[derive(Serialize)]
struct ParameterRow {
    name: String,
    unit: String,
    initial: String,
    calibrated: String,
    /// `± x%`: the standard error from the search's own points, or a dash.
    search_se: String,
    lower: String,
    upper: String,
}

/// How many of a calibration's iterations are coarse (or full-size), and their first and
/// last objective.
fn stage(cal: &Calibration, coarse: bool) -> (usize, String, String) {
    let its: Vec<&CalibrationIteration> = cal
        .iterations
        .iter()
        .filter(|i| i.coarse == coarse)
        .collect();
    let text =
        |i: Option<&&CalibrationIteration>| i.map(|i| sig(i.objective, 3)).unwrap_or_default();
    (its.len(), text(its.first()), text(its.last()))
}

#[derive(Serialize)]
struct CalibrationView {
    method: String,
    hits: usize,
    n_targets: usize,
    /// Full-size iterations, and their first and last objective.
    iterations: usize,
    objective_first: String,
    objective_last: String,
    /// The same for a coarse stage before them (0 and empty when there is none).
    coarse_iterations: usize,
    coarse_first: String,
    coarse_last: String,
    targets: Vec<TargetRow>,
    /// Whether any target carries a `why`.
    missed_why: bool,
    parameters: Vec<ParameterRow>,
    objective_svg: Option<String>,
}

/// A scatter figure, drawn or not, and what it shows.
#[derive(Serialize)]
struct ScatterView {
    svg: Option<String>,
    missing: String,
    caption: String,
}

#[derive(Serialize)]
struct ProtocolSummaryRow {
    key: String,
    title: String,
    primary: bool,
    kind: &'static str,
    is_fit: bool,
    meaning: &'static str,
    ucs_r2: String,
    ucs_loo_r2: String,
    pl_r2: String,
    pl_loo_r2: String,
    ucs_bias: String,
    pl_bias: String,
}

#[derive(Serialize)]
struct ProtocolView {
    key: String,
    title: String,
    primary: bool,
    kind: &'static str,
    is_fit: bool,
    meaning: &'static str,
    description: String,
    loo_method: Option<String>,
    has_loo: bool,
    by_orientation: Vec<GroupRow>,
    table8: Vec<Table8Row>,
    point_load: Vec<PlViewRow>,
    fig17: ScatterView,
    fig17_file: String,
    budget: Option<BudgetView>,
}

/// One test's R2 budget, each share a fraction of the lab's total sum of squares (the four
/// add up to 1 - R2).
#[derive(Serialize)]
struct BudgetRow {
    test: &'static str,
    r2: String,
    r2_unpaired: String,
    r2_group_means: String,
    r2_ceiling: String,
    lab_share: String,
    bias_share: String,
    twins_share: String,
    cross_share: String,
}

/// One test and orientation of a budget: lab against twins.
#[derive(Serialize)]
struct BudgetGroupRow {
    test: &'static str,
    orientation: &'static str,
    unit: &'static str,
    n: usize,
    lab: String,
    sim: String,
    mean_ratio: String,
    mean_p: String,
    scatter_ratio: String,
    scatter_p: String,
    verdict: String,
}

#[derive(Serialize)]
struct BudgetView {
    rows: Vec<BudgetRow>,
    groups: Vec<BudgetGroupRow>,
    findings: Vec<String>,
}

fn budget_view(budgets: &[Option<crate::analysis::R2Budget>; 2]) -> Option<BudgetView> {
    use crate::analysis::budget::p_text;
    let mut view = BudgetView {
        rows: Vec::new(),
        groups: Vec::new(),
        findings: Vec::new(),
    };
    for (b, test, quantity, unit, d) in [
        (&budgets[0], "UCS", "UCS", "MPa", 2),
        (&budgets[1], "Point load", "Point-load force", "kN", 3),
    ] {
        let Some(b) = b else { continue };
        let share = |ss: f64| fixed(ss / b.ss_total, 3);
        view.rows.push(BudgetRow {
            test,
            r2: fixed(b.r2, 3),
            r2_unpaired: fixed(b.r2_unpaired, 3),
            r2_group_means: fixed(b.r2_group_means, 3),
            r2_ceiling: fixed(b.r2_ceiling, 3),
            lab_share: share(b.ss_lab_scatter),
            bias_share: share(b.ss_group_bias),
            twins_share: share(b.ss_sim_scatter),
            cross_share: share(b.ss_cross),
        });
        for g in &b.groups {
            let verdict = match (g.mean_differs, g.scatter_differs) {
                (true, true) => "biased; scatter differs",
                (true, false) => "biased",
                (false, true) => "scatter differs",
                (false, false) => "no difference found",
            };
            view.groups.push(BudgetGroupRow {
                test,
                orientation: g.orientation.as_str(),
                unit,
                n: g.n,
                lab: format!("{} \u{b1} {}", fixed(g.lab_mean, d), fixed(g.lab_sd, d)),
                sim: format!("{} \u{b1} {}", fixed(g.sim_mean, d), fixed(g.sim_sd, d)),
                mean_ratio: fixed(g.mean_ratio, 2),
                mean_p: p_text(g.mean_p),
                scatter_ratio: fixed(g.scatter_ratio, 2),
                scatter_p: p_text(g.scatter_p),
                verdict: verdict.to_string(),
            });
        }
        view.findings.extend(b.findings(quantity, unit, d));
    }
    (!view.rows.is_empty()).then_some(view)
}

#[derive(Serialize)]
struct ProtocolsView {
    /// The R2 ceilings of UCS and point load (`analysis::budget`: the lab's scatter within
    /// an orientation, the same for every prediction), when a prediction gives them.
    ceiling_ucs: Option<String>,
    ceiling_pl: Option<String>,
    r2_printed: String,
    r2_recomputed: String,
    recomputed_bias: String,
    summary: Vec<ProtocolSummaryRow>,
    list: Vec<ProtocolView>,
}

#[derive(Serialize)]
struct View {
    toc: Vec<TocEntry>,
    /// Section number of each section id.
    num: BTreeMap<&'static str, usize>,
    primary: Option<PrimaryNote>,
    protocols: Option<ProtocolsView>,
    title: &'static str,
    subtitle: String,
    paper_title: &'static str,
    code_version: String,
    created: String,
    glance: Glance,
    provenance: Vec<KeyValue>,
    table7: Vec<Table7Row>,
    by_orientation: Vec<GroupRow>,
    table8: Vec<Table8Row>,
    fig17_ours: ScatterView,
    fig17_paper: ScatterView,
    point_load: Vec<PlViewRow>,
    pl_scatter: ScatterView,
    curves: Vec<SvgItem>,
    curves_missing: String,
    pictures: Vec<PictureGroup>,
    anisotropy: Vec<AnisotropyRow>,
    discrepancy: Vec<String>,
    audit_count: usize,
    audit: Vec<AuditRow>,
    audit_counts: Vec<AuditCount>,
    micro: Vec<MicroRow>,
    calibration: Option<CalibrationView>,
}

const DASH: &str = "\u{2014}";

fn stats_strings(s: &crate::analysis::Stats, d: usize) -> [String; 8] {
    [
        fixed(s.lab_mean, d),
        fixed(s.lab_sd, d),
        fixed(s.sim_mean, d),
        fixed(s.sim_sd, d),
        fixed(s.r2, 4),
        fixed(s.pearson_r2, 4),
        fixed(s.rmse, d),
        signed(s.bias, d),
    ]
}

fn table7_row(class: &'static str, source: &'static str, s: &crate::analysis::Stats) -> Table7Row {
    let [lab_mean, lab_sd, sim_mean, sim_sd, r2, pearson_r2, rmse, bias] = stats_strings(s, 2);
    Table7Row {
        class,
        source,
        n: s.n.to_string(),
        lab_mean,
        lab_sd,
        sim_mean,
        sim_sd,
        r2,
        pearson_r2,
        rmse,
        bias,
    }
}

#[allow(clippy::too_many_arguments)]
fn group_row(
    values: &'static str,
    test: TestKind,
    orientation: String,
    unit: &'static str,
    n: usize,
    stats: Option<&crate::analysis::Stats>,
    note: Option<String>,
    decimals: usize,
) -> GroupRow {
    let empty = || std::array::from_fn(|_| String::new());
    let [lab_mean, lab_sd, sim_mean, sim_sd, r2, pearson_r2, rmse, bias] = match stats {
        Some(s) => stats_strings(s, decimals),
        None => empty(),
    };
    GroupRow {
        values,
        values_start: false,
        test: test.title(),
        orientation,
        unit,
        n: n.to_string(),
        lab_mean,
        lab_sd,
        sim_mean,
        sim_sd,
        r2,
        pearson_r2,
        rmse,
        bias,
        note: if stats.is_none() {
            Some(note.unwrap_or_else(|| "no statistics".to_string()))
        } else {
            None
        },
    }
}

/// The statistics table by test and orientation (all specimens first, then each
/// orientation), labelled with `values` (empty for a table of one kind).
fn group_rows(st: &StudyStats, values: &'static str) -> Vec<GroupRow> {
    let mut rows = Vec::new();
    for (test, unit, all, d) in [
        (TestKind::Ucs, "MPa", &st.ucs, 2),
        (TestKind::PointLoad, "kN", &st.point_load, 3),
    ] {
        rows.push(group_row(
            values,
            test,
            "all".to_string(),
            unit,
            all.n,
            Some(all),
            None,
            d,
        ));
        for g in st.by_orientation.iter().filter(|g| g.test == test) {
            rows.push(group_row(
                values,
                test,
                g.orientation.as_str().to_string(),
                unit,
                g.n,
                g.stats.as_ref(),
                g.unavailable.clone(),
                d,
            ));
        }
    }
    if let Some(first) = rows.first_mut() {
        first.values_start = true;
    }
    rows
}

/// Table 8 rows, with each specimen's leave-one-out prediction (aligned with `rows`) when
/// given.
fn table8_rows(rows: &[UcsRow], loo: Option<&[f64]>) -> Vec<Table8Row> {
    rows.iter()
        .enumerate()
        .map(|(i, r)| {
            let l = loo.map(|v| v[i]);
            Table8Row {
                sample_id: r.sample_id.clone(),
                orientation: r.orientation.as_str(),
                lab: fixed(r.lab_mpa, 2),
                sim: fixed(r.sim_mpa, 2),
                diff: signed(r.sim_mpa - r.lab_mpa, 2),
                rel: percent((r.sim_mpa - r.lab_mpa) / r.lab_mpa, 1),
                loo: opt(l, |x| fixed(x, 2)),
                loo_diff: opt(l.map(|x| x - r.lab_mpa), |x| signed(x, 2)),
                paper: opt(r.paper_pfc_mpa, |x| fixed(x, 2)),
                paper_diff: opt(r.paper_pfc_mpa.map(|x| x - r.lab_mpa), |x| signed(x, 2)),
                lab_e: opt(r.lab_e_mpa, |x| fixed(x, 0)),
                sim_e: fixed(r.sim_e_mpa, 0),
            }
        })
        .collect()
}

/// Point-load rows, with each specimen's leave-one-out failure load (aligned with `rows`)
/// when given.
fn pl_rows(rows: &[PlRow], loo: Option<&[f64]>) -> Vec<PlViewRow> {
    rows.iter()
        .enumerate()
        .map(|(i, r)| {
            let l = loo.map(|v| v[i]);
            PlViewRow {
                sample_id: r.sample_id.clone(),
                orientation: r.orientation.as_str(),
                lab_force: fixed(r.lab_force_kn, 3),
                sim_force: fixed(r.sim_force_kn, 3),
                rel: percent((r.sim_force_kn - r.lab_force_kn) / r.lab_force_kn, 1),
                loo_force: opt(l, |x| fixed(x, 3)),
                loo_rel: opt(l.map(|x| (x - r.lab_force_kn) / r.lab_force_kn), |x| {
                    percent(x, 1)
                }),
                lab_is50: fixed(r.lab_is50_mpa, 3),
                sim_is50: fixed(r.sim_is50_mpa, 3),
            }
        })
        .collect()
}

fn scatter_view(
    figure: Option<&super::RenderedScatter>,
    missing: &str,
    caption: String,
) -> ScatterView {
    ScatterView {
        svg: figure.map(|r| r.svg.clone()),
        missing: missing.to_string(),
        caption,
    }
}

/// The protocols section: the summary table next to the paper's R2, then each protocol's
/// Tables 7-8, point load and Figure 17.
fn protocols_view(input: &ReportInput, figures: &[ProtocolFigure]) -> Option<ProtocolsView> {
    if input.protocols.is_empty() {
        return None;
    }
    let r2 = |x: f64| fixed(x, 4);
    let summary = input
        .protocols
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let loo = p.loo.as_ref().map(|l| &l.stats);
            ProtocolSummaryRow {
                key: p.key.clone(),
                title: p.title.clone(),
                primary: i == 0,
                kind: p.kind.as_str(),
                is_fit: p.kind == ProtocolKind::Fit,
                meaning: p.kind.meaning(),
                ucs_r2: r2(p.stats.ucs.r2),
                ucs_loo_r2: opt(loo.map(|l| l.ucs.r2), r2),
                pl_r2: r2(p.stats.point_load.r2),
                pl_loo_r2: opt(loo.map(|l| l.point_load.r2), r2),
                ucs_bias: signed(p.stats.ucs.bias, 2),
                pl_bias: signed(p.stats.point_load.bias, 3),
            }
        })
        .collect();
    // Each protocol's budgets, computed once: its section and the ceiling row use them.
    let budgets: Vec<_> = input.protocols.iter().map(|p| p.budgets()).collect();
    let list = input
        .protocols
        .iter()
        .zip(&budgets)
        .zip(figures)
        .enumerate()
        .map(|(i, ((p, budgets), f))| {
            let loo = p.loo.as_ref();
            let mut by_orientation = group_rows(&p.stats, "simulated");
            if let Some(l) = loo {
                by_orientation.extend(group_rows(&l.stats, "leave-one-out"));
            }
            let drawn = f.fig17.as_ref();
            let mut caption = format!(
                "{}: lab UCS against the simulated twin of each specimen ({}: {})",
                p.title,
                p.kind.as_str(),
                p.kind.meaning()
            );
            if let Some(r) = drawn {
                caption.push_str(&format!(
                    "; filled markers, R\u{b2} (1:1) = {}",
                    fixed(r.summary.stats.r2, 4)
                ));
                if let Some(l) = &r.loo_summary {
                    caption.push_str(&format!(
                        "; open markers: leave-one-out predictions, R\u{b2} (1:1) = {}",
                        fixed(l.stats.r2, 4)
                    ));
                }
            }
            caption.push('.');
            ProtocolView {
                key: p.key.clone(),
                title: p.title.clone(),
                primary: i == 0,
                kind: p.kind.as_str(),
                is_fit: p.kind == ProtocolKind::Fit,
                meaning: p.kind.meaning(),
                description: p.description.clone(),
                loo_method: loo.map(|l| l.method.clone()),
                has_loo: loo.is_some(),
                by_orientation,
                table8: table8_rows(&p.ucs, loo.map(|l| l.ucs_sim_mpa.as_slice())),
                point_load: pl_rows(&p.point_load, loo.map(|l| l.pl_sim_kn.as_slice())),
                fig17: scatter_view(
                    drawn,
                    "the simulated UCS values give no statistics (too few or no spread)",
                    caption,
                ),
                fig17_file: f.file.clone(),
                budget: budget_view(budgets),
            }
        })
        .collect();
    let ceiling = |k: usize| {
        budgets
            .iter()
            .find_map(|b: &[Option<_>; 2]| b[k].as_ref().map(|b| fixed(b.r2_ceiling, 4)))
    };
    Some(ProtocolsView {
        ceiling_ucs: ceiling(0),
        ceiling_pl: ceiling(1),
        r2_printed: printed(input.paper.r2_printed),
        r2_recomputed: r2(input.paper.table8_recomputed.r2),
        recomputed_bias: signed(input.paper.table8_recomputed.bias, 2),
        summary,
        list,
    })
}

/// The sections of the page, in order, with the titles of the table of contents.
/// The run's wall time, and what it does not include: twins read back from the cache of an
/// earlier run were not simulated in it.
fn wall_time(p: &crate::report::model::Provenance) -> String {
    let t = duration(p.wall_time_s);
    match (p.simulations, p.resumed) {
        (0, _) => t,
        (n, 0) => format!("{t} ({n} simulations, all run)"),
        (n, r) if r == n => format!(
            "{t} (all {n} simulations read back from the twin cache of an earlier run with \
             the same configuration and code: this is the time to read them, not to run them)"
        ),
        (n, r) => format!(
            "{t} ({} of {n} simulations run; {r} read back from the twin cache of an earlier \
             run with the same configuration and code)",
            n - r
        ),
    }
}

fn sections(input: &ReportInput) -> Vec<TocEntry> {
    let mut toc = Vec::new();
    let mut add = |id, title| toc.push(TocEntry { id, title });
    add("provenance", "Provenance");
    add("table7", "Table 7: summary statistics");
    add("table8", "Table 8: UCS per specimen");
    add("fig17", "Figure 17: lab vs simulated UCS");
    add("point-load", "Point load");
    if !input.protocols.is_empty() {
        add("protocols", "Protocols: does R\u{b2} = 0.99 reproduce?");
    }
    add("curves", "Stress\u{2013}strain curves");
    add("pictures", "Failure pictures");
    add("anisotropy", "Anisotropy");
    add("discrepancy", "What the simulation gets wrong and why");
    add("audit", "Lab-data audit");
    add("micro", "Micro-parameters");
    if input.calibration.is_some() {
        add("calibration", "Calibration");
    }
    toc
}

fn build_view(input: &ReportInput, figures: &Figures) -> Result<View> {
    let p = &input.provenance;
    let st = &input.stats;
    let paper = &input.paper;
    let provenance = vec![
        KeyValue {
            key: "Configuration SHA-256",
            value: p.config_sha256.clone(),
            mono: true,
        },
        KeyValue {
            key: "Git commit",
            value: p.git_commit.clone(),
            mono: true,
        },
        KeyValue {
            key: "Seed",
            value: p.seed.to_string(),
            mono: true,
        },
        KeyValue {
            key: "Code version",
            value: format!("shale-dem {}", p.code_version),
            mono: false,
        },
        KeyValue {
            key: "Wall time",
            value: wall_time(p),
            mono: false,
        },
        KeyValue {
            key: "Created",
            value: p.created.clone(),
            mono: false,
        },
        KeyValue {
            key: "Specimens",
            value: format!(
                "{} UCS, {} point load (each with one simulated twin)",
                input.ucs.len(),
                input.point_load.len()
            ),
            mono: false,
        },
    ];

    let t7p = &paper.table7_printed;
    let table7 = vec![
        table7_row("ours", "This study: lab vs our DEM", &st.ucs),
        Table7Row {
            class: "paper-printed",
            source: "Paper: Table 7 as printed",
            n: DASH.to_string(),
            lab_mean: printed(t7p.lab_mean_mpa),
            lab_sd: printed(t7p.lab_sd_mpa),
            sim_mean: printed(t7p.pfc_mean_mpa),
            sim_sd: printed(t7p.pfc_sd_mpa),
            r2: printed(paper.r2_printed),
            pearson_r2: DASH.to_string(),
            rmse: DASH.to_string(),
            bias: DASH.to_string(),
        },
        table7_row(
            "paper-recomputed",
            "Paper: recomputed from its Table 8",
            &paper.table8_recomputed,
        ),
    ];

    let by_orientation = group_rows(st, "");
    let table8 = table8_rows(&input.ucs, None);
    let point_load = pl_rows(&input.point_load, None);

    let curves: Vec<SvgItem> = figures
        .curves
        .iter()
        .map(|c| SvgItem {
            svg: c.svg.clone(),
            caption: c.caption.clone(),
        })
        .collect();
    let curves_missing: Vec<&str> = input
        .ucs
        .iter()
        .filter(|r| !input.curves.iter().any(|c| c.sample_id == r.sample_id))
        .map(|r| r.sample_id.as_str())
        .collect();

    let mut pictures = Vec::new();
    for test in TestKind::ALL {
        for orientation in Orientation::ALL {
            let items = figures
                .pictures
                .iter()
                .filter(|p| p.test == test && p.orientation == orientation)
                .map(|p| SvgItem {
                    svg: p.svg.clone(),
                    caption: p.caption.clone(),
                })
                .collect();
            pictures.push(PictureGroup {
                heading: format!("{}, load {} to the laminae", test.title(), orientation),
                orientation: orientation.as_str(),
                items,
            });
        }
    }

    let anisotropy = [
        (TestKind::Ucs, &input.anisotropy.ucs),
        (TestKind::PointLoad, &input.anisotropy.point_load),
    ]
    .iter()
    .map(|(test, a)| AnisotropyRow {
        test: test.title(),
        quantity: a.quantity.clone(),
        lab: fixed(a.lab, 2),
        sim: fixed(a.sim, 2),
        rel: percent((a.sim - a.lab) / a.lab, 1),
        paper: opt(a.paper_pfc, |x| fixed(x, 2)),
    })
    .collect();

    let audit = input
        .audit
        .iter()
        .map(|f| AuditRow {
            table: f.table.clone(),
            sample_id: f.sample_id.clone(),
            column: f.column.clone(),
            reported: compact(f.reported, 4),
            recomputed: compact(f.recomputed, 4),
            message: f.message.clone(),
        })
        .collect();

    let mut audit_counts: Vec<AuditCount> = Vec::new();
    for f in &input.audit {
        match audit_counts
            .iter_mut()
            .find(|c| c.table == f.table && c.column == f.column)
        {
            Some(c) => c.count += 1,
            None => audit_counts.push(AuditCount {
                table: f.table.clone(),
                column: f.column.clone(),
                count: 1,
            }),
        }
    }

    let micro = input
        .micro_parameters
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let ratio = m.paper_value.filter(|pv| *pv != 0.0).map(|pv| m.value / pv);
            let same_group = i > 0 && input.micro_parameters[i - 1].group == m.group;
            MicroRow {
                off: ratio.is_some_and(|r| !(0.9..=1.1).contains(&r)),
                group: if same_group {
                    String::new()
                } else {
                    m.group.clone()
                },
                name: m.name.clone(),
                unit: m.unit.clone(),
                value: compact(m.value, 4),
                paper: opt(m.paper_value, |x| compact(x, 4)),
                ratio: opt(ratio, |r| fixed(r, 2)),
            }
        })
        .collect();

    let calibration = input.calibration.as_ref().map(|cal| {
        let (iterations, objective_first, objective_last) = stage(cal, false);
        let (coarse_iterations, coarse_first, coarse_last) = stage(cal, true);
        CalibrationView {
            method: cal.method.clone(),
            hits: cal.targets.iter().filter(|t| t.hit).count(),
            n_targets: cal.targets.len(),
            iterations,
            objective_first,
            objective_last,
            coarse_iterations,
            coarse_first,
            coarse_last,
            targets: cal
                .targets
                .iter()
                .map(|t| TargetRow {
                    name: t.name.clone(),
                    unit: t.unit.clone(),
                    target: compact(t.target, 4),
                    achieved: compact(t.achieved, 4),
                    tolerance: compact(t.tolerance, 3),
                    rel: if t.target != 0.0 {
                        percent((t.achieved - t.target) / t.target, 1)
                    } else {
                        signed(t.achieved - t.target, 3)
                    },
                    hit: t.hit,
                    why: t.why.clone(),
                })
                .collect(),
            missed_why: cal.targets.iter().any(|t| t.why.is_some()),
            parameters: cal
                .parameters
                .iter()
                .map(|p| ParameterRow {
                    name: p.name.clone(),
                    unit: p.unit.clone(),
                    initial: compact(p.initial, 4),
                    calibrated: compact(p.calibrated, 4),
                    search_se: opt(p.search_se, |x| format!("± {:.1}%", 100.0 * x)),
                    lower: opt(p.lower, |x| compact(x, 4)),
                    upper: opt(p.upper, |x| compact(x, 4)),
                })
                .collect(),
            objective_svg: figures.objective.clone(),
        }
    });

    let toc = sections(input);
    let num = toc.iter().enumerate().map(|(i, t)| (t.id, i + 1)).collect();
    let primary = input.protocols.first().map(|p| PrimaryNote {
        title: p.title.clone(),
        anchor: format!("protocol-{}", p.key),
        is_fit: p.kind == ProtocolKind::Fit,
        meaning: p.kind.meaning(),
    });

    Ok(View {
        toc,
        num,
        primary,
        protocols: protocols_view(input, &figures.protocols),
        title: "Laminated shale: DEM reproduction against the laboratory and the paper's PFC2D",
        subtitle: format!(
            "{} UCS and {} point-load specimens, each simulated by its own bonded-disc twin; \
             compared with the lab results and with the paper's PFC2D numbers.",
            input.ucs.len(),
            input.point_load.len()
        ),
        paper_title: PAPER_TITLE,
        code_version: p.code_version.clone(),
        created: p.created.clone(),
        glance: Glance {
            ucs_r2: fixed(st.ucs.r2, 3),
            paper_r2_printed: printed(paper.r2_printed),
            paper_r2_recomputed: fixed(paper.table8_recomputed.r2, 3),
            pl_r2: fixed(st.point_load.r2, 3),
            ucs_bias: format!("{} MPa", signed(st.ucs.bias, 2)),
            ucs_rmse: format!("{} MPa", fixed(st.ucs.rmse, 2)),
        },
        provenance,
        table7,
        by_orientation,
        table8,
        fig17_ours: scatter_view(
            figures.fig17_ours.as_ref(),
            "the simulated UCS values give no statistics (too few or no spread)",
            "This study: lab UCS against our DEM twin of each specimen.".to_string(),
        ),
        fig17_paper: scatter_view(
            figures.fig17_paper.as_ref(),
            "fewer than two specimens have a paper PFC2D value",
            "The paper's Table 8: lab UCS against its PFC2D result, redrawn the same way on \
             the same axes."
                .to_string(),
        ),
        point_load,
        pl_scatter: scatter_view(
            figures.point_load.as_ref(),
            "the point-load values give no statistics",
            "Point-load failure load, lab against simulated; markers, lines and statistics as \
             in Figure 17."
                .to_string(),
        ),
        curves,
        curves_missing: curves_missing.join(", "),
        pictures,
        anisotropy,
        discrepancy: input.discrepancy.clone(),
        audit_count: input.audit.len(),
        audit,
        audit_counts,
        micro,
        calibration,
    })
}

/// A tera error with its causes, on one line.
fn template_error(e: tera::Error) -> ReportError {
    let mut text = e.to_string();
    let mut source = std::error::Error::source(&e);
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    ReportError::Template(text)
}

/// Render `index.html`.
pub(crate) fn render(input: &ReportInput, figures: &Figures) -> Result<String> {
    let view = build_view(input, figures)?;
    let mut tera = tera::Tera::default();
    // Registered as `.html` so that tera escapes every value; SVG is marked `safe`.
    tera.add_raw_template("index.html", TEMPLATE)
        .map_err(template_error)?;
    let context = tera::Context::from_serialize(&view).map_err(template_error)?;
    tera.render("index.html", &context).map_err(template_error)
}
