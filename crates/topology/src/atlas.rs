//! Number synthesis: the atlas of all non-isomorphic (N, J) chains.
//!
//! ## Definitions (links = vertices, joints = edges, simple graphs)
//! * **Generalized chain** (Yan 1998): connected, closed — every link on a
//!   loop, so every link has degree ≥ 2 — and without a cut link: a
//!   *2-connected* simple graph with N ≥ 3 vertices and J edges.
//! * **Planar DoF** of an (n, j) (sub)chain with revolute joints:
//!   `F = 3 (n − 1) − 2 j`.
//! * **Rigid (degenerate) sub-chain**: a set S of n ≥ 3 links, *not all the
//!   links of the chain*, whose induced sub-chain (the j joints with both ends
//!   in S) has `3 (n − 1) − 2 j ≤ 0` — a structure (triangle, 5-link 6-joint
//!   chain, ...) that moves as one rigid body.
//! * **Kinematic chain**: a chain with no rigid sub-chain.
//! * **Fractionated chain** (Tsai 2001, §"fractionated"): a chain that splits
//!   into two or more chains at one link — in the graph, a *cut vertex* (the
//!   separating link belongs to two blocks). Such chains are connected and
//!   bridgeless (every joint lies on a loop) but not 2-connected. With
//!   [`AtlasRequest::fractionated`] they are added to the atlas.
//!
//! ## Algorithm (docs/topology.md §2 has the proofs)
//! **Kernels** (every request without fractionated chains). A 2-connected
//! chain that is not a cycle is its *kernel* — the loopless 2-connected
//! multigraph of its links of degree ≥ 3, one edge per thread of binary
//! links — with each edge subdivided by its number of binary links; two
//! chains are isomorphic iff their weighted kernels are. Kernels with
//! `E − V = J − N` are built level by level from the theta multigraph (each
//! level adds one edge between two vertices or new points on edges — the
//! kernel view of adding an ear), de-duplicated by the canonical form of
//! their minimal simple realization, and pruned when they need more than N
//! links, exceed [`AtlasRequest::max_degree`], or are non-planar with
//! [`AtlasRequest::planar_only`]. On each final kernel the `N − V` binary
//! links are placed orderly: one placement per orbit of the kernel's
//! automorphism group (the lexicographically greatest). For kinematic
//! chains a rigid sub-chain is decided on the kernel — it is a set B of
//! branch links with `Σ c(w) ≥ 3 (|B| − 1)` over its threads, `c = 2, 1, 0`
//! for 0, 1, ≥ 2 binary links — and a partial placement that already makes a
//! set B (not all branch links) rigid is abandoned, since further threads
//! only add to the sum. Kernels are the units of work of the threads and of
//! the [`Shard`]s.
//!
//! **Ears** ([`enumerate_graphs_by_ears`]: fractionated requests, and the
//! test oracle). Ear decomposition with canonical de-duplication, level by
//! level. Every 2-connected graph is a cycle plus `J − N` *open ears* (paths
//! with new internal vertices between two distinct existing vertices;
//! Whitney), and removing the last ear of some decomposition leaves a
//! 2-connected graph; every connected bridgeless graph is the same with
//! *closed ears* (cycles hung on one vertex) also allowed (Robbins). Level
//! `t` holds every non-isomorphic graph with `t` ears and at most N vertices;
//! level `t + 1` is all ear extensions, canonicalized
//! ([`SimpleGraph::canonical_graph`]) and de-duplicated. The last ear must
//! bring the vertex count to exactly N. For kinematic chains the level sets
//! are pruned: an intermediate graph is a subgraph of the final one on a
//! subset of its vertices, and "no rigid sub-chain" only gets harder as
//! joints are added, so an intermediate graph with a rigid vertex set (other
//! than all N final links) has no kinematic descendant. Levels are split
//! over threads; each level is sorted, so the result is identical whatever
//! the thread count. With [`AtlasRequest::planar_only`], non-planar graphs
//! are pruned the same way (a subgraph of a planar graph is planar).

use crate::graph::{MAX_VERTICES, SimpleGraph};
use crate::kernel;
use std::collections::HashSet;

/// Largest N the atlas enumerates.
pub const MAX_ATLAS_LINKS: usize = 14;

