//! `[[environment]]` as an outer layer around the evaluation of a candidate: the candidate is
//! evaluated in each environment by a runner on that environment's problem (its own plant,
//! the nominal controller, the same study, disturbances, trials and seeds), and the points are
//! combined into one: J is the mean over environments x disturbances x trials (every
//! environment has the same trials, so it is the mean of the environments' means), its
//! gradient the mean of theirs, feasibility and the constraints must hold in each environment
//! (the admissibility rule judges each environment's point against that environment's
//! baseline: [`super::sweep::Admissibility`]), and the linear figures are the worst over
//! environments. Portraits, fits and the reported class are the first environment's.

use super::evaluate::{DisturbanceStats, EvalPoint, StudyRunner};
use crate::control::{Controller, MarginValue, Margins};
use solvers::margins::Margin;

impl<'a> StudyRunner<'a> {
    /// Whether the problem declares environments.
    pub fn has_environments(&self) -> bool {
        !self.problem.environments.is_empty()
    }

    /// A runner per environment, in the file's order: the same study on the environment's
    /// problem, the controller designed on this runner's nominal problem.
    pub fn environment_runners(&self) -> Vec<StudyRunner<'a>> {
        let problem: &'a crate::problem::Problem = self.problem;
        problem
            .environments
            .iter()
            .map(|e| StudyRunner {
                problem: &e.problem,
                study: &e.problem.studies[self.index],
                index: self.index,
                fit: self.fit.clone(),
                cache: self.cache,
                until: self.until,
                objective: self.objective,
                nominal: self.nominal,
            })
            .collect()
    }

    /// [`StudyRunner::evaluate_many_for`] in every environment, combined per candidate (every
    /// class of every environment is formed: the rule judges each environment on its own).
    pub(super) fn evaluate_environments(
        &self,
        candidates: &[Vec<f64>],
        keep_portraits: bool,
        need: super::evaluate::Need<'_>,
    ) -> Vec<EvalPoint> {
        let need = super::evaluate::Need {
            refuse_early: None,
            ..need
        };
        let mut per_env: Vec<std::vec::IntoIter<EvalPoint>> = self
            .environment_runners()
            .iter()
            .map(|r| {
                r.evaluate_many_for(candidates, keep_portraits, need)
                    .into_iter()
            })
            .collect();
        candidates
            .iter()
            .map(|_| {
                let pts = per_env
                    .iter_mut()
                    .map(|it| it.next().expect("one point per candidate"))
                    .collect();
                self.combine(pts)
            })
            .collect()
    }

    /// The environments' points of one candidate (in environment order) as one point.
    pub fn combine(&self, mut envs: Vec<EvalPoint>) -> EvalPoint {
        for (pt, e) in envs.iter_mut().zip(&self.problem.environments) {
            pt.environment = Some(e.name.clone());
            for t in &mut pt.trials {
                t.environment = Some(e.name.clone());
            }
        }
        combine(envs)
    }

    /// The margins of the linearised loop at `p` under `c`: the worst over environments.
    /// Timed as the margins stage (`stage_margins_s`).
    pub fn margins_at(&self, p: &[f64], c: &Controller) -> Margins {
        let clock = self.cache.times();
        clock.time(crate::stage_times::StageClock::Margins, || {
            if !self.has_environments() {
                return self.adapted().margins(p, c);
            }
            let all: Vec<Margins> = self
                .environment_runners()
                .iter()
                .map(|r| r.adapted().margins(p, c))
                .collect();
            worst_margins(&all)
        })
    }
}

/// Mean of values that all exist.
fn mean_all(v: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Option<Vec<f64>> = v.collect();
    let v = v?;
    Some(v.iter().sum::<f64>() / v.len().max(1) as f64)
}

