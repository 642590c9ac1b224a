//! A tiny, dependency-free SVG plotting helper: axes with labelled ticks, polylines, markers,
//! vertical marker lines, a legend and a title, in plain-text SVG.
//!
//! Output is deterministic: coordinates are printed with two decimals, non-finite data points
//! are dropped (they break a polyline instead of producing `NaN`), and element ids depend only
//! on the panel's position in the figure.

use std::fmt::Write as _;

/// A categorical palette (colour-blind friendly, Okabe-Ito order).
pub const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000",
];

/// The `i`-th palette colour (cycling).
pub fn palette(i: usize) -> &'static str {
    PALETTE[i % PALETTE.len()]
}

/// A colour on a blue-to-red ramp, `f` in `[0, 1]`, as `#rrggbb`.
pub fn ramp(f: f64) -> String {
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (a, b) = ([0x1f_u8, 0x4e, 0xb4], [0xd6_u8, 0x27, 0x28]);
    let mix = |i: usize| (a[i] as f64 + (b[i] as f64 - a[i] as f64) * f).round() as u8;
    format!("#{:02x}{:02x}{:02x}", mix(0), mix(1), mix(2))
}

/// Escapes text for SVG content and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            _ => o.push(c),
        }
    }
    o
}

/// A coordinate with two decimals, never `-0.00`.
fn c(v: f64) -> String {
    let mut s = String::with_capacity(12);
    push_c(&mut s, v);
    s
}

/// Appends `v` with two decimals (as `format!("{v:.2}")`, without `-0.00`), without the
/// formatting machinery: figures write tens of thousands of coordinates.
fn push_c(out: &mut String, v: f64) {
    if !v.is_finite() || v.abs() >= 1e15 {
        let t = format!("{v:.2}");
        out.push_str(if t == "-0.00" { "0.00" } else { &t });
        return;
    }
    let r = (v * 100.0).round() as i64;
    if r < 0 {
        out.push('-');
    }
    let a = r.unsigned_abs();
    let (int, frac) = (a / 100, a % 100);
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    let mut x = int;
    loop {
        i -= 1;
        buf[i] = b'0' + (x % 10) as u8;
        x /= 10;
        if x == 0 {
            break;
        }
    }
    out.push_str(std::str::from_utf8(&buf[i..]).unwrap_or("0"));
    out.push('.');
    out.push((b'0' + (frac / 10) as u8) as char);
    out.push((b'0' + (frac % 10) as u8) as char);
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A solid polyline.
    Line,
    /// A dashed polyline.
    Dashed,
    /// Circle markers only.
    Markers,
    /// A solid polyline with circle markers.
    LineMarkers,
}

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label (empty: not in the legend).
    pub label: String,
    /// Points; a non-finite coordinate breaks the line.
    pub points: Vec<(f64, f64)>,
    /// Stroke/fill colour.
    pub color: String,
    /// How it is drawn.
    pub style: Style,
    /// Stroke width (px).
    pub width: f64,
    /// Whether the axis ranges are fitted to this series (otherwise it is clipped).
    pub fit_range: bool,
}

impl Series {
    /// A series with the given label, points, colour and style, width 1.5, fitting the range.
    pub fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        color: impl Into<String>,
        style: Style,
    ) -> Self {
        Series {
            label: label.into(),
            points,
            color: color.into(),
            style,
            width: 1.5,
            fit_range: true,
        }
    }

    /// Sets whether the axis ranges follow this series.
    pub fn fit_range(mut self, on: bool) -> Self {
        self.fit_range = on;
        self
    }

    /// Sets the stroke width.
    pub fn width(mut self, w: f64) -> Self {
        self.width = w;
        self
    }
}

/// A highlighted single point (e.g. an optimum).
#[derive(Debug, Clone)]
pub struct Marker {
    /// Position.
    pub at: (f64, f64),
    /// Label drawn next to it and in the legend.
    pub label: String,
    /// Colour.
    pub color: String,
}