/// Which chains an atlas lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChainClass {
    /// All generalized chains (2-connected; with fractionated chains: connected
    /// and bridgeless).
    Generalized,
    /// Only chains without a rigid sub-chain (planar criterion).
    Kinematic,
}

/// A number-synthesis request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct AtlasRequest {
    /// Number of links N.
    pub links: usize,
    /// Number of joints J.
    pub joints: usize,
    /// Generalized or kinematic chains.
    pub class: ChainClass,
    /// Also list fractionated chains (with a cut link).
    pub fractionated: bool,
    /// Only planar graphs ([`crate::planar::is_planar`]).
    pub planar_only: bool,
    /// Worker threads (0 is taken as 1). The result does not depend on it.
    pub threads: usize,
    /// Smallest link degree allowed (values ≤ 2 allow every chain; 3 or more
    /// excludes binary links).
    pub min_degree: usize,
    /// Largest link degree allowed (`None`: no bound; at least 2).
    pub max_degree: Option<usize>,
    /// Which part of the atlas to list ([`Shard::FULL`]: all of it).
    pub shard: Shard,
}

/// Part `index` of `count` of an atlas: the shards `0/count … (count−1)/count`
/// list disjoint runs of the atlas whose concatenation, in index order, is
/// the full atlas (same chains, same order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    /// Index of this part, `0 ≤ index < count`.
    pub index: usize,
    /// Number of parts (≥ 1).
    pub count: usize,
}

impl Shard {
    /// The whole atlas.
    pub const FULL: Shard = Shard { index: 0, count: 1 };
}

/// Progress of an enumeration, reported to the callback of
/// [`enumerate_graphs_with_progress`] after each kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Kernels (units of work) of this request processed so far.
    pub done: usize,
    /// Kernels of this request (this shard) in all.
    pub total: usize,
    /// Chains found so far.
    pub chains: usize,
}

impl AtlasRequest {
    /// Generalized (2-connected) chains, one thread.
    pub fn generalized(links: usize, joints: usize) -> Self {
        AtlasRequest {
            links,
            joints,
            class: ChainClass::Generalized,
            fractionated: false,
            planar_only: false,
            threads: 1,
            min_degree: 0,
            max_degree: None,
            shard: Shard::FULL,
        }
    }

    /// Non-fractionated kinematic chains, one thread.
    pub fn kinematic(links: usize, joints: usize) -> Self {
        AtlasRequest {
            class: ChainClass::Kinematic,
            ..AtlasRequest::generalized(links, joints)
        }
    }

    /// The same request with fractionated chains included or not.
    pub fn with_fractionated(self, fractionated: bool) -> Self {
        AtlasRequest {
            fractionated,
            ..self
        }
    }

    /// The same request restricted to planar graphs or not.
    pub fn with_planar_only(self, planar_only: bool) -> Self {
        AtlasRequest {
            planar_only,
            ..self
        }
    }

    /// The same request on `threads` threads.
    pub fn with_threads(self, threads: usize) -> Self {
        AtlasRequest { threads, ..self }
    }

    /// The same request with links of degree at least `min_degree`.
    pub fn with_min_degree(self, min_degree: usize) -> Self {
        AtlasRequest { min_degree, ..self }
    }

    /// The same request with links of degree at most `max_degree` (`None`:
    /// unbounded).
    pub fn with_max_degree(self, max_degree: Option<usize>) -> Self {
        AtlasRequest { max_degree, ..self }
    }

    /// The same request restricted to one shard.
    pub fn with_shard(self, shard: Shard) -> Self {
        AtlasRequest { shard, ..self }
    }
}

