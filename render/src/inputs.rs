//! What a rendering method reads from a mesh besides its geometry: named scalar and vector
//! fields, resolved once per frame, and a sampler that evaluates a point field anywhere.
//!
//! The emission–absorption methods (ray casting, projected tetrahedra, scan conversion)
//! read their two scalars through [`Mapping::resolve`](crate::mapping::Mapping::resolve),
//! which turns a vector field into its norm. Methods that need the vector itself (line
//! integral convolution, flow volumes, vector splats) read it here instead:
//! [`VectorField::resolve`] keeps the three components.
//!
//! ```
//! use tetvis_mesh::{Field, TetMesh};
//! use tetvis_render::inputs::{PointSampler, VectorField};
//!
//! let mut mesh = TetMesh::new(
//!     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
//!     vec![[0, 1, 2, 3]],
//! )?;
//! // v(x, y, z) = (x, 2y, 3z), linear, so interpolation reproduces it exactly.
//! let v: Vec<f32> = mesh.points().iter().flat_map(|p| [p[0], 2.0 * p[1], 3.0 * p[2]])
//!     .map(|x| x as f32).collect();
//! mesh.insert_point_field(Field::new("v", 3, v)?)?;
//! let field = VectorField::resolve(&mesh, "v")?;
//! let mut sampler = PointSampler::new(&mesh);
//! let at = sampler.vector(&field, [0.25, 0.25, 0.25])?;
//! assert!((at[1] - 0.5).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use tetvis_mesh::field::interpolate;
use tetvis_mesh::locate::locate;
use tetvis_mesh::{Association, CellId, Field, FieldSet, TetMesh};

use crate::mapping::missing_field;
use crate::RenderError;

/// Looks a field up by name among a point and a cell field set (a mesh's or a grid's):
/// point fields first, then cell fields, then the `point:` and `cell:` prefixes (the one
/// rule for every field a scene names: the mapping's, the contours', the methods' inputs).
pub(crate) fn find_field<'m>(
    (pd, cd): (&'m FieldSet, &'m FieldSet),
    name: &str,
) -> Option<(&'m Field, Association)> {
    pd.get(name)
        .map(|f| (f, Association::Point))
        .or_else(|| cd.get(name).map(|f| (f, Association::Cell)))
        .or_else(|| {
            name.strip_prefix("point:")
                .and_then(|n| pd.get(n))
                .map(|f| (f, Association::Point))
        })
        .or_else(|| {
            name.strip_prefix("cell:")
                .and_then(|n| cd.get(n))
                .map(|f| (f, Association::Cell))
        })
}

/// Finds `name` with `components` components.
fn resolve<'m>(
    mesh: &'m TetMesh,
    name: &str,
    components: usize,
    expected: &'static str,
) -> Result<(&'m Field, Association), RenderError> {
    let sets = (mesh.point_data(), mesh.cell_data());
    let (field, association) = find_field(sets, name).ok_or_else(|| missing_field(sets, name))?;
    if field.components() != components {
        return Err(RenderError::WrongArity {
            name: field.name().to_string(),
            association: association.as_str(),
            components: field.components(),
            expected,
        });
    }
    Ok((field, association))
}

/// A scalar field of the mesh, point or cell, borrowed as stored.
#[derive(Copy, Clone, Debug)]
pub struct ScalarField<'m> {
    field: &'m Field,
    association: Association,
}

impl<'m> ScalarField<'m> {
    /// The one-component field `name` of `mesh`.
    ///
    /// # Errors
    /// [`RenderError::MissingField`] when the mesh has no such field,
    /// [`RenderError::WrongArity`] when it has more than one component.
    pub fn resolve(mesh: &'m TetMesh, name: &str) -> Result<Self, RenderError> {
        let (field, association) = resolve(mesh, name, 1, "1 (a scalar)")?;
        Ok(Self { field, association })
    }

    /// Point or cell.
    #[must_use]
    pub fn association(&self) -> Association {
        self.association
    }

    /// The values, one per point or cell.
    #[must_use]
    pub fn values(&self) -> &'m [f32] {
        self.field.values()
    }

    /// The field as stored.
    #[must_use]
    pub fn field(&self) -> &'m Field {
        self.field
    }
}

/// A 3-component field of the mesh, point or cell, kept as vectors (not turned into their
/// norm).
#[derive(Copy, Clone, Debug)]
pub struct VectorField<'m> {
    field: &'m Field,
    association: Association,
}

