//! The Bowyer–Watson kernel: flat u32 arrays, an infinite vertex, a remembering stochastic
//! walk and a cavity search, with every decision made by [`crate::predicates`].
//!
//! # Storage
//! Tetrahedron `t` has vertices `verts[4t..4t + 4]` and neighbours `nbrs[4t..4t + 4]`;
//! neighbour `i` is across the face opposite vertex `i` and is stored as `4·u + j`, the
//! neighbour `u` together with the local index `j` of the same face in `u`. The infinite
//! vertex [`INF`] closes the hull: every hull face (a, b, c) is also a face of an infinite
//! tetrahedron (a, b, c, ∞), whose ∞ is always at local index 3 and which counts as
//! positively oriented when p beyond the hull face makes (a, b, c, p) positive. Cavity
//! members carry [`MARK`] in their vertex 0 while an insertion runs.
//!
//! # Conflicts
//! A finite tetrahedron conflicts with p when p is inside its circumsphere by
//! [`insphere_positive_sos`]. An infinite one conflicts when p is strictly beyond its hull
//! face, or, when p is in the plane of that face, when p conflicts with the finite
//! tetrahedron on the other side of it: its circumsphere meets the plane in the face's
//! circumcircle, so the test is the in-circle test in that plane, with the same perturbation
//! (the orientation term of the finite neighbour's opposite vertex is then zero and is
//! skipped). With exact, perturbed decisions the conflict region is the cavity of a true
//! (perturbed) Delaunay tetrahedralization: connected, star-shaped from p, and the new cells
//! are never flat.

use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

use crate::predicates::{insphere_positive_sos, orient3d_with, Exactness, Orientation, Sphere};

use crate::random::SplitMix64;

/// The infinite vertex.
pub(crate) const INF: u32 = u32::MAX;
/// Vertex 0 of a free slot (whose vertex 3 is [`INF`], so that it is never taken for finite).
pub(crate) const DEAD: u32 = MARK - 1;
/// `OTHER_TWO[f][g]`: the two local indices other than f and g (f ≠ g).
const OTHER_TWO: [[[usize; 2]; 4]; 4] = [
    [[0, 0], [2, 3], [1, 3], [1, 2]],
    [[2, 3], [0, 0], [0, 3], [0, 2]],
    [[1, 3], [0, 3], [0, 0], [0, 1]],
    [[1, 2], [0, 2], [0, 1], [0, 0]],
];

/// Slots a store can number: a neighbour word holds 4·slot + face.
pub(crate) const MAX_SLOTS: u32 = 1 << 30;
/// Marks a cavity member in its vertex 0 (vertex ids stay below 2³¹).
const MARK: u32 = 1 << 31;

/// Where a point landed.
enum Located {
    /// A tetrahedron in conflict with the point.
    Cell(u32),
    /// The point equals vertex `.0`, a vertex of tetrahedron `.1`.
    Vertex(u32, u32),
    /// The walk left the region.
    Outside,
}

/// A face of the cavity's boundary, and the new tetrahedron it makes with p.
#[derive(Copy, Clone)]
struct Boundary {
    /// The new tetrahedron: the cavity cell's vertices with p at `face`.
    verts: [u32; 4],
    /// The local index of p, so also of the face towards `outer`.
    face: u32,
    /// The neighbour outside, as `4·u + j`.
    outer: u32,
}

/// A small hash table from an edge to the new face slot waiting for its twin, cleared by
/// generation stamps.
struct EdgeTable {
    keys: Vec<u64>,
    slots: Vec<u32>,
    stamps: Vec<u32>,
    stamp: u32,
    bits: u32,
}

impl EdgeTable {
    fn new() -> Self {
        Self {
            keys: vec![0; 256],
            slots: vec![0; 256],
            stamps: vec![0; 256],
            stamp: 0,
            bits: 8,
        }
    }

