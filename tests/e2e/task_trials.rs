//! Trials along tasks through the real binary, against references with known answers: the
//! resonance spring of a swinging one-link leg (the least-squares spring of the torque the
//! reference needs), a mass-spring tracking a sine under PD without feed-forward (J from an
//! independent RK4 integration of the error dynamics), computed torque and inverse-dynamics
//! feed-forward tracking the nominal model with no error from a start on the reference,
//! `work_weight` adding the positive work, and identical results for `--jobs 1` and 2.

use serde_json::Value;

use super::common::{run, stderr, temp_dir};

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// Runs a problem and returns its result document.
fn result(dir: &std::path::Path, name: &str, text: &str, extra: &[&str]) -> Value {
    let f = write(dir, &format!("{name}.toml"), text);
    let out = dir.join(format!("out-{name}"));
    let mut args = vec!["run", f.as_str(), "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap()
}

/// A one-link leg: a point-ish mass `m` (inertia `i_c` about its centre) at `l` below a
/// revolute joint with viscous damping `b`, hanging at q = 0.
fn leg_urdf(m: f64, l: f64, i_c: f64, b: f64) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="leg">
  <link name="base"/>
  <link name="shank">
    <inertial>
      <origin xyz="0 0 -{l}" rpy="0 0 0"/>
      <mass value="{m}"/>
      <inertia ixx="{i_c}" ixy="0" ixz="0" iyy="{i_c}" iyz="0" izz="{i_c}"/>
    </inertial>
  </link>
  <joint name="hip" type="revolute">
    <parent link="base"/>
    <child link="shank"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1000.0" velocity="50.0"/>
    <dynamics damping="{b}"/>
  </joint>
</robot>
"#
    )
}

/// The mean of `f(t)` over `[0, T]` (Simpson's rule, 20 000 intervals).
fn mean(t_end: f64, f: impl Fn(f64) -> f64) -> f64 {
    let n = 20_000;
    let h = t_end / n as f64;
    let mut s = f(0.0) + f(t_end);
    for k in 1..n {
        s += if k % 2 == 1 { 4.0 } else { 2.0 } * f(k as f64 * h);
    }
    s * h / 3.0 / t_end
}

