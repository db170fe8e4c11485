//! Contour surfaces (isosurfaces of a point field, planar in each tetrahedron, as marching
//! tetrahedra finds them; coloured by a second field as in Max, Hanrahan & Crawfis 1990)
//! drawn intermixed with the density cloud by
//! [`RenderMethod::ScanConvert`](crate::RenderMethod::ScanConvert).
//!
//! A surface f = c of a [`ContourSet`] is composited, where a pixel's ray crosses it, as a
//! premultiplied layer of opacity α: emitted α·colour, transmittance 1 − α, between the two
//! parts of the volume segment it splits. Its colour is a constant, or a second field g
//! interpolated exactly at the ray–surface hit and mapped through [`cool_to_warm`] over g's
//! range on the mesh (a constant g maps to the middle of the map).
//!
//! **Which cell draws a surface.** A point is *above* c when f ≥ c and *below* when f < c.
//! A ray's piece in a cell crosses c when one end is above and the other below (half-open
//! in the value, not in depth), and the values at the ends are clamped into the range of
//! the vertices of the face they lie on (as they are mathematically). So a surface that
//! coincides with a face (its three vertices at c) is drawn once, by the cell on its lower
//! side, and a crossing exactly on a face whose vertices are all above (or all below) c
//! is counted by neither cell or by both consistently — exactly once along the ray.

use std::borrow::Cow;

use tetvis_mesh::TetMesh;

use crate::mapping::{Mapping, Scalar};
use crate::RenderError;

/// Isosurfaces of one field, each composited with its own opacity and coloured by a colour
/// or by another field.
#[derive(Clone, Debug, PartialEq)]
pub struct ContourSet {
    /// The contoured point field (a vector field contributes its norm).
    pub field: String,
    /// The iso-values.
    pub values: Vec<f64>,
    /// The opacity of each surface (α in [0, 1]).
    pub opacity: f64,
    /// The surfaces' colour.
    pub color: ContourColor,
}

/// How contour surfaces are coloured.
#[derive(Clone, Debug, PartialEq)]
pub enum ContourColor {
    /// One linear RGB colour.
    Constant([f64; 3]),
    /// A point field, interpolated exactly at the ray–surface hit and mapped through a colour
    /// map over its range.
    Field(String),
}

/// The control points of [`cool_to_warm`]: position in [0, 1] and linear RGB.
pub const COOL_TO_WARM: [(f64, [f64; 3]); 3] = [
    (0.0, [0.23, 0.299, 0.754]),
    (0.5, [0.865, 0.865, 0.865]),
    (1.0, [0.706, 0.016, 0.15]),
];

/// The fixed diverging colour map of contour surfaces coloured by a field: Moreland's
/// cool-to-warm end points and middle, blue (0.23, 0.299, 0.754) at 0, light grey
/// (0.865, 0.865, 0.865) at ½, red (0.706, 0.016, 0.15) at 1, piecewise linear in linear
/// RGB in between ([`COOL_TO_WARM`]). `u` is clamped to [0, 1]; NaN gives the middle.
#[must_use]
pub fn cool_to_warm(u: f64) -> [f64; 3] {
    let u = if u.is_nan() { 0.5 } else { u.clamp(0.0, 1.0) };
    let [(x0, c0), (x1, c1), (x2, c2)] = COOL_TO_WARM;
    let (a, b, w) = if u <= x1 {
        (c0, c1, (u - x0) / (x1 - x0))
    } else {
        (c1, c2, (u - x1) / (x2 - x1))
    };
    std::array::from_fn(|k| (1.0 - w) * a[k] + w * b[k])
}

/// The colour of the surfaces of one set, resolved.
#[derive(Clone, Debug)]
pub(crate) enum Paint<'m> {
    /// One colour.
    Constant([f64; 3]),
    /// A field mapped by [`cool_to_warm`] over `range`: per point (linear in cells) or per
    /// cell.
    Field {
        values: Cow<'m, [f32]>,
        per_cell: bool,
        range: [f64; 2],
    },
}

/// A [`ContourSet`] checked against a mesh, with its field values.
#[derive(Clone, Debug)]
pub(crate) struct ResolvedContours<'m> {
    /// The contoured field, per point.
    pub field: Cow<'m, [f32]>,
    /// The iso-values, increasing, without repeats.
    pub values: Vec<f64>,
    /// The surfaces' opacity.
    pub opacity: f64,
    /// Their colour.
    pub paint: Paint<'m>,
}

