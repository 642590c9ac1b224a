//! End-to-end figures: the paper's simulation study (LQR, sweep of 7 values, fits, continuous
//! search, verification), its co-design case (the global search over [0, 30]) and a
//! scenario-sized sweep (6 values of p x 4 disturbances x 20 trials x 6 s of the nonlinear
//! cart-pole, with classification of the averaged portraits), on 1 and 2 threads. Targets: the
//! paper study >= 1000x faster than a 14 s scipy pipeline; the sweep <= 0.5 s on 2 cores and
//! >= 1.8x faster than on 1.

use std::path::Path;

use codesign::cache::SimCache;
use codesign::engine::run_problem;
use codesign::problem::{self, DEFAULT_PROBLEM, Problem, Source};
use codesign::study::StudyRunner;
use criterion::{Criterion, criterion_group, criterion_main};

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

fn bench(c: &mut Criterion) {
    let src = Source {
        name: "embedded",
        text: DEFAULT_PROBLEM,
    };
    let paper = Problem::from_source(&src, "paper-simulation", None).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let scenario = problem::load(&root.join("problems/paper-scenario1.toml")).unwrap();
    // the co-design case of issue 22: the global phase over [0, 30] (two admissible intervals)
    let codesign_case =
        problem::load(&root.join("problems/paper-simulation-codesign.toml")).unwrap();
    let mut g = c.benchmark_group("study");
    g.sample_size(10);
    for threads in [1, 2] {
        let p = pool(threads);
        g.bench_function(format!("paper_simulation_end_to_end_{threads}t"), |b| {
            b.iter(|| {
                p.install(|| {
                    run_problem(
                        &paper,
                        &SimCache::new(None),
                        codesign::study::Stage::Report,
                        &codesign::progress::Silent,
                    )
                })
            })
        });
        g.bench_function(
            format!("paper_codesign_global_end_to_end_{threads}t"),
            |b| {
                b.iter(|| {
                    p.install(|| {
                        run_problem(
                            &codesign_case,
                            &SimCache::new(None),
                            codesign::study::Stage::Report,
                            &codesign::progress::Silent,
                        )
                    })
                })
            },
        );
        let grid: Vec<Vec<f64>> = scenario.studies[0].params[0]
            .grid
            .iter()
            .map(|v| vec![*v])
            .collect();
        g.bench_function(format!("scenario_sweep_6x4x20_{threads}t"), |b| {
            b.iter(|| {
                p.install(|| {
                    let cache = SimCache::new(None);
                    let r = StudyRunner::new(&scenario, 0, &cache);
                    r.evaluate_many(&grid, false)
                })
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
