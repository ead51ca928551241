//! Charts as PNG and SVG with plotters: line charts, labelled scatter charts and
//! histograms. The font is embedded (DejaVu Sans), so charts need no system fonts.

use crate::error::{Error, Result};
use crate::experiment::OutDir;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::Once;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const SIZE: (u32, u32) = (960, 600);

/// One line of a line chart.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// Points of one colour in a scatter chart: the legend names the group, each point's
/// label says which member it is (a parameter value, a method).
#[derive(Clone, Debug)]
pub struct Group {
    pub label: String,
    pub points: Vec<(String, f64, f64)>,
    /// Whether a line joins the points in their order (a sweep over one parameter).
    pub joined: bool,
}

/// What to draw.
#[derive(Clone, Debug)]
pub enum Chart {
    Line {
        title: String,
        x_label: String,
        y_label: String,
        series: Vec<Series>,
    },
    /// Groups of labelled points (speed against accuracy: one group a parameter sweep or
    /// a set of methods), one colour and one legend entry each.
    Scatter {
        title: String,
        x_label: String,
        y_label: String,
        groups: Vec<Group>,
    },
    Histogram {
        title: String,
        x_label: String,
        values: Vec<f64>,
        bins: usize,
    },
    /// A histogram whose bars sum weights (e.g. volume) rather than count values.
    WeightedHistogram {
        title: String,
        x_label: String,
        y_label: String,
        /// (value, weight) per series, one colour each.
        series: Vec<(String, Vec<(f64, f64)>)>,
        bins: usize,
    },
}

/// Registers the embedded font with plotters (once).
pub fn ensure_font() {
    static FONT_ONCE: Once = Once::new();
    FONT_ONCE.call_once(|| {
        // The font is compiled in; if it could not be parsed the charts show no text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Writes `name.png` and `name.svg` into `out`.
pub fn save(out: &OutDir, name: &str, chart: &Chart) -> Result<()> {
    ensure_font();
    let fail = |e: String| Error::new(format!("{name} chart"), e);
    let svg_path = out.path(&format!("{name}.svg"))?;
    {
        let root = SVGBackend::new(&svg_path, SIZE).into_drawing_area();
        draw(&root, chart).map_err(|e| fail(e.to_string()))?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    let mut pixels = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, SIZE).into_drawing_area();
        draw(&root, chart).map_err(|e| fail(e.to_string()))?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    let png = out.path(&format!("{name}.png"))?;
    image::save_buffer(&png, &pixels, SIZE.0, SIZE.1, image::ExtendedColorType::Rgb8).map_err(|e| fail(e.to_string()))
}

type DrawResult<DB> = std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, chart: &Chart) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    match chart {
        Chart::Line { title, x_label, y_label, series } => {
            let (xr, yr) = ranges(series.iter().flat_map(|s| s.points.iter().copied()));
            let lines: Vec<Vec<(f64, f64)>> = series.iter().map(|s| s.points.clone()).collect();
            let at = emptiest_corner(&lines, (&xr, &yr), series.iter().map(|s| s.label.as_str()));
            let mut c = axes(root, title, x_label, y_label, xr, yr)?;
            for (i, s) in series.iter().enumerate() {
                let color = colour(i);
                c.draw_series(LineSeries::new(s.points.iter().copied(), color.stroke_width(2)))?
                    .label(&s.label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
            }
            legend(&mut c, at)?;
        }
        Chart::Scatter { title, x_label, y_label, groups } => {
            let groups = &off_scale(groups);
            let (xr, yr) = ranges(groups.iter().flat_map(|g| g.points.iter().map(|p| (p.1, p.2))));
            let lines: Vec<Vec<(f64, f64)>> = groups
                .iter()
                .flat_map(|g| {
                    let points = g.points.iter().map(|p| (p.1, p.2));
                    if g.joined {
                        vec![points.collect()]
                    } else {
                        points.map(|p| vec![p]).collect()
                    }
                })
                .collect();
            let at = emptiest_corner(&lines, (&xr, &yr), groups.iter().map(|g| g.label.as_str()));
            scatter(&mut axes(root, title, x_label, y_label, xr, yr)?, groups, at)?;
        }
        Chart::Histogram { title, x_label, values, bins } => {
            let bins = (*bins).max(1);
            let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            let (lo, hi) = if lo.is_finite() { (lo, if hi > lo { hi } else { lo + 1.0 }) } else { (0.0, 1.0) };
            let width = (hi - lo) / bins as f64;
            let mut counts = vec![0u32; bins];
            for &v in values {
                counts[(((v - lo) / width) as usize).min(bins - 1)] += 1;
            }
            let top = counts.iter().copied().max().unwrap_or(1).max(1);
            let mut c = ChartBuilder::on(root)
                .caption(title, ("sans-serif", title_size(title)))
                .margin(16)
                .x_label_area_size(48)
                .y_label_area_size(72)
                .build_cartesian_2d(lo..hi, 0u32..top + top / 10 + 1)?;
            c.configure_mesh().x_desc(x_label).y_desc("count").label_style(("sans-serif", 14)).draw()?;
            c.draw_series(counts.iter().enumerate().map(|(i, &n)| {
                let x0 = lo + i as f64 * width;
                Rectangle::new([(x0, 0), (x0 + width, n)], BLUE.mix(0.6).filled())
            }))?;
        }
        Chart::WeightedHistogram { title, x_label, y_label, series, bins } => {
            let bins = (*bins).max(1);
            let all = series.iter().flat_map(|s| s.1.iter().map(|p| p.0));
            let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
            let (lo, hi) = if lo.is_finite() { (lo, if hi > lo { hi } else { lo + 1.0 }) } else { (0.0, 1.0) };
            let width = (hi - lo) / bins as f64;
            let sums: Vec<Vec<f64>> = series
                .iter()
                .map(|(_, pts)| {
                    let mut v = vec![0.0; bins];
                    for &(x, w) in pts {
                        v[(((x - lo) / width) as usize).min(bins - 1)] += w;
                    }
                    v
                })
                .collect();
            let top = sums.iter().flatten().copied().fold(0.0, f64::max).max(1e-12);
            // Each bar as its vertical line, for the legend's placement.
            let bars: Vec<Vec<(f64, f64)>> = sums
                .iter()
                .flat_map(|v| {
                    v.iter()
                        .enumerate()
                        .map(|(i, &h)| vec![(lo + (i as f64 + 0.5) * width, 0.0), (lo + (i as f64 + 0.5) * width, h)])
                })
                .collect();
            let (xr, yr) = (lo..hi, 0.0..top * 1.1);
            let at = emptiest_corner(&bars, (&xr, &yr), series.iter().map(|s| s.0.as_str()));
            let mut c = axes(root, title, x_label, y_label, xr, yr)?;
            let n = series.len().max(1) as f64;
            for (k, ((label, _), v)) in series.iter().zip(&sums).enumerate() {
                let color = colour(k);
                c.draw_series(v.iter().enumerate().map(|(i, &h)| {
                    let x0 = lo + i as f64 * width + k as f64 * width / n;
                    Rectangle::new([(x0, 0.0), (x0 + width / n, h)], color.filled())
                }))?
                .label(label)
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled()));
            }
            legend(&mut c, at)?;
        }
    }
    Ok(())
}

