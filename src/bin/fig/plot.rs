//! Drawing helpers on plotters: the bundled font, PNG + SVG output, line panels, landscape heat
//! maps with colour bars. Everything drawn comes from a [`crate::out::Table`].

use crate::out::R;
use bubbly::geom::{write_atomic, write_atomic_with};
use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::{Path, PathBuf};
use std::sync::Once;

pub const FONT: &str = "sans-serif";

/// Register the bundled DejaVu Sans, so labels never depend on the machine's fonts.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/DejaVuSans.ttf"
        ));
        if plotters::style::register_font(FONT, FontStyle::Normal, bytes).is_err() {
            eprintln!("fig: warning: the bundled font did not load");
        }
    });
}

/// A figure that can be drawn on any backend.
pub trait Draw {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static;
}

/// Draw `fig` to `dir/<stem>.png` and `dir/<stem>.svg`, each atomically; with `thumbs`, also a
/// half-size PNG `thumbs/<stem>.png` (2×2 box filter) for embedding in the README.
pub fn render(fig: &impl Draw, dir: &Path, stem: &str, thumbs: Option<&Path>) -> R<Vec<PathBuf>> {
    register_font();
    let mut out = Vec::new();
    if let Some(tdir) = thumbs {
        out.push(thumbnail(fig, tdir, stem)?);
    }
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    // plotters encodes to a path and picks the format by its extension, which the temporary keeps.
    write_atomic_with(&png, |tmp| -> R<()> {
        let root = BitMapBackend::new(tmp, fig.size()).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
        Ok(())
    })?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, fig.size()).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
    }
    write_atomic(&svg, text.as_bytes())?;
    out.extend([png, svg]);
    Ok(out)
}

/// Map every pixel of an RGB buffer to the nearest of its `n` (≤ 256) most frequent colours: the
/// palette (RGB triples) and one index per pixel, for an indexed PNG.
fn quantise(rgb: &[u8], n: usize) -> (Vec<u8>, Vec<u8>) {
    use std::collections::HashMap;
    let key = |p: &[u8]| (p[0] as u32) << 16 | (p[1] as u32) << 8 | p[2] as u32;
    let mut counts: HashMap<u32, usize> = HashMap::new();
    for p in rgb.chunks(3) {
        *counts.entry(key(p)).or_default() += 1;
    }
    let mut by_count: Vec<(u32, usize)> = counts.into_iter().collect();
    by_count.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let palette: Vec<[i32; 3]> = by_count
        .iter()
        .take(n.min(256))
        .map(|&(k, _)| [(k >> 16) as i32, ((k >> 8) & 255) as i32, (k & 255) as i32])
        .collect();
    let mut cache: HashMap<u32, u8> = HashMap::new();
    let index = rgb
        .chunks(3)
        .map(|p| {
            *cache.entry(key(p)).or_insert_with(|| {
                let c = [p[0] as i32, p[1] as i32, p[2] as i32];
                (0..palette.len())
                    .min_by_key(|&k| (0..3).map(|i| (palette[k][i] - c[i]).pow(2)).sum::<i32>())
                    .unwrap_or(0) as u8
            })
        })
        .collect();
    let pal = palette
        .iter()
        .flat_map(|c| c.iter().map(|&v| v as u8))
        .collect();
    (pal, index)
}

fn thumbnail(fig: &impl Draw, dir: &Path, stem: &str) -> R<PathBuf> {
    let (w, h) = fig.size();
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
    }
    let (tw, th) = (w / 2, h / 2);
    let mut small = vec![0u8; (tw * th * 3) as usize];
    for y in 0..th as usize {
        for x in 0..tw as usize {
            for c in 0..3 {
                let px = |dx: usize, dy: usize| {
                    buf[((2 * y + dy) * w as usize + 2 * x + dx) * 3 + c] as u32
                };
                small[(y * tw as usize + x) * 3 + c] =
                    ((px(0, 0) + px(1, 0) + px(0, 1) + px(1, 1) + 2) / 4) as u8;
            }
        }
    }
    let (palette, index) = quantise(&small, 256);
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, tw, th);
        enc.set_color(png::ColorType::Indexed);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_palette(palette);
        enc.set_compression(png::Compression::High);
        let mut w = enc.write_header()?;
        w.write_image_data(&index)?;
        w.finish()?;
    }
    let path = dir.join(format!("{stem}.png"));
    write_atomic(&path, &bytes)?;
    Ok(path)
}

