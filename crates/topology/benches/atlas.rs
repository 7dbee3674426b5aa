//! Number-synthesis benchmarks; figures in docs/perf/topology.md.
//!
//! Baselines in the same process: nauty's `geng -C` (biconnected graphs =
//! generalized chains; binary `nauty-geng`, Debian package `nauty`), alone
//! (`-u`: count only) and piped into the rigid-sub-chain filter (graph6
//! parsed and tested with [`atlas::rigid_subchain`], a full subset scan —
//! the "geng + kcfilter" pipeline); and the previous ear enumeration
//! ([`atlas::enumerate_graphs_by_ears`]). Without `nauty-geng` on the PATH
//! the geng baselines are skipped with a note.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use trike_topology::atlas::{self, AtlasRequest};
use trike_topology::graph::SimpleGraph;

/// `nauty-geng -C[u|q] n j:j`: the number of graphs, and with `filter` the
/// number without a rigid sub-chain.
fn geng(n: usize, j: usize, filter: bool) -> (usize, usize) {
    let flag = if filter { "-Cq" } else { "-Cu" };
    let mut child = Command::new("nauty-geng")
        .args([flag, &n.to_string(), &format!("{j}:{j}")])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("nauty-geng");
    let (mut read, mut kinematic) = (0, 0);
    if filter {
        let out = BufReader::new(child.stdout.take().expect("stdout"));
        for line in out.lines() {
            let g = SimpleGraph::from_graph6(&line.unwrap()).unwrap();
            read += 1;
            if atlas::rigid_subchain(&g).is_none() {
                kinematic += 1;
            }
        }
    }
    let out = child.wait_with_output().expect("nauty-geng");
    if !filter {
        // ">Z 46604 graphs generated in 0.07 sec"
        let text = String::from_utf8_lossy(&out.stderr);
        read = text
            .split_whitespace()
            .skip_while(|w| *w != ">Z")
            .nth(1)
            .and_then(|w| w.parse().ok())
            .expect("geng count");
    }
    (read, kinematic)
}

fn have_geng() -> bool {
    Command::new("nauty-geng")
        .arg("-help")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok()
}

fn bench(c: &mut Criterion) {
    let geng_ok = have_geng();
    if !geng_ok {
        eprintln!("nauty-geng not found (apt-get install nauty): geng baselines skipped");
    }
    let mut g = c.benchmark_group("atlas");
    g.sample_size(10);
    for (n, j, generalized, kinematic) in [(12, 16, 46_604, 6856), (13, 17, 113_597, 27_496)] {
        g.bench_function(format!("generalized_{n}_{j}_t1"), |b| {
            b.iter(|| {
                let req = AtlasRequest::generalized(n, j);
                assert_eq!(
                    atlas::enumerate_graphs(black_box(&req)).unwrap().len(),
                    generalized
                );
            })
        });
        for threads in [1, 2] {
            g.bench_function(format!("kinematic_{n}_{j}_t{threads}"), |b| {
                b.iter(|| {
                    let req = AtlasRequest::kinematic(n, j).with_threads(threads);
                    assert_eq!(
                        atlas::enumerate_graphs(black_box(&req)).unwrap().len(),
                        kinematic
                    );
                })
            });
        }
        if geng_ok {
            g.bench_function(format!("baseline_geng_C_{n}_{j}"), |b| {
                b.iter(|| assert_eq!(geng(n, j, false).0, generalized))
            });
            g.bench_function(format!("baseline_geng_C_kcfilter_{n}_{j}"), |b| {
                b.iter(|| assert_eq!(geng(n, j, true), (generalized, kinematic)))
            });
        }
    }
    g.bench_function("ears_generalized_12_16_t1", |b| {
        b.iter(|| {
            let req = AtlasRequest::generalized(12, 16);
            assert_eq!(
                atlas::enumerate_graphs_by_ears(black_box(&req))
                    .unwrap()
                    .len(),
                46_604
            );
        })
    });
    g.bench_function("ears_kinematic_12_16_t1", |b| {
        b.iter(|| {
            let req = AtlasRequest::kinematic(12, 16);
            assert_eq!(
                atlas::enumerate_graphs_by_ears(black_box(&req))
                    .unwrap()
                    .len(),
                6856
            );
        })
    });
    g.bench_function("kinematic_10_13_t1", |b| {
        b.iter(|| atlas::enumerate_graphs(black_box(&AtlasRequest::kinematic(10, 13))).unwrap())
    });
    g.bench_function("generalized_9_11_t1", |b| {
        b.iter(|| atlas::enumerate_graphs(black_box(&AtlasRequest::generalized(9, 11))).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
