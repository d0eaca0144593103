//! Report tests on a fixture built from the shipped lab data, with "simulated" values that are
//! the lab values times a fixed factor (a test fixture, not a simulation result).

use std::fs;
use std::path::Path;

use super::test_dir::TestDir;
use super::*;
use crate::analysis::audit;
use crate::data::LabData;

/// The fixture's factor: simulated = lab x this.
const FACTOR: f64 = 0.9;

fn lab() -> LabData {
    LabData::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("lab-data"))
        .expect("shipped lab data loads")
}

fn fixture_svg(label: &str) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" \
         width=\"200\" height=\"120\" viewBox=\"0 0 200 120\"><rect x=\"10\" y=\"10\" \
         width=\"180\" height=\"100\" fill=\"#ddd\" stroke=\"#333\"/><path d=\"M20 60 L180 70\" \
         stroke=\"#b00\" stroke-width=\"2\"/><text x=\"100\" y=\"30\" text-anchor=\"middle\">\
         {label}</text></svg>\n"
    )
}

/// A complete input: lab data as shipped, simulated = lab x [`FACTOR`] (test fixture).
pub(crate) fn fixture(with_calibration: bool) -> ReportInput {
    let lab = lab();
    let pfc = |id: &str| {
        lab.paper_pfc
            .iter()
            .find(|p| p.sample_id == id)
            .map(|p| p.pfc_ucs_mpa.value)
    };
    let lab_e: Vec<f64> = lab
        .ucs
        .iter()
        .filter_map(|u| u.e_mpa.map(|e| e.value))
        .collect();
    let mean_e = lab_e.iter().sum::<f64>() / lab_e.len() as f64;
    let ucs: Vec<UcsRow> = lab
        .ucs
        .iter()
        .map(|u| UcsRow {
            sample_id: u.sample_id.clone(),
            orientation: u.orientation,
            lab_mpa: u.ucs_mpa.value,
            sim_mpa: FACTOR * u.ucs_mpa.value,
            paper_pfc_mpa: pfc(&u.sample_id),
            lab_e_mpa: u.e_mpa.map(|e| e.value),
            sim_e_mpa: FACTOR * u.e_mpa.map_or(mean_e, |e| e.value),
        })
        .collect();
    let point_load: Vec<PlRow> = lab
        .point_load
        .iter()
        .map(|p| PlRow {
            sample_id: p.sample_id.clone(),
            orientation: p.orientation,
            lab_force_kn: p.force_kn.value,
            sim_force_kn: FACTOR * p.force_kn.value,
            lab_is50_mpa: p.is50_mpa.value,
            sim_is50_mpa: FACTOR * p.is50_mpa.value,
        })
        .collect();
    let curves = ucs
        .iter()
        .map(|r| {
            // sigma = peak (e / e_p) exp(1 - e / e_p): initial slope sim_e, peak sim_mpa.
            let e_p = std::f64::consts::E * r.sim_mpa / r.sim_e_mpa;
            let strain: Vec<f64> = (0..=40).map(|i| 1.4 * e_p * i as f64 / 40.0).collect();
            let stress_mpa = strain
                .iter()
                .map(|e| r.sim_mpa * (e / e_p) * (1.0 - e / e_p).exp())
                .collect();
            Curve {
                sample_id: r.sample_id.clone(),
                orientation: r.orientation,
                strain,
                stress_mpa,
                lab_e_mpa: r.lab_e_mpa,
            }
        })
        .collect();
    let pictures = TestKind::ALL
        .iter()
        .flat_map(|t| {
            Orientation::ALL.iter().map(move |o| Picture {
                test: *t,
                orientation: *o,
                svg: fixture_svg(&format!("test fixture {} {}", t.as_str(), o)),
                caption: format!("Test fixture picture, {} {}", t.as_str(), o),
            })
        })
        .collect();
    let stats = StudyStats::compute(&ucs, &point_load).expect("fixture stats");
    let anisotropy = Anisotropy::compute(&ucs, &point_load).expect("fixture anisotropy");
    let micro =
        |group: &str, name: &str, value: f64, unit: &str, paper: Option<f64>| MicroParameter {
            group: group.to_string(),
            name: name.to_string(),
            value,
            unit: unit.to_string(),
            paper_value: paper,
        };
    let calibration = with_calibration.then(|| Calibration {
        method: "Test fixture: no calibration was run.".to_string(),
        parameters: vec![CalibratedParameter {
            name: "flat joint tensile strength".to_string(),
            unit: "MPa".to_string(),
            initial: 0.36,
            calibrated: 0.41,
            search_se: Some(0.053),
            lower: Some(0.1),
            upper: None,
        }],
        targets: vec![
            CalibrationTarget {
                name: "UCS parallel".to_string(),
                unit: "MPa".to_string(),
                target: 11.825,
                achieved: 11.9,
                tolerance: 0.5,
                hit: true,
                reported_only: false,
                slopes: None,
                noise: None,
                why: None,
            },
            CalibrationTarget {
                name: "UCS perpendicular".to_string(),
                unit: "MPa".to_string(),
                target: 22.57,
                achieved: 20.0,
                tolerance: 1.0,
                hit: false,
                reported_only: false,
                slopes: None,
                noise: None,
                why: None,
            },
        ],
        iterations: (0..8)
            .map(|i| CalibrationIteration {
                iteration: i,
                objective: 2.0 * 0.5f64.powi(i as i32),
                coarse: false,
            })
            .collect(),
        surface_radius: None,
    });
    ReportInput {
        provenance: Provenance {
            config_sha256: "0123456789abcdef".repeat(4),
            git_commit: "test-fixture".to_string(),
            seed: 42,
            code_version: env!("CARGO_PKG_VERSION").to_string(),
            wall_time_s: 83.5,
            simulations: 124,
            resumed: 0,
            created: "2025-01-01T00:00:00Z (test fixture)".to_string(),
        },
        paper: PaperNumbers::from_lab(&lab).expect("Table 8 stats"),
        audit: audit(&lab),
        ucs,
        point_load,
        stats,
        curves,
        pictures,
        anisotropy,
        micro_parameters: vec![
            micro("smooth joint", "normal stiffness", 20.0, "GPa/m", Some(20.0)),
            micro("smooth joint", "tensile strength", 0.02, "MPa", Some(0.018)),
            micro("flat joint", "particle density", 2330.0, "kg/m^3", Some(2330.0)),
            micro("flat joint", "installation gap ratio", 0.1, "", None),
        ],
        discrepancy: vec![
            "Test fixture: the simulated values are the lab values times 0.9 <b>by construction</b>."
                .to_string(),
        ],
        calibration,
        protocols: Vec::new(),
    }
}

