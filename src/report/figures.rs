//! Figures as SVG text, drawn with plotters' SVG backend (text is emitted as SVG `<text>`,
//! so no font files are needed and the browser renders the labels).
//!
//! Each figure shows its input points and what follows from them (fit lines, R2); nothing
//! else.

use plotters::prelude::*;

use crate::analysis::{linear_fit, Stats};
use crate::data::Orientation;

use super::error::{ReportError, Result};
use super::format::{compact, fixed, MINUS};
use super::model::{CalibrationIteration, Curve};

/// Colour of parallel-loading markers (blue, colour-blind safe with the orange).
pub const PARALLEL_COLOUR: RGBColor = RGBColor(0, 114, 178);
/// Colour of perpendicular-loading markers (orange).
pub const PERPENDICULAR_COLOUR: RGBColor = RGBColor(213, 94, 0);
/// Colour of fit lines and simulated curves.
const FIT_COLOUR: RGBColor = RGBColor(60, 60, 60);
/// Grey of the 1:1 line and reference lines.
const REFERENCE_COLOUR: RGBColor = RGBColor(120, 120, 120);
/// Grid lines.
const GRID_COLOUR: RGBColor = RGBColor(226, 229, 233);
/// Font family of all text.
const FONT: &str = "sans-serif";

/// Scatter figure size, px.
pub const SCATTER_SIZE: (u32, u32) = (540, 500);
/// Stress-strain panel size, px.
pub const CURVE_SIZE: (u32, u32) = (420, 320);
/// Objective plot size, px.
pub const OBJECTIVE_SIZE: (u32, u32) = (640, 320);

/// The colour of an orientation's markers.
pub fn orientation_colour(o: Orientation) -> RGBColor {
    match o {
        Orientation::Parallel => PARALLEL_COLOUR,
        Orientation::Perpendicular => PERPENDICULAR_COLOUR,
    }
}

fn plot_err<E: std::fmt::Debug>(figure: &str) -> impl Fn(E) -> ReportError + '_ {
    move |e| ReportError::Plot {
        figure: figure.to_string(),
        message: format!("{e:?}"),
    }
}

/// Escape text for XML content.
fn xml_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Give plotters' SVG an accessible role and a `<title>` (the figure's name in the DOM).
fn with_title(svg: String, title: &str) -> String {
    match (svg.find("<svg"), svg.find('>')) {
        (Some(start), Some(end)) if start < end => {
            let (head, rest) = svg.split_at(end);
            format!(
                "{head} role=\"img\" aria-label=\"{t}\"><title>{t}</title>{}",
                &rest[1..],
                t = xml_escape(title)
            )
        }
        _ => svg,
    }
}

/// A legend sample of a dashed line: two dashes.
fn dashed_legend<'a, DB: DrawingBackend + 'a>(
    at: (i32, i32),
    style: ShapeStyle,
) -> impl IntoDynElement<'a, DB, (i32, i32)> + 'a {
    EmptyElement::at(at)
        + PathElement::new(vec![(0, 0), (7, 0)], style)
        + PathElement::new(vec![(11, 0), (18, 0)], style)
}

/// Pixel offsets of a closed outline of plotters' `TriangleMarker` of `size` (which is
/// always filled), for an open triangle marker.
fn open_triangle(size: i32) -> Vec<(i32, i32)> {
    let vertex = |deg: f64| {
        let rad = deg.to_radians();
        (
            (rad.cos() * f64::from(size)).round() as i32,
            (rad.sin() * f64::from(size)).round() as i32,
        )
    };
    let top = vertex(-90.0);
    vec![top, vertex(-210.0), vertex(-330.0), top]
}

/// A round number at least `x` (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6 or 8 times a power of ten).
pub fn nice_ceil(x: f64) -> f64 {
    if !x.is_finite() || x <= 0.0 {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    for m in [1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0] {
        if m * p >= x * (1.0 - 1e-12) {
            return m * p;
        }
    }
    10.0 * p
}

/// A straight line `y = slope * x + intercept`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    /// Slope, unit of y per unit of x.
    pub slope: f64,
    /// Intercept, unit of y.
    pub intercept: f64,
}

impl LineFit {
    /// `y = 1.024 x − 0.880` with `decimals` decimals.
    pub fn equation(&self, decimals: usize) -> String {
        let magnitude = fixed(self.intercept.abs(), decimals);
        let zero = magnitude.chars().all(|c| c == '0' || c == '.');
        let sign = if self.intercept < 0.0 && !zero {
            MINUS
        } else {
            '+'
        };
        format!("y = {} x {sign} {magnitude}", fixed(self.slope, decimals),)
    }