pub fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().into()
}

/// tab10-like series colours.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(227, 119, 194),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    Solid,
    Dashed,
    Dotted,
    /// Markers only: circle, triangle, square or cross (0..4).
    Markers(u8),
    /// The same markers drawn as outlines (e.g. a coarser level where the finer one is missing).
    Outline(u8),
    /// Open circles (e.g. runs that did not converge).
    Open,
    /// A thin solid line (individual cells behind the means).
    Thin,
}

#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub style: Style,
}

impl Series {
    pub fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        color: RGBColor,
        style: Style,
    ) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            style,
        }
    }
}

/// A vertical or horizontal reference line with a label.
#[derive(Debug, Clone)]
pub struct RefLine {
    pub vertical: bool,
    pub at: f64,
    pub label: String,
    pub color: RGBColor,
}

/// A filled band (x, y_lo, y_hi).
#[derive(Debug, Clone)]
pub struct Band {
    pub label: String,
    pub points: Vec<(f64, f64, f64)>,
    pub color: RGBColor,
}

#[derive(Debug, Clone, Default)]
pub struct LinePanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub bands: Vec<Band>,
    pub ref_lines: Vec<RefLine>,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub log_x: bool,
    pub log_y: bool,
    /// Legend position (default upper right).
    pub legend: Option<SeriesLabelPosition>,
    /// Extra space above the data, as a fraction of the data range (room for the legend).
    pub headroom: f64,
}

fn padded(lo: f64, hi: f64, log: bool) -> (f64, f64) {
    if log {
        let (l, h) = (lo.max(1e-300).ln(), hi.max(1e-300).ln());
        let d = if h > l { 0.05 * (h - l) } else { 0.5 };
        ((l - d).exp(), (h + d).exp())
    } else {
        let d = if hi > lo {
            0.05 * (hi - lo)
        } else {
            0.5 * lo.abs().max(1e-3)
        };
        (lo - d, hi + d)
    }
}

fn data_range<'a>(vals: impl Iterator<Item = &'a f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in vals {
        if v.is_finite() && (!log || v > 0.0) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    padded(lo, hi, log)
}

impl LinePanel {
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let xs: Vec<f64> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .chain(self.bands.iter().flat_map(|b| b.points.iter().map(|p| p.0)))
            .chain(self.ref_lines.iter().filter(|r| r.vertical).map(|r| r.at))
            .collect();
        let ys: Vec<f64> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .chain(
                self.bands
                    .iter()
                    .flat_map(|b| b.points.iter().flat_map(|p| [p.1, p.2])),
            )
            .chain(self.ref_lines.iter().filter(|r| !r.vertical).map(|r| r.at))
            .collect();
        let yr = self.y_range.unwrap_or_else(|| {
            let (lo, hi) = data_range(ys.iter(), self.log_y);
            if self.log_y {
                (lo, hi * (hi / lo).powf(self.headroom))
            } else {
                (lo, hi + (hi - lo) * self.headroom)
            }
        });
        (
            self.x_range
                .unwrap_or_else(|| data_range(xs.iter(), self.log_x)),
            yr,
        )
    }
}

/// Draw a line panel (linear or log axes).
pub fn line_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &LinePanel) -> R<()>
where
    DB::ErrorType: 'static,
{
    let (xr, yr) = p.ranges();
    let mut b = ChartBuilder::on(area);
    b.caption(&p.title, font(22.0))
        .margin(12)
        .x_label_area_size(52)
        .y_label_area_size(78);
    match (p.log_x, p.log_y) {
        (false, false) => {
            let mut c = b.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
            fill_chart(&mut c, p, xr, yr)?;
        }
        (true, true) => {
            let mut c = b.build_cartesian_2d(
                (xr.0..xr.1).log_scale().with_key_points(log_ticks(xr)),
                (yr.0..yr.1).log_scale().with_key_points(log_ticks(yr)),
            )?;
            fill_chart(&mut c, p, xr, yr)?;
        }
        (true, false) => {
            let mut c = b.build_cartesian_2d(
                (xr.0..xr.1).log_scale().with_key_points(log_ticks(xr)),
                yr.0..yr.1,
            )?;
            fill_chart(&mut c, p, xr, yr)?;
        }
        (false, true) => {
            let mut c = b.build_cartesian_2d(
                xr.0..xr.1,
                (yr.0..yr.1).log_scale().with_key_points(log_ticks(yr)),
            )?;
            fill_chart(&mut c, p, xr, yr)?;
        }
    }
    Ok(())
}

