//! Drawing a [`Figure`] with plotters, on the SVG or the RGB bitmap backend.
//!
//! Layout, top to bottom: the title, the note and the legend (outside every panel); for a
//! diagnosis the findings' gain panel; per output channel a row of the signal panel (measured
//! markers, simulations as lines) over its residual panel, with the residual autocorrelation
//! on the right; per input a panel under the signal column.

use super::units::{label, shown};
use super::{Figure, Format, Line};
use anyhow::anyhow;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::Once;

const WIDTH: u32 = 1400;
const HEADER: u32 = 118;
const GAIN_ROW: u32 = 300;
const NO_GAIN_ROW: u32 = 56;
const SIGNAL: u32 = 200;
const RESIDUAL: u32 = 150;
const ROW_GAP: u32 = 14;
const INPUT_ROW: u32 = 170;
/// Width of the signal column; the autocorrelation column takes the rest.
const LEFT_COL: u32 = 960;
/// Most points drawn per line or marker series (longer series are thinned evenly).
const MAX_POINTS: usize = 2500;
/// Lags of the residual autocorrelation (MATLAB's `resid` default).
const LAGS: usize = 25;

/// The font family; sizes are plotters' (the SVG's `font-size` is the size / 1.24 px, and
/// `text::Crisp` draws the PNG's text at the same em).
const FONT: &str = "sans-serif";
const MEASURED: RGBColor = RGBColor(70, 70, 70);
const BAND: RGBColor = RGBColor(215, 215, 215);
const GRID: RGBColor = RGBColor(225, 225, 225);
const MINOR_GRID: RGBColor = RGBColor(246, 246, 246);
const BLUE: RGBColor = RGBColor(31, 119, 180);
const RED: RGBColor = RGBColor(214, 39, 40);
/// Finding colours (none is the nominal red or the extended blue).
const PALETTE: [RGBColor; 6] = [
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

static FONTS: Once = Once::new();

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` family (normal and bold).
fn register_fonts() {
    FONTS.call_once(|| {
        // Both are valid TrueType files (plot::text's test parses them). plotters lays out
        // the SVG's text with them; the PNG's is drawn by `text::Crisp`.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, super::text::NORMAL);
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, super::text::BOLD);
    });
}

fn colour(line: Line) -> RGBColor {
    match line {
        Line::Solid => BLUE,
        Line::Dashed => RED,
    }
}

/// Height of the whole figure, px.
fn height(fig: &Figure) -> u32 {
    let gains = match &fig.gains {
        Some(g) if !g.is_empty() => GAIN_ROW,
        Some(_) => NO_GAIN_ROW,
        None => 0,
    };
    HEADER
        + gains
        + fig.channels.len() as u32 * (SIGNAL + RESIDUAL + ROW_GAP)
        + fig.inputs.len() as u32 * (INPUT_ROW + ROW_GAP)
        + 10
}

pub(super) fn render(fig: &Figure, format: Format) -> anyhow::Result<Vec<u8>> {
    register_fonts();
    let size = (WIDTH, height(fig));
    match format {
        Format::Svg => {
            let mut s = String::new();
            {
                let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
                figure(&root, fig).map_err(|e| anyhow!("drawing the plot: {e}"))?;
                root.present()
                    .map_err(|e| anyhow!("drawing the plot: {e}"))?;
            }
            Ok(s.into_bytes())
        }
        Format::Png => {
            let mut rgb = vec![255u8; size.0 as usize * size.1 as usize * 3];
            {
                let backend = super::text::Crisp(BitMapBackend::with_buffer(&mut rgb, size));
                let root = backend.into_drawing_area();
                figure(&root, fig).map_err(|e| anyhow!("drawing the plot: {e}"))?;
                root.present()
                    .map_err(|e| anyhow!("drawing the plot: {e}"))?;
            }
            let mut out = Vec::new();
            let mut enc = png::Encoder::new(&mut out, size.0, size.1);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header()?;
            w.write_image_data(&rgb)?;
            w.finish()?;
            Ok(out)
        }
    }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn figure<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    header(root, fig)?;
    let mut y = HEADER;
    match &fig.gains {
        Some(g) if !g.is_empty() => {
            gains(&root.clone().shrink((0, y), (WIDTH, GAIN_ROW)), fig)?;
            y += GAIN_ROW;
        }
        Some(_) => {
            let area = root.clone().shrink((0, y), (WIDTH, NO_GAIN_ROW));
            area.draw(&Text::new(
                "Findings: none. No candidate effect improved the held-out fit significantly.",
                (80, 18),
                (FONT, 21).into_font().color(&BLACK),
            ))?;
            y += NO_GAIN_ROW;
        }
        None => {}
    }
    let (t0, t1) = time_range(&fig.t);
    for ch in &fig.channels {
        let s = shown(&ch.name);
        let measured: Vec<f64> = ch.measured.iter().map(|v| v * s.scale).collect();
        let sims: Vec<Vec<f64>> = ch
            .simulated
            .iter()
            .map(|y| y.iter().map(|v| v * s.scale).collect())
            .collect();
        let residuals: Vec<Vec<f64>> = sims
            .iter()
            .map(|y| measured.iter().zip(y).map(|(m, p)| m - p).collect())
            .collect();
        let fits: Vec<String> = fig
            .models
            .iter()
            .zip(&ch.fit_percent)
            .map(|(m, f)| format!("{} {f:.1}%", m.label))
            .collect();
        let caption = format!("{}: held-out fit {}", ch.name, fits.join(", "));
        let signal_area = root.clone().shrink((0, y), (LEFT_COL, SIGNAL));
        signal(
            &signal_area,
            fig,
            (t0, t1),
            &caption,
            &ch.name,
            &measured,
            &sims,
        )?;
        let res_area = root.clone().shrink((0, y + SIGNAL), (LEFT_COL, RESIDUAL));
        residual(&res_area, fig, (t0, t1), &ch.name, &residuals)?;
        let acf_area = root
            .clone()
            .shrink((LEFT_COL, y), (WIDTH - LEFT_COL, SIGNAL + RESIDUAL));
        autocorrelation(&acf_area, fig, &ch.name, &residuals)?;
        y += SIGNAL + RESIDUAL + ROW_GAP;
    }
    for input in &fig.inputs {
        let s = shown(&input.name);
        let v: Vec<f64> = input.values.iter().map(|x| x * s.scale).collect();
        let area = root.clone().shrink((0, y), (LEFT_COL, INPUT_ROW));
        input_panel(&area, fig, (t0, t1), &input.name, &v)?;
        y += INPUT_ROW + ROW_GAP;
    }
    Ok(())
}

fn time_range(t: &[f64]) -> (f64, f64) {
    match (t.first(), t.last()) {
        (Some(&a), Some(&b)) if b > a => (a, b),
        (Some(&a), _) => (a, a + 1.0),
        _ => (0.0, 1.0),
    }
}

/// The title, the note and the legend, above every panel.
fn header<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> DrawResult<DB> {
    root.draw(&Text::new(
        fig.title.clone(),
        (24, 14),
        (FONT, 30, FontStyle::Bold).into_font().color(&BLACK),
    ))?;
    root.draw(&Text::new(
        fig.note.clone(),
        (24, 48),
        (FONT, 20).into_font().color(&RGBColor(60, 60, 60)),
    ))?;
    // Legend: one entry per series, left to right.
    let font = (FONT, 20).into_font().color(&BLACK);
    let y = 92;
    let mut x = 28;
    root.draw(&Circle::new((x + 14, y), 3, MEASURED.filled()))?;
    root.draw(&Circle::new((x + 26, y), 3, MEASURED.filled()))?;
    root.draw(&Text::new("measured", (x + 40, y - 9), font.clone()))?;
    x += 160;
    for m in &fig.models {
        let style = colour(m.line).stroke_width(3);
        match m.line {
            Line::Solid => root.draw(&PathElement::new(vec![(x, y), (x + 44, y)], style))?,
            Line::Dashed => root.draw(&plotters::element::DashedPathElement::new(
                vec![(x, y), (x + 44, y)],
                9,
                5,
                style,
            ))?,
        }
        root.draw(&Text::new(m.label.clone(), (x + 54, y - 9), font.clone()))?;
        x += 90 + 9 * m.label.chars().count() as i32;
    }
    root.draw(&Rectangle::new(
        [(x, y - 8), (x + 44, y + 8)],
        BAND.filled(),
    ))?;
    root.draw(&Text::new(
        "95% confidence band of the autocorrelation (±1.96/√N)",
        (x + 54, y - 9),
        font,
    ))?;
    Ok(())
}

/// Extent of the finite values, padded by 6%; a flat or empty series gets a unit range.
fn value_range<'a>(series: impl IntoIterator<Item = &'a [f64]>) -> (f64, f64) {
    let (lo, hi) = series
        .into_iter()
        .flat_map(|s| s.iter())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !(hi >= lo) {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * (1.0 + hi.abs()) {
        let d = 0.5 * (1.0 + hi.abs().min(1.0));
        return (lo - d, hi + d);
    }
    (lo - 0.06 * span, hi + 0.06 * span)
}

/// The finite samples of `y` in runs between missing ones, thinned to about `MAX_POINTS`.
fn runs(t: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let step = t.len().div_ceil(MAX_POINTS).max(1);
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    for (k, (&tk, &yk)) in t.iter().zip(y).enumerate() {
        if !yk.is_finite() {
            open = false;
            continue;
        }
        if !open {
            out.push(Vec::new());
            open = true;
        }
        // Keep every `step`-th sample, and the ends of each run.
        let last = k + 1 == t.len() || !y[k + 1].is_finite();
        let run = out.last_mut().expect("pushed above");
        if k % step == 0 || run.is_empty() || last {
            run.push((tk, yk));
        }
    }
    out
}

/// Tick labels with the decimals the tick spacing needs (one or two more where a tick such
/// as 0.25 needs them).
fn ticks(lo: f64, hi: f64, n: usize) -> impl Fn(&f64) -> String {
    let step = (hi - lo).abs() / n.max(1) as f64;
    let base = if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 8.0) as usize
    } else {
        2
    };
    let span = (hi - lo).abs();
    move |v: &f64| {
        let a = v.abs();
        // A tick at zero computed as 1e-17 is zero.
        let v = if a <= 1e-9 * span { &0.0 } else { v };
        let a = v.abs();
        if a != 0.0 && !(1e-4..1e6).contains(&a) {
            return format!("{v:.1e}");
        }
        let d = (base..base + 3)
            .find(|&d| {
                let p = 10f64.powi(d as i32);
                ((v * p).round() / p - v).abs() <= 1e-6 * step.max(f64::MIN_POSITIVE)
            })
            .unwrap_or(base + 2);
        let s = format!("{v:.d$}");
        // No "-0.0".
        if s.trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            s.trim_start_matches('-').to_string()
        } else {
            s
        }
    }
}

fn line_series<DB: DrawingBackend, CT>(
    chart: &mut ChartContext<'_, DB, CT>,
    t: &[f64],
    y: &[f64],
    line: Line,
) -> DrawResult<DB>
where
    CT: plotters::coord::CoordTranslate<From = (f64, f64)>,
{
    let style = match line {
        Line::Solid => colour(line).stroke_width(3),
        Line::Dashed => colour(line).stroke_width(2),
    };
    for run in runs(t, y) {
        match line {
            Line::Solid => {
                chart.draw_series(LineSeries::new(run, style))?;
            }
            Line::Dashed => {
                chart.draw_series(DashedLineSeries::new(run, 9, 5, style))?;
            }
        }
    }
    Ok(())
}

/// The models with their series, solid ones first.
fn by_style<'a>(fig: &'a Figure, series: &'a [Vec<f64>]) -> Vec<(&'a super::Model, &'a [f64])> {
    let mut v: Vec<_> = fig
        .models
        .iter()
        .zip(series)
        .map(|(m, s)| (m, s.as_slice()))
        .collect();
    v.sort_by_key(|(m, _)| m.line == Line::Dashed);
    v
}

fn signal<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    (t0, t1): (f64, f64),
    caption: &str,
    name: &str,
    measured: &[f64],
    sims: &[Vec<f64>],
) -> DrawResult<DB> {
    let (lo, hi) = value_range(std::iter::once(measured).chain(sims.iter().map(|s| s.as_slice())));
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 21).into_font())
        .margin_left(10)
        .margin_right(16)
        .margin_top(4)
        .x_label_area_size(24)
        .y_label_area_size(86)
        .build_cartesian_2d(t0..t1, lo..hi)?;
    chart
        .configure_mesh()
        .light_line_style(MINOR_GRID)
        .bold_line_style(GRID)
        .x_labels(12)
        .y_labels(6)
        .x_label_formatter(&ticks(t0, t1, 12))
        .y_label_formatter(&ticks(lo, hi, 6))
        .y_desc(label(name))
        .label_style((FONT, 17))
        .axis_desc_style((FONT, 19))
        .draw()?;
    let step = fig.t.len().div_ceil(MAX_POINTS).max(1);
    chart.draw_series(
        fig.t
            .iter()
            .zip(measured)
            .step_by(step)
            .filter(|(_, v)| v.is_finite())
            .map(|(&t, &v)| Circle::new((t, v), 2, MEASURED.filled())),
    )?;
    // Solid lines first, dashed ones over them: where the curves coincide the dashes stay
    // visible on the solid line.
    for (m, y) in by_style(fig, sims) {
        line_series(&mut chart, &fig.t, y, m.line)?;
    }
    Ok(())
}

fn residual<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    (t0, t1): (f64, f64),
    name: &str,
    residuals: &[Vec<f64>],
) -> DrawResult<DB> {
    let (lo, hi) = value_range(
        residuals
            .iter()
            .map(|s| s.as_slice())
            .chain(std::iter::once([0.0].as_slice())),
    );
    let mut chart = ChartBuilder::on(area)
        .margin_left(10)
        .margin_right(16)
        .margin_top(6)
        .x_label_area_size(44)
        .y_label_area_size(86)
        .build_cartesian_2d(t0..t1, lo..hi)?;
    chart
        .configure_mesh()
        .light_line_style(MINOR_GRID)
        .bold_line_style(GRID)
        .x_labels(12)
        .y_labels(4)
        .x_label_formatter(&ticks(t0, t1, 12))
        .y_label_formatter(&ticks(lo, hi, 4))
        .x_desc("t [s]")
        .y_desc(format!("residual [{}]", shown(name).unit))
        .label_style((FONT, 17))
        .axis_desc_style((FONT, 19))
        .draw()?;
    chart.draw_series(LineSeries::new(
        [(t0, 0.0), (t1, 0.0)],
        BLACK.mix(0.5).stroke_width(1),
    ))?;
    for (m, r) in by_style(fig, residuals) {
        line_series(&mut chart, &fig.t, r, m.line)?;
    }
    Ok(())
}

/// The residual autocorrelation at lags 1..=LAGS of each model, with the 95% band.
fn autocorrelation<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    name: &str,
    residuals: &[Vec<f64>],
) -> DrawResult<DB> {
    let white: Vec<auv_ident::validate::Whiteness> = residuals
        .iter()
        .map(|r| {
            let n = r.iter().filter(|v| v.is_finite()).count();
            auv_ident::validate::whiteness(&[r.as_slice()], LAGS.min(n / 4).max(1))
        })
        .collect();
    let lags = white.first().map_or(1, |w| w.lags);
    let band = white.first().map_or(0.0, |w| w.band);
    let n = white.first().map_or(0, |w| w.n);
    let dt = match (fig.t.first(), fig.t.last()) {
        (Some(a), Some(b)) if fig.t.len() > 1 => (b - a) / (fig.t.len() - 1) as f64,
        _ => f64::NAN,
    };
    let (mut lo, mut hi) = (-1.6 * band, 1.6 * band);
    for w in &white {
        for r in w.autocorrelation.iter().skip(1).filter(|r| r.is_finite()) {
            lo = lo.min(*r * 1.1);
            hi = hi.max(*r * 1.1);
        }
    }
    if !(hi > lo) {
        (lo, hi) = (-1.0, 1.0);
    }
    let x = (0.0, lags as f64 + 0.8);
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("{name}: residual autocorrelation (N = {n})"),
            (FONT, 21).into_font(),
        )
        .margin_left(14)
        .margin_right(18)
        .margin_top(4)
        .x_label_area_size(44)
        .y_label_area_size(62)
        .build_cartesian_2d(x.0..x.1, lo..hi)?;
    chart
        .configure_mesh()
        .light_line_style(MINOR_GRID)
        .bold_line_style(GRID)
        .x_labels(6)
        .y_labels(7)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&ticks(lo, hi, 7))
        .x_desc(format!("lag [samples, mean interval {dt:.3} s]"))
        .y_desc("autocorrelation")
        .label_style((FONT, 17))
        .axis_desc_style((FONT, 19))
        .draw()?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(x.0, -band), (x.1, band)],
        BAND.filled(),
    )))?;
    chart.draw_series(LineSeries::new(
        [(x.0, 0.0), (x.1, 0.0)],
        BLACK.mix(0.6).stroke_width(1),
    ))?;
    // Stems of the models side by side at each lag.
    let k = fig.models.len().max(1) as f64;
    for (i, (m, w)) in fig.models.iter().zip(&white).enumerate() {
        let shift = (i as f64 - (k - 1.0) / 2.0) * 0.28;
        let c = colour(m.line);
        for (lag, &r) in w.autocorrelation.iter().enumerate().skip(1) {
            let xl = lag as f64 + shift;
            chart.draw_series(LineSeries::new([(xl, 0.0), (xl, r)], c.stroke_width(2)))?;
            let marker = match m.line {
                Line::Solid => Circle::new((xl, r), 3, c.filled()),
                Line::Dashed => Circle::new((xl, r), 3, c.stroke_width(2)),
            };
            chart.draw_series(std::iter::once(marker))?;
        }
    }
    Ok(())
}

fn input_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    (t0, t1): (f64, f64),
    name: &str,
    values: &[f64],
) -> DrawResult<DB> {
    let (lo, hi) = value_range([values]);
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{name}: input, as logged"), (FONT, 21).into_font())
        .margin_left(10)
        .margin_right(16)
        .margin_top(4)
        .x_label_area_size(44)
        .y_label_area_size(86)
        .build_cartesian_2d(t0..t1, lo..hi)?;
    chart
        .configure_mesh()
        .light_line_style(MINOR_GRID)
        .bold_line_style(GRID)
        .x_labels(12)
        .y_labels(5)
        .x_label_formatter(&ticks(t0, t1, 12))
        .y_label_formatter(&ticks(lo, hi, 5))
        .x_desc("t [s]")
        .y_desc(label(name))
        .label_style((FONT, 17))
        .axis_desc_style((FONT, 19))
        .draw()?;
    // Zero-order hold between samples, as the models see the command.
    for run in runs(&fig.t, values) {
        let mut steps = Vec::with_capacity(2 * run.len());
        for w in run.windows(2) {
            steps.push(w[0]);
            steps.push((w[1].0, w[0].1));
        }
        if let Some(&p) = run.last() {
            steps.push(p);
        }
        chart.draw_series(LineSeries::new(steps, BLACK.stroke_width(2)))?;
    }
    Ok(())
}

/// The findings' held-out fit gain per channel, percentage points: grouped bars, one colour
/// per finding, the legend right of the panel.
fn gains<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, fig: &Figure) -> DrawResult<DB> {
    let Some(gains) = &fig.gains else {
        return Ok(());
    };
    let channels: Vec<&str> = fig.channels.iter().map(|c| c.name.as_str()).collect();
    let value = |g: &super::Gain, c: &str| {
        g.per_channel
            .iter()
            .find(|(n, _)| n == c)
            .map_or(0.0, |p| p.1)
    };
    let all: Vec<f64> = gains
        .iter()
        .flat_map(|g| channels.iter().map(move |c| value(g, c)))
        .filter(|v| v.is_finite())
        .collect();
    let (mut lo, mut hi) = value_range([all.as_slice(), [0.0].as_slice()]);
    lo = lo.min(0.0);
    hi = hi.max(0.0);
    let (chart_area, legend) = area.split_horizontally(LEFT_COL);
    let nch = channels.len().max(1);
    let mut chart = ChartBuilder::on(&chart_area)
        .caption(
            "Findings: held-out fit gain of each accepted effect, per channel",
            (FONT, 21).into_font(),
        )
        .margin_left(10)
        .margin_right(16)
        .margin_top(4)
        .x_label_area_size(36)
        .y_label_area_size(86)
        .build_cartesian_2d(-0.5..(nch as f64 - 0.5), lo..hi)?;
    let names = channels.clone();
    chart
        .configure_mesh()
        .light_line_style(MINOR_GRID)
        .bold_line_style(GRID)
        .disable_x_mesh()
        .x_labels(nch)
        .y_labels(6)
        .x_label_formatter(&move |v| {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                names[i as usize].to_string()
            } else {
                String::new()
            }
        })
        .y_label_formatter(&ticks(lo, hi, 6))
        .y_desc("gain [percentage points]")
        .label_style((FONT, 19))
        .axis_desc_style((FONT, 19))
        .draw()?;
    chart.draw_series(LineSeries::new(
        [(-0.5, 0.0), (nch as f64 - 0.5, 0.0)],
        BLACK.stroke_width(1),
    ))?;
    // Each channel's group of bars spans at most 0.6 of its slot, a bar at most 0.2.
    let k = gains.len().max(1) as f64;
    let w = (0.6 / k).min(0.2);
    for (i, g) in gains.iter().enumerate() {
        let c = PALETTE[i % PALETTE.len()];
        for (j, ch) in channels.iter().enumerate() {
            let v = value(g, ch);
            if !v.is_finite() {
                continue;
            }
            let x0 = j as f64 - 0.5 * k * w + i as f64 * w;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x0 + 0.1 * w, 0.0), (x0 + 0.9 * w, v)],
                c.filled(),
            )))?;
            let y = if v >= 0.0 { v } else { 0.0 };
            // A gain that rounds to zero is "0.0", whatever its sign.
            let text = if v.abs() < 0.05 {
                "0.0".to_string()
            } else {
                format!("{v:+.1}")
            };
            chart.draw_series(std::iter::once(Text::new(
                text,
                (x0 + 0.1 * w, y + 0.02 * (hi - lo)),
                TextStyle::from((FONT, 16).into_font()).pos(Pos::new(HPos::Left, VPos::Bottom)),
            )))?;
        }
    }
    // Legend, outside the bars: per finding its colour, its label over as many lines as it
    // needs.
    let font = (FONT, 19).into_font().color(&BLACK);
    let mut y = 44;
    for (i, g) in gains.iter().enumerate() {
        legend.draw(&Rectangle::new(
            [(16, y - 7), (36, y + 7)],
            PALETTE[i % PALETTE.len()].filled(),
        ))?;
        for line in wrap(&g.label, 44) {
            legend.draw(&Text::new(line, (44, y - 9), font.clone()))?;
            y += 20;
        }
        y += 8;
    }
    Ok(())
}

/// `s` in lines of at most about `n` characters, broken after commas or at spaces.
fn wrap(s: &str, n: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in s.split_inclusive([' ', ',']) {
        if !line.is_empty() && line.chars().count() + word.chars().count() > n {
            lines.push(line.trim_end().to_string());
            line = String::new();
        }
        line.push_str(word.trim_start_matches(' '));
        if line.ends_with(',') {
            line.push(' ');
        }
    }
    if !line.trim().is_empty() {
        lines.push(line.trim_end().to_string());
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_break_at_missing_samples_and_keep_their_ends() {
        let t: Vec<f64> = (0..10).map(f64::from).collect();
        let mut y = t.clone();
        y[4] = f64::NAN;
        let r = runs(&t, &y);
        assert_eq!(r.len(), 2);
        assert_eq!(r[0], vec![(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 3.0)]);
        assert_eq!(r[1].first(), Some(&(5.0, 5.0)));
        assert_eq!(r[1].last(), Some(&(9.0, 9.0)));
    }

    #[test]
    fn tick_labels_carry_the_decimals_of_their_spacing() {
        let f = ticks(0.0, 0.5, 5);
        assert_eq!(f(&0.3), "0.3");
        assert_eq!(f(&-0.0), "0.0");
        // A tick at a quarter needs two decimals where the spacing suggests none.
        assert_eq!(ticks(0.0, 1.0, 4)(&0.25), "0.25");
        assert_eq!(ticks(0.0, 1.0, 4)(&0.5), "0.5");
        let g = ticks(0.0, 300.0, 6);
        assert_eq!(g(&150.0), "150");
        assert_eq!(ticks(0.0, 1e-6, 4)(&5e-7), "5.0e-7");
        // Zero computed with rounding is printed as zero.
        assert_eq!(ticks(-0.2, 0.2, 4)(&-2.8e-17), "0.0");
    }

    #[test]
    fn long_labels_wrap_at_commas_and_spaces() {
        let w = wrap(
            "1. actuator_delay (tau_d = 0.350, tau_e = 0.100, x = 1)",
            30,
        );
        assert_eq!(
            w,
            vec!["1. actuator_delay (tau_d =", "0.350, tau_e = 0.100, x = 1)"]
        );
        assert!(w.iter().all(|l| l.chars().count() <= 30));
        assert_eq!(wrap("short", 30), vec!["short"]);
    }

    #[test]
    fn value_range_pads_and_survives_flat_and_empty_series() {
        let (lo, hi) = value_range([[1.0, 3.0, f64::NAN].as_slice()]);
        assert!((lo - 0.88).abs() < 1e-12 && (hi - 3.12).abs() < 1e-12);
        let (lo, hi) = value_range([[2.0, 2.0].as_slice()]);
        assert!(lo < 2.0 && hi > 2.0);
        assert_eq!(value_range([[f64::NAN].as_slice()]), (-1.0, 1.0));
    }
}
