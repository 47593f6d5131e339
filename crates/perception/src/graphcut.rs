//! Graph-cut segmentation of an image from hard seeds (thesis Alg. 6, step 4:
//! `(Y_FI, Y_BI) = graphcut(X_I, S_FI, S_BI)`).
//!
//! The thesis used the graph cut of \[109\], which applies "the min-cut/max-flow
//! algorithms outlined in \[10, 11, 87\]" — Boykov & Jolly's interactive
//! segmentation energy minimised with the Boykov–Kolmogorov (BK) max-flow. This
//! module has both:
//!
//! * [`FlowGraph`] — a general directed s-t graph with BK max-flow (Boykov &
//!   Kolmogorov, "An Experimental Comparison of Min-Cut/Max-Flow Algorithms
//!   for Energy Minimization in Vision", PAMI 2004): two search trees grown
//!   from the terminals, augmentation, adoption of orphans, with the
//!   timestamp/distance heuristic of Kolmogorov's `maxflow` library. Arcs are
//!   stored contiguously per node (built once, on the first
//!   [`FlowGraph::maxflow`]), capacities in `f32`, `f32::INFINITY` for hard
//!   constraints; the flow value is accumulated in `f64`.
//! * [`graph_cut`] — the standard Boykov–Jolly energy on a 4- or 8-connected
//!   pixel grid of a greyscale or RGB image: n-links
//!   `λ · exp(−‖I_p − I_q‖² / (2σ²)) / dist(p, q)` with σ² the image's mean
//!   squared 4-neighbour difference, t-links infinite for the hard seeds
//!   (foreground to the source, background to the sink) and, for unseeded
//!   pixels, optional intensity/colour-histogram data terms
//!   `μ · −ln Pr(I_p | seeds)` learnt from the seeds;
//!   [`graph_cut_with_background`] adds a background-difference term
//!   against the same camera's image of the empty scene (not in Alg. 6).
//!
//! No maintained Rust crate offers a BK max-flow for image grids (a general
//! Edmonds–Karp, e.g. `pathfinding`'s, is orders of magnitude too slow on a
//! 640×480 grid), so it is written here.

use image::{GrayImage, RgbImage};

use crate::error::{PerceptionError, Result};
use crate::shape2d::BinaryMask;

const NONE: u32 = u32::MAX;
const TERMINAL: u32 = u32::MAX - 1;
const ORPHAN: u32 = u32::MAX - 2;

/// A directed s-t flow graph solved by the Boykov–Kolmogorov max-flow
/// (the min-cut engine of Alg. 6, step 4).
///
/// Usage follows Kolmogorov's `maxflow` library: add nodes' terminal
/// capacities with [`add_tweights`](Self::add_tweights) and pairwise
/// capacities with [`add_edge`](Self::add_edge), then call
/// [`maxflow`](Self::maxflow) and read the cut with
/// [`is_source_side`](Self::is_source_side).
///
/// ```
/// use afford_perception::graphcut::FlowGraph;
/// let mut g = FlowGraph::new(2);
/// g.add_tweights(0, 3.0, 0.0).unwrap(); // s → 0 capacity 3
/// g.add_tweights(1, 0.0, 2.0).unwrap(); // 1 → t capacity 2
/// g.add_edge(0, 1, 1.0, 0.0).unwrap(); // 0 → 1 capacity 1
/// assert_eq!(g.maxflow(), 1.0);
/// assert!(g.is_source_side(0) && !g.is_source_side(1));
/// ```
#[derive(Clone, Debug)]
pub struct FlowGraph {
    n: usize,
    // Edges as added: (i, j, cap i→j, cap j→i); moved into the arcs on solve.
    edges: Vec<(u32, u32, f32, f32)>,
    // Residual terminal capacity: > 0 from the source, < 0 to the sink.
    tr_cap: Vec<f32>,
    // Constant part of the flow from add_tweights (both terminal links of a node).
    base_flow: f64,
    // CSR arcs.
    first: Vec<u32>,
    head: Vec<u32>,
    sister: Vec<u32>,
    r_cap: Vec<f32>,
    // Search trees.
    parent: Vec<u32>,
    is_sink: Vec<bool>,
    ts: Vec<u32>,
    dist: Vec<u32>,
    active: Vec<bool>,
    flow: Option<f64>,
}

fn check_cap(name: &str, c: f32, allow_inf: bool) -> Result<()> {
    if c.is_nan() || c < 0.0 || (!allow_inf && c.is_infinite()) {
        let what = if allow_inf {
            "≥ 0 (or +∞)"
        } else {
            "finite and ≥ 0"
        };
        return Err(PerceptionError::InvalidInput(format!(
            "graph cut: `{name}` must be {what}, got {c}"
        )));
    }
    Ok(())
}

impl FlowGraph {
    /// A graph of `n_nodes` nodes with no arcs (Alg. 6, step 4).
    pub fn new(n_nodes: usize) -> Self {
        FlowGraph {
            n: n_nodes,
            edges: Vec::new(),
            tr_cap: vec![0.0; n_nodes],
            base_flow: 0.0,
            first: Vec::new(),
            head: Vec::new(),
            sister: Vec::new(),
            r_cap: Vec::new(),
            parent: Vec::new(),
            is_sink: Vec::new(),
            ts: Vec::new(),
            dist: Vec::new(),
            active: Vec::new(),
            flow: None,
        }
    }

    /// As [`new`](Self::new), reserving room for `n_edges` edges.
    pub fn with_capacity(n_nodes: usize, n_edges: usize) -> Self {
        let mut g = Self::new(n_nodes);
        g.edges.reserve(n_edges);
        g
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.n
    }

    fn check_node(&self, name: &str, i: usize) -> Result<()> {
        if i >= self.n {
            return Err(PerceptionError::InvalidInput(format!(
                "graph cut: node `{name}` = {i} out of range (graph has {} nodes)",
                self.n
            )));
        }
        if self.flow.is_some() {
            return Err(PerceptionError::InvalidInput(
                "graph cut: the graph was already solved; build a new one".into(),
            ));
        }
        Ok(())
    }

    /// Adds the arcs `i → j` with capacity `cap` and `j → i` with `rev_cap`
    /// (finite, ≥ 0). Parallel edges add up; `i == j` is ignored.
    pub fn add_edge(&mut self, i: usize, j: usize, cap: f32, rev_cap: f32) -> Result<()> {
        self.check_node("i", i)?;
        self.check_node("j", j)?;
        check_cap("cap", cap, false)?;
        check_cap("rev_cap", rev_cap, false)?;
        if i != j && (cap > 0.0 || rev_cap > 0.0) {
            if self.edges.len() >= (u32::MAX / 2 - 2) as usize {
                return Err(PerceptionError::InvalidInput("graph cut: too many edges".into()));
            }
            self.edges.push((i as u32, j as u32, cap, rev_cap));
        }
        Ok(())
    }