impl<'m> VectorField<'m> {
    /// The three-component field `name` of `mesh`.
    ///
    /// # Errors
    /// [`RenderError::MissingField`] when the mesh has no such field,
    /// [`RenderError::WrongArity`] when it does not have exactly 3 components.
    pub fn resolve(mesh: &'m TetMesh, name: &str) -> Result<Self, RenderError> {
        let (field, association) = resolve(mesh, name, 3, "3 (a vector)")?;
        Ok(Self { field, association })
    }

    /// Point or cell.
    #[must_use]
    pub fn association(&self) -> Association {
        self.association
    }

    /// The vectors, one per point or cell.
    #[must_use]
    pub fn vectors(&self) -> impl ExactSizeIterator<Item = [f32; 3]> + 'm {
        // `resolve` checked 3 components, so the length is a multiple of 3.
        self.field
            .values()
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
    }

    /// The vector of point or cell `i`, in f64.
    ///
    /// # Panics
    /// If `i` is out of range.
    #[must_use]
    pub fn at(&self, i: usize) -> [f64; 3] {
        self.field.vector_at(i)
    }

    /// The field as stored.
    #[must_use]
    pub fn field(&self) -> &'m Field {
        self.field
    }
}

/// Evaluates fields of one mesh at arbitrary points: exact point location
/// ([`tetvis_mesh::locate::locate`]) from the cell of the previous query, then barycentric
/// interpolation ([`tetvis_mesh::field::interpolate`]) for point fields, or the cell's value
/// for cell fields.
///
/// Successive queries along a streamline or a ray are cheap: each walk starts where the last
/// one ended. A sampler is not shared between threads; make one per thread (they are small).
#[derive(Clone, Debug)]
pub struct PointSampler<'m> {
    mesh: &'m TetMesh,
    hint: Option<CellId>,
}

impl<'m> PointSampler<'m> {
    /// A sampler on `mesh`, with no walk hint yet.
    #[must_use]
    pub fn new(mesh: &'m TetMesh) -> Self {
        Self { mesh, hint: None }
    }

    /// The cell that holds `p` and `p`'s barycentric coordinates in it; the cell becomes
    /// the hint of the next query.
    ///
    /// # Errors
    /// [`RenderError::Mesh`] with [`tetvis_mesh::MeshError::Outside`] when no cell holds
    /// `p` (or `p` is not finite), [`tetvis_mesh::MeshError::Empty`] for a mesh without
    /// cells.
    pub fn locate(&mut self, p: [f64; 3]) -> Result<(CellId, [f64; 4]), RenderError> {
        let found = locate(self.mesh, p, self.hint)?;
        self.hint = Some(found.cell);
        Ok((found.cell, found.bary))
    }

    fn sample(
        &mut self,
        field: &Field,
        association: Association,
        p: [f64; 3],
    ) -> Result<Vec<f64>, RenderError> {
        let (cell, bary) = self.locate(p)?;
        Ok(match association {
            Association::Point => interpolate(field, self.mesh.cells()[cell.index()], bary),
            Association::Cell => field
                .tuple(cell.index())
                .iter()
                .map(|&x| f64::from(x))
                .collect(),
        })
    }

    /// The value of `field` at `p`.
    ///
    /// # Errors
    /// As [`PointSampler::locate`].
    pub fn scalar(&mut self, field: &ScalarField<'_>, p: [f64; 3]) -> Result<f64, RenderError> {
        let v = self.sample(field.field, field.association, p)?;
        Ok(v[0])
    }

