//! Floating-point helpers of the verifier: rays, their clipping by a tetrahedron, sample
//! points. They build witnesses and choose which cells a sampled ray
//! crosses; they never decide an order (that is [`crate::occlusion`]'s, exactly).

use tetvis_mesh::random::Uniform;
use tetvis_mesh::vector::{cross, dot, sub};

use crate::view::View;

/// A tetrahedron's four corners.
pub(crate) type Tet = [[f64; 3]; 4];

/// The viewer's ray through `q`: origin, direction, and whether it is a half-line (from the
/// eye) rather than a whole line (orthographic).
pub(crate) fn ray_through(view: &View, q: [f64; 3]) -> ([f64; 3], [f64; 3], bool) {
    match view {
        View::Perspective { eye } => (*eye, sub(q, *eye), true),
        View::Orthographic { direction } => (q, *direction, false),
    }
}

/// The parameter interval (t₀, t₁), t₀ < t₁, of o + t·d inside the tetrahedron `t` (either
/// orientation, not flat), with t ≥ 0 for a half-line; `None` when the ray misses it.
pub(crate) fn clip(t: &Tet, o: [f64; 3], d: [f64; 3], half: bool) -> Option<(f64, f64)> {
    let mut lo = if half { 0.0 } else { f64::NEG_INFINITY };
    let mut hi = f64::INFINITY;
    for f in 0..4 {
        let [i, j, k] = [(f + 1) % 4, (f + 2) % 4, (f + 3) % 4];
        let mut n = cross(sub(t[j], t[i]), sub(t[k], t[i]));
        if dot(n, sub(t[f], t[i])) > 0.0 {
            n = n.map(|x| -x); // outward
        }
        // Inside where n·(o + s·d − t_i) ≤ 0.
        let num = -dot(n, sub(o, t[i]));
        let den = dot(n, d);
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else if den > 0.0 {
            hi = hi.min(num / den);
        } else {
            lo = lo.max(num / den);
        }
    }
    (lo < hi).then_some((lo, hi))
}

/// The point of `t` with barycentric weights `w` (summing to 1).
pub(crate) fn at(t: &Tet, w: [f64; 4]) -> [f64; 3] {
    std::array::from_fn(|c| (0..4).map(|v| w[v] * t[v][c]).sum())
}

/// A uniform point inside `t`, from four numbers of `u` (exponential weights, normalised).
pub(crate) fn point_in(u: &mut Uniform, t: &Tet) -> [f64; 3] {
    let w: [f64; 4] = std::array::from_fn(|_| -(u.next_f64().max(1e-300)).ln());
    let s: f64 = w.iter().sum();
    at(t, w.map(|x| x / s))
}