fn read(path: &Path) -> Vec<u8> {
    fs::read(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()))
}

fn html_of(dir: &Path) -> String {
    String::from_utf8(read(&dir.join(INDEX_FILE))).expect("utf-8")
}

fn temp_files_under(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for d in [
        dir.to_path_buf(),
        dir.join(FIGURES_DIR),
        dir.join(TABLES_DIR),
    ] {
        if let Ok(entries) = fs::read_dir(&d) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if atomic::is_temp_name(&name) {
                    out.push(name);
                }
            }
        }
    }
    out
}

#[test]
fn summary_json_field_names_are_exactly_as_specified() {
    let input = fixture(false);
    let json = Summary::from_input(&input).to_json().expect("serialise");
    let v: serde_json::Value = serde_json::from_str(&json).expect("valid JSON");
    // Top-level order, from the text (serde_json's Value sorts its keys).
    let top: Vec<&str> = json
        .lines()
        .filter_map(|l| l.strip_prefix("  \""))
        .filter_map(|l| l.split_once("\":").map(|(k, _)| k))
        .collect();
    assert_eq!(
        &top[..5],
        ["provenance", "ucs", "point_load", "stats", "audit"],
        "first fields, in order"
    );
    // Field names of the nested objects, exactly (as sets).
    let names = |v: &serde_json::Value| -> Vec<String> {
        let mut k: Vec<String> = v.as_object().expect("object").keys().cloned().collect();
        k.sort();
        k
    };
    let sorted = |k: &[&str]| -> Vec<String> {
        let mut k: Vec<String> = k.iter().map(|s| s.to_string()).collect();
        k.sort();
        k
    };
    assert_eq!(
        names(&v["provenance"]),
        sorted(&["config_sha256", "git_commit", "seed"])
    );
    assert_eq!(
        names(&v["ucs"][0]),
        sorted(&[
            "sample_id",
            "orientation",
            "lab_mpa",
            "sim_mpa",
            "paper_pfc_mpa",
            "lab_e_mpa",
            "sim_e_mpa"
        ])
    );
    assert_eq!(
        names(&v["point_load"][0]),
        sorted(&[
            "sample_id",
            "orientation",
            "lab_force_kn",
            "sim_force_kn",
            "lab_is50_mpa",
            "sim_is50_mpa"
        ])
    );
    let stats_fields = [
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
    let stats_keys = names(&v["stats"]);
    assert!(
        stats_keys.contains(&"ucs".to_string()) && stats_keys.contains(&"point_load".to_string())
    );
    assert_eq!(names(&v["stats"]["ucs"]), sorted(&stats_fields));
    assert_eq!(names(&v["stats"]["point_load"]), sorted(&stats_fields));
    assert_eq!(
        names(&v["audit"][0]),
        sorted(&[
            "table",
            "sample_id",
            "column",
            "reported",
            "recomputed",
            "message"
        ])
    );
    // Absent values are null, present; orientations are lowercase names.
    let sh7 = &v["ucs"][6];
    assert_eq!(sh7["sample_id"], "SH-7");
    assert!(sh7["lab_e_mpa"].is_null());
    assert_eq!(sh7["orientation"], "parallel");
    assert_eq!(v["stats"]["ucs"]["n"], 7);
    // Nothing that changes between two identical runs.
    assert!(!json.contains("wall_time") && !json.contains("created"));
}

#[test]
fn summary_json_round_trips_through_read() {
    let t = TestDir::new("summary");
    let input = fixture(false);
    write_report(&input, &t.path).expect("write");
    let back = Summary::read(&t.path.join(SUMMARY_FILE)).expect("read back");
    let expected = Summary::from_input(&input);
    assert_eq!(back.provenance, expected.provenance);
    assert_eq!(back.ucs.len(), 7);
    assert_eq!(back.point_load.len(), 10);
    assert_eq!(back.audit.len(), expected.audit.len());
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    assert!(close(back.stats.ucs.r2, expected.stats.ucs.r2));
    assert!(close(
        back.stats.point_load.rmse,
        expected.stats.point_load.rmse
    ));
    assert!(close(
        back.paper.table8_recomputed.r2,
        expected.paper.table8_recomputed.r2
    ));
    assert_eq!(back.paper.r2_printed, expected.paper.r2_printed);
    for (a, b) in back.ucs.iter().zip(&expected.ucs) {
        assert_eq!((&a.sample_id, a.orientation), (&b.sample_id, b.orientation));
        assert!(close(a.sim_mpa, b.sim_mpa));
        assert_eq!(a.paper_pfc_mpa.is_some(), b.paper_pfc_mpa.is_some());
        assert_eq!(a.lab_e_mpa.is_some(), b.lab_e_mpa.is_some());
    }
    // Reading garbage names the file.
    fs::write(t.path.join("bad.json"), "{").expect("write");
    let err = Summary::read(&t.path.join("bad.json")).expect_err("not JSON");
    assert!(err.to_string().contains("bad.json"), "{err}");
}

#[test]
fn writes_every_file_and_the_html_is_self_contained() {
    let t = TestDir::new("all-files");
    let input = fixture(true);
    write_report(&input, &t.path).expect("write");
    for f in [
        "index.html",
        "summary.json",
        "figures/fig17_ours.svg",
        "figures/fig17_paper.svg",
        "figures/point_load_scatter.svg",
        "figures/stress_strain_SH-1.svg",
        "figures/stress_strain_SH-7.svg",
        "figures/calibration_objective.svg",
        "figures/failure_ucs_parallel_1.svg",
        "tables/table7_ucs.csv",
        "tables/stats.csv",
        "tables/table8_ucs.csv",
        "tables/point_load.csv",
        "tables/fit_lines.csv",
        "tables/anisotropy.csv",
        "tables/audit.csv",
        "tables/micro_parameters.csv",
        "tables/stress_strain.csv",
        "tables/calibration_targets.csv",
        "tables/provenance.csv",
        "tables/stress_strain_peaks.csv",
    ] {
        assert!(t.path.join(f).is_file(), "{f} missing");
    }
    let html = html_of(&t.path);
    // Self-contained: no scripts, no external style sheets or images, no network URLs
    // except the SVG namespace.
    assert!(!html.contains("<script"));
    assert!(!html.contains("<link"));
    assert!(!html.contains("src="));
    let scrubbed = html.replace("http://www.w3.org/2000/svg", "");
    assert!(!scrubbed.contains("http://") && !scrubbed.contains("https://"));
    // Sections.
    for id in [
        "provenance",
        "table7",
        "table8",
        "fig17",
        "point-load",
        "curves",
        "pictures",
        "anisotropy",
        "discrepancy",
        "audit",
        "micro",
        "calibration",
    ] {
        assert!(
            html.contains(&format!("<section id=\"{id}\">")),
            "section {id}"
        );
    }
    // Inline SVG: 3 scatters + 7 curves + 4 pictures + 1 objective.
    assert_eq!(html.matches("<svg").count(), 15);
    assert!(
        !html.contains("<?xml"),
        "prologs are stripped from inline SVG"
    );
    // Text is escaped; SVG is not.
    assert!(html.contains("&lt;b&gt;by construction&lt;&#x2F;b&gt;"));
    // Every audit finding is a row.
    let audit_rows = html.matches("<td class=\"msg\">").count();
    assert_eq!(audit_rows, input.audit.len());
}

#[test]
fn numbers_come_from_the_input() {
    let input = fixture(false);
    let html = |i: &ReportInput| {
        String::from_utf8(
            render_files(i)
                .expect("render")
                .into_iter()
                .find(|f| f.path == Path::new(INDEX_FILE))
                .expect("index")
                .bytes,
        )
        .expect("utf-8")
    };
    let a = html(&input);
    // Our R2 about 1:1 (sim = 0.9 lab) and the paper's stated and recomputed R2.
    let r2 = format!("{:.3}", input.stats.ucs.r2);
    assert!(a.contains(&r2), "our R2 {r2}");
    assert!(a.contains(">0.99<"), "paper's stated R2 as printed");
    assert!(a.contains(">0.992<"), "Table 8 recomputed R2 to 3 decimals");
    assert!(
        a.contains(">16.420<") && a.contains(">14.267<"),
        "Table 7 as printed"
    );
    assert!(a.contains("23.67"), "SH-1 simulated = 0.9 x 26.30 = 23.67");
    // Change one simulated value: the table, the statistics and the figure follow.
    let mut b_input = input.clone();
    b_input.ucs[0].sim_mpa = 31.25;
    b_input.stats = StudyStats::compute(&b_input.ucs, &b_input.point_load).expect("stats");
    b_input.anisotropy = Anisotropy::compute(&b_input.ucs, &b_input.point_load).expect("ratio");
    let b = html(&b_input);
    assert!(b.contains(">31.25<") && !b.contains(">23.67<"));
    assert!(b.contains(&format!("{:.3}", b_input.stats.ucs.r2)));
    assert_ne!(a, b);
}

/// The wall time says when the twins were not run in this run but read back from the cache.
#[test]
fn the_wall_time_says_how_many_twins_were_read_back_from_the_cache() {
    let index = |resumed: usize| {
        let mut input = fixture(false);
        input.provenance.resumed = resumed;
        let files = render_files(&input).expect("render");
        let f = files.into_iter().find(|f| f.path == Path::new(INDEX_FILE));
        String::from_utf8(f.expect("index").bytes).expect("utf-8")
    };
    assert!(index(0).contains("(124 simulations, all run)"));
    assert!(index(24).contains("100 of 124 simulations run; 24 read back from the twin cache"));
    let all = index(124);
    assert!(all.contains("all 124 simulations read back from the twin cache"));
    assert!(!all.contains("all run"));
}

#[test]
fn inconsistent_input_is_rejected() {
    let mut input = fixture(false);
    input.stats.ucs.r2 = 0.99;
    let err = render_files(&input).expect_err("stats do not match the rows");
    assert!(err.to_string().contains("stats.ucs"), "{err}");

    let mut input = fixture(false);
    input.ucs[2].sim_mpa = f64::NAN;
    assert!(render_files(&input).is_err());

    let mut input = fixture(false);
    input.curves[0].stress_mpa.pop();
    assert!(render_files(&input)
        .expect_err("ragged curve")
        .to_string()
        .contains("curve SH-1"));

    let mut input = fixture(true);
    if let Some(c) = input.calibration.as_mut() {
        c.targets[1].hit = true;
    }
    assert!(render_files(&input).is_err(), "a miss labelled as a hit");

    let mut input = fixture(false);
    input.pictures[0].svg = "<div>not svg</div>".to_string();
    assert!(render_files(&input).is_err());
}

#[test]
fn calibration_renders_only_when_present() {
    let t = TestDir::new("calibration");
    write_report(&fixture(true), &t.path).expect("with calibration");
    let with = html_of(&t.path);
    assert!(with.contains("<section id=\"calibration\">"));
    assert!(with.contains("1</strong> of 2 targets hit"));
    assert!(with.contains("badge miss"));
    // The search's standard error of the parameter, as a relative error.
    assert!(with.contains("<td class=\"num\">± 5.3%</td>"));
    assert!(t.path.join("tables/calibration_targets.csv").is_file());
    // No diagnosis in the record, no list of reasons.
    assert!(!with.contains("Why the missed targets were missed"));
    let mut explained = fixture(true);
    explained.calibration.as_mut().unwrap().targets[1].why =
        Some("In conflict: <moves> UCS parallel".to_string());
    write_report(&explained, &t.path).expect("with a diagnosis");
    let why = html_of(&t.path);
    assert!(why.contains("Why the missed targets were missed"));
    assert!(why.contains(
        "<strong>UCS perpendicular</strong> (\u{2212}11.4\u{202f}%): In conflict: &lt;moves&gt;"
    ));
    let csv = std::fs::read_to_string(t.path.join("tables/calibration_targets.csv")).unwrap();
    assert!(
        csv.lines()
            .nth(2)
            .unwrap()
            .ends_with(",false,In conflict: <moves> UCS parallel"),
        "{csv}"
    );
    write_report(&fixture(false), &t.path).expect("without");
    let without = html_of(&t.path);
    assert!(!without.contains("id=\"calibration\""));
    assert!(!without.contains("href=\"#calibration\""));
    // The previous run's calibration files are removed with it.
    assert!(!t.path.join("tables/calibration_targets.csv").exists());
    assert!(!t.path.join("figures/calibration_objective.svg").exists());
}

#[test]
fn failure_before_the_renames_leaves_the_old_report_byte_identical() {
    let t = TestDir::new("fail-before");
    write_report(&fixture(false), &t.path).expect("old report");
    let files = render_files(&fixture(false)).expect("render");
    let old: Vec<(PathBuf, Vec<u8>)> = files
        .iter()
        .map(|f| (f.path.clone(), read(&t.path.join(&f.path))))
        .collect();
    let mut new_input = fixture(true);
    new_input.ucs[0].sim_mpa = 30.0;
    new_input.stats = StudyStats::compute(&new_input.ucs, &new_input.point_load).expect("stats");
    new_input.anisotropy =
        Anisotropy::compute(&new_input.ucs, &new_input.point_load).expect("ratio");
    let err = write_report_with_hook(&new_input, &t.path, &mut |stage| match stage {
        Stage::TempFilesWritten => Err(ReportError::Invalid("injected failure".into())),
        _ => Ok(()),
    })
    .expect_err("injected");
    assert!(err.to_string().contains("injected failure"));
    for (path, bytes) in &old {
        assert_eq!(
            &read(&t.path.join(path)),
            bytes,
            "{} changed",
            path.display()
        );
    }
    assert!(temp_files_under(&t.path).is_empty(), "temp files left");
    assert!(!t.path.join("figures/calibration_objective.svg").exists());
}

#[test]
fn failure_midway_through_the_renames_keeps_old_index_and_summary() {
    let t = TestDir::new("fail-midway");
    write_report(&fixture(false), &t.path).expect("old report");
    let old_index = read(&t.path.join(INDEX_FILE));
    let old_summary = read(&t.path.join(SUMMARY_FILE));
    let mut new_input = fixture(false);
    new_input.provenance.seed = 7;
    let mut renamed = 0;
    let err = write_report_with_hook(&new_input, &t.path, &mut |stage| match stage {
        Stage::BeforeRename(p) if p == Path::new(SUMMARY_FILE) => {
            Err(ReportError::Invalid("killed before summary.json".into()))
        }
        Stage::BeforeRename(_) => {
            renamed += 1;
            Ok(())
        }
        _ => Ok(()),
    })
    .expect_err("injected");
    assert!(err.to_string().contains("killed"));
    assert!(
        renamed > 10,
        "figures and tables were renamed first ({renamed})"
    );
    assert_eq!(read(&t.path.join(INDEX_FILE)), old_index);
    assert_eq!(read(&t.path.join(SUMMARY_FILE)), old_summary);
    assert!(temp_files_under(&t.path).is_empty());
    // The next run completes and replaces both.
    write_report(&new_input, &t.path).expect("rerun");
    assert_ne!(read(&t.path.join(SUMMARY_FILE)), old_summary);
    assert!(html_of(&t.path).contains(">7<"), "new seed shown");
}

#[test]
fn unwritable_target_fails_cleanly() {
    // A directory where a table must go: the rename onto it fails (as root too, unlike a
    // permission change).
    let t = TestDir::new("unwritable");
    write_report(&fixture(false), &t.path).expect("old report");
    let old_index = read(&t.path.join(INDEX_FILE));
    let blocked = t.path.join("tables/table8_ucs.csv");
    fs::remove_file(&blocked).expect("remove");
    fs::create_dir_all(blocked.join("occupied")).expect("block with a directory");
    let err = write_report(&fixture(true), &t.path).expect_err("cannot replace a directory");
    let text = err.to_string();
    assert!(
        text.contains("table8_ucs.csv") && text.contains("rename"),
        "{text}"
    );
    assert_eq!(read(&t.path.join(INDEX_FILE)), old_index);
    assert!(temp_files_under(&t.path).is_empty());
}

#[test]
fn stale_temp_files_of_a_killed_run_are_cleaned() {
    let t = TestDir::new("stale");
    fs::create_dir_all(t.path.join(FIGURES_DIR)).expect("mkdir");
    let stale = [
        t.path.join(".index.html.12345-0.report-tmp"),
        t.path.join("figures/.fig17_ours.svg.12345-3.report-tmp"),
    ];
    for s in &stale {
        fs::write(s, "half-written").expect("plant");
    }
    fs::write(t.path.join("figures/notes.txt"), "not ours").expect("plant");
    fs::write(t.path.join("figures/old_panel.svg"), "<svg/>").expect("plant");
    write_report(&fixture(false), &t.path).expect("write");
    assert!(stale.iter().all(|s| !s.exists()));
    assert!(temp_files_under(&t.path).is_empty());
    assert!(
        t.path.join("figures/notes.txt").exists(),
        "other files are kept"
    );
    assert!(
        !t.path.join("figures/old_panel.svg").exists(),
        "stale figures go"
    );
}

#[test]
fn tables_hold_the_numbers_at_full_precision() {
    let t = TestDir::new("tables");
    let input = fixture(false);
    write_report(&input, &t.path).expect("write");
    let t7 = String::from_utf8(read(&t.path.join("tables/table7_ucs.csv"))).expect("utf-8");
    let lines: Vec<&str> = t7.lines().collect();
    assert_eq!(lines.len(), 4);
    assert!(lines[0].starts_with("source,n,lab_mean_mpa"));
    assert!(
        lines[2].contains(",16.42,6.56,14.267,5.53,0.99,"),
        "{}",
        lines[2]
    );
    assert!(lines[3].contains(&format!(",{},", input.paper.table8_recomputed.r2)));
    let t8 = String::from_utf8(read(&t.path.join("tables/table8_ucs.csv"))).expect("utf-8");
    let sh7 = t8.lines().find(|l| l.starts_with("SH-7,")).expect("SH-7");
    assert!(sh7.contains(",7.9,") && sh7.contains(",7.15,"), "{sh7}");
    let audit = String::from_utf8(read(&t.path.join("tables/audit.csv"))).expect("utf-8");
    assert_eq!(audit.lines().count(), input.audit.len() + 1);
    let fits = String::from_utf8(read(&t.path.join("tables/fit_lines.csv"))).expect("utf-8");
    assert_eq!(fits.lines().count(), 4, "{fits}");
}

// ---------------------------------------------------------------------------------------
// Protocols.

/// `lab + a (lab - mean lab) + b` for every value: the R2 about the 1:1 line of such values
/// against the lab is `1 - a^2 - n b^2 / SS(lab)` and their bias is `b` (test fixture).
fn affine(lab: &[f64], a: f64, b: f64) -> Vec<f64> {
    let mean = lab.iter().sum::<f64>() / lab.len() as f64;
    lab.iter().map(|x| x + a * (x - mean) + b).collect()
}

/// The R2 that [`affine`] gives, from its formula (not from `Stats`).
fn affine_r2(lab: &[f64], a: f64, b: f64) -> f64 {
    let n = lab.len() as f64;
    let mean = lab.iter().sum::<f64>() / n;
    let ss: f64 = lab.iter().map(|x| (x - mean) * (x - mean)).sum();
    1.0 - a * a - n * b * b / ss
}

/// (UCS a, UCS b, point-load a, point-load b) of one set of fixture values.
type Affine = (f64, f64, f64, f64);

/// The fixture's protocols: key, kind, simulated values, leave-one-out values.
const PROTOCOLS: [(&str, ProtocolKind, Affine, Option<Affine>); 3] = [
    (
        "published",
        ProtocolKind::Prediction,
        (0.6, -1.5, 0.5, 0.05),
        None,
    ),
    (
        "rock",
        ProtocolKind::Prediction,
        (0.2, 0.5, 0.3, 0.0),
        Some((0.4, -1.0, 0.45, 0.02)),
    ),
    (
        "specimen",
        ProtocolKind::Fit,
        (0.1, 0.0, 0.1, 0.0),
        Some((0.5, -2.0, 0.7, 0.05)),
    ),
];

fn lab_ucs(input: &ReportInput) -> Vec<f64> {
    input.ucs.iter().map(|r| r.lab_mpa).collect()
}

fn lab_pl(input: &ReportInput) -> Vec<f64> {
    input.point_load.iter().map(|r| r.lab_force_kn).collect()
}

/// [`fixture`] with three protocols built with [`affine`] from [`PROTOCOLS`]: `published`
/// (a prediction without leave-one-out, the primary one, so the top level is its rows),
/// `rock` (a prediction with leave-one-out) and `specimen` (a fit with leave-one-out).
pub(crate) fn fixture_with_protocols() -> ReportInput {
    let mut input = fixture(false);
    let (lab_u, lab_p) = (lab_ucs(&input), lab_pl(&input));
    let protocols: Vec<Protocol> = PROTOCOLS
        .iter()
        .map(|&(key, kind, (ua, ub, pa, pb), loo)| {
            let ucs: Vec<UcsRow> = input
                .ucs
                .iter()
                .zip(affine(&lab_u, ua, ub))
                .map(|(r, sim)| UcsRow {
                    sim_mpa: sim,
                    ..r.clone()
                })
                .collect();
            let point_load: Vec<PlRow> = input
                .point_load
                .iter()
                .zip(affine(&lab_p, pa, pb))
                .map(|(r, sim)| PlRow {
                    sim_force_kn: sim,
                    ..r.clone()
                })
                .collect();
            let stats = StudyStats::compute(&ucs, &point_load).expect("protocol stats");
            let mut p = Protocol {
                key: key.to_string(),
                title: format!("Test fixture protocol {key}"),
                kind,
                description: format!(
                    "Test fixture: simulated = lab + a (lab - mean) + b, not a simulation ({key})."
                ),
                ucs,
                point_load,
                stats,
                loo: None,
            };
            if let Some((la, lb, lpa, lpb)) = loo {
                let ucs_sim_mpa = affine(&lab_u, la, lb);
                let pl_sim_kn = affine(&lab_p, lpa, lpb);
                p.loo = Some(Loo {
                    method: "Test fixture: made-up leave-one-out values.".to_string(),
                    ucs_sim_mpa,
                    pl_sim_kn,
                    stats: input.stats.clone(),
                });
                let (u, l) = p.loo_rows().expect("aligned");
                if let Some(loo) = p.loo.as_mut() {
                    loo.stats = StudyStats::compute(&u, &l).expect("LOO stats");
                }
            }
            p
        })
        .collect();
    input.ucs = protocols[0].ucs.clone();
    input.point_load = protocols[0].point_load.clone();
    input.stats = protocols[0].stats.clone();
    input.anisotropy = Anisotropy::compute(&input.ucs, &input.point_load).expect("ratios");
    input.protocols = protocols;
    input
}

/// The text of the cell `data-col="{col}"` in the summary-table row `data-key="{key}"`.
fn summary_cell(html: &str, key: &str, col: &str) -> String {
    let start = html
        .find(&format!("data-key=\"{key}\""))
        .unwrap_or_else(|| panic!("row {key} missing"));
    let row = &html[start..start + html[start..].find("</tr>").expect("row ends")];
    let at = row
        .find(&format!("data-col=\"{col}\">"))
        .unwrap_or_else(|| panic!("cell {col} missing in row {key}"));
    let cell = &row[at + col.len() + 12..];
    let text = &cell[..cell.find("</td>").expect("cell ends")];
    text.to_string()
}

/// A number as the report prints it, read back.
fn number(text: &str) -> f64 {
    text.trim()
        .replace('\u{2212}', "-")
        .parse()
        .unwrap_or_else(|e| panic!("'{text}' is not a number: {e}"))
}

fn index_of(files: &[OutFile]) -> String {
    let f = files
        .iter()
        .find(|f| f.path == Path::new(INDEX_FILE))
        .expect("index.html");
    String::from_utf8(f.bytes.clone()).expect("utf-8")
}

#[test]
fn fixture_with_protocols_is_valid() {
    fixture_with_protocols().validate().expect("valid");
}

#[test]
fn protocols_render_only_when_present() {
    let t = TestDir::new("protocols");
    write_report(&fixture(false), &t.path).expect("without protocols");
    let without = html_of(&t.path);
    assert!(!without.contains("id=\"protocols\""));
    assert!(!without.contains("href=\"#protocols\""));
    assert!(!without.contains("primary protocol"));
    assert!(!t.path.join("tables/protocols.csv").exists());
    let summary = Summary::read(&t.path.join(SUMMARY_FILE)).expect("summary");
    assert!(summary.protocols.is_empty());
    let json = fs::read_to_string(t.path.join(SUMMARY_FILE)).expect("summary text");
    assert!(
        json.contains("\"protocols\": []"),
        "an empty array, not absent"
    );

    let input = fixture_with_protocols();
    write_report(&input, &t.path).expect("with protocols");
    let with = html_of(&t.path);
    assert!(with.contains("<section id=\"protocols\">"));
    assert!(with.contains("Protocols: does R² = 0.99 reproduce?"));
    assert!(with.contains("href=\"#protocols\""));
    for key in ["published", "rock", "specimen"] {
        assert!(with.contains(&format!("id=\"protocol-{key}\"")), "{key}");
        for f in [
            format!("figures/figure17_{key}.svg"),
            format!("tables/table8_{key}.csv"),
            format!("tables/point_load_{key}.csv"),
            format!("tables/stats_{key}.csv"),
        ] {
            assert!(t.path.join(&f).is_file(), "{f} missing");
        }
    }
    // The existing sections stay, renumbered after the new one.
    for id in ["table7", "table8", "fig17", "point-load", "curves", "micro"] {
        assert!(with.contains(&format!("<section id=\"{id}\">")), "{id}");
    }
    assert!(with.contains("<span class=\"num\">6</span>Protocols"));
    assert!(with.contains("<span class=\"num\">7</span>Stress"));
    assert!(without.contains("<span class=\"num\">6</span>Stress"));
    // Inline SVG: 15 as before (with calibration; 14 without) + one Figure 17 per protocol.
    assert_eq!(without.matches("<svg").count(), 14);
    assert_eq!(with.matches("<svg").count(), 14 + 3);
    // Leave-one-out columns only where there are leave-one-out values.
    let header = |key: &str| {
        let text =
            fs::read_to_string(t.path.join(format!("tables/table8_{key}.csv"))).expect("table8");
        text.lines().next().expect("header").to_string()
    };
    assert!(!header("published").contains("loo_sim_mpa"));
    assert!(header("rock").contains(",loo_sim_mpa,"));
    assert!(header("specimen").contains(",loo_sim_mpa,"));
    assert_eq!(
        header("published"),
        fs::read_to_string(t.path.join("tables/table8_ucs.csv"))
            .expect("table8_ucs")
            .lines()
            .next()
            .expect("header"),
        "the same table as the primary one"
    );
    let rock = fs::read_to_string(t.path.join("tables/table8_rock.csv")).expect("rock");
    let cols: Vec<&str> = rock.lines().next().expect("header").split(',').collect();
    let loo_col = cols.iter().position(|c| *c == "loo_sim_mpa").expect("loo");
    let sh1: Vec<&str> = rock.lines().nth(1).expect("SH-1").split(',').collect();
    assert_eq!(
        sh1[loo_col].parse::<f64>().expect("number"),
        input.protocols[1].loo.as_ref().expect("loo").ucs_sim_mpa[0]
    );
    // LOO predictions are a second marker series in the figure.
    let fig = fs::read_to_string(t.path.join("figures/figure17_rock.svg")).expect("svg");
    assert!(fig.contains("leave-one-out R\u{b2} (1:1 line) = "));
    assert!(fig.contains("leave-one-out, parallel"));
    let published = fs::read_to_string(t.path.join("figures/figure17_published.svg")).expect("svg");
    assert!(!published.contains("leave-one-out"));

    // Back to no protocols: their files go with them.
    write_report(&fixture(false), &t.path).expect("without again");
    assert!(!t.path.join("tables/protocols.csv").exists());
    assert!(!t.path.join("tables/table8_rock.csv").exists());
    assert!(!t.path.join("figures/figure17_rock.svg").exists());
}

#[test]
fn protocol_summary_shows_the_right_r2() {
    let input = fixture_with_protocols();
    let files = render_files(&input).expect("render");
    let html = index_of(&files);
    let (lab_u, lab_p) = (lab_ucs(&input), lab_pl(&input));
    for (key, _, (ua, ub, pa, pb), loo) in PROTOCOLS {
        let check = |col: &str, expected: f64, decimals: i32| {
            let shown = number(&summary_cell(&html, key, col));
            let tol = 0.5 * 10f64.powi(-decimals) + 1e-12;
            assert!(
                (shown - expected).abs() <= tol,
                "{key} {col}: shows {shown}, expected {expected}"
            );
        };
        check("ucs_r2", affine_r2(&lab_u, ua, ub), 4);
        check("pl_r2", affine_r2(&lab_p, pa, pb), 4);
        check("ucs_bias", ub, 2);
        check("pl_bias", pb, 3);
        match loo {
            Some((la, lb, lpa, lpb)) => {
                check("ucs_loo_r2", affine_r2(&lab_u, la, lb), 4);
                check("pl_loo_r2", affine_r2(&lab_p, lpa, lpb), 4);
            }
            None => {
                assert_eq!(summary_cell(&html, key, "ucs_loo_r2"), "\u{2014}");
                assert_eq!(summary_cell(&html, key, "pl_loo_r2"), "\u{2014}");
            }
        }
    }
    // A fitted R2 of 0.99 by construction (a = 0.1), far from its leave-one-out R2.
    assert_eq!(summary_cell(&html, "specimen", "ucs_r2"), "0.9900");
    // Next to the paper's printed and recomputed R2.
    assert_eq!(summary_cell(&html, "paper-printed", "ucs_r2"), "0.99");
    assert_eq!(
        summary_cell(&html, "paper-recomputed", "ucs_r2"),
        format!("{:.4}", input.paper.table8_recomputed.r2)
    );

    // summary.json and protocols.csv have the same numbers at full precision.
    let file = |name: &str| {
        let f = files
            .iter()
            .find(|f| f.path == Path::new(name))
            .unwrap_or_else(|| panic!("{name}"));
        String::from_utf8(f.bytes.clone()).expect("utf-8")
    };
    let json: serde_json::Value = serde_json::from_str(&file(SUMMARY_FILE)).expect("json");
    let listed = json["protocols"].as_array().expect("protocols array");
    assert_eq!(listed.len(), 3);
    let csv = file("tables/protocols.csv");
    let header: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).expect(name);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9;
    for ((key, kind, (ua, ub, pa, pb), loo), (j, line)) in
        PROTOCOLS.iter().zip(listed.iter().zip(csv.lines().skip(1)))
    {
        let mut names: Vec<&String> = j.as_object().expect("object").keys().collect();
        names.sort();
        assert_eq!(
            names,
            [
                "budget_pl",
                "budget_ucs",
                "key",
                "kind",
                "loo_r2_pl",
                "loo_r2_ucs",
                "r2_pl",
                "r2_ucs"
            ]
        );
        assert_eq!(j["key"], *key);
        assert_eq!(j["kind"], kind.as_str());
        assert!(close(
            j["r2_ucs"].as_f64().expect("r2"),
            affine_r2(&lab_u, *ua, *ub)
        ));
        assert!(close(
            j["r2_pl"].as_f64().expect("r2"),
            affine_r2(&lab_p, *pa, *pb)
        ));
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[col("key")], *key);
        assert_eq!(cells[col("kind")], kind.as_str());
        assert!(close(
            cells[col("ucs_r2")].parse().expect("r2"),
            affine_r2(&lab_u, *ua, *ub)
        ));
        match loo {
            Some((la, lb, _, _)) => {
                let expected = affine_r2(&lab_u, *la, *lb);
                assert!(close(j["loo_r2_ucs"].as_f64().expect("loo"), expected));
                assert!(close(
                    cells[col("ucs_loo_r2")].parse().expect("loo"),
                    expected
                ));
            }
            None => {
                assert!(j["loo_r2_ucs"].is_null() && j["loo_r2_pl"].is_null());
                assert_eq!(cells[col("ucs_loo_r2")], "");
            }
        }
    }
    // Existing summary fields are unchanged: the top level is the primary protocol.
    assert_eq!(json["stats"]["ucs"]["n"], 7);
    assert!(close(
        json["stats"]["ucs"]["r2"].as_f64().expect("r2"),
        affine_r2(&lab_u, 0.6, -1.5)
    ));
}

