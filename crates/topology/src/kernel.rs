//! Generation of 2-connected chains from their *kernels* (the multigraph of
//! the links of degree ≥ 3) and the distribution of binary links over the
//! kernel's edges. The method, its proofs and the rigidity pruning are in
//! docs/topology.md §2 ("Kernel generation").
//!
//! * A 2-connected simple graph G that is not a cycle has a unique kernel
//!   K(G): vertices = links of degree ≥ 3, one edge per *thread* (maximal path
//!   whose inner links are binary), weighted by its number of inner links.
//!   K(G) is loopless, 2-connected, of minimum degree ≥ 3, and
//!   `E(K) − V(K) = J − N`. G ≅ G' iff their weighted kernels are isomorphic.
//! * Kernels are enumerated level by level, `r = E − V = 1` (the theta
//!   multigraph) to `J − N`: every level-(r + 1) kernel is a level-r kernel
//!   plus one edge between two *points* (vertices, or new vertices on edges),
//!   since the last ear of an ear decomposition of G has its ends on the
//!   previous 2-connected graph. Kernels are stored as their *minimal
//!   realization* (each parallel class: one direct edge and paths of one
//!   binary link), a simple graph whose canonical form identifies the kernel.
//! * For each final kernel, every weighting with `Σ w = N − V(K)`, at most
//!   one weight 0 per parallel class, is listed once per orbit of the
//!   kernel's automorphism group (lexicographically greatest
//!   representative), with the group listed explicitly; kernels whose group
//!   exceeds [`GROUP_LIMIT`] elements de-duplicate by canonical form instead.

use crate::graph::{MAX_VERTICES, SimpleGraph};
use std::collections::HashSet;

/// Largest kernel group listed element by element for the orbit test.
pub(crate) const GROUP_LIMIT: usize = 20_000;

/// Pruning bounds applied while kernels are generated.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limits {
    /// Links N of the final chain.
    pub links: usize,
    /// Largest link degree allowed.
    pub max_degree: usize,
    /// Only planar kernels.
    pub planar: bool,
}

/// A loopless multigraph on at most 16 vertices: `mult[a][b]` parallel
/// edges between `a` and `b`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) struct Kernel {
    pub n: usize,
    pub mult: [[u8; MAX_VERTICES]; MAX_VERTICES],
}

impl Kernel {
    fn theta() -> Kernel {
        let mut k = Kernel {
            n: 2,
            mult: [[0; MAX_VERTICES]; MAX_VERTICES],
        };
        k.mult[0][1] = 3;
        k.mult[1][0] = 3;
        k
    }

    pub fn degree(&self, v: usize) -> usize {
        self.mult[v][..self.n].iter().map(|&m| usize::from(m)).sum()
    }

    pub fn max_degree(&self) -> usize {
        (0..self.n).map(|v| self.degree(v)).max().unwrap_or(0)
    }

    pub fn min_degree(&self) -> usize {
        (0..self.n).map(|v| self.degree(v)).min().unwrap_or(0)
    }

    /// Vertices of the minimal simple realization: `n + Σ (mult − 1)`.
    pub fn realization_size(&self) -> usize {
        let mut s = self.n;
        for a in 0..self.n {
            for b in a + 1..self.n {
                s += usize::from(self.mult[a][b].saturating_sub(1));
            }
        }
        s
    }

    /// The minimal realization: kernel vertices first (same indices), then
    /// one binary link per extra parallel edge, class by class.
    pub fn realization(&self) -> Option<SimpleGraph> {
        if self.realization_size() > MAX_VERTICES {
            return None;
        }
        let mut g = SimpleGraph::new(self.n).ok()?;
        for a in 0..self.n {
            for b in a + 1..self.n {
                let m = self.mult[a][b];
                if m == 0 {
                    continue;
                }
                g.add_edge(a, b).ok()?;
                for _ in 1..m {
                    let x = g.add_vertex().ok()?;
                    g.add_edge(a, x).ok()?;
                    g.add_edge(x, b).ok()?;
                }
            }
        }
        Some(g)
    }

