//! End to end: a report built from the shipped lab data, written to disk, and (when Chromium
//! is installed) rendered by a headless browser, screenshot and DOM checked.
//!
//! TEST FIXTURE: the "simulated" values here are the lab values times [`FACTOR`]; they are
//! not the output of any simulation. Chromium missing is reported and fails the test only
//! with `REQUIRE_CHROMIUM=1` (CI installs it: `apt-get install -y chromium`).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use shale_dem::analysis::audit;
use shale_dem::data::{LabData, Orientation};
use shale_dem::report::{
    write_report, Anisotropy, CalibratedParameter, Calibration, CalibrationIteration,
    CalibrationTarget, Curve, Loo, MicroParameter, PaperNumbers, Picture, PlRow, Protocol,
    ProtocolKind, Provenance, ReportInput, StudyStats, Summary, TestKind, UcsRow, INDEX_FILE,
    SUMMARY_FILE,
};

/// Test fixture: simulated = lab x this factor.
const FACTOR: f64 = 0.92;
/// Where Chromium is expected (`CHROMIUM` in the environment overrides it, e.g. to check the
/// branch taken when it is missing).
const CHROMIUM: &str = "/usr/bin/chromium";

fn chromium_path() -> PathBuf {
    std::env::var_os("CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(CHROMIUM))
}

fn fixture_picture(test: TestKind, o: Orientation) -> String {
    // A schematic specimen with a crack: vertical for parallel loading, stepped across the
    // laminae for perpendicular. Labelled as a fixture.
    let crack = match o {
        Orientation::Parallel => "M100 20 L104 60 L98 100 L102 140",
        Orientation::Perpendicular => "M70 20 L90 50 L84 80 L120 110 L130 140",
    };
    let laminae: String = (1..8)
        .map(|i| {
            let y = 20 + i * 15;
            match o {
                Orientation::Parallel => {
                    format!(
                        "<line x1=\"{x}\" y1=\"20\" x2=\"{x}\" y2=\"140\"/>",
                        x = 40 + i * 15
                    )
                }
                Orientation::Perpendicular => {
                    format!("<line x1=\"40\" y1=\"{y}\" x2=\"160\" y2=\"{y}\"/>")
                }
            }
        })
        .collect();
    format!(
        "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"200\" \
         height=\"170\" viewBox=\"0 0 200 170\"><rect x=\"40\" y=\"20\" width=\"120\" \
         height=\"120\" fill=\"#e8e2d6\" stroke=\"#555\"/><g stroke=\"#b9ae98\">{laminae}</g>\
         <path d=\"{crack}\" fill=\"none\" stroke=\"#c0392b\" stroke-width=\"2.5\"/>\
         <text x=\"100\" y=\"160\" font-size=\"11\" text-anchor=\"middle\" \
         font-family=\"sans-serif\">test fixture: {} {}</text></svg>",
        test.as_str(),
        o
    )
}

/// The report input of this test: shipped lab data, simulated = lab x [`FACTOR`].
fn fixture_input() -> ReportInput {
    let lab = LabData::load(Path::new("lab-data")).expect("shipped lab data loads");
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
            paper_pfc_mpa: lab
                .paper_pfc
                .iter()
                .find(|p| p.sample_id == u.sample_id)
                .map(|p| p.pfc_ucs_mpa.value),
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
            // Fixture curve sigma = peak (e / e_p) exp(1 - e / e_p): initial slope sim_e.
            let e_p = std::f64::consts::E * r.sim_mpa / r.sim_e_mpa;
            let strain: Vec<f64> = (0..=60).map(|i| 1.5 * e_p * i as f64 / 60.0).collect();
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
    let mut pictures = Vec::new();
    for test in TestKind::ALL {
        for o in Orientation::ALL {
            pictures.push(Picture {
                test,
                orientation: o,
                svg: fixture_picture(test, o),
                caption: format!(
                    "Test fixture drawing (not a simulation): {} specimen, load {o} to the laminae.",
                    test.title()
                ),
            });
        }
    }
    let mp = |group: &str, name: &str, value: f64, unit: &str, paper: Option<f64>| MicroParameter {
        group: group.to_string(),
        name: name.to_string(),
        value,
        unit: unit.to_string(),
        paper_value: paper,
    };
    ReportInput {
        provenance: Provenance {
            config_sha256: "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
                .to_string(),
            git_commit: "0000000 (test fixture)".to_string(),
            seed: 1,
            code_version: env!("CARGO_PKG_VERSION").to_string(),
            wall_time_s: 4321.0,
            simulations: 124,
            resumed: 0,
            created: "test fixture".to_string(),
        },
        stats: StudyStats::compute(&ucs, &point_load).expect("fixture statistics"),
        anisotropy: Anisotropy::compute(&ucs, &point_load).expect("fixture anisotropy"),
        paper: PaperNumbers::from_lab(&lab).expect("Table 8 statistics"),
        audit: audit(&lab),
        ucs,
        point_load,
        curves,
        pictures,
        micro_parameters: vec![
            // Paper values: Tables 5 and 6 as printed; ours: test fixture values.
            mp(
                "smooth joint (Table 5)",
                "normal stiffness",
                20.0,
                "GPa/m",
                Some(20.0),
            ),
            mp(
                "smooth joint (Table 5)",
                "shear stiffness",
                6.86,
                "GPa/m",
                Some(6.86),
            ),
            mp(
                "smooth joint (Table 5)",
                "tensile strength",
                0.018,
                "MPa",
                Some(0.018),
            ),
            mp(
                "smooth joint (Table 5)",
                "shear strength",
                0.10,
                "MPa",
                Some(0.10),
            ),
            mp(
                "smooth joint (Table 5)",
                "friction coefficient",
                0.5,
                "",
                Some(3.5),
            ),
            mp(
                "flat joint (Table 6)",
                "particle density",
                2330.0,
                "kg/m^3",
                Some(2330.0),
            ),
            mp(
                "flat joint (Table 6)",
                "bond Young's modulus",
                0.6,
                "GPa",
                Some(0.6),
            ),
            mp(
                "flat joint (Table 6)",
                "normal / shear stiffness ratio",
                2.0,
                "",
                Some(0.1),
            ),
            mp(
                "flat joint (Table 6)",
                "particle friction coefficient",
                0.7,
                "",
                Some(0.7),
            ),
            mp(
                "flat joint (Table 6)",
                "bond tensile strength",
                0.36,
                "MPa",
                Some(0.36),
            ),
            mp(
                "flat joint (Table 6)",
                "bond cohesion",
                0.4,
                "MPa",
                Some(0.4),
            ),
            mp(
                "flat joint (Table 6)",
                "friction angle",
                25.0,
                "degree",
                Some(25.0),
            ),
            mp("packing", "minimum disc radius", 2.5e-4, "m", None),
        ],
        discrepancy: vec![
            format!(
                "TEST FIXTURE. The simulated values in this report are the lab values times \
                 {FACTOR}; no simulation was run. A uniform scale error keeps the squared \
                 Pearson correlation at 1 while the R2 about the 1:1 line drops, which is why \
                 the report prints both."
            ),
            "A second paragraph, to check that several paragraphs render as such.".to_string(),
        ],
        calibration: None,
        protocols: Vec::new(),
    }
}

/// A calibration section for the second report (test fixture numbers, not a calibration run).
fn fixture_calibration() -> Calibration {
    let param = |name: &str, unit: &str, initial: f64, calibrated: f64| CalibratedParameter {
        name: name.to_string(),
        unit: unit.to_string(),
        initial,
        calibrated,
        search_se: None,
        lower: Some(initial / 10.0),
        upper: Some(initial * 10.0),
    };
    let target = |name: &str, target: f64, achieved: f64, tolerance: f64| CalibrationTarget {
        name: name.to_string(),
        unit: "MPa".to_string(),
        target,
        achieved,
        tolerance,
        hit: (achieved - target).abs() <= tolerance,
        reported_only: false,
        slopes: None,
        noise: None,
        why: None,
    };
    Calibration {
        method: "TEST FIXTURE: made-up numbers standing in for a calibration run.".to_string(),
        parameters: vec![
            param("flat joint tensile strength", "MPa", 0.36, 0.52),
            param("flat joint cohesion", "MPa", 0.4, 0.61),
            param("smooth joint tensile strength", "MPa", 0.018, 0.03),
        ],
        targets: vec![
            target("mean UCS, parallel", 11.825, 11.4, 0.6),
            target("mean UCS, perpendicular", 22.567, 20.1, 1.1),
        ],
        iterations: (0..25)
            .map(|i| CalibrationIteration {
                iteration: i,
                objective: 0.02 + 3.0 * (-(i as f64) / 4.0).exp(),
                // A two-stage calibration: the first ten on coarse specimens.
                coarse: i < 10,
            })
            .collect(),
        surface_radius: None,
    }
}

/// Three protocols for the second report (TEST FIXTURE numbers, not simulation results): the
/// primary one is the top level of `input` (a prediction with made-up leave-one-out values),
/// then a prediction without leave-one-out and a fit with leave-one-out.
/// A fixture's simulated value of row `i` from its lab value.
type SimOf<'a> = &'a dyn Fn(usize, f64) -> f64;

fn fixture_protocols(input: &ReportInput) -> Vec<Protocol> {
    // Alternating relative offsets, so the values are not a pure scale of the lab.
    let wobble = |i: usize, size: f64| 1.0 + if i.is_multiple_of(2) { size } else { -size };
    let make = |key: &str,
                title: &str,
                kind: ProtocolKind,
                ucs_sim: SimOf,
                pl_sim: SimOf,
                loo: Option<(SimOf, SimOf)>| {
        let ucs: Vec<UcsRow> = input
            .ucs
            .iter()
            .enumerate()
            .map(|(i, r)| UcsRow {
                sim_mpa: ucs_sim(i, r.lab_mpa),
                ..r.clone()
            })
            .collect();
        let point_load: Vec<PlRow> = input
            .point_load
            .iter()
            .enumerate()
            .map(|(i, r)| PlRow {
                sim_force_kn: pl_sim(i, r.lab_force_kn),
                ..r.clone()
            })
            .collect();
        let loo = loo.map(|(lu, lp)| {
            let ucs_sim_mpa: Vec<f64> = ucs
                .iter()
                .enumerate()
                .map(|(i, r)| lu(i, r.lab_mpa))
                .collect();
            let pl_sim_kn: Vec<f64> = point_load
                .iter()
                .enumerate()
                .map(|(i, r)| lp(i, r.lab_force_kn))
                .collect();
            let lu_rows: Vec<UcsRow> = ucs
                .iter()
                .zip(&ucs_sim_mpa)
                .map(|(r, s)| UcsRow {
                    sim_mpa: *s,
                    ..r.clone()
                })
                .collect();
            let lp_rows: Vec<PlRow> = point_load
                .iter()
                .zip(&pl_sim_kn)
                .map(|(r, s)| PlRow {
                    sim_force_kn: *s,
                    ..r.clone()
                })
                .collect();
            Loo {
                method: "TEST FIXTURE: made-up leave-one-out values.".to_string(),
                ucs_sim_mpa,
                pl_sim_kn,
                stats: StudyStats::compute(&lu_rows, &lp_rows).expect("LOO statistics"),
            }
        });
        Protocol {
            key: key.to_string(),
            title: title.to_string(),
            kind,
            description: format!("TEST FIXTURE protocol '{key}': made-up numbers, no simulation."),
            stats: StudyStats::compute(&ucs, &point_load).expect("protocol statistics"),
            ucs,
            point_load,
            loo,
        }
    };
    vec![
        make(
            "rock",
            "Rock-level calibration (test fixture)",
            ProtocolKind::Prediction,
            &|_, lab| FACTOR * lab,
            &|_, lab| FACTOR * lab,
            Some((&|i, lab| lab * wobble(i, 0.2), &|i, lab| {
                lab * wobble(i, 0.3)
            })),
        ),
        make(
            "published",
            "Paper's parameters as published (test fixture)",
            ProtocolKind::Prediction,
            &|i, lab| 0.6 * lab * wobble(i, 0.1),
            &|i, lab| 1.8 * lab * wobble(i, 0.1),
            None,
        ),
        make(
            "specimen",
            "Per-specimen strength scaling (test fixture)",
            ProtocolKind::Fit,
            &|i, lab| lab * wobble(i, 0.02),
            &|i, lab| lab * wobble(i, 0.03),
            Some((&|i, lab| lab * wobble(i, 0.35), &|i, lab| {
                lab * wobble(i, 0.5)
            })),
        ),
    ]
}

/// Run a command with a time limit; Ok(true) when it exited successfully.
fn run_with_timeout(cmd: &mut Command, limit: Duration) -> std::io::Result<(bool, String)> {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::null()).spawn()?;
    let start = Instant::now();
    let mut stdout = child.stdout.take();
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        if let Some(out) = stdout.as_mut() {
            let _ = std::io::Read::read_to_string(out, &mut text);
        }
        text
    });
    loop {
        if let Some(status) = child.try_wait()? {
            let text = reader.join().unwrap_or_default();
            return Ok((status.success(), text));
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            let _ = reader.join();
            return Ok((false, "timed out".to_string()));
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn chromium(profile: &Path, extra: &[String], url: &str) -> (bool, String) {
    let mut cmd = Command::new(chromium_path());
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
    ])
    .arg(format!("--user-data-dir={}", profile.display()))
    .args(extra)
    .arg(url);
    run_with_timeout(&mut cmd, Duration::from_secs(180)).expect("chromium starts")
}