/// Errors of a number-synthesis request.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AtlasError {
    /// Fewer than 3 links: no simple closed chain exists.
    #[error("a closed chain needs at least 3 links; {links} requested")]
    TooFewLinks {
        /// N requested.
        links: usize,
    },
    /// More links than [`MAX_ATLAS_LINKS`].
    #[error("the atlas supports at most {max} links; {links} requested")]
    TooManyLinks {
        /// N requested.
        links: usize,
        /// The maximum.
        max: usize,
    },
    /// J < N: a closed chain has at least as many joints as links.
    #[error("a closed chain of {links} links needs at least {links} joints; {joints} requested")]
    TooFewJoints {
        /// N.
        links: usize,
        /// J.
        joints: usize,
    },
    /// J > N (N − 1) / 2: more joints than pairs of links.
    #[error("{links} links allow at most {max} joints in a simple chain; {joints} requested")]
    TooManyJoints {
        /// N.
        links: usize,
        /// J.
        joints: usize,
        /// N (N − 1) / 2.
        max: usize,
    },
    /// A degree bound no closed chain meets: maximum below 2, or minimum
    /// above maximum.
    #[error("no closed chain has link degrees in {min}..={max} (every link has at least 2 joints)")]
    DegreeBounds {
        /// Minimum degree requested.
        min: usize,
        /// Maximum degree requested.
        max: usize,
    },
    /// A shard `index/count` with `count = 0` or `index ≥ count`.
    #[error("shard {index}/{count} does not exist: shards are 0/n … (n−1)/n with n ≥ 1")]
    BadShard {
        /// Index requested.
        index: usize,
        /// Count requested.
        count: usize,
    },
}

/// One chain of an atlas.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AtlasChain {
    /// Canonical representative.
    pub graph: SimpleGraph,
    /// Order of its automorphism group.
    pub automorphisms: u64,
    /// Whether it has a cut link (only with fractionated chains requested).
    pub fractionated: bool,
}

impl AtlasChain {
    /// Link assortment (`[d]` = links of degree d).
    pub fn assortment(&self) -> Vec<usize> {
        self.graph.assortment()
    }
}

/// Planar Grübler DoF `3 (n − 1) − 2 j` of an (n, j) chain of revolute joints.
pub fn planar_dof(links: usize, joints: usize) -> i64 {
    3 * (links as i64 - 1) - 2 * joints as i64
}

/// Checks a request without enumerating (the errors of [`enumerate`]).
pub fn validate(req: &AtlasRequest) -> Result<(), AtlasError> {
    let (n, j) = (req.links, req.joints);
    if n < 3 {
        return Err(AtlasError::TooFewLinks { links: n });
    }
    if n > MAX_ATLAS_LINKS {
        return Err(AtlasError::TooManyLinks {
            links: n,
            max: MAX_ATLAS_LINKS,
        });
    }
    if j < n {
        return Err(AtlasError::TooFewJoints {
            links: n,
            joints: j,
        });
    }
    let max = n * (n - 1) / 2;
    if j > max {
        return Err(AtlasError::TooManyJoints {
            links: n,
            joints: j,
            max,
        });
    }
    if let Some(dmax) = req.max_degree
        && (dmax < 2 || req.min_degree > dmax)
    {
        return Err(AtlasError::DegreeBounds {
            min: req.min_degree,
            max: dmax,
        });
    }
    if req.shard.count == 0 || req.shard.index >= req.shard.count {
        return Err(AtlasError::BadShard {
            index: req.shard.index,
            count: req.shard.count,
        });
    }
    Ok(())
}

/// A rigid sub-chain of `g`: a vertex bitset S with |S| ≥ 3, S ≠ `exclude`,
/// and `3 (|S| − 1) − 2 e(S) ≤ 0`; the numerically smallest such bitset.
/// `buf` is scratch space.
fn rigid_set(g: &SimpleGraph, exclude: u16, buf: &mut Vec<u8>) -> Option<u16> {
    let n = g.n();
    let size = 1usize << n;
    buf.clear();
    buf.resize(size, 0);
    for s in 1..size {
        let low = s.trailing_zeros() as usize;
        let rest = s & (s - 1);
        let e = buf[rest] + (g.neighbours(low) & rest as u16).count_ones() as u8;
        buf[s] = e;
        let k = s.count_ones() as i64;
        if k >= 3 && 3 * (k - 1) <= 2 * i64::from(e) && s as u16 != exclude {
            return Some(s as u16);
        }
    }
    None
}

/// The rigid sub-chain of a chain, if any: the numerically smallest bitset of
/// n ≥ 3 links, not all of them, spanning j joints with `3 (n − 1) − 2 j ≤ 0`.
/// `None` means `g` is a kinematic chain.
pub fn rigid_subchain(g: &SimpleGraph) -> Option<u16> {
    let mut buf = Vec::new();
    rigid_set(g, g.all(), &mut buf)
}