fn fill_chart<'a, DB, X, Y>(
    c: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    p: &LinePanel,
    xr: (f64, f64),
    yr: (f64, f64),
) -> R<()>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    c.configure_mesh()
        .x_labels(9)
        .y_labels(9)
        .x_label_formatter(&|v| if p.log_x { tick_log(*v) } else { tick(*v) })
        .y_label_formatter(&|v| if p.log_y { tick_log(*v) } else { tick(*v) })
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(font(17.0))
        .axis_desc_style(font(19.0))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;
    let mut has_legend = false;
    for band in &p.bands {
        let mut poly: Vec<(f64, f64)> = band.points.iter().map(|q| (q.0, q.2)).collect();
        poly.extend(band.points.iter().rev().map(|q| (q.0, q.1)));
        let color = band.color;
        let a = c.draw_series(std::iter::once(Polygon::new(
            poly,
            color.mix(0.35).filled(),
        )))?;
        if !band.label.is_empty() {
            a.label(band.label.as_str()).legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 22, y + 6)], color.mix(0.35).filled())
            });
            has_legend = true;
        }
    }
    for r in &p.ref_lines {
        let pts = if r.vertical {
            vec![(r.at, yr.0), (r.at, yr.1)]
        } else {
            vec![(xr.0, r.at), (xr.1, r.at)]
        };
        let color = r.color;
        let s = c.draw_series(DashedLineSeries::new(pts, 6, 5, color.stroke_width(1)))?;
        if !r.label.is_empty() {
            s.label(r.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(1))
            });
            has_legend = true;
        }
    }
    for s in &p.series {
        let color = s.color;
        let pts = s.points.clone();
        let anno = match s.style {
            Style::Solid => c.draw_series(LineSeries::new(pts, color.stroke_width(3)))?,
            Style::Dashed => {
                c.draw_series(DashedLineSeries::new(pts, 10, 6, color.stroke_width(3)))?
            }
            Style::Dotted => {
                c.draw_series(DashedLineSeries::new(pts, 3, 4, color.stroke_width(3)))?
            }
            Style::Thin => c.draw_series(LineSeries::new(pts, color.stroke_width(1)))?,
            Style::Open => {
                let st = color.stroke_width(2);
                let a = c.draw_series(
                    pts.into_iter()
                        .map(move |q| EmptyElement::at(q) + Circle::new((0, 0), 6, st)),
                )?;
                if !s.label.is_empty() {
                    a.label(s.label.as_str())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 6, st));
                    has_legend = true;
                }
                continue;
            }
            Style::Markers(k) | Style::Outline(k) => {
                let st = if matches!(s.style, Style::Outline(_)) {
                    color.stroke_width(2)
                } else {
                    color.filled()
                };
                let lbl = s.label.clone();
                match k % 4 {
                    0 => {
                        let a = c.draw_series(
                            pts.into_iter()
                                .map(move |q| EmptyElement::at(q) + Circle::new((0, 0), 6, st)),
                        )?;
                        if !lbl.is_empty() {
                            a.label(lbl)
                                .legend(move |(x, y)| Circle::new((x + 10, y), 6, st));
                        }
                    }
                    // plotters' TriangleMarker is always filled: the outline is a closed path.
                    1 if !st.filled => {
                        let tri = |x: i32, y: i32| {
                            vec![(x, y - 7), (x - 6, y + 4), (x + 6, y + 4), (x, y - 7)]
                        };
                        let a =
                            c.draw_series(pts.into_iter().map(move |q| {
                                EmptyElement::at(q) + PathElement::new(tri(0, 0), st)
                            }))?;
                        if !lbl.is_empty() {
                            a.label(lbl)
                                .legend(move |(x, y)| PathElement::new(tri(x + 10, y), st));
                        }
                    }
                    1 => {
                        let a = c.draw_series(pts.into_iter().map(move |q| {
                            EmptyElement::at(q) + TriangleMarker::new((0, 0), 7, st)
                        }))?;
                        if !lbl.is_empty() {
                            a.label(lbl)
                                .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 7, st));
                        }
                    }
                    2 => {
                        let a = c.draw_series(pts.into_iter().map(move |q| {
                            EmptyElement::at(q) + Rectangle::new([(-5, -5), (5, 5)], st)
                        }))?;
                        if !lbl.is_empty() {
                            a.label(lbl).legend(move |(x, y)| {
                                Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], st)
                            });
                        }
                    }
                    _ => {
                        let a = c.draw_series(pts.into_iter().map(move |q| {
                            EmptyElement::at(q) + Cross::new((0, 0), 6, color.stroke_width(3))
                        }))?;
                        if !lbl.is_empty() {
                            a.label(lbl).legend(move |(x, y)| {
                                Cross::new((x + 10, y), 6, color.stroke_width(3))
                            });
                        }
                    }
                }
                has_legend |= !s.label.is_empty();
                continue;
            }
        };
        if s.label.is_empty() {
            continue;
        }
        has_legend = true;
        match s.style {
            Style::Solid => anno.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3))
            }),
            Style::Thin => anno.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(1))
            }),
            Style::Dashed => anno.label(s.label.as_str()).legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 26, y)], 8, 5, color.stroke_width(3))
            }),
            Style::Dotted => anno.label(s.label.as_str()).legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 26, y)], 3, 4, color.stroke_width(3))
            }),
            Style::Markers(_) | Style::Outline(_) | Style::Open => unreachable!(),
        };
    }
    if has_legend {
        c.configure_series_labels()
            .position(p.legend.clone().unwrap_or(SeriesLabelPosition::UpperRight))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(120, 120, 120))
            .label_font(font(16.0))
            .draw()?;
    }
    Ok(())
}

