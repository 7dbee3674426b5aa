//! Simple graphs of chains as bitsets: canonical labelling, automorphisms,
//! link assortment, connectivity tests and McKay's graph6 format.
//!
//! A [`SimpleGraph`] has at most [`MAX_VERTICES`] vertices (links); vertex
//! `v`'s neighbours are the bits of a `u16`. Parallel joints cannot be
//! represented: a generalized chain is a simple graph.
//!
//! ## Canonical form
//! [`SimpleGraph::canonical`] is an exhaustive individualization–refinement
//! search: the vertex set is refined to the coarsest *equitable* ordered
//! partition (cells split by the number of neighbours in each other cell,
//! starting from one cell — which immediately separates degrees), then the
//! first smallest non-singleton cell is individualized vertex by vertex,
//! recursively. Every leaf (discrete partition) is a labelling; the labelling
//! whose relabelled upper-triangle adjacency bit string is lexicographically
//! greatest is canonical. The search tree is isomorphism-invariant, so a leaf
//! giving the same relabelled graph as the first or the best leaf yields an
//! automorphism; these are kept as generators and prune the search: a child
//! `w` of a node whose individualized vertices are fixed by some found
//! automorphisms is skipped when those automorphisms map it to an already
//! explored child (its subtree holds the same relabelled graphs). The found
//! automorphisms generate the whole group (as in McKay's nauty, whose
//! method this follows without its invariants and refinements of the trace).
//! The full group ([`Canonical::automorphisms`]) is their closure, so its
//! cost is `|Aut|`; canonical forms and orbits do not need it.

use std::fmt;

/// Largest number of vertices a [`SimpleGraph`] holds.
pub const MAX_VERTICES: usize = 16;

/// Errors building, reading or writing a [`SimpleGraph`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GraphError {
    /// More vertices than [`MAX_VERTICES`].
    #[error("a graph holds at most {max} vertices; {n} requested")]
    TooManyVertices {
        /// Requested count.
        n: usize,
        /// The maximum.
        max: usize,
    },
    /// A vertex index at or beyond the vertex count.
    #[error("vertex {v} does not exist in a graph with {n} vertices")]
    VertexOutOfRange {
        /// Offending index.
        v: usize,
        /// Vertex count.
        n: usize,
    },
    /// An edge from a vertex to itself.
    #[error("edge from vertex {v} to itself")]
    SelfLoop {
        /// The vertex.
        v: usize,
    },
    /// The edge already exists (a simple graph has no parallel edges).
    #[error("edge {a}-{b} already exists (parallel joints are not a simple graph)")]
    DuplicateEdge {
        /// One end.
        a: usize,
        /// Other end.
        b: usize,
    },
    /// A malformed graph6 string.
    #[error("invalid graph6 string: {reason}")]
    Graph6 {
        /// What is wrong.
        reason: String,
    },
}

/// An undirected simple graph on `n ≤ 16` vertices, stored as adjacency
/// bitsets. Equality is equality of labelled graphs; compare
/// [`SimpleGraph::canonical_graph`]s for isomorphism.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SimpleGraph {
    n: u8,
    adj: [u16; MAX_VERTICES],
}

impl fmt::Debug for SimpleGraph {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "SimpleGraph({} {:?})", self.n, self.edges())
    }
}

/// Canonical labelling and automorphism group of a graph.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Canonical {
    /// The canonical representative (isomorphic graphs give equal ones).
    pub graph: SimpleGraph,
    /// `labelling[v]` is the canonical label of vertex `v`.
    pub labelling: Vec<usize>,
    /// Automorphisms found by the search, as permutations `p` (`v ↦ p[v]`);
    /// they generate the automorphism group (empty for the trivial group).
    pub generators: Vec<Vec<usize>>,
    /// The vertices individualized on the way to the first leaf of the
    /// search: a base of the group (only the identity fixes them all).
    pub base: Vec<usize>,
}