    /// Adds terminal capacities `s → i` (`cap_source`) and `i → t`
    /// (`cap_sink`), each ≥ 0, `f32::INFINITY` for a hard constraint (a
    /// seed). Calls accumulate; a node tied infinitely to both terminals is an
    /// error.
    pub fn add_tweights(&mut self, i: usize, cap_source: f32, cap_sink: f32) -> Result<()> {
        self.check_node("i", i)?;
        check_cap("cap_source", cap_source, true)?;
        check_cap("cap_sink", cap_sink, true)?;
        let old = self.tr_cap[i];
        // Both infinite, or infinite against an earlier opposite infinity.
        let both_inf = (cap_source.is_infinite() && (cap_sink.is_infinite() || old == f32::NEG_INFINITY))
            || (cap_sink.is_infinite() && old == f32::INFINITY);
        if both_inf {
            return Err(PerceptionError::InvalidInput(format!(
                "graph cut: node {i} is tied infinitely to both the source and the sink (conflicting seeds)"
            )));
        }
        // Keep only the difference; the common part always flows (Kolmogorov's trick).
        let (src, snk) = if old > 0.0 {
            (cap_source + old, cap_sink)
        } else {
            (cap_source, cap_sink - old)
        };
        self.base_flow += src.min(snk) as f64;
        self.tr_cap[i] = if src.is_infinite() {
            f32::INFINITY
        } else if snk.is_infinite() {
            f32::NEG_INFINITY
        } else {
            src - snk
        };
        Ok(())
    }

    fn build_arcs(&mut self) {
        let n = self.n;
        let m = self.edges.len();
        let mut deg = vec![0u32; n + 1];
        for &(i, j, _, _) in &self.edges {
            deg[i as usize] += 1;
            deg[j as usize] += 1;
        }
        let mut first = vec![0u32; n + 1];
        for k in 0..n {
            first[k + 1] = first[k] + deg[k];
        }
        let mut fill: Vec<u32> = first[..n].to_vec();
        let mut head = vec![0u32; 2 * m];
        let mut sister = vec![0u32; 2 * m];
        let mut r_cap = vec![0f32; 2 * m];
        for &(i, j, c, rc) in &self.edges {
            let a = fill[i as usize];
            fill[i as usize] += 1;
            let b = fill[j as usize];
            fill[j as usize] += 1;
            head[a as usize] = j;
            head[b as usize] = i;
            sister[a as usize] = b;
            sister[b as usize] = a;
            r_cap[a as usize] = c;
            r_cap[b as usize] = rc;
        }
        self.edges = Vec::new();
        self.first = first;
        self.head = head;
        self.sister = sister;
        self.r_cap = r_cap;
    }

    /// Computes the maximum s-t flow (= the minimum cut's capacity) with the
    /// BK algorithm and keeps the cut. Calling it again returns the same value.
    pub fn maxflow(&mut self) -> f64 {
        if let Some(f) = self.flow {
            return f;
        }
        self.build_arcs();
        let n = self.n;
        self.parent = vec![NONE; n];
        self.is_sink = vec![false; n];
        self.ts = vec![0; n];
        self.dist = vec![0; n];
        self.active = vec![false; n];
        let mut queue: std::collections::VecDeque<u32> = std::collections::VecDeque::new();
        let mut orphans: std::collections::VecDeque<u32> = std::collections::VecDeque::new();
        for i in 0..n {
            let c = self.tr_cap[i];
            if c != 0.0 {
                self.is_sink[i] = c < 0.0;
                self.parent[i] = TERMINAL;
                self.dist[i] = 1;
                self.active[i] = true;
                queue.push_back(i as u32);
            }
        }
        let mut flow = self.base_flow;
        let mut time: u32 = 0;
        let mut current: Option<u32> = None;
        loop {
            // Pick the node to grow from: the last one if it still has a tree.
            let mut i = None;
            if let Some(c) = current {
                self.active[c as usize] = false;
                if self.parent[c as usize] != NONE {
                    i = Some(c);
                }
            }
            if i.is_none() {
                while let Some(c) = queue.pop_front() {
                    self.active[c as usize] = false;
                    if self.parent[c as usize] != NONE {
                        i = Some(c);
                        break;
                    }
                }
            }
            let Some(i) = i else { break };
            let iu = i as usize;
            // Growth.
            let mut found: Option<u32> = None; // arc from the source tree to the sink tree
            let (a0, a1) = (self.first[iu], self.first[iu + 1]);
            if !self.is_sink[iu] {
                for a in a0..a1 {
                    if self.r_cap[a as usize] <= 0.0 {
                        continue;
                    }
                    let j = self.head[a as usize] as usize;
                    if self.parent[j] == NONE {
                        self.is_sink[j] = false;
                        self.parent[j] = self.sister[a as usize];
                        self.ts[j] = self.ts[iu];
                        self.dist[j] = self.dist[iu] + 1;
                        if !self.active[j] {
                            self.active[j] = true;
                            queue.push_back(j as u32);
                        }
                    } else if self.is_sink[j] {
                        found = Some(a);
                        break;
                    } else if self.ts[j] <= self.ts[iu] && self.dist[j] > self.dist[iu] {
                        self.parent[j] = self.sister[a as usize];
                        self.ts[j] = self.ts[iu];
                        self.dist[j] = self.dist[iu] + 1;
                    }
                }
            } else {
                for a in a0..a1 {
                    let sa = self.sister[a as usize];
                    if self.r_cap[sa as usize] <= 0.0 {
                        continue;
                    }
                    let j = self.head[a as usize] as usize;
                    if self.parent[j] == NONE {
                        self.is_sink[j] = true;
                        self.parent[j] = sa;
                        self.ts[j] = self.ts[iu];
                        self.dist[j] = self.dist[iu] + 1;
                        if !self.active[j] {
                            self.active[j] = true;
                            queue.push_back(j as u32);
                        }
                    } else if !self.is_sink[j] {
                        found = Some(sa);
                        break;
                    } else if self.ts[j] <= self.ts[iu] && self.dist[j] > self.dist[iu] {
                        self.parent[j] = sa;
                        self.ts[j] = self.ts[iu];
                        self.dist[j] = self.dist[iu] + 1;
                    }
                }
            }
            time = time.wrapping_add(1);
            if time == 0 {
                // Timestamps wrapped (after 4·10⁹ growth steps): reset them.
                self.ts.iter_mut().for_each(|t| *t = 0);
                time = 1;
            }
            match found {
                Some(a) => {
                    self.active[iu] = true; // being processed, not queued
                    current = Some(i);
                    flow += self.augment(a, &mut orphans);
                    self.adopt(&mut orphans, &mut queue, time);
                }
                None => current = None,
            }
        }
        self.flow = Some(flow);
        flow
    }