/// A vertical line at an x value (e.g. a stability boundary).
#[derive(Debug, Clone)]
pub struct VLine {
    /// The x value.
    pub x: f64,
    /// Label drawn at its top.
    pub label: String,
    /// Colour.
    pub color: String,
}

/// A shaded vertical band `x0 <= x <= x1` (e.g. a region the constraints exclude).
#[derive(Debug, Clone)]
pub struct Band {
    /// Left edge.
    pub x0: f64,
    /// Right edge.
    pub x1: f64,
    /// Legend label.
    pub label: String,
    /// Fill colour (drawn at 18 % opacity).
    pub color: String,
}

/// One plot panel.
#[derive(Debug, Clone)]
pub struct Plot {
    /// Title above the panel.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Series.
    pub series: Vec<Series>,
    /// Highlighted points.
    pub markers: Vec<Marker>,
    /// Vertical lines.
    pub vlines: Vec<VLine>,
    /// Shaded bands (behind the data; they do not widen the ranges).
    pub bands: Vec<Band>,
    /// Panel width (px).
    pub width: f64,
    /// Panel height (px).
    pub height: f64,
    /// Relative padding added to the data range on each side.
    pub pad: f64,
}

impl Plot {
    /// An empty 640 x 420 panel.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Plot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            markers: Vec::new(),
            vlines: Vec::new(),
            bands: Vec::new(),
            width: 640.0,
            height: 420.0,
            pad: 0.05,
        }
    }

    /// The data ranges `((x0, x1), (y0, y1))` over range-fitting series, markers and vertical
    /// lines (finite values only), padded and never empty.
    pub fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
        let mut yr = xr;
        let add = |r: &mut (f64, f64), v: f64| {
            if v.is_finite() {
                r.0 = r.0.min(v);
                r.1 = r.1.max(v);
            }
        };
        for s in self.series.iter().filter(|s| s.fit_range) {
            for &(x, y) in &s.points {
                if x.is_finite() && y.is_finite() {
                    add(&mut xr, x);
                    add(&mut yr, y);
                }
            }
        }
        for m in &self.markers {
            if m.at.0.is_finite() && m.at.1.is_finite() {
                add(&mut xr, m.at.0);
                add(&mut yr, m.at.1);
            }
        }
        for v in &self.vlines {
            add(&mut xr, v.x);
        }
        let fix = |r: (f64, f64), pad: f64| -> (f64, f64) {
            if !(r.0.is_finite() && r.1.is_finite()) {
                return (0.0, 1.0);
            }
            let span = r.1 - r.0;
            if span <= 1e-12 * r.0.abs().max(r.1.abs()).max(1e-300) {
                let d = if r.0 == 0.0 { 1.0 } else { 0.1 * r.0.abs() };
                return (r.0 - d, r.1 + d);
            }
            (r.0 - pad * span, r.1 + pad * span)
        };
        (fix(xr, self.pad), fix(yr, self.pad))
    }

    /// The plot area and the data-to-pixel maps of this panel.
    fn frame(&self) -> Frame {
        let (ml, mr, mt, mb) = (72.0, 16.0, 36.0, 48.0);
        let ((x0, x1), (y0, y1)) = self.ranges();
        Frame {
            ml,
            mt,
            pw: (self.width - ml - mr).max(10.0),
            ph: (self.height - mt - mb).max(10.0),
            x: (x0, x1),
            y: (y0, y1),
        }
    }

    /// Renders the panel into `out` at offset `(ox, oy)`; `id` makes the clip path unique.
    fn render_into(&self, out: &mut String, ox: f64, oy: f64, id: usize) {
        let f = self.frame();
        let _ = writeln!(out, r#"<g transform="translate({},{})">"#, c(ox), c(oy));
        let _ = writeln!(
            out,
            r#"<defs><clipPath id="clip{id}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath></defs>"#,
            c(f.ml),
            c(f.mt),
            c(f.pw),
            c(f.ph)
        );
        let _ = writeln!(
            out,
            r##"<rect x="{}" y="{}" width="{}" height="{}" fill="#ffffff" stroke="#333333" stroke-width="1"/>"##,
            c(f.ml),
            c(f.mt),
            c(f.pw),
            c(f.ph)
        );
        f.ticks(out);
        self.labels(out, &f);
        let _ = writeln!(out, r#"<g clip-path="url(#clip{id})">"#);
        self.data(out, &f);
        let _ = writeln!(out, "</g>");
        for v in self
            .vlines
            .iter()
            .filter(|v| v.x.is_finite() && !v.label.is_empty())
        {
            let (x, y) = (f.sx(v.x) - 3.0, f.mt + f.ph - 6.0);
            let _ = writeln!(
                out,
                r#"<text x="{}" y="{}" font-size="10" fill="{}" text-anchor="start" transform="rotate(-90 {} {})">{}</text>"#,
                c(x),
                c(y),
                escape(&v.color),
                c(x),
                c(y),
                escape(&v.label)
            );
        }
        self.legend(out, f.ml + f.pw, f.mt);
        let _ = writeln!(out, "</g>");
    }

    /// Axis labels and the title.
    fn labels(&self, out: &mut String, f: &Frame) {
        let _ = writeln!(
            out,
            r#"<text x="{}" y="{}" font-size="13" text-anchor="middle">{}</text>"#,
            c(f.ml + f.pw / 2.0),
            c(self.height - 10.0),
            escape(&self.x_label)
        );
        let (lx, ly) = (16.0, f.mt + f.ph / 2.0);
        let _ = writeln!(
            out,
            r#"<text x="{}" y="{}" font-size="13" text-anchor="middle" transform="rotate(-90 {} {})">{}</text>"#,
            c(lx),
            c(ly),
            c(lx),
            c(ly),
            escape(&self.y_label)
        );
        let _ = writeln!(
            out,
            r#"<text x="{}" y="{}" font-size="14" font-weight="bold" text-anchor="middle">{}</text>"#,
            c(f.ml + f.pw / 2.0),
            c(22.0),
            escape(&self.title)
        );
    }

    /// Bands, vertical lines, series and markers (inside the clip path).
    fn data(&self, out: &mut String, f: &Frame) {
        for b in self
            .bands
            .iter()
            .filter(|b| b.x0.is_finite() && b.x1.is_finite())
        {
            let (xa, xb) = (f.sx(b.x0.min(b.x1)), f.sx(b.x0.max(b.x1)));
            let _ = writeln!(
                out,
                r#"<rect x="{}" y="{}" width="{}" height="{}" fill="{}" fill-opacity="0.18" stroke="none"/>"#,
                c(xa),
                c(f.mt),
                c((xb - xa).max(0.0)),
                c(f.ph),
                escape(&b.color)
            );
            if !b.label.is_empty() {
                let _ = writeln!(
                    out,
                    r#"<text x="{}" y="{}" font-size="10" fill="{}">{}</text>"#,
                    c(xa + 4.0),
                    c(f.mt + f.ph - 8.0),
                    escape(&b.color),
                    escape(&b.label)
                );
            }
        }
        for v in self.vlines.iter().filter(|v| v.x.is_finite()) {
            let x = f.sx(v.x);
            let _ = writeln!(
                out,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="1.2" stroke-dasharray="4 3"/>"#,
                c(x),
                c(f.mt),
                c(x),
                c(f.mt + f.ph),
                escape(&v.color)
            );
        }
        for s in &self.series {
            series_into(out, f, s);
        }
        for m in self
            .markers
            .iter()
            .filter(|m| m.at.0.is_finite() && m.at.1.is_finite())
        {
            let (x, y) = (f.sx(m.at.0), f.sy(m.at.1));
            let _ = writeln!(
                out,
                r##"<rect x="{}" y="{}" width="10" height="10" fill="{}" stroke="#000000" stroke-width="1" transform="rotate(45 {} {})"/>"##,
                c(x - 5.0),
                c(y - 5.0),
                escape(&m.color),
                c(x),
                c(y)
            );
        }
    }

    /// The legend box in the top-right corner of the plot area.
    fn legend(&self, out: &mut String, right: f64, top: f64) {
        // `None`: a highlighted point (diamond swatch)
        let mut items: Vec<(String, String, Option<Style>)> = self
            .series
            .iter()
            .filter(|s| !s.label.is_empty())
            .map(|s| (s.label.clone(), s.color.clone(), Some(s.style)))
            .collect();
        for m in self.markers.iter().filter(|m| !m.label.is_empty()) {
            items.push((m.label.clone(), m.color.clone(), None));
        }
        if items.is_empty() {
            return;
        }
        let longest = items.iter().map(|i| i.0.chars().count()).max().unwrap_or(0) as f64;
        let w = 34.0 + 6.2 * longest;
        let h = 8.0 + 15.0 * items.len() as f64;
        let (x, y) = (right - w - 6.0, top + 6.0);
        let _ = writeln!(
            out,
            r##"<rect x="{}" y="{}" width="{}" height="{}" fill="#ffffff" fill-opacity="0.85" stroke="#999999" stroke-width="0.5"/>"##,
            c(x),
            c(y),
            c(w),
            c(h)
        );
        for (i, (label, color, style)) in items.iter().enumerate() {
            let yy = y + 12.0 + 15.0 * i as f64;
            let color = escape(color);
            match style {
                None => {
                    let (cx, cy) = (x + 15.0, yy - 3.0);
                    let _ = writeln!(
                        out,
                        r##"<rect x="{}" y="{}" width="7" height="7" fill="{color}" stroke="#000000" stroke-width="0.8" transform="rotate(45 {} {})"/>"##,
                        c(cx - 3.5),
                        c(cy - 3.5),
                        c(cx),
                        c(cy)
                    );
                }
                Some(Style::Markers) => {
                    let _ = writeln!(
                        out,
                        r#"<circle cx="{}" cy="{}" r="3.5" fill="{color}"/>"#,
                        c(x + 15.0),
                        c(yy - 3.0)
                    );
                }
                Some(style) => {
                    let dash = if *style == Style::Dashed {
                        r#" stroke-dasharray="6 4""#
                    } else {
                        ""
                    };
                    let _ = writeln!(
                        out,
                        r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{color}" stroke-width="2"{dash}/>"#,
                        c(x + 6.0),
                        c(yy - 3.0),
                        c(x + 24.0),
                        c(yy - 3.0)
                    );
                }
            }
            let _ = writeln!(
                out,
                r#"<text x="{}" y="{}" font-size="11">{}</text>"#,
                c(x + 30.0),
                c(yy + 1.0),
                escape(label)
            );
        }
    }

    /// The panel as a standalone SVG document.
    pub fn render(&self) -> String {
        render_grid(std::slice::from_ref(self), 1)
    }
}

/// Several panels laid out in a grid of `cols` columns, as one SVG document.
pub fn render_grid(plots: &[Plot], cols: usize) -> String {
    let cols = cols.max(1);
    let rows = plots.len().div_ceil(cols).max(1);
    let cw = plots.iter().map(|p| p.width).fold(0.0, f64::max).max(1.0);
    let rh = plots.iter().map(|p| p.height).fold(0.0, f64::max).max(1.0);
    let (w, h) = (cw * cols.min(plots.len().max(1)) as f64, rh * rows as f64);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" viewBox="0 0 {} {}" font-family="sans-serif">"#,
        c(w),
        c(h),
        c(w),
        c(h)
    );
    let _ = writeln!(
        out,
        r##"<rect x="0" y="0" width="{}" height="{}" fill="#ffffff"/>"##,
        c(w),
        c(h)
    );
    for (i, p) in plots.iter().enumerate() {
        p.render_into(&mut out, cw * (i % cols) as f64, rh * (i / cols) as f64, i);
    }
    out.push_str("</svg>\n");
    out
}

