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

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The series a learning plot draws, each with a colour of its own in every plot (a method
/// keeps its colour whether or not the others are there).
const NAMED: [&str; 5] = [
    "conventional NE",
    "CONE",
    "random search",
    "CONE, within slots",
    "CONE, between agents",
];

/// Series `k`'s colour: a named series' own, otherwise by its place.
fn color_of(k: usize, name: &str) -> RGBColor {
    let k = NAMED.iter().position(|&n| n == name).unwrap_or(k);
    COLORS[k % COLORS.len()]
}

/// A caption size at which `title` fits the 900-pixel-wide chart.
fn caption_size(title: &str) -> u32 {
    let chars = title.chars().count().max(1) as f64;
    (1700.0 / chars).clamp(13.0, 22.0) as u32
}

fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("plot: {e}")
}

/// How a chart shows each series' spread over runs.
pub enum Spread<'a> {
    /// +-1 sd error bars.
    Bars,
    /// A shaded +-1 sd band, with event marks: for each `(k, xs)`, a triangle in series k's
    /// colour on a row of its own along the bottom at every x of `xs` (the generations in
    /// which some run's population burst, on a learning curve).
    Band(&'a [(usize, Vec<f64>)]),
}

/// Mean per series, with its spread shown as `spread` says.
pub fn mean_sd_chart(
    path: &Path,
    title: &str,
    (x_desc, y_desc): (&str, &str),
    series: &[Series],
    spread: &Spread,
) -> anyhow::Result<()> {
    let whole = |x: f64| format!("{x:.0}");
    chart_with(path, title, (x_desc, &whole), y_desc, series, spread)
}