    /// Augments along source → tail(a) → a → head(a) → sink; returns the bottleneck.
    fn augment(&mut self, middle: u32, orphans: &mut std::collections::VecDeque<u32>) -> f64 {
        let m = middle as usize;
        let tail = self.head[self.sister[m] as usize] as usize;
        let hd = self.head[m] as usize;
        let mut b = self.r_cap[m];
        // Source side.
        let mut i = tail;
        loop {
            let pa = self.parent[i];
            if pa == TERMINAL {
                break;
            }
            b = b.min(self.r_cap[self.sister[pa as usize] as usize]);
            i = self.head[pa as usize] as usize;
        }
        b = b.min(self.tr_cap[i]);
        // Sink side.
        let mut i = hd;
        loop {
            let pa = self.parent[i];
            if pa == TERMINAL {
                break;
            }
            b = b.min(self.r_cap[pa as usize]);
            i = self.head[pa as usize] as usize;
        }
        b = b.min(-self.tr_cap[i]);
        // Push b.
        self.r_cap[self.sister[m] as usize] += b;
        self.r_cap[m] -= b;
        let mut i = tail;
        loop {
            let pa = self.parent[i];
            if pa == TERMINAL {
                break;
            }
            let sp = self.sister[pa as usize] as usize;
            self.r_cap[pa as usize] += b;
            self.r_cap[sp] -= b;
            if self.r_cap[sp] <= 0.0 {
                self.r_cap[sp] = 0.0;
                self.parent[i] = ORPHAN;
                orphans.push_front(i as u32);
            }
            i = self.head[pa as usize] as usize;
        }
        self.tr_cap[i] -= b;
        if self.tr_cap[i] <= 0.0 {
            self.tr_cap[i] = 0.0;
            self.parent[i] = ORPHAN;
            orphans.push_front(i as u32);
        }
        let mut i = hd;
        loop {
            let pa = self.parent[i];
            if pa == TERMINAL {
                break;
            }
            let sp = self.sister[pa as usize] as usize;
            self.r_cap[sp] += b;
            self.r_cap[pa as usize] -= b;
            if self.r_cap[pa as usize] <= 0.0 {
                self.r_cap[pa as usize] = 0.0;
                self.parent[i] = ORPHAN;
                orphans.push_front(i as u32);
            }
            i = self.head[pa as usize] as usize;
        }
        self.tr_cap[i] += b;
        if self.tr_cap[i] >= 0.0 {
            self.tr_cap[i] = 0.0;
            self.parent[i] = ORPHAN;
            orphans.push_front(i as u32);
        }
        b as f64
    }

    /// Adoption stage: finds new parents for the orphans or frees them.
    fn adopt(
        &mut self,
        orphans: &mut std::collections::VecDeque<u32>,
        queue: &mut std::collections::VecDeque<u32>,
        time: u32,
    ) {
        while let Some(i) = orphans.pop_front() {
            let iu = i as usize;
            let sink = self.is_sink[iu];
            let (a0, a1) = (self.first[iu], self.first[iu + 1]);
            let mut best: Option<(u32, u32)> = None; // (arc, distance)
            for a in a0..a1 {
                // Residual capacity towards i from j (source tree) or from i to j (sink tree).
                let cap = if sink {
                    self.r_cap[a as usize]
                } else {
                    self.r_cap[self.sister[a as usize] as usize]
                };
                if cap <= 0.0 {
                    continue;
                }
                let j0 = self.head[a as usize] as usize;
                if self.is_sink[j0] != sink || self.parent[j0] == NONE {
                    continue;
                }
                // Is j0 rooted at the terminal?
                let mut d: u32 = 0;
                let mut j = j0;
                let rooted = loop {
                    if self.ts[j] == time {
                        d += self.dist[j];
                        break true;
                    }
                    let pa = self.parent[j];
                    d += 1;
                    if pa == TERMINAL {
                        self.ts[j] = time;
                        self.dist[j] = 1;
                        break true;
                    }
                    if pa == ORPHAN {
                        break false;
                    }
                    j = self.head[pa as usize] as usize;
                };
                if rooted {
                    if best.is_none_or(|(_, bd)| d < bd) {
                        best = Some((a, d));
                    }
                    // Mark the path with distances.
                    let mut j = j0;
                    let mut dd = d;
                    while self.ts[j] != time {
                        self.ts[j] = time;
                        self.dist[j] = dd;
                        dd -= 1;
                        j = self.head[self.parent[j] as usize] as usize;
                    }
                }
            }
            if let Some((a, d)) = best {
                self.parent[iu] = a;
                self.ts[iu] = time;
                self.dist[iu] = d + 1;
            } else {
                // Free the orphan; its children become orphans, neighbours that
                // could regrow into it become active.
                for a in a0..a1 {
                    let j = self.head[a as usize] as usize;
                    if self.is_sink[j] != sink {
                        continue;
                    }
                    let pa = self.parent[j];
                    if pa == NONE {
                        continue;
                    }
                    let cap = if sink {
                        self.r_cap[a as usize]
                    } else {
                        self.r_cap[self.sister[a as usize] as usize]
                    };
                    if cap > 0.0 && !self.active[j] {
                        self.active[j] = true;
                        queue.push_back(j as u32);
                    }
                    if pa != TERMINAL && pa != ORPHAN && self.head[pa as usize] as usize == iu {
                        self.parent[j] = ORPHAN;
                        orphans.push_back(j as u32);
                    }
                }
                self.parent[iu] = NONE;
            }
        }
    }

    /// Whether node `i` is on the source side of the minimum cut found by
    /// [`maxflow`](Self::maxflow): reachable from the source in the residual
    /// graph. Before `maxflow`, or for `i` out of range, `false`.
    pub fn is_source_side(&self, i: usize) -> bool {
        self.flow.is_some() && i < self.n && self.parent[i] != NONE && !self.is_sink[i]
    }

    /// [`is_source_side`](Self::is_source_side) of every node.
    pub fn source_side(&self) -> Vec<bool> {
        (0..self.n).map(|i| self.is_source_side(i)).collect()
    }
}

/// Pixel neighbourhood of the grid graph (Alg. 6, step 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Connectivity {
    /// Horizontal and vertical neighbours.
    Four,
    /// Also the diagonals (n-links divided by √2).
    Eight,
}

/// Hard seed of a pixel (Alg. 6, step 4: S_FI and S_BI).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Seed {
    /// Not seeded: decided by the cut.
    Unknown,
    /// Foreground seed, tied infinitely to the source.
    Foreground,
    /// Background seed, tied infinitely to the sink.
    Background,
}

/// Per-pixel seeds, row-major (Alg. 6, step 4).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SeedMap {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// `width·height` seeds.
    pub data: Vec<Seed>,
}

impl SeedMap {
    /// All pixels unseeded.
    pub fn new(width: u32, height: u32) -> Self {
        SeedMap {
            width,
            height,
            data: vec![Seed::Unknown; width as usize * height as usize],
        }
    }

