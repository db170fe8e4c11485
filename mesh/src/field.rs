//! Named point and cell fields: scalars, 3-vectors or any other tuple size, stored as f32 and
//! computed in f64.

use crate::error::MeshError;

/// What a field is attached to.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Association {
    /// One tuple per point; interpolated linearly inside cells.
    Point,
    /// One tuple per cell; constant inside each cell.
    Cell,
}

impl Association {
    /// `"point"` or `"cell"`.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Point => "point",
            Self::Cell => "cell",
        }
    }
}

/// A named array of tuples with `components` values each.
///
/// Scalars have 1 component and vectors 3; other sizes (tensors, colours) are kept so that a
/// conversion loses nothing. The range is that of the value for scalars and of the Euclidean
/// norm of the tuple otherwise, ignoring NaNs.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    name: String,
    components: usize,
    values: Vec<f32>,
    range: [f64; 2],
}

impl Field {
    /// Makes a field from `values.len() / components` tuples.
    ///
    /// # Errors
    /// [`MeshError::FieldSize`] when `components` is 0 or does not divide the value count.
    pub fn new(
        name: impl Into<String>,
        components: usize,
        values: Vec<f32>,
    ) -> Result<Self, MeshError> {
        let name = name.into();
        if components == 0 || !values.len().is_multiple_of(components) {
            return Err(MeshError::FieldSize {
                expected: values.len().next_multiple_of(components.max(1)),
                got: values.len(),
                name,
            });
        }
        let range = compute_range(&values, components);
        Ok(Self {
            name,
            components,
            values,
            range,
        })
    }

    /// A scalar field.
    ///
    /// # Errors
    /// Never for scalars; the signature matches [`Field::new`].
    pub fn scalar(name: impl Into<String>, values: Vec<f32>) -> Result<Self, MeshError> {
        Self::new(name, 1, values)
    }

    /// The field's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Renames the field.
    pub fn set_name(&mut self, name: impl Into<String>) {
        self.name = name.into();
    }

    /// Values per tuple: 1 for scalars, 3 for vectors.
    #[must_use]
    pub fn components(&self) -> usize {
        self.components
    }

    /// Whether the field is a scalar.
    #[must_use]
    pub fn is_scalar(&self) -> bool {
        self.components == 1
    }

    /// Whether the field is a 3-vector.
    #[must_use]
    pub fn is_vector(&self) -> bool {
        self.components == 3
    }

    /// The number of tuples.
    #[must_use]
    pub fn num_tuples(&self) -> usize {
        self.values.len() / self.components
    }

    /// All values, tuple after tuple.
    #[must_use]
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// Tuple `i`.
    ///
    /// # Panics
    /// If `i >= num_tuples()`.
    #[must_use]
    pub fn tuple(&self, i: usize) -> &[f32] {
        &self.values[i * self.components..(i + 1) * self.components]
    }

    /// Scalar value `i` in f64 (the first component for non-scalars).
    ///
    /// # Panics
    /// If `i >= num_tuples()`.
    #[must_use]
    pub fn scalar_at(&self, i: usize) -> f64 {
        f64::from(self.values[i * self.components])
    }

    /// Vector value `i` in f64 (missing components read as 0).
    ///
    /// # Panics
    /// If `i >= num_tuples()`.
    #[must_use]
    pub fn vector_at(&self, i: usize) -> [f64; 3] {
        let t = self.tuple(i);
        let g = |k: usize| t.get(k).map_or(0.0, |&v| f64::from(v));
        [g(0), g(1), g(2)]
    }

    /// `[min, max]` of the value (scalars) or of the tuple's norm (otherwise), ignoring NaN.
    /// `[NaN, NaN]` when there is no finite value.
    #[must_use]
    pub fn range(&self) -> [f64; 2] {
        self.range
    }

    /// Keeps the tuples at `ids`, in that order (used when cells are split or dropped).
    #[must_use]
    pub fn gather(&self, ids: &[u32]) -> Self {
        let c = self.components;
        let mut values = Vec::with_capacity(ids.len() * c);
        for &i in ids {
            values.extend_from_slice(self.tuple(i as usize));
        }
        let range = compute_range(&values, c);
        Self {
            name: self.name.clone(),
            components: c,
            values,
            range,
        }
    }
}

fn compute_range(values: &[f32], components: usize) -> [f64; 2] {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for t in values.chunks_exact(components) {
        let v = if components == 1 {
            f64::from(t[0])
        } else {
            t.iter()
                .map(|&x| f64::from(x) * f64::from(x))
                .sum::<f64>()
                .sqrt()
        };
        if v.is_nan() {
            continue;
        }
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        [f64::NAN, f64::NAN]
    } else {
        [lo, hi]
    }
}

/// Interpolates a point field at barycentric coordinates `bary` of the cell with vertices
/// `verts`, in f64. Returns one value per component.
///
/// # Panics
/// If a vertex id is out of the field's range.
#[must_use]
pub fn interpolate(field: &Field, verts: [u32; 4], bary: [f64; 4]) -> Vec<f64> {
    let c = field.components();
    let mut out = vec![0.0f64; c];
    for (v, w) in verts.iter().zip(bary) {
        for (o, &x) in out.iter_mut().zip(field.tuple(*v as usize)) {
            *o += w * f64::from(x);
        }
    }
    out
}