impl Canonical {
    /// Every automorphism, sorted (identity first): the closure of
    /// [`Canonical::generators`]. Costs `O(|Aut| · n · generators)`.
    pub fn automorphisms(&self) -> Vec<Vec<usize>> {
        let n = self.labelling.len();
        let identity: Vec<usize> = (0..n).collect();
        let mut group: std::collections::BTreeSet<Vec<usize>> =
            [identity.clone()].into_iter().collect();
        let mut frontier = vec![identity];
        while let Some(x) = frontier.pop() {
            for g in &self.generators {
                let y: Vec<usize> = (0..n).map(|v| g[x[v]]).collect();
                if group.insert(y.clone()) {
                    frontier.push(y);
                }
            }
        }
        group.into_iter().collect()
    }

    /// Order of the automorphism group, without listing it: the product
    /// over the base `b_1, b_2, …` of the orbit length of `b_k` under the
    /// generators fixing `b_1 … b_(k−1)` (the search is depth-first along the
    /// first path, so those generate each pointwise stabilizer, as in nauty).
    pub fn group_order(&self) -> u64 {
        let n = self.labelling.len();
        let mut order: u64 = 1;
        for k in 0..self.base.len() {
            let root = orbit_roots(n, &self.generators, &self.base[..k]);
            let b = self.base[k];
            let len = (0..n).filter(|&v| root[v] == root[b]).count() as u64;
            order = order.saturating_mul(len);
        }
        order
    }

    /// Orbits of the vertices under the automorphism group, each sorted, in
    /// order of their smallest vertex.
    pub fn orbits(&self) -> Vec<Vec<usize>> {
        let n = self.labelling.len();
        let root = orbit_roots(n, &self.generators, &[]);
        let mut out: Vec<Vec<usize>> = Vec::new();
        for v in 0..n {
            if root[v] == v {
                out.push((0..n).filter(|&w| root[w] == v).collect());
            }
        }
        out
    }
}

/// Union–find orbits of the group generated by those `gens` fixing every
/// vertex of `fixed`: `root[v]` is the smallest vertex of `v`'s orbit.
fn orbit_roots(n: usize, gens: &[Vec<usize>], fixed: &[usize]) -> Vec<usize> {
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for g in gens {
        if fixed.iter().any(|&v| g[v] != v) {
            continue;
        }
        for (v, &gv) in g.iter().enumerate().take(n) {
            let (a, b) = (find(&mut parent, v), find(&mut parent, gv));
            if a != b {
                let (lo, hi) = (a.min(b), a.max(b));
                parent[hi] = lo;
            }
        }
    }
    (0..n).map(|v| find(&mut parent, v)).collect()
}

impl SimpleGraph {
    /// The empty graph on `n` vertices.
    pub fn new(n: usize) -> Result<Self, GraphError> {
        if n > MAX_VERTICES {
            return Err(GraphError::TooManyVertices {
                n,
                max: MAX_VERTICES,
            });
        }
        Ok(SimpleGraph {
            n: n as u8,
            adj: [0; MAX_VERTICES],
        })
    }

    /// A graph from an edge list.
    pub fn from_edges(n: usize, edges: &[(usize, usize)]) -> Result<Self, GraphError> {
        let mut g = SimpleGraph::new(n)?;
        for &(a, b) in edges {
            g.add_edge(a, b)?;
        }
        Ok(g)
    }

    /// The cycle `0-1-…-(n−1)-0` (`3 ≤ n ≤ 16`; smaller `n` gives a path).
    pub fn cycle(n: usize) -> Result<Self, GraphError> {
        let mut g = SimpleGraph::new(n)?;
        for i in 1..n {
            g.add_edge(i - 1, i)?;
        }
        if n >= 3 {
            g.add_edge(n - 1, 0)?;
        }
        Ok(g)
    }

    /// Adds the edge `a–b`.
    pub fn add_edge(&mut self, a: usize, b: usize) -> Result<(), GraphError> {
        let n = self.n();
        for v in [a, b] {
            if v >= n {
                return Err(GraphError::VertexOutOfRange { v, n });
            }
        }
        if a == b {
            return Err(GraphError::SelfLoop { v: a });
        }
        if self.has_edge(a, b) {
            return Err(GraphError::DuplicateEdge { a, b });
        }
        self.adj[a] |= 1 << b;
        self.adj[b] |= 1 << a;
        Ok(())
    }