#[test]
fn a_swinging_leg_finds_its_resonance_spring() {
    let dir = temp_dir("task_leg");
    // (m, l, b, A, f): three periods in each horizon
    let cases = [
        (1.0, 0.5, 0.1, 0.3, 1.2),
        (2.0, 0.3, 0.3, 0.5, 1.5),
        (0.5, 0.4, 0.05, 0.2, 2.0),
    ];
    for (ci, &(m, l, b, a, f)) in cases.iter().enumerate() {
        let g = 9.81;
        let i_c = 0.01 * m;
        let inertia = i_c + m * l * l;
        let w = 2.0 * std::f64::consts::PI * f;
        let horizon = 3.0 / f;
        let urdf = write(&dir, &format!("leg{ci}.urdf"), &leg_urdf(m, l, i_c, b));
        let q = |t: f64| a * (w * t).sin();
        // the least-squares spring of the needed torque I qdd + b qd + m g l sin q
        let k_star = inertia * w * w
            - m * g * l * mean(horizon, |t| q(t) * q(t).sin()) / mean(horizon, |t| q(t) * q(t));
        let needed =
            |t: f64| -inertia * w * w * q(t) + b * a * w * (w * t).cos() + m * g * l * q(t).sin();
        let rms_needed = mean(horizon, |t| needed(t).powi(2)).sqrt();
        let text = format!(
            "[plant]\nkind = \"urdf\"\nfile = \"{urdf}\"\n\n[controller]\nkind = \"pd\"\nkp = 3000.0\nkd = 110.0\nfeedforward = \"inverse_dynamics\"\n\n[simulation]\nhorizon = {horizon}\ndt = 0.001\n\n[task]\nreference = {{ hip = \"{a}*sin({w}*t)\" }}\n\n[cost]\nstate_weight = [0.0, 0.0]\ninput_weight = 1.0\n\n[[study]]\ndof = \"hip\"\ncomponent = \"torsional_spring\"\nparameters = [{{ name = \"k\", grid = [0.0, {g1}, {g2}], bounds = [0.0, {g3}] }}]\n",
            g1 = 0.5 * k_star.round(),
            g2 = 1.5 * k_star.round(),
            g3 = 2.5 * k_star.round(),
        );
        let r = result(&dir, &format!("leg{ci}"), &text, &[]);
        let s = &r["studies"][0];
        let k = s["optimum"]["values"][0].as_f64().unwrap();
        assert!(
            (k - k_star).abs() < 0.03 * k_star,
            "case {ci}: k {k} vs {k_star}"
        );
        let rms_opt = s["optimum"]["inputs"][0]["rms"].as_f64().unwrap();
        let rms_damping = b * a * w / 2f64.sqrt();
        assert!(
            (rms_opt - rms_damping).abs() < 0.1 * rms_damping,
            "case {ci}: RMS at the optimum {rms_opt} vs {rms_damping}"
        );
        let rms_base = s["baseline"]["inputs"][0]["rms"].as_f64().unwrap();
        assert!(
            (rms_base - rms_needed).abs() < 0.05 * rms_needed,
            "case {ci}: baseline RMS {rms_base} vs {rms_needed}"
        );
        assert_eq!(s["baseline"]["task_class"], "centre", "case {ci}");
        assert_eq!(s["suggestions"][0]["component"], "torsional_spring");
        assert_eq!(s["optimum"]["gradient_note"], "tracking_law");
        // positive work at the baseline: the motor's share of the needed power
        let pw = s["baseline"]["inputs"][0]["positive_work"]
            .as_f64()
            .unwrap();
        let qd = |t: f64| a * w * (w * t).cos();
        let pw_ref = horizon * mean(horizon, |t| (needed(t) * qd(t)).max(0.0));
        assert!(
            (pw - pw_ref).abs() < 0.02 * pw_ref,
            "case {ci}: work {pw} vs {pw_ref}"
        );
    }
}

/// One RK4 step of `x' = f(t, x)`.
fn rk4(f: &impl Fn(f64, [f64; 3]) -> [f64; 3], t: f64, x: [f64; 3], h: f64) -> [f64; 3] {
    let add =
        |a: [f64; 3], b: [f64; 3], s: f64| [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]];
    let k1 = f(t, x);
    let k2 = f(t + h / 2.0, add(x, k1, h / 2.0));
    let k3 = f(t + h / 2.0, add(x, k2, h / 2.0));
    let k4 = f(t + h, add(x, k3, h));
    let mut o = x;
    for i in 0..3 {
        o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    o
}

#[test]
fn a_mass_spring_tracking_a_sine_has_the_cost_an_independent_integrator_gives() {
    // m q'' + c q' + k q = u, u = kp (r - q) + kd (r' - q'), r = A sin(w t), PD without
    // feed-forward: J = int (gx e^2 + gv e'^2 + gu u^2) dt with e = q - r, e' = q' - r'
    let (m, c, k, kp, kd) = (2.0, 0.5, 8.0, 40.0, 6.0);
    let (a, w) = (0.2, 3.0);
    let (gx, gv, gu) = (10.0, 1.0, 0.1);
    let horizon = 4.0;
    let text = format!(
        "[plant]\nkind = \"mechanical\"\ndofs = [\"x\"]\nmass = [{m}]\ndamping = [{c}]\nstiffness = [{k}]\ninput = [[1.0]]\n\n[controller]\nkind = \"pd\"\nkp = {kp}\nkd = {kd}\nfeedforward = \"none\"\n\n[simulation]\nhorizon = {horizon}\ndt = 0.002\n\n[task]\nreference = {{ x = \"{a}*sin({w}*t)\" }}\n\n[cost]\nstate_weight = [{gx}, {gv}]\ninput_weight = {gu}\n\n[[study]]\ndof = \"x\"\ncomponent = \"linear_spring\"\nparameters = [{{ name = \"k\", grid = [0.0, 4.0], bounds = [0.0, 4.0] }}]\n",
    );
    let dir = temp_dir("task_mass_spring");
    let r = result(&dir, "ms", &text, &[]);
    let s = &r["studies"][0];
    for (row, k_add) in s["sweep"].as_array().unwrap().iter().zip([0.0, 4.0]) {
        let kk = k + k_add;
        let rr = |t: f64| [a * (w * t).sin(), a * w * (w * t).cos()];
        // state (q, q', J); the trial starts on the reference: q(0) = 0, q'(0) = A w
        let f = |t: f64, x: [f64; 3]| {
            let [q, qd, _] = x;
            let [r0, r1] = rr(t);
            let u = kp * (r0 - q) + kd * (r1 - qd);
            let qdd = (u - c * qd - kk * q) / m;
            let (e, ed) = (q - r0, qd - r1);
            [qd, qdd, gx * e * e + gv * ed * ed + gu * u * u]
        };
        let mut x = [0.0, a * w, 0.0];
        let n = 40_000;
        let h = horizon / n as f64;
        for i in 0..n {
            x = rk4(&f, i as f64 * h, x, h);
        }
        let j = row["J"].as_f64().unwrap();
        assert!(
            (j - x[2]).abs() < 1e-6 * x[2],
            "k + {k_add}: J {j} vs {}",
            x[2]
        );
    }
}

