//! The virtual laboratory: UCS and point-load tests on bonded specimens, with the
//! measurements a rock-mechanics lab reports.

pub mod cracks;
pub mod point_load;
pub mod ucs;

pub use cracks::CrackCounts;
pub use point_load::{run_point_load, PointLoadParams, PointLoadResult};
pub use ucs::{run_ucs, UcsParams, UcsResult};

/// The default cap on a test's paused steps ([`Pause::max_steps`]).
pub const MAX_PAUSED_STEPS: u64 = 2_000_000;

/// How two opposed walls are driven together: after a linear ramp they close at `speed`
/// (each moves at half of it); every `record_every` steps a point is recorded, after an
/// optional relaxation to `equilibrium_ratio`.
pub(crate) struct Drive {
    pub speed: f64,
    pub ramp_steps: u64,
    pub record_every: u64,
    pub equilibrium_ratio: Option<f64>,
    pub max_relax_steps: u64,
    /// Stop once past the peak and below this fraction of it...
    pub stop_drop: f64,
    /// ...at a strain (closure) at least `1 + post_peak_margin` times that at the peak...
    pub post_peak_margin: f64,
    /// ...and at least this much past it.
    pub post_peak_min: f64,
    /// Stop when the recorded abscissa reaches this.
    pub max_x: f64,
    /// The names of the two ways to stop, for the result.
    pub max_reason: &'static str,
    /// Crack-paced loading: after a bond breaks, the walls stop until none has broken for
    /// this long (s), then close again (`None`: they never stop). See [`Pause`].
    pub pause: Option<Pause>,
}

/// Crack-paced loading. Continuous loading is not quasi-static once bonds break: the walls
/// keep closing while the load a broken bond shed finds its new path through the damped
/// packing, so a crack runs at a higher load the faster the walls move (docs/NOTEBOOK.md, rate
/// studies). A paused test lets every burst of breaks run to its end at a fixed closure, the
/// limit of loading infinitely slowly through the cracking, while it loads at full speed
/// where nothing breaks (the elastic response, which is rate-independent at the shipped
/// speeds). Once the specimen has failed through, nothing pauses.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pause {
    /// The walls resume once no bond has broken for this long (s).
    pub quiet: f64,
    /// At most this many paused steps in one test; after them the test loads continuously
    /// (a safeguard against a specimen that never stops breaking; recorded in the result).
    pub max_steps: u64,
}

/// What driving recorded: (x, y) points starting at the origin, with x = `x_of(closure)` and
/// y = `y_of(mean wall force)`, and a gauge reading `gauge(world)` at every point.
pub(crate) struct Driven {
    pub curve: Vec<[f64; 2]>,
    pub gauge: Vec<f64>,
    pub peak: f64,
    pub peak_x: f64,
    pub peak_idx: usize,
    pub cracks_at_peak: CrackCounts,
    pub steps: u64,
    pub stopped_by: &'static str,
    /// The abscissa at which `split` first held (the specimen failed through), if it did.
    pub split_x: Option<f64>,
    /// Steps (of `steps`) with the walls paused after breaks ([`Pause`]).
    pub paused_steps: u64,
}

