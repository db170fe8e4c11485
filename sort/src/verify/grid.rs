//! Screen-space bins: which cells can overlap in projection, as a superset.
//!
//! **Charts.** Orthographic: one chart, the linear map P(p) = (d_k·p_i − d_i·p_k,
//! d_k·p_j − d_j·p_k), where k is the largest component of the direction d and (i, j) the
//! other two; its kernel is exactly d (P's coefficients are the direction's own
//! coordinates), so two cells overlap along d exactly when their P-images overlap.
//! Perspective: a cube map around the eye, six charts, one per signed axis (k, s): the
//! directions δ with s·δ_k ≥ |δ_i|, |δ_j| (a closed pyramid), at (δ_i, δ_j)/(s·δ_k) ∈
//! [−1, 1]². The pyramids cover every direction, so two cells whose direction cones share a
//! direction share it in some chart. Cells behind the eye, around it, or straddling a plane
//! through it are handled by the same bound (below), so nothing depends on where the eye is.
//!
//! **Conservative boxes.** For each cell and chart, a box that contains the exact image:
//! orthographic, the vertex images widened by a bound on their rounding error; perspective,
//! the box of the cell's directions within the pyramid: if the cell's (outward-rounded)
//! bounding box relative to the eye is at L∞ distance m > 0 from the eye, the pyramid part has
//! s·δ_k ≥ max(m, its lower bound) > 0, which bounds each chart coordinate by interval
//! division; when every vertex is strictly in front (s·δ_k > 0, a sign floats get exactly),
//! the vertex images' box is also valid and the two are intersected. A cell whose box
//! contains the eye gets the whole chart. Boxes are rounded outward to `f32`.
//!
//! **Bins.** Each chart is cut into a grid of about one median box per bin (coarsened until
//! the bin entries are at most 8 per cell, so memory stays O(cells) even for huge cells).
//! A pair is a candidate in exactly one bin: on the first chart where their boxes overlap,
//! the bin of the two boxes' largest lower indices (floor of monotone float operations, so
//! a point in both boxes is binned into the same bin for both).

use rayon::prelude::*;

use crate::view::View;