    /// Adds a vertex joined to nothing and returns it; errors when full.
    pub fn add_vertex(&mut self) -> Result<usize, GraphError> {
        let n = self.n();
        if n >= MAX_VERTICES {
            return Err(GraphError::TooManyVertices {
                n: n + 1,
                max: MAX_VERTICES,
            });
        }
        self.n += 1;
        Ok(n)
    }

    /// Number of vertices.
    pub fn n(&self) -> usize {
        usize::from(self.n)
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.adj[..self.n()]
            .iter()
            .map(|a| a.count_ones() as usize)
            .sum::<usize>()
            / 2
    }

    /// Whether `a–b` is an edge (false for out-of-range vertices).
    pub fn has_edge(&self, a: usize, b: usize) -> bool {
        a < self.n() && b < self.n() && self.adj[a] & (1 << b) != 0
    }

    /// Neighbours of `v` as a bitset (0 for out-of-range vertices).
    pub fn neighbours(&self, v: usize) -> u16 {
        if v < self.n() { self.adj[v] } else { 0 }
    }

    /// Degree of `v`.
    pub fn degree(&self, v: usize) -> usize {
        self.neighbours(v).count_ones() as usize
    }

    /// Edges `(a, b)` with `a < b`, in lexicographic order.
    pub fn edges(&self) -> Vec<(usize, usize)> {
        let n = self.n();
        let mut out = Vec::new();
        for a in 0..n {
            for b in a + 1..n {
                if self.has_edge(a, b) {
                    out.push((a, b));
                }
            }
        }
        out
    }

    /// Link assortment: `assortment[d]` is the number of vertices of degree
    /// `d` (length = maximum degree + 1; empty for the empty vertex set).
    pub fn assortment(&self) -> Vec<usize> {
        let n = self.n();
        let max = (0..n).map(|v| self.degree(v)).max();
        let Some(max) = max else {
            return Vec::new();
        };
        let mut out = vec![0; max + 1];
        for v in 0..n {
            out[self.degree(v)] += 1;
        }
        out
    }

    /// Bitset of all vertices.
    pub fn all(&self) -> u16 {
        if self.n() == 16 {
            u16::MAX
        } else {
            (1u16 << self.n) - 1
        }
    }

    /// Vertices reachable from the lowest vertex of `within` using only
    /// vertices of `within`.
    fn reach(&self, within: u16) -> u16 {
        if within == 0 {
            return 0;
        }
        let start = within & within.wrapping_neg();
        let mut seen = start;
        let mut frontier = start;
        while frontier != 0 {
            let v = frontier.trailing_zeros() as usize;
            frontier &= frontier - 1;
            let new = self.adj[v] & within & !seen;
            seen |= new;
            frontier |= new;
        }
        seen
    }

    /// Whether the graph is connected (the empty graph is).
    pub fn is_connected(&self) -> bool {
        self.reach(self.all()) == self.all()
    }

    /// Cut vertices (articulation points), as a bitset.
    pub fn cut_vertices(&self) -> u16 {
        let all = self.all();
        let mut out = 0;
        for v in 0..self.n() {
            let rest = all & !(1 << v);
            if rest != 0 && self.reach(rest) != rest {
                out |= 1 << v;
            }
        }
        out
    }

    /// 2-connected: at least 3 vertices, connected, no cut vertex.
    pub fn is_biconnected(&self) -> bool {
        self.n() >= 3 && self.is_connected() && self.cut_vertices() == 0
    }

    /// Bridgeless and connected with at least 3 vertices (every edge on a
    /// cycle; the closed chains that may have cut vertices).
    pub fn is_two_edge_connected(&self) -> bool {
        if self.n() < 3 || !self.is_connected() {
            return false;
        }
        let mut h = *self;
        for (a, b) in self.edges() {
            h.adj[a] &= !(1 << b);
            h.adj[b] &= !(1 << a);
            let ok = h.is_connected();
            h.adj[a] |= 1 << b;
            h.adj[b] |= 1 << a;
            if !ok {
                return false;
            }
        }
        true
    }

    /// Number of edges with both ends in the bitset `s`.
    pub fn edges_within(&self, s: u16) -> usize {
        let mut t = s;
        let mut sum = 0;
        while t != 0 {
            let v = t.trailing_zeros() as usize;
            t &= t - 1;
            sum += (self.adj[v] & s).count_ones() as usize;
        }
        sum / 2
    }

