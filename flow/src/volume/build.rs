//! Building the layers: advect the front, refine it, tetrahedralize each slab, check it.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

use glam::DVec3;
use rayon::prelude::*;
use tetvis_mesh::predicates::{self, Orientation};

use super::advect::{Advector, Halt, Mover};
use super::cells::{self, key, layer_of, trace_of, Key};
use super::seed::SeedMesh;
use super::{FlowStats, Resolved};
use crate::field::VectorSource;
use crate::FlowError;

/// One trace: its seed point, the layer it joined the volume at, and its positions there
/// and after.
#[derive(Clone, Debug)]
pub(crate) struct Trace {
    pub seed: DVec3,
    pub first: u32,
    pub pos: Vec<DVec3>,
}

impl Trace {
    #[inline]
    pub fn at(&self, layer: u32) -> DVec3 {
        self.pos[(layer - self.first) as usize]
    }
}

/// A trace after one time step: moved on, or halted.
type Moved<C> = (u32, Result<Mover<C>, Halt>);

/// The cells between layer j and j + 1, positively oriented, with their densities.
#[derive(Clone, Debug, Default)]
pub(crate) struct Slab {
    pub cells: Vec<[Key; 4]>,
    pub density: Vec<f64>,
}

/// Everything the builder made.
pub(crate) struct Built {
    pub ages: Vec<f64>,
    pub traces: Vec<Trace>,
    pub slabs: Vec<Slab>,
    pub stats: FlowStats,
}

/// Halvings of one planned time step before a degenerate prism is dropped instead.
const MAX_HALVINGS: u32 = 6;
/// Refinement stops at seed edges this many times shorter than the seed spacing.
const MIN_SEED_EDGE: f64 = 1.0 / 1024.0;
/// The most traces a volume may have (refinement stops there).
const MAX_TRACES: usize = 1_000_000;
/// The most cells, and the most stored trace positions, a volume may have: beyond them the
/// build stops with an error rather than exhausting memory (about 1 GB each).
pub(crate) const MAX_CELLS: usize = 25_000_000;
const MAX_POSITIONS: usize = 40_000_000;

/// A candidate edge for refinement: its length at the new layer and its ends.
#[derive(PartialEq)]
struct Long(f64, u32, u32);
impl Eq for Long {}
impl PartialOrd for Long {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Long {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0
            .total_cmp(&o.0)
            .then_with(|| o.1.cmp(&self.1))
            .then_with(|| o.2.cmp(&self.2))
    }
}

#[inline]
fn ekey(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    (u64::from(lo) << 32) | u64::from(hi)
}

/// The refined image of the front at the new layer.
struct Top {
    tris: Vec<[u32; 3]>,
    parent: Vec<u32>,
    /// Edge → the one or two top triangles that hold it.
    edges: HashMap<u64, [u32; 2]>,
    /// Coarse edge → its top vertices from its smaller trace to its larger.
    chains: HashMap<u64, Vec<u32>>,
    /// Top edge → the coarse edge it lies on.
    on_coarse: HashMap<u64, u64>,
}