    /// The vector of `field` at `p`.
    ///
    /// # Errors
    /// As [`PointSampler::locate`].
    pub fn vector(
        &mut self,
        field: &VectorField<'_>,
        p: [f64; 3],
    ) -> Result<[f64; 3], RenderError> {
        let v = self.sample(field.field, field.association, p)?;
        Ok([v[0], v[1], v[2]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Five tetrahedra of the unit cube (corner cut), every cell positive.
    fn cube() -> TetMesh {
        let pts = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [0.0, 1.0, 1.0],
            [1.0, 1.0, 1.0],
        ];
        let cells = vec![
            [0, 1, 2, 4],
            [1, 3, 2, 7],
            [1, 5, 7, 4],
            [2, 7, 6, 4],
            [1, 2, 4, 7],
        ];
        TetMesh::new(pts, cells).expect("mesh")
    }

    fn linear(p: [f64; 3]) -> [f64; 3] {
        [
            1.0 + 2.0 * p[0] - p[1],
            0.5 * p[2] - 3.0 * p[0],
            p[0] + p[1] + p[2],
        ]
    }

    fn with_fields() -> TetMesh {
        let mut mesh = cube();
        let v: Vec<f32> = mesh
            .points()
            .iter()
            .flat_map(|&p| linear(p))
            .map(|x| x as f32)
            .collect();
        let s: Vec<f32> = mesh.points().iter().map(|&p| linear(p)[0] as f32).collect();
        let c: Vec<f32> = (0..mesh.num_cells()).map(|c| c as f32).collect();
        let cv: Vec<f32> = (0..mesh.num_cells() * 3).map(|c| c as f32).collect();
        let fields = [
            (true, Field::new("v", 3, v)),
            (true, Field::scalar("s", s)),
            (false, Field::scalar("id", c)),
            (false, Field::new("w", 3, cv)),
        ];
        for (point, f) in fields {
            let f = f.expect("field");
            if point {
                mesh.insert_point_field(f).expect("point field");
            } else {
                mesh.insert_cell_field(f).expect("cell field");
            }
        }
        mesh
    }

    /// A linear point field sampled anywhere inside equals its formula (the f32 storage of
    /// the vertex values is the only rounding: their values are small integers and halves,
    /// so exact).
    #[test]
    fn a_linear_field_sampled_anywhere_equals_the_formula() {
        let mesh = with_fields();
        let v = VectorField::resolve(&mesh, "v").expect("v");
        let s = ScalarField::resolve(&mesh, "s").expect("s");
        assert_eq!(v.association(), Association::Point);
        assert_eq!(v.vectors().len(), mesh.num_points());
        let mut sampler = PointSampler::new(&mesh);
        let mut seed = 7u64;
        for _ in 0..200 {
            let p: [f64; 3] = std::array::from_fn(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 11) as f64 / (1u64 << 53) as f64
            });
            let want = linear(p);
            let got = sampler.vector(&v, p).expect("inside");
            for k in 0..3 {
                assert!(
                    (got[k] - want[k]).abs() < 1e-12,
                    "{p:?}: {got:?} vs {want:?}"
                );
            }
            let got = sampler.scalar(&s, p).expect("inside");
            assert!((got - want[0]).abs() < 1e-12);
        }
    }

    #[test]
    fn cell_fields_give_the_value_of_the_cell_that_holds_the_point() {
        let mesh = with_fields();
        let id = ScalarField::resolve(&mesh, "cell:id").expect("id");
        let w = VectorField::resolve(&mesh, "w").expect("w");
        assert_eq!(id.association(), Association::Cell);
        let mut sampler = PointSampler::new(&mesh);
        // The centroid of cell 4 lies inside it only.
        let c = mesh.cells()[4];
        let p: [f64; 3] = std::array::from_fn(|k| {
            c.iter().map(|&v| mesh.points()[v as usize][k]).sum::<f64>() / 4.0
        });
        assert_eq!(sampler.scalar(&id, p).expect("inside"), 4.0);
        assert_eq!(sampler.vector(&w, p).expect("inside"), [12.0, 13.0, 14.0]);
        assert_eq!(w.at(4), [12.0, 13.0, 14.0]);
    }

    #[test]
    fn missing_and_wrong_arity_fields_are_typed_errors() {
        let mesh = with_fields();
        match VectorField::resolve(&mesh, "pressure") {
            Err(RenderError::MissingField { name, available }) => {
                assert_eq!(name, "pressure");
                assert!(available.contains("v (vector)"), "{available}");
            }
            other => panic!("{other:?}"),
        }
        match VectorField::resolve(&mesh, "s") {
            Err(RenderError::WrongArity {
                components: 1,
                association: "point",
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            ScalarField::resolve(&mesh, "v"),
            Err(RenderError::WrongArity { components: 3, .. })
        ));
        let v = VectorField::resolve(&mesh, "v").expect("v");
        let mut sampler = PointSampler::new(&mesh);
        assert!(matches!(
            sampler.vector(&v, [2.0, 0.5, 0.5]),
            Err(RenderError::Mesh(tetvis_mesh::MeshError::Outside(_)))
        ));
    }
}