    /// Starts an insertion that will put at most `n` edges.
    fn reset(&mut self, n: usize) {
        let want = (4 * n).next_power_of_two().max(256);
        if want > self.keys.len() {
            self.keys = vec![0; want];
            self.slots = vec![0; want];
            self.stamps = vec![0; want];
            self.stamp = 0;
            self.bits = want.trailing_zeros();
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.stamps.fill(0);
            self.stamp = 1;
        }
    }

    /// Takes the slot stored under `key`, or stores `slot` there.
    #[inline]
    fn match_or_put(&mut self, key: u64, slot: u32) -> Option<u32> {
        let mask = (1usize << self.bits) - 1;
        let mut h = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - self.bits)) as usize;
        loop {
            if self.stamps[h] != self.stamp {
                self.stamps[h] = self.stamp;
                self.keys[h] = key;
                self.slots[h] = slot;
                return None;
            }
            if self.keys[h] == key {
                // Each edge of the cavity boundary is in exactly two faces: free the entry
                // by moving the key out of the way (no other twin will ask for it).
                self.keys[h] = u64::MAX;
                return Some(self.slots[h]);
            }
            h = (h + 1) & mask;
        }
    }
}

/// Where the kernel keeps its tetrahedra: four vertex words and four neighbour words each.
pub(crate) trait Store {
    /// Word `i` of the vertex array.
    fn v(&self, i: usize) -> u32;
    /// Sets word `i` of the vertex array.
    fn set_v(&mut self, i: usize, x: u32);
    /// Word `i` of the neighbour array.
    fn n(&self, i: usize) -> u32;
    /// Sets word `i` of the neighbour array.
    fn set_n(&mut self, i: usize, x: u32);
    /// Number of tetrahedron slots.
    fn num_tets(&self) -> usize;
    /// The four vertex words of slot `t`.
    fn cell(&self, t: usize) -> [u32; 4];
    /// Slots that [`Store::fresh`] can still give.
    fn room(&self) -> usize;
    /// A new slot (its words are then overwritten); `None` past [`Store::room`].
    fn fresh(&mut self) -> Option<u32>;
}

/// The sequential store: two zero-filled vectors (untouched pages cost no memory), of which
/// the first `len` tetrahedra are in use, and ranges of spare slots (left by parallel
/// phases) that are handed out first. A slot that was never written is all zeros, so it has
/// a repeated vertex, which no real tetrahedron has ([`is_live`]).
pub(crate) struct Plain {
    pub(crate) verts: Vec<u32>,
    pub(crate) nbrs: Vec<u32>,
    pub(crate) len: usize,
    pub(crate) spare: Vec<std::ops::Range<u32>>,
}

impl Plain {
    /// Room for `tets` tetrahedra before any reallocation.
    pub(crate) fn with_capacity(tets: usize) -> Self {
        Self {
            verts: vec![0; 4 * tets],
            nbrs: vec![0; 4 * tets],
            len: 0,
            spare: Vec::new(),
        }
    }

    /// Makes room for `tets` slots in all.
    pub(crate) fn reserve_slots(&mut self, tets: usize) {
        if self.verts.len() < 4 * tets {
            self.verts.resize(4 * tets, 0);
            self.nbrs.resize(4 * tets, 0);
        }
    }

    /// The vertex and neighbour words of the first `len` slots.
    pub(crate) fn into_parts(mut self) -> (Vec<u32>, Vec<u32>) {
        self.verts.truncate(4 * self.len);
        self.nbrs.truncate(4 * self.len);
        (self.verts, self.nbrs)
    }
}

/// Whether the vertex words `v` of a slot hold a finite tetrahedron (not an infinite one, a
/// freed slot or a slot never used).
#[inline]
pub(crate) fn is_live(v: [u32; 4]) -> bool {
    v[3] != INF && v[0] != v[1]
}

