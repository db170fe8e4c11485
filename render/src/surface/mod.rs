//! Opaque geometry mixed with the volume: an [`OpaqueSurface`] (triangles and a colour) and
//! the per-frame [`DepthBuffer`] it makes for a [`Camera`].
//!
//! # The rule
//! For pixel (i, j), let p and q be the two points of its ray ([`Camera::ray`]) and
//! d̂ = (q − p)/|q − p|. The surface's **depth** t is the distance p + t·d̂ travels to the
//! nearest triangle it meets at t > 0 (∞ where it meets none), and the surface's colour
//! there is `colour × (0.2 + 0.8·|n̂·d̂|)`, n̂ the triangle's unit normal (shaded two-sided
//! from a headlight), with A = 1. Every volume method integrates the pixel's ray only over
//! [0, t), and the frame ([`crate::render_with`]) composites the volume over the surface:
//!
//! ```text
//! out = vol + (1 − vol.A)·surf        (premultiplied RGBA)
//! ```
//!
//! so a volume in front of a surface gives the volume image over the surface colour, a
//! surface in front of the volume hides it entirely (the volume integrates nothing there),
//! and pixels where no triangle is hit are left exactly as the volume drew them.
//!
//! # Units
//! [`DepthBuffer::t`] is measured along the unit ray direction from the ray start, as the
//! ray caster measures depth (orthographic rays start on the plane through the eye, so a
//! surface behind that plane is not drawn, as the volume is not). The cell-projection
//! methods work in view depth, the distance along the camera's forward axis (the depth of
//! [`Camera::project`]); [`DepthBuffer::depth`] gives it, z = t·(d̂·f): t/√(1 + x² + y²)
//! for a perspective pixel at image-plane offsets (x, y), t itself for orthographic views.
//!
//! # Hits, decided exactly
//! Which triangle a ray meets is decided by the signs of `orient3d(p, q, a, b)` over the
//! triangle's edges (a, b), the Plücker side tests of the ray caster: the float value
//! certified by the frame's static error bound, else `orient3d_sos` with the ray's two
//! points ranked first and the surface's points by id. The ray's line passes through the
//! triangle when the three signs agree (either orientation: the surface is two-sided).
//! All signs of one ray belong to one perturbed configuration, and triangles that share an
//! edge share its points (equal points are merged when the surface is built), so a ray
//! through a shared edge or vertex meets exactly one of the triangles around it: no crack
//! and no double hit, even on a face-on square split along its diagonal. Floats decide only
//! the depth: the hit point is the triangle's barycentric blend by the three edge values (as
//! the ray caster's entry points), t its distance along d̂.
//!
//! # Ties and determinism
//! Triangles are binned by their projected boxes (one pixel of margin; a triangle with a
//! vertex at or behind a perspective eye's plane goes to every pixel, one wholly behind it
//! to none) into bands of rows, and the bands are drawn in parallel, each visiting its
//! triangles in index order and keeping a hit only when it is strictly nearer: equal
//! depths go to the triangle of lowest index, and the buffer is the same bits at any
//! thread count.

mod depth;

pub use depth::DepthBuffer;

use tetvis_mesh::surface::Surface;
use tetvis_mesh::vector::{cross, norm, sub};

use crate::raycast::RAY_DOMAIN;
use crate::RenderError;

#[cfg(doc)]
use crate::Camera;

/// Opaque triangles drawn with the volume.
///
/// **The rule.** At each pixel, t is the distance along the pixel's unit ray direction,
/// from its start ([`Camera::ray`]'s p), to the nearest triangle hit at t > 0 (∞ where none:
/// [`DepthBuffer::t`]); the surface's colour there is `colour × (0.2 + 0.8·|n̂·d̂|)` (n̂ the
/// triangle's unit normal, d̂ the ray direction: two-sided, lit from the eye), with A = 1.
/// Every volume method integrates the pixel only over [0, t), and the frame composites
/// `out = vol + (1 − vol.A)·surf` (premultiplied). A volume in front of the surface gives
/// the volume image over the surface colour; a surface in front hides the volume entirely;
/// pixels without a hit are the volume's alone, bit for bit.
///
/// Build it from a [`Surface`] ([`OpaqueSurface::new`]; `Surface::from_dataset` reads any
/// file format that holds triangles, or the boundary of a solid) or from raw triangles
/// ([`OpaqueSurface::from_triangles`]); hand it to the scene with
/// [`Scene::with_surface`](crate::Scene::with_surface).
#[derive(Clone, Debug, PartialEq)]
pub struct OpaqueSurface {
    surface: Surface,
    /// Unit normal of each triangle (right-handed from its vertex order).
    normals: Vec<[f64; 3]>,
    color: [f64; 3],
}

