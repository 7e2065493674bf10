//! A campaign's PNG plots: histograms of the touchdown error and of the sink at the motor cut
//! against its limit, and the outcome of every run over wind speed × heave amplitude.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::stats::RunRecord;

const W: u32 = 900;
const H: u32 = 520;
const GREEN: RGBColor = RGBColor(44, 160, 44);
const RED: RGBColor = RGBColor(214, 39, 40);
const BLUE: RGBColor = RGBColor(31, 119, 180);

/// Writes the plots of `records` into `dir`; returns their paths.
pub fn write_plots(records: &[RunRecord], dir: &Path) -> Result<Vec<PathBuf>, String> {
    crate::plot::fonts();
    let mut files = Vec::new();
    let errors: Vec<f64> = records
        .iter()
        .filter(|r| r.landed)
        .filter_map(|r| r.touchdown_error_m.map(|e| 100.0 * e))
        .collect();
    let p = dir.join("touchdown_error.png");
    histogram(
        &p,
        "Touchdown error (landings on the platform)",
        "horizontal error (cm)",
        &errors,
        None,
    )?;
    files.push(p);
    let margins: Vec<f64> = records.iter().filter_map(|r| r.cut_margin_mps()).collect();
    let p = dir.join("cut_margin.png");
    histogram(
        &p,
        "Sink at the motor cut minus its limit (>= 0: within)",
        "margin (m/s)",
        &margins,
        Some(0.0),
    )?;
    files.push(p);
    let points: Vec<(f64, f64, bool)> = records
        .iter()
        .filter_map(|r| Some((r.touchdown_fwd_m?, r.touchdown_left_m?, r.success())))
        .collect();
    let p = dir.join("touchdown_points.png");
    deck(&p, &points)?;
    files.push(p);
    let value = |r: &RunRecord, key: &str| {
        r.sampled
            .iter()
            .find(|(k, _)| k == key)
            .and_then(|(_, v)| v.as_f64())
    };
    let points: Vec<(f64, f64, bool)> = records
        .iter()
        .filter_map(|r| {
            Some((
                value(r, "wind.speed")?,
                value(r, "waves.amplitude_m")?,
                r.success(),
            ))
        })
        .collect();
    if !points.is_empty() {
        let p = dir.join("wind_heave.png");
        scatter(&p, &points)?;
        files.push(p);
    }
    Ok(files)
}

fn histogram(
    path: &Path,
    title: &str,
    x_label: &str,
    values: &[f64],
    mark: Option<f64>,
) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| format!("{}: {x}", path.display());
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (mut lo, mut hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if let Some(m) = mark {
        lo = lo.min(m);
        hi = hi.max(m);
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        hi = lo + 1.0;
    }
    let bins = 30usize;
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u32; bins];
    for &v in values {
        counts[(((v - lo) / width) as usize).min(bins - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    let mut c = ChartBuilder::on(&root)
        .caption(format!("{title}, n = {}", values.len()), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(|x| e(&x))?;
    c.configure_mesh()
        .x_desc(x_label)
        .y_desc("runs")
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|x| e(&x))?;
    c.draw_series(counts.iter().enumerate().map(|(i, &n)| {
        let x0 = lo + i as f64 * width;
        Rectangle::new([(x0, 0.0), (x0 + width, n as f64)], BLUE.mix(0.7).filled())
    }))
    .map_err(|x| e(&x))?;
    if let Some(m) = mark {
        c.draw_series(std::iter::once(PathElement::new(
            vec![(m, 0.0), (m, top)],
            RED.stroke_width(2),
        )))
        .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))
}

/// The touchdown points on the deck, seen from above (forward up, left to the left), with the
/// 2 × 2 m platform and the 4 × 4 m stern deck.
fn deck(path: &Path, points: &[(f64, f64, bool)]) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| format!("{}: {x}", path.display());
    let root = BitMapBackend::new(path, (620, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let boat = mpcgen_runtime::sim::boat::BoatParams::default();
    let (p, d) = (boat.platform_half_size, boat.deck_half_size);
    let failed = points.iter().filter(|q| !q.2).count();
    let mut c = ChartBuilder::on(&root)
        .caption(
            format!(
                "Touchdown points: {} clean, {failed} failed",
                points.len() - failed
            ),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(-d..d, -d..d)
        .map_err(|x| e(&x))?;
    c.configure_mesh()
        .x_desc("right of the centre (m)")
        .y_desc("forward of the centre (m)")
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|x| e(&x))?;
    c.draw_series(std::iter::once(Rectangle::new(
        [(-p, -p), (p, p)],
        BLUE.stroke_width(2),
    )))
    .map_err(|x| e(&x))?;
    for want in [true, false] {
        c.draw_series(
            points
                .iter()
                .filter(|q| q.2 == want)
                .map(|&(fwd, left, ok)| {
                    let color = if ok { GREEN.mix(0.6) } else { RED.mix(1.0) };
                    let at = (-left.clamp(-d, d), fwd.clamp(-d, d));
                    Circle::new(at, if ok { 2 } else { 4 }, color.filled())
                }),
        )
        .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))
}

fn scatter(path: &Path, points: &[(f64, f64, bool)]) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| format!("{}: {x}", path.display());
    let root = BitMapBackend::new(path, (W, H)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let xmax = points.iter().map(|p| p.0).fold(1.0, f64::max) * 1.05;
    let ymax = points.iter().map(|p| p.1).fold(0.1, f64::max) * 1.05;
    let failed = points.iter().filter(|p| !p.2).count();
    let mut c = ChartBuilder::on(&root)
        .caption(
            format!(
                "Outcome over wind × heave: {} clean (green), {failed} failed (red)",
                points.len() - failed
            ),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..xmax, 0.0..ymax)
        .map_err(|x| e(&x))?;
    c.configure_mesh()
        .x_desc("wind speed (m/s)")
        .y_desc("heave amplitude (m)")
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|x| e(&x))?;
    // the failures on top
    for want in [true, false] {
        c.draw_series(points.iter().filter(|p| p.2 == want).map(|&(x, y, ok)| {
            let color = if ok { GREEN.mix(0.6) } else { RED.mix(1.0) };
            Circle::new((x, y), if ok { 3 } else { 5 }, color.filled())
        }))
        .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))
}
