//! [`Camera`]: perspective and orthographic views, pixel-centre rays, automatic framing.
//!
//! Pixels are square. Pixel (column i, row j), counted from the top-left, looks through its
//! centre. Every ray is defined by two exactly stored points, so that its Plücker side test
//! against an edge is one exact `orient3d` of stored points and the exact predicates of the
//! ray caster see the same ray in every cell:
//! - perspective: the eye and the pixel centre on the image plane one unit in front of it;
//! - orthographic: the pixel centre on the plane through the eye perpendicular to the view
//!   direction, and that point plus the unit view direction (rounded once). Rays start on
//!   that plane; what lies behind it is not drawn.

use crate::RenderError;
use tetvis_mesh::vector::{cross, dot, norm, scale, sub};
use tetvis_mesh::Bounds;

/// How rays leave the camera.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Projection {
    /// Rays from the eye; `fov_deg` is the vertical field of view in degrees, in (0, 180).
    Perspective {
        /// Vertical field of view, degrees.
        fov_deg: f64,
    },
    /// Parallel rays; `height` is the world height the image spans.
    Orthographic {
        /// World height of the image.
        height: f64,
    },
}

/// The view direction [`Camera::auto`] looks along (from the eye towards the centre it is
/// the negation of this): the fixed camera of the VTK comparisons (`scripts/`).
pub const AUTO_VIEW_FROM: [f64; 3] = [0.35, -0.55, 1.0];

/// A camera with its image size. Build it with [`Camera::new`] or [`Camera::auto`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Camera {
    eye: [f64; 3],
    look_at: [f64; 3],
    up: [f64; 3],
    projection: Projection,
    width: u32,
    height: u32,
    // Derived: orthonormal basis, pixel size on the image plane (perspective: at distance 1).
    right: [f64; 3],
    true_up: [f64; 3],
    forward: [f64; 3],
    pixel: f64,
}

impl Camera {
    /// A camera at `eye` looking at `look_at`, with `up` giving the image's up direction
    /// (made orthogonal to the view direction), for a `width`×`height` image.
    ///
    /// # Errors
    /// [`RenderError::BadCamera`] for non-finite values, an eye on the look-at point, an up
    /// vector parallel to the view direction or zero, a field of view outside (0, 180)
    /// degrees, a height ≤ 0, or a zero image size.
    pub fn new(
        eye: [f64; 3],
        look_at: [f64; 3],
        up: [f64; 3],
        projection: Projection,
        width: u32,
        height: u32,
    ) -> Result<Self, RenderError> {
        let bad = |m: String| Err(RenderError::BadCamera(m));
        if eye
            .iter()
            .chain(&look_at)
            .chain(&up)
            .any(|v| !v.is_finite())
        {
            return bad("eye, look-at and up must be finite".into());
        }
        if width == 0 || height == 0 {
            return bad(format!("image size {width}x{height} has no pixels"));
        }
        let f = sub(look_at, eye);
        let fl = norm(f);
        if fl.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !fl.is_finite() {
            return bad("the eye is on the look-at point".into());
        }
        let forward = scale(f, 1.0 / fl);
        let r = cross(forward, up);
        let rl = norm(r);
        if rl.partial_cmp(&(1e-12 * norm(up))) != Some(std::cmp::Ordering::Greater) {
            return bad("the up vector is zero or parallel to the view direction".into());
        }
        let right = scale(r, 1.0 / rl);
        let true_up = cross(right, forward);
        let pixel = match projection {
            Projection::Perspective { fov_deg } => {
                if !(fov_deg > 0.0 && fov_deg < 180.0) {
                    return bad(format!(
                        "field of view {fov_deg} is not in (0, 180) degrees"
                    ));
                }
                2.0 * (fov_deg.to_radians() / 2.0).tan() / f64::from(height)
            }
            Projection::Orthographic { height: h } => {
                if !(h > 0.0 && h.is_finite()) {
                    return bad(format!("orthographic height {h} must be positive"));
                }
                h / f64::from(height)
            }
        };
        Ok(Self {
            eye,
            look_at,
            up,
            projection,
            width,
            height,
            right,
            true_up,
            forward,
            pixel,
        })
    }