#[test]
fn a_fit_is_labelled_as_a_fit() {
    let input = fixture_with_protocols();
    let html = index_of(&render_files(&input).expect("render"));
    let label = "fitted to these very values: not a prediction";
    assert!(summary_cell(&html, "specimen", "kind").contains(label));
    assert!(summary_cell(&html, "specimen", "kind").contains("badge fit"));
    for key in ["published", "rock"] {
        let kind = summary_cell(&html, key, "kind");
        assert!(
            kind.contains("prediction") && !kind.contains(label),
            "{key}"
        );
    }
    // The fit's own section says so too, and its figure caption.
    let at = html
        .find("id=\"protocol-specimen\"")
        .expect("specimen section");
    let section = &html[at..];
    assert!(section.contains(&format!("Fit: {label}.")));
    assert!(section.contains(&format!("(fit: {label})")));
    // The primary protocol is named in the header, with its kind.
    assert!(html.contains("primary protocol, <a href=\"#protocol-published\">"));

    // With a fit as the primary protocol, the header says the top-level numbers are fitted.
    let mut fit_first = input.clone();
    fit_first.protocols.rotate_left(2);
    let p = &fit_first.protocols[0];
    fit_first.ucs = p.ucs.clone();
    fit_first.point_load = p.point_load.clone();
    fit_first.stats = p.stats.clone();
    fit_first.anisotropy =
        Anisotropy::compute(&fit_first.ucs, &fit_first.point_load).expect("ratios");
    let html = index_of(&render_files(&fit_first).expect("render"));
    let header = &html[..html
        .find("<section id=\"provenance\">")
        .expect("provenance")];
    assert!(header.contains("primary-note fit"));
    assert!(header.contains(label));
}