    /// The part of the line inside the square `[lo, hi]^2`, if any.
    fn clip(&self, lo: f64, hi: f64) -> Option<[(f64, f64); 2]> {
        let y = |x: f64| self.slope * x + self.intercept;
        let (mut a, mut b) = (lo, hi);
        if self.slope != 0.0 {
            let x_at = |yy: f64| (yy - self.intercept) / self.slope;
            let (x1, x2) = (x_at(lo), x_at(hi));
            a = a.max(x1.min(x2));
            b = b.min(x1.max(x2));
        } else if !(lo..=hi).contains(&self.intercept) {
            return None;
        }
        (a < b).then(|| [(a, y(a)), (b, y(b))])
    }
}

/// One point of a lab-vs-simulated scatter.
#[derive(Clone, Debug, PartialEq)]
pub struct ScatterPoint {
    /// Specimen key.
    pub sample_id: String,
    /// Loading direction, which sets the marker.
    pub orientation: Orientation,
    /// Lab value (x).
    pub lab: f64,
    /// Simulated value (y).
    pub sim: f64,
}

/// What a scatter shows: its points, fit and statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct ScatterSummary {
    /// Agreement statistics of the points (R2 about the 1:1 line, Pearson r2, ...).
    pub stats: Stats,
    /// Least-squares line of sim on lab.
    pub fit: LineFit,
}

impl ScatterSummary {
    /// Statistics and fit of the points; `None` if they have too few points or no spread.
    pub fn of(points: &[ScatterPoint]) -> Option<ScatterSummary> {
        let lab: Vec<f64> = points.iter().map(|p| p.lab).collect();
        let sim: Vec<f64> = points.iter().map(|p| p.sim).collect();
        let stats = Stats::compute(&lab, &sim).ok()?;
        let (slope, intercept) = linear_fit(&lab, &sim).ok()?;
        Some(ScatterSummary {
            stats,
            fit: LineFit { slope, intercept },
        })
    }
}

/// Titles and units of a scatter.
#[derive(Clone, Debug)]
pub struct ScatterSpec<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// Axis label of the lab values (x).
    pub x_label: &'a str,
    /// Axis label of the simulated values (y).
    pub y_label: &'a str,
    /// Upper end of both axes (both start at 0), in the values' unit.
    pub axis_max: f64,
    /// Decimals of the fit equation.
    pub decimals: usize,
}

/// A drawn scatter and where its marks landed (SVG px), for checking.
#[derive(Clone, Debug)]
pub struct RenderedScatter {
    /// The SVG document.
    pub svg: String,
    /// What it shows.
    pub summary: ScatterSummary,
    /// Pixel centre of each point, in input order.
    pub points_px: Vec<(i32, i32)>,
    /// Pixel ends of the 1:1 line.
    pub one_to_one_px: [(i32, i32); 2],
    /// The R2 text as drawn, two lines.
    pub r2_lines: [String; 2],
    /// What the leave-one-out series shows, when one was drawn and gives statistics.
    pub loo_summary: Option<ScatterSummary>,
    /// Pixel centre of each leave-one-out point, in input order (empty without one).
    pub loo_points_px: Vec<(i32, i32)>,
    /// The leave-one-out R2 text as drawn, when there is one.
    pub loo_r2_line: Option<String>,
}

/// Upper end of a scatter's axes that holds all `values` with some room.
pub fn scatter_axis_max(values: impl Iterator<Item = f64>) -> f64 {
    nice_ceil(values.fold(0.0, f64::max) * 1.08)
}

/// Lab (x) vs simulated (y) scatter: markers by orientation (parallel: circles, perpendicular:
/// triangles), the 1:1 line (dashed), the least-squares line with its equation, R2 about the
/// 1:1 line and the fit's r2 printed. `None` when the points give no statistics.
pub fn scatter(spec: &ScatterSpec, points: &[ScatterPoint]) -> Result<Option<RenderedScatter>> {
    scatter_with_loo(spec, points, None)
}

