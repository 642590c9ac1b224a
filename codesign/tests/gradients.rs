//! Exact J and its gradients (issue 22), checked against references with known answers:
//!
//! - linear loops (the paper study, `horizon = "infinite"`, `settle_weight = 0`): every stable
//!   row's J equals x0' P x0 of scipy's Lyapunov/Stein solution to 1e-8 relative, at dt = 0.01
//!   and 0.05 and with a 50 Hz zero-order-hold controller, and the tool's gradient equals the
//!   central differences of those closed forms (`tests/reference/exact_cost.py`) to 1e-5
//!   relative, for the fixed gain and co-design (continuous, CARE held at 50 Hz, DARE at 50 Hz);
//! - nonlinear loops (the cart-pole: no noise, no saturation, no Coulomb friction, Dormand-Prince
//!   at rtol 1e-10, or RK4 for a sampled controller): the forward-sensitivity gradient equals the
//!   tool's own central differences of J to 1e-4 relative, for a built-in law, an expression law
//!   and a table law, fixed gain and co-design, with and without the infinite-horizon tail.

use std::path::PathBuf;

use codesign::cache::SimCache;
use codesign::problem::{Objective, Problem, Source};
use codesign::study::evaluate::StudyRunner;
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn load(text: &str) -> Problem {
    let src = Source {
        name: "test.toml",
        text,
    };
    Problem::from_source(&src, "test", Some(&root().join("problems")))
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn reference() -> Value {
    let text = std::fs::read_to_string(root().join("tests/reference/exact_cost.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The paper study with eta = 0 (the infinite horizon is already the shipped one), `dt` and
/// the controller lines `extra` added.
fn paper(dt: f64, extra: &str) -> Problem {
    let text = std::fs::read_to_string(root().join("problems/paper-simulation.toml")).unwrap();
    let text = text
        .replace(
            "settle_weight = 1.0          # eta (see above)",
            "settle_weight = 0.0",
        )
        .replace(
            "dt = 0.01                    # s, output grid (2,001 samples)",
            &format!("dt = {dt}"),
        )
        .replace(
            "r = [[0.1]]                  # R = 0.1 (see above)",
            &format!("r = [[0.1]]\n{extra}"),
        );
    assert!(text.contains("settle_weight = 0.0") && text.contains(&format!("dt = {dt}")));
    load(&text)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Every reference row of `case`: J to `j_tol` and dJ/dk to 1e-5 relative.
fn check_paper(prob: &Problem, objective: Objective, case: &str, j_tol: f64) {
    let refs = reference();
    let cache = SimCache::new(None);
    let mut r = StudyRunner::new(prob, 0, &cache);
    r.objective = objective;
    let rows = refs[case].as_object().unwrap();
    assert_eq!(rows.len(), 6);
    for (k, want) in rows {
        let k: f64 = k.parse().unwrap();
        let t0 = std::time::Instant::now();
        let pt = r.evaluate(&[k], false);
        let took = t0.elapsed();
        let j = pt.j_mean.unwrap_or_else(|| panic!("{case} k = {k}: no J"));
        let wj = want["J"].as_f64().unwrap();
        assert!(
            rel(j, wj) <= j_tol,
            "{case} k = {k}: J = {j}, reference {wj} ({:.2e})",
            rel(j, wj)
        );
        let g = pt
            .gradient
            .as_ref()
            .unwrap_or_else(|| panic!("{case} k = {k}: no gradient"))[0];
        let wg = want["dJ_dk"].as_f64().unwrap();
        eprintln!(
            "{case} k = {k}: J {:.1e}, dJ/dk {:.1e} (evaluation with its gradient {took:?})",
            rel(j, wj),
            rel(g, wg)
        );
        assert!(
            rel(g, wg) <= 1e-5,
            "{case} k = {k}: dJ/dk = {g}, reference {wg} ({:.2e})",
            rel(g, wg)
        );
        assert_eq!(pt.gradient_note, None, "eta = 0: nothing left out");
    }
}

#[test]
fn linear_j_is_x0_p_x0_and_its_gradient_the_closed_forms_at_dt_0_01_and_0_05() {
    for dt in [0.01, 0.05] {
        let prob = paper(dt, "");
        check_paper(&prob, Objective::Fixed, "continuous", 1e-8);
        check_paper(&prob, Objective::Codesign, "codesign_continuous", 1e-8);
    }
}

#[test]
fn a_50_hz_zero_order_hold_gives_the_exact_sampled_data_cost_and_gradient() {
    let prob = paper(0.01, "sample_rate = 50.0");
    check_paper(&prob, Objective::Fixed, "sampled_50hz", 1e-8);
    check_paper(&prob, Objective::Codesign, "codesign_sampled_50hz", 1e-8);
    let prob = paper(0.01, "sample_rate = 50.0\ndiscrete = true");
    check_paper(
        &prob,
        Objective::Codesign,
        "codesign_sampled_50hz_dare",
        1e-8,
    );
}

#[test]
fn the_settling_term_is_left_out_of_the_gradient_and_said_so() {
    let text = std::fs::read_to_string(root().join("problems/paper-simulation.toml")).unwrap();
    let prob = load(&text);
    let cache = SimCache::new(None);
    let r = StudyRunner::new(&prob, 0, &cache);
    let pt = r.evaluate(&[6.0], false);
    let want = reference()["continuous"]["6.0"]["dJ_dk"].as_f64().unwrap();
    assert!(rel(pt.gradient.unwrap()[0], want) <= 1e-5);
    assert_eq!(
        pt.gradient_note,
        Some(codesign::study::gradient::GradientNote::WithoutSettlingTerm)
    );
}

/// A smooth nonlinear cart-pole (no Coulomb friction, noise or saturation) with `controller`,
/// `[simulation]` lines `sim`, `[cost]` lines `cost` and one `[[study]]` `study`.
fn cart_pole(controller: &str, sim: &str, cost: &str, study: &str) -> Problem {
    // the linearised tail needs the trial to end near the equilibrium
    let horizon = if cost.contains("infinite") { 12.0 } else { 3.0 };
    load(&format!(
        r#"name = "cart-pole-gradient"
seed = 5
components = "libraries/pivot-laws.toml"

[plant]
kind = "cart_pole"
cart_coulomb = 0.0
pivot_coulomb = 0.0

[controller]
{controller}

[simulation]
horizon = {horizon}
dt = 0.005
{sim}

[[disturbance]]
name = "theta0"
initial = {{ theta = 0.25 }}

[[disturbance]]
name = "push"
pulse = [{{ dof = "cart", magnitude = 4.0, start = 0.3, duration = 0.2 }}]

[cost]
state_weight = [1.0, 0.5, 4.0, 0.2]
input_weight = 0.3
settle_weight = 0.0
settle = {{ states = ["theta"], band = 0.02, relative = true }}
{cost}

[[study]]
dof = "pendulum"
{study}
"#
    ))
}

const LQR: &str = "kind = \"lqr\"\nq = [1.0, 1.0, 1.0, 1.0]\nr = [[0.1]]";
const DOPRI: &str = "method = \"dopri5\"\nrtol = 1e-10\natol = 1e-12";

/// The sensitivity gradient at `p` against central differences of the tool's J (step `h`).
fn check_nonlinear(what: &str, prob: &Problem, objective: Objective, p: f64, h: f64) {
    let cache = SimCache::new(None);
    let mut r = StudyRunner::new(prob, 0, &cache);
    r.objective = objective;
    let j = |v: f64| {
        let pt = r.evaluate(&[v], false);
        let failures: Vec<_> = pt.trials.iter().map(|t| &t.failure).collect();
        pt.j_mean
            .unwrap_or_else(|| panic!("{what}: no J at {v}: {failures:?}"))
    };
    let fd = (j(p + h) - j(p - h)) / (2.0 * h);
    let t0 = std::time::Instant::now();
    let mut pt = r.evaluate(&[p], false);
    let t1 = std::time::Instant::now();
    assert!(pt.gradient.is_none(), "{what}: formed on request only");
    r.complete_gradient(&mut pt);
    eprintln!(
        "{what}: evaluation {:?}, gradient {:?}",
        t1 - t0,
        t1.elapsed()
    );
    let g = pt.gradient.unwrap_or_else(|| panic!("{what}: no gradient"))[0];
    eprintln!(
        "{what}: dJ/dp = {g:.10e}, central {fd:.10e}, {:.1e}",
        rel(g, fd)
    );
    assert!(
        rel(g, fd) <= 1e-4,
        "{what}: dJ/dp = {g}, central difference {fd} ({:.2e})",
        rel(g, fd)
    );
    assert!(
        fd.abs() > 1e-3,
        "{what}: a test that can fail (dJ/dp = {fd})"
    );
}

#[test]
fn nonlinear_gradients_match_central_differences_for_a_built_in_law() {
    let study = "component = \"torsional_spring\"\nparameter = { name = \"k\", grid = [0.0, 1.0, 2.0], bounds = [0.0, 3.0] }";
    let prob = cart_pole(LQR, DOPRI, "", study);
    check_nonlinear(
        "torsional spring, fixed",
        &prob,
        Objective::Fixed,
        1.2,
        1e-3,
    );
    check_nonlinear(
        "torsional spring, co-design",
        &prob,
        Objective::Codesign,
        1.2,
        1e-3,
    );
    let prob = cart_pole(LQR, DOPRI, "horizon = \"infinite\"", study);
    check_nonlinear(
        "torsional spring, infinite",
        &prob,
        Objective::Fixed,
        1.2,
        1e-3,
    );
    check_nonlinear(
        "torsional spring, infinite co-design",
        &prob,
        Objective::Codesign,
        0.7,
        1e-3,
    );
}

#[test]
fn nonlinear_gradients_match_central_differences_for_expression_and_table_laws() {
    let flexure = "component = \"softening_flexure\"\nparameter = { name = \"k\", grid = [0.0, 1.0, 2.0], bounds = [0.0, 5.0] }";
    let prob = cart_pole(LQR, DOPRI, "", flexure);
    check_nonlinear("flexure expression", &prob, Objective::Fixed, 1.5, 1e-3);
    let pack = "component = \"measured_spring_pack\"\nparameter = { name = \"springs\", grid = [0.0, 1.0, 2.0], bounds = [0.0, 4.0] }";
    let prob = cart_pole(LQR, DOPRI, "", pack);
    check_nonlinear("spring pack table", &prob, Objective::Fixed, 1.5, 1e-3);
}

#[test]
fn sampled_nonlinear_gradients_match_central_differences_of_rk4() {
    let gains = "kind = \"gains\"\nk = [-10.0, -30.0, 100.0, 25.0]\nsample_rate = 100.0";
    let study = "component = \"visco_elastic_rotational\"\nfixed = { c = 0.1 }\nparameter = { name = \"k\", grid = [0.0, 1.0, 2.0], bounds = [0.0, 2.5] }";
    let prob = cart_pole(gains, "substeps = 2", "", study);
    check_nonlinear("sampled gains", &prob, Objective::Fixed, 0.8, 1e-3);
    let prob = cart_pole(
        &format!("{LQR}\nsample_rate = 100.0"),
        "substeps = 2",
        "horizon = \"infinite\"",
        study,
    );
    check_nonlinear(
        "sampled lqr, co-design",
        &prob,
        Objective::Codesign,
        0.8,
        1e-3,
    );
}
