//! Index newtypes for vertices and cells.
//!
//! A face is never stored: it is `(CellId, u8)`, the face of a cell opposite its local vertex.
//! "No neighbour" is `Option<CellId>::None`.

/// Index of a point (vertex) in a mesh.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct VertexId(pub u32);

/// Index of a tetrahedron in a mesh.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct CellId(pub u32);

macro_rules! index_impl {
    ($t:ident) => {
        impl $t {
            /// The id as a `usize` index.
            #[inline]
            #[must_use]
            pub const fn index(self) -> usize {
                self.0 as usize
            }

            /// Makes an id from an index.
            ///
            /// # Panics
            /// If `i` does not fit in a `u32`. Mesh constructors reject meshes that large, so
            /// an index taken from a mesh never panics here.
            #[inline]
            #[must_use]
            pub fn from_index(i: usize) -> Self {
                match u32::try_from(i) {
                    Ok(v) => Self(v),
                    Err(_) => panic!("index {i} does not fit in a u32 id"),
                }
            }
        }

        impl From<$t> for usize {
            #[inline]
            fn from(v: $t) -> usize {
                v.index()
            }
        }
    };
}
index_impl!(VertexId);
index_impl!(CellId);

/// A face of a tetrahedron: the cell and the local index (0..4) of the vertex opposite it.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FaceId {
    /// The cell the face belongs to.
    pub cell: CellId,
    /// The local index of the vertex opposite the face.
    pub local: u8,
}

/// Local vertex indices of the face opposite vertex `i`, ordered so that the face normal
/// (right-hand rule) points *out of* a positively oriented cell.
pub const FACE_VERTICES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip() {
        assert_eq!(VertexId::from_index(7).index(), 7);
        assert_eq!(CellId(3).index(), 3);
    }

    #[test]
    fn face_normals_point_outward_on_unit_tet() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0f64],
        ];
        for (i, f) in FACE_VERTICES.iter().enumerate() {
            let (a, b, c) = (p[f[0]], p[f[1]], p[f[2]]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let o = p[i];
            let w = [o[0] - a[0], o[1] - a[1], o[2] - a[2]];
            let d = n[0] * w[0] + n[1] * w[1] + n[2] * w[2];
            assert!(d < 0.0, "face {i} normal points inward");
        }
    }
}