impl OpaqueSurface {
    /// The colour `tetvis render --surface` uses without `--surface-color`.
    pub const DEFAULT_COLOR: [f64; 3] = [0.8, 0.8, 0.8];

    /// The triangles of `surface`, in its order and numbering, drawn in `color` (linear RGB,
    /// each channel finite and ≥ 0).
    ///
    /// # Errors
    /// [`RenderError::BadSurface`] for a colour that is negative or not finite, or a point
    /// outside the coordinates the exact ray tests decide for (magnitudes in [2⁻¹⁴², 2²⁰⁰]
    /// or 0, as for meshes).
    pub fn new(surface: &Surface, color: [f64; 3]) -> Result<Self, RenderError> {
        check_color(color)?;
        let points = surface.points();
        if let Err((i, _)) = RAY_DOMAIN.check_points(points) {
            return Err(RenderError::BadSurface(format!(
                "point {i} is {:?}: coordinates must be finite, and 0 or of magnitude in \
                 [2^-142, 2^200], for the exact ray tests",
                points[i]
            )));
        }
        let normals = surface
            .triangles()
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| points[v as usize]);
                let n = cross(sub(b, a), sub(c, a));
                let l = norm(n);
                // (Surfaces hold no zero-area triangle; an underflowing cross product only
                // loses its shading.)
                if l > 0.0 && l.is_finite() {
                    n.map(|x| x / l)
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        Ok(Self {
            surface: surface.clone(),
            normals,
            color,
        })
    }

    /// Raw triangles in `color`: bitwise-equal corners become one point (so that triangles
    /// sharing an edge are watertight), zero-area and repeated triangles are dropped, as
    /// [`Surface::new`] does.
    ///
    /// # Errors
    /// [`RenderError::BadSurface`] for no triangles, only degenerate ones, non-finite
    /// coordinates, or as [`OpaqueSurface::new`].
    pub fn from_triangles(
        triangles: &[[[f64; 3]; 3]],
        color: [f64; 3],
    ) -> Result<Self, RenderError> {
        let Some(n) = u32::try_from(triangles.len())
            .ok()
            .filter(|&n| n < (u32::MAX - 2) / 3)
        else {
            return Err(RenderError::BadSurface(format!(
                "{} triangles: at most {} can be drawn",
                triangles.len(),
                (u32::MAX - 2) / 3 - 1
            )));
        };
        let points: Vec<[f64; 3]> = triangles.iter().flatten().copied().collect();
        let ids: Vec<[u32; 3]> = (0..n).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
        let surface =
            Surface::new(&points, &ids).map_err(|e| RenderError::BadSurface(e.to_string()))?;
        Self::new(&surface, color)
    }

    /// The triangles drawn.
    #[must_use]
    pub fn surface(&self) -> &Surface {
        &self.surface
    }

    /// How many triangles there are.
    #[must_use]
    pub fn num_triangles(&self) -> usize {
        self.surface.triangles().len()
    }

    /// The unshaded colour (linear RGB).
    #[must_use]
    pub fn color(&self) -> [f64; 3] {
        self.color
    }

    /// The same surface in another colour.
    ///
    /// # Errors
    /// [`RenderError::BadSurface`] for a colour that is negative or not finite.
    pub fn with_color(mut self, color: [f64; 3]) -> Result<Self, RenderError> {
        check_color(color)?;
        self.color = color;
        Ok(self)
    }

    /// Bytes held on the heap (the triangles' normals and the surface's points and
    /// triangles).
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        let s = &self.surface;
        24 * (self.normals.capacity() + s.points().len()) + 16 * s.triangles().len()
    }
}

/// Refuses a colour channel that is negative or not finite.
fn check_color(color: [f64; 3]) -> Result<(), RenderError> {
    if color.iter().all(|c| c.is_finite() && *c >= 0.0) {
        Ok(())
    } else {
        Err(RenderError::BadSurface(format!(
            "colour {color:?}: each channel must be finite and at least 0"
        )))
    }
}