/// Maximal runs of finite points.
fn runs(points: &[(f64, f64)]) -> Vec<&[(f64, f64)]> {
    points
        .split(|(x, y)| !(x.is_finite() && y.is_finite()))
        .filter(|r| !r.is_empty())
        .collect()
}

/// The step of about five "nice" ticks (1, 2 or 5 times a power of ten) over `[a, b]`.
fn tick_step(a: f64, b: f64) -> f64 {
    let raw = (b - a) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

/// Tick positions inside `[a, b]`.
pub fn ticks(a: f64, b: f64) -> Vec<f64> {
    if !(a.is_finite() && b.is_finite() && b > a) {
        return Vec::new();
    }
    let step = tick_step(a, b);
    if !(step.is_finite() && step > 0.0) {
        return Vec::new();
    }
    let first = (a / step).ceil() as i64;
    let last = (b / step).floor() as i64;
    (first..=last).take(50).map(|k| k as f64 * step).collect()
}

/// A tick label with as many decimals as the step needs (scientific for extreme magnitudes).
pub fn tick_label(v: f64, a: f64, b: f64) -> String {
    let step = tick_step(a, b);
    if v.abs() < step * 1e-9 {
        return "0".into();
    }
    let big = a.abs().max(b.abs());
    if !(1e-3..1e5).contains(&big) {
        let s = format!("{v:.2e}");
        return s;
    }
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|ch| ch == '0' || ch == '.')
    {
        "0".into()
    } else {
        s
    }
}