/// A diverging colour scale around 0 (blue below, red above, white at 0), quantised to `levels`
/// bands per side so that the landscape reads like filled contours.
#[derive(Debug, Clone, Copy)]
pub struct Norm {
    pub lo: f64,
    pub hi: f64,
    pub levels: usize,
}

impl Norm {
    pub fn new(lo: f64, hi: f64) -> Self {
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, lo + 0.5)
        };
        Self { lo, hi, levels: 14 }
    }

    /// The band index of v: negative for v < 0, positive above (0 excluded).
    fn band(&self, v: f64) -> i32 {
        let n = self.levels as f64;
        if v < 0.0 && self.lo < 0.0 {
            -(((v / self.lo).min(1.0) * n).ceil().max(1.0) as i32)
        } else if self.hi > 0.0 {
            ((v.max(0.0) / self.hi).min(1.0) * n).ceil().max(1.0) as i32
        } else {
            1
        }
    }

    fn band_color(&self, k: i32) -> RGBColor {
        let n = self.levels as f64;
        let t = (k.unsigned_abs() as f64 - 0.5) / n; // 0..1 from white to saturated
        let lerp = |a: (f64, f64, f64), b: (f64, f64, f64), t: f64| {
            RGBColor(
                (a.0 + (b.0 - a.0) * t) as u8,
                (a.1 + (b.1 - a.1) * t) as u8,
                (a.2 + (b.2 - a.2) * t) as u8,
            )
        };
        let white = (250.0, 250.0, 250.0);
        if k < 0 {
            // white → light blue → dark blue
            if t < 0.5 {
                lerp(white, (107.0, 174.0, 214.0), t * 2.0)
            } else {
                lerp((107.0, 174.0, 214.0), (8.0, 48.0, 107.0), t * 2.0 - 1.0)
            }
        } else if t < 0.5 {
            lerp(white, (252.0, 146.0, 114.0), t * 2.0)
        } else {
            lerp((252.0, 146.0, 114.0), (103.0, 0.0, 13.0), t * 2.0 - 1.0)
        }
    }

    pub fn color(&self, v: f64) -> RGBColor {
        self.band_color(self.band(v))
    }
}