impl Top {
    fn new(front: &[[u32; 3]]) -> Self {
        let mut t = Self {
            tris: front.to_vec(),
            parent: (0..front.len() as u32).collect(),
            edges: HashMap::with_capacity(front.len() * 2),
            chains: HashMap::with_capacity(front.len() * 2),
            on_coarse: HashMap::with_capacity(front.len() * 2),
        };
        for (i, tri) in front.iter().enumerate() {
            for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
                let e = ekey(a, b);
                t.link(e, i as u32);
                t.chains
                    .entry(e)
                    .or_insert_with(|| vec![a.min(b), a.max(b)]);
                t.on_coarse.insert(e, e);
            }
        }
        t
    }

    fn link(&mut self, e: u64, tri: u32) {
        let s = self.edges.entry(e).or_insert([u32::MAX; 2]);
        if s[0] == u32::MAX {
            s[0] = tri;
        } else {
            s[1] = tri;
        }
    }

    fn unlink(&mut self, e: u64, tri: u32) {
        if let Some(s) = self.edges.get_mut(&e) {
            if s[0] == tri {
                s[0] = s[1];
                s[1] = u32::MAX;
            } else if s[1] == tri {
                s[1] = u32::MAX;
            }
            if s[0] == u32::MAX {
                self.edges.remove(&e);
            }
        }
    }

    /// Splits edge (p, q) at the new trace s; returns the far vertices of the triangles
    /// that held it.
    fn split(&mut self, p: u32, q: u32, s: u32) -> Vec<u32> {
        let e = ekey(p, q);
        let Some(holders) = self.edges.get(&e).copied() else {
            return Vec::new();
        };
        let coarse = self.on_coarse.remove(&e);
        if let Some(c) = coarse {
            if let Some(chain) = self.chains.get_mut(&c) {
                if let Some(i) = chain.windows(2).position(|w| ekey(w[0], w[1]) == e) {
                    chain.insert(i + 1, s);
                }
            }
            self.on_coarse.insert(ekey(p, s), c);
            self.on_coarse.insert(ekey(s, q), c);
        }
        self.edges.remove(&e);
        let mut far = Vec::new();
        for &ti in holders.iter().filter(|&&t| t != u32::MAX) {
            let tri = self.tris[ti as usize];
            // Rotate so that the split edge is (tri[0], tri[1]).
            let r = (0..3)
                .find(|&i| ekey(tri[i], tri[(i + 1) % 3]) == e)
                .unwrap_or(0);
            let [x, y, z] = [tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]];
            let new = self.tris.len() as u32;
            self.tris[ti as usize] = [x, s, z];
            self.tris.push([s, y, z]);
            self.parent.push(self.parent[ti as usize]);
            // x–s, s–z on ti; s–y, y–z, z–s on the new one.
            self.link(ekey(x, s), ti);
            self.link(ekey(s, z), ti);
            self.unlink(ekey(y, z), ti);
            self.link(ekey(y, z), new);
            self.link(ekey(s, y), new);
            self.link(ekey(s, z), new);
            far.push(z);
        }
        far
    }
}

/// The flow-volume builder's state.
pub(crate) struct Builder<'a, S: VectorSource> {
    pub advector: Advector<'a, S>,
    pub opts: &'a Resolved,
    pub ages: Vec<f64>,
    pub traces: Vec<Trace>,
    pub movers: Vec<Mover<S::Cursor>>,
    pub slabs: Vec<Slab>,
    pub front: Vec<[u32; 3]>,
    /// Positions at time h after release, by h's bits (for V₀).
    pub release: HashMap<u64, Vec<Option<DVec3>>>,
    pub stats: FlowStats,
    /// Cells and trace positions stored so far.
    cells_total: usize,
    positions_total: usize,
}

impl<'a, S: VectorSource> Builder<'a, S> {
    pub fn new(source: &'a S, opts: &'a Resolved, seed: &SeedMesh) -> Result<Self, FlowError> {
        let advector = Advector::new(source, opts.advection);
        let mut movers = Vec::with_capacity(seed.points.len());
        for p in &seed.points {
            let mut m = Mover::at(*p);
            if source.sample(*p, &mut m.cursor).is_none() {
                return Err(FlowError::SeedOutside(p.to_array()));
            }
            movers.push(m);
        }
        let traces = seed
            .points
            .iter()
            .map(|&p| Trace {
                seed: p,
                first: 0,
                pos: vec![p],
            })
            .collect();
        let mut stats = FlowStats {
            seed_points: seed.points.len(),
            seed_triangles: seed.triangles.len(),
            seed_area: seed.area,
            ..FlowStats::default()
        };
        stats.max_front_edge = longest_edge(&seed.triangles, |t| seed.points[t as usize]);
        Ok(Self {
            advector,
            opts,
            ages: opts.ages.clone(),
            traces,
            movers,
            slabs: Vec::new(),
            front: seed.triangles.clone(),
            release: HashMap::new(),
            stats,
            cells_total: 0,
            positions_total: 0,
        })
    }

