//! The problem file format: serde structs mirroring the TOML, kept apart from the working model
//! (`super::model`). Every table denies unknown keys. Units: SI throughout (s, m, rad, kg, N,
//! N m); rates in Hz.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use toml::Spanned;

/// A matrix as rows, a flat list (meaning a diagonal, or a column/row vector where the context
/// says so), or a scalar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MatrixSpec {
    /// A scalar (a 1x1 matrix, or `s I` where a square matrix is expected).
    Scalar(f64),
    /// A flat list.
    Flat(Vec<f64>),
    /// Rows.
    Rows(Vec<Vec<f64>>),
}

/// The whole problem file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemSpec {
    /// Problem name (default: the file stem).
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// Problem seed: every trial's noise derives from (seed, disturbance, trial).
    pub seed: Option<Spanned<i64>>,
    /// The plant: read by kind in a second pass ([`super::plants::parse_plant`]), which
    /// checks its keys; here only its presence.
    pub plant: Spanned<toml::Table>,
    /// The controller.
    pub controller: ControllerSpec,
    /// Simulation settings.
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// Feasibility limits: state name -> `[lo, hi]` or `L` (meaning `[-L, L]`).
    #[serde(default)]
    pub limits: BTreeMap<String, Spanned<MatrixSpec>>,
    /// The disturbance set.
    #[serde(default, rename = "disturbance")]
    pub disturbances: Vec<DisturbanceSpec>,
    /// Sensor noise per state name.
    #[serde(default)]
    pub noise: BTreeMap<String, NoiseSpec>,
    /// Trials per disturbance.
    #[serde(default)]
    pub trials: TrialsSpec,
    /// The cost J of eq (6).
    #[serde(default)]
    pub cost: CostSpec,
    /// Template fitting settings.
    #[serde(default)]
    pub fit: Option<Spanned<crate::fit::FitSettings>>,
    /// Studies: one adapted DoF each.
    #[serde(default, rename = "study")]
    pub studies: Vec<StudySpec>,
    /// Report settings.
    #[serde(default)]
    pub report: ReportSpec,
    /// Batch expansion into variants.
    #[serde(default)]
    pub batch: Option<BatchSpec>,
    /// Extra component library file (TOML), relative to this file.
    pub components: Option<Spanned<String>>,
    /// Admissibility constraints for every study (margins, decay rate, limits).
    #[serde(default)]
    pub constraints: super::constraints::ConstraintsSpec,
    /// Try components at DoFs and rank the designs.
    pub explore: Option<ExploreSpec>,
    /// The motion the robot is asked to make (references for joints or states).
    pub task: Option<super::task::TaskSpec>,
    /// Environments every trial runs in (`[[environment]]`).
    #[serde(default, rename = "environment")]
    pub environments: Vec<super::environment::EnvironmentSpec>,
}

/// Controller kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// LQR designed from the plant's linearisation.
    Lqr,
    /// Given state-feedback gains.
    Gains,
    /// PD (PID with `ki`) on the actuated joints.
    Pd,
    /// Computed torque on the nominal model.
    ComputedTorque,
}

/// `[controller]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// `lqr`, `gains`, `pd` or `computed_torque`.
    pub kind: Spanned<ControllerKind>,
    /// LQR state weight (a flat list means the diagonal).
    pub q: Option<Spanned<MatrixSpec>>,
    /// LQR input weight.
    pub r: Option<Spanned<MatrixSpec>>,
    /// Given gain K (`m x n`; a flat list for one input).
    pub k: Option<Spanned<MatrixSpec>>,
    /// Input limit(s) `|u| <= s`.
    pub saturation: Option<Spanned<MatrixSpec>>,
    /// Sample rate (Hz) of a sampled-data implementation (zero-order hold).
    pub sample_rate: Option<Spanned<f64>>,
    /// With a sample rate: design by the discrete Riccati equation (`true`) or the continuous
    /// one (`false`, default).
    pub discrete: Option<bool>,
    /// `pd`, `computed_torque`: proportional gain per input (a scalar for all).
    pub kp: Option<Spanned<MatrixSpec>>,
    /// `pd`, `computed_torque`: derivative gain per input.
    pub kd: Option<Spanned<MatrixSpec>>,
    /// `pd`: integral gain per input (a PID).
    pub ki: Option<Spanned<MatrixSpec>>,
    /// `lqr`, `gains`, `pd`: `none`, `gravity` (default) or `inverse_dynamics`.
    pub feedforward: Option<Spanned<crate::control::Feedforward>>,
}

/// `[simulation]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Final time (s), default 4.
    pub horizon: Option<Spanned<f64>>,
    /// Output step (s), default 0.002.
    pub dt: Option<Spanned<f64>>,
    /// `auto`, `exact`, `dopri5` or `rk4`.
    pub method: Option<crate::sim::Method>,
    /// Dormand-Prince relative tolerance (default 1e-8).
    pub rtol: Option<Spanned<f64>>,
    /// Dormand-Prince absolute tolerance (default 1e-10).
    pub atol: Option<Spanned<f64>>,
    /// RK4 sub-steps per output step (default 1).
    pub substeps: Option<Spanned<i64>>,
    /// Divergence threshold on |x_i| (default 1e6).
    pub divergence: Option<Spanned<f64>>,
}

