//! A grouped bar chart in plain SVG: the exploration's J reduction (%) by DoF (groups, in the
//! order the DoFs first appear in the ranking) and component (bars, one colour each, in the
//! order the components first appear). An inadmissible or skipped pair has no bar but an `n/a`
//! mark, so that no pair silently disappears. Deterministic: coordinates with two decimals.

use std::fmt::Write as _;

use super::svg::{escape, palette, tick_label, ticks};
use crate::format::sig;

use super::num;
use crate::explore::{Design, DesignStatus};

const W: f64 = 760.0;
const H: f64 = 440.0;
const ML: f64 = 70.0;
const MR: f64 = 20.0;
const MT: f64 = 40.0;
const MB: f64 = 110.0;

/// Names in order of first appearance.
fn order<'a>(it: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut v: Vec<&str> = Vec::new();
    for s in it {
        if !v.contains(&s) {
            v.push(s);
        }
    }
    v
}

/// The bar's value: the reduction of an admissible design (`None`: n/a).
fn value(d: &Design) -> Option<f64> {
    (d.status == DesignStatus::Admissible)
        .then_some(d.reduction_pct)
        .flatten()
        .filter(|v| v.is_finite())
}

/// The y range: always including 0, padded.
fn y_range(designs: &[Design]) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for v in designs.iter().filter_map(value) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let pad = 0.08 * (hi - lo);
    (if lo < 0.0 { lo - pad } else { 0.0 }, hi + pad)
}

fn axes(out: &mut String, (y0, y1): (f64, f64), y: &impl Fn(f64) -> f64) {
    let (pw, x0) = (W - ML - MR, ML);
    for t in ticks(y0, y1) {
        let _ = writeln!(
            out,
            r##"<line x1="{x0:.2}" y1="{yy:.2}" x2="{:.2}" y2="{yy:.2}" stroke="#dddddd"/><text x="{:.2}" y="{:.2}" font-size="11" text-anchor="end">{}</text>"##,
            x0 + pw,
            x0 - 6.0,
            y(t) + 4.0,
            escape(&tick_label(t, y0, y1)),
            yy = y(t)
        );
    }
    let _ = writeln!(
        out,
        r##"<line x1="{x0:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="#000000"/>"##,
        y(0.0),
        x0 + pw,
        y(0.0)
    );
    let _ = writeln!(
        out,
        r##"<text x="16" y="{:.2}" font-size="12" text-anchor="middle" transform="rotate(-90 16 {:.2})">J reduction (%)</text>"##,
        MT + (H - MT - MB) / 2.0,
        MT + (H - MT - MB) / 2.0
    );
}

fn legend(out: &mut String, comps: &[&str]) {
    let mut x = ML;
    let mut yl = H - MB + 48.0;
    for (i, c) in comps.iter().enumerate() {
        let w = 24.0 + 6.5 * c.chars().count() as f64;
        if x + w > W - MR && x > ML {
            (x, yl) = (ML, yl + 18.0);
        }
        let _ = writeln!(
            out,
            r##"<rect x="{x:.2}" y="{:.2}" width="12" height="12" fill="{}"/><text x="{:.2}" y="{yl:.2}" font-size="11">{}</text>"##,
            yl - 10.0,
            palette(i),
            x + 16.0,
            escape(c)
        );
        x += w;
    }
}

/// The chart of `designs` (any order: grouped by DoF, coloured by component).
pub fn reduction_chart(designs: &[Design]) -> String {
    let dofs = order(designs.iter().map(|d| d.dof.as_str()));
    let comps = order(designs.iter().map(|d| d.component.as_str()));
    let (y0, y1) = y_range(designs);
    let ph = H - MT - MB;
    let y = move |v: f64| MT + ph * (1.0 - (v - y0) / (y1 - y0));
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W:.2}" height="{H:.2}" viewBox="0 0 {W:.2} {H:.2}" font-family="sans-serif">"#
    );
    let _ = writeln!(
        out,
        r##"<rect x="0" y="0" width="{W:.2}" height="{H:.2}" fill="#ffffff"/><text x="{:.2}" y="22" font-size="14" text-anchor="middle">Where to add what: J reduction by DoF and component</text>"##,
        W / 2.0
    );
    axes(&mut out, (y0, y1), &y);
    let gw = (W - ML - MR) / dofs.len().max(1) as f64;
    for (g, dof) in dofs.iter().enumerate() {
        let here: Vec<&Design> = designs.iter().filter(|d| d.dof == *dof).collect();
        let bw = (0.8 * gw / here.len().max(1) as f64).min(60.0);
        let gx = ML + gw * g as f64 + (gw - bw * here.len() as f64) / 2.0;
        let mut sorted = here.clone();
        sorted.sort_by_key(|d| comps.iter().position(|c| *c == d.component));
        for (k, d) in sorted.iter().enumerate() {
            let ci = comps.iter().position(|c| *c == d.component).unwrap_or(0);
            let x = gx + bw * k as f64;
            let (label, top) = match value(d) {
                Some(v) => {
                    let (a, b) = (y(v.max(0.0)), y(v.min(0.0)));
                    let _ = writeln!(
                        out,
                        r##"<rect x="{:.2}" y="{a:.2}" width="{:.2}" height="{:.2}" fill="{}"><title>{}</title></rect>"##,
                        x + 1.0,
                        (bw - 2.0).max(1.0),
                        (b - a).max(0.5),
                        palette(ci),
                        escape(&format!("{} at {}: {} %", d.component, d.dof, num(v)))
                    );
                    (sig(v, 3), a.min(b))
                }
                None => ("n/a".to_string(), y(0.0)),
            };
            let _ = writeln!(
                out,
                r##"<text x="{:.2}" y="{:.2}" font-size="10" text-anchor="middle" fill="{}">{}</text>"##,
                x + bw / 2.0,
                top - 4.0,
                palette(ci),
                escape(&label)
            );
        }
        let _ = writeln!(
            out,
            r##"<text x="{:.2}" y="{:.2}" font-size="12" text-anchor="middle">{}</text>"##,
            ML + gw * (g as f64 + 0.5),
            H - MB + 20.0,
            escape(dof)
        );
    }
    legend(&mut out, &comps);
    out.push_str("</svg>\n");
    out
}