/// A panel's plot area: margins, size, and data ranges.
struct Frame {
    ml: f64,
    mt: f64,
    pw: f64,
    ph: f64,
    x: (f64, f64),
    y: (f64, f64),
}

impl Frame {
    fn sx(&self, x: f64) -> f64 {
        self.ml + (x - self.x.0) / (self.x.1 - self.x.0) * self.pw
    }

    fn sy(&self, y: f64) -> f64 {
        self.mt + self.ph - (y - self.y.0) / (self.y.1 - self.y.0) * self.ph
    }

    /// Grid lines, ticks and tick labels of both axes.
    fn ticks(&self, out: &mut String) {
        let (ml, mt, pw, ph) = (self.ml, self.mt, self.pw, self.ph);
        for t in ticks(self.x.0, self.x.1) {
            let x = self.sx(t);
            let _ = writeln!(
                out,
                r##"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="#e0e0e0" stroke-width="0.5"/>"##,
                c(x),
                c(mt),
                c(x),
                c(mt + ph)
            );
            let _ = writeln!(
                out,
                r##"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="#333333" stroke-width="1"/>"##,
                c(x),
                c(mt + ph),
                c(x),
                c(mt + ph + 4.0)
            );
            let _ = writeln!(
                out,
                r#"<text x="{}" y="{}" font-size="11" text-anchor="middle">{}</text>"#,
                c(x),
                c(mt + ph + 16.0),
                escape(&tick_label(t, self.x.0, self.x.1))
            );
        }
        for t in ticks(self.y.0, self.y.1) {
            let y = self.sy(t);
            let _ = writeln!(
                out,
                r##"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="#e0e0e0" stroke-width="0.5"/>"##,
                c(ml),
                c(y),
                c(ml + pw),
                c(y)
            );
            let _ = writeln!(
                out,
                r##"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="#333333" stroke-width="1"/>"##,
                c(ml - 4.0),
                c(y),
                c(ml),
                c(y)
            );
            let _ = writeln!(
                out,
                r#"<text x="{}" y="{}" font-size="11" text-anchor="end">{}</text>"#,
                c(ml - 6.0),
                c(y + 4.0),
                escape(&tick_label(t, self.y.0, self.y.1))
            );
        }
    }
}