    /// Builds every layer.
    pub fn run(mut self, progress: &mut dyn FnMut(f64)) -> Result<Built, FlowError> {
        let mut j = 0usize;
        // How often each time step (ages[k] to ages[k + 1]) was halved from the planned
        // ones: a step halved MAX_HALVINGS times drops its degenerate prisms instead, so a
        // front that collapses (into a sink) costs at most about MAX_HALVINGS² sub-steps
        // per planned step, not 2^MAX_HALVINGS.
        let mut depth: Vec<u32> = vec![0; self.ages.len().saturating_sub(1)];
        // The start and the degenerate prisms of the last failed attempt.
        let mut last_bad: Option<(f64, usize)> = None;
        while j + 1 < self.ages.len() && !self.front.is_empty() {
            let h = self.ages[j + 1] - self.ages[j];
            if self.cells_total > MAX_CELLS || self.positions_total > MAX_POSITIONS {
                return Err(FlowError::BadOption(format!(
                    "the flow volume grew past {} cells and {} trace positions by t = {:.6} \
                     (of T = {}): its front stretches without bound (a separatrix or a \
                     stagnation point); choose a shorter --time, a larger --max-edge or \
                     another seed",
                    self.cells_total, self.positions_total, self.ages[j], self.opts.time
                )));
            }
            match self.layer(j, depth[j] >= MAX_HALVINGS)? {
                None => {
                    j += 1;
                    last_bad = None;
                    progress(self.ages[j] / self.opts.time);
                }
                Some(bad) => {
                    // A halving that left as many degenerate prisms as before will not
                    // cure them (a no-slip wall, a shear along the front): drop them now.
                    if matches!(last_bad, Some((a, n)) if a == self.ages[j] && bad >= n) {
                        self.layer(j, true)?;
                        j += 1;
                        last_bad = None;
                        progress(self.ages[j] / self.opts.time);
                        continue;
                    }
                    last_bad = Some((self.ages[j], bad));
                    let mid = self.ages[j] + 0.5 * h;
                    self.ages.insert(j + 1, mid);
                    depth[j] += 1;
                    depth.insert(j + 1, depth[j]);
                    self.stats.halvings += 1;
                    if self.ages.len() > super::MAX_LAYERS {
                        return Err(FlowError::BadOption(format!(
                            "the time step was halved past {} layers: the flow folds the \
                             volume; choose a smaller --dt or a smaller seed",
                            super::MAX_LAYERS
                        )));
                    }
                }
            }
        }
        self.ages.truncate(j + 1);
        self.stats.layers = j + 1;
        Ok(Built {
            ages: self.ages,
            traces: self.traces,
            slabs: self.slabs,
            stats: self.stats,
        })
    }

