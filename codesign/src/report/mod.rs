//! The human-readable report of a run: `report.md` (the paper's Tables 4 and 5 per study),
//! `sweep.csv`, optionally `trials.csv` and SVG figures (the paper's Figs. 2a, 3 and 4b).
//!
//! Every output is deterministic for identical results (numbers are printed with fixed
//! significant digits, timings are left out) and written atomically with
//! [`crate::atomic::write`].
//!
//! - [`write_outputs`]: the whole report folder of a run (`result.json`, then the report).
//! - [`markdown`]: [`render_markdown`], the report text.
//! - [`summary`]: [`render_summary`], the text summary `codesign run` prints.
//! - [`csv`]: [`csv::sweep_csv`] and [`csv::trials_csv`].
//! - [`figures`]: the figures of one study ([`figures::study_figures`]).
//! - [`explore`]: the exploration's section ("Where to add what"), its chart ([`bars`]) and the
//!   blocks of its best designs.
//! - [`svg`]: the small plotting helper the figures use.

pub mod bars;
pub mod csv;
pub mod environments;
pub mod explore;
pub mod figures;
pub mod markdown;
mod parts;
pub mod summary;
pub mod svg;

use std::path::{Path, PathBuf};

pub use markdown::render_markdown;
pub use summary::render_summary;

use crate::study::{RunResult, StudyOutput};

/// Significant digits of numbers in `report.md`.
pub const SIG_DIGITS: usize = 4;

/// A number in `report.md`: [`SIG_DIGITS`] significant digits ([`crate::format::sig`]).
pub fn num(x: f64) -> String {
    crate::format::sig(x, SIG_DIGITS)
}

/// [`num`], `N/A` for `None`.
pub fn num_or_na(x: Option<f64>) -> String {
    crate::format::sig_or_na(x, SIG_DIGITS)
}

/// Most characters of a DoF name kept in a figure's file name: with the longest prefix
/// (`portraits_by_p_design<rank>_`), `.svg` and the temporary suffix of an atomic write
/// (`.NAME.PID.tmp`), a name stays well under the 255 bytes a file name may have.
pub const MAX_TAG_DOF: usize = 64;

/// A file-name-safe tag of study `index` (`<index>_<dof>`, the DoF name cut to
/// [`MAX_TAG_DOF`] characters and characters other than ASCII alphanumerics, `-` and `_`
/// replaced by `_`). The index keeps tags unique when DoF names are alike or cut alike.
pub fn study_tag(index: usize, dof: &str) -> String {
    let clean: String = dof
        .chars()
        .take(MAX_TAG_DOF)
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{index}_{clean}")
}

/// Every figure of a report, by part.
#[derive(Debug, Clone, Default)]
pub struct Figures {
    /// Per study, in `result.studies` order.
    pub studies: Vec<Vec<figures::Figure>>,
    /// The exploration's overview ("Where to add what").
    pub explore: Vec<figures::Figure>,
    /// Per design block of the exploration ([`explore::blocks`]).
    pub designs: Vec<Vec<figures::Figure>>,
}

/// The figures' `(file, caption)`, by part, as the report links them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FigureLinks {
    /// Per study.
    pub studies: Vec<Vec<(String, String)>>,
    /// The exploration's overview.
    pub explore: Vec<(String, String)>,
    /// Per design block.
    pub designs: Vec<Vec<(String, String)>>,
}

impl Figures {
    /// Every figure the results allow (`outputs` as [`crate::engine::run_problem`] returns
    /// them: the studies', then the designs').
    pub fn of(result: &RunResult, outputs: &[StudyOutput]) -> Figures {
        Figures {
            studies: result
                .studies
                .iter()
                .enumerate()
                .map(|(i, s)| figures::study_figures(i, s, outputs.get(i)))
                .collect(),
            explore: explore::overview_figures(result),
            designs: explore::blocks(result, outputs)
                .iter()
                .map(|b| figures::design_figures(b.design.rank, b.study, b.output))
                .collect(),
        }
    }