/// Whether `g` is fractionated: connected with a cut link (cut vertex).
pub fn is_fractionated(g: &SimpleGraph) -> bool {
    g.is_connected() && g.cut_vertices() != 0
}

/// Enumerates the atlas: every non-isomorphic chain of the request, each
/// once, as its canonical representative, in atlas order (see
/// [`enumerate_graphs`]).
pub fn enumerate(req: &AtlasRequest) -> Result<Vec<AtlasChain>, AtlasError> {
    let graphs = enumerate_graphs(req)?;
    Ok(graphs
        .into_iter()
        .map(|g| {
            let c = g.canonical();
            AtlasChain {
                graph: c.graph,
                automorphisms: c.group_order(),
                fractionated: is_fractionated(&g),
            }
        })
        .collect())
}

/// Like [`enumerate`] but returns canonical graphs only (no automorphism
/// groups): the fast path for counting.
///
/// **Atlas order.** Without fractionated chains the chains are generated
/// from their kernels ([module docs](self)): grouped by kernel, kernels in
/// decreasing order of the canonical code of their minimal realization,
/// and within a kernel in decreasing order of canonical code (the single
/// J = N chain, the cycle, has no kernel). With fractionated chains the
/// ear enumeration [`enumerate_graphs_by_ears`] is used and the whole atlas
/// is in decreasing order of canonical code. Either order does not depend
/// on the thread count, and [`Shard`]s are consecutive runs of it.
pub fn enumerate_graphs(req: &AtlasRequest) -> Result<Vec<SimpleGraph>, AtlasError> {
    enumerate_graphs_with_progress(req, &|_| {})
}

/// [`enumerate_graphs`], calling `progress` (from the worker threads) after
/// each unit of work.
pub fn enumerate_graphs_with_progress(
    req: &AtlasRequest,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Vec<SimpleGraph>, AtlasError> {
    validate(req)?;
    if req.fractionated {
        return fractionated_atlas(req, progress);
    }
    let (n, r) = (req.links, req.joints - req.links);
    let max_degree = req.max_degree.unwrap_or(usize::MAX);
    let shard = req.shard;
    if r == 0 {
        // The N-cycle: every link binary; no rigid proper subset.
        let fits = req.min_degree <= 2 && max_degree >= 2 && shard.index == 0;
        let cycle = SimpleGraph::cycle(n)
            .ok()
            .filter(|c| fits && (!req.planar_only || crate::planar::is_planar(c)));
        let out: Vec<SimpleGraph> = cycle.map(|c| c.canonical_graph()).into_iter().collect();
        progress(Progress {
            done: 1,
            total: 1,
            chains: out.len(),
        });
        return Ok(out);
    }
    let lim = kernel::Limits {
        links: n,
        max_degree,
        planar: req.planar_only,
    };
    // Final kernels: E − V = J − N, and the degree bounds of the chain
    // (binary links have degree 2, kernel links their kernel degree).
    let all: Vec<SimpleGraph> = kernel::kernels(r, &lim)
        .into_iter()
        .filter(|s| {
            let (k, _) = kernel::Kernel::from_realization(s);
            let min = if k.n < n { 2 } else { k.min_degree() };
            min >= req.min_degree
        })
        .collect();
    let mine = shard_of(&all, n, shard);
    let w = kernel::Weighting {
        binaries: 0,
        kinematic: req.class == ChainClass::Kinematic,
    };
    let per_kernel = run_kernels(mine, n, w, req.threads.max(1), progress);
    Ok(per_kernel.into_iter().flatten().collect())
}

/// The kernels of shard `shard`: consecutive runs of `all`, cut where the
/// running sum of an estimate of each kernel's work (the number of ways to
/// place its binary links, `C(N − V + E − 1, E − 1)`) crosses `i/n` of the
/// total.
fn shard_of(all: &[SimpleGraph], links: usize, shard: Shard) -> &[SimpleGraph] {
    if shard.count <= 1 {
        return all;
    }
    let cost: Vec<f64> = all
        .iter()
        .map(|s| {
            let (k, _) = kernel::Kernel::from_realization(s);
            let edges: usize = k.classes().iter().map(|c| c.2).sum();
            let t = links - k.n;
            // C(t + e − 1, t), in floating point (an estimate only)
            (1..=t).fold(1.0f64, |acc, i| acc * (edges - 1 + i) as f64 / i as f64) + 1.0
        })
        .collect();
    let total: f64 = cost.iter().sum();
    let mut start = 0usize;
    let mut acc = 0.0f64;
    let mut bounds = vec![0usize; shard.count + 1];
    let mut next = 1usize;
    for (i, c) in cost.iter().enumerate() {
        while next < shard.count && acc >= total * next as f64 / shard.count as f64 {
            bounds[next] = i;
            next += 1;
        }
        acc += c;
        start = i + 1;
    }
    for b in bounds.iter_mut().skip(next) {
        *b = start;
    }
    bounds[shard.count] = all.len();
    &all[bounds[shard.index]..bounds[shard.index + 1]]
}

/// Chains of each kernel, in kernel order; kernels are handed to the
/// threads one at a time (the output does not depend on which thread ran
/// which kernel).
fn run_kernels(
    kernels: &[SimpleGraph],
    links: usize,
    w: kernel::Weighting,
    threads: usize,
    progress: &(dyn Fn(Progress) + Sync),
) -> Vec<Vec<SimpleGraph>> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let total = kernels.len();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let found = AtomicUsize::new(0);
    let work = || {
        let mut mine: Vec<(usize, Vec<SimpleGraph>)> = Vec::new();
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(s) = kernels.get(i) else {
                break;
            };
            let (k, _) = kernel::Kernel::from_realization(s);
            let wk = kernel::Weighting {
                binaries: links - k.n,
                ..w
            };
            let chains = kernel::chains_of_kernel(s, &wk);
            let chains_so_far = found.fetch_add(chains.len(), Ordering::Relaxed) + chains.len();
            let done_so_far = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(Progress {
                done: done_so_far,
                total,
                chains: chains_so_far,
            });
            mine.push((i, chains));
        }
        mine
    };
    let mut slots: Vec<Vec<SimpleGraph>> = vec![Vec::new(); total];
    if threads <= 1 || total < 2 {
        for (i, c) in work() {
            slots[i] = c;
        }
        return slots;
    }
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads.min(total)).map(|_| scope.spawn(work)).collect();
        for h in handles {
            // A panicking worker is a bug; propagate it.
            match h.join() {
                Ok(v) => {
                    for (i, c) in v {
                        slots[i] = c;
                    }
                }
                Err(p) => std::panic::resume_unwind(p),
            }
        }
    });
    slots
}