    /// The layer j → j + 1; `Some(n)` when n polyhedra are flat or inverted and the step
    /// should be halved (nothing is kept), unless `last_try`, where they are dropped from
    /// the front and the layer is kept.
    fn layer(&mut self, j: usize, last_try: bool) -> Result<Option<usize>, FlowError> {
        let h = self.ages[j + 1] - self.ages[j];
        let (lj, lk) = (j as u32, j as u32 + 1);
        // Advect every trace of the front.
        let mut alive = vec![false; self.traces.len()];
        for t in self.front.iter().flatten() {
            alive[*t as usize] = true;
        }
        let ids: Vec<u32> = (0..self.traces.len() as u32)
            .filter(|&t| alive[t as usize])
            .collect();
        let adv = &self.advector;
        let work: Vec<(u32, Mover<S::Cursor>)> = ids
            .iter()
            .map(|&t| (t, self.movers[t as usize].clone()))
            .collect();
        let moved: Vec<Moved<S::Cursor>> = work
            .into_par_iter()
            .map(|(t, mut m)| {
                let r = adv.advance(&mut m, h);
                (t, r.map(|()| m))
            })
            .collect();
        let mut next: HashMap<u32, Mover<S::Cursor>> = HashMap::with_capacity(moved.len());
        let mut halted: Vec<(u32, Halt)> = Vec::new();
        for (t, r) in moved {
            match r {
                Ok(m) => {
                    next.insert(t, m);
                }
                Err(e) => halted.push((t, e)),
            }
        }
        // Triangles with a halted trace end at layer j.
        let front: Vec<[u32; 3]> = self
            .front
            .iter()
            .filter(|t| t.iter().all(|v| next.contains_key(v)))
            .copied()
            .collect();
        // Refine the image of the front.
        let traces_before = self.traces.len();
        let mut new_movers: Vec<Mover<S::Cursor>> = Vec::new();
        let mut top = Top::new(&front);
        let e_max = self.opts.max_edge;
        let min_seed = self.opts.spacing * MIN_SEED_EDGE;
        let mut heap = BinaryHeap::new();
        {
            let pos = |t: u32| next[&t].p;
            for e in top.edges.keys() {
                let (a, b) = ((e >> 32) as u32, *e as u32);
                let d = pos(a).distance(pos(b));
                if d > e_max {
                    heap.push(Long(d, a, b));
                }
            }
        }
        let mut refinements = 0usize;
        let mut unsplit = 0usize;
        // One layer may at most about quadruple the front (a front torn apart at a
        // separatrix would otherwise split without end within one step).
        let budget = 4 * top.edges.len() + 1024;
        while let Some(Long(_, a, b)) = heap.pop() {
            if !top.edges.contains_key(&ekey(a, b)) {
                continue;
            }
            if refinements >= budget {
                unsplit += 1;
                continue;
            }
            let seed = 0.5 * (self.traces[a as usize].seed + self.traces[b as usize].seed);
            if self.traces[a as usize]
                .seed
                .distance(self.traces[b as usize].seed)
                < min_seed
                || self.traces.len() >= MAX_TRACES
            {
                unsplit += 1;
                continue;
            }
            let Some(m) = self.fresh(seed, j + 1) else {
                unsplit += 1;
                continue;
            };
            let s = self.traces.len() as u32;
            self.traces.push(Trace {
                seed,
                first: lk,
                pos: Vec::new(),
            });
            let p_s = m.p;
            next.insert(s, m);
            new_movers.push(Mover::at(seed));
            refinements += 1;
            let far = top.split(a, b, s);
            for v in [a, b].into_iter().chain(far) {
                let d = p_s.distance(next[&v].p);
                if d > e_max {
                    heap.push(Long(d, v.min(s), v.max(s)));
                }
            }
        }
        // Tetrahedralize and check every polyhedron.
        let pos_of = |k: Key| -> DVec3 {
            let t = trace_of(k);
            if layer_of(k) == lk {
                next[&t].p
            } else {
                self.traces[t as usize].at(lj)
            }
        };
        let mut groups: Vec<Vec<u32>> = vec![Vec::new(); front.len()];
        for (i, &p) in top.parent.iter().enumerate() {
            groups[p as usize].push(i as u32);
        }
        let mut cells: Vec<[Key; 4]> = Vec::with_capacity(front.len() * 3);
        let mut keep = vec![true; front.len()];
        let (mut faces, mut tets, mut tops) = (Vec::new(), Vec::new(), Vec::new());
        let mut bad = 0usize;
        for (ci, tri) in front.iter().enumerate() {
            let bot = tri.map(|t| key(lj, t));
            tets.clear();
            if groups[ci].len() == 1 && top.tris[groups[ci][0] as usize] == *tri {
                tets.extend(cells::prism(bot, tri.map(|t| key(lk, t))));
            } else {
                tops.clear();
                tops.extend(
                    groups[ci]
                        .iter()
                        .map(|&g| top.tris[g as usize].map(|t| key(lk, t))),
                );
                let chain = |x: u32, y: u32| -> Vec<Key> {
                    let c = &top.chains[&ekey(x, y)];
                    let mut v: Vec<Key> = c.iter().map(|&t| key(lk, t)).collect();
                    if c[0] != x {
                        v.reverse();
                    }
                    v
                };
                let (c0, c1, c2) = (
                    chain(tri[0], tri[1]),
                    chain(tri[1], tri[2]),
                    chain(tri[2], tri[0]),
                );
                cells::transition(bot, &tops, [&c0, &c1, &c2], &mut faces, &mut tets);
            }
            let mut sign = Orientation::Zero;
            let mut ok = !tets.is_empty();
            for t in &tets {
                let o = predicates::orient3d(
                    pos_of(t[0]).to_array(),
                    pos_of(t[1]).to_array(),
                    pos_of(t[2]).to_array(),
                    pos_of(t[3]).to_array(),
                );
                if o == Orientation::Zero || (sign != Orientation::Zero && o != sign) {
                    ok = false;
                    break;
                }
                sign = o;
            }
            if !ok {
                keep[ci] = false;
                bad += 1;
                continue;
            }
            for t in &tets {
                cells.push(if sign == Orientation::Negative {
                    [t[1], t[0], t[2], t[3]]
                } else {
                    *t
                });
            }
        }
        if bad > 0 && !last_try {
            // Roll back the traces this attempt made; the caller halves the step.
            self.traces.truncate(traces_before);
            return Ok(Some(bad));
        }
        // Commit.
        self.stats.refinements += refinements;
        self.stats.unsplit_edges += unsplit;
        self.stats.dropped_triangles += bad;
        for (_, e) in &halted {
            match e {
                Halt::Boundary => self.stats.stopped_boundary += 1,
                Halt::Stagnation => self.stats.stopped_stagnation += 1,
            }
        }
        self.movers.extend(new_movers);
        let mut new_front = Vec::with_capacity(top.tris.len());
        for (i, tri) in top.tris.iter().enumerate() {
            if keep[top.parent[i] as usize] {
                new_front.push(*tri);
            }
        }
        // Every trace of the new layer, new ones included, moves on from there.
        let moved = next.len();
        for (t, m) in next {
            self.traces[t as usize].pos.push(m.p);
            self.movers[t as usize] = m;
        }
        let edge = longest_edge(&new_front, |t| self.traces[t as usize].at(lk));
        self.stats.max_front_edge = self.stats.max_front_edge.max(edge);
        let density = self.densities(&cells, h, lk);
        self.cells_total += cells.len();
        self.positions_total += moved;
        self.slabs.push(Slab { cells, density });
        self.front = new_front;
        Ok(None)
    }