    /// The kernel of a minimal realization (links of degree ≥ 3 in index
    /// order; every binary link joins two of them). Also returns the index
    /// of each realization vertex in the kernel (`usize::MAX` for binary).
    pub fn from_realization(s: &SimpleGraph) -> (Kernel, Vec<usize>) {
        let n = s.n();
        let mut idx = vec![usize::MAX; n];
        let mut k = Kernel {
            n: 0,
            mult: [[0; MAX_VERTICES]; MAX_VERTICES],
        };
        for (v, slot) in idx.iter_mut().enumerate() {
            if s.degree(v) >= 3 {
                *slot = k.n;
                k.n += 1;
            }
        }
        for v in 0..n {
            let nb = s.neighbours(v);
            if idx[v] == usize::MAX {
                let a = nb.trailing_zeros() as usize;
                let b = (nb & (nb - 1)).trailing_zeros() as usize;
                k.add_edge(idx[a], idx[b]);
            } else {
                let mut rest = nb;
                while rest != 0 {
                    let w = rest.trailing_zeros() as usize;
                    rest &= rest - 1;
                    if w > v && idx[w] != usize::MAX {
                        k.add_edge(idx[v], idx[w]);
                    }
                }
            }
        }
        (k, idx)
    }

    fn add_edge(&mut self, a: usize, b: usize) {
        self.mult[a][b] += 1;
        self.mult[b][a] += 1;
    }

    /// Replaces one `a–b` edge by `a–x–b` through a new vertex `x`.
    fn subdivide(&mut self, a: usize, b: usize) -> Option<usize> {
        if self.n >= MAX_VERTICES || self.mult[a][b] == 0 {
            return None;
        }
        let x = self.n;
        self.n += 1;
        self.mult[a][b] -= 1;
        self.mult[b][a] -= 1;
        self.add_edge(a, x);
        self.add_edge(x, b);
        Some(x)
    }

    /// Pairs `a < b` joined by at least one edge, in lexicographic order.
    pub fn classes(&self) -> Vec<(usize, usize, usize)> {
        let mut out = Vec::new();
        for a in 0..self.n {
            for b in a + 1..self.n {
                if self.mult[a][b] > 0 {
                    out.push((a, b, usize::from(self.mult[a][b])));
                }
            }
        }
        out
    }

    /// Every kernel of the next level, one edge added between two points,
    /// for one pair of points per orbit of the group generated by `gens`
    /// (vertex permutations of this kernel): the pairs of one orbit give
    /// isomorphic kernels. Points are the vertices `0..n` and the classes
    /// (`n + index` in [`Kernel::classes`] order).
    fn children(&self, gens: &[Vec<u8>], out: &mut Vec<Kernel>) {
        let n = self.n;
        let classes = self.classes();
        let root = self.pair_orbit_roots(&classes, gens);
        let points = n + classes.len();
        let first = |p: usize, q: usize| root[p * points + q] == p * points + q;
        // vertex – vertex
        for u in 0..n {
            for v in u + 1..n {
                if first(u, v) {
                    let mut k = *self;
                    k.add_edge(u, v);
                    out.push(k);
                }
            }
        }
        for (ci, &(a, b, m)) in classes.iter().enumerate() {
            // vertex – point on a–b
            for u in 0..n {
                if !first(u, n + ci) {
                    continue;
                }
                let mut k = *self;
                if let Some(x) = k.subdivide(a, b) {
                    k.add_edge(u, x);
                    out.push(k);
                }
            }
            if first(n + ci, n + ci) {
                // two points on one a–b edge: a–x–y–b plus x–y
                let mut k = *self;
                if let Some(x) = k.subdivide(a, b)
                    && let Some(y) = k.subdivide(x, b)
                {
                    k.add_edge(x, y);
                    out.push(k);
                }
                // points on two parallel a–b edges
                if m >= 2 {
                    let mut k = *self;
                    if let Some(x) = k.subdivide(a, b)
                        && let Some(y) = k.subdivide(a, b)
                    {
                        k.add_edge(x, y);
                        out.push(k);
                    }
                }
            }
            // points on edges of two different classes
            for (di, &(c, d, _)) in classes.iter().enumerate().skip(ci + 1) {
                if !first(n + ci, n + di) {
                    continue;
                }
                let mut k = *self;
                if let Some(x) = k.subdivide(a, b)
                    && let Some(y) = k.subdivide(c, d)
                {
                    k.add_edge(x, y);
                    out.push(k);
                }
            }
        }
    }

