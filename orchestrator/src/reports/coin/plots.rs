//! S1's SVG figures, Fig 9 and Fig 10 (plotters, SVG backend, temper-plot's font and palette).

use std::path::Path;

use plotters::prelude::*;
use temper_plot::{colour, legend_line, register_font};

use crate::reports::coin::summary::{BASELINE_GRASP_TIME_S, BASELINE_MOVEMENTS, RunSummary};

fn label(s: &RunSummary) -> String {
    format!("ε = {} seed {}", s.spec.epsilon, s.spec.seed_index)
}

fn moving_average(y: &[f64], w: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(y.len());
    let mut sum = 0.0;
    for i in 0..y.len() {
        sum += y[i];
        if i >= w {
            sum -= y[i - w];
        }
        let n = (i + 1).min(w) as f64;
        out.push((i as f64, sum / n));
    }
    out
}

/// S1 Fig 10: the return per training episode of every run (thin) and its 25-episode moving
/// average (bold).
pub fn fig10_returns(path: &Path, runs: &[RunSummary]) -> anyhow::Result<()> {
    register_font();
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let n = runs
        .iter()
        .map(|r| r.returns.len())
        .max()
        .unwrap_or(1)
        .max(1);
    let (lo, hi) = runs
        .iter()
        .flat_map(|r| r.returns.iter())
        .fold((f64::MAX, f64::MIN), |(a, b), &y| (a.min(y), b.max(y)));
    let (lo, hi) = if lo <= hi {
        (lo - 5.0, hi + 5.0)
    } else {
        (-100.0, 30.0)
    };
    let mut chart = ChartBuilder::on(&root)
        .caption("S1 Fig 10: return per episode", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(0f64..n as f64, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc("return")
        .draw()?;
    for (i, r) in runs.iter().enumerate() {
        let c = colour(i);
        chart.draw_series(LineSeries::new(
            r.returns.iter().enumerate().map(|(k, &y)| (k as f64, y)),
            c.mix(0.25).stroke_width(1),
        ))?;
        chart
            .draw_series(LineSeries::new(
                moving_average(&r.returns, 25),
                c.stroke_width(2),
            ))?
            .label(label(r))
            .legend(legend_line(c));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// S1 Fig 9: actions and simulated grasp time of each run's greedy policy against the
/// 2400-movement force-monitoring baseline (log scale for actions).
pub fn fig9_greedy(path: &Path, runs: &[RunSummary]) -> anyhow::Result<()> {
    register_font();
    let root = SVGBackend::new(path, (900, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(450);
    let mut names: Vec<String> = runs.iter().map(label).collect();
    names.push("baseline".into());
    let actions: Vec<f64> = runs
        .iter()
        .map(|r| r.greedy_mean_actions())
        .chain([f64::from(BASELINE_MOVEMENTS)])
        .collect();
    let times: Vec<f64> = runs
        .iter()
        .map(|r| r.greedy_mean_time_s())
        .chain([BASELINE_GRASP_TIME_S])
        .collect();
    bars(&left, "greedy actions (log)", &names, &actions, true)?;
    bars(&right, "grasp time, simulated s", &names, &times, false)?;
    root.present()?;
    Ok(())
}

fn bars(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    names: &[String],
    values: &[f64],
    log: bool,
) -> anyhow::Result<()> {
    let finite = |v: f64| if v.is_finite() && v > 0.0 { v } else { 1.0 };
    let max = values.iter().copied().map(finite).fold(1.0, f64::max) * 1.3;
    let n = names.len();
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(70)
        .y_label_area_size(55);
    let draw_bar = |i: usize, v: f64| {
        let c = if i + 1 == n {
            temper_plot::REFERENCE
        } else {
            colour(i)
        };
        Rectangle::new(
            [
                (i as f64 + 0.15, if log { 1.0 } else { 0.0 }),
                (i as f64 + 0.85, finite(v)),
            ],
            c.filled(),
        )
    };
    let fmt_x = |x: &f64| {
        names
            .get(x.floor() as usize)
            .filter(|_| x.fract() > 0.4)
            .cloned()
            .unwrap_or_default()
    };
    if log {
        let mut chart = builder.build_cartesian_2d(0f64..n as f64, (1f64..max).log_scale())?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(2 * n + 1)
            .x_label_formatter(&fmt_x)
            .draw()?;
        chart.draw_series(values.iter().enumerate().map(|(i, &v)| draw_bar(i, v)))?;
    } else {
        let mut chart = builder.build_cartesian_2d(0f64..n as f64, 0f64..max)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(2 * n + 1)
            .x_label_formatter(&fmt_x)
            .draw()?;
        chart.draw_series(values.iter().enumerate().map(|(i, &v)| draw_bar(i, v)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_of_a_ramp() {
        let ma = moving_average(&[0.0, 2.0, 4.0, 6.0], 2);
        assert_eq!(ma, vec![(0.0, 0.0), (1.0, 1.0), (2.0, 3.0), (3.0, 5.0)]);
    }
}