/// Drives wall `bottom` up and wall `top` down until the response has dropped past its peak
/// (only a damaged specimen counts as past its peak: early contact noise is not a peak) or
/// `max_x` is reached.
///
/// `split(world)` says whether the specimen has failed through (checked at recorded points
/// with new breaks). From the first point where it holds, the peak is frozen (the failure
/// load is the highest load up to the failure: what the specimen carries after it is held
/// by the fragments' inertia, not by their strength) and the test stops once the abscissa is
/// `1 + post_peak_margin` times that of the failure.
#[allow(clippy::too_many_arguments)]
pub(crate) fn drive(
    w: &mut crate::dem::World,
    bottom: usize,
    top: usize,
    d: &Drive,
    x_of: impl Fn(f64) -> f64,
    y_of: impl Fn(f64) -> f64,
    gauge: impl Fn(&crate::dem::World) -> f64,
    mut split: impl FnMut(&crate::dem::World) -> bool,
    mut progress: impl FnMut(f64),
) -> Result<Driven, crate::dem::SimError> {
    let breaks0 = w.breaks.len();
    let mut out = Driven {
        gauge: vec![gauge(w)],
        curve: vec![[0.0, 0.0]],
        peak: 0.0,
        peak_x: 0.0,
        peak_idx: 0,
        cracks_at_peak: CrackCounts::default(),
        steps: 0,
        stopped_by: "",
        split_x: None,
        paused_steps: 0,
    };
    let mut moving = 0u64;
    let mut checked_breaks = breaks0;
    // Crack pacing: the time of the last break seen (none yet).
    let mut seen_breaks = breaks0;
    let mut last_break: Option<f64> = None;
    loop {
        if w.breaks.len() > seen_breaks {
            seen_breaks = w.breaks.len();
            last_break = Some(w.time);
        }
        if let (Some(p), Some(at), None) = (d.pause, last_break, out.split_x) {
            if w.time - at < p.quiet && out.paused_steps < p.max_steps {
                w.walls[bottom].velocity = [0.0; 2];
                w.walls[top].velocity = [0.0; 2];
                w.step()?;
                out.steps += 1;
                out.paused_steps += 1;
                continue;
            }
        }
        let ramp = ((moving + 1) as f64 / d.ramp_steps.max(1) as f64).min(1.0);
        let v = 0.5 * d.speed * ramp;
        w.walls[bottom].velocity = [0.0, v];
        w.walls[top].velocity = [0.0, -v];
        w.step()?;
        moving += 1;
        out.steps += 1;
        if !moving.is_multiple_of(d.record_every) {
            continue;
        }
        if let Some(tol) = d.equilibrium_ratio {
            w.walls[bottom].velocity = [0.0; 2];
            w.walls[top].velocity = [0.0; 2];
            out.steps += relax(w, tol, d.max_relax_steps)?;
        }
        let closure = w.walls[bottom].displacement[1] - w.walls[top].displacement[1];
        let x = x_of(closure);
        let y = y_of(0.5 * (w.walls[bottom].force[1].abs() + w.walls[top].force[1].abs()));
        out.curve.push([x, y]);
        out.gauge.push(gauge(w));
        if out.split_x.is_none() && y > out.peak {
            out.peak = y;
            out.peak_x = x;
            out.peak_idx = out.curve.len() - 1;
            out.cracks_at_peak = CrackCounts::from_breaks(&w.breaks[breaks0..]);
        }
        if out.split_x.is_none() && w.breaks.len() > checked_breaks {
            checked_breaks = w.breaks.len();
            if split(w) {
                out.split_x = Some(x);
            }
        }
        if let Some(xs) = out.split_x {
            if x > xs * (1.0 + d.post_peak_margin) {
                out.stopped_by = "failed through";
                return Ok(out);
            }
        }
        progress((x / d.max_x).min(1.0));
        // A local failure (an end zone crushing, one lamina splitting) can drop the load below
        // `stop_drop` for a moment before the specimen as a whole carries more: the drop must
        // last until the strain is `1 + post_peak_margin` times the strain at the peak.
        let damaged = w.breaks.len() > breaks0;
        let dropped = y < d.stop_drop * out.peak;
        let past = x > out.peak_x * (1.0 + d.post_peak_margin) && x > out.peak_x + d.post_peak_min;
        if damaged && past && dropped {
            out.stopped_by = "post-peak drop";
            return Ok(out);
        }
        if x >= d.max_x {
            out.stopped_by = d.max_reason;
            return Ok(out);
        }
    }
}

/// Cycles with the walls held until the mean unbalanced force ratio is below `tol` (checked
/// every 50 steps), at most `max_steps`. Returns the steps taken.
pub fn relax(
    w: &mut crate::dem::World,
    tol: f64,
    max_steps: u64,
) -> Result<u64, crate::dem::SimError> {
    let mut n = 0;
    while n < max_steps {
        w.run(50)?;
        n += 50;
        if w.unbalanced_force_ratio() < tol {
            break;
        }
    }
    Ok(n)
}

/// Vertical extent of the discs: (lowest disc bottom, highest disc top) in m.
pub fn vertical_extent(w: &crate::dem::World) -> (f64, f64) {
    let p = &w.particles;
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for q in 0..p.len() {
        lo = lo.min(p.y[q] - p.radius[q]);
        hi = hi.max(p.y[q] + p.radius[q]);
    }
    (lo, hi)
}

/// Horizontal extent of the discs: (leftmost, rightmost) in m.
pub fn horizontal_extent(w: &crate::dem::World) -> (f64, f64) {
    let p = &w.particles;
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for q in 0..p.len() {
        lo = lo.min(p.x[q] - p.radius[q]);
        hi = hi.max(p.x[q] + p.radius[q]);
    }
    (lo, hi)
}
