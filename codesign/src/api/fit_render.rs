//! The JSON document and the readable text of a [`FitReport`] (`codesign fit [--json]`).

use std::fmt::Write as _;

use serde_json::{Value, json};

use super::fit::{AverageFit, FitReport};
use crate::recorded::{self, FileFit, Velocity};

/// The document: one file's, or `{"files": [...], "average": ...}` for several.
pub(super) fn to_json(r: &FitReport) -> Value {
    if r.files.len() == 1 && r.average.is_none() {
        return file_json(&r.files[0]);
    }
    let mut o = json!({"files": r.files.iter().map(file_json).collect::<Vec<_>>()});
    if let Some(a) = &r.average {
        o["average"] = average_json(a, r);
    }
    o
}

fn velocity_json(v: &Velocity, q: &str) -> Value {
    match v {
        Velocity::Column(n) => json!({"source": "column", "column": n}),
        Velocity::Estimated { half_width, degree } => json!({
            "source": "savitzky_golay", "of": q, "half_width": half_width, "degree": degree
        }),
        Velocity::Averaged => json!({"source": "trial_average"}),
    }
}

/// One file's document: its classification, with what was read as `input`.
fn file_json(f: &FileFit) -> Value {
    let mut v = f.c.to_json();
    let n = &f.data;
    if let Some(o) = v.as_object_mut() {
        o.insert(
            "input".to_string(),
            json!({
                "file": f.path.display().to_string(),
                "format": n.format,
                "time": n.time_name,
                "q": n.q_name,
                "q_unit": n.q_unit,
                "qdot": velocity_json(&f.velocity, &n.q_name),
                "notes": n.notes,
                "preparation": n.prepared.report.to_json(),
            }),
        );
    }
    v
}

fn average_json(a: &AverageFit, r: &FitReport) -> Value {
    let m = &a.averaged;
    let mut v = a.classification.to_json();
    if let Some(o) = v.as_object_mut() {
        o.insert(
            "input".to_string(),
            json!({
                "files": r.files.iter().map(|f| f.path.display().to_string()).collect::<Vec<_>>(),
                "trials": m.trials,
                "alignment": r.start.to_string(),
                "starts": m.starts,
                "grid": {"dt": m.dt, "samples": m.t.len(), "duration": m.duration},
                "spread": m.spread,
                "qdot": if recorded::average_velocity_measured(&r.files) {
                    velocity_json(&Velocity::Averaged, "")
                } else {
                    json!({"source": "none", "note": "templates fitted to the mean position"})
                },
            }),
        );
    }
    v
}

/// The readable form: each file, a summary of several, the average.
pub(super) fn to_text(r: &FitReport) -> String {
    let mut s = String::new();
    let many = r.files.len() > 1;
    for f in &r.files {
        if many {
            let _ = writeln!(s, "== {} ==", f.path.display());
        }
        s.push_str(&file_text(f));
        if many {
            s.push('\n');
        }
    }
    if many {
        s.push_str(&summary(&r.files));
    }
    if let Some(a) = &r.average {
        s.push_str(&average_text(a, r));
    }
    s
}

fn file_text(f: &FileFit) -> String {
    let mut s = String::new();
    let vel = match &f.velocity {
        Velocity::Column(n) => format!("column '{n}'"),
        Velocity::Estimated { half_width, degree } => format!(
            "none: the templates are fitted to '{}' alone; C uses a Savitzky-Golay derivative \
             (degree {degree}, {} samples)",
            f.data.q_name,
            2 * half_width + 1
        ),
        Velocity::Averaged => "the trials' mean velocity".into(),
    };
    let _ = writeln!(
        s,
        "data:     {} ({}; time '{}', q '{}')",
        f.path.display(),
        f.data.format,
        f.data.time_name,
        f.data.q_name
    );
    for n in &f.data.notes {
        let _ = writeln!(s, "read:     {n}");
    }
    for n in f.data.prepared.report.lines() {
        let _ = writeln!(s, "prepared: {n}");
    }
    let _ = writeln!(s, "velocity: {vel}");
    s.push_str(&f.c.to_text());
    s
}

fn average_text(a: &AverageFit, r: &FitReport) -> String {
    let m = &a.averaged;
    let mut s = format!(
        "== average of {} trials (aligned at {}; grid dt = {:.6} s, {} samples, {:.4} s; spread {:.4}) ==\n",
        m.trials,
        r.start,
        m.dt,
        m.t.len(),
        m.duration,
        m.spread
    );
    s.push_str(if recorded::average_velocity_measured(&r.files) {
        "velocity: the trials' mean measured velocity\n"
    } else {
        "velocity: none measured: the templates are fitted to the mean position\n"
    });
    s.push_str(&a.classification.to_text());
    s
}

/// One line per file: its class and the best fit's chi and w.
fn summary(fits: &[FileFit]) -> String {
    let mut s = String::from("file                                      class     chi        w\n");
    for f in fits {
        let b = f.c.classification.best_fit();
        let p = |n| {
            b.param(n)
                .map(|v| format!("{v:.5}"))
                .unwrap_or_else(|| "-".into())
        };
        let _ = writeln!(
            s,
            "{:<41} {:<9} {:<10} {}",
            f.path.display(),
            f.c.best().name(),
            p("chi"),
            p("w")
        );
    }
    s.push('\n');
    s
}
