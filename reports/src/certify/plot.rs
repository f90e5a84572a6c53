//! Line charts as SVG text (plotters' SVG backend), for the HTML report: labelled
//! axes with units, a legend, bounds dashed, in the Okabe–Ito palette (safe for
//! every common colour-vision deficiency).

use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;

use crate::Real;

/// Okabe and Ito's eight colours, less yellow (too light on white).
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(230, 159, 0),   // orange
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
];

/// One line of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points, in drawing order.
    pub points: Vec<(Real, Real)>,
    /// Dashed (a bound) or solid (a measurement).
    pub dashed: bool,
    /// Marked points as well as the line.
    pub markers: bool,
}

impl Series {
    /// A solid line.
    pub fn line(label: impl Into<String>, points: Vec<(Real, Real)>) -> Self {
        Self {
            label: label.into(),
            points,
            dashed: false,
            markers: false,
        }
    }

    /// A dashed horizontal bound at `y` over `[x0, x1]`.
    pub fn bound(label: impl Into<String>, y: Real, x0: Real, x1: Real) -> Self {
        Self {
            label: label.into(),
            points: vec![(x0, y), (x1, y)],
            dashed: true,
            markers: false,
        }
    }
}

/// A chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart<'a> {
    /// The caption.
    pub title: &'a str,
    /// The x axis label, with its unit.
    pub x_label: &'a str,
    /// The y axis label, with its unit.
    pub y_label: &'a str,
    /// A logarithmic y axis (over the positive values).
    pub log_y: bool,
    /// The lines.
    pub series: Vec<Series>,
}

const WIDTH: u32 = 800;
const HEIGHT: u32 = 480;

/// The largest magnitude a plot's axes reach (see [`svg`]).
const PLOT_LIMIT: Real = 1e300;

/// The chart as an SVG document (`None` when no point is finite, or an axis
/// would reach past ±1e300).
pub fn svg(chart: &Chart) -> Option<String> {
    let finite =
        |p: &&(Real, Real)| p.0.is_finite() && p.1.is_finite() && (!chart.log_y || p.1 > 0.0);
    let points: Vec<(Real, Real)> = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().filter(finite).copied())
        .collect();
    if points.is_empty() {
        return None;
    }
    let (mut x0, mut x1, mut y0, mut y1) = points.iter().fold(
        (
            Real::INFINITY,
            Real::NEG_INFINITY,
            Real::INFINITY,
            Real::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p.0), b.max(p.0), c.min(p.1), d.max(p.1)),
    );
    if x0 == x1 {
        (x0, x1) = (x0 - 0.5, x1 + 0.5);
    }
    if chart.log_y {
        (y0, y1) = (y0 * 0.8, y1 * 1.25);
    } else {
        y0 = y0.min(0.0);
        y1 = if y1 > y0 {
            y1 + 0.08 * (y1 - y0)
        } else {
            y0 + 1.0
        };
    }
    // Padding a range near the top of binary64 overflows it, and plotters' mesh
    // steps a decade past the range's end, which overflows too and never ends:
    // a plot with a coordinate beyond PLOT_LIMIT (a sensing radius of 1e308 m) is
    // not drawn.
    if ![x0, x1, y0, y1].iter().all(|v| v.abs() <= PLOT_LIMIT) {
        return None;
    }
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (WIDTH, HEIGHT)).into_drawing_area();
        let drawn = (|| -> Result<(), Box<dyn std::error::Error + '_>> {
            root.fill(&WHITE)?;
            let mut builder = ChartBuilder::on(&root);
            builder
                .caption(chart.title, ("sans-serif", 20))
                .margin(14)
                .x_label_area_size(48)
                .y_label_area_size(72);
            if chart.log_y {
                let mut c = builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?;
                draw(&mut c, chart, &finite)?;
            } else {
                let mut c = builder.build_cartesian_2d(x0..x1, y0..y1)?;
                draw(&mut c, chart, &finite)?;
            }
            root.present()?;
            Ok(())
        })();
        drawn.ok()?;
    }
    Some(text)
}

/// The mesh with its axis labels, the lines and the legend, on either scale.
fn draw<'a, X, Y>(
    c: &mut ChartContext<'a, SVGBackend<'a>, Cartesian2d<X, Y>>,
    chart: &Chart,
    finite: &dyn Fn(&&(Real, Real)) -> bool,
) -> Result<(), Box<dyn std::error::Error + 'a>>
where
    X: Ranged<ValueType = Real> + ValueFormatter<Real>,
    Y: Ranged<ValueType = Real> + ValueFormatter<Real>,
{
    c.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .label_style(("sans-serif", 14))
        .draw()?;
    for (k, s) in chart.series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let style = colour.stroke_width(2);
        let pts: Vec<(Real, Real)> = s.points.iter().filter(finite).copied().collect();
        let drawn = if s.dashed {
            c.draw_series(DashedLineSeries::new(pts.iter().copied(), 8, 5, style))?
        } else {
            c.draw_series(LineSeries::new(pts.iter().copied(), style))?
        };
        drawn.label(s.label.as_str()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
        });
        if s.markers && pts.len() == 1 {
            // A lone point (the team's): a ring large enough to show over a line.
            c.draw_series(
                pts.iter()
                    .map(|&p| Circle::new(p, 7, colour.stroke_width(3))),
            )?;
        } else if s.markers {
            c.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        }
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chart_is_one_svg_with_its_title_axes_and_lines() {
        let chart = Chart {
            title: "least distance",
            x_label: "t (s)",
            y_label: "d (m)",
            log_y: true,
            series: vec![
                Series::line("run", vec![(0.0, 1.0), (1.0, 0.5), (2.0, 2.0)]),
                Series::bound("r", 0.3, 0.0, 2.0),
            ],
        };
        let s = svg(&chart).unwrap();
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
        for text in ["least distance", "t (s)", "d (m)", "run"] {
            assert!(s.contains(text), "{text}");
        }
        // The palette's blue and vermillion, one per line.
        assert!(s.contains("#0072B2") && s.contains("#D55E00"), "{s}");
        // Nothing finite and positive on a log axis: no chart.
        let empty = Chart {
            series: vec![Series::line("x", vec![(0.0, 0.0), (1.0, Real::NAN)])],
            ..chart
        };
        assert!(svg(&empty).is_none());
    }

    #[test]
    fn a_range_that_overflows_when_padded_is_not_drawn_rather_than_never_ending() {
        // A sensing radius of 1e308 m: 1.25 × 1e308 is infinite (it drew for ever).
        for log_y in [true, false] {
            let chart = Chart {
                title: "least R",
                x_label: "μ (m/s²)",
                y_label: "R (m)",
                log_y,
                series: vec![Series::line("team", vec![(12.5, 1e308), (13.0, 1.7)])],
            };
            assert!(svg(&chart).is_none(), "log_y = {log_y}");
        }
    }
}