    /// Sets a pixel's seed; pixels outside the image are ignored.
    pub fn set(&mut self, u: i64, v: i64, seed: Seed) {
        if u >= 0 && v >= 0 && u < self.width as i64 && v < self.height as i64 {
            self.data[(v * self.width as i64 + u) as usize] = seed;
        }
    }

    /// Number of pixels with the given seed.
    pub fn count(&self, seed: Seed) -> usize {
        self.data.iter().filter(|&&s| s == seed).count()
    }
}

/// An 8-bit image to segment: greyscale (Katana Bumblebee intensity) or RGB
/// (Kinect, Flea) (Alg. 6 input X_I ⊂ ℝ¹ or ℝ³).
#[derive(Clone, Copy, Debug)]
pub enum ImageRef<'a> {
    /// One channel.
    Gray(&'a GrayImage),
    /// Three channels.
    Rgb(&'a RgbImage),
}

impl<'a> ImageRef<'a> {
    /// `(width, height)`.
    pub fn dimensions(&self) -> (u32, u32) {
        match self {
            ImageRef::Gray(g) => g.dimensions(),
            ImageRef::Rgb(c) => c.dimensions(),
        }
    }

    fn channels(&self) -> usize {
        match self {
            ImageRef::Gray(_) => 1,
            ImageRef::Rgb(_) => 3,
        }
    }

    fn raw(&self) -> &'a [u8] {
        match *self {
            ImageRef::Gray(g) => g.as_raw(),
            ImageRef::Rgb(c) => c.as_raw(),
        }
    }
}

/// Graph-cut settings (Alg. 6, step 4). The energy is
/// `E(L) = μ·Σ_p D_p(L_p) + λ·Σ_{p~q} w_pq·[L_p ≠ L_q]` with hard seeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraphCutParams {
    /// Pixel neighbourhood. Default [`Connectivity::Eight`].
    pub connectivity: Connectivity,
    /// λ, weight of the n-links (boundary term). Default 1.
    pub smoothness: f64,
    /// μ, weight of the histogram data term of unseeded pixels; 0 = seeds
    /// and boundary only. Default 0: on the rendered frames, where the seeds
    /// cover nearly all of the object, μ = 0.3 let the cut leak into
    /// table-coloured regions (worst IoU 0.74 instead of 0.96).
    pub data_weight: f64,
    /// Histogram bins per channel for the data term (2–256). Default 32.
    pub bins: usize,
    /// σ of the n-link weights in intensity units; `None` = √(mean squared
    /// 4-neighbour difference) of the image. Default `None`.
    pub sigma: Option<f64>,
    /// μ_B, weight of the background-difference data term of unseeded
    /// pixels (not in Alg. 6; [`graph_cut_with_background`]); 0 = off.
    /// Default 0.
    pub background_weight: f64,
}

impl Default for GraphCutParams {
    fn default() -> Self {
        GraphCutParams {
            connectivity: Connectivity::Eight,
            smoothness: 1.0,
            data_weight: 0.0,
            bins: 32,
            sigma: None,
            background_weight: 0.0,
        }
    }
}

/// Result of [`graph_cut`].
#[derive(Clone, Debug, PartialEq)]
pub struct GraphCut {
    /// Foreground (source side) pixels: Y_FI; the rest is Y_BI.
    pub mask: BinaryMask,
    /// Max-flow value (the minimum energy).
    pub flow: f64,
    /// σ used for the n-links.
    pub sigma: f64,
}

fn diff2(raw: &[u8], ch: usize, p: usize, q: usize) -> f64 {
    let mut s = 0.0;
    for c in 0..ch {
        let d = raw[p * ch + c] as f64 - raw[q * ch + c] as f64;
        s += d * d;
    }
    s
}