impl Store for Plain {
    #[inline(always)]
    fn v(&self, i: usize) -> u32 {
        self.verts[i]
    }
    #[inline(always)]
    fn cell(&self, t: usize) -> [u32; 4] {
        // One bounds check for the four words.
        match self.verts.get(4 * t..4 * t + 4) {
            Some(&[a, b, c, d]) => [a, b, c, d],
            _ => [0; 4],
        }
    }
    #[inline(always)]
    fn set_v(&mut self, i: usize, x: u32) {
        self.verts[i] = x;
    }
    #[inline(always)]
    fn n(&self, i: usize) -> u32 {
        self.nbrs[i]
    }
    #[inline(always)]
    fn set_n(&mut self, i: usize, x: u32) {
        self.nbrs[i] = x;
    }
    #[inline(always)]
    fn num_tets(&self) -> usize {
        self.len
    }
    fn room(&self) -> usize {
        // Neighbour words hold 4·slot + face in a u32.
        (MAX_SLOTS as usize).saturating_sub(self.len)
    }
    #[inline]
    fn fresh(&mut self) -> Option<u32> {
        while let Some(r) = self.spare.last_mut() {
            if let Some(t) = r.next() {
                return Some(t);
            }
            self.spare.pop();
        }
        if self.len >= MAX_SLOTS as usize {
            return None;
        }
        if 4 * self.len == self.verts.len() {
            let n = (2 * self.verts.len()).max(64);
            self.verts.resize(n, 0);
            self.nbrs.resize(n, 0);
        }
        self.len += 1;
        Some(self.len as u32 - 1)
    }
}

/// A region's view of the shared store during a parallel phase: every word is an atomic
/// (relaxed: the region rules make the words a region reads stable, see `parallel`), and
/// new slots come from the region's own ranges, taken from the back.
pub(crate) struct Shared<'a> {
    pub(crate) verts: &'a [AtomicU32],
    pub(crate) nbrs: &'a [AtomicU32],
    pub(crate) ranges: Vec<std::ops::Range<u32>>,
}

impl Store for Shared<'_> {
    #[inline(always)]
    fn v(&self, i: usize) -> u32 {
        self.verts[i].load(Relaxed)
    }
    #[inline(always)]
    fn cell(&self, t: usize) -> [u32; 4] {
        match self.verts.get(4 * t..4 * t + 4) {
            Some([a, b, c, d]) => [a, b, c, d].map(|w| w.load(Relaxed)),
            _ => [0; 4],
        }
    }
    #[inline(always)]
    fn set_v(&mut self, i: usize, x: u32) {
        self.verts[i].store(x, Relaxed);
    }
    #[inline(always)]
    fn n(&self, i: usize) -> u32 {
        self.nbrs[i].load(Relaxed)
    }
    #[inline(always)]
    fn set_n(&mut self, i: usize, x: u32) {
        self.nbrs[i].store(x, Relaxed);
    }
    #[inline(always)]
    fn num_tets(&self) -> usize {
        self.verts.len() / 4
    }
    fn room(&self) -> usize {
        self.ranges.iter().map(|r| r.len()).sum()
    }
    #[inline]
    fn fresh(&mut self) -> Option<u32> {
        while let Some(r) = self.ranges.last_mut() {
            if let Some(t) = r.next() {
                return Some(t);
            }
            self.ranges.pop();
        }
        None
    }
}

/// The vertices a region may touch: a tetrahedron is the region's when all four of its
/// vertices are (the infinite vertex is nobody's).
#[derive(Copy, Clone)]
pub(crate) struct Owner<'a> {
    /// Region numbers per vertex, four bits per phase.
    pub(crate) of: &'a [u8],
    /// 0 or 4: which four bits.
    pub(crate) shift: u8,
    pub(crate) me: u8,
}