impl<'m> ResolvedContours<'m> {
    /// Resolves `set` on `mesh`.
    ///
    /// # Errors
    /// [`RenderError::BadMapping`] naming the problem: the contoured field is missing or
    /// is not a point field, a field has NaN or infinite values, an iso-value is not
    /// finite, the opacity is outside [0, 1], the colour is negative or not finite, or the
    /// colour field is missing.
    pub(crate) fn new(set: &ContourSet, mesh: &'m TetMesh) -> Result<Self, RenderError> {
        let bad = |m: String| Err(RenderError::BadMapping(m));
        let name = set.field.as_str();
        let field = match lookup(mesh, name, "contour")? {
            Scalar::Point(v) => v,
            Scalar::Cell(_) => {
                return bad(format!(
                    "the contour field {name:?} is a cell field; contours need a point field"
                ))
            }
        };
        if let Some(v) = set.values.iter().find(|v| !v.is_finite()) {
            return bad(format!(
                "the contour value {v} of field {name:?} is not finite"
            ));
        }
        if !(0.0..=1.0).contains(&set.opacity) {
            return bad(format!(
                "the contour opacity {} of field {name:?} is not in [0, 1]",
                set.opacity
            ));
        }
        let mut values = set.values.clone();
        values.sort_by(f64::total_cmp);
        values.dedup();
        let paint = match &set.color {
            ContourColor::Constant(c) => {
                if c.iter().any(|v| !v.is_finite() || *v < 0.0) {
                    return bad(format!(
                        "the contour colour {c:?} of field {name:?} must be finite and ≥ 0"
                    ));
                }
                Paint::Constant(*c)
            }
            ContourColor::Field(g) => {
                let s = lookup(mesh, g, "contour colour")?;
                let range = s.range();
                let (values, per_cell) = match s {
                    Scalar::Point(v) => (v, false),
                    Scalar::Cell(v) => (v, true),
                };
                Paint::Field {
                    values,
                    per_cell,
                    range,
                }
            }
        };
        Ok(Self {
            field,
            values,
            opacity: set.opacity,
            paint,
        })
    }

    /// The surface colour for colour-field value `g` (ignored for a constant colour).
    #[inline]
    pub(crate) fn color_of(&self, g: f64) -> [f64; 3] {
        match &self.paint {
            Paint::Constant(c) => *c,
            Paint::Field { range, .. } => {
                let span = range[1] - range[0];
                let u = if span > 0.0 {
                    (g - range[0]) / span
                } else {
                    0.5
                };
                cool_to_warm(u)
            }
        }
    }
}

/// A field's values as the mapping reads them (point fields first, `point:`/`cell:`
/// prefixes, vector norms, finite values checked), with `what` in the error.
fn lookup<'m>(mesh: &'m TetMesh, name: &str, what: &str) -> Result<Scalar<'m>, RenderError> {
    let named = |e: RenderError| {
        RenderError::BadMapping(match e {
            RenderError::BadMapping(m) => format!("{what} field: {m}"),
            RenderError::MissingField { name, available } => {
                format!("{what} field: the mesh has no field {name:?}; {available}")
            }
            e => format!("{what} field: {e}"),
        })
    };
    let probe = Mapping::constant(name, [0.0; 3], 0.0).map_err(named)?;
    Ok(probe.resolve(mesh).map_err(named)?.opacity)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_colour_map_hits_its_control_points() {
        for (u, c) in COOL_TO_WARM {
            assert_eq!(cool_to_warm(u), c);
        }
        let mid = cool_to_warm(0.25);
        for (k, m) in mid.iter().enumerate() {
            let want = 0.5 * (COOL_TO_WARM[0].1[k] + COOL_TO_WARM[1].1[k]);
            assert!((m - want).abs() < 1e-15);
        }
        assert_eq!(cool_to_warm(-3.0), COOL_TO_WARM[0].1);
        assert_eq!(cool_to_warm(7.0), COOL_TO_WARM[2].1);
        assert_eq!(cool_to_warm(f64::NAN), COOL_TO_WARM[1].1);
    }
}