fn out_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report_e2e");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create the output directory");
    dir
}

#[test]
fn report_from_shipped_lab_data_renders_in_a_browser() {
    let dir = out_dir();
    let report = dir.join("report");
    let input = fixture_input();
    write_report(&input, &report).expect("write the report");

    // Files on disk, and summary.json reads back.
    let summary = Summary::read(&report.join(SUMMARY_FILE)).expect("summary.json reads back");
    assert_eq!(summary.ucs.len(), 7);
    assert_eq!(summary.point_load.len(), 10);
    assert_eq!(summary.audit.len(), input.audit.len());
    assert!(
        (summary.stats.ucs.pearson_r2 - 1.0).abs() < 1e-9,
        "sim = k lab"
    );
    let index = report.join(INDEX_FILE);
    let html = std::fs::read_to_string(&index).expect("index.html");
    assert!(html.contains("TEST FIXTURE"));
    for csv in [
        "table7_ucs",
        "table8_ucs",
        "point_load",
        "anisotropy",
        "audit",
        "micro_parameters",
    ] {
        assert!(
            report.join("tables").join(format!("{csv}.csv")).is_file(),
            "{csv}"
        );
    }

    let chromium_bin = chromium_path();
    if !chromium_bin.exists() {
        let msg = format!(
            "{} not found: skipped the browser rendering check (install it with \
             `apt-get install -y chromium`; set REQUIRE_CHROMIUM=1 to make this a failure)",
            chromium_bin.display()
        );
        if std::env::var("REQUIRE_CHROMIUM").as_deref() == Ok("1") {
            panic!("{msg}");
        }
        eprintln!("{msg}");
        return;
    }
    let url = format!(
        "file://{}",
        index
            .canonicalize()
            .expect("absolute path of index.html")
            .display()
    );

    // The rendered DOM has the tables, the inline SVG figures and their text.
    let (ok, dom) = chromium(&dir.join("profile-dom"), &["--dump-dom".to_string()], &url);
    assert!(ok, "chromium --dump-dom failed: {dom}");
    // Provenance, Table 7, by orientation, Table 8, point load, anisotropy, audit counts,
    // audit findings, micro-parameters.
    let tables = dom.matches("<table").count();
    assert_eq!(tables, 9, "tables in the rendered DOM");
    let svgs = dom.matches("<svg").count();
    assert_eq!(svgs, 3 + 7 + 4, "inline SVG figures in the rendered DOM");
    assert!(
        dom.contains("R² (1:1 line) = "),
        "R2 text of the scatter figures"
    );
    assert!(dom.contains("Paper (Table 8): lab vs PFC2D UCS"));
    assert!(dom.contains("What the simulation gets wrong and why"));
    assert!(
        !dom.contains("id=\"calibration\""),
        "no calibration section without one"
    );

    assert!(
        !dom.contains("id=\"protocols\""),
        "no protocols section without protocols"
    );

    // With a calibration and protocols, their sections render (and only then).
    let mut with_calibration = input.clone();
    with_calibration.calibration = Some(fixture_calibration());
    with_calibration.protocols = fixture_protocols(&input);
    let report_cal = dir.join("report_with_calibration");
    write_report(&with_calibration, &report_cal).expect("write the second report");
    let url_cal = format!(
        "file://{}",
        report_cal
            .join(INDEX_FILE)
            .canonicalize()
            .expect("absolute path")
            .display()
    );
    let (ok, dom_cal) = chromium(
        &dir.join("profile-cal"),
        &["--dump-dom".to_string()],
        &url_cal,
    );
    assert!(ok, "chromium --dump-dom failed on the calibrated report");
    assert!(dom_cal.contains("id=\"calibration\""));
    assert!(dom_cal.contains("Calibration objective per iteration"));
    // Each stage's iterations and objectives apart (the coarse one's against other targets).
    assert!(
        dom_cal.contains("coarse stage 10 iterations, objective 3.02 → 0.336")
            && dom_cal.contains("15 iterations at full size, objective 0.266 → 0.0274"),
        "calibration stages"
    );
    // Two calibration tables more; the protocol summary and, per protocol, its Table 7,
    // Table 8 and point-load table; per prediction (rock, published: not the fit) the R2
    // budget's two tables.
    assert_eq!(
        dom_cal.matches("<table").count(),
        11 + 1 + 3 * 3 + 2 * 2,
        "calibration and protocol tables"
    );
    assert_eq!(
        dom_cal
            .matches("Where the misfit comes from: the R² budget")
            .count(),
        2,
        "one budget per prediction"
    );
    assert!(dom_cal.contains("Protocols: does R² = 0.99 reproduce?"));
    assert!(dom_cal.contains("fitted to these very values: not a prediction"));
    assert!(dom_cal.contains("leave-one-out R² (1:1 line) = "));
    assert_eq!(
        dom_cal.matches("<svg").count(),
        3 + 7 + 4 + 1 + 3,
        "one Figure 17 per protocol more, and the objective"
    );
    for key in ["rock", "published", "specimen"] {
        assert!(
            report_cal
                .join("figures")
                .join(format!("figure17_{key}.svg"))
                .is_file(),
            "{key}"
        );
    }
    let summary_cal = Summary::read(&report_cal.join(SUMMARY_FILE)).expect("summary.json");
    assert_eq!(summary_cal.protocols.len(), 3);
    assert!(summary_cal.protocols[1].loo_r2_ucs.is_none());

    // A screenshot: a PNG, big enough not to be a blank page.
    let png = dir.join("report.png");
    let (ok, _) = chromium(
        &dir.join("profile-shot"),
        &[
            format!("--screenshot={}", png.display()),
            "--window-size=1280,4000".to_string(),
            "--hide-scrollbars".to_string(),
        ],
        &url,
    );
    assert!(ok, "chromium --screenshot failed");
    let bytes = std::fs::read(&png).expect("the screenshot exists");
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "the screenshot is a PNG"
    );
    // Width and height from the IHDR chunk.
    let width = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
    let height = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
    assert_eq!((width, height), (1280, 4000), "screenshot size");
    // A blank 1280x4000 page compresses to about 23 kB, a heading and a line of text to
    // about 26 kB (measured with Debian's Chromium); this report's first 4000 px to ~500 kB.
    assert!(
        bytes.len() > 150_000,
        "screenshot is only {} bytes: blank page?",
        bytes.len()
    );
    eprintln!("screenshot: {} ({} bytes)", png.display(), bytes.len());

    // A screenshot of the report with protocols, tall enough to hold their section (from
    // about 3800 px to about 10900 px with this fixture; headless Chromium does not scroll to
    // a #fragment before taking it).
    let png = dir.join("report_protocols.png");
    let (ok, _) = chromium(
        &dir.join("profile-shot-protocols"),
        &[
            format!("--screenshot={}", png.display()),
            "--window-size=1280,11500".to_string(),
            "--hide-scrollbars".to_string(),
        ],
        &url_cal,
    );
    assert!(
        ok,
        "chromium --screenshot of the report with protocols failed"
    );
    let bytes = std::fs::read(&png).expect("the screenshot exists");
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
    let height = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
    assert_eq!(height, 11500, "screenshot height");
    assert!(
        bytes.len() > 600_000,
        "screenshot is only {} bytes: blank page?",
        bytes.len()
    );
    eprintln!("screenshot: {} ({} bytes)", png.display(), bytes.len());
}
