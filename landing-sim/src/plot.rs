//! PNG plots in the manner of the paper's Figs. 8–10: the relative distance, the height over
//! the deck against the safety constraint, the vertical velocity against the touchdown
//! constraint, the altitudes of the drone and the deck, and the solve times against the step
//! budget.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::sim::Run;

const W: u32 = 1000;
const H: u32 = 560;

pub(crate) fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let font = epaint_default_fonts::UBUNTU_LIGHT;
        let _ = register_font("sans-serif", FontStyle::Normal, font);
    });
}

/// A series: its name, colour, dashed or not, and points.
struct Series {
    name: &'static str,
    color: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

fn range(series: &[Series], pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(_, y) in &s.points {
            if y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = (hi - lo).max(1e-3);
    (lo - pad * span, hi + pad * span)
}

fn chart(
    path: &Path,
    title: &str,
    y_label: &str,
    x_max: f64,
    y_range: (f64, f64),
    series: &[Series],
) -> Result<(), String> {
    fonts();
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    let e = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut c = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..x_max, y_range.0..y_range.1)
        .map_err(|x| e(&x))?;
    c.configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_label)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|x| e(&x))?;
    for s in series {
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(_, y)| y.is_finite())
            .map(|(x, y)| (x, y.clamp(y_range.0, y_range.1)))
            .collect();
        let color = s.color;
        let style = ShapeStyle::from(&color).stroke_width(2);
        let anno = if s.dashed {
            c.draw_series(DashedLineSeries::new(pts, 8, 6, style))
                .map_err(|x| e(&x))?
        } else {
            c.draw_series(LineSeries::new(pts, style))
                .map_err(|x| e(&x))?
        };
        anno.label(s.name).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
        });
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

const RED: RGBColor = RGBColor(214, 39, 40);
const BLUE: RGBColor = RGBColor(31, 119, 180);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREY: RGBColor = RGBColor(100, 100, 100);

/// One chart of a run: its file, title, unit, y range and series.
struct Plot {
    file: &'static str,
    title: String,
    unit: &'static str,
    y_range: (f64, f64),
    series: Vec<Series>,
}

/// The run's log as the charts read it: time series of one quantity each.
struct Columns<'a> {
    run: &'a Run,
}

impl Columns<'_> {
    /// `f` of every logged row, against time.
    fn of(&self, f: impl Fn(&crate::sim::LogRow) -> f64) -> Vec<(f64, f64)> {
        self.run.log.iter().map(|r| (r.t, f(r))).collect()
    }

    /// A solid line of `f`.
    fn line(
        &self,
        name: &'static str,
        color: RGBColor,
        f: impl Fn(&crate::sim::LogRow) -> f64,
    ) -> Series {
        Series {
            name,
            color,
            dashed: false,
            points: self.of(f),
        }
    }

    /// A dashed line of `f` (estimates and constraints).
    fn dashed(
        &self,
        name: &'static str,
        color: RGBColor,
        f: impl Fn(&crate::sim::LogRow) -> f64,
    ) -> Series {
        Series {
            dashed: true,
            ..self.line(name, color, f)
        }
    }

    /// The end of the run (s), at least 1.
    fn t_max(&self) -> f64 {
        self.run.log.last().map_or(1.0, |r| r.t).max(1.0)
    }

    fn scenario(&self) -> &str {
        &self.run.summary.scenario
    }
}

/// The drone's position relative to the platform, in the boat's frame, and the estimated d.
fn relative_distance(c: &Columns) -> Plot {
    let series = vec![
        c.line("δx (along the boat)", BLUE, |r| r.rel_boat_frame[0]),
        c.line("δy (across)", GREEN, |r| r.rel_boat_frame[1]),
        c.dashed("d (estimated)", GREY, |r| r.est_distance),
    ];
    Plot {
        file: "relative_distance.png",
        title: format!(
            "{}: relative position of the drone to the platform",
            c.scenario()
        ),
        unit: "m",
        y_range: range(&series, 0.05),
        series,
    }
}

/// The height over the deck against the safety constraint at the true distance d.
fn height_over_deck(c: &Columns) -> Plot {
    let series = vec![
        c.line("Δh (true)", BLUE, |r| r.height_above_deck),
        c.dashed("safety constraint at d", RED, |r| r.safety_min_height),
        c.line("d (true)", GREEN, |r| r.distance),
    ];
    let (lo, hi) = range(&series, 0.05);
    Plot {
        file: "height_over_deck.png",
        title: format!(
            "{}: height over the deck and the safety constraint",
            c.scenario()
        ),
        unit: "m",
        y_range: (lo.min(-0.2), hi.min(15.0)),
        series,
    }
}

/// The vertical velocity relative to the deck against the touchdown constraint, and w_cmd.
fn vertical_velocity(c: &Columns) -> Plot {
    let series = vec![
        c.line("w − w_deck (true)", BLUE, |r| {
            r.relative_vertical_velocity
        }),
        c.dashed("touchdown constraint", RED, |r| r.touchdown_min_velocity),
        c.line("w_cmd", ORANGE, |r| r.drone_cmd[3]),
    ];
    let (lo, hi) = range(&series, 0.05);
    Plot {
        file: "vertical_velocity.png",
        title: format!("{}: vertical velocity relative to the deck", c.scenario()),
        unit: "m/s",
        y_range: (lo.max(-6.0), hi),
        series,
    }
}

/// The altitudes of the drone and of the deck.
fn altitude(c: &Columns) -> Plot {
    let series = vec![
        c.line("drone z", BLUE, |r| r.drone[2]),
        c.line("deck height", GREEN, |r| r.deck[0]),
    ];
    Plot {
        file: "altitude.png",
        title: format!("{}: altitudes of the drone and the deck", c.scenario()),
        unit: "m",
        y_range: range(&series, 0.05),
        series,
    }
}

/// Both solvers' times per step against the step budget.
fn solve_times(c: &Columns) -> Plot {
    let budget = c.run.summary.step_budget_us * 1e-3;
    let series = vec![
        c.line("horizontal NMPC (ms)", BLUE, |r| r.h_us * 1e-3),
        c.line("vertical MPC (ms)", GREEN, |r| r.v_us * 1e-3),
        Series {
            name: "step budget",
            color: RED,
            dashed: true,
            points: vec![(0.0, budget), (c.t_max(), budget)],
        },
    ];
    let (_, hi) = range(&series, 0.05);
    Plot {
        file: "solve_times.png",
        title: format!(
            "{}: solve times against the {budget:.0} ms step",
            c.scenario()
        ),
        unit: "ms",
        y_range: (0.0, hi),
        series,
    }
}

/// Writes the plots into `dir`; returns their paths.
pub fn write_plots(run: &Run, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let c = Columns { run };
    let mut out = vec![];
    for plot in [
        relative_distance,
        height_over_deck,
        vertical_velocity,
        altitude,
        solve_times,
    ] {
        let p = plot(&c);
        let path = dir.join(p.file);
        chart(&path, &p.title, p.unit, c.t_max(), p.y_range, &p.series)?;
        out.push(path);
    }
    Ok(out)
}