/// [`scatter`] with an optional second series: leave-one-out predictions of the same
/// specimens, drawn as open markers of the same shapes and colours, with their R2 about the
/// 1:1 line printed under the first. The fit line is that of the first series only.
pub fn scatter_with_loo(
    spec: &ScatterSpec,
    points: &[ScatterPoint],
    loo: Option<&[ScatterPoint]>,
) -> Result<Option<RenderedScatter>> {
    let Some(summary) = ScatterSummary::of(points) else {
        return Ok(None);
    };
    let loo_summary = loo.and_then(ScatterSummary::of);
    let loo_r2_line = loo_summary.as_ref().map(|l| {
        format!(
            "leave-one-out R\u{b2} (1:1 line) = {}, n = {}",
            fixed(l.stats.r2, 4),
            l.stats.n
        )
    });
    let err = plot_err(spec.title);
    let (lo, hi) = (0.0, spec.axis_max);
    let r2_lines = [
        format!("R\u{b2} (1:1 line) = {}", fixed(summary.stats.r2, 4)),
        format!(
            "r\u{b2} (fit) = {}, n = {}",
            fixed(summary.stats.pearson_r2, 4),
            summary.stats.n
        ),
    ];
    let mut svg = String::new();
    let points_px: Vec<(i32, i32)>;
    let loo_points_px: Vec<(i32, i32)>;
    let one_to_one_px: [(i32, i32); 2];
    {
        let root = SVGBackend::with_string(&mut svg, SCATTER_SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(&err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(spec.title, (FONT, 19))
            .margin(14)
            .x_label_area_size(50)
            .y_label_area_size(62)
            .build_cartesian_2d(lo..hi, lo..hi)
            .map_err(&err)?;
        chart
            .configure_mesh()
            .x_desc(spec.x_label)
            .y_desc(spec.y_label)
            .x_labels(7)
            .y_labels(7)
            .x_label_formatter(&|v| compact(*v, 4))
            .y_label_formatter(&|v| compact(*v, 4))
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .light_line_style(TRANSPARENT)
            .bold_line_style(GRID_COLOUR)
            .draw()
            .map_err(&err)?;

        chart
            .draw_series(DashedLineSeries::new(
                vec![(lo, lo), (hi, hi)],
                7,
                5,
                REFERENCE_COLOUR.stroke_width(1),
            ))
            .map_err(&err)?
            .label("1:1 line")
            .legend(|(x, y)| dashed_legend((x, y), REFERENCE_COLOUR.stroke_width(1)));
        if let Some(segment) = summary.fit.clip(lo, hi) {
            chart
                .draw_series(LineSeries::new(segment, FIT_COLOUR.stroke_width(2)))
                .map_err(&err)?
                .label(format!("fit: {}", summary.fit.equation(spec.decimals)))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], FIT_COLOUR.stroke_width(2))
                });
        }
        let of = |o: Orientation| -> Vec<(f64, f64)> {
            points
                .iter()
                .filter(|p| p.orientation == o)
                .map(|p| (p.lab, p.sim))
                .collect()
        };
        let parallel = of(Orientation::Parallel);
        if !parallel.is_empty() {
            chart
                .draw_series(
                    parallel
                        .iter()
                        .map(|&c| Circle::new(c, 5, PARALLEL_COLOUR.filled())),
                )
                .map_err(&err)?
                .label("load parallel to laminae")
                .legend(|(x, y)| Circle::new((x + 9, y), 5, PARALLEL_COLOUR.filled()));
        }
        let perpendicular = of(Orientation::Perpendicular);
        if !perpendicular.is_empty() {
            chart
                .draw_series(
                    perpendicular
                        .iter()
                        .map(|&c| TriangleMarker::new(c, 7, PERPENDICULAR_COLOUR.filled())),
                )
                .map_err(&err)?
                .label("load perpendicular to laminae")
                .legend(|(x, y)| TriangleMarker::new((x + 9, y), 7, PERPENDICULAR_COLOUR.filled()));
        }
        if let Some(loo) = loo {
            let of = |o: Orientation| -> Vec<(f64, f64)> {
                loo.iter()
                    .filter(|p| p.orientation == o)
                    .map(|p| (p.lab, p.sim))
                    .collect()
            };
            let parallel = of(Orientation::Parallel);
            if !parallel.is_empty() {
                chart
                    .draw_series(
                        parallel
                            .iter()
                            .map(|&c| Circle::new(c, 5, PARALLEL_COLOUR.stroke_width(2))),
                    )
                    .map_err(&err)?
                    .label("leave-one-out, parallel")
                    .legend(|(x, y)| Circle::new((x + 9, y), 5, PARALLEL_COLOUR.stroke_width(2)));
            }
            let perpendicular = of(Orientation::Perpendicular);
            if !perpendicular.is_empty() {
                chart
                    .draw_series(perpendicular.iter().map(|&c| {
                        EmptyElement::at(c)
                            + PathElement::new(
                                open_triangle(7),
                                PERPENDICULAR_COLOUR.stroke_width(2),
                            )
                    }))
                    .map_err(&err)?
                    .label("leave-one-out, perpendicular")
                    .legend(|(x, y)| {
                        EmptyElement::at((x + 9, y))
                            + PathElement::new(
                                open_triangle(7),
                                PERPENDICULAR_COLOUR.stroke_width(2),
                            )
                    });
            }
        }
        chart
            .draw_series(r2_lines.iter().chain(loo_r2_line.as_ref()).enumerate().map(
                |(i, line)| {
                    Text::new(
                        line.clone(),
                        (
                            lo + 0.03 * (hi - lo),
                            hi - (0.03 + 0.065 * i as f64) * (hi - lo),
                        ),
                        (FONT, 16).into_font().color(&BLACK),
                    )
                },
            ))
            .map_err(&err)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .margin(10)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.92))
            .border_style(RGBColor(200, 200, 200))
            .draw()
            .map_err(&err)?;
        points_px = points
            .iter()
            .map(|p| chart.backend_coord(&(p.lab, p.sim)))
            .collect();
        loo_points_px = loo
            .unwrap_or_default()
            .iter()
            .map(|p| chart.backend_coord(&(p.lab, p.sim)))
            .collect();
        one_to_one_px = [
            chart.backend_coord(&(lo, lo)),
            chart.backend_coord(&(hi, hi)),
        ];
        root.present().map_err(&err)?;
    }
    Ok(Some(RenderedScatter {
        svg: with_title(svg, spec.title),
        summary,
        points_px,
        one_to_one_px,
        r2_lines,
        loo_summary,
        loo_points_px,
        loo_r2_line,
    }))
}

