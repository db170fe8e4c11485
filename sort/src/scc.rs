//! Strongly connected components (Tarjan), iterative, over the cells Kahn's algorithm could
//! not order.

const UNSEEN: u32 = u32::MAX;

/// Tarjan's state over local node numbers.
struct Tarjan {
    index: Vec<u32>,
    low: Vec<u32>,
    on_stack: Vec<bool>,
    stack: Vec<u32>,
    /// The DFS path: (node, its successors not yet looked at).
    dfs: Vec<(u32, Vec<u32>)>,
    next: u32,
}

impl Tarjan {
    fn visit(&mut self, v: usize, succ: Vec<u32>) {
        self.index[v] = self.next;
        self.low[v] = self.next;
        self.next += 1;
        self.stack.push(v as u32);
        self.on_stack[v] = true;
        self.dfs.push((v as u32, succ));
    }
}

/// The strongly connected components of the graph restricted to `nodes`, in **topological
/// order of the condensation** (a component comes before every component it has an edge
/// to), each component's nodes ascending. `successors(v)` lists v's successors; those
/// outside `nodes` are ignored. Deterministic: it depends only on the order of `nodes` and
/// of each successor list.
pub fn components<I, F>(nodes: &[u32], mut successors: F) -> Vec<Vec<u32>>
where
    F: FnMut(u32) -> I,
    I: IntoIterator<Item = u32>,
{
    let mut sorted: Vec<u32> = nodes.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let m = sorted.len();
    let mut t = Tarjan {
        index: vec![UNSEEN; m],
        low: vec![0; m],
        on_stack: vec![false; m],
        stack: Vec::new(),
        dfs: Vec::new(),
        next: 0,
    };
    let mut out: Vec<Vec<u32>> = Vec::new();
    let mut succ_of = |v: usize| -> Vec<u32> {
        let mut s: Vec<u32> = successors(sorted[v])
            .into_iter()
            .filter_map(|w| sorted.binary_search(&w).ok().map(|x| x as u32))
            .collect();
        s.reverse();
        s
    };
    for &root in nodes {
        let Ok(r) = sorted.binary_search(&root) else {
            continue;
        };
        if t.index[r] != UNSEEN {
            continue;
        }
        let s = succ_of(r);
        t.visit(r, s);
        while let Some((v, succ)) = t.dfs.last_mut() {
            let v = *v as usize;
            if let Some(w) = succ.pop() {
                let w = w as usize;
                if t.index[w] == UNSEEN {
                    let s = succ_of(w);
                    t.visit(w, s);
                } else if t.on_stack[w] {
                    t.low[v] = t.low[v].min(t.index[w]);
                }
                continue;
            }
            t.dfs.pop();
            if let Some((u, _)) = t.dfs.last() {
                let u = *u as usize;
                t.low[u] = t.low[u].min(t.low[v]);
            }
            if t.low[v] == t.index[v] {
                let mut comp = Vec::new();
                while let Some(w) = t.stack.pop() {
                    t.on_stack[w as usize] = false;
                    comp.push(sorted[w as usize]);
                    if w as usize == v {
                        break;
                    }
                }
                comp.sort_unstable();
                out.push(comp);
            }
        }
    }
    // Tarjan emits a component after every component reachable from it.
    out.reverse();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycles_and_chains() {
        // 0 → 1 → 2 → 0 (a cycle), 2 → 3 → 4 → 3 (another), 5 alone, 6 → 5.
        let edges: Vec<Vec<u32>> = vec![
            vec![1],
            vec![2],
            vec![0, 3],
            vec![4],
            vec![3],
            vec![],
            vec![5],
        ];
        let comps = components(&[0, 1, 2, 3, 4, 5, 6], |v| edges[v as usize].clone());
        let pos = |x: u32| comps.iter().position(|c| c.contains(&x)).expect("present");
        assert!(comps.contains(&vec![0, 1, 2]));
        assert!(comps.contains(&vec![3, 4]));
        assert_eq!(comps.len(), 4);
        assert!(pos(0) < pos(3));
        assert!(pos(6) < pos(5));
    }

    #[test]
    fn nodes_outside_the_subset_are_ignored() {
        let edges: Vec<Vec<u32>> = vec![vec![1], vec![9, 0], vec![]];
        let comps = components(&[0, 1], |v| edges[v as usize].clone());
        assert_eq!(comps, vec![vec![0, 1]]);
    }

    #[test]
    fn a_long_chain_does_not_recurse() {
        let n = 200_000u32;
        let comps = components(&(0..n).collect::<Vec<_>>(), |v| {
            (v + 1 < n).then_some(v + 1)
        });
        assert_eq!(comps.len(), n as usize);
        assert_eq!(comps[0], vec![0]);
    }
}