/// One series: polylines over its finite runs and/or markers.
fn series_into(out: &mut String, f: &Frame, s: &Series) {
    let color = escape(&s.color);
    if matches!(s.style, Style::Line | Style::Dashed | Style::LineMarkers) {
        let dash = if s.style == Style::Dashed {
            r#" stroke-dasharray="6 4""#
        } else {
            ""
        };
        for run in runs(&s.points) {
            if run.len() < 2 {
                continue;
            }
            let _ = write!(
                out,
                r#"<polyline fill="none" stroke="{color}" stroke-width="{}"{dash} points=""#,
                c(s.width)
            );
            // points closer than a quarter pixel to the last one drawn add nothing visible
            let mut last: Option<(f64, f64)> = None;
            for (k, &(x, y)) in run.iter().enumerate() {
                let (px, py) = (f.sx(x), f.sy(y));
                let near =
                    last.is_some_and(|(lx, ly)| (px - lx).abs() < 0.25 && (py - ly).abs() < 0.25);
                if near && k + 1 < run.len() {
                    continue;
                }
                if last.is_some() {
                    out.push(' ');
                }
                push_c(out, px);
                out.push(',');
                push_c(out, py);
                last = Some((px, py));
            }
            out.push_str("\"/>\n");
        }
    }
    if matches!(s.style, Style::Markers | Style::LineMarkers) {
        for &(x, y) in s
            .points
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
        {
            let _ = writeln!(
                out,
                r#"<circle cx="{}" cy="{}" r="3" fill="{color}"/>"#,
                c(f.sx(x)),
                c(f.sy(y))
            );
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    #[test]
    fn coordinates_print_as_with_two_decimals() {
        for v in [
            0.0,
            -0.0,
            -0.004,
            0.005,
            1.234,
            -1.235,
            12345.678,
            -0.5,
            99.995,
            1e14,
            f64::NAN,
        ] {
            assert_eq!(
                super::c(v),
                {
                    let t = format!("{v:.2}");
                    if t == "-0.00" { "0.00".to_string() } else { t }
                },
                "{v}"
            );
        }
    }

    use super::*;

    /// Checks that `s` is a single `<svg>` element with balanced tags and no `NaN`/`inf`.
    pub(crate) fn assert_well_formed(s: &str) {
        assert!(s.starts_with("<svg"), "does not start with <svg");
        assert!(s.trim_end().ends_with("</svg>"));
        assert!(
            !s.contains("NaN") && !s.contains("inf"),
            "non-finite number in SVG"
        );
        let mut stack: Vec<String> = Vec::new();
        let mut rest = s;
        while let Some(i) = rest.find('<') {
            let j = rest[i..].find('>').expect("unterminated tag") + i;
            let tag = &rest[i + 1..j];
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(
                    stack.pop().as_deref(),
                    Some(name.trim()),
                    "mismatched </{name}>"
                );
            } else if !tag.ends_with('/') {
                let name = tag.split_whitespace().next().unwrap().to_string();
                stack.push(name);
            }
            rest = &rest[j + 1..];
        }
        assert!(stack.is_empty(), "unclosed tags: {stack:?}");
    }

    #[test]
    fn plot_is_well_formed_and_deterministic() {
        let mut p = Plot::new("a <title> & more", "p", "J");
        p.series.push(Series::new(
            "J",
            vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 2.5)],
            palette(0),
            Style::LineMarkers,
        ));
        p.series.push(
            Series::new("", vec![(0.0, 1e9), (1.0, -1e9)], palette(1), Style::Dashed)
                .fit_range(false),
        );
        p.markers.push(Marker {
            at: (3.0, 2.5),
            label: "optimum".into(),
            color: "#ff0000".into(),
        });
        p.vlines.push(VLine {
            x: 1.5,
            label: "boundary".into(),
            color: "#888888".into(),
        });
        let a = p.render();
        assert_well_formed(&a);
        assert_eq!(a, p.render());
        assert!(a.contains("&lt;title&gt; &amp; more"));
        let g = render_grid(&[p.clone(), p], 1);
        assert_well_formed(&g);
        assert!(g.contains("clip1"));
    }

    #[test]
    fn empty_plot_and_ticks() {
        let p = Plot::new("", "", "");
        assert_well_formed(&p.render());
        let t = ticks(0.0, 1.0);
        assert!(t.len() >= 4 && t.len() <= 11, "{t:?}");
        assert_eq!(tick_label(0.5, 0.0, 1.0), "0.5");
        assert_eq!(tick_label(1e-17, -1.0, 1.0), "0");
        assert_eq!(ramp(0.0), "#1f4eb4");
        assert_eq!(ramp(1.0), "#d62728");
    }
}
