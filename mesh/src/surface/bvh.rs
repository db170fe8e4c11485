//! A bounding volume hierarchy over triangles: axis-aligned boxes, median splits.
//!
//! Nodes are stored in depth-first preorder: the left child of an internal node `i` is
//! `i + 1`, its right child is stored in the node. Every split is at the median of the
//! triangle centroids along the longest axis of their box (ties broken by triangle id, so the
//! tree depends only on the input), and a node of at most [`LEAF_SIZE`] triangles is a leaf.
//! A child therefore holds at most ⌈n/2⌉ of its parent's n < 2³² triangles, so a leaf is at
//! most 29 levels below the root: traversal stacks of [`STACK`] entries never overflow (a
//! depth-first traversal holds at most one pending sibling per level, plus one).

use rayon::prelude::*;

/// Triangles per leaf, at most.
pub(crate) const LEAF_SIZE: usize = 8;

/// The size of a traversal stack (see the module docs for why it is enough).
pub(crate) const STACK: usize = 64;

/// Subtrees of more triangles than this are built in parallel.
const PAR_BUILD: usize = 1 << 14;

/// A node: its box and either its triangles or its right child.
#[derive(Copy, Clone, Debug, Default)]
pub(crate) struct Node {
    /// The smallest corner of the box around the node's triangles.
    pub min: [f64; 3],
    /// The largest corner.
    pub max: [f64; 3],
    /// A leaf: its first triangle (in tree order); an internal node: its right child.
    pub index: u32,
    /// A leaf: how many triangles it has (> 0); an internal node: 0.
    pub count: u32,
}

impl Node {
    /// Whether the node is a leaf.
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }

    /// The squared distance from `q` to the box (0 inside).
    #[inline]
    pub fn box_dist2(&self, q: [f64; 3]) -> f64 {
        let d = [0, 1, 2].map(|a| (self.min[a] - q[a]).max(q[a] - self.max[a]).max(0.0));
        d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    }
}

/// The tree, with the triangles' corners in tree order.
#[derive(Clone, Debug)]
pub(crate) struct Bvh {
    /// The nodes, in preorder; node 0 is the root.
    pub nodes: Vec<Node>,
    /// The corners of the triangles, in tree order (leaf by leaf).
    pub tris: Vec<[[f64; 3]; 3]>,
    /// For each triangle in tree order, its id in the surface.
    pub order: Vec<u32>,
}

#[derive(Copy, Clone)]
struct Item {
    lo: [f64; 3],
    hi: [f64; 3],
    centroid: [f64; 3],
    id: u32,
}

/// How many nodes a subtree over `n` triangles has.
fn subtree_nodes(n: usize) -> usize {
    if n <= LEAF_SIZE {
        1
    } else {
        1 + subtree_nodes(n / 2) + subtree_nodes(n - n / 2)
    }
}

impl Bvh {
    /// Builds the tree over triangles given by their corners (at least one; fewer than 2³²).
    pub fn build(corners: &[[[f64; 3]; 3]]) -> Self {
        let mut items: Vec<Item> = corners
            .par_iter()
            .enumerate()
            .with_min_len(4096)
            .map(|(id, t)| {
                let mut lo = t[0];
                let mut hi = t[0];
                for p in &t[1..] {
                    for a in 0..3 {
                        lo[a] = lo[a].min(p[a]);
                        hi[a] = hi[a].max(p[a]);
                    }
                }
                let centroid = [0, 1, 2].map(|a| (t[0][a] + t[1][a] + t[2][a]) / 3.0);
                Item {
                    lo,
                    hi,
                    centroid,
                    id: id as u32,
                }
            })
            .collect();
        let mut nodes = vec![Node::default(); subtree_nodes(items.len().max(1))];
        if !items.is_empty() {
            build_rec(&mut nodes, 0, &mut items, 0);
        }
        let order: Vec<u32> = items.iter().map(|it| it.id).collect();
        let tris = order.iter().map(|&i| corners[i as usize]).collect();
        Self { nodes, tris, order }
    }

    /// The root's box.
    pub fn root(&self) -> &Node {
        &self.nodes[0]
    }
}