/// A marked point on a landscape.
#[derive(Debug, Clone)]
pub struct Mark {
    pub label: String,
    pub at: (f64, f64),
    pub color: RGBColor,
    /// 0 open circle, 1 filled triangle, 2 filled square, 3 cross, 4 filled circle.
    pub kind: u8,
}

#[derive(Debug, Clone)]
pub struct Heatmap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub bar_label: String,
    /// Grid: values[i * ys.len() + j] at (xs[i], ys[j]); None = infeasible.
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub values: Vec<Option<f64>>,
    pub norm: Norm,
    pub lines: Vec<Series>,
    pub marks: Vec<Mark>,
}

const INFEASIBLE: RGBColor = RGBColor(205, 205, 205);

/// Draw a landscape (cells merged into runs of equal colour along y) with its colour bar.
pub fn heatmap<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, h: &Heatmap) -> R<()>
where
    DB::ErrorType: 'static,
{
    let (w, _) = area.dim_in_pixel();
    let (main, bar) = area.split_horizontally(w.saturating_sub(165));
    let (nx, ny) = (h.xs.len(), h.ys.len());
    let half = |v: &[f64], k: usize| -> (f64, f64) {
        let lo = if k == 0 {
            v[0]
        } else {
            0.5 * (v[k - 1] + v[k])
        };
        let hi = if k + 1 == v.len() {
            v[k]
        } else {
            0.5 * (v[k] + v[k + 1])
        };
        (lo, hi)
    };
    let xr = (h.xs[0], h.xs[nx - 1]);
    let yr = (h.ys[0], h.ys[ny - 1]);
    // Room above the grid (infeasible anyway: above the vertex line) for the legend.
    let y_top = yr.1 + 0.3 * (yr.1 - yr.0);
    let mut c = ChartBuilder::on(&main)
        .caption(&h.title, font(22.0))
        .margin(12)
        .margin_right(34)
        .x_label_area_size(52)
        .y_label_area_size(78)
        .build_cartesian_2d(xr.0..xr.1, yr.0..y_top)?;
    c.draw_series(std::iter::once(Rectangle::new(
        [(xr.0, yr.1), (xr.1, y_top)],
        INFEASIBLE.filled(),
    )))?;
    c.configure_mesh()
        .disable_mesh()
        .y_label_formatter(&|v| tick(*v))
        .x_label_formatter(&|v| tick(*v))
        .x_desc(h.x_label.as_str())
        .y_desc(h.y_label.as_str())
        .label_style(font(17.0))
        .axis_desc_style(font(19.0))
        .draw()?;
    let mut rects = Vec::new();
    for i in 0..nx {
        let (x0, x1) = half(&h.xs, i);
        let key = |j: usize| h.values[i * ny + j].map(|v| h.norm.band(v));
        let mut j = 0;
        while j < ny {
            let k = key(j);
            let mut e = j;
            while e + 1 < ny && key(e + 1) == k {
                e += 1;
            }
            let (y0, _) = half(&h.ys, j);
            let (_, y1) = half(&h.ys, e);
            let color = k.map_or(INFEASIBLE, |k| h.norm.band_color(k));
            rects.push(Rectangle::new([(x0, y0), (x1, y1)], color.filled()));
            j = e + 1;
        }
    }
    c.draw_series(rects)?;
    for s in &h.lines {
        let color = s.color;
        let a = match s.style {
            Style::Dashed => c.draw_series(DashedLineSeries::new(
                s.points.clone(),
                10,
                6,
                color.stroke_width(3),
            ))?,
            Style::Dotted => c.draw_series(DashedLineSeries::new(
                s.points.clone(),
                3,
                4,
                color.stroke_width(3),
            ))?,
            _ => c.draw_series(LineSeries::new(s.points.clone(), color.stroke_width(3)))?,
        };
        if !s.label.is_empty() {
            a.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3))
            });
        }
    }
    for m in &h.marks {
        let color = m.color;
        let a = match m.kind {
            0 => c.draw_series(std::iter::once(
                EmptyElement::at(m.at) + Circle::new((0, 0), 9, color.stroke_width(3)),
            ))?,
            1 => c.draw_series(std::iter::once(
                EmptyElement::at(m.at)
                    + Circle::new((0, 0), 0, color.filled())
                    + TriangleMarker::new((0, 0), 9, color.filled()),
            ))?,
            2 => c.draw_series(std::iter::once(
                EmptyElement::at(m.at)
                    + Circle::new((0, 0), 0, color.filled())
                    + Rectangle::new([(-7, -7), (7, 7)], color.filled()),
            ))?,
            3 => c.draw_series(std::iter::once(
                EmptyElement::at(m.at)
                    + Circle::new((0, 0), 0, color.filled())
                    + Cross::new((0, 0), 8, color.stroke_width(3)),
            ))?,
            _ => c.draw_series(std::iter::once(
                EmptyElement::at(m.at) + Circle::new((0, 0), 7, color.filled()),
            ))?,
        };
        let kind = m.kind;
        a.label(m.label.as_str()).legend(move |(x, y)| match kind {
            0 => Circle::new((x + 10, y), 6, color.stroke_width(3)),
            _ => Circle::new((x + 10, y), 6, color.filled()),
        });
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(120, 120, 120))
        .label_font(font(15.0))
        .draw()?;
    colorbar(&bar, &h.norm, &h.bar_label)
}

