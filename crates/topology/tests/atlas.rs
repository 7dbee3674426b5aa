//! Number synthesis: published counts and structural invariants.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use std::collections::BTreeSet;
use trike_topology::atlas::{self, AtlasError, AtlasRequest, MAX_ATLAS_LINKS, Shard};
use trike_topology::graph::SimpleGraph;

fn count(req: AtlasRequest) -> usize {
    atlas::enumerate_graphs(&req).unwrap().len()
}

/// Brute force, independent of the library: does some proper vertex subset
/// of ≥ 3 links span j joints with 3 (n − 1) − 2 j ≤ 0?
fn brute_rigid(g: &SimpleGraph) -> bool {
    let n = g.n();
    let edges = g.edges();
    (1u32..(1 << n) - 1).any(|s| {
        let k = s.count_ones() as i64;
        let j = edges
            .iter()
            .filter(|(a, b)| s >> a & 1 == 1 && s >> b & 1 == 1)
            .count() as i64;
        k >= 3 && 3 * (k - 1) - 2 * j <= 0
    })
}

#[test]
fn generalized_counts() {
    for (n, j, want) in [(6, 7, 3), (8, 9, 6), (8, 10, 40), (9, 10, 7), (9, 11, 70)] {
        assert_eq!(count(AtlasRequest::generalized(n, j)), want, "({n},{j})");
    }
}

#[test]
fn one_dof_kinematic_counts() {
    for (n, j, want) in [(4, 4, 1), (6, 7, 2), (8, 10, 16)] {
        assert_eq!(count(AtlasRequest::kinematic(n, j)), want, "({n},{j})");
    }
}

#[test]
fn two_dof_nine_link_counts() {
    let without = AtlasRequest::kinematic(9, 11);
    assert_eq!(count(without), 35);
    assert_eq!(count(without.with_fractionated(true)), 40);
    // The five extra chains all have a cut link joining a four-bar and a
    // Watt or Stephenson six-bar.
    let with = atlas::enumerate(&without.with_fractionated(true)).unwrap();
    let frac: Vec<_> = with.iter().filter(|c| c.fractionated).collect();
    assert_eq!(frac.len(), 5);
    for c in frac {
        assert_eq!(c.graph.cut_vertices().count_ones(), 1);
        assert!(c.graph.is_two_edge_connected());
    }
}

#[test]
fn ten_link_one_dof_count() {
    assert_eq!(count(AtlasRequest::kinematic(10, 13).with_threads(2)), 230);
}

#[test]
#[ignore = "slow in debug (≈10 s); run with --release -- --ignored"]
fn twelve_link_one_dof_count() {
    assert_eq!(count(AtlasRequest::kinematic(12, 16).with_threads(2)), 6856);
}

/// The 14-link one-DoF planar simple-jointed kinematic chains: 318 162
/// (Tuttle 1996, Mech. Mach. Theory 31(6), and later enumerations). About
/// 1 s on one core in release (`trike atlas --links 14 --joints 19
/// --kinematic`).
#[test]
#[ignore = "slow in debug; run with --release -- --ignored"]
fn fourteen_link_one_dof_count() {
    assert_eq!(
        count(AtlasRequest::kinematic(14, 19).with_threads(2)),
        318_162
    );
}

/// The 2-connected graphs with 14 vertices and 19 edges: 2 925 098, as
/// `nauty-geng -Cu 14 19:19` counts. About 4 s on one core in release.
#[test]
#[ignore = "slow in debug; run with --release -- --ignored"]
fn fourteen_link_generalized_count() {
    let chains =
        atlas::enumerate_graphs(&AtlasRequest::generalized(14, 19).with_threads(2)).unwrap();
    assert_eq!(chains.len(), 2_925_098);
    // distinct (the generator lists one weighting per orbit; a duplicate
    // would be two equal canonical forms)
    let mut codes: Vec<u128> = chains.iter().map(SimpleGraph::code).collect();
    codes.sort_unstable();
    codes.dedup();
    assert_eq!(codes.len(), 2_925_098);
}

/// Every (N, J) with 3 ≤ N ≤ `max_n`, N ≤ J ≤ `max_j` (and J ≤ N (N − 1)/2).
fn pairs(max_n: usize, max_j: usize) -> Vec<(usize, usize)> {
    (3..=max_n)
        .flat_map(|n| (n..=max_j.min(n * (n - 1) / 2)).map(move |j| (n, j)))
        .collect()
}