    /// A new trace from `seed`, advected through the ages up to layer `layer`; None when it
    /// stops on the way.
    fn fresh(&self, seed: DVec3, layer: usize) -> Option<Mover<S::Cursor>> {
        let mut m = Mover::at(seed);
        for w in self.ages[..=layer].windows(2) {
            self.advector.advance(&mut m, w[1] - w[0]).ok()?;
        }
        Some(m)
    }

    /// The position of trace `t` at time `h` after its release.
    fn released(&mut self, t: u32, h: f64) -> Option<DVec3> {
        let n = self.traces.len();
        let slot = self.release.entry(h.to_bits()).or_default();
        if slot.len() < n {
            slot.resize(n, None);
        }
        if let Some(p) = slot[t as usize] {
            return Some(p);
        }
        let mut m = Mover::at(self.traces[t as usize].seed);
        self.advector.advance(&mut m, h).ok()?;
        let slot = self.release.entry(h.to_bits()).or_default();
        slot[t as usize] = Some(m.p);
        Some(m.p)
    }

    /// ρ = ρ₀·V₀/V for each cell of the slab (time step h), clamped at the largest density.
    fn densities(&mut self, cells: &[[Key; 4]], h: f64, lk: u32) -> Vec<f64> {
        let mut out = Vec::with_capacity(cells.len());
        for c in cells {
            let now = c.map(|k| self.traces[trace_of(k) as usize].at(layer_of(k)));
            let mut then = [DVec3::ZERO; 4];
            let mut known = true;
            for (i, &k) in c.iter().enumerate() {
                let t = trace_of(k);
                then[i] = if layer_of(k) == lk {
                    match self.released(t, h) {
                        Some(p) => p,
                        None => {
                            known = false;
                            DVec3::ZERO
                        }
                    }
                } else {
                    self.traces[t as usize].seed
                };
            }
            let v = volume(now);
            let rho = if known {
                self.opts.density * volume(then) / v
            } else {
                self.stats.release_unknown += 1;
                self.opts.density
            };
            out.push(rho.min(self.opts.max_density));
        }
        out
    }
}

/// |det[b − a, c − a, d − a]| / 6.
pub(crate) fn volume([a, b, c, d]: [DVec3; 4]) -> f64 {
    (b - a).cross(c - a).dot(d - a).abs() / 6.0
}

fn longest_edge(tris: &[[u32; 3]], pos: impl Fn(u32) -> DVec3) -> f64 {
    tris.iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| pos(a).distance(pos(b)))
        .fold(0.0, f64::max)
}