/// Stress-strain curve of one simulated UCS specimen (solid), with the lab modulus as a
/// dashed line from the origin up to the lab UCS (or the simulated peak when the lab UCS is
/// unknown). Strain is shown in per cent.
pub fn stress_strain(
    curve: &Curve,
    lab_ucs_mpa: Option<f64>,
    sim_e_mpa: Option<f64>,
) -> Result<String> {
    let title = format!("{} ({} loading)", curve.sample_id, curve.orientation);
    let err = plot_err(&title);
    let to_pct = 100.0;
    let peak = curve.stress_mpa.iter().copied().fold(0.0, f64::max);
    let strain_max = curve.strain.iter().copied().fold(0.0, f64::max);
    let lab_line = curve.lab_e_mpa.filter(|e| *e > 0.0).map(|e| {
        let top = lab_ucs_mpa.filter(|u| *u > 0.0).unwrap_or(peak);
        (e, top / e, top)
    });
    let x_max = nice_ceil(strain_max.max(lab_line.map_or(0.0, |l| l.1)) * to_pct * 1.05);
    let y_max = nice_ceil(peak.max(lab_line.map_or(0.0, |l| l.2)) * 1.1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, CURVE_SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(&err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&title, (FONT, 17))
            .margin(10)
            .x_label_area_size(44)
            .y_label_area_size(52)
            .build_cartesian_2d(0.0..x_max, 0.0..y_max)
            .map_err(&err)?;
        chart
            .configure_mesh()
            .x_desc("axial strain (%)")
            .y_desc("axial stress (MPa)")
            .x_labels(6)
            .y_labels(6)
            .x_label_formatter(&|v| compact(*v, 4))
            .y_label_formatter(&|v| compact(*v, 4))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .light_line_style(TRANSPARENT)
            .bold_line_style(GRID_COLOUR)
            .draw()
            .map_err(&err)?;
        let colour = orientation_colour(curve.orientation);
        let sim_label = match sim_e_mpa {
            Some(e) => format!("simulated (E = {} MPa)", fixed(e, 0)),
            None => "simulated".to_string(),
        };
        chart
            .draw_series(LineSeries::new(
                curve
                    .strain
                    .iter()
                    .zip(&curve.stress_mpa)
                    .map(|(e, s)| (e * to_pct, *s)),
                colour.stroke_width(2),
            ))
            .map_err(&err)?
            .label(sim_label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
        if let Some((e, strain_top, top)) = lab_line {
            let label = match lab_ucs_mpa {
                Some(_) => format!("lab E = {} MPa, up to lab UCS", fixed(e, 0)),
                None => format!("lab E = {} MPa", fixed(e, 0)),
            };
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(0.0, 0.0), (strain_top * to_pct, top)],
                    6,
                    4,
                    BLACK.stroke_width(2),
                ))
                .map_err(&err)?
                .label(label)
                .legend(|(x, y)| dashed_legend((x, y), BLACK.stroke_width(2)));
            if lab_ucs_mpa.is_some() {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (strain_top * to_pct, top),
                        4,
                        BLACK.stroke_width(2),
                    )))
                    .map_err(&err)?;
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .margin(8)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.92))
            .border_style(RGBColor(200, 200, 200))
            .draw()
            .map_err(&err)?;
        root.present().map_err(&err)?;
    }
    Ok(with_title(svg, &format!("Stress-strain curve, {title}")))
}