impl Owner<'_> {
    /// The region of vertex `x` (none for the infinite vertex).
    #[inline(always)]
    pub(crate) fn region(&self, x: u32) -> Option<u8> {
        self.of.get(x as usize).map(|&o| (o >> self.shift) & 15)
    }

    #[inline(always)]
    fn owns(&self, v: [u32; 4]) -> bool {
        let (mask, me) = (15u8 << self.shift, self.me << self.shift);
        v.iter()
            .all(|&x| self.of.get(x as usize).is_some_and(|&o| o & mask == me))
    }
}

/// What became of a point.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// It is a vertex now.
    Inserted,
    /// It equals this vertex.
    Duplicate(u32),
    /// Its insertion would touch tetrahedra outside the region (or the region is out of
    /// slots): nothing was changed; insert it later.
    Deferred,
}

/// Counters of one run.
#[derive(Copy, Clone, Debug, Default)]
pub struct KernelStats {
    /// Walk steps over all insertions.
    pub walk_steps: u64,
    /// Walks that ran past their step budget and fell back to a scan (never expected).
    pub walk_fallbacks: u64,
    /// Tetrahedra deleted (cavity sizes summed).
    pub deleted: u64,
    /// Insertions deferred by a parallel region to a later phase.
    pub deferred: u64,
}

impl KernelStats {
    /// Adds another run's counters.
    pub(crate) fn add(&mut self, o: &Self) {
        self.walk_steps += o.walk_steps;
        self.walk_fallbacks += o.walk_fallbacks;
        self.deleted += o.deleted;
        self.deferred += o.deferred;
    }
}

/// The triangulation under construction.
pub(crate) struct Kernel<'p, S> {
    pts: &'p [[f64; 3]],
    ex: Exactness,
    pub(crate) store: S,
    owner: Option<Owner<'p>>,
    stack: Vec<u32>,
    cavity: Vec<u32>,
    bnd: Vec<Boundary>,
    pub(crate) free: Vec<u32>,
    edges: EdgeTable,
    pub(crate) last: u32,
    rng: SplitMix64,
    pub(crate) stats: KernelStats,
}

impl<'p> Kernel<'p, Plain> {
    /// Starts from the tetrahedron `first` (four point ids that are not coplanar) and its four
    /// infinite neighbours. `capacity` is the expected number of tetrahedra.
    pub(crate) fn new(
        pts: &'p [[f64; 3]],
        ex: Exactness,
        first: [u32; 4],
        capacity: usize,
    ) -> Self {
        let mut k = Self {
            pts,
            ex,
            store: Plain::with_capacity(capacity.max(8)),
            owner: None,
            stack: Vec::new(),
            cavity: Vec::new(),
            bnd: Vec::new(),
            free: Vec::new(),
            edges: EdgeTable::new(),
            last: 0,
            rng: SplitMix64::new(0x2545_F491_4F6C_DD1D),
            stats: KernelStats::default(),
        };
        let [a, b, c, d] = first;
        let t = if orient3d_with(
            pts[a as usize],
            pts[b as usize],
            pts[c as usize],
            pts[d as usize],
            &ex,
        ) == Orientation::Negative
        {
            [b, a, c, d]
        } else {
            [a, b, c, d]
        };
        let mut cells = vec![t];
        // Infinite tetrahedron i is across face i of tetrahedron 0. With ∞ in place of vertex
        // i the orientation would flip (∞ is beyond the face, vertex i is not); an odd
        // permutation that moves ∞ to slot 3 restores it.
        for i in 0..4 {
            let [a, b, c, d] = t;
            cells.push(match i {
                0 => [d, b, c, INF],
                1 => [c, a, d, INF],
                2 => [d, a, b, INF],
                _ => [b, a, c, INF],
            });
        }
        for cell in cells {
            let u = k.store.fresh().unwrap_or(0) as usize;
            k.store.verts[4 * u..4 * u + 4].copy_from_slice(&cell);
            k.store.nbrs[4 * u..4 * u + 4].fill(u32::MAX);
        }
        for i in 0..4u32 {
            let u = i + 1;
            k.store.nbrs[i as usize] = 4 * u + 3;
            k.store.nbrs[4 * u as usize + 3] = i;
        }
        // Infinite tetrahedra are glued to each other along the edges (x, ∞) of the hull.
        for u in 1..5u32 {
            for f in 0..3u32 {
                if k.store.nbrs[(4 * u + f) as usize] != u32::MAX {
                    continue;
                }
                let e = k.face_edge(u, f);
                let twin = (1..5u32)
                    .filter(|&w| w != u)
                    .flat_map(|w| (0..3u32).map(move |g| (w, g)))
                    .find(|&(w, g)| k.face_edge(w, g) == e);
                if let Some((w, g)) = twin {
                    k.store.nbrs[(4 * u + f) as usize] = 4 * w + g;
                    k.store.nbrs[(4 * w + g) as usize] = 4 * u + f;
                }
            }
        }
        k
    }