    /// Every figure, in writing order.
    pub fn all(&self) -> impl Iterator<Item = &figures::Figure> {
        self.studies
            .iter()
            .flatten()
            .chain(&self.explore)
            .chain(self.designs.iter().flatten())
    }

    /// The links.
    pub fn links(&self) -> FigureLinks {
        let l = |v: &[figures::Figure]| -> Vec<(String, String)> {
            v.iter()
                .map(|f| (f.file.clone(), f.caption.clone()))
                .collect()
        };
        FigureLinks {
            studies: self.studies.iter().map(|v| l(v)).collect(),
            explore: l(&self.explore),
            designs: self.designs.iter().map(|v| l(v)).collect(),
        }
    }
}

/// Whether a file named `name` is one that a run writes into its report folder: `result.json`,
/// `report.md`, the CSV tables or a figure (any `.svg`).
pub fn is_report_file(name: &str) -> bool {
    matches!(
        name,
        "result.json" | "report.md" | "sweep.csv" | "trials.csv"
    ) || name.ends_with(".svg")
}

/// Removes the temporary files of report files ([`is_report_file`]) that a killed run left in
/// `dir` ([`crate::atomic`]); returns how many.
pub fn remove_stale(dir: &Path) -> std::io::Result<usize> {
    crate::atomic::remove_stale(dir, is_report_file)
}

/// Writes the report into `dir` (created if needed): `report.md`, `sweep.csv`, `trials.csv`
/// when `per_trial_csv`, and the SVG figures when `figures`. `outputs` are the studies' full
/// evaluations, in the order of `result.studies` (figures and trials need them; studies
/// without one get tables only). Returns the written paths, in writing order.
pub fn write_report(
    dir: &Path,
    problem_name: &str,
    result: &RunResult,
    outputs: &[StudyOutput],
    figures: bool,
    per_trial_csv: bool,
) -> std::io::Result<Vec<PathBuf>> {
    let files = render_report(problem_name, result, outputs, figures, per_trial_csv);
    write_files(dir, &files)
}

/// The report's files as [`write_report`] writes them: `(name, content)` in writing order.
pub fn render_report(
    problem_name: &str,
    result: &RunResult,
    outputs: &[StudyOutput],
    figures: bool,
    per_trial_csv: bool,
) -> Vec<(String, String)> {
    let figs = if figures {
        Figures::of(result, outputs)
    } else {
        Figures::default()
    };
    let mut files: Vec<(String, String)> = figs
        .all()
        .map(|f| (f.file.clone(), f.svg.clone()))
        .collect();
    files.push(("sweep.csv".into(), csv::sweep_csv(result)));
    if per_trial_csv {
        files.push(("trials.csv".into(), csv::trials_csv(result, outputs)));
    }
    let md = markdown::render_with_links(problem_name, result, outputs, &figs.links());
    files.push(("report.md".into(), md));
    files
}

/// Writes rendered files into `dir`, each atomically ([`crate::atomic::write_unsynced`]: a
/// report is regenerated by a rerun, so no flush to the disk per file).
fn write_files(dir: &Path, files: &[(String, String)]) -> std::io::Result<Vec<PathBuf>> {
    let mut written = Vec::with_capacity(files.len());
    for (name, text) in files {
        let p = dir.join(name);
        crate::atomic::write_unsynced(&p, text.as_bytes())?;
        written.push(p);
    }
    Ok(written)
}

/// A report folder that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", dir.display())]
pub struct WriteError {
    /// The report folder.
    pub dir: PathBuf,
    /// What failed.
    #[source]
    pub source: std::io::Error,
}

