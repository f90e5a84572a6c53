//! SVG plots of sweep results (plotters' SVG backend, no font files needed).

use std::path::Path;

use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;
use tether_sim::RminPoint;

/// One line of a plot: a label and its (x, y) points.
pub struct Line {
    /// Legend text.
    pub label: String,
    /// Points, in x order.
    pub points: Vec<(f64, f64)>,
    /// Dashed (the Prop. 3 line) or solid.
    pub dashed: bool,
}

/// The lines of Fig. 5 from R_min points: one per controller, plus the Prop. 3 line.
pub fn rmin_lines(points: &[RminPoint]) -> Vec<Line> {
    let mut controllers: Vec<String> = Vec::new();
    for p in points {
        if !controllers.contains(&p.controller) {
            controllers.push(p.controller.clone());
        }
    }
    let mut lines: Vec<Line> = controllers
        .iter()
        .map(|c| Line {
            label: format!("{c}: simulated R_min"),
            points: points
                .iter()
                .filter(|p| &p.controller == c)
                .filter_map(|p| p.r_min.map(|r| (p.accel_bound, r)))
                .collect(),
            dashed: false,
        })
        .collect();
    let mut prop3: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.controller == controllers[0])
        .filter_map(|p| p.prop3_line.map(|r| (p.accel_bound, r)))
        .collect();
    prop3.sort_by(|a, b| a.0.total_cmp(&b.0));
    lines.push(Line {
        label: "Prop. 3: r + 4ε*(μ)".to_owned(),
        points: prop3,
        dashed: true,
    });
    for l in &mut lines {
        l.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    lines
}

/// The scale of a chart's vertical axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum YScale {
    /// From 0.
    Linear,
    /// Logarithmic (the paper's Fig. 4), over the positive values.
    Log,
}

/// Writes a line chart to `path` as SVG.
pub fn write_svg(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[Line],
    scale: YScale,
) -> Result<()> {
    let all = lines.iter().flat_map(|l| l.points.iter());
    let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut y0, mut y1) = (f64::INFINITY, 0.0f64);
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y1 = y1.max(y);
        if y > 0.0 {
            y0 = y0.min(y);
        }
    }
    if x0 > x1 || y1 <= 0.0 {
        return Err(anyhow!(
            "nothing to plot in `{}`: no point has a value",
            path.display()
        ));
    }
    if x0 == x1 {
        // A single abscissa: give the axis some width.
        (x0, x1) = (x0 - 0.5, x1 + 0.5);
    }
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    let draw = || -> Result<(), Box<dyn std::error::Error + '_>> {
        root.fill(&WHITE)?;
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(title, ("sans-serif", 20))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(60);
        match scale {
            YScale::Linear => {
                let mut chart = builder.build_cartesian_2d(x0..x1, 0.0..y1 * 1.08)?;
                chart
                    .configure_mesh()
                    .x_desc(x_label)
                    .y_desc(y_label)
                    .draw()?;
                draw_lines(&mut chart, lines)?;
            }
            YScale::Log => {
                let mut chart =
                    builder.build_cartesian_2d(x0..x1, (y0 * 0.8..y1 * 1.25).log_scale())?;
                chart
                    .configure_mesh()
                    .x_desc(x_label)
                    .y_desc(y_label)
                    .draw()?;
                let positive: Vec<Line> = lines
                    .iter()
                    .map(|l| Line {
                        label: l.label.clone(),
                        points: l.points.iter().copied().filter(|p| p.1 > 0.0).collect(),
                        dashed: l.dashed,
                    })
                    .collect();
                draw_lines(&mut chart, &positive)?;
            }
        }
        root.present()?;
        Ok(())
    };
    draw()
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("writing `{}`", path.display()))
}

/// Draws the lines and their legend on a chart of either scale.
fn draw_lines<'a, X, Y>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, Cartesian2d<X, Y>>,
    lines: &[Line],
) -> Result<(), Box<dyn std::error::Error + 'a>>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let colours = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    for (k, line) in lines.iter().enumerate() {
        let colour = colours[k % colours.len()];
        let style = colour.stroke_width(2);
        let series = if line.dashed {
            chart.draw_series(DashedLineSeries::new(
                line.points.iter().copied(),
                8,
                6,
                style,
            ))?
        } else {
            chart.draw_series(LineSeries::new(line.points.iter().copied(), style))?
        };
        series.label(line.label.as_str()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
        });
        if !line.dashed && line.points.len() <= 64 {
            chart.draw_series(
                line.points
                    .iter()
                    .map(|&p| Circle::new(p, 3, colour.filled())),
            )?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}