type Axes<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The series colours: ten that stay apart on white (Tableau's ten).
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn colour(i: usize) -> RGBAColor {
    COLOURS[i % COLOURS.len()].to_rgba()
}

/// The groups of a scatter chart.
fn scatter<'a, DB: DrawingBackend + 'a>(
    c: &mut Axes<'a, DB>,
    groups: &[Group],
    at: SeriesLabelPosition,
) -> DrawResult<DB> {
    for (i, g) in groups.iter().enumerate() {
        let color = colour(i);
        if g.joined {
            c.draw_series(LineSeries::new(g.points.iter().map(|p| (p.1, p.2)), color.stroke_width(2)))?;
        }
        // Labels above the points of every other group and below the rest, so that
        // neighbouring sweeps' labels do not print over each other.
        let dy = if i % 2 == 0 { -18 } else { 5 };
        c.draw_series(coincident_joined(&g.points).into_iter().map(|(label, x, y)| {
            EmptyElement::at((x, y))
                + Circle::new((0, 0), 5, color.filled())
                + Text::new(label, (7, dy), ("sans-serif", 13))
        }))?
        .label(&g.label)
        .legend(move |(x, y)| Circle::new((x + 9, y), 5, color.filled()));
    }
    legend(c, at)
}

/// The groups with far outlying single points (of groups not joined by a line) brought
/// down to just above the others, their labels carrying the value and an arrow
/// ("ssao-crytek ↑ 0.340"), so that one outlier does not squeeze the rest of the chart
/// into a strip. A point is outlying when it lies more than three times the others' span
/// above them; at most a quarter of the points are moved.
fn off_scale(groups: &[Group]) -> Vec<Group> {
    let mut groups = groups.to_vec();
    let total: usize = groups.iter().map(|g| g.points.len()).sum();
    for _ in 0..total / 4 {
        let top = groups
            .iter()
            .enumerate()
            .filter(|(_, g)| !g.joined)
            .flat_map(|(gi, g)| g.points.iter().enumerate().map(move |(pi, p)| (gi, pi, p.2)))
            .filter(|p| p.2.is_finite())
            .max_by(|a, b| a.2.total_cmp(&b.2));
        let Some((gi, pi, y)) = top else { break };
        let others = groups.iter().enumerate().flat_map(|(g, group)| {
            group.points.iter().enumerate().filter(move |&(p, _)| (g, p) != (gi, pi)).map(|(_, p)| p.2)
        });
        let (lo, hi) =
            others.filter(|y| y.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
        let span = hi - lo;
        if !(span > 0.0 && y - hi > 3.0 * span) {
            break;
        }
        let p = &mut groups[gi].points[pi];
        p.0 = format!("{} ↑ {}", p.0, significant(y));
        p.2 = hi + 0.1 * span;
    }
    groups
}

/// `v` with three significant digits.
fn significant(v: f64) -> String {
    let digits = (2 - libm::log10(v.abs()).floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}

/// The points with those at the same place as an earlier one folded into it, their
/// labels joined ("t=0, t=1"), so that no label is printed over another.
fn coincident_joined(points: &[(String, f64, f64)]) -> Vec<(String, f64, f64)> {
    let mut out: Vec<(String, f64, f64)> = vec![];
    for (label, x, y) in points {
        match out.iter_mut().find(|p| p.1 == *x && p.2 == *y) {
            Some(p) => p.0 = format!("{}, {label}", p.0),
            None => out.push((label.clone(), *x, *y)),
        }
    }
    out
}

/// The place among the plot's corners (upper right first) where a legend of `labels`
/// covers the fewest samples of `lines` (polylines in data coordinates, a point being a
/// line of one), in the ranges `xr`, `yr`.
fn emptiest_corner<'l>(
    lines: &[Vec<(f64, f64)>],
    (xr, yr): (&std::ops::Range<f64>, &std::ops::Range<f64>),
    labels: impl Iterator<Item = &'l str>,
) -> SeriesLabelPosition {
    // The legend's size as a fraction of the plot (about 856 × 490 of the 960 × 600
    // chart): a 14 px font's line per entry, its longest label's width.
    let (n, chars) = labels.fold((0, 0), |(n, c), l| (n + 1, c.max(l.chars().count())));
    let w = ((30.0 + 7.5 * chars as f64) / 856.0).min(1.0);
    let h = ((12.0 + 19.0 * n as f64) / 490.0).min(1.0);
    let to_unit = |(x, y): (f64, f64)| ((x - xr.start) / (xr.end - xr.start), (y - yr.start) / (yr.end - yr.start));
    let mut samples = vec![];
    for line in lines {
        samples.extend(line.first().map(|&p| to_unit(p)));
        for pair in line.windows(2) {
            let (a, b) = (to_unit(pair[0]), to_unit(pair[1]));
            samples.extend((1..=32).map(|k| {
                let t = k as f64 / 32.0;
                (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
            }));
        }
    }
    let corners = [
        (SeriesLabelPosition::UpperRight, 1.0 - w, 1.0 - h),
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0 - h),
        (SeriesLabelPosition::LowerRight, 1.0 - w, 0.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
        (SeriesLabelPosition::MiddleRight, 1.0 - w, 0.5 - h / 2.0),
    ];
    let covered = |&(_, u, v): &(SeriesLabelPosition, f64, f64)| {
        samples.iter().filter(|p| p.0 >= u && p.0 <= u + w && p.1 >= v && p.1 <= v + h).count()
    };
    // The first of the least covered (`min_by_key` keeps the first of equals).
    corners.iter().min_by_key(|c| covered(c)).map_or(SeriesLabelPosition::UpperRight, |c| c.0.clone())
}

/// The legend of the series drawn with labels, at `at`.
fn legend<'a, DB: DrawingBackend + 'a>(c: &mut Axes<'a, DB>, at: SeriesLabelPosition) -> DrawResult<DB> {
    c.configure_series_labels()
        .position(at)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
}

/// A titled chart area with labelled axes over the given ranges.
fn axes<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    xr: std::ops::Range<f64>,
    yr: std::ops::Range<f64>,
) -> std::result::Result<Axes<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let mut c = ChartBuilder::on(root)
        .caption(title, ("sans-serif", title_size(title)))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(xr, yr)?;
    c.configure_mesh().x_desc(x_label).y_desc(y_label).label_style(("sans-serif", 14)).draw()?;
    Ok(c)
}

/// The title's font size: 24 px, smaller for titles that would not fit the chart's width
/// (about 70 characters fit at 24 px), down to 14 px.
fn title_size(title: &str) -> u32 {
    let chars = title.chars().count().max(1) as u32;
    (24 * 70 / chars).clamp(14, 24)
}

/// Axis ranges around points, padded, never empty.
fn ranges(points: impl Iterator<Item = (f64, f64)>) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let mut b = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
    for (x, y) in points.filter(|p| p.0.is_finite() && p.1.is_finite()) {
        b = [b[0].min(x), b[1].max(x), b[2].min(y), b[3].max(y)];
    }
    let pad = |lo: f64, hi: f64| {
        if !lo.is_finite() {
            return 0.0..1.0;
        }
        let d = if hi > lo { (hi - lo) * 0.05 } else { lo.abs().max(1.0) * 0.1 };
        (lo - d)..(hi + d)
    };
    (pad(b[0], b[1]), pad(b[2], b[3]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corner(lines: &[Vec<(f64, f64)>]) -> SeriesLabelPosition {
        emptiest_corner(lines, (&(0.0..1.0), &(0.0..1.0)), ["a series"].into_iter())
    }

    #[test]
    fn a_far_outlier_is_brought_down_with_its_value() {
        let sweep = Group {
            label: "sweep".into(),
            points: vec![("8".into(), 1.0, 0.04), ("16".into(), 2.0, 0.05)],
            joined: true,
        };
        let methods = |crytek: f64| Group {
            label: "methods".into(),
            points: vec![("fc".into(), 3.0, 0.08), ("crytek".into(), 4.0, crytek)],
            joined: false,
        };
        let moved = off_scale(&[sweep.clone(), methods(0.34)]);
        assert_eq!(moved[1].points[1], ("crytek ↑ 0.340".to_string(), 4.0, 0.08 + 0.1 * 0.04));
        assert_eq!(moved[0].points, sweep.points, "sweeps are kept whole");
        assert_eq!(moved[1].points[0], methods(0.34).points[0]);
        // Within three spans of the others: left where it is.
        assert_eq!(off_scale(&[sweep.clone(), methods(0.19)])[1].points, methods(0.19).points);
        assert_eq!(significant(0.0345), "0.0345");
        assert_eq!(significant(27.64), "27.6");
    }

    #[test]
    fn long_titles_get_a_smaller_font() {
        assert_eq!(title_size("Frame times, city city/street (gf8800)"), 24);
        let long =
            "Frame times on office/walk: measured on llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan) against simulated";
        assert!(title_size(long) < 18);
        assert_eq!(title_size(&"x".repeat(500)), 14);
    }

    #[test]
    fn points_at_one_place_share_one_label() {
        let p = |l: &str, x: f64| (l.to_string(), x, 0.0);
        let joined = coincident_joined(&[p("t=0", 4.7), p("t=1", 4.7), p("t=4", 4.6), p("t=16", 4.7)]);
        assert_eq!(joined, [p("t=0, t=1, t=16", 4.7), p("t=4", 4.6)]);
    }

    #[test]
    fn the_legend_goes_where_the_data_are_not() {
        let along_the_top = vec![(0.0, 0.95), (1.0, 0.95)];
        assert!(matches!(corner(&[along_the_top]), SeriesLabelPosition::LowerRight));
        let rising = vec![(0.0, 0.0), (1.0, 1.0)];
        assert!(matches!(corner(&[rising]), SeriesLabelPosition::UpperLeft));
        // Points only at the upper corners and the lower right one.
        let points = [(0.99, 0.99), (0.01, 0.99), (0.99, 0.01)].map(|p| vec![p]);
        assert!(matches!(corner(&points), SeriesLabelPosition::LowerLeft));
        assert!(matches!(corner(&[]), SeriesLabelPosition::UpperRight));
        // A segment crossing a corner counts though none of its end points lies there.
        let across = vec![(0.5, 0.97), (1.5, 0.97)];
        assert!(matches!(corner(&[across]), SeriesLabelPosition::UpperLeft));
    }
}