#[test]
fn computed_torque_and_inverse_dynamics_track_the_nominal_model_from_the_reference() {
    // minimum-jerk waypoints on the pendulum fixture: a trial starts on the reference, so
    // with the nominal model's feed-forward the tracking error stays at the integrator's level
    let dir = temp_dir("task_ct");
    let pendulum = super::common::fixture("urdf/pendulum.urdf");
    for (name, ctl) in [
        ("ct", "kind = \"computed_torque\"\nkp = 100.0\nkd = 20.0"),
        (
            "id",
            "kind = \"pd\"\nkp = 300.0\nkd = 11.0\nfeedforward = \"inverse_dynamics\"",
        ),
    ] {
        let text = format!(
            "[plant]\nkind = \"urdf\"\nfile = \"{}\"\n\n[controller]\n{ctl}\n\n[simulation]\nhorizon = 2.0\ndt = 0.002\n\n[task]\nreference = {{ pivot = {{ waypoints = [[0.0, 0.2], [0.8, 0.6], [1.6, -0.3]], profile = \"minimum_jerk\" }} }}\n\n[cost]\nstate_weight = [1.0, 1.0]\ninput_weight = 0.0\n\n[[study]]\ndof = \"pivot\"\ncomponent = \"torsional_spring\"\nparameters = [{{ name = \"k\", grid = [0.0, 2.0], bounds = [0.0, 2.0] }}]\n",
            pendulum.display()
        );
        let r = result(&dir, name, &text, &[]);
        let b = &r["studies"][0]["baseline"];
        let j = b["J"].as_f64().unwrap();
        assert!(j < 1e-12, "{name}: J of the tracking error {j}");
        // the spring is not in the nominal model: the error is then not zero
        let j2 = r["studies"][0]["sweep"][1]["J"].as_f64().unwrap();
        assert!(j2 > 1e3 * j.max(1e-15), "{name}: {j2}");
    }
}