    /// The graph relabelled by `perm` (vertex `v` becomes `perm[v]`);
    /// `perm` must be a permutation of `0..n`.
    pub fn relabel(&self, perm: &[usize]) -> Result<SimpleGraph, GraphError> {
        let n = self.n();
        let mut seen = 0u32;
        if perm.len() != n {
            return Err(GraphError::VertexOutOfRange { v: perm.len(), n });
        }
        for &p in perm {
            if p >= n || seen & (1 << p) != 0 {
                return Err(GraphError::VertexOutOfRange { v: p, n });
            }
            seen |= 1 << p;
        }
        let mut g = SimpleGraph::new(n)?;
        for (a, b) in self.edges() {
            g.adj[perm[a]] |= 1 << perm[b];
            g.adj[perm[b]] |= 1 << perm[a];
        }
        Ok(g)
    }

    /// Canonical labelling and generators of the automorphism group.
    pub fn canonical(&self) -> Canonical {
        let mut s = Search::new(self);
        s.run();
        let (graph, labelling) = match s.best {
            Some((_, g, lab)) => (g, lab),
            None => (*self, (0..self.n()).collect()),
        };
        let mut generators = s.autos;
        generators.sort();
        generators.dedup();
        Canonical {
            graph,
            labelling,
            generators,
            base: s.first_path,
        }
    }

    /// The canonical representative only (`canonical().graph`).
    pub fn canonical_graph(&self) -> SimpleGraph {
        self.canonical().graph
    }

    /// Whether two graphs are isomorphic.
    pub fn is_isomorphic(&self, other: &SimpleGraph) -> bool {
        self.n == other.n
            && self.edge_count() == other.edge_count()
            && self.assortment() == other.assortment()
            && self.canonical_graph() == other.canonical_graph()
    }

    /// The upper-triangle adjacency bits, row by row, as an integer (first
    /// pair most significant): the key the canonical form maximizes.
    pub fn code(&self) -> u128 {
        let n = self.n();
        let mut c: u128 = 0;
        for i in 0..n {
            for j in i + 1..n {
                c = (c << 1) | u128::from(self.adj[i] >> j & 1);
            }
        }
        c
    }

    /// McKay's graph6 encoding (no header, no newline).
    pub fn to_graph6(&self) -> String {
        let n = self.n();
        let mut out = String::new();
        out.push(char::from(63 + self.n));
        let mut acc = 0u8;
        let mut k = 0;
        for j in 1..n {
            for i in 0..j {
                acc = (acc << 1) | u8::from(self.has_edge(i, j));
                k += 1;
                if k == 6 {
                    out.push(char::from(63 + acc));
                    acc = 0;
                    k = 0;
                }
            }
        }
        if k > 0 {
            out.push(char::from(63 + (acc << (6 - k))));
        }
        out
    }

    /// Parses one graph6 string (an optional `>>graph6<<` header and
    /// surrounding whitespace are accepted; padding bits must be zero).
    pub fn from_graph6(s: &str) -> Result<SimpleGraph, GraphError> {
        let bad = |reason: String| GraphError::Graph6 { reason };
        let s = s.trim();
        let s = s.strip_prefix(">>graph6<<").unwrap_or(s);
        let bytes = s.as_bytes();
        let Some(&first) = bytes.first() else {
            return Err(bad("empty string".into()));
        };
        if let Some(pos) = bytes.iter().position(|b| !(63..=126).contains(b)) {
            return Err(bad(format!(
                "byte {pos} (0x{:02x}) is outside 63..=126",
                bytes[pos]
            )));
        }
        if first == 126 {
            return Err(bad(format!(
                "a vertex count of 63 or more is beyond the {MAX_VERTICES}-vertex limit"
            )));
        }
        let n = usize::from(first - 63);
        let mut g = SimpleGraph::new(n)?;
        let bits = n * n.saturating_sub(1) / 2;
        let need = bits.div_ceil(6);
        let body = &bytes[1..];
        if body.len() != need {
            return Err(bad(format!(
                "{n} vertices need {need} data bytes, found {}",
                body.len()
            )));
        }
        let bit = |k: usize| (body[k / 6] - 63) >> (5 - k % 6) & 1 == 1;
        let mut k = 0;
        for j in 1..n {
            for i in 0..j {
                if bit(k) {
                    g.adj[i] |= 1 << j;
                    g.adj[j] |= 1 << i;
                }
                k += 1;
            }
        }
        for p in k..need * 6 {
            if bit(p) {
                return Err(bad("non-zero padding bits".into()));
            }
        }
        Ok(g)
    }
}

