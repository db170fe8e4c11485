//! Streamlines: the points of a trace through a [`VectorSource`], with their parameter
//! values and why each direction stopped.
//!
//! ```
//! use tetvis_flow::{trace, GridField, TraceOptions};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let grid = tetvis_flow::demo::two_charge_grid(17)?;
//! let field = GridField::new(&grid, "E")?;
//! let line = trace(&field, [-0.3, 0.1, 0.0], &TraceOptions::DEFAULT.with_max_length(0.5))?;
//! assert!(line.points.len() > 2);
//! # Ok(())
//! # }
//! ```

use glam::DVec3;

use crate::field::VectorSource;
use crate::integrate::{Direction, Piece, Stop, TraceOptions, Walker};
use crate::FlowError;

/// A traced streamline.
#[derive(Clone, Debug, PartialEq)]
pub struct Streamline {
    /// The points, from the backward end to the forward end.
    pub points: Vec<DVec3>,
    /// The parameter (arc length or time) at each point: negative backward, 0 at the seed.
    pub params: Vec<f64>,
    /// The index of the seed in `points`.
    pub seed: usize,
    /// Why the forward trace stopped (`None` if not traced).
    pub forward: Option<Stop>,
    /// Why the backward trace stopped (`None` if not traced).
    pub backward: Option<Stop>,
    /// The steps taken, both directions together.
    pub steps: usize,
}

/// Traces the streamline of `source` through `seed`.
///
/// # Errors
/// [`FlowError::SeedOutside`] when the seed is outside the domain, and the errors of
/// [`TraceOptions::validate`].
pub fn trace<S: VectorSource>(
    source: &S,
    seed: [f64; 3],
    opts: &TraceOptions,
) -> Result<Streamline, FlowError> {
    opts.validate()?;
    let start = DVec3::from(seed);
    let mut cur = S::Cursor::default();
    if source.sample(start, &mut cur).is_none() {
        return Err(FlowError::SeedOutside(seed));
    }
    let one = |sign: f64, cur: &mut S::Cursor| {
        let w = Walker {
            source,
            opts: *opts,
            sign,
        };
        let mut pts = Vec::new();
        let mut taus = Vec::new();
        let (stop, steps) = w.run(start, cur, &mut |pc: &Piece| {
            pts.push(pc.end());
            taus.push(pc.tau * sign);
        });
        (pts, taus, stop, steps)
    };
    let mut line = Streamline {
        points: Vec::new(),
        params: Vec::new(),
        seed: 0,
        forward: None,
        backward: None,
        steps: 0,
    };
    if matches!(opts.direction, Direction::Backward | Direction::Both) {
        let (p, t, stop, steps) = one(-1.0, &mut cur.clone());
        line.points.extend(p.into_iter().rev());
        line.params.extend(t.into_iter().rev());
        line.backward = Some(stop);
        line.steps += steps;
    }
    line.seed = line.points.len();
    line.points.push(start);
    line.params.push(0.0);
    if matches!(opts.direction, Direction::Forward | Direction::Both) {
        let (p, t, stop, steps) = one(1.0, &mut cur);
        line.points.extend(p);
        line.params.extend(t);
        line.forward = Some(stop);
        line.steps += steps;
    }
    Ok(line)
}