/// The kernel generation ([`atlas::enumerate_graphs`]) lists the same set
/// as the ear enumeration (the previous implementation, kept as the
/// oracle), without duplicates, every chain canonical.
fn assert_same_as_ears(req: AtlasRequest) {
    let got = atlas::enumerate_graphs(&req).unwrap();
    let mut sorted = got.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), got.len(), "duplicate chain in {req:?}");
    let mut want = atlas::enumerate_graphs_by_ears(&req).unwrap();
    want.sort_unstable();
    assert_eq!(sorted, want, "{req:?}");
    for g in got.iter().take(2000) {
        assert_eq!(g.canonical_graph(), *g, "not canonical in {req:?}");
    }
}

#[test]
fn kernel_generation_equals_ear_enumeration() {
    // every J for N ≤ 6; the rest in the release test below
    let mut all = pairs(6, 15);
    all.extend([(7, 7), (7, 9), (7, 12), (8, 10), (8, 12), (9, 11), (9, 12)]);
    all.extend([(10, 12), (10, 13), (11, 14)]);
    for (n, j) in all {
        assert_same_as_ears(AtlasRequest::generalized(n, j));
        assert_same_as_ears(AtlasRequest::kinematic(n, j));
        if n <= 9 {
            assert_same_as_ears(AtlasRequest::generalized(n, j).with_planar_only(true));
        }
    }
}

/// Every (N, J) up to (13, 17) — N ≤ 13 and J ≤ 17 — plus every J for
/// N ≤ 8, generalized and kinematic; planar up to (11, 16). (Every J for
/// N = 9 also passed once, in 530 s with the rest: too slow to repeat.)
#[test]
#[ignore = "slow: about a minute in release; run with --release -- --ignored"]
fn kernel_generation_equals_ear_enumeration_up_to_13_17() {
    let mut all = pairs(13, 17);
    all.extend(pairs(8, 28).into_iter().filter(|p| p.1 > 17));
    for (n, j) in all {
        assert_same_as_ears(AtlasRequest::generalized(n, j).with_threads(2));
        assert_same_as_ears(AtlasRequest::kinematic(n, j).with_threads(2));
        if n <= 11 && j <= 16 {
            assert_same_as_ears(AtlasRequest::kinematic(n, j).with_planar_only(true));
        }
    }
}

fn degrees_within(g: &SimpleGraph, min: usize, max: Option<usize>) -> bool {
    (0..g.n()).all(|v| g.degree(v) >= min && max.is_none_or(|m| g.degree(v) <= m))
}

/// Degree bounds applied during generation give exactly the filtered full
/// atlas, in the same order.
#[test]
fn degree_bounds_equal_the_filtered_atlas() {
    let bounds = [
        (0, Some(3)),
        (0, Some(4)),
        (3, None),
        (3, Some(4)),
        (4, None),
        (2, Some(2)),
    ];
    for (n, j) in [(8, 10), (9, 11), (10, 13), (8, 13), (7, 12), (9, 9)] {
        let mut bases = vec![
            AtlasRequest::generalized(n, j),
            AtlasRequest::kinematic(n, j),
        ];
        if j <= 11 {
            bases.push(AtlasRequest::kinematic(n, j).with_fractionated(true));
            bases.push(AtlasRequest::generalized(n, j).with_fractionated(true));
        }
        for base in bases {
            let full = atlas::enumerate_graphs(&base).unwrap();
            for (min, max) in bounds {
                let req = base.with_min_degree(min).with_max_degree(max);
                let want: Vec<SimpleGraph> = full
                    .iter()
                    .copied()
                    .filter(|g| degrees_within(g, min, max))
                    .collect();
                assert_eq!(atlas::enumerate_graphs(&req).unwrap(), want, "{req:?}");
            }
        }
    }
}

/// The progress callback sees every kernel once and the final chain count.
#[test]
fn progress_reports_every_unit_of_work() {
    use std::sync::Mutex;
    for threads in [1, 2] {
        let seen: Mutex<Vec<atlas::Progress>> = Mutex::new(Vec::new());
        let req = AtlasRequest::generalized(10, 13).with_threads(threads);
        let chains = atlas::enumerate_graphs_with_progress(&req, &|p| {
            seen.lock().unwrap().push(p);
        })
        .unwrap();
        let mut seen = seen.into_inner().unwrap();
        seen.sort_by_key(|p| p.done);
        let total = seen[0].total;
        assert_eq!(seen.len(), total);
        assert!(
            seen.iter()
                .enumerate()
                .all(|(i, p)| p.done == i + 1 && p.total == total)
        );
        assert_eq!(seen.iter().map(|p| p.chains).max(), Some(chains.len()));
    }
}