/// Calibration objective per iteration (log scale when all positive and spanning more than
/// two decades).
pub fn objective(iterations: &[CalibrationIteration]) -> Result<Option<String>> {
    if iterations.is_empty() {
        return Ok(None);
    }
    let title = "Calibration objective per iteration";
    let err = plot_err(title);
    let first = iterations.iter().map(|i| i.iteration).min().unwrap_or(0) as f64;
    let last = iterations.iter().map(|i| i.iteration).max().unwrap_or(0) as f64;
    let x_range = first..(last.max(first + 1.0));
    let lo = iterations
        .iter()
        .map(|i| i.objective)
        .fold(f64::INFINITY, f64::min);
    let hi = iterations
        .iter()
        .map(|i| i.objective)
        .fold(f64::NEG_INFINITY, f64::max);
    let points: Vec<(f64, f64)> = iterations
        .iter()
        .map(|i| (i.iteration as f64, i.objective))
        .collect();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, OBJECTIVE_SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(&err)?;
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(title, (FONT, 17))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(64);
        if lo > 0.0 && hi / lo > 100.0 {
            let mut chart = builder
                .build_cartesian_2d(x_range, (lo * 0.8..hi * 1.25).log_scale())
                .map_err(&err)?;
            chart
                .configure_mesh()
                .x_desc("iteration")
                .y_desc("objective (log scale)")
                .label_style((FONT, 14))
                .axis_desc_style((FONT, 15))
                .x_label_formatter(&|v| compact(*v, 6))
                .y_label_formatter(&|v| compact(*v, 2))
                .light_line_style(TRANSPARENT)
                .bold_line_style(GRID_COLOUR)
                .draw()
                .map_err(&err)?;
            draw_stages(&mut chart, &points, iterations).map_err(&err)?;
        } else {
            let pad = if hi > lo {
                0.08 * (hi - lo)
            } else {
                0.5 * hi.abs().max(1.0)
            };
            let y_lo = if lo >= 0.0 { 0.0 } else { lo - pad };
            let mut chart = builder
                .build_cartesian_2d(x_range, y_lo..hi + pad)
                .map_err(&err)?;
            chart
                .configure_mesh()
                .x_desc("iteration")
                .y_desc("objective")
                .label_style((FONT, 14))
                .axis_desc_style((FONT, 15))
                .x_label_formatter(&|v| compact(*v, 6))
                .y_label_formatter(&|v| compact(*v, 3))
                .light_line_style(TRANSPARENT)
                .bold_line_style(GRID_COLOUR)
                .draw()
                .map_err(&err)?;
            draw_stages(&mut chart, &points, iterations).map_err(&err)?;
        }
        root.present().map_err(&err)?;
    }
    Ok(Some(with_title(svg, title)))
}

/// The objective's lines (one per stage) and points (hollow on the coarse stage) on either
/// of [`objective`]'s charts. A coarse stage's objective is against other targets, so its
/// line does not run on into the full-size stage's.
fn draw_stages<'a, CT>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, CT>,
    points: &[(f64, f64)],
    iterations: &[CalibrationIteration],
) -> std::result::Result<(), DrawingAreaErrorKind<<SVGBackend<'a> as DrawingBackend>::ErrorType>>
where
    CT: CoordTranslate<From = (f64, f64)>,
{
    let split = iterations.iter().take_while(|i| i.coarse).count();
    for stage in [&points[..split], &points[split..]] {
        if stage.is_empty() {
            continue;
        }
        chart.draw_series(LineSeries::new(
            stage.iter().copied(),
            FIT_COLOUR.stroke_width(2),
        ))?;
    }
    chart.draw_series(points.iter().zip(iterations).map(|(&c, it)| {
        let style = if it.coarse {
            FIT_COLOUR.stroke_width(1)
        } else {
            FIT_COLOUR.filled()
        };
        Circle::new(c, 3, style)
    }))?;
    Ok(())
}

