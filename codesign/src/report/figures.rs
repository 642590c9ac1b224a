//! The SVG figures of one study:
//!
//! - `portrait_fit_<tag>.svg`: the baseline trial-averaged portrait `q` vs `qdot` with every
//!   family's fitted template overlaid, legend with `C` (the paper's Fig. 2a);
//! - `cost_vs_p_<tag>.svg`: J and RMS u against the parameter, N/A points omitted, stability
//!   boundaries, baseline and optimum marked (Fig. 3);
//! - `portraits_by_p_<tag>.svg`: the averaged portraits of every sweep value (Fig. 4b);
//! - `torque_<tag>.svg`: along a task, each joint's input over the undisturbed task, baseline
//!   (dashed) and optimum (solid), one panel per joint that carries load (the task's portrait
//!   is `portrait_fit`'s: the first disturbance is the undisturbed task).
//!
//! `<tag>` is [`super::study_tag`]. A figure is produced only when its data exists.

use rayon::prelude::*;

use super::svg::{Band, Marker, Plot, Series, Style, VLine, palette, ramp, render_grid};
use super::{num, study_tag};
use crate::fit::Classification;
use crate::portrait::AveragedPortrait;
use crate::study::{StudyOutput, StudyResult};

/// One rendered figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File name (no folder).
    pub file: String,
    /// One-line caption for the report.
    pub caption: String,
    /// The SVG document.
    pub svg: String,
}

