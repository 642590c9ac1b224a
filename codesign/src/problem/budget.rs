//! The memory a run will hold, checked at load: every trial keeps its trajectory (`samples x
//! (states + inputs)` numbers), and the simulations of every candidate stay in memory for the
//! run (the cache). A file whose trials could not fit is an error naming the keys that size it,
//! not an allocation failure minutes later.

use super::error::{ProblemError, Source};
use super::model::StudyDef;
use crate::plant::Plant;
use crate::sim::{Disturbance, SimSettings};

/// Most numbers in the trials of one candidate (all disturbances): 2^27, 1 GiB.
pub const MAX_CANDIDATE_VALUES: usize = 1 << 27;
/// Most numbers in the trials of every candidate a run may simulate (each study's baseline,
/// grid and search budget): 2^30, 8 GiB.
pub const MAX_RUN_VALUES: usize = 1 << 30;

/// Numbers in the trials of one candidate.
pub fn candidate_values(
    sim: &SimSettings,
    disturbances: &[(Disturbance, usize)],
    plant: &Plant,
) -> usize {
    let trials: usize = disturbances
        .iter()
        .fold(0usize, |n, (_, t)| n.saturating_add(*t));
    trials
        .saturating_mul(sim.n_samples())
        .saturating_mul(plant.nx() + plant.nu())
}

/// Candidates the studies may simulate at most: per study its baseline, its grid points and,
/// with the continuous search, its evaluation budget (and with the global phase its sample) (the pairs of an `[explore]` table are not
/// counted: each pair's candidates are bounded by `explore.grid` and `explore.max_evals`).
pub fn candidates(studies: &[StudyDef]) -> usize {
    studies.iter().fold(0usize, |n, st| {
        let grid = st
            .params
            .iter()
            .fold(1usize, |g, p| g.saturating_mul(p.grid.len()));
        let search = match (st.search.continuous, st.search.global) {
            (false, _) => 0,
            (true, false) => st.search.max_evals,
            (true, true) => st.search.max_evals.saturating_add(st.search.samples),
        };
        n.saturating_add(1)
            .saturating_add(grid)
            .saturating_add(search)
    })
}

/// Checks both budgets ([`MAX_CANDIDATE_VALUES`], [`MAX_RUN_VALUES`]).
pub fn check(
    src: &Source<'_>,
    sim: &SimSettings,
    disturbances: &[(Disturbance, usize)],
    plant: &Plant,
    studies: &[StudyDef],
) -> Result<(), ProblemError> {
    let trials: usize = disturbances.iter().map(|(_, t)| *t).sum();
    let per = candidate_values(sim, disturbances, plant);
    let size = format!(
        "{trials} trials x {} samples (simulation.horizon / simulation.dt + 1) x {} states and \
         inputs = {per} numbers",
        sim.n_samples(),
        plant.nx() + plant.nu()
    );
    if per > MAX_CANDIDATE_VALUES {
        return Err(src.key(
            "trials",
            format!(
                "{size} per candidate: at most {MAX_CANDIDATE_VALUES} (1 GiB) are supported; \
                 lower trials.count or simulation.horizon, or raise simulation.dt"
            ),
        ));
    }
    let n = candidates(studies);
    let total = per.saturating_mul(n);
    if total > MAX_RUN_VALUES {
        return Err(src.key(
            "study",
            format!(
                "{size} per candidate, for up to {n} candidates (baselines, grid points, search \
                 evaluations) = {total}: at most {MAX_RUN_VALUES} (8 GiB) are supported; use \
                 coarser grids, a smaller study.search.max_evals or samples, or fewer or shorter trials"
            ),
        ));
    }
    Ok(())
}