/// `[[disturbance]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// Name for tables.
    pub name: Option<String>,
    /// Initial offsets from the equilibrium: state name -> value.
    #[serde(default)]
    pub initial: BTreeMap<String, Spanned<f64>>,
    /// Force/torque pulses.
    #[serde(default, rename = "pulse")]
    pub pulses: Vec<PulseSpec>,
    /// Trials for this disturbance (default `[trials] count`).
    pub trials: Option<Spanned<i64>>,
}

/// A pulse.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PulseSpec {
    /// DoF name.
    pub dof: Spanned<String>,
    /// Force or torque (N or N m).
    pub magnitude: Spanned<f64>,
    /// Start (s).
    pub start: Spanned<f64>,
    /// Duration (s).
    pub duration: Spanned<f64>,
}

/// Noise of one state.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Gaussian standard deviation (state units).
    pub std: Option<Spanned<f64>>,
    /// Encoder counts per revolution (angles).
    pub counts_per_rev: Option<Spanned<i64>>,
    /// Quantisation step (state units).
    pub resolution: Option<Spanned<f64>>,
}

/// `[trials]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialsSpec {
    /// Trials per disturbance (default 1).
    pub count: Option<Spanned<i64>>,
}

/// `[cost]`: `J = int (e^T Gamma e + u^T gamma u) dt + eta t_settle` (eq 6).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostSpec {
    /// Gamma (flat list = diagonal; default identity).
    pub state_weight: Option<Spanned<MatrixSpec>>,
    /// gamma (default 1).
    pub input_weight: Option<Spanned<MatrixSpec>>,
    /// eta (default 0).
    pub settle_weight: Option<Spanned<f64>>,
    /// Settling definition.
    pub settle: Option<SettleSpec>,
    /// Reference state x* (default: the equilibrium).
    pub reference: Option<Spanned<Vec<f64>>>,
    /// `"simulation"` (the window, default) or `"infinite"` (the window plus the tail).
    pub horizon: Option<Spanned<crate::cost::Horizon>>,
}

/// When a trial counts as settled.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleSpec {
    /// States that must stay inside the band (default: the studied DoF's position).
    pub states: Option<Spanned<Vec<String>>>,
    /// Band half-width.
    pub band: Spanned<f64>,
    /// `true`: the band is a fraction of each state's peak |error|; `false`: absolute.
    pub relative: Option<bool>,
}

/// `[[study]]`: adapt one DoF.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// DoF name.
    pub dof: Spanned<String>,
    /// Component from the library (e.g. `torsional_spring`).
    pub component: Option<Spanned<String>>,
    /// Matrix adaptation `A + p M` (state-space plants): `{ kind = "matrix", m = [[...]] }`.
    pub adaptation: Option<AdaptationSpec>,
    /// The tuned parameter.
    pub parameter: Option<ParameterSpec>,
    /// Several tuned parameters (joint search).
    pub parameters: Option<Vec<ParameterSpec>>,
    /// Component parameters held fixed.
    #[serde(default)]
    pub fixed: BTreeMap<String, Spanned<f64>>,
    /// Search settings.
    #[serde(default)]
    pub search: SearchSpec,
    /// Also re-design the LQR at each candidate and report its J (co-design report).
    pub codesign: Option<bool>,
    /// What the search minimises: J with the fixed controller (`"fixed"`, default) or with the
    /// LQR re-designed at every candidate (`"codesign"`, nested co-design).
    pub objective: Option<Spanned<Objective>>,
    /// Constraints of this study (over the problem's `[constraints]`, key by key).
    pub constraints: Option<super::constraints::ConstraintsSpec>,
    /// Steps 1-2 from recordings: the baseline class (step 3's ranking, step 5's reference)
    /// read from these files instead of the model's simulated baseline.
    pub baseline: Option<Spanned<RecordedBaselineSpec>>,
}

/// `[[study]] baseline = { files = [...], ... }`: recordings of the DoF under the existing
/// controller; the keys are `codesign fit`'s flags.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedBaselineSpec {
    /// Recordings (relative to the problem file): delimited text, MATLAB v5, ROS 2 bags.
    pub files: Spanned<Vec<Spanned<String>>>,
    /// Time column or variable (name or 1-based index).
    pub time: Option<Spanned<String>>,
    /// Position column or variable.
    pub q: Option<Spanned<String>>,
    /// Velocity column or variable (default: `qdot` if present, else position-only fits).
    pub qdot: Option<Spanned<String>>,
    /// ROS 2 bags: the JointState topic.
    pub topic: Option<String>,
    /// ROS 2 bags: the joint.
    pub joint: Option<String>,
    /// `"auto"` (default: degrees when the unit or name says so), `"degrees"` or `"radians"`.
    pub unit: Option<Spanned<String>>,
    /// Remove wraps at +-pi (+-180 degrees).
    pub unwrap: Option<bool>,
    /// Subtracted equilibrium: a number in the file's unit, or `"auto"`.
    pub equilibrium: Option<Spanned<toml::Value>>,
    /// Fit from this many seconds after each record's start.
    pub from: Option<Spanned<f64>>,
    /// Use each record up to this many seconds after its start.
    pub to: Option<Spanned<f64>>,
    /// Fit from the sample of peak |velocity| (the paper's rule for experiments).
    pub from_peak_velocity: Option<bool>,
}