#[test]
fn inconsistent_protocols_are_rejected() {
    let err = |input: &ReportInput| render_files(input).expect_err("inconsistent").to_string();

    // Statistics that do not match the protocol's rows.
    let mut input = fixture_with_protocols();
    input.protocols[1].stats.ucs.r2 = 0.99;
    let e = err(&input);
    assert!(
        e.contains("protocol 'rock'") && e.contains("stats.ucs does not match its rows"),
        "{e}"
    );

    // A leave-one-out vector of the wrong length.
    let mut input = fixture_with_protocols();
    if let Some(l) = input.protocols[2].loo.as_mut() {
        l.ucs_sim_mpa.pop();
    }
    let e = err(&input);
    assert!(
        e.contains("protocol 'specimen'") && e.contains("loo.ucs_sim_mpa has 6 values"),
        "{e}"
    );

    // Leave-one-out values that do not give their statistics, or are not finite.
    let mut input = fixture_with_protocols();
    if let Some(l) = input.protocols[1].loo.as_mut() {
        l.pl_sim_kn[3] += 0.1;
    }
    let e = err(&input);
    assert!(
        e.contains("protocol 'rock'") && e.contains("loo.stats.point_load does not match"),
        "{e}"
    );
    let mut input = fixture_with_protocols();
    if let Some(l) = input.protocols[1].loo.as_mut() {
        l.ucs_sim_mpa[0] = f64::INFINITY;
    }
    assert!(err(&input).contains("loo.ucs_sim_mpa of SH-1 is not finite"));

    // A first protocol that is not the top level (its own statistics consistent).
    let mut input = fixture_with_protocols();
    let p = &mut input.protocols[0];
    p.ucs[0].sim_mpa += 1.0;
    p.stats = StudyStats::compute(&p.ucs, &p.point_load).expect("stats");
    let e = err(&input);
    assert!(
        e.contains("protocol 'published'") && e.contains("differs from the top level"),
        "{e}"
    );
    let mut input = fixture_with_protocols();
    input.protocols.swap(0, 1);
    assert!(err(&input).contains("protocol 'rock'"));

    // Keys: unique, and usable in file names.
    let mut input = fixture_with_protocols();
    input.protocols[2].key = "rock".to_string();
    assert!(err(&input).contains("protocol 'rock' appears more than once"));
    let mut input = fixture_with_protocols();
    input.protocols[2].key = "../x".to_string();
    assert!(err(&input).contains("key '../x'"));
    let mut input = fixture_with_protocols();
    input.protocols[2].key = "ucs".to_string();
    assert!(
        err(&input).contains("two report files would be named tables/table8_ucs.csv"),
        "a key clashing with the primary table"
    );

    // A protocol whose lab side differs from the top level's.
    let mut input = fixture_with_protocols();
    let p = &mut input.protocols[1];
    p.ucs[3].lab_mpa += 1.0;
    p.stats = StudyStats::compute(&p.ucs, &p.point_load).expect("stats");
    p.loo = None;
    assert!(err(&input).contains("protocol 'rock': ucs SH-4 has lab"));
}