    /// A tetrahedron of `owner` near p, for a region's first walk: the walk's end, or the
    /// first such tetrahedron in a bounded search around it. Deterministic.
    pub(crate) fn seek(&mut self, p: [f64; 3], owner: Owner<'_>) -> Option<u32> {
        let t = match self.locate(p) {
            Located::Cell(t) | Located::Vertex(_, t) => t,
            Located::Outside => return None,
        };
        let mut seen = vec![t];
        let mut k = 0;
        while k < seen.len() && seen.len() < 512 {
            let u = seen[k];
            k += 1;
            if owner.owns(self.tet(u)) {
                return Some(u);
            }
            for i in 0..4 {
                let n = self.store.nbrs[4 * u as usize + i] >> 2;
                if !seen.contains(&n) {
                    seen.push(n);
                }
            }
        }
        None
    }

    /// The finite edge of face `f` (< 3) of infinite tetrahedron `u`, sorted.
    fn face_edge(&self, u: u32, f: u32) -> (u32, u32) {
        let v: Vec<u32> = (0..3)
            .filter(|&j| j != f)
            .map(|j| self.store.verts[(4 * u + j) as usize])
            .collect();
        (v[0].min(v[1]), v[0].max(v[1]))
    }
}

impl<'p, S: Store> Kernel<'p, S> {
    /// A kernel over `store` that only touches the tetrahedra of `owner`, starting its walks
    /// at `last`.
    pub(crate) fn region(
        pts: &'p [[f64; 3]],
        ex: Exactness,
        store: S,
        owner: Owner<'p>,
        last: u32,
    ) -> Self {
        Self {
            pts,
            ex,
            store,
            owner: Some(owner),
            stack: Vec::new(),
            cavity: Vec::new(),
            bnd: Vec::new(),
            free: Vec::new(),
            edges: EdgeTable::new(),
            last,
            rng: SplitMix64::new(0x2545_F491_4F6C_DD1D ^ u64::from(owner.me)),
            stats: KernelStats::default(),
        }
    }

    /// Whether this kernel may touch a tetrahedron with vertices `v`.
    #[inline(always)]
    fn may_touch(&self, v: [u32; 4]) -> bool {
        self.owner.is_none_or(|o| o.owns(v))
    }

    #[inline(always)]
    fn p(&self, v: u32) -> [f64; 3] {
        self.pts[v as usize]
    }

    #[inline(always)]
    fn tet(&self, t: u32) -> [u32; 4] {
        let [a, b, c, d] = self.store.cell(t as usize);
        [a & !MARK, b, c, d]
    }

    #[inline(always)]
    fn marked(&self, t: u32) -> bool {
        self.store.v(4 * t as usize) & MARK != 0
    }

    /// Number of tetrahedra, infinite ones included.
    pub(crate) fn num_tets(&self) -> usize {
        self.store.num_tets()
    }