/// Individualization–refinement search with automorphism pruning.
struct Search<'a> {
    g: &'a SimpleGraph,
    /// First leaf: relabelled graph and inverse labelling.
    first: Option<(SimpleGraph, Vec<usize>)>,
    /// Best leaf: code, relabelled graph, labelling.
    best: Option<(u128, SimpleGraph, Vec<usize>)>,
    /// Inverse of the best labelling.
    best_inv: Vec<usize>,
    /// Automorphisms found.
    autos: Vec<Vec<usize>>,
    /// Individualized vertices of the current node.
    path: Vec<usize>,
    /// Individualized vertices of the first leaf.
    first_path: Vec<usize>,
}

impl<'a> Search<'a> {
    fn new(g: &'a SimpleGraph) -> Self {
        Search {
            g,
            first: None,
            best: None,
            best_inv: Vec::new(),
            autos: Vec::new(),
            path: Vec::new(),
            first_path: Vec::new(),
        }
    }

    fn run(&mut self) {
        let all = self.g.all();
        if all == 0 {
            self.best = Some((0, *self.g, Vec::new()));
            return;
        }
        let mut start = Cells {
            c: [0; MAX_VERTICES],
            len: 1,
        };
        start.c[0] = all;
        self.node(start);
    }

    fn node(&mut self, cells: Cells) {
        let cells = refine(self.g, cells);
        let target = cells
            .iter()
            .enumerate()
            .filter(|(_, c)| c.count_ones() > 1)
            .min_by_key(|(i, c)| (c.count_ones(), *i))
            .map(|(i, _)| i);
        let Some(t) = target else {
            self.leaf(&cells);
            return;
        };
        let n = self.g.n();
        let mut explored: u16 = 0;
        // Orbits of the stabilizer of the path, recomputed when new
        // automorphisms have been found.
        let mut root: Vec<usize> = Vec::new();
        let mut root_autos = 0usize;
        let mut rest = cells[t];
        while rest != 0 {
            let v = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            if explored != 0 && !self.autos.is_empty() {
                if root_autos != self.autos.len() {
                    root = orbit_roots(n, &self.autos, &self.path);
                    root_autos = self.autos.len();
                }
                let mut e = explored;
                let mut same = false;
                while e != 0 {
                    let w = e.trailing_zeros() as usize;
                    e &= e - 1;
                    same |= root[w] == root[v];
                }
                if same {
                    continue;
                }
            }
            explored |= 1 << v;
            let mut next = Cells {
                c: [0; MAX_VERTICES],
                len: cells.len + 1,
            };
            next.c[..t].copy_from_slice(&cells.c[..t]);
            next.c[t] = 1u16 << v;
            next.c[t + 1] = cells.c[t] & !(1u16 << v);
            next.c[t + 2..cells.len + 1].copy_from_slice(&cells.c[t + 1..cells.len]);
            self.path.push(v);
            self.node(next);
            self.path.pop();
        }
    }