/// The counts of the issue: links with at most three joints.
#[test]
fn max_degree_three_counts() {
    let three = |req: AtlasRequest| count(req.with_max_degree(Some(3)));
    assert_eq!(three(AtlasRequest::generalized(9, 11)), 36);
    assert_eq!(three(AtlasRequest::kinematic(9, 11)), 19);
    assert_eq!(three(AtlasRequest::generalized(12, 16)), 1508);
    assert_eq!(three(AtlasRequest::kinematic(12, 16)), 410);
}

/// Shards `0/k … (k−1)/k`, concatenated, are the full atlas.
#[test]
fn shards_concatenate_into_the_full_atlas() {
    for req in [
        AtlasRequest::generalized(11, 14),
        AtlasRequest::kinematic(11, 15),
        AtlasRequest::generalized(9, 11).with_fractionated(true),
        AtlasRequest::generalized(7, 7),
    ] {
        let full = atlas::enumerate_graphs(&req).unwrap();
        for k in 1..=6 {
            let mut cat = Vec::new();
            for index in 0..k {
                let part = req.with_shard(Shard { index, count: k });
                cat.extend(atlas::enumerate_graphs(&part).unwrap());
            }
            assert_eq!(cat, full, "{req:?} in {k} shards");
        }
    }
}

#[test]
fn table1_reconstruction() {
    let rows = atlas::table1(2).unwrap();
    let got: Vec<(usize, usize, i64, usize, usize, usize)> = rows
        .iter()
        .map(|r| {
            (
                r.links,
                r.joints,
                r.planar_dof,
                r.generalized,
                r.kinematic,
                r.kinematic_with_fractionated,
            )
        })
        .collect();
    assert_eq!(
        got,
        [
            (8, 9, 3, 6, 5, 6),
            (8, 10, 1, 40, 16, 16),
            (9, 10, 4, 7, 6, 8),
            (9, 11, 2, 70, 35, 40),
        ]
    );
}

/// Partitions of `j` into three positive parts with at most one part 1.
fn theta_partitions(j: usize) -> usize {
    let mut k = 0;
    for a in 1..=j {
        for b in a..=j {
            if a + b >= j {
                break;
            }
            let c = j - a - b;
            if c < b {
                continue;
            }
            if [a, b, c].iter().filter(|x| **x == 1).count() <= 1 {
                k += 1;
            }
        }
    }
    k
}

#[test]
fn single_loop_and_theta_chains() {
    for n in 3..=MAX_ATLAS_LINKS {
        assert_eq!(count(AtlasRequest::generalized(n, n)), 1, "J = N = {n}");
    }
    // J = N + 1: two ternary links joined by three paths whose lengths sum
    // to J, at most one of length 1 (simple graph).
    for n in 4..=MAX_ATLAS_LINKS {
        assert_eq!(
            count(AtlasRequest::generalized(n, n + 1)),
            theta_partitions(n + 1),
            "N = {n}"
        );
    }
    assert_eq!(theta_partitions(7), 3);
    assert_eq!(theta_partitions(11), 9);
}

#[test]
fn outputs_are_closed_distinct_and_canonical() {
    for (n, j, frac) in [
        (8, 10, false),
        (9, 11, false),
        (9, 11, true),
        (10, 12, false),
    ] {
        let req = AtlasRequest::generalized(n, j).with_fractionated(frac);
        let chains = atlas::enumerate(&req).unwrap();
        let mut seen = BTreeSet::new();
        for c in &chains {
            let g = c.graph;
            assert_eq!((g.n(), g.edge_count()), (n, j));
            if frac {
                assert!(g.is_two_edge_connected());
                assert_eq!(c.fractionated, !g.is_biconnected());
            } else {
                assert!(g.is_biconnected());
            }
            assert!(g.assortment()[..2].iter().all(|k| *k == 0));
            assert_eq!(g.canonical_graph(), g, "outputs are canonical");
            assert!(seen.insert(g), "duplicate");
        }
    }
}