    /// Whether tetrahedron `t` conflicts with p (see the module docs).
    #[inline]
    fn conflicts(&self, t: u32, p: [f64; 3]) -> bool {
        let v = self.tet(t);
        if v[3] == INF {
            match orient3d_with(self.p(v[0]), self.p(v[1]), self.p(v[2]), p, &self.ex) {
                Orientation::Positive => true,
                Orientation::Negative => false,
                Orientation::Zero => {
                    let m = self.store.n(4 * t as usize + 3) >> 2;
                    self.marked(m) || self.finite_conflicts(m, p)
                }
            }
        } else {
            self.finite_conflicts(t, p)
        }
    }

    #[inline(always)]
    fn finite_conflicts(&self, t: u32, p: [f64; 3]) -> bool {
        let v = self.tet(t);
        let q = [self.p(v[0]), self.p(v[1]), self.p(v[2]), self.p(v[3])];
        insphere_positive_sos(&q, p, &self.ex) == Sphere::Inside
    }

    /// Finds a tetrahedron in conflict with p, or the vertex equal to p.
    fn locate(&mut self, p: [f64; 3]) -> Located {
        let mut t = self.last;
        if self.store.v(4 * t as usize + 3) == INF {
            t = self.store.n(4 * t as usize + 3) >> 2;
        }
        let mut prev = u32::MAX;
        let budget = 64 + 4 * self.num_tets() as u64;
        let mut steps = 0u64;
        'walk: loop {
            steps += 1;
            let v = self.tet(t);
            if !self.may_touch(v) {
                self.stats.walk_steps += steps;
                // Start the next walk from the region's tetrahedron closest to p.
                if prev != u32::MAX {
                    self.last = prev;
                }
                return Located::Outside;
            }
            if steps > budget {
                self.stats.walk_steps += steps;
                self.stats.walk_fallbacks += 1;
                if self.owner.is_some() {
                    return Located::Outside;
                }
                return self.locate_by_scan(p);
            }
            if v[3] == INF {
                // Entered across a hull face that p is strictly beyond.
                self.stats.walk_steps += steps;
                return Located::Cell(t);
            }
            let q = [self.p(v[0]), self.p(v[1]), self.p(v[2]), self.p(v[3])];
            let r = self.rng.next_u64() as usize;
            for j in 0..4 {
                let i = (r + j) & 3;
                let n = self.store.n(4 * t as usize + i) >> 2;
                if n == prev {
                    continue;
                }
                let mut f = q;
                f[i] = p;
                if orient3d_with(f[0], f[1], f[2], f[3], &self.ex) == Orientation::Negative {
                    prev = t;
                    t = n;
                    continue 'walk;
                }
            }
            self.stats.walk_steps += steps;
            return match (0..4).find(|&k| q[k] == p) {
                Some(k) => Located::Vertex(v[k], t),
                None => Located::Cell(t),
            };
        }
    }

    /// The walk's safety net: a scan of every tetrahedron, O(n) but certain.
    #[cold]
    fn locate_by_scan(&self, p: [f64; 3]) -> Located {
        for t in 0..self.num_tets() as u32 {
            let v = self.tet(t);
            if v[0] == DEAD || v[0] == v[1] {
                continue;
            }
            if v[3] == INF {
                if orient3d_with(self.p(v[0]), self.p(v[1]), self.p(v[2]), p, &self.ex)
                    == Orientation::Positive
                {
                    return Located::Cell(t);
                }
                continue;
            }
            let q = [self.p(v[0]), self.p(v[1]), self.p(v[2]), self.p(v[3])];
            let inside = (0..4).all(|i| {
                let mut f = q;
                f[i] = p;
                orient3d_with(f[0], f[1], f[2], f[3], &self.ex) != Orientation::Negative
            });
            if inside {
                return match (0..4).find(|&k| q[k] == p) {
                    Some(k) => Located::Vertex(v[k], t),
                    None => Located::Cell(t),
                };
            }
        }
        // Every point is inside the hull or strictly beyond one of its faces, so this is not
        // reached; if it were, the caller reports an internal error.
        Located::Outside
    }

    /// Inserts point `pi`.
    pub(crate) fn insert(&mut self, pi: u32) -> Outcome {
        let p = self.p(pi);
        let t0 = match self.locate(p) {
            Located::Vertex(v, _) => return Outcome::Duplicate(v),
            Located::Outside => {
                self.stats.deferred += 1;
                return Outcome::Deferred;
            }
            Located::Cell(t) => t,
        };
        if !self.find_cavity(t0, pi, p) {
            for k in 0..self.cavity.len() + self.stack.len() {
                let t = self
                    .cavity
                    .get(k)
                    .copied()
                    .unwrap_or_else(|| self.stack[k - self.cavity.len()]);
                let b = 4 * t as usize;
                let v = self.store.v(b);
                self.store.set_v(b, v & !MARK);
            }
            self.stats.deferred += 1;
            return Outcome::Deferred;
        }
        self.stats.deleted += self.cavity.len() as u64;
        self.edges.reset(self.bnd.len() * 3 / 2 + 1);
        // New cells take the cavity's slots, then free ones, then new ones; cavity slots
        // left over (a cavity can have more cells than boundary faces) become free.
        let bnd = std::mem::take(&mut self.bnd);
        let mut u = 0;
        for (k, b) in bnd.iter().enumerate() {
            u = match self.cavity.get(k) {
                Some(&c) => c,
                None => match self.free.pop() {
                    Some(f) => f,
                    None => self.store.fresh().unwrap_or(0),
                },
            };
            let base = 4 * u as usize;
            for i in 0..4 {
                self.store.set_v(base + i, b.verts[i]);
            }
            self.store.set_n(base + b.face as usize, b.outer);
            self.store.set_n(b.outer as usize, 4 * u + b.face);
            for f in 0..4u32 {
                if f == b.face {
                    continue;
                }
                // Face f of the new cell holds p and the edge of the boundary face that is
                // opposite vertex f.
                let [x, y] = OTHER_TWO[f as usize & 3][b.face as usize & 3];
                let (a, c) = (b.verts[x & 3], b.verts[y & 3]);
                let key = (u64::from(a.min(c)) << 32) | u64::from(a.max(c));
                let slot = 4 * u + f;
                if let Some(twin) = self.edges.match_or_put(key, slot) {
                    self.store.set_n(base + f as usize, twin);
                    self.store.set_n(twin as usize, slot);
                }
            }
        }
        for k in bnd.len()..self.cavity.len() {
            let t = self.cavity[k];
            let base = 4 * t as usize;
            self.store.set_v(base, DEAD);
            self.store.set_v(base + 3, INF);
            self.free.push(t);
        }
        self.bnd = bnd;
        self.last = u;
        Outcome::Inserted
    }

    /// Grows the cavity of p from `t0`, recording its boundary; `false` (with the cavity
    /// still marked) when it reaches outside the region or the region lacks slots.
    fn find_cavity(&mut self, t0: u32, pi: u32, p: [f64; 3]) -> bool {
        self.stack.clear();
        self.cavity.clear();
        self.bnd.clear();
        if !self.may_touch(self.tet(t0)) {
            return false;
        }
        let b0 = 4 * t0 as usize;
        let v0 = self.store.v(b0);
        self.store.set_v(b0, v0 | MARK);
        self.stack.push(t0);
        while let Some(t) = self.stack.pop() {
            self.cavity.push(t);
            for i in 0..4 {
                let s = self.store.n(4 * t as usize + i);
                let n = s >> 2;
                if self.marked(n) {
                    continue;
                }
                let nv = self.tet(n);
                let inside = if self.owner.is_some() && !self.may_touch(nv) {
                    // Not the region's: it must stay. A shared hull cell that p sees, or
                    // whose plane p is in, would need its neighbour's test: defer.
                    if nv[3] == INF {
                        let o =
                            orient3d_with(self.p(nv[0]), self.p(nv[1]), self.p(nv[2]), p, &self.ex);
                        if o != Orientation::Negative {
                            return false;
                        }
                        false
                    } else if self.finite_conflicts(n, p) {
                        return false;
                    } else {
                        false
                    }
                } else {
                    self.conflicts(n, p)
                };
                if inside {
                    let bn = 4 * n as usize;
                    let vn = self.store.v(bn);
                    self.store.set_v(bn, vn | MARK);
                    self.stack.push(n);
                } else {
                    let mut v = self.tet(t);
                    v[i] = pi;
                    self.bnd.push(Boundary {
                        verts: v,
                        face: i as u32,
                        outer: s,
                    });
                }
            }
        }
        // Every boundary face makes a cell: enough slots?
        let extra = self.bnd.len().saturating_sub(self.cavity.len());
        extra <= self.free.len() || extra - self.free.len() <= self.store.room()
    }

    /// Tests: the vertex p equals (`Some(Ok(v))`), or whether the located cell conflicts
    /// with p (`Some(Err(()))` when it does), by the walk or by the scan.
    #[cfg(test)]
    pub(crate) fn locate_for_test(&mut self, p: [f64; 3], scan: bool) -> Option<Result<u32, ()>> {
        let l = if scan {
            self.locate_by_scan(p)
        } else {
            self.locate(p)
        };
        match l {
            Located::Vertex(v, _) => Some(Ok(v)),
            Located::Cell(t) => self.conflicts(t, p).then_some(Err(())),
            Located::Outside => None,
        }
    }

    /// Checks the data structure (tests): symmetric links across equal faces, positive finite
    /// cells. Returns the first problem.
    #[cfg(test)]
    pub(crate) fn audit(&self) -> Result<(), String> {
        for t in 0..self.num_tets() as u32 {
            let v = self.tet(t);
            if v[0] == DEAD || v[0] == v[1] {
                continue;
            }
            if v[3] != INF {
                let q = v.map(|x| self.p(x));
                if orient3d_with(q[0], q[1], q[2], q[3], &self.ex) != Orientation::Positive {
                    return Err(format!("cell {t} {v:?} not positive"));
                }
                for i in 0..4 {
                    let s = self.store.n(4 * t as usize + i);
                    let w = self.tet(s / 4);
                    let e = w[(s % 4) as usize];
                    if e != INF && self.finite_conflicts(t, self.p(e)) {
                        return Err(format!("face {t}.{i}: vertex {e} inside"));
                    }
                }
            } else {
                let s = self.store.n(4 * t as usize + 3);
                let d = self.tet(s / 4)[(s % 4) as usize];
                let q = v.map(|x| if x == INF { [0.0; 3] } else { self.p(x) });
                if orient3d_with(q[0], q[1], q[2], self.p(d), &self.ex) != Orientation::Negative {
                    return Err(format!("hull cell {t} {v:?} faces inward"));
                }
            }
            for i in 0..4 {
                let s = self.store.n(4 * t as usize + i);
                if self.store.n(s as usize) != 4 * t + i as u32 {
                    return Err(format!("link {t}.{i} -> {s} not symmetric"));
                }
                let (u, j) = (s / 4, s % 4);
                let w = self.tet(u);
                let mut f1: Vec<u32> = (0..4).filter(|&k| k != i).map(|k| v[k]).collect();
                let mut f2: Vec<u32> = (0..4).filter(|&k| k != j as usize).map(|k| w[k]).collect();
                f1.sort_unstable();
                f2.sort_unstable();
                if f1 != f2 {
                    return Err(format!("face {t}.{i} {f1:?} vs {u}.{j} {f2:?}"));
                }
            }
        }
        Ok(())
    }
}