/// What a study's search minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Mean J with the controller held fixed (the paper's setting).
    #[default]
    Fixed,
    /// Mean J with the LQR re-designed on the adapted plant at every candidate.
    Codesign,
}

/// A matrix adaptation.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptationSpec {
    /// Only `matrix`.
    pub kind: Spanned<String>,
    /// The matrix M_j of eq (2).
    pub m: Spanned<MatrixSpec>,
}

/// A tuned parameter.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Parameter name (`k` for a matrix adaptation).
    pub name: Spanned<String>,
    /// Grid of the sweep.
    pub grid: Option<Spanned<Vec<f64>>>,
    /// Bounds of the continuous search.
    pub bounds: Option<Spanned<Vec<f64>>>,
}

/// Search settings.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SearchSpec {
    /// `grid` (sweep only) or `continuous` (sweep, then the constrained search; default).
    pub method: Option<Spanned<String>>,
    /// Tolerance on the parameter (default 1e-3 of the bounds' width).
    pub tol: Option<Spanned<f64>>,
    /// Evaluation budget of the continuous search (default 40).
    pub max_evals: Option<Spanned<i64>>,
    /// The global phase over the whole box of the bounds (default `true`; `false`: the
    /// search brackets around the best grid point only).
    pub global: Option<Spanned<bool>>,
    /// Points of the global phase's space-filling sample (default 16 per parameter, rounded up
    /// to a power of two).
    pub samples: Option<Spanned<i64>>,
}

/// `[report]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportSpec {
    /// Write SVG figures (default true).
    pub figures: Option<bool>,
    /// Write the per-trial CSV (default true).
    pub per_trial_csv: Option<bool>,
}

/// `[batch]`: expand into variants.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatchSpec {
    /// `grid` (Cartesian product, default) or `list` (zip).
    pub mode: Option<Spanned<String>>,
    /// Dotted key path -> values.
    pub vary: BTreeMap<String, Spanned<Vec<toml::Value>>>,
}

/// `[explore]`: try components at DoFs and rank the designs (step 3 answered by the tool).
/// `dofs` and `components` are read as raw values (a word or a list) and checked by
/// `build_explore` (in the private `problem::explore` module).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExploreSpec {
    /// `"all"` (default) or a list of DoF names.
    pub dofs: Option<Spanned<toml::Value>>,
    /// `"suggested"` (default: the library's ranking for each DoF's baseline class) or a list
    /// of component names.
    pub components: Option<Spanned<toml::Value>>,
    /// Suggestions tried per DoF with `components = "suggested"` (default 3).
    pub top: Option<Spanned<i64>>,
    /// Grid points per tuned parameter, evenly spaced across its bounds (default 7).
    pub grid: Option<Spanned<i64>>,
    /// Search settings, as a study's.
    #[serde(default)]
    pub search: SearchSpec,
    /// What each pair's search minimises, as a study's `objective`.
    pub objective: Option<Spanned<Objective>>,
    /// Constraints of every pair (over the problem's `[constraints]`, key by key).
    pub constraints: Option<super::constraints::ConstraintsSpec>,
    /// Per component, per parameter: search bounds `[lo, hi]` inside the library's.
    #[serde(default)]
    pub bounds: Overrides<Vec<f64>>,
    /// Per component, per parameter: a value held fixed instead of tuned (a number, or
    /// `"operating_point"`: at each DoF, that DoF's operating-point position).
    #[serde(default)]
    pub fixed: Overrides<FixedSpec>,
}

/// A value `[explore] fixed` holds: a number, or a word (only `"operating_point"` is one:
/// each explored DoF's own operating-point position, e.g. a spring preloaded at the pose
/// every joint holds).
#[derive(Debug, Clone, PartialEq)]
pub enum FixedSpec {
    /// A number.
    Value(f64),
    /// A string, checked when `[explore]` is built.
    Word(String),
}

impl<'de> Deserialize<'de> for FixedSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = FixedSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or \"operating_point\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<FixedSpec, E> {
                Ok(FixedSpec::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<FixedSpec, E> {
                Ok(FixedSpec::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<FixedSpec, E> {
                Ok(FixedSpec::Value(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<FixedSpec, E> {
                Ok(FixedSpec::Word(v.to_owned()))
            }
        }
        d.deserialize_any(V)
    }
}

/// Per component name, per parameter name: a located value.
pub type Overrides<T> = BTreeMap<String, Spanned<BTreeMap<String, Spanned<T>>>>;
