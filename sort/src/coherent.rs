//! Re-sorting after a camera move by repairing the previous order (Pearce & Kelly, "A
//! dynamic topological sort algorithm for directed acyclic graphs", JEA 2006), instead of
//! sorting again.
//!
//! A small move changes the side of few face planes (about 0.5 % of the faces for a
//! 1-degree turn of the camera around a 1M-cell mesh). The previous order still honours
//! every constraint that did not change; each new constraint u → v it breaks (v placed
//! before u) is inserted the Pearce–Kelly way: the cells reachable from v that sit before
//! u, and the cells reaching u that sit after v, are found by two searches bounded by those
//! positions, and their positions are dealt out again with the second set first. Every
//! constraint that held still holds; the searches only follow constraints that hold, so
//! the ones not yet inserted cannot mislead them. A search that reaches u from v has found
//! a cycle, and a repair whose searches visit more than a budget of cells is abandoned:
//! in both cases the caller sorts from scratch.
//!
//! The repaired order is a correct visibility order for the new view, but it need not be
//! the order a sort from scratch would give (both are deterministic functions of the
//! views sorted).

use std::collections::HashSet;

use crate::mpvo::{predecessors, successors, Extra, Faces};

/// The previous order and the position of every cell in it (spatial numbering).
#[derive(Clone, Debug, Default)]
pub struct Repair {
    order: Vec<u32>,
    pos: Vec<u32>,
}

/// Why a repair was abandoned.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Abandoned {
    /// There is no previous order (or it is for another mesh).
    NoOrder,
    /// A new constraint closes a cycle.
    Cycle,
    /// The searches visited more cells than the budget.
    Budget,
}

impl Repair {
    /// Forgets the previous order.
    pub fn clear(&mut self) {
        self.order.clear();
        self.pos.clear();
    }

    /// Heap bytes held.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        (self.order.capacity() + self.pos.capacity()) * 4
    }

    /// Remembers `order` (a complete order of all cells, spatial numbering).
    pub fn set(&mut self, order: &[u32]) {
        self.order.clear();
        self.order.extend_from_slice(order);
        self.pos.resize(order.len(), 0);
        for (k, &c) in order.iter().enumerate() {
            self.pos[c as usize] = k as u32;
        }
    }

    /// The current order.
    #[must_use]
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Inserts the constraints `pending` (u drawn before v, spatial numbering) into the
    /// previous order, where the graph is the face DAG of `mask` (input numbering, as
    /// [`crate::mpvo::Sides::mask`]) plus `extra`. Returns the number of cells the searches
    /// visited. On `Err` the order is left inconsistent and must be replaced.
    ///
    /// # Errors
    /// [`Abandoned`] as its variants say.
    pub fn repair(
        &mut self,
        faces: &Faces,
        mask: &[u8],
        extra: &Extra,
        pending: impl IntoIterator<Item = (u32, u32)>,
        budget: usize,
    ) -> Result<usize, Abandoned> {
        if self.order.len() != mask.len() || self.order.is_empty() {
            return Err(Abandoned::NoOrder);
        }
        let mut work = 0usize;
        let mut seen: HashSet<u32> = HashSet::new();
        let (mut fwd, mut bwd, mut stack) = (Vec::new(), Vec::new(), Vec::new());
        for (u, v) in pending {
            let (lo, hi) = (self.pos[v as usize], self.pos[u as usize]);
            if lo > hi {
                continue; // Already honoured.
            }
            // Forward from v through constraints that hold, up to u's position.
            seen.clear();
            fwd.clear();
            stack.clear();
            stack.push(v);
            seen.insert(v);
            while let Some(w) = stack.pop() {
                fwd.push(w);
                let pw = self.pos[w as usize];
                let succ = successors(faces, mask, extra, w);
                for x in succ {
                    let px = self.pos[x as usize];
                    if x == u {
                        return Err(Abandoned::Cycle);
                    }
                    if px > pw && px < hi && seen.insert(x) {
                        stack.push(x);
                    }
                }
            }
            // Backward from u through constraints that hold, down to v's position.
            seen.clear();
            bwd.clear();
            stack.push(u);
            seen.insert(u);
            while let Some(w) = stack.pop() {
                bwd.push(w);
                let pw = self.pos[w as usize];
                for x in predecessors(faces, mask, extra, w) {
                    let px = self.pos[x as usize];
                    if px < pw && px > lo && seen.insert(x) {
                        stack.push(x);
                    }
                }
            }
            work += fwd.len() + bwd.len();
            if work > budget {
                return Err(Abandoned::Budget);
            }
            // Deal the positions out again: the cells reaching u first, then the cells
            // reachable from v, each set in its old relative order.
            fwd.sort_unstable_by_key(|&w| self.pos[w as usize]);
            bwd.sort_unstable_by_key(|&w| self.pos[w as usize]);
            let mut slots: Vec<u32> = fwd
                .iter()
                .chain(bwd.iter())
                .map(|&w| self.pos[w as usize])
                .collect();
            slots.sort_unstable();
            for (&w, &p) in bwd.iter().chain(fwd.iter()).zip(&slots) {
                self.pos[w as usize] = p;
                self.order[p as usize] = w;
            }
        }
        Ok(work)
    }
}
