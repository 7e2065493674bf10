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

/// Writes the plots into `dir`; returns their paths.
pub fn write_plots(run: &Run, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let log = &run.log;
    let name = &run.summary.scenario;
    let x_max = log.last().map_or(1.0, |r| r.t).max(1.0);
    let col = |f: &dyn Fn(&crate::sim::LogRow) -> f64| -> Vec<(f64, f64)> {
        log.iter().map(|r| (r.t, f(r))).collect()
    };
    let mut out = vec![];

    let p = dir.join("relative_distance.png");
    let s = [
        Series {
            name: "δx (along the boat)",
            color: BLUE,
            dashed: false,
            points: col(&|r| r.rel_boat_frame[0]),
        },
        Series {
            name: "δy (across)",
            color: GREEN,
            dashed: false,
            points: col(&|r| r.rel_boat_frame[1]),
        },
        Series {
            name: "d (estimated)",
            color: GREY,
            dashed: true,
            points: col(&|r| r.est_distance),
        },
    ];
    chart(
        &p,
        &format!("{name}: relative position of the drone to the platform"),
        "m",
        x_max,
        range(&s, 0.05),
        &s,
    )?;
    out.push(p);

    let p = dir.join("height_over_deck.png");
    let s = [
        Series {
            name: "Δh (true)",
            color: BLUE,
            dashed: false,
            points: col(&|r| r.height_above_deck),
        },
        Series {
            name: "safety constraint at d",
            color: RED,
            dashed: true,
            points: col(&|r| r.safety_min_height),
        },
        Series {
            name: "d (true)",
            color: GREEN,
            dashed: false,
            points: col(&|r| r.distance),
        },
    ];
    let (lo, hi) = range(&s, 0.05);
    chart(
        &p,
        &format!("{name}: height over the deck and the safety constraint"),
        "m",
        x_max,
        (lo.min(-0.2), hi.min(15.0)),
        &s,
    )?;
    out.push(p);

    let p = dir.join("vertical_velocity.png");
    let s = [
        Series {
            name: "w − w_deck (true)",
            color: BLUE,
            dashed: false,
            points: col(&|r| r.relative_vertical_velocity),
        },
        Series {
            name: "touchdown constraint",
            color: RED,
            dashed: true,
            points: col(&|r| r.touchdown_min_velocity),
        },
        Series {
            name: "w_cmd",
            color: ORANGE,
            dashed: false,
            points: col(&|r| r.drone_cmd[3]),
        },
    ];
    let (lo, hi) = range(&s, 0.05);
    chart(
        &p,
        &format!("{name}: vertical velocity relative to the deck"),
        "m/s",
        x_max,
        (lo.max(-6.0), hi),
        &s,
    )?;
    out.push(p);

    let p = dir.join("altitude.png");
    let s = [
        Series {
            name: "drone z",
            color: BLUE,
            dashed: false,
            points: col(&|r| r.drone[2]),
        },
        Series {
            name: "deck height",
            color: GREEN,
            dashed: false,
            points: col(&|r| r.deck[0]),
        },
    ];
    chart(
        &p,
        &format!("{name}: altitudes of the drone and the deck"),
        "m",
        x_max,
        range(&s, 0.05),
        &s,
    )?;
    out.push(p);

    let p = dir.join("solve_times.png");
    let budget = run.summary.step_budget_us * 1e-3;
    let s = [
        Series {
            name: "horizontal NMPC (ms)",
            color: BLUE,
            dashed: false,
            points: col(&|r| r.h_us * 1e-3),
        },
        Series {
            name: "vertical MPC (ms)",
            color: GREEN,
            dashed: false,
            points: col(&|r| r.v_us * 1e-3),
        },
        Series {
            name: "step budget",
            color: RED,
            dashed: true,
            points: vec![(0.0, budget), (x_max, budget)],
        },
    ];
    let (_, hi) = range(&s, 0.05);
    chart(
        &p,
        &format!("{name}: solve times against the {budget:.0} ms step"),
        "ms",
        x_max,
        (0.0, hi),
        &s,
    )?;
    out.push(p);
    Ok(out)
}