/// A set of named fields of one association, all with the same tuple count.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FieldSet {
    fields: Vec<Field>,
}

impl FieldSet {
    /// An empty set.
    #[must_use]
    pub const fn new() -> Self {
        Self { fields: Vec::new() }
    }

    /// Adds a field, replacing one of the same name.
    pub fn insert(&mut self, field: Field) {
        if let Some(f) = self.fields.iter_mut().find(|f| f.name == field.name) {
            *f = field;
        } else {
            self.fields.push(field);
        }
    }

    /// Adds fields as [`FieldSet::insert`] one after the other would, in time linear in
    /// their number ([`FieldSet::insert`] scans the set: readers that make thousands of
    /// fields from a header count use this).
    pub(crate) fn insert_all(&mut self, fields: impl IntoIterator<Item = Field>) {
        let mut index: std::collections::HashMap<String, usize> = self
            .fields
            .iter()
            .enumerate()
            .map(|(i, f)| (f.name.clone(), i))
            .collect();
        for field in fields {
            match index.get(&field.name).and_then(|&i| self.fields.get_mut(i)) {
                Some(f) => *f = field,
                None => {
                    index.insert(field.name.clone(), self.fields.len());
                    self.fields.push(field);
                }
            }
        }
    }

    /// The field called `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.name == name)
    }

    /// All fields, in insertion order.
    pub fn iter(&self) -> std::slice::Iter<'_, Field> {
        self.fields.iter()
    }

    /// How many fields.
    #[must_use]
    pub fn len(&self) -> usize {
        self.fields.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.fields.is_empty()
    }

    /// Checks that every field has `n` tuples.
    ///
    /// # Errors
    /// [`MeshError::FieldSize`] for the first field that does not.
    pub fn check_len(&self, n: usize) -> Result<(), MeshError> {
        for f in &self.fields {
            if f.num_tuples() != n {
                return Err(MeshError::FieldSize {
                    name: f.name.clone(),
                    got: f.values.len(),
                    expected: n * f.components,
                });
            }
        }
        Ok(())
    }

    /// Heap bytes held by the values.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.fields
            .iter()
            .map(|f| f.values.capacity() * 4 + f.name.capacity())
            .sum()
    }

    /// Applies `f` to every field (used for gathers).
    #[must_use]
    pub fn map(&self, f: impl Fn(&Field) -> Field) -> Self {
        Self {
            fields: self.fields.iter().map(f).collect(),
        }
    }
}

impl<'a> IntoIterator for &'a FieldSet {
    type Item = &'a Field;
    type IntoIter = std::slice::Iter<'a, Field>;
    fn into_iter(self) -> Self::IntoIter {
        self.fields.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_and_vector_ranges() -> Result<(), MeshError> {
        let s = Field::scalar("s", vec![3.0, -1.0, f32::NAN, 2.0])?;
        assert_eq!(s.range(), [-1.0, 3.0]);
        let v = Field::new("v", 3, vec![3.0, 4.0, 0.0, 0.0, 0.0, 1.0])?;
        assert_eq!(v.range(), [1.0, 5.0]);
        assert_eq!(v.num_tuples(), 2);
        assert!(Field::new("bad", 3, vec![1.0; 4]).is_err());
        Ok(())
    }

    /// `insert_all` (linear) gives exactly what repeated `insert` (quadratic) gives: later
    /// fields of the same name replace earlier ones in their place.
    #[test]
    fn insert_all_matches_repeated_insert() -> Result<(), MeshError> {
        let fields: Vec<Field> = ["a", "b", "a", "c", "b"]
            .iter()
            .enumerate()
            .map(|(i, n)| Field::scalar(*n, vec![i as f32]))
            .collect::<Result<_, _>>()?;
        let mut one_by_one = FieldSet::new();
        one_by_one.insert(Field::scalar("c", vec![9.0])?);
        let mut all = one_by_one.clone();
        for f in fields.clone() {
            one_by_one.insert(f);
        }
        all.insert_all(fields);
        assert_eq!(all, one_by_one);
        let names: Vec<&str> = all.iter().map(Field::name).collect();
        assert_eq!(names, ["c", "a", "b"]);
        assert_eq!(all.get("a").map(|f| f.values().to_vec()), Some(vec![2.0]));
        Ok(())
    }

    #[test]
    fn interpolation_reproduces_linear_function() -> Result<(), MeshError> {
        // f = 1 + 2x at vertices 0..4 of the unit tet; at bary (0.1,0.2,0.3,0.4) x = 0.2.
        let f = Field::scalar("f", vec![1.0, 3.0, 1.0, 1.0])?;
        let v = interpolate(&f, [0, 1, 2, 3], [0.1, 0.2, 0.3, 0.4]);
        assert!((v[0] - 1.4).abs() < 1e-12);
        Ok(())
    }
}
