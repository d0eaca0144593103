//! `tables/*.csv`: every number the report shows, at full precision (the HTML rounds).
//!
//! One header line, comma-separated, text quoted when it holds a comma, quote or line break;
//! units in the column names; an empty cell where a value is absent.

use crate::data::Orientation;

use super::figures::ScatterSummary;
use super::format::{csv_num, csv_opt};
use super::model::{PlRow, Protocol, ReportInput, StudyStats, TestKind, UcsRow};
use super::Figures;

/// A CSV table in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvTable {
    /// File name inside `tables/`.
    pub name: String,
    /// Column names.
    pub header: Vec<String>,
    /// Rows of cells, as many as the header.
    pub rows: Vec<Vec<String>>,
}

/// Quote a cell if it needs it.
fn cell(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

impl CsvTable {
    fn new(name: &str, header: &[&str]) -> CsvTable {
        CsvTable {
            name: name.to_string(),
            header: header.iter().map(|h| h.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    fn push(&mut self, row: Vec<String>) {
        debug_assert_eq!(row.len(), self.header.len(), "{}", self.name);
        self.rows.push(row);
    }

    /// The CSV text (LF line ends, final newline).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        for line in std::iter::once(&self.header).chain(&self.rows) {
            let cells: Vec<String> = line.iter().map(|c| cell(c)).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }
}

fn s(text: &str) -> String {
    text.to_string()
}

fn orientation(o: Orientation) -> String {
    o.as_str().to_string()
}

const STATS_COLUMNS: [&str; 9] = [
    "n",
    "lab_mean",
    "lab_sd",
    "sim_mean",
    "sim_sd",
    "r2",
    "pearson_r2",
    "rmse",
    "bias",
];

fn stats_cells(st: &crate::analysis::Stats) -> Vec<String> {
    vec![
        st.n.to_string(),
        csv_num(st.lab_mean),
        csv_num(st.lab_sd),
        csv_num(st.sim_mean),
        csv_num(st.sim_sd),
        csv_num(st.r2),
        csv_num(st.pearson_r2),
        csv_num(st.rmse),
        csv_num(st.bias),
    ]
}

fn fit_row(figure: &str, x: &str, y: &str, r: &ScatterSummary) -> Vec<String> {
    vec![
        s(figure),
        s(x),
        s(y),
        r.stats.n.to_string(),
        csv_num(r.fit.slope),
        csv_num(r.fit.intercept),
        csv_num(r.stats.r2),
        csv_num(r.stats.pearson_r2),
    ]
}

/// Columns of a statistics table after `test, orientation, unit`.
fn stats_header(lead: &[&'static str]) -> Vec<&'static str> {
    let mut header = lead.to_vec();
    header.extend(["test", "orientation", "unit"]);
    header.extend(STATS_COLUMNS);
    header.push("unavailable");
    header
}

/// Statistics per test (all specimens, then per orientation), one row each.
fn stats_rows(st: &StudyStats) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for (test, unit, all) in [
        (TestKind::Ucs, "MPa", &st.ucs),
        (TestKind::PointLoad, "kN", &st.point_load),
    ] {
        let mut row = vec![s(test.as_str()), s("all"), s(unit)];
        row.extend(stats_cells(all));
        row.push(String::new());
        rows.push(row);
        for g in st.by_orientation.iter().filter(|g| g.test == test) {
            let mut row = vec![s(test.as_str()), orientation(g.orientation), s(unit)];
            match &g.stats {
                Some(x) => row.extend(stats_cells(x)),
                None => {
                    row.push(g.n.to_string());
                    row.extend(std::iter::repeat_n(String::new(), STATS_COLUMNS.len() - 1));
                }
            }
            row.push(g.unavailable.clone().unwrap_or_default());
            rows.push(row);
        }
    }
    rows
}

/// Table 8: UCS per specimen, with the leave-one-out prediction of each (aligned with
/// `rows`) when given.
fn table8(name: &str, rows: &[UcsRow], loo: Option<&[f64]>) -> CsvTable {
    let mut header = vec![
        "sample_id",
        "orientation",
        "lab_mpa",
        "sim_mpa",
        "sim_minus_lab_mpa",
        "sim_relative_error",
    ];
    if loo.is_some() {
        header.extend(["loo_sim_mpa", "loo_minus_lab_mpa", "loo_relative_error"]);
    }
    header.extend([
        "paper_pfc_mpa",
        "paper_pfc_minus_lab_mpa",
        "lab_e_mpa",
        "sim_e_mpa",
    ]);
    let mut t8 = CsvTable::new(name, &header);
    for (i, r) in rows.iter().enumerate() {
        let mut row = vec![
            r.sample_id.clone(),
            orientation(r.orientation),
            csv_num(r.lab_mpa),
            csv_num(r.sim_mpa),
            csv_num(r.sim_mpa - r.lab_mpa),
            csv_num((r.sim_mpa - r.lab_mpa) / r.lab_mpa),
        ];
        if let Some(loo) = loo {
            let x = loo[i];
            row.extend([
                csv_num(x),
                csv_num(x - r.lab_mpa),
                csv_num((x - r.lab_mpa) / r.lab_mpa),
            ]);
        }
        row.extend([
            csv_opt(r.paper_pfc_mpa),
            csv_opt(r.paper_pfc_mpa.map(|p| p - r.lab_mpa)),
            csv_opt(r.lab_e_mpa),
            csv_num(r.sim_e_mpa),
        ]);
        t8.push(row);
    }
    t8
}

/// Point load per specimen, with the leave-one-out prediction of each failure load (aligned
/// with `rows`) when given.
fn point_load_table(name: &str, rows: &[PlRow], loo: Option<&[f64]>) -> CsvTable {
    let mut header = vec![
        "sample_id",
        "orientation",
        "lab_force_kn",
        "sim_force_kn",
        "sim_force_relative_error",
    ];
    if loo.is_some() {
        header.extend(["loo_sim_force_kn", "loo_force_relative_error"]);
    }
    header.extend(["lab_is50_mpa", "sim_is50_mpa"]);
    let mut pl = CsvTable::new(name, &header);
    for (i, r) in rows.iter().enumerate() {
        let mut row = vec![
            r.sample_id.clone(),
            orientation(r.orientation),
            csv_num(r.lab_force_kn),
            csv_num(r.sim_force_kn),
            csv_num((r.sim_force_kn - r.lab_force_kn) / r.lab_force_kn),
        ];
        if let Some(loo) = loo {
            let x = loo[i];
            row.extend([csv_num(x), csv_num((x - r.lab_force_kn) / r.lab_force_kn)]);
        }
        row.extend([csv_num(r.lab_is50_mpa), csv_num(r.sim_is50_mpa)]);
        pl.push(row);
    }
    pl
}

/// `protocols.csv`: one row per protocol, its agreement and that of its leave-one-out
/// predictions (empty cells without them).
fn protocols_table(protocols: &[Protocol]) -> CsvTable {
    let mut t = CsvTable::new(
        "protocols.csv",
        &[
            "key",
            "title",
            "kind",
            "primary",
            "ucs_n",
            "ucs_r2",
            "ucs_loo_r2",
            "ucs_bias_mpa",
            "ucs_loo_bias_mpa",
            "pl_n",
            "pl_r2",
            "pl_loo_r2",
            "pl_bias_kn",
            "pl_loo_bias_kn",
        ],
    );
    for (i, p) in protocols.iter().enumerate() {
        let loo = p.loo.as_ref().map(|l| &l.stats);
        t.push(vec![
            p.key.clone(),
            p.title.clone(),
            s(p.kind.as_str()),
            (i == 0).to_string(),
            p.stats.ucs.n.to_string(),
            csv_num(p.stats.ucs.r2),
            csv_opt(loo.map(|l| l.ucs.r2)),
            csv_num(p.stats.ucs.bias),
            csv_opt(loo.map(|l| l.ucs.bias)),
            p.stats.point_load.n.to_string(),
            csv_num(p.stats.point_load.r2),
            csv_opt(loo.map(|l| l.point_load.r2)),
            csv_num(p.stats.point_load.bias),
            csv_opt(loo.map(|l| l.point_load.bias)),
        ]);
    }
    t
}

/// The tables of each protocol: `protocols.csv`, and per protocol `table8_<key>.csv`,
/// `point_load_<key>.csv` and `stats_<key>.csv` (its statistics and, when it has them, those
/// of its leave-one-out predictions). Nothing without protocols.
fn protocol_tables(protocols: &[Protocol]) -> Vec<CsvTable> {
    if protocols.is_empty() {
        return Vec::new();
    }
    let mut tables = vec![protocols_table(protocols)];
    for p in protocols {
        let loo_ucs = p.loo.as_ref().map(|l| l.ucs_sim_mpa.as_slice());
        let loo_pl = p.loo.as_ref().map(|l| l.pl_sim_kn.as_slice());
        tables.push(table8(&format!("table8_{}.csv", p.key), &p.ucs, loo_ucs));
        tables.push(point_load_table(
            &format!("point_load_{}.csv", p.key),
            &p.point_load,
            loo_pl,
        ));
        let mut st = CsvTable::new(&format!("stats_{}.csv", p.key), &stats_header(&["values"]));
        for (values, stats) in std::iter::once(("simulated", &p.stats))
            .chain(p.loo.as_ref().map(|l| ("leave-one-out", &l.stats)))
        {
            for row in stats_rows(stats) {
                let mut full = vec![s(values)];
                full.extend(row);
                st.push(full);
            }
        }
        tables.push(st);
    }
    tables
}

/// All tables of the report.
pub(crate) fn build(input: &ReportInput, figures: &Figures) -> Vec<CsvTable> {
    let mut tables = Vec::new();

    // Provenance.
    let p = &input.provenance;
    let mut pv = CsvTable::new("provenance.csv", &["key", "value"]);
    for (k, v) in [
        ("config_sha256", p.config_sha256.clone()),
        ("git_commit", p.git_commit.clone()),
        ("seed", p.seed.to_string()),
        ("code_version", p.code_version.clone()),
        ("wall_time_s", csv_num(p.wall_time_s)),
        ("simulations", p.simulations.to_string()),
        ("resumed_from_cache", p.resumed.to_string()),
        ("created", p.created.clone()),
    ] {
        pv.push(vec![s(k), v]);
    }
    tables.push(pv);

    // Table 7: ours next to the paper's printed and recomputed numbers.
    let mut t7 = CsvTable::new(
        "table7_ucs.csv",
        &[
            "source",
            "n",
            "lab_mean_mpa",
            "lab_sd_mpa",
            "sim_mean_mpa",
            "sim_sd_mpa",
            "r2",
            "pearson_r2",
            "rmse_mpa",
            "bias_mpa",
        ],
    );
    let mut ours = vec![s("this study (lab vs our DEM)")];
    ours.extend(stats_cells(&input.stats.ucs));
    t7.push(ours);
    let p = &input.paper.table7_printed;
    t7.push(vec![
        s("paper, Table 7 as printed (R2 from the abstract)"),
        String::new(),
        csv_num(p.lab_mean_mpa.value),
        csv_num(p.lab_sd_mpa.value),
        csv_num(p.pfc_mean_mpa.value),
        csv_num(p.pfc_sd_mpa.value),
        csv_num(input.paper.r2_printed.value),
        String::new(),
        String::new(),
        String::new(),
    ]);
    let mut recomputed = vec![s("paper, recomputed from Table 8 (lab vs PFC)")];
    recomputed.extend(stats_cells(&input.paper.table8_recomputed));
    t7.push(recomputed);
    tables.push(t7);

    // Statistics per test and orientation.
    let mut st = CsvTable::new("stats.csv", &stats_header(&[]));
    for row in stats_rows(&input.stats) {
        st.push(row);
    }
    tables.push(st);

    // Table 8: per specimen.
    tables.push(table8("table8_ucs.csv", &input.ucs, None));

    // Point load.
    tables.push(point_load_table("point_load.csv", &input.point_load, None));

    // Fit lines and R2 of the scatter figures.
    let mut fits = CsvTable::new(
        "fit_lines.csv",
        &[
            "figure",
            "x",
            "y",
            "n",
            "slope",
            "intercept",
            "r2",
            "pearson_r2",
        ],
    );
    if let Some(r) = &figures.fig17_ours {
        fits.push(fit_row(
            "fig17_ours",
            "lab UCS (MPa)",
            "our DEM UCS (MPa)",
            &r.summary,
        ));
    }
    if let Some(r) = &figures.fig17_paper {
        fits.push(fit_row(
            "fig17_paper",
            "lab UCS (MPa)",
            "paper PFC2D UCS (MPa)",
            &r.summary,
        ));
    }
    if let Some(r) = &figures.point_load {
        fits.push(fit_row(
            "point_load_scatter",
            "lab failure load (kN)",
            "simulated failure load (kN)",
            &r.summary,
        ));
    }
    for (p, f) in input.protocols.iter().zip(&figures.protocols) {
        let Some(r) = &f.fig17 else { continue };
        let figure = f.file.trim_end_matches(".svg");
        fits.push(fit_row(
            figure,
            "lab UCS (MPa)",
            &format!("{} UCS (MPa)", p.key),
            &r.summary,
        ));
        if let Some(l) = &r.loo_summary {
            fits.push(fit_row(
                &format!("{figure} (leave-one-out)"),
                "lab UCS (MPa)",
                &format!("{} leave-one-out UCS (MPa)", p.key),
                l,
            ));
        }
    }
    tables.push(fits);
    tables.extend(protocol_tables(&input.protocols));

    // Anisotropy.
    let mut an = CsvTable::new(
        "anisotropy.csv",
        &[
            "test",
            "quantity",
            "lab",
            "sim",
            "sim_over_lab",
            "paper_pfc",
        ],
    );
    for (test, a) in [
        (TestKind::Ucs, &input.anisotropy.ucs),
        (TestKind::PointLoad, &input.anisotropy.point_load),
    ] {
        an.push(vec![
            s(test.as_str()),
            format!("{} perpendicular / parallel", a.quantity),
            csv_num(a.lab),
            csv_num(a.sim),
            csv_num(a.sim / a.lab),
            csv_opt(a.paper_pfc),
        ]);
    }
    tables.push(an);

    // Audit.
    let mut au = CsvTable::new(
        "audit.csv",
        &[
            "table",
            "sample_id",
            "column",
            "reported",
            "recomputed",
            "message",
        ],
    );
    for f in &input.audit {
        au.push(vec![
            f.table.clone(),
            f.sample_id.clone(),
            f.column.clone(),
            csv_num(f.reported),
            csv_num(f.recomputed),
            f.message.clone(),
        ]);
    }
    tables.push(au);

    // Micro-parameters.
    let mut mp = CsvTable::new(
        "micro_parameters.csv",
        &[
            "group",
            "name",
            "unit",
            "value",
            "paper_value",
            "value_over_paper",
        ],
    );
    for m in &input.micro_parameters {
        mp.push(vec![
            m.group.clone(),
            m.name.clone(),
            m.unit.clone(),
            csv_num(m.value),
            csv_opt(m.paper_value),
            csv_opt(m.paper_value.filter(|v| *v != 0.0).map(|v| m.value / v)),
        ]);
    }
    tables.push(mp);

    // Stress-strain curves.
    let mut ss = CsvTable::new(
        "stress_strain.csv",
        &["sample_id", "orientation", "strain", "stress_mpa"],
    );
    for c in &input.curves {
        for (e, sig) in c.strain.iter().zip(&c.stress_mpa) {
            ss.push(vec![
                c.sample_id.clone(),
                orientation(c.orientation),
                csv_num(*e),
                csv_num(*sig),
            ]);
        }
    }
    tables.push(ss);
    let mut pk = CsvTable::new(
        "stress_strain_peaks.csv",
        &[
            "sample_id",
            "orientation",
            "strain_at_peak",
            "peak_stress_mpa",
            "lab_ucs_mpa",
            "lab_e_mpa",
            "sim_e_mpa",
        ],
    );
    for c in &input.curves {
        let row = input.ucs.iter().find(|r| r.sample_id == c.sample_id);
        let (at, peak) = c.peak().unwrap_or((f64::NAN, f64::NAN));
        pk.push(vec![
            c.sample_id.clone(),
            orientation(c.orientation),
            csv_num(at),
            csv_num(peak),
            csv_opt(row.map(|r| r.lab_mpa)),
            csv_opt(c.lab_e_mpa),
            csv_opt(row.map(|r| r.sim_e_mpa)),
        ]);
    }
    tables.push(pk);

    // Calibration, when present.
    if let Some(cal) = &input.calibration {
        let mut cp = CsvTable::new(
            "calibration_parameters.csv",
            &["name", "unit", "initial", "calibrated", "lower", "upper"],
        );
        for p in &cal.parameters {
            cp.push(vec![
                p.name.clone(),
                p.unit.clone(),
                csv_num(p.initial),
                csv_num(p.calibrated),
                csv_opt(p.lower),
                csv_opt(p.upper),
            ]);
        }
        tables.push(cp);
        let mut ct = CsvTable::new(
            "calibration_targets.csv",
            &[
                "name",
                "unit",
                "target",
                "achieved",
                "tolerance",
                "hit",
                "why_missed",
            ],
        );
        for t in &cal.targets {
            ct.push(vec![
                t.name.clone(),
                t.unit.clone(),
                csv_num(t.target),
                csv_num(t.achieved),
                csv_num(t.tolerance),
                t.hit.to_string(),
                t.why.clone().unwrap_or_default(),
            ]);
        }
        tables.push(ct);
        let mut co = CsvTable::new("calibration_objective.csv", &["iteration", "objective"]);
        for it in &cal.iterations {
            co.push(vec![it.iteration.to_string(), csv_num(it.objective)]);
        }
        tables.push(co);
    }
    tables
}

#[cfg(test)]
mod tests {
    //! CSV quoting.

    use super::*;

    #[test]
    fn quoting() {
        let mut t = CsvTable::new("x.csv", &["a", "b"]);
        t.push(vec![s("plain"), s("with, comma and \"quote\"")]);
        assert_eq!(t.to_csv(), "a,b\nplain,\"with, comma and \"\"quote\"\"\"\n");
    }
}