    /// Union–find orbits of unordered pairs of points `{p, q}` (index
    /// `p · P + q`, `p ≤ q`, P points) under `gens`: each index maps to the
    /// smallest index of its orbit.
    fn pair_orbit_roots(&self, classes: &[(usize, usize, usize)], gens: &[Vec<u8>]) -> Vec<usize> {
        let n = self.n;
        let points = n + classes.len();
        let mut parent: Vec<usize> = (0..points * points).collect();
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        let class_index = |a: usize, b: usize| {
            let key = (a.min(b), a.max(b));
            classes.binary_search_by(|&(x, y, _)| (x, y).cmp(&key)).ok()
        };
        for g in gens {
            // image of every point; a generator that is not an automorphism
            // (never, but never wrong) is skipped
            let img: Option<Vec<usize>> = (0..n)
                .map(|v| Some(usize::from(g[v])))
                .chain(classes.iter().map(|&(a, b, _)| {
                    class_index(usize::from(g[a]), usize::from(g[b])).map(|c| n + c)
                }))
                .collect();
            let Some(img) = img else {
                continue;
            };
            for p in 0..points {
                for q in p..points {
                    let (a, b) = (img[p].min(img[q]), img[p].max(img[q]));
                    let (x, y) = (
                        find(&mut parent, p * points + q),
                        find(&mut parent, a * points + b),
                    );
                    if x != y {
                        parent[x.max(y)] = x.min(y);
                    }
                }
            }
        }
        (0..points * points).map(|i| find(&mut parent, i)).collect()
    }

    fn within(&self, lim: &Limits) -> bool {
        self.n <= lim.links
            && self.realization_size() <= lim.links
            && self.max_degree() <= lim.max_degree
    }
}

/// The kernels with `E − V = r` (r ≥ 1) allowed by `lim`, as canonical
/// minimal realizations in decreasing order of canonical code.
pub(crate) fn kernels(r: usize, lim: &Limits) -> Vec<SimpleGraph> {
    let mut level: Vec<SimpleGraph> = Vec::new();
    let theta = Kernel::theta();
    if !theta.within(lim) {
        return level;
    }
    if let Some(g) = theta.realization() {
        level.push(g.canonical_graph());
    }
    let mut buf = Vec::new();
    for _ in 1..r {
        let mut set: HashSet<SimpleGraph> = HashSet::new();
        for s in &level {
            let (k, idx) = Kernel::from_realization(s);
            let gens = kernel_generators(s, &idx, k.n);
            buf.clear();
            k.children(&gens, &mut buf);
            for c in &buf {
                if !c.within(lim) {
                    continue;
                }
                let Some(g) = c.realization() else {
                    continue;
                };
                // Planarity passes to subgraphs: a non-planar kernel has
                // only non-planar descendants.
                if lim.planar && !crate::planar::is_planar(&g) {
                    continue;
                }
                set.insert(g.canonical_graph());
            }
        }
        level = set.into_iter().collect();
        level.sort_by_cached_key(|g| std::cmp::Reverse(g.code()));
    }
    level
}

/// Generators of the kernel's automorphism group as vertex permutations:
/// those of its realization's group restricted to the branch links (`idx`
/// maps realization vertices to kernel vertices).
fn kernel_generators(realization: &SimpleGraph, idx: &[usize], n: usize) -> Vec<Vec<u8>> {
    realization
        .canonical()
        .generators
        .iter()
        .map(|p| {
            let mut s = vec![0u8; n];
            for (v, &i) in idx.iter().enumerate() {
                if i != usize::MAX {
                    s[i] = idx[p[v]] as u8;
                }
            }
            s
        })
        .collect()
}