/// Writes the report folder of a run into `dir`: `result.json` (the document `codesign run
/// --json` prints), then the report ([`write_report`]: report.md, CSV, figures as the problem
/// asks). Each file is written atomically, so a killed run leaves whole files (of this run or
/// the one before) and perhaps temporary files, which the next run into `dir` removes first.
pub fn write_outputs(
    dir: &Path,
    problem: &crate::problem::Problem,
    result: &mut RunResult,
    outputs: &[StudyOutput],
) -> Result<(), WriteError> {
    let err = |source| WriteError {
        dir: dir.to_path_buf(),
        source,
    };
    remove_stale(dir).map_err(err)?;
    let t0 = std::time::Instant::now();
    let files = render_report(
        &problem.name,
        result,
        outputs,
        problem.figures,
        problem.per_trial_csv,
    );
    if let Some(timing) = &mut result.timing {
        // rendering the report's files (written after result.json)
        timing.insert("report_s".into(), t0.elapsed().as_secs_f64());
    }
    let mut doc = serde_json::to_string_pretty(result).map_err(|e| err(e.into()))?;
    doc.push('\n');
    crate::atomic::write_unsynced(&dir.join("result.json"), doc.as_bytes()).map_err(err)?;
    write_files(dir, &files).map_err(err)?;
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::fit::{Family, FitSettings, Portrait, classify};
    use crate::portrait::AveragedPortrait;
    use crate::sim::FailReason;
    use crate::study::evaluate::{DisturbanceStats, EvalPoint, TrialRecord};
    use crate::study::{IntervalLimit, SearchMethod, TrialFailure, Violation};

    fn min_decay() -> IntervalLimit {
        IntervalLimit::Violation(Violation::MinDecayRate {
            value: 0.125,
            limit: 0.125,
        })
    }
    use crate::study::result::{
        Baseline, ControllerSummary, DisturbanceOptimum, Optimum, StudyResult, SweepRow,
    };
    use std::collections::BTreeMap;

    #[test]
    fn significant_digits_and_tags() {
        assert_eq!(num(1.234567), "1.235");
        assert_eq!(num(-0.000012346), "-1.235e-5");
        assert_eq!(num(123456.0), "1.235e5");
        assert_eq!(num(42.0), "42.00");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-1e-300 * 0.0), "0");
        assert_eq!(num(f64::NAN), "N/A");
        assert_eq!(num_or_na(None), "N/A");
        assert_eq!(study_tag(2, "left knee/θ"), "2_left_knee__");
        // long names are cut; the index keeps two cut alike apart
        let long = "ü".repeat(300);
        let (a, b) = (study_tag(0, &long), study_tag(1, &long));
        assert_eq!(a.len(), 2 + MAX_TAG_DOF);
        assert_ne!(a, b);
        let file = crate::atomic::temp_name(&format!("portraits_by_p_design{b}.svg"), u32::MAX);
        assert!(file.len() < 255, "{file}");
    }

    fn stats(
        name: &str,
        j: Option<f64>,
        class: Option<Family>,
        failures: usize,
    ) -> DisturbanceStats {
        DisturbanceStats {
            name: name.into(),
            j_mean: j,
            j_std: j.map(|v| 0.1 * v),
            rms_u: j.map(|v| v.sqrt()),
            t_settle: j.map(|_| 1.2),
            failures,
            trials: 2,
            class,
            reasons: if failures > 0 {
                vec![TrialFailure::Simulation(FailReason::Diverged)]
            } else {
                vec![]
            },
            dof_classes: vec![],
        }
    }

    /// A decaying spiral portrait, sampled on `[0, 4]`, with decay `chi` and frequency `w`.
    fn spiral(chi: f64, w: f64) -> AveragedPortrait {
        let t: Vec<f64> = (0..401).map(|i| i as f64 * 0.01).collect();
        let q = t
            .iter()
            .map(|&t| (-chi * t).exp() * (w * t).cos())
            .collect();
        let qdot = t
            .iter()
            .map(|&t| (-chi * t).exp() * (-chi * (w * t).cos() - w * (w * t).sin()))
            .collect();
        AveragedPortrait { t, q, qdot }
    }

    fn point(values: Vec<f64>, j: Option<f64>, with_classification: bool, chi: f64) -> EvalPoint {
        let failed = j.is_none();
        let por = spiral(chi, 5.0);
        let classification = with_classification
            .then(|| {
                classify(
                    &Portrait::new(&por.t, &por.q, &por.qdot),
                    &FitSettings::default(),
                )
                .ok()
            })
            .flatten();
        let trials = (0..2)
            .flat_map(|d| {
                (0..2).map(move |t| TrialRecord {
                    disturbance: d,
                    trial: t,
                    cost: (!(failed && t == 1)).then_some(crate::cost::TrialCost {
                        j: 1.0 + t as f64,
                        j_window: 1.0 + t as f64,
                        j_tail: None,
                        j_state: 0.5,
                        j_input: 0.5 + t as f64,
                        rms_u: 0.3,
                        t_settle: 1.2,
                        settled: true,
                    }),
                    peak_error: vec![0.1],
                    failure: (failed && t == 1)
                        .then(|| TrialFailure::Recorded("diverged, \"badly\"".to_string())),
                    failed_at: (failed && t == 1).then_some(0.7),
                    environment: None,
                })
            })
            .collect();
        EvalPoint {
            values,
            j_mean: j,
            j_std: j.map(|v| 0.1 * v),
            rms_u: j.map(|v| v.sqrt()),
            per_disturbance: vec![
                stats("impulse", j, Some(Family::Spiral), usize::from(failed)),
                stats("step", j.map(|v| 2.0 * v), Some(Family::Spiral), 0),
            ],
            spectral_abscissa: -0.5,
            feasible: !failed,
            class: Some(Family::Spiral),
            trials,
            portraits: vec![(!failed).then_some(por), None],
            portrait_summaries: vec![],
            classifications: vec![classification.clone()],
            classification,
            j_codesign: None,
            margins: sample_margins(0.5),
            j_window: j,
            j_infinite: None,
            gradient: None,
            gradient_note: None,
            environments: vec![],
            environment: None,
            dof_portraits: vec![],
            inputs: None,
            task_series: None,
        }
    }

    /// Margins of a sample point with decay rate `decay`.
    pub(crate) fn sample_margins(decay: f64) -> crate::control::Margins {
        use crate::control::MarginValue;
        use solvers::margins::Margin;
        crate::control::Margins {
            decay_rate: decay,
            gain_margin_db: MarginValue(Margin::Finite(8.0)),
            phase_margin_deg: MarginValue(Margin::Finite(55.0)),
            delay_margin_s: MarginValue(Margin::Unbounded),
            channels: vec![],
        }
    }

    fn row(p: &EvalPoint) -> SweepRow {
        SweepRow {
            value: p.values[0],
            values: p.values.clone(),
            j: p.j_mean,
            j_std: p.j_std,
            rms_u: p.rms_u,
            class: p.class,
            feasible: p.feasible,
            class_preserved: p.feasible,
            spectral_abscissa: p.spectral_abscissa,
            per_disturbance: p.per_disturbance.clone(),
            j_codesign: p.j_codesign,
            margins: p.margins.clone(),
            admissible: p.feasible,
            violation: (!p.feasible).then_some(Violation::TrialFailed(Some(
                TrialFailure::Simulation(FailReason::Diverged),
            ))),
            j_window: p.j_window,
            j_infinite: p.j_infinite,
            gradient: None,
            gradient_note: None,
            environments: vec![],
            inputs: None,
        }
    }

    /// A synthetic one-study run: baseline at 0, sweep at 0.5 / 1 / 1.5 with the last failing.
    pub(crate) fn sample() -> (RunResult, Vec<StudyOutput>) {
        let baseline = point(vec![0.0], Some(2.0), true, 0.8);
        let sweep = vec![
            point(vec![0.5], Some(1.6), true, 1.0),
            point(vec![1.0], Some(1.2), true, 1.3),
            point(vec![1.5], None, false, 1.5),
        ];
        let c = baseline.classification.as_ref().unwrap();
        let costs: BTreeMap<String, f64> = c
            .fits
            .iter()
            .map(|f| (f.family.name().to_string(), f.cost))
            .collect();
        let study = StudyResult {
            dof: "knee".into(),
            component: "torsion_spring".into(),
            parameter: "k".into(),
            suggestions: vec![crate::components::Suggestion {
                component: "torsion_spring".into(),
                score: 1.0,
                reason: "stiffness | for a spiral".into(),
            }],
            baseline: Baseline {
                value: vec![0.0],
                class: Some(c.best),
                costs,
                rule: Some(c.rule),
                paper_argmin: Some(c.paper_argmin),
                j: baseline.j_mean,
                rms_u: baseline.rms_u,
                classes: vec![Some(Family::Spiral), Some(Family::Spiral)],
                dof_classes: vec![],
                portraits: vec![],
                margins: sample_margins(0.5),
                j_window: baseline.j_mean,
                j_infinite: None,
                environments: vec![],
                inputs: None,
                task_class: None,
            },
            sweep: sweep.iter().map(row).collect(),
            stability_boundaries: vec![1.4],
            decay_boundaries: vec![1.2],
            constraints: crate::study::sweep::Resolved {
                min_decay_rate: 0.125,
                min_gain_margin_db: 6.0,
                min_phase_margin_deg: 30.0,
                settle_within_horizon: false,
                max_rms_u: None,
                max_peak: BTreeMap::new(),
            },
            objective: crate::problem::Objective::Fixed,
            admissible_interval_limits: [Some(IntervalLimit::Bounds), Some(min_decay())],
            admissible_interval: Some([0.0, 1.4]),
            optimum: Some(Optimum {
                value: 1.0,
                values: vec![1.0],
                j: 1.2,
                reduction_pct: 40.0,
                rms_u: 1.2f64.sqrt(),
                rms_u_reduction_pct: 22.54,
                class: Some(Family::Spiral),
                method: SearchMethod::Grid,
                j_codesign: None,
                margins: sample_margins(0.4),
                active_constraint: Some(min_decay()),
                gradient: None,
                gradient_note: None,
                environments: vec![],
                inputs: None,
            }),
            fixed_gain_optimum: None,
            acceptable_range: Some([0.1, 1.3]),
            per_disturbance_optimum: vec![
                DisturbanceOptimum {
                    disturbance: "impulse".into(),
                    value: Some(1.0),
                    j: Some(1.2),
                },
                DisturbanceOptimum {
                    disturbance: "step".into(),
                    value: None,
                    j: None,
                },
            ],
            verified: true,
            verification: None,
            evaluations: 4,
            classifications: 4,
            regions: vec![],
            search_points: vec![],
            recorded_baseline: None,
            parameters: vec![],
            components: vec![],
        };
        let result = RunResult {
            problem: "toy".into(),
            controller: ControllerSummary {
                kind: crate::study::result::ControllerKind::Lqr,
                gain: vec![vec![3.0, 1.5]],
                closed_loop_eigenvalues: vec![[-1.0, 2.0], [-1.0, -2.0]],
                residual_rel: Some(1e-14),
                u0: None,
            },
            studies: vec![study.clone()],
            designs: None,
            timing: None,
        };
        let optimum = Some(sweep[1].clone());
        (
            result,
            vec![StudyOutput {
                result: study,
                baseline,
                sweep,
                optimum,
                recorded: None,
            }],
        )
    }

    #[test]
    fn writes_every_file() {
        let (r, o) = sample();
        let dir = std::env::temp_dir().join(format!("codesign-report-{}", std::process::id()));
        let files = write_report(&dir, "toy", &r, &o, true, true).unwrap();
        let names: Vec<String> = files
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        for n in [
            "report.md",
            "sweep.csv",
            "trials.csv",
            "portrait_fit_0_knee.svg",
            "cost_vs_p_0_knee.svg",
            "portraits_by_p_0_knee.svg",
        ] {
            assert!(names.iter().any(|x| x == n), "{n} missing from {names:?}");
        }
        let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
        assert!(md.contains("(portrait_fit_0_knee.svg)"));
        for f in &files {
            if f.extension().is_some_and(|e| e == "svg") {
                svg::tests::assert_well_formed(&std::fs::read_to_string(f).unwrap());
            }
        }
        // deterministic
        let again = write_report(&dir, "toy", &r, &o, true, true).unwrap();
        assert_eq!(files, again);
        assert_eq!(md, std::fs::read_to_string(dir.join("report.md")).unwrap());
        // without figures or trials
        let _ = std::fs::remove_dir_all(&dir);
        let files = write_report(&dir, "toy", &r, &o, false, false).unwrap();
        assert_eq!(files.len(), 2);
        let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
        assert!(!md.contains(".svg"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