/// `name = v` for one parameter, `names = (v1, v2)` for several.
pub fn param_label(parameter: &str, values: &[f64]) -> String {
    match values {
        [v] => format!("{parameter} = {}", num(*v)),
        _ => format!(
            "{parameter} = ({})",
            values
                .iter()
                .map(|v| num(*v))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn portrait_points(p: &AveragedPortrait) -> Vec<(f64, f64)> {
    p.q.iter().zip(&p.qdot).map(|(&q, &qd)| (q, qd)).collect()
}

/// Every figure of study `index` that its data allows, in a fixed order.
pub fn study_figures(
    index: usize,
    study: &StudyResult,
    output: Option<&StudyOutput>,
) -> Vec<Figure> {
    figures_tagged(&study_tag(index, &study.dof), study, output)
}

/// The figures of an exploration's design ranked `rank`: a study's, tagged `design<rank>_<dof>`.
pub fn design_figures(
    rank: usize,
    study: &StudyResult,
    output: Option<&StudyOutput>,
) -> Vec<Figure> {
    figures_tagged(
        &format!("design{}", study_tag(rank, &study.dof)),
        study,
        output,
    )
}

fn figures_tagged(tag: &str, study: &StudyResult, output: Option<&StudyOutput>) -> Vec<Figure> {
    if !study.components.is_empty() {
        // several DoFs: each one's portrait before and after (a sweep over a 6-D sample has no
        // parameter axis to draw against)
        return output
            .map(|o| dof_portraits(tag, study, o))
            .unwrap_or_default();
    }
    // the figures are independent: rendered side by side (the SVG of each is the same for any
    // thread count), kept in this order
    type Builder = fn(&StudyResult, Option<&StudyOutput>) -> Option<String>;
    let builders: [(&str, &str, Builder); 5] = [
        (
            "portrait_fit",
            "Baseline trial-averaged portrait with every family's fitted template (cf. Fig. 2a)",
            |s, o| o.and_then(|o| portrait_fit(s, o)),
        ),
        (
            "recorded_fit",
            "Recorded baseline portrait with every family's fitted template, and the \
             model's simulated baseline (dashed grey)",
            |s, o| o.and_then(|o| recorded_fit(s, o)),
        ),
        (
            "cost_vs_p",
            "J and RMS u against the parameter; N/A points omitted (cf. Fig. 3)",
            |s, _| cost_vs_p(s),
        ),
        (
            "torque",
            "Each joint's input over the undisturbed task: baseline (dashed) and optimum (solid)",
            |s, o| o.and_then(|o| torque_over_time(s, o)),
        ),
        (
            "portraits_by_p",
            "Trial-averaged portraits for each sweep value (cf. Fig. 4b)",
            |s, o| o.and_then(|o| portraits_by_p(s, o)),
        ),
    ];
    builders
        .par_iter()
        .filter_map(|(name, caption, build)| {
            Some(Figure {
                file: format!("{name}_{tag}.svg"),
                caption: (*caption).into(),
                svg: build(study, output)?,
            })
        })
        .collect()
}

/// A multi-component study: at every adapted DoF, the baseline's and the optimum's averaged
/// portraits of the first disturbance.
fn dof_portraits(tag: &str, study: &StudyResult, output: &StudyOutput) -> Vec<Figure> {
    let first = |e: &crate::study::EvalPoint, j: usize| -> Option<AveragedPortrait> {
        e.dof_portraits.get(j)?.first()?.clone()
    };
    let mut v = Vec::new();
    for (j, part) in study.components.iter().enumerate() {
        let Some(b) = first(&output.baseline, j) else {
            continue;
        };
        let mut plot = Plot::new(
            format!("{}: averaged portrait before and after", part.dof),
            format!("q ({})", part.dof),
            "q\u{307}".to_string(),
        );
        plot.series.push(
            Series::new("baseline", portrait_points(&b), "#000000", Style::Dashed).width(2.0),
        );
        if let Some(o) = output.optimum.as_ref().and_then(|o| first(o, j)) {
            plot.series.push(
                Series::new(
                    "combined optimum",
                    portrait_points(&o),
                    "#D55E00",
                    Style::Line,
                )
                .width(1.6),
            );
        }
        v.push(Figure {
            file: format!("portrait_{tag}_{}.svg", crate::slug::slug(&part.dof)),
            caption: format!(
                "`{}`: trial-averaged portrait of the first disturbance, baseline (dashed) and combined optimum",
                part.dof
            ),
            svg: plot.render(),
        });
    }
    v
}

/// Fig. 2a: the baseline portrait and the fitted templates (`None` without a classification
/// or portrait of the first disturbance).
pub fn portrait_fit(study: &StudyResult, output: &StudyOutput) -> Option<String> {
    let por = output.baseline.portraits.first()?.as_ref()?;
    let cls = output.baseline.classification.as_ref()?;
    let title = format!("{}: baseline portrait and fitted templates", study.dof);
    let mut plot = fits_plot(title, &study.dof, "averaged portrait", portrait_points(por));
    templates(&mut plot, cls, &por.t);
    Some(plot.render())
}

/// A portrait drawn as the thick black line of a template figure.
fn fits_plot(title: String, dof: &str, label: &str, points: Vec<(f64, f64)>) -> Plot {
    let mut plot = Plot::new(title, format!("q ({dof})"), "q\u{307}".to_string());
    plot.pad = 0.08;
    plot.series
        .push(Series::new(label, points, "#000000", Style::Line).width(4.0));
    plot
}

/// Every family's fitted template over the fit window of `times` (the decided one solid).
fn templates(plot: &mut Plot, cls: &Classification, times: &[f64]) {
    let t: Vec<f64> = times
        .iter()
        .copied()
        .filter(|&t| t >= cls.window.start_time)
        .collect();
    for (i, fit) in cls.fits.iter().enumerate() {
        let (q, qd) = fit.evaluate(&t);
        let decided = fit.family == cls.best;
        let label = format!(
            "{} C={}{}",
            fit.family,
            num(fit.cost),
            if decided { " (decided)" } else { "" }
        );
        let style = if decided { Style::Line } else { Style::Dashed };
        let pts = q.into_iter().zip(qd).collect();
        plot.series.push(
            Series::new(label, pts, palette(i), style)
                .fit_range(false)
                .width(if decided { 2.0 } else { 1.2 }),
        );
    }
}

/// Steps 1-2 from recordings: the recorded portrait (the trial average with several files),
/// its fitted templates, and the model's simulated baseline portrait (first disturbance) in
/// grey beside it.
pub fn recorded_fit(study: &StudyResult, output: &StudyOutput) -> Option<String> {
    let rec = output.recorded.as_ref()?;
    let (t, q, qd) = rec.portrait();
    let label = if rec.average.is_some() {
        format!("recorded ({} trials averaged)", rec.files.len())
    } else {
        "recorded".to_string()
    };
    let title = format!(
        "{}: recorded baseline portrait and fitted templates",
        study.dof
    );
    let from = rec.classification().window.start_time;
    let pts = (t.iter().zip(q).zip(qd))
        .filter(|((t, _), _)| **t >= from)
        .map(|((_, q), qd)| (*q, *qd))
        .collect();
    let mut plot = fits_plot(title, &study.dof, &label, pts);
    templates(&mut plot, rec.classification(), t);
    if let Some(Some(m)) = output.baseline.portraits.first() {
        plot.series.push(
            Series::new(
                "model baseline (simulated)",
                portrait_points(m),
                "#999999",
                Style::Dashed,
            )
            .width(1.5),
        );
    }
    Some(plot.render())
}

/// The other horizon's J beside the configured one (over the simulated window and over the
/// infinite horizon), where they differ, through the sweep and the search's points (one
/// parameter: the search's points show the curve between grid values, e.g. near a boundary).
/// `(x, J, J_window, J_infinite)` of one evaluated candidate.
type HorizonPoint = (f64, Option<f64>, Option<f64>, Option<f64>);

fn horizons(study: &StudyResult, j: &mut Plot, style: Style) {
    let multi = style == Style::Markers;
    // (x, J, J_window, J_infinite) of every evaluated candidate, sorted by x
    let mut pts: Vec<HorizonPoint> = study
        .sweep
        .iter()
        .map(|r| (r.value, r.j, r.j_window, r.j_infinite))
        .collect();
    if !multi {
        pts.extend(
            study
                .search_points
                .iter()
                .map(|p| (p.values[0], p.j, p.j_window, p.j_infinite)),
        );
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts.dedup_by(|a, b| a.0 == b.0);
    }
    type Pick = fn(&HorizonPoint) -> Option<f64>;
    let curves: [(&str, Pick); 2] = [
        ("J over the simulated window", |p| p.2),
        ("J over the infinite horizon", |p| p.3),
    ];
    for (k, (label, pick)) in curves.into_iter().enumerate() {
        let differs = pts.iter().any(|p| match (pick(p), p.1) {
            (Some(a), Some(b)) => (a - b).abs() > 1e-9 * b.abs().max(1.0),
            (a, b) => a.is_some() != b.is_some(),
        });
        if pts.iter().any(|p| pick(p).is_some()) && differs {
            j.series.push(Series::new(
                label,
                pts.iter()
                    .map(|p| (p.0, pick(p).unwrap_or(f64::NAN)))
                    .collect(),
                palette(3 + k),
                if multi { Style::Markers } else { Style::Dashed },
            ));
        }
    }
}

/// The search's points with a J (one parameter; the global phase's sample among them), as
/// markers: where the search looked between and beyond the grid values.
fn searched(study: &StudyResult, j: &mut Plot, multi: bool) {
    let mut pts: Vec<(f64, f64)> = study
        .search_points
        .iter()
        .filter_map(|p| Some((p.values[0], p.j?)))
        .collect();
    if multi || pts.is_empty() {
        return;
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    j.series.push(Series::new(
        "J at the search's points",
        pts,
        palette(5),
        Style::Markers,
    ));
}

/// Shades the parameter ranges the decay-rate constraint excludes (one-parameter studies):
/// the decay boundaries split the axis, and the baseline's segment is admissible.
fn decay_bands(study: &StudyResult, j: &mut Plot) {
    let xs: Vec<f64> = study.sweep.iter().map(|r| r.value).collect();
    let (Some(lo), Some(hi)) = (
        xs.iter().copied().reduce(f64::min),
        xs.iter().copied().reduce(f64::max),
    ) else {
        return;
    };
    let b0 = study.baseline.value.first().copied().unwrap_or(0.0);
    let mut edges = vec![lo.min(b0)];
    edges.extend(
        study
            .decay_boundaries
            .iter()
            .copied()
            .filter(|b| *b > lo && *b < hi),
    );
    edges.push(hi.max(b0));
    let home = edges
        .windows(2)
        .position(|w| b0 >= w[0] && b0 <= w[1])
        .unwrap_or(0);
    for (i, w) in edges.windows(2).enumerate() {
        if (i as isize - home as isize) % 2 != 0 {
            j.bands.push(Band {
                x0: w[0],
                x1: w[1],
                label: if study.constraints.min_decay_rate > 0.0 {
                    format!(
                        "decay rate < {} 1/s",
                        crate::format::sig(study.constraints.min_decay_rate, 3)
                    )
                } else {
                    "unstable".into()
                },
                color: "#CC79A7".into(),
            });
        }
    }
}

/// Fig. 3: J and RMS u against the (first) parameter (`None` without sweep rows).
pub fn cost_vs_p(study: &StudyResult) -> Option<String> {
    if study.sweep.is_empty() {
        return None;
    }
    let multi = study.sweep.iter().any(|r| r.values.len() > 1);
    let style = if multi {
        Style::Markers
    } else {
        Style::LineMarkers
    };
    let x_label = if multi {
        study
            .parameter
            .split(',')
            .next()
            .unwrap_or("p")
            .trim()
            .to_string()
    } else {
        study.parameter.clone()
    };
    let nan = f64::NAN;
    let panel = |title: &str,
                 y_label: &str,
                 pick: &dyn Fn(&crate::study::result::SweepRow) -> Option<f64>| {
        let mut p = Plot::new(
            format!("{}: {title}", study.dof),
            x_label.clone(),
            y_label.to_string(),
        );
        p.series.push(Series::new(
            y_label,
            study
                .sweep
                .iter()
                .map(|r| (r.value, pick(r).unwrap_or(nan)))
                .collect(),
            palette(0),
            style,
        ));
        for b in &study.stability_boundaries {
            p.vlines.push(VLine {
                x: *b,
                label: "stability boundary".into(),
                color: "#888888".into(),
            });
        }
        p
    };
    let mut j = panel("J against the parameter", "J", &|r| r.j);
    horizons(study, &mut j, style);
    searched(study, &mut j, multi);
    decay_bands(study, &mut j);
    if study.sweep.iter().any(|r| r.j_codesign.is_some()) {
        j.series.push(Series::new(
            "J (LQR re-designed)",
            study
                .sweep
                .iter()
                .map(|r| (r.value, r.j_codesign.unwrap_or(nan)))
                .collect(),
            palette(2),
            if multi { Style::Markers } else { Style::Dashed },
        ));
    }
    let mut u = panel("RMS u against the parameter", "RMS u", &|r| r.rms_u);
    let b0 = study.baseline.value.first().copied().unwrap_or(0.0);
    if let Some(bj) = study.baseline.j {
        j.markers.push(Marker {
            at: (b0, bj),
            label: "baseline".into(),
            color: "#999999".into(),
        });
    }
    if let Some(bu) = study.baseline.rms_u {
        u.markers.push(Marker {
            at: (b0, bu),
            label: "baseline".into(),
            color: "#999999".into(),
        });
    }
    if let Some(o) = &study.optimum {
        let label = format!("optimum {}", param_label(&study.parameter, &o.values));
        j.markers.push(Marker {
            at: (o.value, o.j),
            label: label.clone(),
            color: "#D55E00".into(),
        });
        u.markers.push(Marker {
            at: (o.value, o.rms_u),
            label,
            color: "#D55E00".into(),
        });
    }
    Some(super::svg::render_grid(&[j, u], 1))
}

/// Fig. 4b: the averaged portraits (first disturbance) of every sweep value, the baseline
/// dashed (`None` when no sweep value kept a portrait).
pub fn portraits_by_p(study: &StudyResult, output: &StudyOutput) -> Option<String> {
    let with: Vec<(&[f64], &AveragedPortrait)> = output
        .sweep
        .iter()
        .filter_map(|e| {
            e.portraits
                .first()
                .and_then(|p| p.as_ref())
                .map(|p| (e.values.as_slice(), p))
        })
        .collect();
    if with.is_empty() {
        return None;
    }
    let mut plot = Plot::new(
        format!("{}: averaged portraits across the sweep", study.dof),
        format!("q ({})", study.dof),
        "q\u{307}".to_string(),
    );
    if let Some(b) = output.baseline.portraits.first().and_then(|p| p.as_ref()) {
        let label = format!(
            "baseline {}",
            param_label(&study.parameter, &output.baseline.values)
        );
        plot.series
            .push(Series::new(label, portrait_points(b), "#000000", Style::Dashed).width(2.0));
    }
    let n = with.len();
    let every = n.div_ceil(8).max(1);
    for (i, (values, p)) in with.iter().enumerate() {
        let f = if n > 1 {
            i as f64 / (n - 1) as f64
        } else {
            0.0
        };
        let label = if i % every == 0 || i + 1 == n {
            param_label(&study.parameter, values)
        } else {
            String::new()
        };
        plot.series
            .push(Series::new(label, portrait_points(p), ramp(f), Style::Line).width(1.2));
    }
    Some(plot.render())
}

/// Along a task: per joint, its input over the undisturbed task at the baseline (dashed) and the
/// optimum (solid); joints whose peak is under 1 % of the largest are left out. `None` without
/// a task's series at the baseline.
pub fn torque_over_time(study: &StudyResult, output: &StudyOutput) -> Option<String> {
    let base = output.baseline.task_series.as_ref()?;
    let opt = output.optimum.as_ref().and_then(|o| o.task_series.as_ref());
    let m = base.nu;
    let col = |s: &crate::study::TaskSeries, j: usize| -> Vec<(f64, f64)> {
        s.u.chunks_exact(s.nu)
            .enumerate()
            .map(|(k, row)| (k as f64 * s.dt, row[j]))
            .collect()
    };
    let peak = |j: usize| -> f64 {
        let p = |s: &crate::study::TaskSeries| {
            s.u.chunks_exact(s.nu)
                .map(|r| r[j].abs())
                .fold(0.0, f64::max)
        };
        p(base).max(opt.map_or(0.0, p))
    };
    let largest = (0..m).map(peak).fold(0.0, f64::max);
    let plots: Vec<Plot> = (0..m)
        .filter(|&j| largest > 0.0 && peak(j) >= 0.01 * largest)
        .map(|j| {
            let name = base
                .names
                .get(j)
                .cloned()
                .unwrap_or_else(|| format!("u{}", j + 1));
            let mut p = Plot::new(
                format!("{}: {name} along the task", study.dof),
                "t (s)",
                format!("u ({name})"),
            );
            p.series.push(Series::new(
                "baseline",
                col(base, j),
                palette(0),
                Style::Dashed,
            ));
            if let Some(o) = opt {
                p.series
                    .push(Series::new("optimum", col(o, j), palette(1), Style::Line));
            }
            p
        })
        .collect();
    match plots.len() {
        0 => None,
        1 => Some(plots[0].render()),
        n => Some(render_grid(&plots, n.min(2))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::svg::tests::assert_well_formed;

    #[test]
    fn figures_are_well_formed() {
        let (r, o) = crate::report::tests::sample();
        let figs = study_figures(0, &r.studies[0], o.first());
        let names: Vec<&str> = figs.iter().map(|f| f.file.as_str()).collect();
        assert_eq!(
            names,
            [
                "portrait_fit_0_knee.svg",
                "cost_vs_p_0_knee.svg",
                "portraits_by_p_0_knee.svg"
            ]
        );
        for f in &figs {
            assert_well_formed(&f.svg);
        }
        let fit = &figs[0].svg;
        assert!(
            fit.contains("spiral C=") && fit.contains("(decided)") && fit.contains("saddle C="),
            "legend with C"
        );
        let cost = &figs[1].svg;
        assert!(cost.contains("stability boundary") && cost.contains("optimum k = 1.000"));
        // the failed row (k = 1.5) is omitted: J has 3 sweep points but only 2 circles drawn
        let j_panel = cost.split("RMS u against").next().unwrap();
        assert_eq!(
            j_panel.matches("<circle").count(),
            2,
            "two data points (the legend shows a line, the markers are diamonds)"
        );
        assert_eq!(
            figs,
            study_figures(0, &r.studies[0], o.first()),
            "deterministic"
        );
    }

    #[test]
    fn without_outputs_only_the_cost_figure() {
        let (r, _) = crate::report::tests::sample();
        let figs = study_figures(0, &r.studies[0], None);
        assert_eq!(figs.len(), 1);
        assert!(figs[0].file.starts_with("cost_vs_p_"));
    }
}