/// Relative rounding margin (generous: each value passes through at most a few operations).
const REL: f64 = 8.0 * f64::EPSILON;
/// Absolute margin, against underflow.
const ABS: f64 = 1e-300;
/// A box (u₀, u₁, v₀, v₁) that any point widens.
const EMPTY: [f64; 4] = [
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// One cell's box in one chart.
#[derive(Copy, Clone, Debug)]
pub(crate) struct Entry {
    /// The cell.
    pub cell: u32,
    /// The chart.
    pub chart: u8,
    /// u₀, u₁, v₀, v₁, rounded outward.
    pub b: [f32; 4],
    /// The bin index ranges x₀, x₁, y₀, y₁ (inclusive) in the chart's grid.
    pub ir: [u16; 4],
}

/// One chart's grid: bins in CSR form, holding entry ids in cell order.
pub(crate) struct ChartGrid {
    lo: [f64; 2],
    scale: [f64; 2],
    n: [usize; 2],
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl ChartGrid {
    fn index(&self, x: f64, axis: usize) -> usize {
        let t = ((x - self.lo[axis]) * self.scale[axis]).floor();
        if t.is_nan() || t <= 0.0 {
            0
        } else {
            (t as usize).min(self.n[axis] - 1)
        }
    }

    /// Bins in the grid.
    pub(crate) fn bins(&self) -> usize {
        self.n[0] * self.n[1]
    }

    /// The entry ids in bin `b`.
    pub(crate) fn bin(&self, b: usize) -> &[u32] {
        &self.items[self.offsets[b] as usize..self.offsets[b + 1] as usize]
    }
}

/// The charts, every non-flat cell's boxes, and the grids.
pub(crate) struct Charts {
    view: View,
    /// Orthographic: the largest component of the direction.
    k: usize,
    /// Entries, sorted by cell.
    pub entries: Vec<Entry>,
    /// `entries[cell_start[c]..cell_start[c + 1]]` are cell c's.
    cell_start: Vec<u32>,
    /// One grid per chart (1 orthographic, 6 perspective; empty charts have one bin).
    pub grids: Vec<ChartGrid>,
}

fn outward(lo: f64, hi: f64) -> [f32; 2] {
    let mut l = lo as f32;
    if f64::from(l) > lo {
        l = l.next_down();
    }
    let mut h = hi as f32;
    if f64::from(h) < hi {
        h = h.next_up();
    }
    [l, h]
}

fn widen(lo: f64, hi: f64) -> (f64, f64) {
    (lo - lo.abs() * REL - ABS, hi + hi.abs() * REL + ABS)
}

impl Charts {
    /// Builds the charts for the cells with `live[c]` (the non-flat ones).
    pub(crate) fn build(
        view: &View,
        points: &[[f64; 3]],
        cells: &[[u32; 4]],
        live: &[bool],
    ) -> Self {
        let k = match view {
            View::Orthographic { direction: d } => {
                let a = d.map(f64::abs);
                if a[0] >= a[1] && a[0] >= a[2] {
                    0
                } else if a[1] >= a[2] {
                    1
                } else {
                    2
                }
            }
            View::Perspective { .. } => 0,
        };
        let n_charts = match view {
            View::Orthographic { .. } => 1,
            View::Perspective { .. } => 6,
        };
        let mut charts = Self {
            view: *view,
            k,
            entries: Vec::new(),
            cell_start: Vec::new(),
            grids: Vec::new(),
        };
        const CHUNK: usize = 4096;
        let chunks: Vec<Vec<Entry>> = cells
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(ci, chunk)| {
                let mut v = Vec::new();
                let mut out = [None; 6];
                for (o, cell) in chunk.iter().enumerate() {
                    let c = ci * CHUNK + o;
                    if !live[c] {
                        continue;
                    }
                    out.fill(None);
                    charts.boxes(&cell.map(|x| points[x as usize]), &mut out);
                    for (chart, b) in out.iter().enumerate() {
                        if let Some([u0, u1, v0, v1]) = *b {
                            let [a, bb] = outward(u0, u1);
                            let [cc, d] = outward(v0, v1);
                            v.push(Entry {
                                cell: c as u32,
                                chart: chart as u8,
                                b: [a, bb, cc, d],
                                ir: [0; 4],
                            });
                        }
                    }
                }
                v
            })
            .collect();
        let mut entries = chunks.concat();
        drop(chunks);
        let mut cell_start = vec![0u32; cells.len() + 1];
        for e in &entries {
            cell_start[e.cell as usize + 1] += 1;
        }
        for c in 0..cells.len() {
            cell_start[c + 1] += cell_start[c];
        }
        charts.cell_start = cell_start;
        for chart in 0..n_charts {
            let grid = build_grid(&mut entries, chart as u8);
            charts.grids.push(grid);
        }
        charts.entries = entries;
        charts
    }

    /// The chart boxes of tetrahedron `t` (u₀, u₁, v₀, v₁, before rounding to `f32`).
    fn boxes(&self, t: &[[f64; 3]; 4], out: &mut [Option<[f64; 4]>; 6]) {
        match self.view {
            View::Orthographic { direction: d } => {
                let k = self.k;
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                let mut b = EMPTY;
                for p in t {
                    for (axis, c) in [(0, i), (2, j)] {
                        let (x, y) = (d[k] * p[c], d[c] * p[k]);
                        let err = (x.abs() + y.abs()) * REL + ABS;
                        let u = x - y;
                        b[axis] = b[axis].min(u - err);
                        b[axis + 1] = b[axis + 1].max(u + err);
                    }
                }
                out[0] = Some(b);
            }
            View::Perspective { eye } => {
                let rel: [[f64; 3]; 4] = t.map(|p| [p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]]);
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for r in &rel {
                    for a in 0..3 {
                        lo[a] = lo[a].min(r[a]);
                        hi[a] = hi[a].max(r[a]);
                    }
                }
                for a in 0..3 {
                    (lo[a], hi[a]) = widen(lo[a], hi[a]);
                }
                // L∞ distance from the eye to the box.
                let m = (0..3).fold(0.0f64, |m, a| m.max(lo[a]).max(-hi[a]));
                for (chart, slot) in out.iter_mut().enumerate() {
                    *slot = pyramid_box(&rel, &lo, &hi, m, chart);
                }
            }
        }
    }

    /// The entries of cell `c`.
    pub(crate) fn of_cell(&self, c: u32) -> &[Entry] {
        let c = c as usize;
        &self.entries[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
    }

    /// The chart and bin a ray through `q` (a point of the scene) falls in, or `None` (the
    /// ray is the eye itself).
    pub(crate) fn locate(&self, q: [f64; 3]) -> Option<(usize, usize)> {
        let (chart, u, v) = match self.view {
            View::Orthographic { direction: d } => {
                let k = self.k;
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                (0, d[k] * q[i] - d[i] * q[k], d[k] * q[j] - d[j] * q[k])
            }
            View::Perspective { eye } => {
                let r = [q[0] - eye[0], q[1] - eye[1], q[2] - eye[2]];
                let a = r.map(f64::abs);
                let k = if a[0] >= a[1] && a[0] >= a[2] {
                    0
                } else if a[1] >= a[2] {
                    1
                } else {
                    2
                };
                if r[k] == 0.0 {
                    return None;
                }
                let s = if r[k] > 0.0 { 0 } else { 1 };
                let z = r[k].abs();
                (2 * k + s, r[(k + 1) % 3] / z, r[(k + 2) % 3] / z)
            }
        };
        let g = &self.grids[chart];
        Some((chart, g.index(v, 1) * g.n[0] + g.index(u, 0)))
    }

    /// Calls `f(a, b)` (cells, a < b in the bin's sweep order) for every pair of cells with
    /// `wanted` whose boxes overlap and whose canonical bin is bin `bin` of chart `chart`:
    /// over all bins, each pair with overlapping boxes exactly once. `scratch` is reused.
    pub(crate) fn pairs_in_bin(
        &self,
        chart: usize,
        bin: usize,
        wanted: &[bool],
        scratch: &mut Vec<(f32, u32)>,
        mut f: impl FnMut(u32, u32),
    ) {
        let g = &self.grids[chart];
        let (bx, by) = (bin % g.n[0], bin / g.n[0]);
        scratch.clear();
        scratch.extend(
            g.bin(bin)
                .iter()
                .filter(|&&e| wanted[self.entries[e as usize].cell as usize])
                .map(|&e| (self.entries[e as usize].b[0], e)),
        );
        if scratch.len() < 2 {
            return;
        }
        scratch.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (x, &(_, ea)) in scratch.iter().enumerate() {
            let a = &self.entries[ea as usize];
            for &(u0, eb) in &scratch[x + 1..] {
                if u0 > a.b[1] {
                    break;
                }
                let b = &self.entries[eb as usize];
                if b.b[2] > a.b[3] || a.b[2] > b.b[3] || b.b[1] < a.b[0] {
                    continue;
                }
                if usize::from(a.ir[0].max(b.ir[0])) != bx
                    || usize::from(a.ir[2].max(b.ir[2])) != by
                {
                    continue;
                }
                if chart > 0 && self.overlap_before(a.cell, b.cell, chart) {
                    continue;
                }
                f(a.cell, b.cell);
            }
        }
    }

    /// Whether cells `a` and `b` have overlapping boxes in a chart before `chart`.
    fn overlap_before(&self, a: u32, b: u32, chart: usize) -> bool {
        let eb = self.of_cell(b);
        self.of_cell(a).iter().any(|x| {
            usize::from(x.chart) < chart
                && eb.iter().any(|y| {
                    y.chart == x.chart
                        && x.b[0] <= y.b[1]
                        && y.b[0] <= x.b[1]
                        && x.b[2] <= y.b[3]
                        && y.b[2] <= x.b[3]
                })
        })
    }
}

/// The box of a cell's directions in the pyramid of `chart` (k = chart / 2, sign + for
/// even charts), or `None` when the cell has no direction there. `rel` are the vertices
/// relative to the eye, [lo, hi] their widened box, m its L∞ distance from the eye.
fn pyramid_box(
    rel: &[[f64; 3]; 4],
    lo: &[f64; 3],
    hi: &[f64; 3],
    m: f64,
    chart: usize,
) -> Option<[f64; 4]> {
    let k = chart / 2;
    let s = if chart.is_multiple_of(2) { 1.0 } else { -1.0 };
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let (zlo, zhi) = if s > 0.0 {
        (lo[k], hi[k])
    } else {
        (-hi[k], -lo[k])
    };
    if zhi <= 0.0 {
        return None;
    }
    let zl = m.max(zlo);
    if zl > zhi {
        return None;
    }
    let mut b: [f64; 4] = [-1.0, 1.0, -1.0, 1.0];
    if zl > 0.0 {
        for (slot, a) in [(0, i), (2, j)] {
            let lo_u = lo[a] / if lo[a] >= 0.0 { zhi } else { zl };
            let hi_u = hi[a] / if hi[a] >= 0.0 { zl } else { zhi };
            let (l, h) = widen(lo_u, hi_u);
            b[slot] = b[slot].max(l);
            b[slot + 1] = b[slot + 1].min(h);
        }
        if rel.iter().all(|r| s * r[k] > 0.0) {
            let mut v = EMPTY;
            for r in rel {
                let z = s * r[k];
                for (slot, a) in [(0, i), (2, j)] {
                    let u = r[a] / z;
                    v[slot] = v[slot].min(u);
                    v[slot + 1] = v[slot + 1].max(u);
                }
            }
            for slot in [0, 2] {
                let (l, h) = widen(v[slot], v[slot + 1]);
                b[slot] = b[slot].max(l);
                b[slot + 1] = b[slot + 1].min(h);
            }
        }
    }
    (b[0] <= b[1] && b[2] <= b[3]).then_some(b)
}

/// The grid of one chart over its entries, whose index ranges it fills in.
fn build_grid(entries: &mut [Entry], chart: u8) -> ChartGrid {
    let ids: Vec<u32> = (0..entries.len() as u32)
        .filter(|&e| entries[e as usize].chart == chart)
        .collect();
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut widths: [Vec<f32>; 2] = [Vec::with_capacity(ids.len()), Vec::with_capacity(ids.len())];
    for &e in &ids {
        let b = entries[e as usize].b;
        for axis in 0..2 {
            lo[axis] = lo[axis].min(f64::from(b[2 * axis]));
            hi[axis] = hi[axis].max(f64::from(b[2 * axis + 1]));
            widths[axis].push(b[2 * axis + 1] - b[2 * axis]);
        }
    }
    let count = ids.len();
    let mut n = [1usize; 2];
    if count > 1 {
        for axis in 0..2 {
            let w = &mut widths[axis];
            let mid = w.len() / 2;
            let (_, med, _) = w.select_nth_unstable_by(mid, f32::total_cmp);
            let extent = hi[axis] - lo[axis];
            let med = f64::from(*med).max(extent / 4096.0);
            n[axis] = if med > 0.0 && extent.is_finite() {
                ((extent / med).ceil() as usize).clamp(1, 4096)
            } else {
                1
            };
        }
        // At most about two bins per entry.
        while n[0] * n[1] > 2 * count + 16 {
            n = [n[0].div_ceil(2), n[1].div_ceil(2)];
        }
    }
    drop(widths);
    let mut grid;
    loop {
        let scale: [f64; 2] = std::array::from_fn(|a| {
            let extent = hi[a] - lo[a];
            if extent > 0.0 && extent.is_finite() {
                n[a] as f64 / extent
            } else {
                0.0
            }
        });
        grid = ChartGrid {
            lo: if count > 0 { lo } else { [0.0; 2] },
            scale,
            n,
            offsets: Vec::new(),
            items: Vec::new(),
        };
        let mut coverage = 0u64;
        for &e in &ids {
            let b = entries[e as usize].b;
            let x0 = grid.index(f64::from(b[0]), 0);
            let x1 = grid.index(f64::from(b[1]), 0);
            let y0 = grid.index(f64::from(b[2]), 1);
            let y1 = grid.index(f64::from(b[3]), 1);
            coverage += ((x1 - x0 + 1) * (y1 - y0 + 1)) as u64;
            entries[e as usize].ir = [x0 as u16, x1 as u16, y0 as u16, y1 as u16];
        }
        if coverage <= 8 * count as u64 + 4096 || n == [1, 1] {
            break;
        }
        n = [n[0].div_ceil(2), n[1].div_ceil(2)];
    }
    let bins = grid.bins();
    let mut offsets = vec![0u32; bins + 1];
    for &e in &ids {
        let [x0, x1, y0, y1] = entries[e as usize].ir.map(usize::from);
        for y in y0..=y1 {
            for x in x0..=x1 {
                offsets[y * n[0] + x + 1] += 1;
            }
        }
    }
    for b in 0..bins {
        offsets[b + 1] += offsets[b];
    }
    let mut cursor = offsets.clone();
    let mut items = vec![0u32; offsets[bins] as usize];
    for &e in &ids {
        let [x0, x1, y0, y1] = entries[e as usize].ir.map(usize::from);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let b = y * n[0] + x;
                items[cursor[b] as usize] = e;
                cursor[b] += 1;
            }
        }
    }
    grid.offsets = offsets;
    grid.items = items;
    grid
}