/// σ² of the n-links (Alg. 6, step 4): the mean squared difference of
/// 4-neighbours, i.e. `exp(−d²/(2σ²))` is GrabCut's `exp(−β d²)`.
pub fn mean_squared_neighbour_difference(image: ImageRef<'_>) -> f64 {
    let (w, h) = image.dimensions();
    let (w, h) = (w as usize, h as usize);
    let raw = image.raw();
    let ch = image.channels();
    let mut s = 0.0;
    let mut n = 0usize;
    for y in 0..h {
        for x in 0..w {
            let p = y * w + x;
            if x + 1 < w {
                s += diff2(raw, ch, p, p + 1);
                n += 1;
            }
            if y + 1 < h {
                s += diff2(raw, ch, p, p + w);
                n += 1;
            }
        }
    }
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

/// Graph-cut segmentation of `image` from hard `seeds` (Alg. 6, step 4): the
/// minimum of the Boykov–Jolly energy of [`GraphCutParams`] by BK max-flow.
/// Foreground = the source side of the cut; unseeded pixels not reachable
/// from a foreground seed are background.
///
/// Errors: image and seeds of different sizes, bad parameters
/// (`InvalidInput` naming them), no foreground seed (`NoObject`), no
/// background seed (`InvalidInput`).
pub fn graph_cut(image: ImageRef<'_>, seeds: &SeedMap, params: &GraphCutParams) -> Result<GraphCut> {
    graph_cut_with_background(image, None, seeds, params)
}

/// [`graph_cut`] with a background-difference data term (not in Alg. 6):
/// `background` is the same camera's image of the empty scene, registered
/// to `image` (same size and kind), and each unseeded pixel `p` is scored
/// by how well the background explains it. The background frame is
/// recorded earlier, under a slightly different light and exposure (the
/// reason the thesis found background subtraction alone insufficient,
/// Sec. 6.2.2.1), so per channel `c` a gain `g_c` (the median of
/// `I_p / B_p` over the background seeds) and a spread `σ_c` (1.4826 × the
/// median of `|r_p|` over the background seeds, at least one grey level)
/// are estimated from the seeds, and with the residual
/// `r_p = I_p − g_c·B_p`:
///
/// * labelling `p` background costs `μ_B · Σ_c (r_c² / (2σ_c²) + ln(σ_c√(2π)))`
///   (a Gaussian residual: the table as the background frame saw it);
/// * labelling it foreground costs `μ_B · Σ_c ln 256` (any grey level);
///
/// both less their minimum. A pixel is thus pulled to the foreground once
/// its residual exceeds about 2.5 σ. The term only decides pixels the
/// seeds leave open — on the Katana rig, a textureless face of the object
/// on which stereo has no depth. It also pulls pixels far from any seed to
/// the foreground (a shadow the light change moved, an arm surface whose
/// shading changed with it), so with the term the cut keeps only the
/// foreground connected to a foreground seed (in the cut's
/// [`Connectivity`]). `μ_B` is
/// [`GraphCutParams::background_weight`]; with `background` `None` or
/// `μ_B = 0` this is [`graph_cut`].
///
/// Errors: as [`graph_cut`], and a background of another size or kind than
/// the image, or a negative or non-finite `μ_B` (`InvalidInput`).
///
/// ```
/// use afford_perception::graphcut::{graph_cut_with_background, GraphCutParams, ImageRef, Seed, SeedMap};
/// use image::{GrayImage, Luma};
/// // A table at grey 120 (80 in the darker background frame) and a dark
/// // patch at 40 whose middle has no seed.
/// let mut img = GrayImage::from_pixel(20, 10, Luma([120]));
/// let bg = GrayImage::from_pixel(20, 10, Luma([80]));
/// let mut seeds = SeedMap::new(20, 10);
/// for y in 0..10 {
///     for x in 0..20 {
///         if (8..16).contains(&x) {
///             img.put_pixel(x, y, Luma([40]));
///         }
///         let seed = match x {
///             0..=3 => Seed::Background,
///             8 => Seed::Foreground,
///             _ => Seed::Unknown,
///         };
///         seeds.set(x as i64, y as i64, seed);
///     }
/// }
/// let params = GraphCutParams { background_weight: 1.0, ..Default::default() };
/// let cut = graph_cut_with_background(ImageRef::Gray(&img), Some(ImageRef::Gray(&bg)), &seeds, &params).unwrap();
/// // The unseeded dark patch is foreground, the unseeded table background.
/// assert!(cut.mask.data[5 * 20 + 12] && !cut.mask.data[5 * 20 + 18]);
/// ```
pub fn graph_cut_with_background(
    image: ImageRef<'_>,
    background: Option<ImageRef<'_>>,
    seeds: &SeedMap,
    params: &GraphCutParams,
) -> Result<GraphCut> {
    let (w, h) = image.dimensions();
    if (w, h) != (seeds.width, seeds.height) || seeds.data.len() != w as usize * h as usize {
        return Err(PerceptionError::InvalidInput(format!(
            "graph cut: image is {w}×{h} but the seeds are {}×{}",
            seeds.width, seeds.height
        )));
    }
    if !(params.smoothness.is_finite() && params.smoothness >= 0.0) {
        return Err(PerceptionError::InvalidInput(format!(
            "graph cut: `smoothness` must be finite and ≥ 0, got {}",
            params.smoothness
        )));
    }
    if !(params.data_weight.is_finite() && params.data_weight >= 0.0) {
        return Err(PerceptionError::InvalidInput(format!(
            "graph cut: `data_weight` must be finite and ≥ 0, got {}",
            params.data_weight
        )));
    }
    if !(2..=256).contains(&params.bins) {
        return Err(PerceptionError::InvalidInput(format!(
            "graph cut: `bins` must be in 2..=256, got {}",
            params.bins
        )));
    }
    if !(params.background_weight.is_finite() && params.background_weight >= 0.0) {
        return Err(PerceptionError::InvalidInput(format!(
            "graph cut: `background_weight` must be finite and ≥ 0, got {}",
            params.background_weight
        )));
    }
    if let Some(b) = background {
        if b.dimensions() != (w, h) || b.channels() != image.channels() {
            return Err(PerceptionError::InvalidInput(format!(
                "graph cut: the background image is {:?} with {} channel(s) but the image is {w}×{h} with {}",
                b.dimensions(),
                b.channels(),
                image.channels()
            )));
        }
    }
    if let Some(s) = params.sigma {
        if !(s.is_finite() && s > 0.0) {
            return Err(PerceptionError::InvalidInput(format!(
                "graph cut: `sigma` must be finite and > 0, got {s}"
            )));
        }
    }
    let n_fg = seeds.count(Seed::Foreground);
    let n_bg = seeds.count(Seed::Background);
    if n_fg == 0 {
        return Err(PerceptionError::NoObject {
            reason: "graph cut has no foreground seed".into(),
        });
    }
    if n_bg == 0 {
        return Err(PerceptionError::InvalidInput(
            "graph cut: `seeds` has no background seed".into(),
        ));
    }
    let (wu, hu) = (w as usize, h as usize);
    let n = wu * hu;
    let raw = image.raw();
    let ch = image.channels();
    let sigma = match params.sigma {
        Some(s) => s,
        None => mean_squared_neighbour_difference(image).sqrt().max(1e-3),
    };
    let inv2s2 = 1.0 / (2.0 * sigma * sigma);
    let per_node = match params.connectivity {
        Connectivity::Four => 2,
        Connectivity::Eight => 4,
    };
    let mut g = FlowGraph::with_capacity(n, per_node * n);
    // n-links (the neighbour offsets: right, down, down-right, down-left).
    let diag = std::f64::consts::FRAC_1_SQRT_2;
    let lam = params.smoothness;
    for y in 0..hu {
        for x in 0..wu {
            let p = y * wu + x;
            let mut link = |q: usize, inv_dist: f64| -> Result<()> {
                // Two seeds of the same kind: the link can never be cut.
                let (sp, sq) = (seeds.data[p], seeds.data[q]);
                if sp != Seed::Unknown && sp == sq {
                    return Ok(());
                }
                let wpq = (lam * (-diff2(raw, ch, p, q) * inv2s2).exp() * inv_dist) as f32;
                g.add_edge(p, q, wpq, wpq)
            };
            if x + 1 < wu {
                link(p + 1, 1.0)?;
            }
            if y + 1 < hu {
                link(p + wu, 1.0)?;
            }
            if params.connectivity == Connectivity::Eight && y + 1 < hu {
                if x + 1 < wu {
                    link(p + wu + 1, diag)?;
                }
                if x > 0 {
                    link(p + wu - 1, diag)?;
                }
            }
        }
    }
    // Data term from the seeds' histograms.
    let data = if params.data_weight > 0.0 {
        let bins = params.bins;
        let nb = bins.pow(ch as u32);
        let bin = move |p: usize| -> usize {
            let mut b = 0;
            for c in 0..ch {
                b = b * bins + raw[p * ch + c] as usize * bins / 256;
            }
            b
        };
        let mut hf = vec![0f64; nb];
        let mut hb = vec![0f64; nb];
        for (p, s) in seeds.data.iter().enumerate() {
            match s {
                Seed::Foreground => hf[bin(p)] += 1.0,
                Seed::Background => hb[bin(p)] += 1.0,
                Seed::Unknown => {}
            }
        }
        // Add-one smoothing; costs −ln Pr.
        let cost = |hist: &[f64], total: usize| -> Vec<f32> {
            let denom = total as f64 + nb as f64;
            hist.iter()
                .map(|&c| (-((c + 1.0) / denom).ln() * params.data_weight) as f32)
                .collect()
        };
        Some((cost(&hf, n_fg), cost(&hb, n_bg), bin))
    } else {
        None
    };
    let against = match background {
        Some(b) if params.background_weight > 0.0 => Some(BackgroundModel::fit(image, b, seeds)),
        _ => None,
    };
    for (p, s) in seeds.data.iter().enumerate() {
        match s {
            Seed::Foreground => g.add_tweights(p, f32::INFINITY, 0.0)?,
            Seed::Background => g.add_tweights(p, 0.0, f32::INFINITY)?,
            Seed::Unknown => {
                if let Some((cf, cb, bin)) = &data {
                    let b = bin(p);
                    // Labelling p background cuts s→p: pay −ln Pr(I|bg).
                    g.add_tweights(p, cb[b], cf[b])?;
                }
                if let Some(m) = &against {
                    let (as_bg, as_fg) = m.costs(p);
                    let mu = params.background_weight;
                    g.add_tweights(p, (mu * as_bg) as f32, (mu * as_fg) as f32)?;
                }
            }
        }
    }
    let flow = g.maxflow();
    let mut data = g.source_side();
    if against.is_some() {
        data = connected_to_seeds(&data, seeds, params.connectivity);
    }
    Ok(GraphCut {
        mask: BinaryMask {
            width: w,
            height: h,
            data,
        },
        flow,
        sigma,
    })
}

/// The pixels of `mask` connected within it to a foreground seed.
fn connected_to_seeds(mask: &[bool], seeds: &SeedMap, connectivity: Connectivity) -> Vec<bool> {
    let (w, h) = (seeds.width as i64, seeds.height as i64);
    let mut kept = vec![false; mask.len()];
    let mut stack: Vec<usize> = (0..mask.len())
        .filter(|&p| mask[p] && seeds.data[p] == Seed::Foreground)
        .collect();
    for &p in &stack {
        kept[p] = true;
    }
    let offsets: &[(i64, i64)] = match connectivity {
        Connectivity::Four => &[(1, 0), (-1, 0), (0, 1), (0, -1)],
        Connectivity::Eight => &[(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)],
    };
    while let Some(p) = stack.pop() {
        let (x, y) = (p as i64 % w, p as i64 / w);
        for &(dx, dy) in offsets {
            let (u, v) = (x + dx, y + dy);
            if u >= 0 && v >= 0 && u < w && v < h {
                let q = (v * w + u) as usize;
                if mask[q] && !kept[q] {
                    kept[q] = true;
                    stack.push(q);
                }
            }
        }
    }
    kept
}

/// The background frame's explanation of the image, per channel: the gain
/// and residual spread of [`graph_cut_with_background`], fitted on the
/// background seeds.
struct BackgroundModel<'a> {
    image: &'a [u8],
    background: &'a [u8],
    channels: usize,
    gain: Vec<f64>,
    sigma: Vec<f64>,
}