    /// A camera that frames `bounds`: it looks at their centre from the direction
    /// [`AUTO_VIEW_FROM`] with up (0, 1, 0), far enough that the bounding sphere just fits
    /// the vertical field of view (as VTK's `ResetCamera`), or with an orthographic height
    /// of the sphere's diameter.
    ///
    /// # Errors
    /// As [`Camera::new`]; also for empty or non-finite bounds.
    pub fn auto(
        bounds: &Bounds,
        perspective: bool,
        width: u32,
        height: u32,
    ) -> Result<Self, RenderError> {
        let c: [f64; 3] = std::array::from_fn(|k| 0.5 * (bounds.min[k] + bounds.max[k]));
        let r = 0.5 * bounds.diagonal();
        let r = if r > 0.0 { r } else { 1.0 };
        let dir = scale(AUTO_VIEW_FROM, 1.0 / norm(AUTO_VIEW_FROM));
        let fov: f64 = 30.0;
        let dist = r / (fov.to_radians() / 2.0).sin();
        let eye = [
            c[0] + dist * dir[0],
            c[1] + dist * dir[1],
            c[2] + dist * dir[2],
        ];
        let projection = if perspective {
            Projection::Perspective { fov_deg: fov }
        } else {
            Projection::Orthographic { height: 2.0 * r }
        };
        Self::new(eye, c, [0.0, 1.0, 0.0], projection, width, height)
    }

    /// The eye.
    #[must_use]
    pub fn eye(&self) -> [f64; 3] {
        self.eye
    }
    /// The look-at point.
    #[must_use]
    pub fn look_at(&self) -> [f64; 3] {
        self.look_at
    }
    /// The up vector as given.
    #[must_use]
    pub fn up(&self) -> [f64; 3] {
        self.up
    }
    /// The projection.
    #[must_use]
    pub fn projection(&self) -> Projection {
        self.projection
    }
    /// Image width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Image height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }
    /// The orthonormal basis (right, up, forward) of the view; forward points from the eye
    /// towards the look-at point.
    #[must_use]
    pub fn basis(&self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        (self.right, self.true_up, self.forward)
    }
    /// The side of a pixel on the image plane (perspective: on the plane at distance 1
    /// from the eye; orthographic: in world units).
    #[must_use]
    pub fn pixel_size(&self) -> f64 {
        self.pixel
    }
    /// Whether the projection is perspective.
    #[must_use]
    pub fn is_perspective(&self) -> bool {
        matches!(self.projection, Projection::Perspective { .. })
    }

    /// The offsets (x right, y up) of the centre of pixel (i, j) on the image plane: world
    /// units for orthographic views, units of the image plane at distance 1 for perspective.
    #[inline]
    #[must_use]
    pub fn pixel_offset(&self, i: u32, j: u32) -> (f64, f64) {
        let x = (f64::from(i) + 0.5 - 0.5 * f64::from(self.width)) * self.pixel;
        let y = (0.5 * f64::from(self.height) - f64::from(j) - 0.5) * self.pixel;
        (x, y)
    }

    /// The ray of pixel (i, j) as two exactly stored points (p, q): it starts at p and
    /// goes through q. Perspective: p is the eye. Orthographic: q − p is the unit view
    /// direction up to one rounding.
    #[inline]
    #[must_use]
    pub fn ray(&self, i: u32, j: u32) -> ([f64; 3], [f64; 3]) {
        let (x, y) = self.pixel_offset(i, j);
        let (r, u, f) = (self.right, self.true_up, self.forward);
        if self.is_perspective() {
            let q = std::array::from_fn(|k| self.eye[k] + f[k] + x * r[k] + y * u[k]);
            (self.eye, q)
        } else {
            let p: [f64; 3] = std::array::from_fn(|k| self.eye[k] + x * r[k] + y * u[k]);
            let q = std::array::from_fn(|k| p[k] + f[k]);
            (p, q)
        }
    }