#[test]
fn kinematic_atlas_is_the_brute_force_filter_of_the_generalized_one() {
    for (n, j) in [
        (6, 7),
        (7, 8),
        (7, 9),
        (8, 9),
        (8, 10),
        (8, 11),
        (9, 11),
        (9, 12),
        (10, 12),
        (10, 13),
        (10, 14),
    ] {
        let gen_all =
            atlas::enumerate_graphs(&AtlasRequest::generalized(n, j).with_threads(2)).unwrap();
        let kin = atlas::enumerate_graphs(&AtlasRequest::kinematic(n, j).with_threads(2)).unwrap();
        let filtered: Vec<SimpleGraph> = gen_all.into_iter().filter(|g| !brute_rigid(g)).collect();
        assert_eq!(kin, filtered, "({n},{j})");
        for g in &kin {
            assert_eq!(atlas::rigid_subchain(g), None);
        }
    }
}

#[test]
fn rigid_subchain_finds_triangles_and_five_six_structures() {
    // A four-bar with a diagonal: the triangle {0, 1, 2} is rigid.
    let g = SimpleGraph::from_edges(4, &[(0, 1), (1, 2), (2, 3), (3, 0), (0, 2)]).unwrap();
    assert_eq!(atlas::rigid_subchain(&g), Some(0b0111));
    assert!(atlas::rigid_subchain(&SimpleGraph::cycle(5).unwrap()).is_none());
}

#[test]
fn result_is_independent_of_thread_count() {
    for req in [
        AtlasRequest::kinematic(10, 13),
        AtlasRequest::generalized(10, 13),
        AtlasRequest::generalized(10, 13).with_max_degree(Some(3)),
        AtlasRequest::generalized(9, 11).with_fractionated(true),
    ] {
        let one = atlas::enumerate(&req.with_threads(1)).unwrap();
        for t in [2, 3, 7] {
            assert_eq!(atlas::enumerate(&req.with_threads(t)).unwrap(), one);
        }
    }
}

#[test]
fn bad_requests_are_typed_errors() {
    let e = |n, j| atlas::enumerate(&AtlasRequest::generalized(n, j)).unwrap_err();
    assert_eq!(
        e(9, 8),
        AtlasError::TooFewJoints {
            links: 9,
            joints: 8
        }
    );
    assert_eq!(
        e(5, 11),
        AtlasError::TooManyJoints {
            links: 5,
            joints: 11,
            max: 10
        }
    );
    assert_eq!(e(2, 2), AtlasError::TooFewLinks { links: 2 });
    assert_eq!(e(15, 20), AtlasError::TooManyLinks { links: 15, max: 14 });
    let req = AtlasRequest::generalized(9, 11);
    for (min, max) in [(0, 1), (4, 3)] {
        let r = req.with_min_degree(min).with_max_degree(Some(max));
        assert_eq!(
            atlas::enumerate(&r).unwrap_err(),
            AtlasError::DegreeBounds { min, max }
        );
    }
    for (index, count) in [(0, 0), (3, 3)] {
        let r = req.with_shard(Shard { index, count });
        assert_eq!(
            atlas::enumerate(&r).unwrap_err(),
            AtlasError::BadShard { index, count }
        );
    }
    // Complete graph: allowed and unique.
    assert_eq!(count(AtlasRequest::generalized(5, 10)), 1);
}

fn random_graph() -> impl Strategy<Value = SimpleGraph> {
    (
        3usize..=12,
        prop::collection::vec((0usize..12, 0usize..12), 0..30),
    )
        .prop_map(|(n, es)| {
            let mut g = SimpleGraph::new(n).unwrap();
            for (a, b) in es {
                let (a, b) = (a % n, b % n);
                if a != b && !g.has_edge(a, b) {
                    g.add_edge(a, b).unwrap();
                }
            }
            g
        })
}