impl<'a> BackgroundModel<'a> {
    fn fit(image: ImageRef<'a>, background: ImageRef<'a>, seeds: &SeedMap) -> Self {
        let (im, bg, ch) = (image.raw(), background.raw(), image.channels());
        let median = |v: &mut Vec<f64>| -> Option<f64> {
            if v.is_empty() {
                return None;
            }
            let mid = v.len() / 2;
            let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
            Some(*m)
        };
        let bg_seeds: Vec<usize> = (0..seeds.data.len())
            .filter(|&p| seeds.data[p] == Seed::Background)
            .collect();
        let mut gain = Vec::with_capacity(ch);
        let mut sigma = Vec::with_capacity(ch);
        for c in 0..ch {
            let mut ratios: Vec<f64> = bg_seeds
                .iter()
                .filter(|&&p| bg[p * ch + c] > 0)
                .map(|&p| im[p * ch + c] as f64 / bg[p * ch + c] as f64)
                .collect();
            let g = median(&mut ratios).unwrap_or(1.0);
            let mut abs_res: Vec<f64> = bg_seeds
                .iter()
                .map(|&p| (im[p * ch + c] as f64 - g * bg[p * ch + c] as f64).abs())
                .collect();
            let s = median(&mut abs_res).map_or(1.0, |m| (1.4826 * m).max(1.0));
            gain.push(g);
            sigma.push(s);
        }
        BackgroundModel {
            image: im,
            background: bg,
            channels: ch,
            gain,
            sigma,
        }
    }

