//! S0's figures (science §3.9): Fig 4–6, frustration per trial of M3 against
//! M4 with the frustration limit F(n) as a line, and Fig 7, trials to a decision per object ×
//! method (median with the interquartile range over seeds).

use std::path::Path;

use plotters::prelude::*;
use temper_graspability::Method;
use temper_graspability::limit::frustration_limit;
use temper_plot::{colour, legend_line, register_font};
use temper_protocol::s0_world::ObjectKind;

use crate::experiment::graspability::method_label;
use crate::reports::graspability::summary::{Cell, S0RunResult};
use crate::reports::stats;

/// The paper's figure number of an object's frustration plot.
pub fn figure_number(object: ObjectKind) -> u32 {
    match object {
        ObjectKind::Cube => 4,
        ObjectKind::Pin => 5,
        ObjectKind::Ball => 6,
    }
}

/// Fig 4–6 for `object`: f after each trial of the M3 and M4 runs at seed index 0 (the rest
/// faint), and F(n) for the object's `pairs` (when known).
pub fn frustration_figure(
    path: &Path,
    object: ObjectKind,
    results: &[S0RunResult],
    pairs: Option<usize>,
) -> anyhow::Result<()> {
    register_font();
    let runs: Vec<&S0RunResult> = results
        .iter()
        .filter(|r| r.spec.object == object)
        .filter(|r| matches!(r.spec.method, Method::M3 | Method::M4 { .. }))
        .filter(|r| !r.records.is_empty())
        .collect();
    let limit = pairs.map(frustration_limit);
    let max_t = runs
        .iter()
        .map(|r| r.records.len())
        .max()
        .unwrap_or(1)
        .max(2);
    let max_f = runs
        .iter()
        .flat_map(|r| r.records.iter().map(|t| t.f))
        .chain(limit)
        .fold(1.0f64, f64::max);
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "S0 Fig {}: frustration per trial, {} (M3 and M4)",
                figure_number(object),
                object.name()
            ),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(0f64..max_t as f64 + 1.0, 0f64..max_f * 1.1)?;
    chart
        .configure_mesh()
        .x_desc("trial")
        .y_desc("frustration f")
        .draw()?;
    let mut labels: Vec<String> = Vec::new();
    for r in &runs {
        let label = method_label(&r.spec.method);
        let k = match labels.iter().position(|l| *l == label) {
            Some(k) => k,
            None => {
                labels.push(label.clone());
                labels.len() - 1
            }
        };
        let c = colour(k);
        let points = r.records.iter().map(|t| (f64::from(t.trial), t.f));
        if r.spec.seed_index == 0 {
            chart
                .draw_series(LineSeries::new(points, c.stroke_width(2)))?
                .label(format!("{label} (seed 0)"))
                .legend(legend_line(c));
        } else {
            chart.draw_series(LineSeries::new(points, c.mix(0.15).stroke_width(1)))?;
        }
    }
    if let (Some(f_n), Some(n)) = (limit, pairs) {
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, f_n), (max_t as f64 + 1.0, f_n)],
                6,
                4,
                BLACK.stroke_width(2),
            ))?
            .label(format!("F({n}) = {f_n:.6}"))
            .legend(legend_line(BLACK));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// Fig 7: per object, one bar per method at the median trials to a decision, with the
