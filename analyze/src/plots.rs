//! SVG plots of the report (plotters, SVG backend: text is left to the viewer's fonts).

use std::path::Path;

use plotters::prelude::*;

/// One plotted series: name and (x, mean, sd) points.
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points: x, mean, standard deviation (NaN: no bar).
    pub points: Vec<(f64, f64, f64)>,
}

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("plot: {e}")
}

/// Mean with +-1 sd error bars (`bars`) or a shaded band (`!bars`) per series.
pub fn mean_sd_chart(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    bars: bool,
) -> anyhow::Result<()> {
    // A point that is not a number (a fitness of -inf in a log: no genotype was evaluated)
    // has no place on the chart; the rest are drawn.
    let finite: Vec<Series> = series
        .iter()
        .map(|s| Series {
            name: s.name.clone(),
            points: s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect(),
        })
        .collect();
    let series = finite.as_slice();
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let (x_min, x_max) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !x_min.is_finite() {
        return Ok(());
    }
    let y_max = series
        .iter()
        .flat_map(|s| {
            s.points
                .iter()
                .map(|p| p.1 + if p.2.is_finite() { p.2 } else { 0.0 })
        })
        .fold(1.0f64, f64::max)
        * 1.1;
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d((x_min - 0.5)..(x_max + 0.5), 0f64..y_max)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| {
            if y_max > 20.0 {
                format!("{y:.0}")
            } else {
                format!("{y:.2}")
            }
        })
        .draw()
        .map_err(err)?;
    for (k, s) in series.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        // Bars side by side so they do not hide each other.
        let off = if bars {
            (k as f64 - (series.len() as f64 - 1.0) / 2.0) * 0.1
        } else {
            0.0
        };
        if !bars {
            let upper = s
                .points
                .iter()
                .filter(|p| p.2.is_finite())
                .map(|p| (p.0, p.1 + p.2));
            let lower = s
                .points
                .iter()
                .rev()
                .filter(|p| p.2.is_finite())
                .map(|p| (p.0, (p.1 - p.2).max(0.0)));
            let band: Vec<(f64, f64)> = upper.chain(lower).collect();
            if band.len() > 2 {
                chart
                    .draw_series(std::iter::once(Polygon::new(band, color.mix(0.2))))
                    .map_err(err)?;
            }
        }
        chart
            .draw_series(LineSeries::new(
                s.points.iter().map(|p| (p.0 + off, p.1)),
                color.stroke_width(2),
            ))
            .map_err(err)?
            .label(s.name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        if bars {
            chart
                .draw_series(s.points.iter().filter(|p| p.2.is_finite()).map(|p| {
                    PathElement::new(
                        vec![(p.0 + off, (p.1 - p.2).max(0.0)), (p.0 + off, p.1 + p.2)],
                        color,
                    )
                }))
                .map_err(err)?;
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|p| Circle::new((p.0 + off, p.1), 3, color.filled())),
                )
                .map_err(err)?;
        }
    }
    chart
        .configure_series_labels()
        // Shares (y up to 1.1) leave the top free; counts like RRVG leave the bottom free.
        .position(if y_max <= 1.5 {
            SeriesLabelPosition::UpperRight
        } else {
            SeriesLabelPosition::LowerRight
        })
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}