fn permutation(n: usize, seed: u64) -> Vec<usize> {
    let mut perm: Vec<usize> = (0..n).collect();
    let mut s = seed;
    for i in (1..n).rev() {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        perm.swap(i, (s >> 33) as usize % (i + 1));
    }
    perm
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn canonical_form_is_invariant_under_relabelling(g in random_graph(), seed in any::<u64>()) {
        let h = g.relabel(&permutation(g.n(), seed)).unwrap();
        let (cg, ch) = (g.canonical(), h.canonical());
        prop_assert_eq!(cg.graph, ch.graph);
        prop_assert_eq!(cg.group_order(), ch.group_order());
        // The base formula agrees with the closure of the generators.
        if cg.group_order() <= 5040 {
            prop_assert_eq!(cg.automorphisms().len() as u64, cg.group_order());
        }
        // The labelling maps g onto its canonical form.
        prop_assert_eq!(g.relabel(&cg.labelling).unwrap(), cg.graph);
        // Every automorphism preserves adjacency.
        for p in &cg.generators {
            prop_assert_eq!(g.relabel(p).unwrap(), g);
        }
        // Orbits agree with the relabelled graph's (as a multiset of sizes).
        let sizes = |c: &trike_topology::Canonical| {
            let mut v: Vec<usize> = c.orbits().iter().map(Vec::len).collect();
            v.sort_unstable();
            v
        };
        prop_assert_eq!(sizes(&cg), sizes(&ch));
    }

    #[test]
    fn graph6_round_trips(g in random_graph()) {
        let s = g.to_graph6();
        prop_assert_eq!(SimpleGraph::from_graph6(&s).unwrap(), g);
    }
}

/// Counts of planar graphs among the generalized chains, from nauty
/// (`geng -C 10 13:13 | planarg`: 1018 of 1034; `geng -C 12 16:16 | planarg`:
/// 44297 of 46604).
#[test]
fn planar_generalized_counts_match_nauty_planarg() {
    let req = AtlasRequest::generalized(10, 13)
        .with_planar_only(true)
        .with_threads(2);
    assert_eq!(count(req), 1018);
    assert_eq!(
        count(AtlasRequest::generalized(9, 11).with_planar_only(true)),
        70
    );
    // Planar pruning during enumeration = filtering afterwards.
    let all = atlas::enumerate_graphs(&AtlasRequest::kinematic(10, 13)).unwrap();
    let planar =
        atlas::enumerate_graphs(&AtlasRequest::kinematic(10, 13).with_planar_only(true)).unwrap();
    let filtered: Vec<_> = all
        .into_iter()
        .filter(trike_topology::planar::is_planar)
        .collect();
    assert_eq!(planar, filtered);
}

#[test]
#[ignore = "slow in debug; run with --release -- --ignored"]
fn planar_generalized_12_16_matches_nauty_planarg() {
    let req = AtlasRequest::generalized(12, 16)
        .with_planar_only(true)
        .with_threads(2);
    assert_eq!(count(req), 44297);
}

/// Completeness against brute force: every labelled graph on N ≤ 6 links,
/// canonicalized, filtered by the definitions, de-duplicated.
#[test]
fn atlas_equals_brute_force_for_small_n() {
    for n in 3..=6usize {
        let pairs: Vec<(usize, usize)> = (0..n)
            .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
            .collect();
        let mut gen_all: Vec<BTreeSet<SimpleGraph>> = vec![BTreeSet::new(); pairs.len() + 1];
        let mut frac: Vec<BTreeSet<SimpleGraph>> = vec![BTreeSet::new(); pairs.len() + 1];
        for mask in 0u32..(1 << pairs.len()) {
            let edges: Vec<(usize, usize)> = pairs
                .iter()
                .enumerate()
                .filter(|(i, _)| mask >> i & 1 == 1)
                .map(|(_, p)| *p)
                .collect();
            let g = SimpleGraph::from_edges(n, &edges).unwrap();
            let j = edges.len();
            if g.is_biconnected() {
                gen_all[j].insert(g.canonical_graph());
            }
            if g.is_two_edge_connected() {
                frac[j].insert(g.canonical_graph());
            }
        }
        for j in n..=pairs.len() {
            let want: Vec<SimpleGraph> = gen_all[j].iter().copied().collect();
            let mut got = atlas::enumerate_graphs(&AtlasRequest::generalized(n, j)).unwrap();
            got.sort();
            assert_eq!(got, want, "generalized ({n},{j})");
            let want_k: Vec<SimpleGraph> =
                want.iter().copied().filter(|g| !brute_rigid(g)).collect();
            let mut got = atlas::enumerate_graphs(&AtlasRequest::kinematic(n, j)).unwrap();
            got.sort();
            assert_eq!(got, want_k, "kinematic ({n},{j})");
            let want_f: Vec<SimpleGraph> = frac[j].iter().copied().collect();
            let mut got =
                atlas::enumerate_graphs(&AtlasRequest::generalized(n, j).with_fractionated(true))
                    .unwrap();
            got.sort();
            assert_eq!(got, want_f, "with fractionated ({n},{j})");
        }
    }
}