/// A vertical colour bar for `norm`.
pub fn colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    norm: &Norm,
    label: &str,
) -> R<()>
where
    DB::ErrorType: 'static,
{
    let mut c = ChartBuilder::on(area)
        .margin_top(50)
        .margin_bottom(64)
        .margin_right(8)
        .y_label_area_size(118)
        .build_cartesian_2d(0.0..1.0, norm.lo..norm.hi)?;
    c.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&|v| format!("{v:+.2}"))
        .y_desc(label)
        .label_style(font(15.0))
        .axis_desc_style(font(18.0))
        .draw()?;
    let n = 200;
    let rects = (0..n).map(|k| {
        let v0 = norm.lo + (norm.hi - norm.lo) * k as f64 / n as f64;
        let v1 = norm.lo + (norm.hi - norm.lo) * (k + 1) as f64 / n as f64;
        Rectangle::new([(0.0, v0), (1.0, v1)], norm.color(0.5 * (v0 + v1)).filled())
    });
    c.draw_series(rects)?;
    Ok(())
}

/// A grid of panels on `root`, with an overall title; returns the panel areas row by row.
pub fn grid<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    rows: usize,
    cols: usize,
) -> R<Vec<DrawingArea<DB, Shift>>>
where
    DB::ErrorType: 'static,
{
    let body = root.titled(title, font(28.0))?;
    Ok(body.split_evenly((rows, cols)))
}

/// A compact tick label: at most 4 significant decimals, trailing zeros dropped.
pub fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    let s = if !(1e-3..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        format!("{v:.decimals$}")
    };
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Tick values on a log axis: 1, 2, 5 per decade (only powers of ten when the range spans more
/// than four decades), inside the range.
pub fn log_ticks(r: (f64, f64)) -> Vec<f64> {
    let (lo, hi) = (r.0.max(1e-300), r.1);
    let decades = (hi / lo).log10();
    let mults: &[f64] = if decades > 4.0 {
        &[1.0]
    } else if decades > 1.5 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0, 1.5, 2.0, 3.0, 5.0, 7.0]
    };
    let mut out = Vec::new();
    let mut e = lo.log10().floor() as i32;
    while 10f64.powi(e) <= hi * 1.0001 {
        for m in mults {
            let v = m * 10f64.powi(e);
            if v >= lo && v <= hi {
                out.push(v);
            }
        }
        e += 1;
    }
    out
}

/// A tick label on a log axis: powers of ten as 1e-4 … 1e-1, 1, 10, 100, 1000, 1e4 …; others as [`tick`].
pub fn tick_log(v: f64) -> String {
    let k = v.log10().round();
    if v > 0.0 && (v / 10f64.powf(k) - 1.0).abs() < 1e-9 {
        if (0.0..=3.0).contains(&k) {
            format!("{}", 10f64.powf(k))
        } else {
            format!("1e{}", k as i32)
        }
    } else {
        tick(v)
    }
}
