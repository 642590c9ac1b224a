//! Disturbances: an initial offset from the equilibrium and force/torque pulses at DoFs.

/// A rectangular force (or torque) pulse at a DoF: `magnitude` for `start <= t < start + duration`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pulse {
    /// DoF index.
    pub dof: usize,
    /// Force or torque (N or N m).
    pub magnitude: f64,
    /// Start time (s).
    pub start: f64,
    /// Duration (s).
    pub duration: f64,
}

impl Pulse {
    /// Value at time `t` (right-continuous at the edges).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        if t >= self.start && t < self.start + self.duration {
            self.magnitude
        } else {
            0.0
        }
    }

    /// Mean value over `[t0, t1]`.
    #[inline]
    pub fn mean(&self, t0: f64, t1: f64) -> f64 {
        let lo = t0.max(self.start);
        let hi = t1.min(self.start + self.duration);
        if hi <= lo {
            0.0
        } else {
            self.magnitude * (hi - lo) / (t1 - t0)
        }
    }
}

/// One disturbance of the set a design must survive.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Disturbance {
    /// Name for tables.
    pub name: String,
    /// Initial offset from the equilibrium state (`x(0) = x* + offset`).
    pub offset: Vec<f64>,
    /// Pulses.
    pub pulses: Vec<Pulse>,
}

impl Disturbance {
    /// Pulse edges inside `(0, horizon)`, sorted: the breakpoints of the integrator.
    pub fn breakpoints(&self, horizon: f64) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .pulses
            .iter()
            .flat_map(|p| [p.start, p.start + p.duration])
            .filter(|&t| t > 0.0 && t < horizon)
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }

    /// Adds the pulse forces at time `t` into `tau` (one entry per DoF).
    #[inline]
    pub fn add_forces(&self, t: f64, tau: &mut [f64]) {
        for p in &self.pulses {
            tau[p.dof] += p.value(t);
        }
    }

    /// Adds the pulse forces at time `t` into `tau`, one entry per DoF of `dofs` (sorted): the
    /// forcing columns of a loop prepared for those DoFs only ([`crate::sim::LoopSpec::pushed`]).
    /// A pulse at a DoF outside `dofs` is not added ([`Disturbance::unpushed`] finds it).
    #[inline]
    pub fn add_forces_on(&self, t: f64, dofs: &[usize], tau: &mut [f64]) {
        for p in &self.pulses {
            if let Ok(j) = dofs.binary_search(&p.dof) {
                tau[j] += p.value(t);
            }
        }
    }

    /// The first DoF a pulse pushes that is not in `dofs` (sorted), if any.
    pub fn unpushed(&self, dofs: &[usize]) -> Option<usize> {
        self.pulses
            .iter()
            .map(|p| p.dof)
            .find(|d| dofs.binary_search(d).is_err())
    }

    /// The DoFs some pulse of `disturbances` pushes, sorted and distinct.
    pub fn pushed_dofs<'d>(disturbances: impl IntoIterator<Item = &'d Disturbance>) -> Vec<usize> {
        let mut v: Vec<usize> = disturbances
            .into_iter()
            .flat_map(|d| d.pulses.iter().map(|p| p.dof))
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Adds the mean pulse forces over `[t0, t1]` into `tau`.
    #[inline]
    pub fn add_mean_forces(&self, t0: f64, t1: f64, tau: &mut [f64]) {
        for p in &self.pulses {
            tau[p.dof] += p.mean(t0, t1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulse_mean_is_the_overlap_fraction() {
        let p = Pulse {
            dof: 0,
            magnitude: 2.0,
            start: 0.1,
            duration: 0.2,
        };
        assert_eq!(p.mean(0.0, 0.05), 0.0);
        assert!((p.mean(0.0, 0.2) - 1.0).abs() < 1e-12);
        assert!((p.mean(0.15, 0.25) - 2.0).abs() < 1e-12);
        assert_eq!(p.value(0.31), 0.0);
        assert_eq!(p.value(0.1), 2.0);
    }
}