/// A picture made elsewhere, checked and made ready to inline in HTML: any XML prolog,
/// doctype or leading comment is dropped; it must then be an `<svg>` element, with no
/// script, no event handler attribute and no network reference.
pub fn inline_svg(svg: &str, what: &str) -> Result<String> {
    let mut rest = svg.trim_start_matches('\u{feff}').trim_start();
    loop {
        let skip_to = if rest.starts_with("<?") {
            rest.find("?>").map(|i| i + 2)
        } else if rest.starts_with("<!--") {
            rest.find("-->").map(|i| i + 3)
        } else if rest.starts_with("<!") {
            rest.find('>').map(|i| i + 1)
        } else {
            break;
        };
        match skip_to {
            Some(i) => rest = rest[i..].trim_start(),
            None => break,
        }
    }
    let bad = |why: &str| ReportError::Invalid(format!("{what}: {why}"));
    if !rest.starts_with("<svg") {
        return Err(bad("not an SVG document (it does not start with <svg)"));
    }
    let lower = rest.to_ascii_lowercase();
    if lower.contains("<script") || lower.contains("javascript:") {
        return Err(bad("contains a script"));
    }
    if lower.contains("<foreignobject") {
        return Err(bad("contains foreignObject"));
    }
    let namespaces = ["http://www.w3.org/2000/svg", "http://www.w3.org/1999/xlink"];
    let mut scrubbed = lower.clone();
    for ns in namespaces {
        scrubbed = scrubbed.replace(ns, "");
    }
    if scrubbed.contains("http://") || scrubbed.contains("https://") {
        return Err(bad("refers to a network resource"));
    }
    if scrubbed
        .split(|c: char| c.is_whitespace())
        .any(|token| token.starts_with("on") && token.contains('='))
    {
        return Err(bad("has an event handler attribute"));
    }
    Ok(rest.trim_end().to_string())
}

#[cfg(test)]
mod tests {
    //! Figure tests: the SVG holds the points, the R2 text and the 1:1 line.

    use super::*;

    fn points() -> Vec<ScatterPoint> {
        // Table 8 of the paper (lab, PFC), MPa, with our orientation keys.
        [
            ("SH-1", Orientation::Perpendicular, 26.30, 26.01),
            ("SH-2", Orientation::Perpendicular, 22.83, 22.50),
            ("SH-3", Orientation::Perpendicular, 18.57, 18.05),
            ("SH-4", Orientation::Parallel, 15.41, 15.00),
            ("SH-5", Orientation::Parallel, 13.15, 12.90),
            ("SH-6", Orientation::Parallel, 10.84, 10.00),
            ("SH-7", Orientation::Parallel, 7.90, 7.15),
        ]
        .iter()
        .map(|&(id, o, lab, sim)| ScatterPoint {
            sample_id: id.to_string(),
            orientation: o,
            lab,
            sim,
        })
        .collect()
    }