/// Fractionated requests: the ear enumeration, the degree bounds applied to
/// its output, the shard as a consecutive run of the sorted atlas.
fn fractionated_atlas(
    req: &AtlasRequest,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Vec<SimpleGraph>, AtlasError> {
    let max = req.max_degree.unwrap_or(usize::MAX);
    let all: Vec<SimpleGraph> = enumerate_graphs_by_ears(req)?
        .into_iter()
        .filter(|g| (0..g.n()).all(|v| (req.min_degree..=max).contains(&g.degree(v))))
        .collect();
    let (i, k) = (req.shard.index, req.shard.count);
    let (a, b) = (all.len() * i / k, all.len() * (i + 1) / k);
    let out = all[a..b].to_vec();
    progress(Progress {
        done: 1,
        total: 1,
        chains: out.len(),
    });
    Ok(out)
}

/// The reference enumeration by ear decomposition (module docs,
/// "Algorithm"), kept as an independent oracle of the kernel generation and
/// used for fractionated chains: every non-isomorphic chain of `req`,
/// canonical, in decreasing order of canonical code. Ignores the degree
/// bounds and the shard.
pub fn enumerate_graphs_by_ears(req: &AtlasRequest) -> Result<Vec<SimpleGraph>, AtlasError> {
    validate(req)?;
    let big_n = req.links;
    let ears = req.joints - req.links;
    let kinematic = req.class == ChainClass::Kinematic;
    let full = SimpleGraph::new(big_n).map(|g| g.all()).unwrap_or(0);
    let mut buf = Vec::new();
    let start = if ears == 0 { big_n } else { 3 };
    let mut level: Vec<SimpleGraph> = Vec::new();
    for k in start..=big_n {
        let Ok(c) = SimpleGraph::cycle(k) else {
            continue;
        };
        let exclude = if k == big_n { full } else { 0 };
        if kinematic && rigid_set(&c, exclude, &mut buf).is_some() {
            continue;
        }
        if req.planar_only && !crate::planar::is_planar(&c) {
            continue;
        }
        level.push(c.canonical_graph());
    }
    let threads = req.threads.max(1);
    for t in 0..ears {
        let last = t + 1 == ears;
        let ctx = Expand {
            big_n,
            last,
            kinematic,
            closed_ears: req.fractionated,
            planar_only: req.planar_only,
        };
        level = expand_level(&level, &ctx, threads);
    }
    level.sort_by_cached_key(|g| std::cmp::Reverse(g.code()));
    Ok(level)
}

struct Expand {
    big_n: usize,
    last: bool,
    kinematic: bool,
    closed_ears: bool,
    planar_only: bool,
}

fn expand_level(level: &[SimpleGraph], ctx: &Expand, threads: usize) -> Vec<SimpleGraph> {
    let mut all: Vec<SimpleGraph> = if threads <= 1 || level.len() < 2 {
        let mut set = HashSet::new();
        let mut buf = Scratch::default();
        for g in level {
            expand_one(g, ctx, &mut set, &mut buf);
        }
        set.into_iter().collect()
    } else {
        let chunk = level.len().div_ceil(threads);
        std::thread::scope(|scope| {
            let handles: Vec<_> = level
                .chunks(chunk)
                .map(|part| {
                    scope.spawn(move || {
                        let mut set = HashSet::new();
                        let mut buf = Scratch::default();
                        for g in part {
                            expand_one(g, ctx, &mut set, &mut buf);
                        }
                        set.into_iter().collect::<Vec<_>>()
                    })
                })
                .collect();
            let mut out = Vec::new();
            for h in handles {
                // A panicking worker is a bug; propagate it.
                match h.join() {
                    Ok(v) => out.extend(v),
                    Err(p) => std::panic::resume_unwind(p),
                }
            }
            out
        })
    };
    all.sort_unstable();
    all.dedup();
    all
}

/// All ear extensions of `g` allowed by `ctx`, canonicalized into `set`.
/// Only one vertex pair per orbit of `Aut(g)` is tried (extensions along
/// pairs of one orbit are isomorphic).
fn expand_one(g: &SimpleGraph, ctx: &Expand, set: &mut HashSet<SimpleGraph>, buf: &mut Scratch) {
    let n = g.n();
    if n > ctx.big_n || ctx.big_n > MAX_VERTICES {
        return;
    }
    let gens = g.canonical().generators;
    let pair_root = pair_orbit_roots(n, &gens);
    let room = ctx.big_n - n;
    let m_range = if ctx.last { room..=room } else { 0..=room };
    for u in 0..n {
        for v in u..n {
            if u == v && !ctx.closed_ears {
                continue;
            }
            // the pair must be the smallest of its orbit
            if pair_root[u * n + v] != u * n + v {
                continue;
            }
            for m in m_range.clone() {
                if u == v && m < 2 {
                    continue;
                }
                if u != v && m == 0 && g.has_edge(u, v) {
                    continue;
                }
                if ctx.kinematic && ear_makes_rigid(g, u, v, m, n + m == ctx.big_n, buf) {
                    continue;
                }
                let Some(h) = add_ear(g, u, v, m) else {
                    continue;
                };
                // Planarity is inherited by subgraphs: prune as soon as lost.
                if ctx.planar_only && !crate::planar::is_planar(&h) {
                    continue;
                }
                set.insert(h.canonical_graph());
            }
        }
    }
}

/// Orbits of unordered vertex pairs `{u, v}` (index `u·n + v`, `u ≤ v`)
/// under the group generated by `gens`: each index maps to the smallest
/// index of its orbit.
fn pair_orbit_roots(n: usize, gens: &[Vec<usize>]) -> Vec<usize> {
    let mut parent: Vec<usize> = (0..n * n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for g in gens {
        for u in 0..n {
            for v in u..n {
                let (a, b) = (g[u].min(g[v]), g[u].max(g[v]));
                let (x, y) = (find(&mut parent, u * n + v), find(&mut parent, a * n + b));
                if x != y {
                    parent[x.max(y)] = x.min(y);
                }
            }
        }
    }
    (0..n * n).map(|i| find(&mut parent, i)).collect()
}

/// Scratch buffers of the incremental rigidity test.
#[derive(Default)]
struct Scratch {
    masks: Vec<u16>,
    edges: Vec<u8>,
}

/// Whether adding the ear (`u`…`v` through `m` new links) to `g`, which has
/// no rigid vertex set, creates one. A minimal rigid set contains a new joint,
/// hence (new links being binary) the whole ear with `u` and `v`: it is
/// `S' ∪ ear` for an old set `S' ∋ u, v`, with `|S| = |S'| + m` and
/// `e(S) = e(S') + m + 1`, rigid iff `3 |S'| − 2 e(S') + m ≤ 5`. When the new
/// graph has all N links, `S' = V(g)` (all links) is not a sub-chain.
fn ear_makes_rigid(
    g: &SimpleGraph,
    u: usize,
    v: usize,
    m: usize,
    full: bool,
    s: &mut Scratch,
) -> bool {
    let must: u16 = (1 << u) | (1 << v);
    let rest_mask = g.all() & !must;
    let rest: Vec<usize> = (0..g.n()).filter(|&w| rest_mask & (1 << w) != 0).collect();
    let size = 1usize << rest.len();
    s.masks.clear();
    s.masks.resize(size, 0);
    s.edges.clear();
    s.edges.resize(size, 0);
    let base_e = g.edges_within(must) as i64;
    let base_k = i64::from(must.count_ones());
    let m = m as i64;
    let rigid = |k: i64, e: i64| 3 * k - 2 * e + m <= 5;
    if rigid(base_k, base_e) && !(full && rest.is_empty()) {
        return true;
    }
    for i in 1..size {
        let b = i.trailing_zeros() as usize;
        let prev = i & (i - 1);
        let w = rest[b];
        let sub = s.masks[prev] | (1 << w);
        s.masks[i] = sub;
        let e = s.edges[prev] + (g.neighbours(w) & (s.masks[prev] | must)).count_ones() as u8;
        s.edges[i] = e;
        let k = base_k + i64::from(i.count_ones());
        if rigid(k, base_e + i64::from(e)) && !(full && i == size - 1) {
            return true;
        }
    }
    false
}

/// `g` plus a path of `m` new vertices from `u` to `v` (an edge if `m = 0`).
fn add_ear(g: &SimpleGraph, u: usize, v: usize, m: usize) -> Option<SimpleGraph> {
    let mut h = *g;
    let mut prev = u;
    for _ in 0..m {
        let w = h.add_vertex().ok()?;
        h.add_edge(prev, w).ok()?;
        prev = w;
    }
    h.add_edge(prev, v).ok()?;
    Some(h)
}

/// The (N, J) chains of the paper's Table 1, in its row order.
pub const TABLE1_CHAINS: [(usize, usize); 4] = [(8, 9), (8, 10), (9, 10), (9, 11)];

/// One row of the reconstructed Table 1.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Table1Row {
    /// N.
    pub links: usize,
    /// J.
    pub joints: usize,
    /// Planar DoF `3 (N − 1) − 2 J`.
    pub planar_dof: i64,
    /// Generalized (2-connected) chains.
    pub generalized: usize,
    /// Kinematic chains (no rigid sub-chain), non-fractionated.
    pub kinematic: usize,
    /// Kinematic chains including fractionated ones.
    pub kinematic_with_fractionated: usize,
}

/// Computes the counts behind the paper's Table 1 for [`TABLE1_CHAINS`].
pub fn table1(threads: usize) -> Result<Vec<Table1Row>, AtlasError> {
    TABLE1_CHAINS
        .iter()
        .map(|&(n, j)| {
            let count = |req: AtlasRequest| -> Result<usize, AtlasError> {
                Ok(enumerate_graphs(&req.with_threads(threads))?.len())
            };
            Ok(Table1Row {
                links: n,
                joints: j,
                planar_dof: planar_dof(n, j),
                generalized: count(AtlasRequest::generalized(n, j))?,
                kinematic: count(AtlasRequest::kinematic(n, j))?,
                kinematic_with_fractionated: count(
                    AtlasRequest::kinematic(n, j).with_fractionated(true),
                )?,
            })
        })
        .collect()
}