    /// (cost of labelling pixel `p` background, cost of foreground), both
    /// ≥ 0 and one of them 0, before the weight μ_B.
    fn costs(&self, p: usize) -> (f64, f64) {
        let ch = self.channels;
        let ln_sqrt_2pi = 0.5 * (2.0 * std::f64::consts::PI).ln();
        let mut as_bg = 0.0;
        for c in 0..ch {
            let r = self.image[p * ch + c] as f64 - self.gain[c] * self.background[p * ch + c] as f64;
            let s = self.sigma[c];
            as_bg += r * r / (2.0 * s * s) + s.ln() + ln_sqrt_2pi;
        }
        let as_fg = ch as f64 * 256f64.ln();
        let m = as_bg.min(as_fg);
        (as_bg - m, as_fg - m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Capacity of the cut (S = source side) over the original capacities.
    fn cut_value(n: usize, edges: &[(usize, usize, f32, f32)], t: &[(f32, f32)], side: &[bool]) -> f64 {
        let mut v = 0.0;
        for i in 0..n {
            if side[i] {
                v += t[i].1 as f64;
            } else {
                v += t[i].0 as f64;
            }
        }
        for &(i, j, c, rc) in edges {
            if side[i] && !side[j] {
                v += c as f64;
            }
            if side[j] && !side[i] {
                v += rc as f64;
            }
        }
        v
    }

    fn solve(n: usize, edges: &[(usize, usize, f32, f32)], t: &[(f32, f32)]) -> (f64, Vec<bool>) {
        let mut g = FlowGraph::new(n);
        for (i, &(s, k)) in t.iter().enumerate() {
            g.add_tweights(i, s, k).unwrap();
        }
        for &(i, j, c, rc) in edges {
            g.add_edge(i, j, c, rc).unwrap();
        }
        let f = g.maxflow();
        (f, g.source_side())
    }

    #[test]
    fn textbook_graph_max_flow_equals_min_cut() {
        // CLRS Fig. 26.1: s=v0 → v1 16, v0 → v2 13, … max flow 23. Here s and t
        // are terminals: nodes 0..4 are v1..v4.
        let t = [(16.0, 0.0), (13.0, 0.0), (0.0, 20.0), (0.0, 4.0)];
        let edges = [
            (0, 2, 12.0, 0.0), // v1 → v3
            (1, 0, 4.0, 0.0),  // v2 → v1
            (2, 1, 9.0, 0.0),  // v3 → v2
            (1, 3, 14.0, 0.0), // v2 → v4
            (3, 2, 7.0, 0.0),  // v4 → v3
        ];
        let (f, side) = solve(4, &edges, &t);
        assert_eq!(f, 23.0);
        assert_eq!(cut_value(4, &edges, &t, &side), 23.0);
    }

    #[test]
    fn max_flow_equals_brute_force_min_cut_on_random_graphs() {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        for trial in 0..300 {
            let n = rng.random_range(1..9usize);
            let t: Vec<(f32, f32)> = (0..n)
                .map(|_| {
                    (
                        if rng.random_bool(0.5) {
                            rng.random_range(0..10) as f32
                        } else {
                            0.0
                        },
                        if rng.random_bool(0.5) {
                            rng.random_range(0..10) as f32
                        } else {
                            0.0
                        },
                    )
                })
                .collect();
            let m = rng.random_range(0..2 * n * n + 1);
            let edges: Vec<(usize, usize, f32, f32)> = (0..m)
                .map(|_| {
                    (
                        rng.random_range(0..n),
                        rng.random_range(0..n),
                        rng.random_range(0..8) as f32,
                        rng.random_range(0..8) as f32,
                    )
                })
                .collect();
            let (f, side) = solve(n, &edges, &t);
            let mut best = f64::INFINITY;
            for s in 0..(1u32 << n) {
                let side: Vec<bool> = (0..n).map(|i| s >> i & 1 == 1).collect();
                best = best.min(cut_value(n, &edges, &t, &side));
            }
            assert_eq!(f, best, "trial {trial}: flow {f} vs min cut {best}");
            assert_eq!(cut_value(n, &edges, &t, &side), f, "trial {trial}: returned cut");
        }
    }

    /// Reference max-flow: Edmonds–Karp on a dense capacity matrix (s = n, t = n + 1).
    fn edmonds_karp(n: usize, edges: &[(usize, usize, f32, f32)], t: &[(f32, f32)]) -> f64 {
        let m = n + 2;
        let (s, k) = (n, n + 1);
        let mut cap = vec![vec![0f64; m]; m];
        for (i, &(a, b)) in t.iter().enumerate() {
            cap[s][i] += a as f64;
            cap[i][k] += b as f64;
        }
        for &(i, j, c, rc) in edges {
            if i != j {
                cap[i][j] += c as f64;
                cap[j][i] += rc as f64;
            }
        }
        let mut flow = 0.0;
        loop {
            let mut prev = vec![usize::MAX; m];
            prev[s] = s;
            let mut q = std::collections::VecDeque::from([s]);
            while let Some(u) = q.pop_front() {
                for v in 0..m {
                    if prev[v] == usize::MAX && cap[u][v] > 0.0 {
                        prev[v] = u;
                        q.push_back(v);
                    }
                }
            }
            if prev[k] == usize::MAX {
                return flow;
            }
            let mut b = f64::INFINITY;
            let mut v = k;
            while v != s {
                b = b.min(cap[prev[v]][v]);
                v = prev[v];
            }
            let mut v = k;
            while v != s {
                cap[prev[v]][v] -= b;
                cap[v][prev[v]] += b;
                v = prev[v];
            }
            flow += b;
        }
    }

    #[test]
    fn max_flow_matches_edmonds_karp_on_random_grids() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for trial in 0..40 {
            let (w, h) = (rng.random_range(2..16usize), rng.random_range(2..16usize));
            let n = w * h;
            // Sparse terminal links, integer capacities (exact in f32).
            let t: Vec<(f32, f32)> = (0..n)
                .map(|_| match rng.random_range(0..6) {
                    0 => (rng.random_range(1..50) as f32, 0.0),
                    1 => (0.0, rng.random_range(1..50) as f32),
                    2 => (rng.random_range(1..50) as f32, rng.random_range(1..50) as f32),
                    _ => (0.0, 0.0),
                })
                .collect();
            let mut edges = Vec::new();
            for y in 0..h {
                for x in 0..w {
                    let p = y * w + x;
                    let mut nb = vec![];
                    if x + 1 < w {
                        nb.push(p + 1);
                    }
                    if y + 1 < h {
                        nb.push(p + w);
                        if x + 1 < w {
                            nb.push(p + w + 1);
                        }
                    }
                    for q in nb {
                        edges.push((p, q, rng.random_range(0..20) as f32, rng.random_range(0..20) as f32));
                    }
                }
            }
            let (f, side) = solve(n, &edges, &t);
            let reference = edmonds_karp(n, &edges, &t);
            assert_eq!(f, reference, "trial {trial} ({w}×{h})");
            assert_eq!(cut_value(n, &edges, &t, &side), f, "trial {trial}: returned cut");
        }
    }

    #[test]
    fn infinite_terminal_links_and_typed_errors() {
        let mut g = FlowGraph::new(3);
        g.add_tweights(0, f32::INFINITY, 0.0).unwrap();
        g.add_tweights(2, 0.0, f32::INFINITY).unwrap();
        g.add_edge(0, 1, 2.0, 2.0).unwrap();
        g.add_edge(1, 2, 5.0, 5.0).unwrap();
        assert_eq!(g.maxflow(), 2.0);
        assert_eq!(g.source_side(), vec![true, false, false]);
        assert!(g.add_edge(0, 1, 1.0, 1.0).is_err(), "solved graph");

        let mut g = FlowGraph::new(2);
        assert!(g.add_edge(0, 2, 1.0, 1.0).is_err());
        assert!(g.add_edge(0, 1, -1.0, 1.0).is_err());
        assert!(g.add_edge(0, 1, f32::NAN, 1.0).is_err());
        assert!(g.add_edge(0, 1, f32::INFINITY, 1.0).is_err());
        assert!(g.add_tweights(0, f32::INFINITY, f32::INFINITY).is_err());
        g.add_tweights(1, f32::INFINITY, 0.0).unwrap();
        assert!(g.add_tweights(1, 0.0, f32::INFINITY).is_err());
    }

    fn two_region_image(w: u32, h: u32, seed: u64) -> (GrayImage, BinaryMask) {
        // A bright ellipse on a dark textured background, with noise.
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut img = GrayImage::new(w, h);
        let mut truth = vec![false; (w * h) as usize];
        let (cx, cy, a, b) = (w as f64 * 0.45, h as f64 * 0.55, w as f64 * 0.25, h as f64 * 0.2);
        for y in 0..h {
            for x in 0..w {
                let inside = ((x as f64 - cx) / a).powi(2) + ((y as f64 - cy) / b).powi(2) <= 1.0;
                let base = if inside {
                    180.0
                } else {
                    70.0 + 15.0 * ((x as f64) * 0.3).sin()
                };
                let v = (base + rng.random_range(-10.0..10.0f64)).clamp(0.0, 255.0);
                img.put_pixel(x, y, image::Luma([v as u8]));
                truth[(y * w + x) as usize] = inside;
            }
        }
        (img, BinaryMask::new(w, h, truth).unwrap())
    }

    #[test]
    fn synthetic_two_region_image_is_segmented_exactly() {
        let (w, h) = (120, 90);
        let (img, truth) = two_region_image(w, h, 3);
        let rgb = image::DynamicImage::ImageLuma8(img.clone()).to_rgb8();
        // Seeds: a small blob in the middle of the ellipse, the image border.
        let mut seeds = SeedMap::new(w, h);
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                if x == 0 || y == 0 || x == w as i64 - 1 || y == h as i64 - 1 {
                    seeds.set(x, y, Seed::Background);
                }
            }
        }
        for dy in -3..=3 {
            for dx in -3..=3 {
                seeds.set(54 + dx, 50 + dy, Seed::Foreground);
            }
        }
        for conn in [Connectivity::Four, Connectivity::Eight] {
            for data_weight in [0.0, 0.5] {
                for im in [ImageRef::Gray(&img), ImageRef::Rgb(&rgb)] {
                    let p = GraphCutParams {
                        connectivity: conn,
                        data_weight,
                        ..Default::default()
                    };
                    let cut = graph_cut(im, &seeds, &p).unwrap();
                    let wrong = cut.mask.data.iter().zip(&truth.data).filter(|(a, b)| a != b).count();
                    assert_eq!(wrong, 0, "{conn:?}, μ = {data_weight}: {wrong} pixels wrong");
                    assert!(cut.flow > 0.0 && cut.flow.is_finite());
                }
            }
        }
    }

    #[test]
    fn graph_cut_rejects_bad_input() {
        let img = GrayImage::new(4, 4);
        let mut seeds = SeedMap::new(4, 4);
        let p = GraphCutParams::default();
        assert!(matches!(
            graph_cut(ImageRef::Gray(&img), &seeds, &p),
            Err(PerceptionError::NoObject { .. })
        ));
        seeds.set(1, 1, Seed::Foreground);
        assert!(matches!(
            graph_cut(ImageRef::Gray(&img), &seeds, &p),
            Err(PerceptionError::InvalidInput(_))
        ));
        seeds.set(3, 3, Seed::Background);
        assert!(graph_cut(ImageRef::Gray(&img), &seeds, &p).is_ok());
        assert!(graph_cut(ImageRef::Gray(&img), &SeedMap::new(3, 4), &p).is_err());
        for bad in [
            GraphCutParams { smoothness: -1.0, ..p },
            GraphCutParams {
                data_weight: f64::NAN,
                ..p
            },
            GraphCutParams { bins: 1, ..p },
            GraphCutParams { sigma: Some(0.0), ..p },
            GraphCutParams {
                background_weight: -0.5,
                ..p
            },
        ] {
            let e = graph_cut(ImageRef::Gray(&img), &seeds, &bad).unwrap_err();
            assert!(matches!(e, PerceptionError::InvalidInput(_)), "{bad:?}: {e}");
        }
        // A background of another size or kind.
        let small = GrayImage::new(3, 4);
        let rgb = RgbImage::new(4, 4);
        for bg in [ImageRef::Gray(&small), ImageRef::Rgb(&rgb)] {
            let e = graph_cut_with_background(ImageRef::Gray(&img), Some(bg), &seeds, &p).unwrap_err();
            assert!(e.to_string().contains("background image"), "{e}");
        }
    }

    /// A scene like the Katana book's: a bright label stripe (seeded, as
    /// stereo matches its edges) beside a plain dark panel without seeds (no
    /// depth on it) and a strip of table left open with a shadow in it,
    /// recorded under a brighter light than its background frame, with
    /// noise. The stripe's
    /// edge with the panel is far stronger than the panel's with the table,
    /// so the seeds and the boundary alone cut the panel off.
    fn open_patch_scene(seed: u64) -> (GrayImage, GrayImage, SeedMap) {
        let (w, h) = (60u32, 40u32);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut img = GrayImage::new(w, h);
        let mut bg = GrayImage::new(w, h);
        let mut seeds = SeedMap::new(w, h);
        for y in 0..h {
            for x in 0..w {
                // A table with a grain: the background under a light 10 %
                // dimmer than the trial's.
                let table = 130.0 + 20.0 * ((x as f64) * 0.7).sin();
                let object = (20..40).contains(&x) && (10..30).contains(&y);
                let label = object && x < 23;
                // A shadow the light change moved: on the table in the
                // image, not in the background frame, apart from the object.
                let shadow = (42..47).contains(&x) && y < 6;
                let mut noise = || rng.random_range(-3.0..3.0);
                let v = match (object, label) {
                    (true, true) => 230.0,
                    (true, false) => 80.0,
                    _ if shadow => 0.4 * table,
                    _ => table,
                };
                img.put_pixel(x, y, image::Luma([(v + noise()).round() as u8]));
                bg.put_pixel(x, y, image::Luma([(0.9 * table + noise()).round() as u8]));
                // Foreground seeds only on the label; the table seeded but
                // for a strip on either side of the object.
                let seed = if label {
                    Seed::Foreground
                } else if !object && !(12..48).contains(&x) {
                    Seed::Background
                } else {
                    Seed::Unknown
                };
                seeds.set(x as i64, y as i64, seed);
            }
        }
        (img, bg, seeds)
    }

    #[test]
    fn the_background_term_decides_the_unseeded_pixels_as_the_background_frame_explains_them() {
        for seed in 0..5 {
            let (img, bg, seeds) = open_patch_scene(seed);
            let truth = |x: u32, y: u32| (20..40).contains(&x) && (10..30).contains(&y);
            let errors = |mask: &BinaryMask| {
                (0..mask.height)
                    .flat_map(|y| (0..mask.width).map(move |x| (x, y)))
                    .filter(|&(x, y)| mask.data[(y * mask.width + x) as usize] != truth(x, y))
                    .count()
            };
            let off = GraphCutParams::default();
            let on = GraphCutParams {
                background_weight: 1.0,
                ..off
            };
            // Off, or with no background image, it is the plain cut.
            let plain = graph_cut(ImageRef::Gray(&img), &seeds, &off).unwrap();
            let zero =
                graph_cut_with_background(ImageRef::Gray(&img), Some(ImageRef::Gray(&bg)), &seeds, &off).unwrap();
            let none = graph_cut_with_background(ImageRef::Gray(&img), None, &seeds, &on).unwrap();
            assert_eq!(plain, zero);
            assert_eq!(plain, none);
            // The plain cut keeps the label alone; the term gives the
            // object its panel too and leaves the table, 10 % brighter than
            // in the background frame, to the background, and the shadow,
            // which it pulls to the foreground, is not connected to a seed.
            let with = graph_cut_with_background(ImageRef::Gray(&img), Some(ImageRef::Gray(&bg)), &seeds, &on).unwrap();
            assert!(
                errors(&plain.mask) > 300,
                "seed {seed}: plain cut {} errors",
                errors(&plain.mask)
            );
            assert!(
                errors(&with.mask) <= 4,
                "seed {seed}: with the term {} errors",
                errors(&with.mask)
            );
        }
    }
}