/// interquartile range as a whisker (log scale: the ball's M1/M2 take hundreds).
pub fn fig7_trials(path: &Path, cells: &[Cell]) -> anyhow::Result<()> {
    register_font();
    let mut objects: Vec<ObjectKind> = cells.iter().map(|c| c.object).collect();
    objects.dedup();
    let mut methods: Vec<String> = Vec::new();
    for c in cells {
        if !methods.contains(&c.method) {
            methods.push(c.method.clone());
        }
    }
    let top = cells
        .iter()
        .filter_map(|c| stats::quantile(&c.trials, 0.75))
        .fold(10.0f64, f64::max)
        * 1.5;
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let groups = objects.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "S0 Fig 7: trials to a decision (median, IQR over seeds)",
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(0f64..groups, (1f64..top).log_scale())?;
    let names: Vec<&str> = objects.iter().map(|o| o.name()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(objects.len().max(1) * 2 + 1)
        .x_label_formatter(&|x| {
            let i = x.floor() as usize;
            if (x - x.floor() - 0.5).abs() < 1e-6 {
                names.get(i).map_or(String::new(), |n| (*n).to_string())
            } else {
                String::new()
            }
        })
        .y_desc("trials to a decision")
        .draw()?;
    let width = 0.8 / methods.len().max(1) as f64;
    for (k, m) in methods.iter().enumerate() {
        let c = colour(k);
        let mut bars = Vec::new();
        let mut whiskers = Vec::new();
        for (g, o) in objects.iter().enumerate() {
            let Some(cell) = cells.iter().find(|c| c.object == *o && &c.method == m) else {
                continue;
            };
            let (Some(med), Some(q1), Some(q3)) = (
                stats::median(&cell.trials),
                stats::quantile(&cell.trials, 0.25),
                stats::quantile(&cell.trials, 0.75),
            ) else {
                continue;
            };
            let x0 = g as f64 + 0.1 + k as f64 * width;
            bars.push(Rectangle::new(
                [(x0, 1.0), (x0 + width * 0.9, med)],
                c.filled(),
            ));
            let xm = x0 + width * 0.45;
            whiskers.push(PathElement::new(
                vec![(xm, q1.max(1.0)), (xm, q3.max(1.0))],
                BLACK.stroke_width(2),
            ));
        }
        chart
            .draw_series(bars)?
            .label(m.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled()));
        chart.draw_series(whiskers)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// The impulsiveness sweep: per object, trials to a decision (median, IQR whiskers) and the
/// wrong-decision rate against Γ (log scale), from the M4 cells. Drawn when an object has M4
/// at three or more values of Γ.
pub fn gamma_sweep(path: &Path, cells: &[Cell]) -> anyhow::Result<bool> {
    let mut objects: Vec<ObjectKind> = Vec::new();
    for c in cells.iter().filter(|c| c.gamma.is_some()) {
        if !objects.contains(&c.object) {
            objects.push(c.object);
        }
    }
    let series: Vec<(ObjectKind, Vec<&Cell>)> = objects
        .iter()
        .map(|&o| {
            let mut v: Vec<&Cell> = cells
                .iter()
                .filter(|c| c.object == o && c.gamma.is_some_and(|g| g > 0.0))
                .collect();
            v.sort_by(|a, b| {
                a.gamma
                    .partial_cmp(&b.gamma)
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
            (o, v)
        })
        .filter(|(_, v)| v.len() >= 3)
        .collect();
    if series.is_empty() {
        return Ok(false);
    }
    register_font();
    let gammas = || {
        series
            .iter()
            .flat_map(|(_, v)| v.iter().filter_map(|c| c.gamma))
    };
    let g_lo = gammas().fold(f64::INFINITY, f64::min);
    let g_hi = gammas().fold(0.0f64, f64::max);
    let t_hi = series
        .iter()
        .flat_map(|(_, v)| v.iter().filter_map(|c| stats::quantile(&c.trials, 0.75)))
        .fold(10.0f64, f64::max)
        * 1.5;
    let root = SVGBackend::new(path, (1000, 460)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(500);
    let mut trials = ChartBuilder::on(&left)
        .caption("Trials to a decision against Γ (M4)", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(
            (g_lo / 1.5..g_hi * 1.5).log_scale(),
            (1f64..t_hi).log_scale(),
        )?;
    trials
        .configure_mesh()
        .x_desc("impulsiveness Γ")
        .y_desc("trials (median, IQR)")
        .draw()?;
    let mut wrong = ChartBuilder::on(&right)
        .caption("Wrong decisions against Γ (M4)", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d((g_lo / 1.5..g_hi * 1.5).log_scale(), 0f64..1.05)?;
    wrong
        .configure_mesh()
        .x_desc("impulsiveness Γ")
        .y_desc("wrong-decision rate")
        .draw()?;
    for (k, (object, v)) in series.iter().enumerate() {
        let c = colour(k);
        let pts: Vec<(f64, f64)> = v
            .iter()
            .filter_map(|cell| Some((cell.gamma?, stats::median(&cell.trials)?)))
            .collect();
        trials
            .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?
            .label(object.name())
            .legend(legend_line(c));
        trials.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
        trials.draw_series(v.iter().filter_map(|cell| {
            let g = cell.gamma?;
            let q1 = stats::quantile(&cell.trials, 0.25)?.max(1.0);
            let q3 = stats::quantile(&cell.trials, 0.75)?.max(1.0);
            Some(PathElement::new(vec![(g, q1), (g, q3)], c.stroke_width(1)))
        }))?;
        let rates: Vec<(f64, f64)> = v
            .iter()
            .filter_map(|cell| Some((cell.gamma?, cell.wrong_rate()?)))
            .collect();
        wrong
            .draw_series(LineSeries::new(rates.clone(), c.stroke_width(2)))?
            .label(object.name())
            .legend(legend_line(c));
        wrong.draw_series(rates.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
    }
    trials
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    wrong
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(true)
}