    /// The pixels whose centres the projection of triangle `x` may cover, as an inclusive
    /// box `[c0, r0, c1, r1]` of columns and rows with one pixel of margin against the
    /// rounding of the projection; the whole image for a perspective view when the triangle
    /// reaches across the eye's plane (or touches it: its projection is unusable there) or
    /// projects to non-finite coordinates; `None` when its box misses the image.
    #[must_use]
    pub(crate) fn triangle_pixels(&self, x: [[f64; 3]; 3]) -> Option<[u32; 4]> {
        let (w, h) = (self.width, self.height);
        let pr = x.map(|p| self.project(p));
        let full = Some([0, 0, w - 1, h - 1]);
        if self.is_perspective() && !(pr.iter().all(|p| p.2 > 0.0) || pr.iter().all(|p| p.2 < 0.0))
        {
            return full;
        }
        let (mut c0, mut c1, mut r0, mut r1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in &pr {
            c0 = c0.min(p.0);
            c1 = c1.max(p.0);
            r0 = r0.min(p.1);
            r1 = r1.max(p.1);
        }
        if !(c0.is_finite() && c1.is_finite() && r0.is_finite() && r1.is_finite()) {
            return full;
        }
        let lo_c = (c0.floor() - 1.0).max(0.0);
        let lo_r = (r0.floor() - 1.0).max(0.0);
        let hi_c = (c1.ceil() + 1.0).min(f64::from(w - 1));
        let hi_r = (r1.ceil() + 1.0).min(f64::from(h - 1));
        if lo_c > hi_c || lo_r > hi_r {
            return None;
        }
        Some([lo_c as u32, lo_r as u32, hi_c as u32, hi_r as u32])
    }

    /// Where the point x lands on the image, in continuous pixel coordinates (column, row;
    /// pixel (i, j) covers [i, i+1) × [j, j+1)), and its depth along the view direction
    /// from the eye (or from the eye plane). For perspective the coordinates come from the
    /// line through the eye and x, so points behind the eye (depth < 0) project through it;
    /// at depth 0 they are infinite.
    #[inline]
    #[must_use]
    pub fn project(&self, x: [f64; 3]) -> (f64, f64, f64) {
        let d = sub(x, self.eye);
        let depth = dot(d, self.forward);
        let (mut px, mut py) = (dot(d, self.right), dot(d, self.true_up));
        if self.is_perspective() {
            px /= depth;
            py /= depth;
        }
        let col = px / self.pixel + 0.5 * f64::from(self.width);
        let row = 0.5 * f64::from(self.height) - py / self.pixel;
        (col, row, depth)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_centres_and_projection_agree() {
        let cam = Camera::new(
            [0.0, 0.0, 5.0],
            [0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            Projection::Perspective { fov_deg: 60.0 },
            64,
            48,
        )
        .expect("valid camera");
        let (right, up, fwd) = cam.basis();
        assert_eq!(fwd, [0.0, 0.0, -1.0]);
        assert_eq!(right, [1.0, 0.0, 0.0]);
        assert_eq!(up, [0.0, 1.0, 0.0]);
        for (i, j) in [(0, 0), (10, 40), (63, 47)] {
            let (p, q) = cam.ray(i, j);
            let x: [f64; 3] = std::array::from_fn(|k| p[k] + 3.0 * (q[k] - p[k]));
            let (c, r, depth) = cam.project(x);
            assert!((c - (f64::from(i) + 0.5)).abs() < 1e-9, "{c}");
            assert!((r - (f64::from(j) + 0.5)).abs() < 1e-9, "{r}");
            assert!((depth - 3.0).abs() < 1e-12);
        }
        // Top row looks up (positive y).
        assert!(cam.ray(32, 0).1[1] > 0.0);
    }

    #[test]
    fn orthographic_rays_are_parallel_and_start_on_the_eye_plane() {
        let cam = Camera::new(
            [1.0, 2.0, 3.0],
            [1.0, 2.0, 0.0],
            [0.0, 1.0, 0.0],
            Projection::Orthographic { height: 2.0 },
            20,
            10,
        )
        .expect("valid camera");
        let (p, q) = cam.ray(0, 0);
        assert_eq!(p[2], 3.0);
        assert_eq!(q[2], 2.0);
        // Pixel size 0.2; the top-left centre is 1.9 left and 0.9 up of the eye.
        assert!((p[0] - (1.0 - 1.9)).abs() < 1e-12);
        assert!((p[1] - (2.0 + 0.9)).abs() < 1e-12);
    }

    #[test]
    fn bad_cameras_are_refused() {
        let o = [0.0; 3];
        let up = [0.0, 1.0, 0.0];
        let persp = Projection::Perspective { fov_deg: 30.0 };
        assert!(Camera::new(o, o, up, persp, 8, 8).is_err());
        assert!(Camera::new([0.0, 5.0, 0.0], o, up, persp, 8, 8).is_err());
        assert!(Camera::new([0.0, 0.0, 5.0], o, up, persp, 0, 8).is_err());
        assert!(Camera::new(
            [0.0, 0.0, 5.0],
            o,
            up,
            Projection::Perspective { fov_deg: 180.0 },
            8,
            8
        )
        .is_err());
        assert!(Camera::new([f64::NAN, 0.0, 5.0], o, up, persp, 8, 8).is_err());
        assert!(Camera::new(
            [0.0, 0.0, 5.0],
            o,
            up,
            Projection::Orthographic { height: 0.0 },
            8,
            8
        )
        .is_err());
    }

    #[test]
    fn auto_frames_the_bounding_sphere() {
        let b = Bounds {
            min: [-1.0, -1.0, -1.0],
            max: [1.0, 1.0, 1.0],
        };
        let cam = Camera::auto(&b, true, 32, 32).expect("valid camera");
        let e = cam.eye();
        let d = norm(e);
        assert!((d - 3f64.sqrt() / (15f64.to_radians()).sin()).abs() < 1e-9);
        // Every corner projects inside the image.
        for c in 0..8 {
            let x = [-1.0, 1.0].map(|s| s);
            let p = [x[c & 1], x[(c >> 1) & 1], x[(c >> 2) & 1]];
            let (col, row, depth) = cam.project(p);
            assert!(depth > 0.0 && (0.0..32.0).contains(&col) && (0.0..32.0).contains(&row));
        }
    }
}