#[test]
fn work_weight_adds_the_positive_work_and_trials_do_not_depend_on_the_jobs() {
    let dir = temp_dir("task_work");
    let pendulum = super::common::fixture("urdf/pendulum.urdf");
    let text = |eta: f64| {
        format!(
            "[plant]\nkind = \"urdf\"\nfile = \"{}\"\n\n[controller]\nkind = \"pd\"\nkp = 300.0\nkd = 11.0\nfeedforward = \"gravity\"\n\n[simulation]\nhorizon = 2.0\ndt = 0.002\n\n[task]\nreference = {{ pivot = \"0.3*sin(2*pi*t)\" }}\n\n[[disturbance]]\nname = \"knock\"\npulse = [{{ dof = \"pivot\", magnitude = 2.0, start = 0.5, duration = 0.05 }}]\n\n[cost]\nwork_weight = {eta}\n\n[[study]]\ndof = \"pivot\"\ncomponent = \"torsional_spring\"\nparameters = [{{ name = \"k\", grid = [0.0, 5.0], bounds = [0.0, 5.0] }}]\n",
            pendulum.display()
        )
    };
    let r0 = result(&dir, "w0", &text(0.0), &[]);
    let r1 = result(&dir, "w1", &text(0.5), &[]);
    let (b0, b1) = (&r0["studies"][0]["baseline"], &r1["studies"][0]["baseline"]);
    let work: f64 = b0["inputs"][0]["positive_work"].as_f64().unwrap();
    let (j0, j1) = (b0["J"].as_f64().unwrap(), b1["J"].as_f64().unwrap());
    assert!(work > 0.0);
    assert!(
        (j1 - j0 - 0.5 * work).abs() < 1e-9 * j1,
        "{j1} - {j0} vs {work}"
    );
    // the undisturbed task is one trial, the first; the knock acts on top of it
    let names: Vec<&str> = b0["portraits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["disturbance"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(names, ["task", "knock"]);
    let r2 = result(&dir, "w2", &text(0.0), &["--jobs", "2"]);
    let r3 = result(&dir, "w3", &text(0.0), &["--jobs", "1"]);
    assert_eq!(r2["studies"], r3["studies"]);
}

/// Runs a shipped problem into `dir` and returns its result document.
fn shipped(dir: &std::path::Path, name: &str) -> Value {
    let f = super::common::root().join(format!("problems/{name}.toml"));
    let out = dir.join(name);
    let o = run(&[
        "run",
        f.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap()
}

#[test]
fn the_ur5_pick_and_place_spring_is_the_least_squares_fit_of_the_rnea_torque() {
    // codesign/tests/data/pinocchio/make_pick_place_reference.py (Pinocchio's RNEA along the
    // shipped reference, no codesign code)
    let reference: Value = serde_json::from_str(
        &std::fs::read_to_string(
            super::common::root().join("codesign/tests/data/pinocchio/pick_place_reference.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let dir = temp_dir("task_ur5_pick_place");
    let r = shipped(&dir, "ur5-pick-and-place");
    let s = &r["studies"][0];
    let opt = &s["optimum"]["values"];
    for (i, key) in ["t0", "k"].iter().enumerate() {
        let (got, want) = (opt[i].as_f64().unwrap(), reference[key].as_f64().unwrap());
        assert!(
            (got - want).abs() < 0.05 * want,
            "{key}: {got} vs the least-squares {want}"
        );
    }
    let base = &s["baseline"]["inputs"][1];
    assert_eq!(base["name"], "shoulder_lift_joint");
    let (rms, want) = (
        base["rms"].as_f64().unwrap(),
        reference["rms_needed"]["shoulder_lift_joint"]
            .as_f64()
            .unwrap(),
    );
    assert!(
        (rms - want).abs() < 0.03 * want,
        "baseline shoulder RMS {rms} vs RNEA's {want}"
    );
}

#[test]
fn a_knock_on_the_swinging_leg_keeps_its_transient_class_with_any_spring() {
    // the disturbed trial's portrait is its difference from the undisturbed task's trial: a
    // spring outside the nominal model leaves a steady periodic tracking error (in J) that
    // is no transient, so the knock's class stays the baseline's and every row is admissible
    let dir = temp_dir("task_leg_shipped");
    let r = shipped(&dir, "swinging-leg");
    let s = &r["studies"][0];
    assert_eq!(s["baseline"]["task_class"], "centre");
    let knock = s["baseline"]["classes"][1].clone();
    assert!(knock.is_string(), "{knock}");
    for row in s["sweep"].as_array().unwrap() {
        assert_eq!(
            row["per_disturbance"][1]["class"], knock,
            "{}",
            row["values"]
        );
        assert_eq!(row["admissible"], true, "{}", row["values"]);
    }
    // k* = I w^2 - m g l <q sin q>/<q^2> = 9.9307 for the shipped leg (three periods)
    let k = s["optimum"]["values"][0].as_f64().unwrap();
    assert!((k - 9.9307).abs() < 0.03 * 9.9307, "{k}");
    assert_eq!(s["suggestions"][0]["component"], "torsional_spring");
}
