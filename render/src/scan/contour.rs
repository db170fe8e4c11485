//! Contour surfaces (isosurfaces of a point field, planar in each tetrahedron; REFERENCES
//! §4.3–4.4) drawn intermixed with the density cloud by [`Method::ScanConvert`](crate::Method::ScanConvert).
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

use tetvis_mesh::{Field, FieldSet, TetMesh};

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
        let (pd, cd) = (mesh.point_data(), mesh.cell_data());
        let name = set.field.as_str();
        let field = match point_field(pd, name) {
            Some(f) => values_of(f, "contour")?,
            None if cell_field(cd, name).is_some() => {
                return bad(format!(
                    "the contour field {name:?} is a cell field; contours need a point field"
                ))
            }
            None => {
                return bad(format!(
                    "the mesh has no contour field {name:?}; point fields: {}",
                    describe(pd)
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
                let (values, per_cell) = if let Some(f) = point_field(pd, g) {
                    (values_of(f, "contour colour")?, false)
                } else if let Some(f) = cell_field(cd, g) {
                    (values_of(f, "contour colour")?, true)
                } else {
                    return bad(format!(
                        "the mesh has no contour colour field {g:?}; point fields: {}; cell \
                         fields: {}",
                        describe(pd),
                        describe(cd)
                    ));
                };
                let range = values
                    .iter()
                    .fold([f64::INFINITY, f64::NEG_INFINITY], |r, &v| {
                        [r[0].min(f64::from(v)), r[1].max(f64::from(v))]
                    });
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

/// A point field by name, or with the `point:` prefix.
fn point_field<'f>(pd: &'f FieldSet, name: &str) -> Option<&'f Field> {
    pd.get(name)
        .or_else(|| name.strip_prefix("point:").and_then(|n| pd.get(n)))
}

/// A cell field by name, or with the `cell:` prefix.
fn cell_field<'f>(cd: &'f FieldSet, name: &str) -> Option<&'f Field> {
    cd.get(name)
        .or_else(|| name.strip_prefix("cell:").and_then(|n| cd.get(n)))
}

fn describe(set: &FieldSet) -> String {
    if set.is_empty() {
        return "none".into();
    }
    set.iter()
        .map(|f| f.name().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A field's scalar values (the norm of each tuple for vectors), all finite.
fn values_of<'f>(f: &'f Field, what: &str) -> Result<Cow<'f, [f32]>, RenderError> {
    let vals: Cow<'f, [f32]> = if f.is_scalar() {
        Cow::Borrowed(f.values())
    } else {
        Cow::Owned(
            f.values()
                .chunks_exact(f.components().max(1))
                .map(|t| {
                    let s: f64 = t.iter().map(|&v| f64::from(v) * f64::from(v)).sum();
                    s.sqrt() as f32
                })
                .collect(),
        )
    };
    if let Some(i) = vals.iter().position(|v| !v.is_finite()) {
        return Err(RenderError::BadMapping(format!(
            "the {what} field {:?} has a non-finite value at index {i}",
            f.name()
        )));
    }
    Ok(vals)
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