/// As [`mean_sd_chart`] with [`Spread::Bars`], on categories: the series' x is an index into
/// `labels` (a swept parameter's values, in sweep order).
pub fn category_chart(
    path: &Path,
    title: &str,
    x_desc: &str,
    labels: &[String],
    y_desc: &str,
    series: &[Series],
) -> anyhow::Result<()> {
    let label = |x: f64| {
        let k = x.round();
        if (x - k).abs() < 1e-6 && k >= 0.0 {
            labels.get(k as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    chart_with(path, title, (x_desc, &label), y_desc, series, &Spread::Bars)
}

fn chart_with(
    path: &Path,
    title: &str,
    (x_desc, x_label): (&str, &dyn Fn(f64) -> String),
    y_desc: &str,
    series: &[Series],
    spread: &Spread,
) -> anyhow::Result<()> {
    let (bars, marks) = match spread {
        Spread::Bars => (true, &[][..]),
        Spread::Band(marks) => (false, *marks),
    };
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
    // Values below 0 (a correlation) extend the axis down; counts and shares start at 0.
    let y_min = series
        .iter()
        .flat_map(|s| {
            s.points
                .iter()
                .map(|p| p.1 - if p.2.is_finite() { p.2 } else { 0.0 })
        })
        .fold(0.0f64, f64::min)
        * 1.1;
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", caption_size(title)))
        .margin(14)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d((x_min - 0.5)..(x_max + 0.5), y_min..y_max)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|x| x_label(*x))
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
        let color = color_of(k, &s.name);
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
                .map(|p| (p.0, (p.1 - p.2).max(y_min)));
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
                        vec![(p.0 + off, (p.1 - p.2).max(y_min)), (p.0 + off, p.1 + p.2)],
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
    for (row, (k, xs)) in marks.iter().enumerate() {
        let color = series.get(*k).map_or(COLORS[0], |s| color_of(*k, &s.name));
        let y = y_min + (y_max - y_min) * (0.02 + 0.035 * row as f64);
        chart
            .draw_series(
                xs.iter()
                    .filter(|x| x.is_finite())
                    .map(|&x| TriangleMarker::new((x, y), 5, color.filled())),
            )
            .map_err(err)?;
    }
    // Shares (y up to 1.1) leave the top free; counts like RRVG leave the bottom free,
    // unless marks sit there.
    let legend = if !marks.is_empty() {
        SeriesLabelPosition::UpperLeft
    } else if y_max <= 1.5 {
        SeriesLabelPosition::UpperRight
    } else {
        SeriesLabelPosition::LowerRight
    };
    legend_and_present(&mut chart, &root, legend)
}

/// Draws the chart's legend of its labelled series at `position`, on a light box, and
/// writes the file.
fn legend_and_present<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    root: &DrawingArea<DB, plotters::coord::Shift>,
    position: SeriesLabelPosition,
) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// One effect size with its interval: the label of its row and (g, low, high).
pub struct Effect {
    /// Row label, e.g. "C1 · model.discovery=activities".
    pub label: String,
    /// Series (colour) index: the experiment.
    pub series: usize,
    /// Cohen's `d_z` of the per-structure differences and its 90% interval.
    pub g: (f64, f64, f64),
}

/// A forest plot: one row per effect, `d_z` as a dot with its interval, a line at zero.
pub fn effect_chart(
    path: &Path,
    title: &str,
    effects: &[Effect],
    legend: &[String],
) -> anyhow::Result<()> {
    if effects.is_empty() {
        return Ok(());
    }
    let lo = effects.iter().map(|e| e.g.1).fold(0.0f64, f64::min);
    let hi = effects.iter().map(|e| e.g.2).fold(0.0f64, f64::max);
    let pad = 0.05 * (hi - lo).max(1.0);
    let rows = effects.len();
    let height = 120 + 26 * (rows + legend.len()) as u32;
    let root = SVGBackend::new(path, (900, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let labels: Vec<String> = effects.iter().map(|e| e.label.clone()).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(14)
        .x_label_area_size(42)
        .y_label_area_size(330)
        // Headroom above the rows for the legend.
        .build_cartesian_2d(
            (lo - pad)..(hi + pad),
            -0.5f64..((rows + legend.len()) as f64 - 0.5),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("Cohen's d_z of the per-structure differences (90% interval: the one-sided tests at 0.05)")
        .y_labels(rows + legend.len())
        .y_label_formatter(&|y| {
            let k = y.round();
            if (y - k).abs() < 1e-6 && k >= 0.0 {
                labels.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .draw()
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, -0.5), (0.0, rows as f64 - 0.5)],
            BLACK.mix(0.5),
        )))
        .map_err(err)?;
    for (k, name) in legend.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let mine: Vec<(usize, &Effect)> = effects
            .iter()
            .enumerate()
            .filter(|(_, e)| e.series == k)
            .collect();
        chart
            .draw_series(mine.iter().map(|(row, e)| {
                PathElement::new(
                    vec![(e.g.1, *row as f64), (e.g.2, *row as f64)],
                    color.stroke_width(2),
                )
            }))
            .map_err(err)?;
        chart
            .draw_series(
                mine.iter()
                    .map(|(row, e)| Circle::new((e.g.0, *row as f64), 4, color.filled())),
            )
            .map_err(err)?
            .label(name.clone())
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
    }
    legend_and_present(&mut chart, &root, SeriesLabelPosition::UpperRight)
}

/// A claims x points map of verdicts: one coloured cell per (claim, point), the verdict's
/// word in it; `points` are the column headings, each a list of lines.
pub fn verdict_map(
    path: &Path,
    title: &str,
    claims: &[String],
    points: &[Vec<String>],
    verdicts: &[Vec<String>],
) -> anyhow::Result<()> {
    if claims.is_empty() || points.is_empty() {
        return Ok(());
    }
    let color = |w: &str| match w {
        "holds" => RGBColor(120, 190, 120),
        "contradicted" => RGBColor(225, 120, 110),
        "not shown" => RGBColor(225, 225, 225),
        "at the ceiling" => RGBColor(150, 170, 230),
        _ => RGBColor(250, 250, 250),
    };
    let heading_lines = points.iter().map(Vec::len).max().unwrap_or(1) as f64;
    let (n, m) = (points.len() as f64, claims.len() as f64);
    // Cells are 1 x 1; the heading takes 0.45 per line above them, the claims' names 0.6 on
    // the left.
    let top = m + 0.45 * heading_lines + 0.2;
    let cell_w = 150.0;
    let cell_h = 44.0;
    let width = (cell_w * (n + 0.6)) as u32 + 28;
    let height = (cell_h * top) as u32 + 60;
    let root = SVGBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(14)
        .build_cartesian_2d(-0.6f64..n, 0f64..top)
        .map_err(err)?;
    let font = ("sans-serif", 14);
    for (col, lines) in points.iter().enumerate() {
        for (k, line) in lines.iter().enumerate() {
            let y = top - 0.15 - 0.45 * k as f64;
            chart
                .draw_series(std::iter::once(Text::new(
                    line.clone(),
                    (col as f64 + 0.06, y),
                    font,
                )))
                .map_err(err)?;
        }
    }
    for (row, (claim, words)) in claims.iter().zip(verdicts).enumerate() {
        let y = m - 1.0 - row as f64;
        chart
            .draw_series(std::iter::once(Text::new(
                claim.clone(),
                (-0.55, y + 0.62),
                font,
            )))
            .map_err(err)?;
        for (col, w) in words.iter().enumerate() {
            let x = col as f64;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x + 0.03, y + 0.06), (x + 0.97, y + 0.94)],
                    color(w).filled(),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    w.clone(),
                    (x + 0.08, y + 0.62),
                    font,
                )))
                .map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}