/// The vertex permutations of the kernel's automorphism group (identity
/// first), or `None` when the group has more than [`GROUP_LIMIT`] elements.
fn kernel_group(realization: &SimpleGraph, idx: &[usize], n: usize) -> Option<Vec<Vec<u8>>> {
    let gens = kernel_generators(realization, idx, n);
    let identity: Vec<u8> = (0..n as u8).collect();
    let mut seen: HashSet<Vec<u8>> = HashSet::new();
    seen.insert(identity.clone());
    let mut group = vec![identity];
    let mut i = 0;
    while i < group.len() {
        for g in &gens {
            let y: Vec<u8> = group[i].iter().map(|&x| g[usize::from(x)]).collect();
            if seen.insert(y.clone()) {
                if group.len() >= GROUP_LIMIT {
                    return None;
                }
                group.push(y);
            }
        }
        i += 1;
    }
    Some(group)
}

/// What the weighting of one kernel must satisfy.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Weighting {
    /// Binary links to distribute: N − V(K).
    pub binaries: usize,
    /// Reject chains with a rigid sub-chain.
    pub kinematic: bool,
}

/// A vertex set of the kernel that some weighting makes rigid: its copies
/// (bit per edge copy) and the rigidity threshold `3 (|B| − 1)`.
struct Dangerous {
    copies: u128,
    threshold: u32,
}

/// The chains of one kernel (given as its canonical minimal realization),
/// canonical, in decreasing order of canonical code.
pub(crate) fn chains_of_kernel(realization: &SimpleGraph, w: &Weighting) -> Vec<SimpleGraph> {
    let (k, idx) = Kernel::from_realization(realization);
    let classes = k.classes();
    let mut offsets = Vec::with_capacity(classes.len() + 1);
    let mut copies = 0usize;
    for &(_, _, m) in &classes {
        offsets.push(copies);
        copies += m;
    }
    offsets.push(copies);
    if copies > 128 {
        // Unreachable: E(K) ≤ J ≤ 91 for N ≤ 14 (`atlas::validate`), and
        // the copy masks are u128.
        debug_assert!(false, "kernel with {copies} edges");
        return Vec::new();
    }
    let group = kernel_group(realization, &idx, k.n);
    // For each group element, pre[c'] = the class mapped onto class c'.
    let class_of = |a: usize, b: usize| {
        let (a, b) = (a.min(b), a.max(b));
        classes.iter().position(|&(x, y, _)| (x, y) == (a, b))
    };
    let pre: Vec<Vec<usize>> = match &group {
        Some(gr) => gr
            .iter()
            .skip(1)
            .filter_map(|s| {
                let mut inv = vec![0usize; k.n];
                for (v, &sv) in s.iter().enumerate() {
                    inv[usize::from(sv)] = v;
                }
                classes
                    .iter()
                    .map(|&(a, b, _)| class_of(inv[a], inv[b]))
                    .collect::<Option<Vec<usize>>>()
            })
            .collect(),
        None => Vec::new(),
    };
    let dangerous = if w.kinematic {
        dangerous_sets(&k, &classes, &offsets)
    } else {
        (Vec::new(), Vec::new())
    };
    let mut state = Gen {
        k: &k,
        classes: &classes,
        offsets: &offsets,
        pre: &pre,
        dedup: group.is_none().then(HashSet::new),
        dangerous: &dangerous.0,
        by_class: &dangerous.1,
        kinematic: w.kinematic,
        weights: vec![0; copies],
        out: Vec::new(),
    };
    // Copies that must carry at least one binary link: all but the last of
    // each class (at most one direct joint per pair of links).
    let forced = copies - classes.len();
    if forced <= w.binaries {
        state.class(0, w.binaries, 0, 0);
    }
    let mut out = state.out;
    out.sort_by_cached_key(|g| std::cmp::Reverse(g.code()));
    out
}

