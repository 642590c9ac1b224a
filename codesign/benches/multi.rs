//! Several components designed together (issue 23), end to end on 2 threads: the shipped
//! six-parameter chain study (`problems/three-mass-chain-multi.toml`: visco-elastic elements at
//! all three masses; target <= 2 s on 2 cores) and the shipped exploration with `combine = 2`
//! (`problems/three-mass-chain-combine.toml`: 6 singles, then the pairs of the best three at
//! distinct masses; target <= 5 s on 2 cores). Each run starts from an empty simulation cache.

use std::path::Path;

use codesign::cache::SimCache;
use codesign::engine::run_problem;
use codesign::problem;
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let chain = problem::load(&root.join("problems/three-mass-chain-multi.toml")).unwrap();
    let combine = problem::load(&root.join("problems/three-mass-chain-combine.toml")).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("multi");
    g.sample_size(10);
    for (name, p) in [
        ("chain_six_parameters_2t", &chain),
        ("chain_explore_combine_2_2t", &combine),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                pool.install(|| {
                    run_problem(
                        p,
                        &SimCache::new(None),
                        codesign::study::Stage::Report,
                        &codesign::progress::Silent,
                    )
                })
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