/// Pooled standard deviation of equally sized groups with the given means and deviations.
fn pooled_std(groups: &[(Option<f64>, Option<f64>)]) -> Option<f64> {
    let m = mean_all(groups.iter().map(|g| g.0))?;
    let var = mean_all(groups.iter().map(|&(mi, si)| {
        let (mi, si) = (mi?, si?);
        Some(si * si + (mi - m) * (mi - m))
    }))?;
    Some(var.sqrt())
}

/// Combines the points of one candidate in each environment (at least one).
pub fn combine(envs: Vec<EvalPoint>) -> EvalPoint {
    let first = envs.first().expect("at least one environment").clone();
    let j_mean = mean_all(envs.iter().map(|p| p.j_mean));
    let j_std = pooled_std(&envs.iter().map(|p| (p.j_mean, p.j_std)).collect::<Vec<_>>());
    let per_disturbance = (0..first.per_disturbance.len())
        .map(|d| {
            disturbance(
                &envs
                    .iter()
                    .map(|p| &p.per_disturbance[d])
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let gradient = envs
        .iter()
        .map(|p| p.gradient.clone())
        .collect::<Option<Vec<_>>>()
        .map(|gs| {
            let n = gs.len() as f64;
            (0..gs[0].len())
                .map(|i| gs.iter().map(|g| g[i]).sum::<f64>() / n)
                .collect()
        });
    EvalPoint {
        values: first.values.clone(),
        j_mean,
        j_std,
        rms_u: mean_all(envs.iter().map(|p| p.rms_u)),
        per_disturbance,
        spectral_abscissa: envs.iter().map(|p| p.spectral_abscissa).fold(
            f64::NEG_INFINITY,
            |a, b| if b.is_nan() { b } else { a.max(b) },
        ),
        feasible: envs.iter().all(|p| p.feasible),
        class: first.class,
        trials: envs.iter().flat_map(|p| p.trials.iter().cloned()).collect(),
        portraits: first.portraits.clone(),
        portrait_summaries: first.portrait_summaries.clone(),
        classification: first.classification.clone(),
        classifications: first.classifications.clone(),
        j_codesign: mean_all(envs.iter().map(|p| p.j_codesign)),
        margins: worst_margins(&envs.iter().map(|p| p.margins.clone()).collect::<Vec<_>>()),
        j_window: mean_all(envs.iter().map(|p| p.j_window)),
        j_infinite: mean_all(envs.iter().map(|p| p.j_infinite)),
        gradient,
        gradient_note: envs.iter().find_map(|p| p.gradient_note),
        dof_portraits: first.dof_portraits.clone(),
        inputs: mean_inputs(&envs),
        task_series: first.task_series.clone(),
        environments: envs,
        environment: None,
    }
}

/// Each input's effort over the environments (RMS and positive work averaged, the peak the
/// largest), where every environment has it.
fn mean_inputs(envs: &[EvalPoint]) -> Option<Vec<crate::sim::InputStats>> {
    let all: Vec<&Vec<crate::sim::InputStats>> = envs
        .iter()
        .map(|p| p.inputs.as_ref())
        .collect::<Option<_>>()?;
    let first = all.first()?;
    let n = all.len() as f64;
    Some(
        (0..first.len())
            .map(|j| crate::sim::InputStats {
                name: first[j].name.clone(),
                rms: all.iter().map(|s| s[j].rms).sum::<f64>() / n,
                peak: all.iter().map(|s| s[j].peak).fold(0.0, f64::max),
                positive_work: all
                    .iter()
                    .map(|s| s[j].positive_work)
                    .collect::<Option<Vec<f64>>>()
                    .map(|w| w.iter().sum::<f64>() / n),
            })
            .collect(),
    )
}

/// What the result reports of a candidate in each environment (`environments = [{ name, J,
/// ... }]`), judged by `adm` where given (its per-environment rules).
pub fn environment_rows(
    p: &EvalPoint,
    adm: Option<&super::sweep::Admissibility>,
) -> Vec<super::result::EnvironmentJ> {
    p.environments
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let rule = adm.and_then(|a| a.environments.get(i));
            super::result::EnvironmentJ {
                name: q.environment.clone().unwrap_or_default(),
                j: q.j_mean,
                rms_u: q.rms_u,
                class: q.class,
                feasible: q.feasible,
                admissible: rule.map(|a| a.ok(q)),
                violation: rule.and_then(|a| a.violation(q)),
            }
        })
        .collect()
}

/// One disturbance's statistics over the environments.
fn disturbance(ds: &[&DisturbanceStats]) -> DisturbanceStats {
    let mut reasons: Vec<_> = ds.iter().flat_map(|d| d.reasons.iter().cloned()).collect();
    reasons.sort_by_key(|r| r.to_string());
    reasons.dedup();
    DisturbanceStats {
        name: ds[0].name.clone(),
        j_mean: mean_all(ds.iter().map(|d| d.j_mean)),
        j_std: pooled_std(&ds.iter().map(|d| (d.j_mean, d.j_std)).collect::<Vec<_>>()),
        rms_u: mean_all(ds.iter().map(|d| d.rms_u)),
        t_settle: mean_all(ds.iter().map(|d| d.t_settle)),
        failures: ds.iter().map(|d| d.failures).sum(),
        trials: ds.iter().map(|d| d.trials).sum(),
        class: ds[0].class,
        dof_classes: ds[0].dof_classes.clone(),
        reasons,
    }
}

/// The smaller margin: undefined below any finite value, unbounded above.
fn worse(a: MarginValue, b: MarginValue) -> MarginValue {
    let rank = |m: MarginValue| match m.0 {
        Margin::Undefined => (0, 0.0),
        Margin::Finite(v) => (1, v),
        Margin::Unbounded => (2, 0.0),
    };
    let (ra, rb) = (rank(a), rank(b));
    if rb.0 < ra.0 || (rb.0 == ra.0 && rb.1 < ra.1) {
        b
    } else {
        a
    }
}

/// The worst margins of several loops, figure by figure (the channels are those of the loop
/// with the slowest decay).
pub fn worst_margins(all: &[Margins]) -> Margins {
    let slowest = all
        .iter()
        .min_by(|a, b| a.decay_rate.total_cmp(&b.decay_rate))
        .expect("at least one loop");
    let mut m = slowest.clone();
    for o in all {
        if o.decay_rate.is_nan() {
            m.decay_rate = f64::NAN;
        }
        m.gain_margin_db = worse(m.gain_margin_db, o.gain_margin_db);
        m.phase_margin_deg = worse(m.phase_margin_deg, o.phase_margin_deg);
        m.delay_margin_s = worse(m.delay_margin_s, o.delay_margin_s);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pooled_std_of_equal_groups_is_the_std_of_their_union() {
        let a = [1.0, 2.0, 4.0];
        let b = [3.0, 7.0, 8.0];
        let ms = |v: &[f64]| super::super::evaluate::mean_std(v.iter().copied());
        let (ma, sa) = ms(&a);
        let (mb, sb) = ms(&b);
        let all: Vec<f64> = a.iter().chain(&b).copied().collect();
        let (m, s) = ms(&all);
        let p = pooled_std(&[(Some(ma), Some(sa)), (Some(mb), Some(sb))]).unwrap();
        assert!((p - s).abs() < 1e-14 * s, "{p} vs {s}");
        assert!((mean_all([Some(ma), Some(mb)].into_iter()).unwrap() - m).abs() < 1e-14);
        assert_eq!(mean_all([Some(1.0), None].into_iter()), None);
    }

    #[test]
    fn the_worst_margin_is_the_smallest_with_undefined_lowest() {
        let f = |v| MarginValue(Margin::Finite(v));
        let u = MarginValue(Margin::Undefined);
        let inf = MarginValue(Margin::Unbounded);
        assert_eq!(worse(f(3.0), f(2.0)), f(2.0));
        assert_eq!(worse(inf, f(2.0)), f(2.0));
        assert_eq!(worse(f(2.0), u), u);
        assert_eq!(worse(inf, inf), inf);
    }
}