/// The kernel vertex sets that could be rigid: `Σ_c (mult_c + 1) ≥ 3 (|B| − 1)`
/// over the classes inside B (`|B| ≥ 2`, B not all vertices), with, per class,
/// the indices of the sets containing it.
fn dangerous_sets(
    k: &Kernel,
    classes: &[(usize, usize, usize)],
    offsets: &[usize],
) -> (Vec<Dangerous>, Vec<Vec<usize>>) {
    let n = k.n;
    let size = 1usize << n;
    let full = size - 1;
    let mut maxc = vec![0u32; size];
    let mut sets = Vec::new();
    for s in 1..size {
        let low = s.trailing_zeros() as usize;
        let rest = s & (s - 1);
        let mut add = 0u32;
        let mut r = rest;
        while r != 0 {
            let w = r.trailing_zeros() as usize;
            r &= r - 1;
            let m = u32::from(k.mult[low][w]);
            if m > 0 {
                add += m + 1;
            }
        }
        maxc[s] = maxc[rest] + add;
        let b = s.count_ones();
        if b >= 2 && s != full && maxc[s] >= 3 * (b - 1) {
            let mut mask = 0u128;
            for (c, &(x, y, m)) in classes.iter().enumerate() {
                if s >> x & 1 == 1 && s >> y & 1 == 1 {
                    for i in offsets[c]..offsets[c] + m {
                        mask |= 1 << i;
                    }
                }
            }
            sets.push(Dangerous {
                copies: mask,
                threshold: 3 * (b - 1),
            });
        }
    }
    let mut by_class = vec![Vec::new(); classes.len()];
    for (i, d) in sets.iter().enumerate() {
        for (c, list) in by_class.iter_mut().enumerate() {
            if d.copies >> offsets[c] & 1 == 1 {
                list.push(i);
            }
        }
    }
    (sets, by_class)
}

struct Gen<'a> {
    k: &'a Kernel,
    classes: &'a [(usize, usize, usize)],
    offsets: &'a [usize],
    pre: &'a [Vec<usize>],
    dedup: Option<HashSet<SimpleGraph>>,
    dangerous: &'a [Dangerous],
    by_class: &'a [Vec<usize>],
    kinematic: bool,
    weights: Vec<u8>,
    out: Vec<SimpleGraph>,
}