    fn leaf(&mut self, cells: &[u16]) {
        let n = self.g.n();
        let mut lab = vec![0usize; n];
        for (i, c) in cells.iter().enumerate() {
            lab[c.trailing_zeros() as usize] = i;
        }
        let mut h = SimpleGraph {
            n: self.g.n,
            adj: [0; MAX_VERTICES],
        };
        for v in 0..n {
            let mut nb = self.g.adj[v];
            while nb != 0 {
                let w = nb.trailing_zeros() as usize;
                nb &= nb - 1;
                h.adj[lab[v]] |= 1 << lab[w];
            }
        }
        let inverse = |lab: &[usize]| {
            let mut inv = vec![0usize; lab.len()];
            for (v, &l) in lab.iter().enumerate() {
                inv[l] = v;
            }
            inv
        };
        let Some((first_graph, first_inv)) = &self.first else {
            self.first_path = self.path.clone();
            self.best_inv = inverse(&lab);
            self.first = Some((h, self.best_inv.clone()));
            self.best = Some((h.code(), h, lab));
            return;
        };
        // q(G) = p(G) for labellings p, q means v ↦ p⁻¹(q(v)) is an automorphism.
        if h == *first_graph {
            let a: Vec<usize> = (0..n).map(|v| first_inv[lab[v]]).collect();
            self.autos.push(a);
            return;
        }
        let code = h.code();
        let best_code = self.best.as_ref().map_or(0, |b| b.0);
        if code > best_code {
            self.best_inv = inverse(&lab);
            self.best = Some((code, h, lab));
        } else if code == best_code {
            let a: Vec<usize> = (0..n).map(|v| self.best_inv[lab[v]]).collect();
            self.autos.push(a);
        }
    }
}

/// An ordered partition of the vertices: `len` cells as bitsets.
#[derive(Clone, Copy)]
struct Cells {
    c: [u16; MAX_VERTICES],
    len: usize,
}

impl std::ops::Deref for Cells {
    type Target = [u16];
    fn deref(&self) -> &[u16] {
        &self.c[..self.len]
    }
}

/// Refines an ordered partition to the coarsest equitable one finer than it:
/// each cell is split by the number of neighbours its vertices have in a
/// splitter cell, fragments ordered by that number; repeated until stable.
/// Depends only on the cell order and adjacency, so it commutes with
/// relabelling.
fn refine(g: &SimpleGraph, mut cells: Cells) -> Cells {
    let n = g.n();
    let mut changed = true;
    while changed {
        changed = false;
        let mut s = 0;
        while s < cells.len {
            // A discrete partition splits no further.
            if cells.len == n {
                return cells;
            }
            let splitter = cells.c[s];
            let mut next = Cells {
                c: [0; MAX_VERTICES],
                len: 0,
            };
            let single = splitter & splitter.wrapping_sub(1) == 0;
            let nb_single = g.adj[splitter.trailing_zeros() as usize % MAX_VERTICES];
            for &c in cells.iter() {
                if c & c.wrapping_sub(1) == 0 {
                    next.c[next.len] = c;
                    next.len += 1;
                    continue;
                }
                if single {
                    // counts 0 (non-neighbours) then 1 (neighbours)
                    let (zero, one) = (c & !nb_single, c & nb_single);
                    for part in [zero, one] {
                        if part != 0 {
                            next.c[next.len] = part;
                            next.len += 1;
                        }
                    }
                    changed |= zero != 0 && one != 0;
                    continue;
                }
                // bucket by neighbour count in splitter
                let mut buckets = [0u16; MAX_VERTICES + 1];
                let mut rest = c;
                let mut used = 0u32;
                while rest != 0 {
                    let v = rest.trailing_zeros() as usize;
                    rest &= rest - 1;
                    let k = (g.adj[v] & splitter).count_ones() as usize;
                    buckets[k] |= 1 << v;
                    used |= 1 << k;
                }
                if used.count_ones() > 1 {
                    changed = true;
                }
                let mut u = used;
                while u != 0 {
                    let k = u.trailing_zeros() as usize;
                    u &= u - 1;
                    next.c[next.len] = buckets[k];
                    next.len += 1;
                }
            }
            cells = next;
            s += 1;
        }
    }
    cells
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn four_cycle_graph6() {
        let g = SimpleGraph::cycle(4).unwrap();
        let h = SimpleGraph::from_graph6("Cr").unwrap();
        assert!(g.is_isomorphic(&h));
        assert_eq!(SimpleGraph::from_graph6(&h.to_graph6()).unwrap(), h);
    }

    #[test]
    fn refine_separates_degrees() {
        let g = SimpleGraph::from_edges(4, &[(0, 1), (1, 2), (1, 3)]).unwrap();
        let mut start = Cells {
            c: [0; MAX_VERTICES],
            len: 1,
        };
        start.c[0] = g.all();
        assert_eq!(refine(&g, start).len(), 2);
    }
}