/// The R2 budget shows for each prediction and for no fit, with the protocol's own R2, and
/// summary.json holds the same budget at full precision, its shares adding up to 1 - R2.
#[test]
fn the_r2_budget_shows_for_predictions_only() {
    let input = fixture_with_protocols();
    let files = render_files(&input).expect("render");
    let html = index_of(&files);
    let section = |key: &str| {
        let at = html
            .find(&format!("id=\"protocol-{key}\""))
            .unwrap_or_else(|| panic!("{key} section"));
        let rest = &html[at..];
        let end = rest[1..]
            .find("class=\"protocol-detail\"")
            .map_or(rest.len(), |e| e + 1);
        rest[..end].to_string()
    };
    // The summary table's ceiling row: the lab's scatter within an orientation.
    let ceiling = crate::analysis::R2Budget::compute(
        &input
            .ucs
            .iter()
            .map(|r| (r.orientation, r.lab_mpa, r.sim_mpa))
            .collect::<Vec<_>>(),
    )
    .expect("budget")
    .r2_ceiling;
    assert_eq!(
        summary_cell(&html, "ceiling", "ucs_r2"),
        format!("{ceiling:.4}")
    );
    let heading = "Where the misfit comes from: the R² budget";
    for p in &input.protocols {
        let s = section(&p.key);
        match p.kind {
            ProtocolKind::Prediction => {
                assert!(s.contains(heading), "{}", p.key);
                let row = &s[s.find("data-test=\"UCS\"").expect("UCS budget row")..];
                let cell = &row[row.find("class=\"num\">").expect("cell") + 12..];
                let shown = number(&cell[..cell.find("</td>").expect("ends")]);
                assert!((shown - p.stats.ucs.r2).abs() <= 5e-4 + 1e-12, "{}", p.key);
            }
            ProtocolKind::Fit => assert!(!s.contains(heading), "{}", p.key),
        }
    }
    let summary = files
        .iter()
        .find(|f| f.path == Path::new("summary.json"))
        .expect("summary.json");
    let json: serde_json::Value = serde_json::from_slice(&summary.bytes).expect("json");
    for (p, j) in input
        .protocols
        .iter()
        .zip(json["protocols"].as_array().expect("protocols"))
    {
        for (field, stats) in [
            ("budget_ucs", &p.stats.ucs),
            ("budget_pl", &p.stats.point_load),
        ] {
            let b = &j[field];
            if p.kind == ProtocolKind::Fit {
                assert!(b.is_null(), "{} {field}", p.key);
                continue;
            }
            let f = |k: &str| {
                b[k].as_f64()
                    .unwrap_or_else(|| panic!("{} {field}.{k}", p.key))
            };
            assert!((f("r2") - stats.r2).abs() < 1e-12);
            let shares =
                f("ss_lab_scatter") + f("ss_group_bias") + f("ss_sim_scatter") + f("ss_cross");
            assert!(
                (shares / f("ss_total") - (1.0 - stats.r2)).abs() < 1e-9,
                "{} {field}",
                p.key
            );
        }
    }
}
