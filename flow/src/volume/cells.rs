//! The tetrahedra between two layers of a flow volume, from vertex keys alone.
//!
//! A vertex is a trace at a layer; its key `layer << 32 | trace` orders all vertices of
//! the volume (layer first), and the output mesh numbers its points in that order, so the
//! rules below speak of the output's vertex ids.
//!
//! - **A prism** (a triangle of the front and the same triangle one layer on) becomes 3
//!   tetrahedra, each quadrilateral side split along the diagonal from its smallest vertex
//!   (Dompierre, Labbé, Vallet & Camarero, "How to subdivide pyramids, prisms and
//!   hexahedra into tetrahedra", 1999): two neighbours split their shared side alike, and
//!   the three diagonals never form a cycle, so 3 tetrahedra always fill the prism.
//! - **A transition** (a front triangle whose image was refined: new traces on its edges or
//!   inside it) is a polyhedron: the bottom triangle, the refined top triangles, and one
//!   side per edge, a quadrilateral (split as above) or, where new traces lie on the top
//!   edge, a polygon X, Y, Y′ = q_n, …, q_0 = X′ split into the triangle (X, Y, q_k) with
//!   q_k the smallest new vertex on the edge, a fan from Y over q_n … q_k and a fan from X
//!   over q_k … q_0. The rule reads only the side's own vertices, so the neighbour across
//!   the side makes the same triangles: no hanging node. The polyhedron is the cone of its
//!   smallest new vertex over every boundary triangle that does not hold it, which fills it
//!   exactly when the polyhedron is star-shaped from that vertex; the builder checks every
//!   tetrahedron's orientation exactly and halves the time step where one is flat or
//!   inverted.

/// A vertex: `layer << 32 | trace`.
pub(crate) type Key = u64;

/// The key of `trace` at `layer`.
#[inline]
pub(crate) fn key(layer: u32, trace: u32) -> Key {
    (u64::from(layer) << 32) | u64::from(trace)
}

/// The trace of a key.
#[inline]
pub(crate) fn trace_of(k: Key) -> u32 {
    k as u32
}

/// The layer of a key.
#[inline]
pub(crate) fn layer_of(k: Key) -> u32 {
    (k >> 32) as u32
}

/// The prism `bot` → `top` (top[i] above bot[i]) as 3 tetrahedra (orientation not fixed).
pub(crate) fn prism(bot: [Key; 3], top: [Key; 3]) -> [[Key; 4]; 3] {
    let all = [bot[0], bot[1], bot[2], top[0], top[1], top[2]];
    let mut i = (0..6).min_by_key(|&i| all[i]).unwrap_or(0);
    let (mut lo, mut hi) = (bot, top);
    if i >= 3 {
        std::mem::swap(&mut lo, &mut hi);
        i -= 3;
    }
    lo.rotate_left(i);
    hi.rotate_left(i);
    let [a, b, c] = lo;
    let [a2, b2, c2] = hi;
    // `a` is the smallest: the sides (a, b, b2, a2) and (a, c, c2, a2) split from it.
    let first = [a, a2, b2, c2];
    let m = b.min(c).min(b2).min(c2);
    if m == b || m == c2 {
        [first, [a, b, c, c2], [a, b, c2, b2]]
    } else {
        [first, [a, b, c, b2], [a, b2, c, c2]]
    }
}

/// The boundary triangles of one side (X, Y at the bottom; the top chain X′ = q_0 … q_n =
/// Y′), outward when the bottom triangle is counter-clockwise about the flow.
fn side(x: Key, y: Key, chain: &[Key], out: &mut Vec<[Key; 3]>) {
    let n = chain.len() - 1;
    if n == 1 {
        let (x2, y2) = (chain[0], chain[1]);
        let m = x.min(y).min(x2).min(y2);
        if m == x || m == y2 {
            out.extend([[x, y, y2], [x, y2, x2]]);
        } else {
            out.extend([[x, y, x2], [y, y2, x2]]);
        }
        return;
    }
    let k = (1..n).min_by_key(|&i| chain[i]).unwrap_or(1);
    out.push([x, y, chain[k]]);
    for i in k..n {
        out.push([y, chain[i + 1], chain[i]]);
    }
    for i in 0..k {
        out.push([x, chain[i + 1], chain[i]]);
    }
}