    fn spec() -> ScatterSpec<'static> {
        ScatterSpec {
            title: "Paper: Table 8",
            x_label: "lab UCS (MPa)",
            y_label: "PFC UCS (MPa)",
            axis_max: 30.0,
            decimals: 3,
        }
    }

    #[test]
    fn nice_numbers() {
        assert_eq!(nice_ceil(28.4), 30.0);
        assert_eq!(nice_ceil(24.0), 25.0);
        assert_eq!(nice_ceil(1.08), 1.2);
        assert_eq!(nice_ceil(0.0), 1.0);
        assert_eq!(nice_ceil(0.0051), 0.006);
        assert_eq!(scatter_axis_max([26.3, 26.01].into_iter()), 30.0);
    }

    #[test]
    fn scatter_has_points_r2_and_one_to_one_line() {
        let pts = points();
        let r = scatter(&spec(), &pts)
            .expect("draws")
            .expect("has statistics");
        let svg = &r.svg;
        assert!(svg.starts_with("<svg"), "{}", &svg[..80]);
        // Every point is drawn at its pixel place: parallel ones as circles ...
        for (p, (x, y)) in pts.iter().zip(&r.points_px) {
            if p.orientation == Orientation::Parallel {
                assert!(
                    svg.contains(&format!("<circle cx=\"{x}\" cy=\"{y}\"")),
                    "{} at ({x}, {y}) missing",
                    p.sample_id
                );
            } else {
                // ... perpendicular ones as triangles: a polygon whose vertices surround it.
                let hit = svg
                    .lines()
                    .filter(|l| l.contains("<polygon"))
                    .any(|l| l.contains(&format!("{},", x)) && l.contains(&format!(",{}", y - 7)));
                assert!(hit, "{} triangle at ({x}, {y}) missing", p.sample_id);
            }
        }
        // Points are distinct and inside the figure.
        let (w, h) = SCATTER_SIZE;
        assert!(r
            .points_px
            .iter()
            .all(|&(x, y)| x > 0 && y > 0 && x < w as i32 && y < h as i32));
        // Four parallel circles and one in the legend.
        assert_eq!(svg.matches("<circle").count(), 5);
        // R2 about the 1:1 line of Table 8 (0.9924) and the fit's r2 (0.9994) are printed.
        assert_eq!(r.r2_lines[0], "R\u{b2} (1:1 line) = 0.9924");
        assert_eq!(r.r2_lines[1], "r\u{b2} (fit) = 0.9994, n = 7");
        for line in &r.r2_lines {
            assert!(svg.contains(&format!(">\n{line}\n<")), "{line} missing");
        }
        // The 1:1 line runs from the origin to the top right corner: a dashed polyline
        // starts at the origin's pixel and its legend entry is there.
        let [(x0, y0), (x1, y1)] = r.one_to_one_px;
        assert!(x1 > x0 && y1 < y0, "1:1 line goes up and right");
        assert!(
            svg.contains(&format!("points=\"{x0},{y0} ")),
            "no line starts at the origin ({x0}, {y0})"
        );
        assert!(svg.contains("1:1 line"));
        // The fit line of Table 8: slope 1.024, intercept -0.880 (see analysis::stats tests).
        assert!(
            svg.contains("fit: y = 1.024 x \u{2212} 0.880"),
            "equation missing"
        );
        assert!((r.summary.fit.slope - 1.024112).abs() < 1e-6);
        // Titled, with text as SVG <text> (no font files needed).
        assert!(svg.contains("<title>Paper: Table 8</title>"));
        assert!(svg.contains("<text"));
        assert!(svg.contains("lab UCS (MPa)") && svg.contains("PFC UCS (MPa)"));
    }

    #[test]
    fn scatter_with_loo_draws_open_markers_and_their_r2() {
        let pts = points();
        let loo: Vec<ScatterPoint> = pts
            .iter()
            .map(|p| ScatterPoint {
                sim: 0.8 * p.lab + 2.0,
                ..p.clone()
            })
            .collect();
        let r = scatter_with_loo(&spec(), &pts, Some(&loo))
            .expect("draws")
            .expect("has statistics");
        let l = r.loo_summary.as_ref().expect("LOO statistics");
        assert_eq!(l.stats, ScatterSummary::of(&loo).expect("stats").stats);
        let line = r.loo_r2_line.as_deref().expect("LOO R2 line");
        assert_eq!(
            line,
            format!(
                "leave-one-out R\u{b2} (1:1 line) = {}, n = 7",
                fixed(l.stats.r2, 4)
            )
        );
        assert!(r.svg.contains(&format!(">\n{line}\n<")), "{line} missing");
        // The first series and its R2 are as without LOO.
        let plain = scatter(&spec(), &pts).expect("draws").expect("stats");
        assert_eq!(r.r2_lines, plain.r2_lines);
        assert_eq!(r.points_px, plain.points_px);
        assert!(plain.loo_summary.is_none() && plain.loo_points_px.is_empty());
        assert!(!plain.svg.contains("leave-one-out"));
        // Open circles (no fill) at each parallel LOO point, and their legend entries.
        for (p, (x, y)) in loo.iter().zip(&r.loo_points_px) {
            if p.orientation == Orientation::Parallel {
                let at = r
                    .svg
                    .find(&format!("<circle cx=\"{x}\" cy=\"{y}\""))
                    .unwrap_or_else(|| panic!("{} LOO at ({x}, {y}) missing", p.sample_id));
                let tag = &r.svg[at..at + r.svg[at..].find("/>").expect("tag ends")];
                assert!(tag.contains("fill=\"none\""), "{tag}");
            } else {
                // An outlined triangle: a closed polyline from its top vertex.
                let start = format!("points=\"{x},{} ", y - 7);
                let at = r
                    .svg
                    .find(&start)
                    .unwrap_or_else(|| panic!("{} LOO triangle missing", p.sample_id));
                let line_start = r.svg[..at].rfind('<').expect("tag start");
                let tag = &r.svg[line_start..at];
                assert!(
                    tag.starts_with("<polyline") && tag.contains("fill=\"none\""),
                    "{tag}"
                );
            }
        }
        assert!(r.svg.contains("leave-one-out, parallel"));
        assert!(r.svg.contains("leave-one-out, perpendicular"));
    }

    #[test]
    fn scatter_without_statistics_is_none() {
        let one = &points()[..1];
        assert!(scatter(&spec(), one).expect("no drawing error").is_none());
    }

    #[test]
    fn fit_line_is_clipped_to_the_plot() {
        let f = LineFit {
            slope: 2.0,
            intercept: -10.0,
        };
        let [(xa, ya), (xb, yb)] = f.clip(0.0, 30.0).expect("crosses the square");
        assert_eq!((xa, ya), (5.0, 0.0));
        assert_eq!((xb, yb), (20.0, 30.0));
        assert!(LineFit {
            slope: 0.0,
            intercept: 40.0
        }
        .clip(0.0, 30.0)
        .is_none());
        assert_eq!(f.equation(2), "y = 2.00 x \u{2212} 10.00");
    }

    #[test]
    fn stress_strain_has_curve_and_dashed_lab_modulus() {
        let curve = Curve {
            sample_id: "SH-1".to_string(),
            orientation: Orientation::Perpendicular,
            strain: vec![0.0, 0.001, 0.002, 0.003, 0.0035],
            stress_mpa: vec![0.0, 6.0, 12.0, 17.0, 15.0],
            lab_e_mpa: Some(6541.0),
        };
        let svg = stress_strain(&curve, Some(26.30), Some(6000.0)).expect("draws");
        assert!(svg.contains("SH-1 (perpendicular loading)"));
        assert!(svg.contains("lab E = 6541 MPa, up to lab UCS"));
        assert!(svg.contains("simulated (E = 6000 MPa)"));
        assert!(svg.contains("axial strain (%)"));
        // The dashed line is many short polylines; the curve is one with all five points.
        let polylines = svg.matches("<polyline").count();
        assert!(polylines > 10, "{polylines} polylines: no dashes?");
        let no_lab = Curve {
            lab_e_mpa: None,
            ..curve
        };
        let svg = stress_strain(&no_lab, None, None).expect("draws");
        assert!(!svg.contains("lab E"));
    }

    #[test]
    fn objective_plot_scales() {
        let its: Vec<CalibrationIteration> = (0..6)
            .map(|i| CalibrationIteration {
                iteration: i,
                objective: 10f64.powi(-(i as i32)),
                coarse: false,
            })
            .collect();
        let svg = objective(&its).expect("draws").expect("non-empty");
        assert!(svg.contains("log scale"));
        // A coarse stage: its points hollow, its line apart from the full-size one.
        let staged: Vec<CalibrationIteration> = its
            .iter()
            .map(|i| CalibrationIteration {
                coarse: i.iteration < 3,
                ..i.clone()
            })
            .collect();
        let two = objective(&staged).expect("draws").expect("non-empty");
        let lines = |svg: &str| {
            svg.lines()
                .filter(|l| l.starts_with("<polyline") && l.contains("stroke-width=\"2\""))
                .count()
        };
        let hollow = |svg: &str| {
            svg.lines()
                .filter(|l| l.starts_with("<circle") && l.contains("fill=\"none\""))
                .count()
        };
        assert_eq!((lines(&svg), hollow(&svg)), (1, 0), "{svg}");
        assert_eq!((lines(&two), hollow(&two)), (2, 3), "{two}");
        assert!(objective(&[]).expect("nothing to draw").is_none());
    }

    #[test]
    fn inline_svg_cleans_and_checks() {
        let ok = "<?xml version=\"1.0\"?>\n<!DOCTYPE svg>\n<svg xmlns=\"http://www.w3.org/2000/svg\"><rect/></svg>\n";
        assert_eq!(
            inline_svg(ok, "p").expect("fine"),
            "<svg xmlns=\"http://www.w3.org/2000/svg\"><rect/></svg>"
        );
        assert!(inline_svg("<div>hi</div>", "p").is_err());
        assert!(inline_svg("<svg><script>alert(1)</script></svg>", "p").is_err());
        assert!(inline_svg("<svg><image href=\"https://x.org/a.png\"/></svg>", "p").is_err());
        assert!(inline_svg("<svg onload=\"x()\"></svg>", "p").is_err());
    }
}
