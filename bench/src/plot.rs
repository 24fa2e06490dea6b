//! The SVG plot of a run (plotters, SVG backend): latency percentiles per path.
//!
//! Left: every small-message path's (64 B; the S1 step's 32 B command) p50 … max, log scale
//! (the S0 trial's milliseconds are left to the table). Right: the large payloads' p50 (solid)
//! and p99 (dashed) against payload size, one colour per transport and wait mode.

use std::path::Path;

use plotters::prelude::*;
use temper_plot::{colour, legend_line, register_font};

use crate::BenchError;
use crate::measure::STAT_NAMES;
use crate::path::{Group, Transport, WaitMode};
use crate::report::{Report, Row};

fn plot_err(e: impl std::fmt::Display) -> BenchError {
    BenchError::Plot(e.to_string())
}

/// The y range (µs, log) that holds every value of `rows`, in whole decades.
fn decades(rows: &[&Row]) -> (f64, f64) {
    let (lo, hi) = rows
        .iter()
        .flat_map(|r| r.summary.values())
        .fold((u64::MAX, 0), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (0.1, 1000.0);
    }
    let lo = 10f64.powf((lo.max(1) as f64 / 1000.0).log10().floor());
    let hi = 10f64.powf((hi.max(1) as f64 / 1000.0).log10().ceil());
    (lo, if hi > lo { hi } else { lo * 10.0 })
}

fn us(ns: u64) -> f64 {
    (ns.max(1)) as f64 / 1000.0
}

/// Draws the report's plot into `path` (SVG).
pub fn draw(report: &Report, path: &Path) -> Result<(), BenchError> {
    register_font();
    let root = SVGBackend::new(path, (1300, 620)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let (left, right) = root.split_horizontally(700);
    let small: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| {
            matches!(
                r.spec.group,
                Group::Floor | Group::TemperHop | Group::Baseline
            )
        })
        .collect();
    small_paths(&left, &small)?;
    let large: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| r.spec.group == Group::LargePayload)
        .collect();
    large_payloads(&right, &large)?;
    root.present().map_err(plot_err)
}

fn small_paths(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    rows: &[&Row],
) -> Result<(), BenchError> {
    let (lo, hi) = decades(rows);
    let mut chart = ChartBuilder::on(area)
        .caption(
            "Small messages: round-trip percentiles per path",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.2f64..4.2, (lo..hi).log_scale())
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_labels(5)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && (0.0..5.0).contains(&i) {
                STAT_NAMES[i as usize].to_string()
            } else {
                String::new()
            }
        })
        .y_desc("round trip, µs (log)")
        .draw()
        .map_err(plot_err)?;
    for (i, r) in rows.iter().enumerate() {
        let c = colour(i);
        let points: Vec<(f64, f64)> = r
            .summary
            .values()
            .iter()
            .enumerate()
            .map(|(k, &v)| (k as f64, us(v)))
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), c.stroke_width(2)))
            .map_err(plot_err)?
            .label(format!(
                "{}, {}",
                r.spec.transport.name(),
                r.spec.mode_label()
            ))
            .legend(legend_line(c));
        chart
            .draw_series(points.into_iter().map(|p| Circle::new(p, 3, c.filled())))
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)
}

fn large_payloads(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    rows: &[&Row],
) -> Result<(), BenchError> {
    let (lo, hi) = decades(rows);
    // x is log2 of the size, so the ticks fall on the sizes measured (64 B, 1 KiB, … 4 MiB).
    let log2 = |size: usize| (size.max(1) as f64).log2();
    let (xmin, xmax) = rows
        .iter()
        .map(|r| log2(r.spec.size))
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let (xmin, xmax) = if xmin <= xmax {
        (xmin.floor() - 0.5, xmax.ceil() + 0.5)
    } else {
        (5.5, 22.5)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(
            "Large payloads: p50 (solid), p99 (dashed)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(xmin..xmax, (lo..hi).log_scale())
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("request payload (log)")
        .y_desc("round trip, µs (log)")
        .x_labels(((xmax - xmin) as usize).max(1) + 1)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as u32).is_multiple_of(2) {
                bytes_label(2f64.powf(i))
            } else {
                String::new()
            }
        })
        .draw()
        .map_err(plot_err)?;
    // One line per transport and wait mode (the hand-off is drawn blocking and polled).
    let mut lines: Vec<(Transport, WaitMode)> = Vec::new();
    for r in rows {
        if !lines.contains(&(r.spec.transport, r.spec.mode)) {
            lines.push((r.spec.transport, r.spec.mode));
        }
    }
    for (i, (t, m)) in lines.iter().enumerate() {
        let c = colour(i);
        let mut mine: Vec<&&Row> = rows
            .iter()
            .filter(|r| r.spec.transport == *t && r.spec.mode == *m)
            .collect();
        mine.sort_by_key(|r| r.spec.size);
        let at = |f: fn(&Row) -> u64| -> Vec<(f64, f64)> {
            mine.iter().map(|r| (log2(r.spec.size), us(f(r)))).collect()
        };
        let label = match mine.first() {
            Some(r) => format!("{}, {}", t.name(), r.spec.mode_label()),
            None => t.name().to_string(),
        };
        chart
            .draw_series(LineSeries::new(at(|r| r.summary.p50), c.stroke_width(2)))
            .map_err(plot_err)?
            .label(label)
            .legend(legend_line(c));
        chart
            .draw_series(DashedLineSeries::new(
                at(|r| r.summary.p99),
                6,
                4,
                c.stroke_width(1),
            ))
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)
}

/// `64 B`, `16 KiB`, `4 MiB` for an axis tick.
fn bytes_label(x: f64) -> String {
    if x >= 1048576.0 {
        format!("{:.0} MiB", x / 1048576.0)
    } else if x >= 1024.0 {
        format!("{:.0} KiB", x / 1024.0)
    } else {
        format!("{x:.0} B")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_labels_use_binary_units() {
        assert_eq!(bytes_label(64.0), "64 B");
        assert_eq!(bytes_label(16384.0), "16 KiB");
        assert_eq!(bytes_label(4194304.0), "4 MiB");
    }
}