impl Gen<'_> {
    /// Assigns class `c` onwards with `budget` binary links left;
    /// `zeros`/`ones` mark the copies of weight 0 and 1 so far.
    fn class(&mut self, c: usize, budget: usize, zeros: u128, ones: u128) {
        if c == self.classes.len() {
            if budget == 0 {
                self.leaf(zeros, ones);
            }
            return;
        }
        let m = self.classes[c].2;
        // copies after this class that must be ≥ 1
        let later_forced: usize = self.classes[c + 1..].iter().map(|x| x.2 - 1).sum();
        if budget < later_forced + (m - 1) {
            return;
        }
        let last_class = c + 1 == self.classes.len();
        self.copy(
            c,
            0,
            budget,
            later_forced,
            last_class,
            usize::MAX,
            zeros,
            ones,
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn copy(
        &mut self,
        c: usize,
        i: usize,
        budget: usize,
        later_forced: usize,
        last_class: bool,
        cap: usize,
        zeros: u128,
        ones: u128,
    ) {
        let m = self.classes[c].2;
        if i == m {
            if self.kinematic && self.rigid_now(c, zeros, ones) {
                return;
            }
            self.class(c + 1, budget, zeros, ones);
            return;
        }
        let pos = self.offsets[c] + i;
        let last_copy = i + 1 == m;
        // this class's later copies but its last are ≥ 1
        let need = later_forced + m.saturating_sub(2 + i);
        if budget < need {
            return;
        }
        let hi = (budget - need).min(cap);
        let lo = if last_copy { 0 } else { 1 };
        let bit = 1u128 << pos;
        for wgt in (lo..=hi).rev() {
            if last_class && last_copy && wgt != budget {
                continue;
            }
            self.weights[pos] = wgt as u8;
            let (z, o) = match wgt {
                0 => (zeros | bit, ones),
                1 => (zeros, ones | bit),
                _ => (zeros, ones),
            };
            self.copy(c, i + 1, budget - wgt, later_forced, last_class, wgt, z, o);
        }
    }

    /// Whether a set touched by class `c` is already rigid whatever the
    /// later classes get (their copies can only lower `F`).
    fn rigid_now(&self, c: usize, zeros: u128, ones: u128) -> bool {
        self.by_class[c].iter().any(|&i| {
            let d = &self.dangerous[i];
            2 * (d.copies & zeros).count_ones() + (d.copies & ones).count_ones() >= d.threshold
        })
    }

    fn leaf(&mut self, zeros: u128, ones: u128) {
        let n = self.k.n;
        if self.kinematic {
            // B = all kernel vertices: F = 3 (n − 1) − Σ c over light copies.
            let csum = 2 * zeros.count_ones() as i64 + ones.count_ones() as i64;
            let f = 3 * (n as i64 - 1) - csum;
            let heavy = self.weights.iter().any(|&x| x >= 2);
            if (heavy && f <= 0) || (!heavy && ones != 0 && f <= -1) {
                return;
            }
        }
        if self.dedup.is_none() && !self.is_greatest() {
            return;
        }
        let Some(g) = self.build() else {
            return;
        };
        let canon = g.canonical_graph();
        if let Some(set) = &mut self.dedup
            && !set.insert(canon)
        {
            return;
        }
        self.out.push(canon);
    }

    /// Whether the weighting is the lexicographically greatest of its orbit.
    fn is_greatest(&self) -> bool {
        let w = &self.weights;
        let off = self.offsets;
        for pre in self.pre {
            for (c2, &c1) in pre.iter().enumerate() {
                let a = &w[off[c1]..off[c1 + 1]];
                let b = &w[off[c2]..off[c2 + 1]];
                match a.cmp(b) {
                    std::cmp::Ordering::Greater => return false,
                    std::cmp::Ordering::Less => break,
                    std::cmp::Ordering::Equal => {}
                }
            }
        }
        true
    }

    /// The chain: kernel vertices first, then the binary links thread by
    /// thread.
    fn build(&self) -> Option<SimpleGraph> {
        let mut g = SimpleGraph::new(self.k.n).ok()?;
        for (c, &(a, b, m)) in self.classes.iter().enumerate() {
            for i in 0..m {
                let wgt = self.weights[self.offsets[c] + i];
                let mut prev = a;
                for _ in 0..wgt {
                    let x = g.add_vertex().ok()?;
                    g.add_edge(prev, x).ok()?;
                    prev = x;
                }
                g.add_edge(prev, b).ok()?;
            }
        }
        Some(g)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn lim(links: usize) -> Limits {
        Limits {
            links,
            max_degree: usize::MAX,
            planar: false,
        }
    }

    #[test]
    fn theta_realization_is_k4_minus_an_edge() {
        let t = Kernel::theta();
        let r = t.realization().unwrap();
        assert_eq!((r.n(), r.edge_count(), t.realization_size()), (4, 5, 4));
        let (back, idx) = Kernel::from_realization(&r);
        assert!(back == t);
        assert_eq!(idx, [0, 1, usize::MAX, usize::MAX]);
    }

    #[test]
    fn kernels_round_trip_and_keep_their_invariants() {
        for r in 1..=4 {
            for s in kernels(r, &lim(10)) {
                let (k, _) = Kernel::from_realization(&s);
                let edges: usize = k.classes().iter().map(|c| c.2).sum();
                assert_eq!(edges - k.n, r, "E − V");
                assert!(k.min_degree() >= 3);
                assert!(k.realization_size() <= 10);
                assert_eq!(k.realization().unwrap().canonical_graph(), s);
            }
        }
        // Level 2 (E = V + 2, degrees ≥ 3, so V ≤ 4): four parallel edges on
        // 2 links; on 3 links a–b and a–c doubled plus b–c; on 4 links K4
        // and the 4-cycle with two opposite edges doubled.
        let two = kernels(2, &lim(10));
        assert_eq!(two.len(), 4);
    }
}