/// The transition from the bottom triangle `bot` (counter-clockwise about the flow) to the
/// refined `tops` (same orientation), with `chains[e]` the top vertices along edge e of
/// `bot` (e = (a, b), (b, c), (c, a)) from its first end to its second, ends included.
/// Appends the cone's tetrahedra (orientation not fixed) to `out`.
pub(crate) fn transition(
    bot: [Key; 3],
    tops: &[[Key; 3]],
    chains: [&[Key]; 3],
    faces: &mut Vec<[Key; 3]>,
    out: &mut Vec<[Key; 4]>,
) {
    faces.clear();
    let [a, b, c] = bot;
    faces.push([a, c, b]);
    faces.extend_from_slice(tops);
    side(a, b, chains[0], faces);
    side(b, c, chains[1], faces);
    side(c, a, chains[2], faces);
    let corners = [chains[0][0], chains[1][0], chains[2][0]];
    let Some(apex) = tops
        .iter()
        .flatten()
        .copied()
        .filter(|v| !corners.contains(v))
        .min()
    else {
        return;
    };
    out.extend(
        faces
            .iter()
            .filter(|f| !f.contains(&apex))
            .map(|f| [f[0], f[1], f[2], apex]),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// Every triangle of the tetrahedra, counted: interior ones twice, the boundary once.
    fn faces_of(tets: &[[Key; 4]]) -> HashMap<[Key; 3], u32> {
        let mut m = HashMap::new();
        for t in tets {
            for skip in 0..4 {
                let mut f: Vec<Key> = (0..4).filter(|&i| i != skip).map(|i| t[i]).collect();
                f.sort_unstable();
                *m.entry([f[0], f[1], f[2]]).or_insert(0) += 1;
            }
        }
        m
    }

    #[test]
    fn every_prism_labelling_gives_three_tetrahedra_sharing_their_faces() {
        // All 720 orders of the six keys: the diagonal rule never makes a cycle.
        let mut perm = [0u64, 1, 2, 3, 4, 5];
        let mut count = 0;
        permutations(&mut perm, 0, &mut |p| {
            let tets = prism([p[0], p[1], p[2]], [p[3], p[4], p[5]]);
            let f = faces_of(&tets);
            // 3 tets: 12 face slots, 2 interior faces shared → 8 boundary faces.
            assert_eq!(f.values().filter(|&&n| n == 2).count(), 2);
            assert_eq!(f.values().filter(|&&n| n == 1).count(), 8);
            count += 1;
        });
        assert_eq!(count, 720);
    }

    fn permutations(p: &mut [u64; 6], k: usize, f: &mut impl FnMut(&[u64; 6])) {
        if k == p.len() {
            f(p);
            return;
        }
        for i in k..p.len() {
            p.swap(k, i);
            permutations(p, k + 1, f);
            p.swap(k, i);
        }
    }

    #[test]
    fn a_split_edge_gives_a_cone_of_five() {
        // Bottom 0,1,2; top 10,11,12 and 13 on the edge 10–11.
        let tops = [[10, 13, 12], [13, 11, 12]];
        let (mut faces, mut out) = (Vec::new(), Vec::new());
        transition(
            [0, 1, 2],
            &tops,
            [&[10, 13, 11], &[11, 12], &[12, 10]],
            &mut faces,
            &mut out,
        );
        assert_eq!(out.len(), 5);
        assert!(out.iter().all(|t| t[3] == 13));
        let f = faces_of(&out);
        // The boundary is the polyhedron's: bottom, two tops, the split side's 3, two
        // quadrilaterals' 2 each = 10.
        assert_eq!(f.values().filter(|&&n| n == 1).count(), 10);
    }
}