/// Builds the subtree over `items` into `nodes` (exactly [`subtree_nodes`] long), whose
/// first entry has index `base`; `first` is the tree-order position of `items[0]`.
fn build_rec(nodes: &mut [Node], base: usize, items: &mut [Item], first: usize) {
    let n = items.len();
    if n <= LEAF_SIZE {
        items.sort_unstable_by_key(|it| it.id);
        let mut node = Node {
            min: items[0].lo,
            max: items[0].hi,
            index: first as u32,
            count: n as u32,
        };
        for it in &items[1..] {
            for a in 0..3 {
                node.min[a] = node.min[a].min(it.lo[a]);
                node.max[a] = node.max[a].max(it.hi[a]);
            }
        }
        nodes[0] = node;
        return;
    }
    let mut lo = items[0].centroid;
    let mut hi = lo;
    for it in &items[1..] {
        for a in 0..3 {
            lo[a] = lo[a].min(it.centroid[a]);
            hi[a] = hi[a].max(it.centroid[a]);
        }
    }
    let ext = [0, 1, 2].map(|a| hi[a] - lo[a]);
    let axis = if ext[0] >= ext[1] && ext[0] >= ext[2] {
        0
    } else if ext[1] >= ext[2] {
        1
    } else {
        2
    };
    let mid = n / 2;
    items.select_nth_unstable_by(mid, |a, b| {
        a.centroid[axis]
            .total_cmp(&b.centroid[axis])
            .then(a.id.cmp(&b.id))
    });
    let (left_items, right_items) = items.split_at_mut(mid);
    let left_nodes = subtree_nodes(mid);
    let (head, rest) = nodes.split_at_mut(1);
    let (left, right) = rest.split_at_mut(left_nodes);
    let right_base = base + 1 + left_nodes;
    if n > PAR_BUILD {
        rayon::join(
            || build_rec(left, base + 1, left_items, first),
            || build_rec(right, right_base, right_items, first + mid),
        );
    } else {
        build_rec(left, base + 1, left_items, first);
        build_rec(right, right_base, right_items, first + mid);
    }
    let (l, r) = (&left[0], &right[0]);
    head[0] = Node {
        min: [0, 1, 2].map(|a| l.min[a].min(r.min[a])),
        max: [0, 1, 2].map(|a| l.max[a].max(r.max[a])),
        index: right_base as u32,
        count: 0,
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_triangles(n: usize) -> Vec<[[f64; 3]; 3]> {
        (0..n)
            .map(|i| {
                let x = (i * 7919 % n) as f64;
                [[x, 0., 0.], [x + 1., 0., 0.], [x, 1., (i % 3) as f64]]
            })
            .collect()
    }

    #[test]
    fn every_triangle_is_in_one_leaf_and_inside_its_boxes() {
        for n in [1, 7, 8, 9, 100, 1000, 40_000] {
            let t = grid_triangles(n);
            let b = Bvh::build(&t);
            assert_eq!(b.nodes.len(), subtree_nodes(n));
            let mut seen = vec![0u32; n];
            let mut stack = vec![(0usize, 0usize)];
            let mut max_depth = 0;
            while let Some((i, depth)) = stack.pop() {
                max_depth = max_depth.max(depth);
                let node = b.nodes[i];
                if node.is_leaf() {
                    let r = node.index as usize..(node.index + node.count) as usize;
                    for k in r {
                        seen[b.order[k] as usize] += 1;
                        for p in b.tris[k] {
                            assert!((0..3).all(|a| node.min[a] <= p[a] && p[a] <= node.max[a]));
                        }
                        assert_eq!(b.tris[k], t[b.order[k] as usize]);
                    }
                } else {
                    for c in [i + 1, node.index as usize] {
                        let child = b.nodes[c];
                        assert!((0..3).all(|a| node.min[a] <= child.min[a]));
                        assert!((0..3).all(|a| child.max[a] <= node.max[a]));
                        stack.push((c, depth + 1));
                    }
                }
            }
            assert!(seen.iter().all(|&s| s == 1), "n = {n}");
            assert!(max_depth < STACK / 2, "depth {max_depth}");
        }
    }

    #[test]
    fn the_tree_does_not_depend_on_the_thread_count() {
        let t = grid_triangles(50_000);
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build();
        let three = rayon::ThreadPoolBuilder::new().num_threads(3).build();
        let (Ok(one), Ok(three)) = (one, three) else {
            return;
        };
        let a = one.install(|| Bvh::build(&t));
        let b = three.install(|| Bvh::build(&t));
        assert_eq!(a.order, b.order);
        assert_eq!(a.nodes.len(), b.nodes.len());
        for (x, y) in a.nodes.iter().zip(&b.nodes) {
            assert_eq!(
                (x.min, x.max, x.index, x.count),
                (y.min, y.max, y.index, y.count)
            );
        }
    }
}
